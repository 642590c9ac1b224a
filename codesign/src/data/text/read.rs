//! Step 5 of the [text reader](super): every row from the data start read with the `csv` crate
//! (or split at whitespace) into columns; a cell that is not a finite number poisons only its
//! column.

use super::sniff::{Layout, Sniff, name_and_unit, number};
use super::{LastLine, Line, byte, is_comment, shorten, unquote};
use crate::data::{BadCell, Channel, DataError, Delimiter, Format, Locator, Recording};

struct Columns {
    values: Vec<Vec<f64>>,
    bad: Vec<Option<BadCell>>,
    lines: Vec<u32>,
    decimal_comma: bool,
}

impl Columns {
    fn new(k: usize) -> Self {
        Self {
            values: vec![Vec::new(); k],
            bad: vec![None; k],
            lines: Vec::new(),
            decimal_comma: false,
        }
    }

    fn push_cell(&mut self, j: usize, field: &[u8], comma_decimal: bool) {
        // The common case first: a plain finite number.
        if let Ok(v) = std::str::from_utf8(field.trim_ascii()).map(str::parse::<f64>)
            && let Ok(v) = v
            && v.is_finite()
        {
            self.values[j].push(v);
            return;
        }
        // A column already unusable (text, flags): its values are never read.
        if self.bad[j].is_some() {
            self.values[j].push(f64::NAN);
            return;
        }
        let row = self.lines.len();
        let text = String::from_utf8_lossy(field);
        let v = match number(&text, false) {
            Ok(Some(v)) => Ok(v),
            Ok(None) => Err("empty cell".to_string()),
            Err(()) => match number(&text, comma_decimal) {
                Ok(Some(v)) => {
                    self.decimal_comma = true;
                    Ok(v)
                }
                _ => Err(format!("'{}' is not a number", shorten(&text))),
            },
        };
        let v = match v {
            Ok(v) if !v.is_finite() => Err(format!("'{}' is not finite", shorten(&text))),
            other => other,
        };
        match v {
            Ok(v) => self.values[j].push(v),
            Err(problem) => {
                if self.bad[j].is_none() {
                    self.bad[j] = Some(BadCell { row, problem });
                }
                self.values[j].push(f64::NAN);
            }
        }
    }
}

