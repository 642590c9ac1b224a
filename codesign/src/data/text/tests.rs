//! Tests of the text reader.

use super::*;
use crate::data::{ColumnRef, Format, Selection};

fn col<'a>(r: &'a Recording, name: &str) -> &'a [f64] {
    let i = r
        .channels()
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no {name}: {}", r.available()));
    r.values(i).unwrap()
}

#[test]
fn comma_with_quirks() {
    let r = parse(
        "x",
        "\u{feff}\"t\", q \r\n0, 1\r\n\r\n1e-3,-2.5\n".as_bytes(),
    )
    .unwrap();
    assert_eq!(col(&r, "t"), &[0.0, 1e-3]);
    assert_eq!(col(&r, "q"), &[1.0, -2.5]);
    assert_eq!(r.location(1, 1), "line 4, column 'q'");
    assert!(matches!(
        r.format(),
        Format::Text {
            delimiter: Delimiter::Comma,
            header_line: Some(1),
            ..
        }
    ));
}

#[test]
fn semicolon_decimal_comma() {
    let r = parse("x", b"t;angle [deg]\n0,0;1,5\n0,1;-0,5\n0,2;2\n").unwrap();
    assert_eq!(col(&r, "angle"), &[1.5, -0.5, 2.0]);
    assert_eq!(r.channels()[1].unit.as_deref(), Some("deg"));
    assert_eq!(r.channels()[1].label.as_deref(), Some("angle [deg]"));
    assert!(matches!(
        r.format(),
        Format::Text {
            delimiter: Delimiter::Semicolon,
            decimal_comma: true,
            ..
        }
    ));
}

#[test]
fn datastudio_title_tab_crlf() {
    let r = parse(
        "x",
        b"Voltage, ChA, Run #1\r\nTime ( s )\tVoltage ( V )\r\n0.0\t0.1\r\n0.1\t0.2\r\n0.2\t0.3\r\n0.3\t0.1\r\n",
    )
    .unwrap();
    assert_eq!(r.channels()[0].name, "Time");
    assert_eq!(r.channels()[0].unit.as_deref(), Some("s"));
    assert_eq!(col(&r, "Voltage"), &[0.1, 0.2, 0.3, 0.1]);
    assert!(
        r.notes().iter().any(|n| n.contains("line 1")),
        "{:?}",
        r.notes()
    );
    assert_eq!(r.location(1, 0), "line 3, column 'Voltage'");
}

#[test]
fn comments_and_whitespace() {
    let mut s = String::new();
    for i in 0..42 {
        s.push_str(&format!("# comment {i}, with, commas\n"));
    }
    s.push_str("time  angle\n0.0  1.0\n0.02 2.0\n# mid comment\n0.04 3.0\n0.06 4\n");
    let r = parse("x", s.as_bytes()).unwrap();
    assert_eq!(col(&r, "angle"), &[1.0, 2.0, 3.0, 4.0]);
    assert!(matches!(
        r.format(),
        Format::Text {
            delimiter: Delimiter::Whitespace,
            comment_lines: 43,
            header_line: Some(43),
            ..
        }
    ));
    assert_eq!(r.location(0, 2), "line 47, column 'time'");
}

