//! Delimited text tables: the separator, the header and the start of the data are sniffed.
//!
//! 1. Bytes: NUL bytes mean binary (an error); a UTF-8 byte-order mark is dropped; text that is
//!    not UTF-8 is read as Latin-1 (Windows exports with `°`); `\r\n` and lone `\r` line ends.
//! 2. Blank lines and comment lines (starting with `#`, `%` or `//`) are skipped anywhere.
//! 3. For each separator (tab, `;`, `,`, whitespace) the first run of four numeric rows with
//!    the same field count is found; the separator giving the most fields wins (ties in that
//!    order). Decimal commas are accepted with every separator but `,`.
//! 4. Walking back from that run over rows that hold numbers (rows with a bad cell or a wrong
//!    field count are data, and get their error), the first row without numbers is the header
//!    if it has as many fields; above it, a row of names over a row of units (`s`, `[deg]`)
//!    is read as header and units. Anything above is preamble (title lines).
//! 5. The rows from there on are read with the `csv` crate (quoted fields, trimming); every
//!    row must have the header's field count (a trailing separator is allowed). A cell that is
//!    not a finite number poisons only its column: the error names its line and column when
//!    that column is used.
//!
//! Header fields with units in brackets, `Time ( s )` or `angle [deg]`, give the name `Time`
//! and the unit `s`; both the name and the full text select the column.

use std::borrow::Cow;

use super::{BadCell, Channel, DataError, Delimiter, Format, Locator, Recording};

/// Rows that must follow a numeric row for it to start the data.
const RUN: usize = 3;
/// Non-blank lines examined while sniffing.
const SNIFF_LINES: usize = 2000;

/// Parses a text table (see the [module docs](self)).
pub fn parse(source: &str, bytes: &[u8]) -> Result<Recording, DataError> {
    let text = decode(bytes)?;
    let text: Cow<'_, str> = if !text.contains('\n') && text.contains('\r') {
        Cow::Owned(text.replace('\r', "\n"))
    } else {
        text
    };
    let lines = index_lines(&text);
    let content: Vec<&Line<'_>> = lines
        .iter()
        .filter(|l| !l.blank && !l.comment)
        .take(SNIFF_LINES)
        .collect();
    if content.is_empty() {
        return Err(DataError::Empty);
    }
    let sniff = sniff(&content).ok_or_else(|| DataError::NoNumbers {
        first: shorten(content[0].text),
    })?;
    let layout = layout(&sniff);
    read_table(source, &text, &lines, &sniff, &layout)
}

fn decode(bytes: &[u8]) -> Result<Cow<'_, str>, DataError> {
    if let Some(offset) = bytes.iter().position(|&b| b == 0) {
        return Err(DataError::NotText { offset });
    }
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(Cow::Borrowed(s)),
        Err(_) => Ok(Cow::Owned(bytes.iter().map(|&b| b as char).collect())),
    }
}

/// A cell or line for a one-line message: trimmed, at most 60 characters, control characters
/// (a line break inside a quoted cell) escaped.
fn shorten(s: &str) -> String {
    let s = s.trim();
    let mut out: String = s
        .chars()
        .take(60)
        .flat_map(|c| {
            let esc: Vec<char> = if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            esc
        })
        .collect();
    if s.chars().count() > 60 {
        out.push_str("...");
    }
    out
}

struct Line<'a> {
    /// 1-based line number.
    no: usize,
    /// Byte offset of the line start.
    start: usize,
    text: &'a str,
    blank: bool,
    comment: bool,
}

fn is_comment(t: &str) -> bool {
    let t = t.trim_start();
    t.starts_with('#') || t.starts_with('%') || t.starts_with("//")
}

fn index_lines(text: &str) -> Vec<Line<'_>> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut non_blank = 0;
    for (i, raw) in text.split('\n').enumerate() {
        let t = raw.strip_suffix('\r').unwrap_or(raw);
        out.push(Line {
            no: i + 1,
            start,
            text: t,
            blank: t.trim().is_empty(),
            comment: is_comment(t),
        });
        start += raw.len() + 1;
        non_blank += usize::from(!t.trim().is_empty());
        // Only the head is needed for sniffing; the bulk reader counts the rest itself.
        if non_blank > SNIFF_LINES {
            break;
        }
    }
    out
}

