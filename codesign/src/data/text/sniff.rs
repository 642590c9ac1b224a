//! Steps 3-4 of the [text reader](super): the separator, the first run of data rows, and the
//! header, units row and preamble above it.

use super::{Delimiter, Line, RUN, split};

/// A cell as a number: `Ok(Some(v))`, `Ok(None)` for an empty cell, `Err(())` for text.
/// Decimal commas are accepted where `comma_decimal`.
pub(super) fn number(field: &str, comma_decimal: bool) -> Result<Option<f64>, ()> {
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

/// What a cell holds, for sniffing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cell {
    Num,
    Empty,
    Text,
}

fn cells(fields: &[String], comma_decimal: bool) -> Vec<Cell> {
    fields
        .iter()
        .map(|f| match number(f, comma_decimal) {
            Ok(Some(_)) => Cell::Num,
            Ok(None) => Cell::Empty,
            Err(()) => Cell::Text,
        })
        .collect()
}

/// A row's kind under a separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RowKind {
    /// Every field a number (or empty), at least one a number.
    Numeric,
    /// Some fields numbers, some text.
    Mixed,
    /// No numbers.
    Text,
}

fn kind_of(cells: &[Cell]) -> RowKind {
    let nums = cells.iter().filter(|c| **c == Cell::Num).count();
    let texts = cells.iter().filter(|c| **c == Cell::Text).count();
    match (nums, texts) {
        (0, _) => RowKind::Text,
        (_, 0) => RowKind::Numeric,
        _ => RowKind::Mixed,
    }
}

pub(super) fn row_kind(fields: &[String], comma_decimal: bool) -> RowKind {
    kind_of(&cells(fields, comma_decimal))
}

/// A run of data rows found under one separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Run {
    /// Content index of its first row.
    start: usize,
    /// Fields per row.
    fields: usize,
    /// Columns holding numbers (and no text) in the run.
    numeric: usize,
    /// Whether every cell of the run is a number or empty.
    pure: bool,
}

impl Run {
    /// The order of preference between separators: more numeric columns, then a run of
    /// numbers only, then more fields.
    fn rank(&self) -> (usize, bool, usize) {
        (self.numeric, self.pure, self.fields)
    }
}

/// Whether rows `rows` (their cells) form a run starting at content index `start`: the same
/// field count, a number in every row, and no column holding numbers in one row and text in
/// another. A run with text cells needs two numeric columns (a time and a value).
fn run_of(rows: &[Vec<Cell>], start: usize) -> Option<Run> {
    let k = rows.first()?.len();
    if rows.iter().any(|r| r.len() != k || !r.contains(&Cell::Num)) {
        return None;
    }
    let mut numeric = 0;
    let mut pure = true;
    for j in 0..k {
        let num = rows.iter().any(|r| r[j] == Cell::Num);
        let text = rows.iter().any(|r| r[j] == Cell::Text);
        if num && text {
            return None;
        }
        pure &= !text;
        numeric += usize::from(num);
    }
    (pure || numeric >= 2).then_some(Run {
        start,
        fields: k,
        numeric,
        pure,
    })
}

/// A short file's run (at most `RUN + 1` rows): the rows from `start` to the end, each with a
/// number; the first of them sets the field count (a later short row or bad cell is data,
/// and gets its error).
fn short_run(rows: &[Vec<Cell>], start: usize) -> Option<Run> {
    let first = rows.first()?;
    if rows.iter().any(|r| !r.contains(&Cell::Num)) {
        return None;
    }
    let numeric = first.iter().filter(|c| **c == Cell::Num).count();
    let pure = rows.iter().flatten().all(|c| *c != Cell::Text);
    (pure || numeric >= 2).then_some(Run {
        start,
        fields: first.len(),
        numeric,
        pure,
    })
}

/// What sniffing found: the separator and the run of data rows.
pub(super) struct Sniff {
    pub delimiter: Delimiter,
    pub fields: usize,
    /// Index into the content lines of the first row of the run.
    pub run_start: usize,
    /// Split content lines up to the run start (for the layout).
    pub split: Vec<Vec<String>>,
}

/// The separator's run: the first run of numbers only within `horizon` content lines, else the
/// first run with text columns; in a file of at most `RUN + 1` lines, rows to the end.
fn separator_run(
    content: &[&Line<'_>],
    d: Delimiter,
    horizon: usize,
) -> Option<(Run, Vec<Vec<String>>)> {
    let comma_decimal = d != Delimiter::Comma;
    let mut split_lines: Vec<Vec<String>> = Vec::new();
    let mut shapes: Vec<Vec<Cell>> = Vec::new();
    let mut mixed = None;
    let mut found = None;
    for (i, l) in content.iter().enumerate().take(horizon) {
        let f = split(l.text, d);
        shapes.push(cells(&f, comma_decimal));
        split_lines.push(f);
        // Is the row RUN back the start of a run?
        if i >= RUN
            && let Some(run) = run_of(&shapes[i - RUN..=i], i - RUN)
        {
            if run.pure {
                found = Some(run);
                break;
            }
            mixed = mixed.or(Some(run));
        }
    }
    // Short files: a run to the end.
    if found.is_none() && mixed.is_none() && content.len() <= RUN + 1 {
        found = (0..shapes.len()).find_map(|s| short_run(&shapes[s..], s));
    }
    let run = found.or(mixed)?;
    split_lines.truncate(run.start + 1);
    Some((run, split_lines))
}

/// Finds the separator and the first run of `RUN + 1` data rows (see the [module docs](super)).
pub(super) fn sniff(content: &[&Line<'_>]) -> Option<Sniff> {
    let mut best: Option<(Run, Delimiter, Vec<Vec<String>>)> = None;
    for d in [
        Delimiter::Tab,
        Delimiter::Semicolon,
        Delimiter::Comma,
        Delimiter::Whitespace,
    ] {
        // Once one separator has a run of numbers, the others need not look much further.
        let horizon = match &best {
            Some((b, ..)) if b.pure => (b.start + RUN + 8).min(content.len()),
            _ => content.len(),
        };
        let Some((run, split)) = separator_run(content, d, horizon) else {
            continue;
        };
        if best.as_ref().is_none_or(|(b, ..)| run.rank() > b.rank()) {
            best = Some((run, d, split));
        }
    }
    best.map(|(run, delimiter, split)| Sniff {
        delimiter,
        fields: run.fields,
        run_start: run.start,
        split,
    })
}

/// Where the header, the units row and the data are.
pub(super) struct Layout {
    /// Content index of the header row.
    pub header: Option<usize>,
    /// Content index of the units row.
    pub units: Option<usize>,
    /// Content index of the first data row.
    pub data_start: usize,
}

/// Walks back from the run over rows that hold numbers (rows with a bad cell or a wrong field
/// count are data, and get their error): the first row without numbers is the header if it
/// has as many fields, with a units row under a row of names.
pub(super) fn layout(s: &Sniff) -> Layout {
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
pub(super) fn name_and_unit(field: &str) -> (String, Option<String>) {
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
