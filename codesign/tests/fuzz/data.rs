//! The data readers: the recording fixtures mutated byte by byte (MATLAB `.mat`, MCAP) and line
//! by line (text tables), random text tables, and a ROS 2 bag folder with its `metadata.yaml`
//! mutated. Every outcome is a recording whose channels give finite values or a one-line error
//! (then selected and prepared as `codesign fit` does, which may fail too), or a one-line
//! [`DataError`].

use std::path::PathBuf;

use codesign::data::{self, DataError, PrepareSettings, ReadOptions, Recording, Selection};
use proptest::prelude::*;
use proptest::test_runner::TestCaseResult;

use crate::harness::{ByteEdit, Edit, apply, apply_bytes, byte_edit, check, edit, one_line, root};

fn recordings() -> PathBuf {
    root().join("tests/fixtures/recordings")
}

/// The fixtures with `ext` (under `tests/fixtures` and its `recordings`): `(name, bytes)`.
fn fixtures(exts: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for d in [root().join("tests/fixtures"), recordings()] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| exts.iter().any(|e| x == *e)))
            .collect();
        files.sort();
        for f in files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            out.push((name, std::fs::read(&f).unwrap()));
        }
    }
    assert!(!out.is_empty(), "no fixtures {exts:?}");
    out
}

/// The property of any outcome of a reader.
fn outcome(r: Result<Recording, DataError>) -> TestCaseResult {
    let rec = match r {
        Ok(rec) => rec,
        Err(e) => return one_line(&e.to_string()),
    };
    crate::harness::valid();
    prop_assert!(!rec.channels().is_empty());
    let _ = rec.available();
    for ch in 0..rec.channels().len() {
        match rec.values(ch) {
            Ok(v) => prop_assert!(v.iter().all(|x| x.is_finite())),
            Err(e) => one_line(&e.to_string())?,
        }
        if !rec.channels()[ch].is_empty() {
            one_line(&rec.location(ch, 0))?;
        }
    }
    match rec.select(&Selection::default()) {
        Err(e) => one_line(&e.to_string()),
        Ok(series) => match data::prepare(series, &PrepareSettings::default()) {
            Err(e) => one_line(&e.to_string()),
            Ok(p) => {
                prop_assert!(p.t.iter().all(|t| t.is_finite()));
                Ok(())
            }
        },
    }
}

fn parse(name: &str, bytes: &[u8]) -> TestCaseResult {
    outcome(data::parse(name, bytes, &ReadOptions::default()))
}