/// Splits one line into trimmed, unquoted fields (`"a, b"` is one field, `""` a quote).
fn split(line: &str, d: Delimiter) -> Vec<String> {
    if d == Delimiter::Whitespace {
        return line
            .split_ascii_whitespace()
            .map(|f| unquote(f).to_string())
            .collect();
    }
    let sep = byte(d) as char;
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars
            .peek()
            .is_some_and(|c| *c == ' ' || (*c == '\t' && sep != '\t'))
        {
            chars.next();
        }
        let mut f = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            while let Some(c) = chars.next() {
                if c == '"' {
                    if chars.peek() == Some(&'"') {
                        chars.next();
                        f.push('"');
                    } else {
                        break;
                    }
                } else {
                    f.push(c);
                }
            }
        }
        let mut ended = true;
        for c in chars.by_ref() {
            if c == sep {
                ended = false;
                break;
            }
            f.push(c);
        }
        fields.push(f.trim().to_string());
        if ended {
            return fields;
        }
    }
}

fn unquote(s: &str) -> &str {
    let s = s.trim();
    if s.len() >= 2 && s.starts_with('"') && s.ends_with('"') {
        &s[1..s.len() - 1]
    } else {
        s
    }
}

fn byte(d: Delimiter) -> u8 {
    match d {
        Delimiter::Comma => b',',
        Delimiter::Semicolon => b';',
        Delimiter::Tab => b'\t',
        Delimiter::Whitespace => b' ',
    }
}

/// A cell as a number: `Ok(Some(v))`, `Ok(None)` for an empty cell, `Err(())` for text.
/// Decimal commas are accepted where `comma_decimal`.
fn number(field: &str, comma_decimal: bool) -> Result<Option<f64>, ()> {
    let f = field.trim();
    if f.is_empty() {
        return Ok(None);
    }
    if let Ok(v) = f.parse::<f64>() {
        return Ok(Some(v));
    }
    if comma_decimal && let Some(i) = f.find(',') {
        let b = f.as_bytes();
        let digits_around = i > 0
            && b[i - 1].is_ascii_digit()
            && b.get(i + 1).is_some_and(u8::is_ascii_digit)
            && !f[i + 1..].contains([',', '.']);
        if digits_around {
            return f.replace(',', ".").parse::<f64>().map(Some).map_err(|_| ());
        }
    }
    Err(())
}

/// A row's kind under a separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RowKind {
    /// Every field a number (or empty), at least one a number.
    Numeric,
    /// Some fields numbers, some text.
    Mixed,
    /// No numbers.
    Text,
}

fn row_kind(fields: &[String], comma_decimal: bool) -> RowKind {
    let (mut nums, mut texts) = (0, 0);
    for f in fields {
        match number(f, comma_decimal) {
            Ok(Some(_)) => nums += 1,
            Ok(None) => {}
            Err(()) => texts += 1,
        }
    }
    match (nums, texts) {
        (0, _) => RowKind::Text,
        (_, 0) => RowKind::Numeric,
        _ => RowKind::Mixed,
    }
}

struct Sniff {
    delimiter: Delimiter,
    fields: usize,
    /// Index into the content lines of the first row of the numeric run.
    run_start: usize,
    /// Split content lines up to the run start (for the layout).
    split: Vec<Vec<String>>,
}