pub(super) fn read_table(
    source: &str,
    text: &str,
    lines: &[Line<'_>],
    s: &Sniff,
    layout: &Layout,
    last_line: LastLine,
) -> Result<Recording, DataError> {
    let content: Vec<&Line<'_>> = lines.iter().filter(|l| !l.blank && !l.comment).collect();
    let k = s.fields;
    let first = content[layout.data_start];
    let body = &text[first.start..];
    let mut rows = Rows {
        cols: Columns::new(k),
        comments: lines[..lines.iter().position(|l| l.no == first.no).unwrap_or(0)]
            .iter()
            .filter(|l| l.comment)
            .count(),
        fields: k,
        of: if layout.header.is_some() {
            "header"
        } else {
            "first data row"
        },
        comma_decimal: s.delimiter != Delimiter::Comma,
        line0: first.no,
        last_line,
        truncated: None,
    };
    let reserve = body.len() / (first.text.len() + 1) + 16;
    rows.cols.values.iter_mut().for_each(|v| v.reserve(reserve));
    rows.cols.lines.reserve(reserve);
    match s.delimiter {
        Delimiter::Whitespace => rows.read_whitespace(body)?,
        d => rows.read_delimited(body, byte(d))?,
    }
    if rows.cols.lines.is_empty() {
        return Err(DataError::NoRows {
            line: layout.header.map(|h| content[h].no).unwrap_or(0),
        });
    }
    let names = channel_names(s, layout);
    let preamble_from = layout.header.unwrap_or(layout.data_start);
    let preamble: Vec<usize> = (0..preamble_from).map(|i| content[i].no).collect();
    let cols = rows.cols;
    let mut notes = table_notes(
        s.delimiter,
        cols.decimal_comma,
        rows.comments,
        &preamble,
        layout.header.map(|h| content[h].no),
    );
    if let Some((line, found)) = rows.truncated {
        notes.push(format!(
            "last line {line} dropped: truncated ({found} of {k} fields)"
        ));
    }
    let format = Format::Text {
        delimiter: s.delimiter,
        decimal_comma: cols.decimal_comma,
        header_line: layout.header.map(|h| content[h].no),
        units_line: layout.units.map(|u| content[u].no),
        preamble_lines: preamble.len(),
        comment_lines: rows.comments,
    };
    let channels = names
        .into_iter()
        .zip(cols.values)
        .zip(cols.bad)
        .map(|(((name, label, unit), values), bad)| Channel {
            name,
            label,
            unit,
            values,
            bad,
        })
        .collect();
    Ok(Recording::new(
        source,
        format,
        channels,
        Locator::Lines(cols.lines),
        notes,
    ))
}

/// The bulk reader's state: the columns so far and what every row must match.
struct Rows {
    cols: Columns,
    /// Comment lines seen (above the data and among it).
    comments: usize,
    /// Fields every row must have.
    fields: usize,
    /// What fixed the field count (for the ragged-row error).
    of: &'static str,
    comma_decimal: bool,
    /// Line number of the body's first line.
    line0: usize,
    /// What to do with a short last line.
    last_line: LastLine,
    /// A short row kept back: `(line, fields)`; dropped if it stays the last row.
    truncated: Option<(usize, usize)>,
}

impl Rows {
    fn ragged(&self, line: usize, found: usize) -> DataError {
        DataError::Ragged {
            line,
            expected: self.fields,
            found,
            of: self.of,
        }
    }

    /// A row with `found` fields on `line`: `Ok(true)` to read it, `Ok(false)` to hold it back
    /// as a possibly truncated last line, or the ragged-row error. A row after one held back
    /// makes that one's error.
    fn check_row(&mut self, line: usize, found: usize) -> Result<bool, DataError> {
        if let Some((l, n)) = self.truncated {
            return Err(self.ragged(l, n));
        }
        if found == self.fields {
            return Ok(true);
        }
        if found < self.fields && self.last_line == LastLine::DropTruncated {
            self.truncated = Some((line, found));
            return Ok(false);
        }
        Err(self.ragged(line, found))
    }

    /// Reads whitespace-separated rows.
    fn read_whitespace(&mut self, body: &str) -> Result<(), DataError> {
        let k = self.fields;
        for (i, raw) in body.split('\n').enumerate() {
            let t = raw.trim();
            if t.is_empty() {
                continue;
            }
            if is_comment(t) {
                self.comments += 1;
                continue;
            }
            let line = self.line0 + i;
            let n = t.split_ascii_whitespace().count();
            if !self.check_row(line, n)? {
                continue;
            }
            for (j, f) in t.split_ascii_whitespace().enumerate().take(k) {
                self.cols
                    .push_cell(j, unquote(f).as_bytes(), self.comma_decimal);
            }
            self.cols.lines.push(line as u32);
        }
        Ok(())
    }

    /// Reads rows separated by `delimiter` with the `csv` crate.
    fn read_delimited(&mut self, body: &str, delimiter: u8) -> Result<(), DataError> {
        let k = self.fields;
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(delimiter)
            .from_reader(body.as_bytes());
        let mut rec = csv::ByteRecord::new();
        let mut lines = LineCounter::new(body.as_bytes(), self.line0);
        loop {
            match r.read_byte_record(&mut rec) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    let line = lines.at(e.position().map(|p| p.byte() as usize).unwrap_or(0));
                    return Err(DataError::BadValue {
                        at: format!("line {line}"),
                        problem: format!("unreadable row ({e})"),
                    });
                }
            }
            let line = lines.at(rec.position().map(|p| p.byte() as usize).unwrap_or(0));
            let first_field = rec.get(0).unwrap_or(b"").trim_ascii();
            if rec.len() == 1 && first_field.is_empty() {
                continue;
            }
            if first_field.starts_with(b"#")
                || first_field.starts_with(b"%")
                || first_field.starts_with(b"//")
            {
                self.comments += 1;
                continue;
            }
            let mut n = rec.len();
            if n == k + 1 && rec.get(k).is_some_and(|f| f.trim_ascii().is_empty()) {
                n = k;
            }
            if !self.check_row(line, if n == k { k } else { rec.len() })? {
                continue;
            }
            for (j, f) in rec.iter().take(k).enumerate() {
                self.cols.push_cell(j, f, self.comma_decimal);
            }
            self.cols.lines.push(line as u32);
        }
        Ok(())
    }
}