#[test]
fn the_fixtures_read_as_they_are() {
    for (name, bytes) in fixtures(&["mat", "mcap", "csv", "txt"]) {
        let r = data::parse(&name, &bytes, &ReadOptions::default());
        if let Err(e) = &r {
            one_line(&e.to_string()).unwrap();
        }
        outcome(r).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// `n` cases of byte edits of the fixtures with `exts`.
fn fuzz_bytes(exts: &[&str], n: u32) {
    let files = fixtures(exts);
    let strategy = (0..files.len(), proptest::collection::vec(byte_edit(), 1..6));
    check(n, strategy, |(i, edits): (usize, Vec<ByteEdit>)| {
        let (name, bytes) = &files[i];
        parse(name, &apply_bytes(bytes, &edits))
    });
}

#[test]
fn mutated_mat_files_fail_cleanly() {
    fuzz_bytes(&["mat"], 4000);
}

#[test]
fn mutated_mcap_files_fail_cleanly() {
    fuzz_bytes(&["mcap"], 800);
}

#[test]
fn mutated_text_tables_fail_cleanly() {
    fuzz_bytes(&["csv", "txt"], 500);
    let files = fixtures(&["csv", "txt"]);
    let lines: Vec<String> = [
        "t,q",
        "0,0",
        "1;2",
        "1\t2",
        "# c",
        "nan,nan",
        "1e999,1",
        "\"a,b\",1",
        "\u{feff}t,q",
        "",
        ",",
        "t [s],q (deg)",
        "s,deg",
        "0\0,1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let strategy = (0..files.len(), proptest::collection::vec(edit(lines), 1..6));
    check(500, strategy, |(i, edits): (usize, Vec<Edit>)| {
        let (name, bytes) = &files[i];
        let text = String::from_utf8_lossy(bytes);
        parse(name, apply(&text, &edits).as_bytes())
    });
}

/// A cell of a random table.
fn cell() -> impl Strategy<Value = String> {
    let fixed: Vec<String> = [
        "0",
        "1",
        "-1",
        "0.5",
        "1,5",
        "1e3",
        "1e400",
        "nan",
        "inf",
        "-inf",
        "",
        " ",
        "t",
        "q",
        "qdot",
        "time [s]",
        "angle (deg)",
        "\"",
        "\"\"",
        "#",
        "%",
        "//",
        "°",
        "\u{feff}",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    prop_oneof![
        4 => proptest::sample::select(fixed),
        12 => (-1e6..1e6f64).prop_map(|v| format!("{v}")),
        1 => any::<String>().prop_map(|s| s.chars().take(6).collect()),
    ]
}

#[test]
fn random_text_tables_fail_cleanly() {
    let sep = proptest::sample::select(vec![",", ";", "\t", " ", "  ", "|"]);
    let end = proptest::sample::select(vec!["\n", "\r\n", "\r"]);
    // Mostly one width per table (a ragged row now and then), so that many tables get past
    // the sniffing.
    let rows = (1..6usize).prop_flat_map(|w| {
        let row = prop_oneof![
            9 => proptest::collection::vec(cell(), w..=w),
            1 => proptest::collection::vec(cell(), 1..7),
        ];
        proptest::collection::vec(row, 0..40)
    });
    let strategy = (sep, end, rows);
    check(
        1000,
        strategy,
        |(sep, end, rows): (&str, &str, Vec<Vec<String>>)| {
            let text: String = rows.iter().map(|r| r.join(sep) + end).collect();
            parse("random.csv", text.as_bytes())
        },
    );
}

#[test]
fn mutated_bag_folders_fail_cleanly() {
    let bag = recordings().join("free_swing_01_bag");
    let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    let mcap = std::fs::read(bag.join("free_swing_01_bag.mcap")).unwrap();
    let dir = root()
        .join("target")
        .join("fuzz-tmp")
        .join(format!("bag-{}", std::process::id()));
    let lines: Vec<String> = [
        "  - x.mcap",
        "  - ../free_swing_01.mcap",
        "storage_identifier: sqlite3",
        "  - free_swing_01_bag.mcap.zstd",
        "relative_file_paths: []",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let strategy = (
        proptest::collection::vec(edit(lines), 0..4),
        proptest::collection::vec(byte_edit(), 0..3),
    );
    check(
        100,
        strategy,
        |(edits, bytes): (Vec<Edit>, Vec<ByteEdit>)| {
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(dir.join("metadata.yaml"), apply(&meta, &edits)).unwrap();
            std::fs::write(
                dir.join("free_swing_01_bag.mcap"),
                apply_bytes(&mcap, &bytes),
            )
            .unwrap();
            // The bag has two joints: name one, so that the reader gets past the scan.
            let options = ReadOptions {
                joint: Some("pendulum".into()),
                ..ReadOptions::default()
            };
            outcome(data::read(&dir, &options))
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A million rows read in bounded time and memory (the issue's 10^6-row recording).
#[test]
fn a_million_rows_read() {
    let mut text = String::from("t,q\n");
    for i in 0..1_000_000 {
        let t = i as f64 * 1e-3;
        text.push_str(&format!("{t},{}\n", (t * 3.0).sin()));
    }
    let t0 = std::time::Instant::now();
    let r = data::parse("big.csv", text.as_bytes(), &ReadOptions::default()).unwrap();
    assert_eq!(r.channels()[0].len(), 1_000_000);
    assert!(t0.elapsed().as_secs_f64() < 30.0);
}