fn sniff(content: &[&Line<'_>]) -> Option<Sniff> {
    let mut best: Option<Sniff> = None;
    for d in [
        Delimiter::Tab,
        Delimiter::Semicolon,
        Delimiter::Comma,
        Delimiter::Whitespace,
    ] {
        let comma_decimal = d != Delimiter::Comma;
        let mut split_lines: Vec<Vec<String>> = Vec::new();
        let mut kinds: Vec<RowKind> = Vec::new();
        let mut found = None;
        // Once one separator has a run, the others need not look much further.
        let horizon = best.as_ref().map_or(content.len(), |b| {
            (b.run_start + RUN + 8).min(content.len())
        });
        for (i, l) in content.iter().enumerate().take(horizon) {
            let f = split(l.text, d);
            kinds.push(row_kind(&f, comma_decimal));
            split_lines.push(f);
            // Is the row RUN back the start of a run?
            if i >= RUN {
                let s = i - RUN;
                let k = split_lines[s].len();
                if (s..=i).all(|j| kinds[j] == RowKind::Numeric && split_lines[j].len() == k) {
                    found = Some(s);
                    break;
                }
            }
        }
        // Short files: a run to the end.
        if found.is_none() && content.len() <= RUN + 1 {
            found = (0..content.len()).find(|&s| {
                let k = split_lines[s].len();
                (s..content.len())
                    .all(|j| kinds[j] == RowKind::Numeric && split_lines[j].len() == k)
            });
        }
        let Some(s) = found else { continue };
        let k = split_lines[s].len();
        if best.as_ref().is_none_or(|b| k > b.fields) {
            split_lines.truncate(s + 1);
            best = Some(Sniff {
                delimiter: d,
                fields: k,
                run_start: s,
                split: split_lines,
            });
        }
    }
    best
}

struct Layout {
    /// Content index of the header row.
    header: Option<usize>,
    /// Content index of the units row.
    units: Option<usize>,
    /// Content index of the first data row.
    data_start: usize,
}

fn layout(s: &Sniff) -> Layout {
    let comma_decimal = s.delimiter != Delimiter::Comma;
    let mut data_start = s.run_start;
    let mut header = None;
    let mut j = s.run_start;
    while j > 0 {
        j -= 1;
        match row_kind(&s.split[j], comma_decimal) {
            RowKind::Numeric | RowKind::Mixed => data_start = j,
            RowKind::Text => {
                if s.split[j].len() == s.fields {
                    header = Some(j);
                }
                break;
            }
        }
    }
    let mut units = None;
    if let Some(h) = header
        && h > 0
        && s.split[h - 1].len() == s.fields
        && row_kind(&s.split[h - 1], comma_decimal) == RowKind::Text
        && s.split[h].iter().all(|f| is_unit(f))
        && !s.split[h - 1].iter().all(|f| is_unit(f))
    {
        units = Some(h);
        header = Some(h - 1);
    }
    Layout {
        header,
        units,
        data_start,
    }
}

/// Whether a header field looks like a unit (for a units row under the names).
fn is_unit(f: &str) -> bool {
    let f = f.trim();
    let f = f
        .strip_prefix('[')
        .and_then(|g| g.strip_suffix(']'))
        .or_else(|| f.strip_prefix('(').and_then(|g| g.strip_suffix(')')))
        .unwrap_or(f)
        .trim();
    const UNITS: &[&str] = &[
        "", "-", "1", "%", "s", "ms", "us", "µs", "min", "h", "rad", "deg", "°", "degree",
        "degrees", "m", "mm", "cm", "rad/s", "deg/s", "°/s", "rad/s^2", "rad/s2", "m/s", "mm/s",
        "m/s^2", "m/s2", "v", "mv", "a", "ma", "n", "nm", "n m", "n·m", "hz", "rpm", "counts",
        "count", "ticks", "g", "kg", "w",
    ];
    UNITS.contains(&f.to_lowercase().as_str())
}

/// Splits a header field into a name and a unit in brackets at its end.
fn name_and_unit(field: &str) -> (String, Option<String>) {
    let f = field.trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(body) = f.strip_suffix(close)
            && let Some(i) = body.rfind(open)
        {
            let name = body[..i].trim();
            let unit = body[i + 1..].trim();
            if !name.is_empty() && !unit.is_empty() {
                return (name.to_string(), Some(unit.to_string()));
            }
        }
    }
    (f.to_string(), None)
}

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

fn read_table(
    source: &str,
    text: &str,
    lines: &[Line<'_>],
    s: &Sniff,
    layout: &Layout,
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
    let notes = table_notes(
        s.delimiter,
        cols.decimal_comma,
        rows.comments,
        &preamble,
        layout.header.map(|h| content[h].no),
    );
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
            let mut n = 0;
            for f in t.split_ascii_whitespace() {
                if n < k {
                    self.cols
                        .push_cell(n, unquote(f).as_bytes(), self.comma_decimal);
                }
                n += 1;
            }
            if n != k {
                return Err(self.ragged(line, n));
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
            if n != k {
                return Err(self.ragged(line, rec.len()));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{ColumnRef, Selection};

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
}