/// Line numbers of byte offsets, read forwards. The csv crate's line counter does not count
/// skipped blank lines: count from the record's byte offset instead.
struct LineCounter<'a> {
    bytes: &'a [u8],
    scan: usize,
    line: usize,
}

impl<'a> LineCounter<'a> {
    fn new(bytes: &'a [u8], line0: usize) -> Self {
        Self {
            bytes,
            scan: 0,
            line: line0,
        }
    }

    /// The line of the record starting at `byte` (at or after the previous one).
    fn at(&mut self, byte: usize) -> usize {
        let bytes = self.bytes;
        let b = byte.clamp(self.scan, bytes.len());
        self.line += bytes[self.scan..b].iter().filter(|&&c| c == b'\n').count();
        self.scan = b;
        while self.scan < bytes.len() && matches!(bytes[self.scan], b'\n' | b'\r') {
            self.line += usize::from(bytes[self.scan] == b'\n');
            self.scan += 1;
        }
        self.line
    }
}

/// `(name, label, unit)` of every column: from the header (and units row), or by index.
fn channel_names(s: &Sniff, layout: &Layout) -> Vec<(String, Option<String>, Option<String>)> {
    let Some(h) = layout.header else {
        return (1..=s.fields)
            .map(|j| (j.to_string(), None, None))
            .collect();
    };
    s.split[h]
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let (name, mut unit) = name_and_unit(f);
            if let Some(u) = layout.units {
                let u = s.split[u][j].trim();
                let u = u
                    .trim_start_matches(['[', '('])
                    .trim_end_matches([']', ')'])
                    .trim();
                if !u.is_empty() {
                    unit = Some(u.to_string());
                }
            }
            let label = (name != *f).then(|| f.clone());
            let name = if name.is_empty() {
                (j + 1).to_string()
            } else {
                name
            };
            (name, label, unit)
        })
        .collect()
}

/// What the reader found, for [`Recording::notes`].
fn table_notes(
    delimiter: Delimiter,
    decimal_comma: bool,
    comments: usize,
    preamble: &[usize],
    header_line: Option<usize>,
) -> Vec<String> {
    let mut notes = vec![format!(
        "{}-separated{}",
        delimiter.name(),
        if decimal_comma {
            ", decimal commas"
        } else {
            ""
        }
    )];
    if comments > 0 {
        notes.push(format!("{comments} comment lines skipped"));
    }
    if !preamble.is_empty() {
        notes.push(format!(
            "{} title/preamble line{} skipped ({})",
            preamble.len(),
            if preamble.len() == 1 { "" } else { "s" },
            lines_list(preamble)
        ));
    }
    match header_line {
        Some(no) => notes.push(format!("header on line {no}")),
        None => notes.push("no header: columns by index".to_string()),
    }
    notes
}

fn lines_list(nos: &[usize]) -> String {
    match nos {
        [a] => format!("line {a}"),
        [a, .., b] if b - a + 1 == nos.len() => format!("lines {a}-{b}"),
        _ => format!(
            "lines {}",
            nos.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