#[test]
fn no_header_by_index_and_units_row() {
    let r = parse("x", b"0\t1\n1\t2\n2\t3\n3\t5\n").unwrap();
    assert!(!r.has_names());
    assert_eq!(col(&r, "2"), &[1.0, 2.0, 3.0, 5.0]);
    let r = parse("x", b"time,angle\ns,[deg]\n0,1\n1,2\n2,3\n3,4\n").unwrap();
    assert_eq!(r.channels()[1].name, "angle");
    assert_eq!(r.channels()[1].unit.as_deref(), Some("deg"));
    let sel = Selection {
        time: Some(ColumnRef::Name("time".into())),
        q: Some(ColumnRef::Index(2)),
        qdot: None,
    };
    assert_eq!(r.select(&sel).unwrap().q, vec![1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn errors_name_line_and_column() {
    let e = parse("x", b"t,q\n0,1\n1,2\n2,3\n3,4\n4,5,6\n").unwrap_err();
    assert_eq!(
        e,
        DataError::Ragged {
            line: 6,
            expected: 2,
            found: 3,
            of: "header"
        }
    );
    // A bad row before the numeric run is data, not preamble.
    let r = parse("x", b"t,q\n0,abc\n1,2\n2,3\n3,4\n4,5\n").unwrap();
    assert!(r.has_names());
    let e = r.values(1).unwrap_err();
    assert_eq!(e.to_string(), "line 2, column 'q': 'abc' is not a number");
    assert!(r.values(0).is_ok());
    let r = parse("x", b"t,q\n0,NaN\n1,2\n2,3\n3,4\n").unwrap();
    assert!(r.values(1).unwrap_err().to_string().contains("not finite"));
    let r = parse("x", b"t,q\n0,\n1,2\n2,3\n3,4\n").unwrap();
    assert!(r.values(1).unwrap_err().to_string().contains("empty cell"));
    assert_eq!(parse("x", b"").unwrap_err(), DataError::Empty);
    assert_eq!(parse("x", b"# only\n\n").unwrap_err(), DataError::Empty);
    assert!(matches!(
        parse("x", b"this is not a table\nat all\n").unwrap_err(),
        DataError::NoNumbers { .. }
    ));
    assert!(matches!(
        parse("x", b"t,q\n\x00\x01").unwrap_err(),
        DataError::NotText { offset: 4 }
    ));
}

#[test]
fn latin1_and_cr_only() {
    let r = parse("x", b"t,angle (\xb0)\r0,1\r1,2\r2,3\r3,4\r").unwrap();
    assert_eq!(r.channels()[1].unit.as_deref(), Some("°"));
    assert_eq!(col(&r, "angle"), &[1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn never_panics_on_garbage() {
    // Deterministic pseudo-random bytes and mutations of a valid table.
    let base = b"# c\nTime ( s );q [deg]\n0,0;1\n0,1;2\n0,2;3\n0,3;4\n".to_vec();
    let mut x: u64 = 0x9e3779b97f4a7c15;
    for _ in 0..3000 {
        let mut b = base.clone();
        for _ in 0..4 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let i = (x % b.len() as u64) as usize;
            b[i] = (x >> 32) as u8;
        }
        if let Ok(r) = parse("x", &b) {
            for i in 0..r.channels().len() {
                let _ = r.values(i);
            }
        }
    }
}

/// A logger's rows: time, angle, a flag, a state string, a count, in `d`-separated text.
fn logger_rows(d: &str, decimal_comma: bool, rows: usize) -> String {
    let mut s = String::new();
    for i in 0..rows {
        let t = 12.5 + 0.02 * i as f64;
        let a = (0.3 * i as f64).sin();
        let (t, a) = if decimal_comma {
            (
                format!("{t:.3}").replace('.', ","),
                format!("{a:.4}").replace('.', ","),
            )
        } else {
            (format!("{t:.3}"), format!("{a:.4}"))
        };
        s.push_str(
            &[
                t,
                a,
                "False".into(),
                "idle:sp:-0.5:Q:0.0".into(),
                i.to_string(),
            ]
            .join(d),
        );
        s.push('\n');
    }
    s
}

#[test]
fn text_and_boolean_columns_are_read_and_only_poison_themselves() {
    for (d, dc, want) in [
        (",", false, Delimiter::Comma),
        (";", true, Delimiter::Semicolon),
        ("\t", true, Delimiter::Tab),
        ("\t", false, Delimiter::Tab),
        ("  ", false, Delimiter::Whitespace),
        (" ", true, Delimiter::Whitespace),
    ] {
        let mut s = String::new();
        for i in 0..42 {
            s.push_str(&format!("# line {i}: date, git revision, units (rad, m)\n"));
        }
        s.push_str(&["time", "angle", "controlled", "mode", "n"].join(d));
        s.push('\n');
        s.push_str(&logger_rows(d, dc, 50));
        let r = parse("x", s.as_bytes()).unwrap();
        let f = r.format();
        assert!(
            matches!(f, Format::Text { delimiter, header_line: Some(43), .. } if *delimiter == want),
            "{d:?}: {f:?}"
        );
        assert_eq!(r.channels().len(), 5, "{d:?}");
        let t = col(&r, "time");
        assert_eq!(t.len(), 50);
        assert!((t[1] - 12.52).abs() < 1e-12, "{d:?}: {t:?}");
        assert!((col(&r, "angle")[3] - (0.9f64.sin() * 1e4).round() / 1e4).abs() < 1e-12);
        assert_eq!(col(&r, "n")[49], 49.0);
        let e = r.values(2).unwrap_err().to_string();
        assert_eq!(
            e, "line 44, column 'controlled': 'False' is not a number",
            "{d:?}"
        );
        let e = r.values(3).unwrap_err().to_string();
        assert!(e.contains("'idle:sp:-0.5:Q:0.0' is not a number"), "{e}");
        // the selected columns are numeric: the series reads
        let sel = Selection {
            time: Some(ColumnRef::Name("time".into())),
            q: Some(ColumnRef::Name("angle".into())),
            qdot: None,
        };
        assert_eq!(r.select(&sel).unwrap().q.len(), 50);
        let sel = Selection {
            q: Some(ColumnRef::Name("mode".into())),
            ..sel
        };
        let e = r.select(&sel).unwrap_err().to_string();
        assert_eq!(
            e, "line 44, column 'mode': 'idle:sp:-0.5:Q:0.0' is not a number",
            "{d:?}"
        );
    }
}

#[test]
fn a_preamble_of_key_value_lines_is_not_data() {
    // mixed rows before a run of numbers: the numbers start the data, the rest is preamble
    let s = "Rate,50\nGain,3\nOffset,0.1\nUnits,2\nt,q\n0,1\n1,2\n2,3\n3,4\n4,5\n";
    let r = parse("x", s.as_bytes()).unwrap();
    assert_eq!(col(&r, "q"), &[1.0, 2.0, 3.0, 4.0, 5.0]);
    assert!(matches!(
        r.format(),
        Format::Text {
            header_line: Some(5),
            preamble_lines: 4,
            ..
        }
    ));
}

#[test]
fn a_truncated_last_line_is_dropped_with_a_note_in_recordings_only() {
    let mut s = String::from("time,angle,controlled,mode,n\n");
    s.push_str(&logger_rows(",", false, 10));
    s.push_str("12.7,0.5,Fal");
    let r = parse("x", s.as_bytes()).unwrap();
    assert_eq!(col(&r, "time").len(), 10);
    assert!(
        r.notes()
            .iter()
            .any(|n| n == "last line 12 dropped: truncated (3 of 5 fields)"),
        "{:?}",
        r.notes()
    );
    let strict = TextOptions {
        last_line: LastLine::Strict,
    };
    let e = parse_with("x", s.as_bytes(), &strict).unwrap_err();
    assert_eq!(
        e,
        DataError::Ragged {
            line: 12,
            expected: 5,
            found: 3,
            of: "header"
        }
    );
    // a short row that is not the last is an error either way
    let s = "t,q,r\n0,1,0\n1,2,0\n2,3\n3,4,0\n4,5,0\n5,6,0\n6,7,0\n";
    let e = parse("x", s.as_bytes()).unwrap_err();
    assert!(
        matches!(
            e,
            DataError::Ragged {
                line: 4,
                found: 2,
                ..
            }
        ),
        "{e:?}"
    );
    // whitespace-separated too
    let r = parse("x", b"t q\n0 1\n1 2\n2 3\n3 4\n4").unwrap();
    assert_eq!(col(&r, "q").len(), 4);
    assert!(r.notes().iter().any(|n| n.contains("last line 6 dropped")));
}

#[test]
fn a_short_file_with_a_bad_cell_names_it() {
    let r = parse("x", b"q,force\n0,1\n1,x\n").unwrap();
    assert_eq!(
        r.values(1).unwrap_err().to_string(),
        "line 3, column 'force': 'x' is not a number"
    );
}
