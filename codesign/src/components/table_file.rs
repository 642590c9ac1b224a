//! The CSV file of a table law.
//!
//! Format: lines starting with `#` and blank lines are ignored; the first other line is a
//! header naming the columns `q` and `force`, and optionally `qd` (comma- or tab-separated, any
//! order, names may be quoted); every further line is one row of numbers.
//! - Without `qd`: a curve `F(q)`, rows strictly increasing in `q`, at least 2.
//! - With `qd`: a surface on a full grid, rows grouped by `q` (non-decreasing), each group
//!   listing the same `qd` values, strictly increasing; at least 2 of each.
//!
//! Every cell must be a finite number; errors name the line.

use std::path::Path;

use crate::component_law::{ForceTable, TableExtrapolation};

/// A table file error: `line` is 1-based, `None` for the file as a whole.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TableFileError {
    pub line: Option<usize>,
    pub message: String,
}

fn at(line: usize, message: impl Into<String>) -> TableFileError {
    TableFileError {
        line: Some(line),
        message: message.into(),
    }
}

fn whole(message: impl Into<String>) -> TableFileError {
    TableFileError {
        line: None,
        message: message.into(),
    }
}

/// Column positions of the header.
struct Columns {
    q: usize,
    qd: Option<usize>,
    force: usize,
    n: usize,
    sep: char,
}

/// One data row: `(line, q, qd, force)`.
type Row = (usize, f64, f64, f64);

/// Reads and validates a table file.
pub(super) fn load(path: &Path, ext: TableExtrapolation) -> Result<ForceTable, TableFileError> {
    let bytes = crate::input::read(path, crate::input::MAX_TEXT_BYTES)
        .map_err(|e| whole(format!("cannot read the table: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        whole(format!(
            "not a UTF-8 text file (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse(&text, ext)
}

/// Parses a table file's text.
pub(super) fn parse(text: &str, ext: TableExtrapolation) -> Result<ForceTable, TableFileError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err(whole(
            "the table is empty: expected a header naming the columns q and force (and optionally qd)",
        ));
    };
    let cols = header_columns(hline, header)?;
    let mut rows: Vec<Row> = Vec::new();
    for (line, l) in lines {
        rows.push(row(&cols, line, l)?);
    }
    match cols.qd {
        None => curve(&rows, ext),
        Some(_) => surface(&rows, ext),
    }
}

fn header_columns(line: usize, header: &str) -> Result<Columns, TableFileError> {
    let sep = if header.contains(',') { ',' } else { '\t' };
    let names: Vec<String> = header
        .split(sep)
        .map(|s| s.trim().trim_matches('"').trim().to_string())
        .collect();
    let find = |n: &str| names.iter().position(|c| c == n);
    for (i, n) in names.iter().enumerate() {
        if !["q", "qd", "force"].contains(&n.as_str()) {
            return Err(at(
                line,
                format!("unknown column {n:?}: the columns are q, force and optionally qd"),
            ));
        }
        if names[..i].contains(n) {
            return Err(at(line, format!("column {n:?} appears twice")));
        }
    }
    let (Some(q), Some(force)) = (find("q"), find("force")) else {
        return Err(at(
            line,
            format!("the header {header:?} must name the columns q and force (and optionally qd)"),
        ));
    };
    Ok(Columns {
        q,
        qd: find("qd"),
        force,
        n: names.len(),
        sep,
    })
}

fn row(cols: &Columns, line: usize, text: &str) -> Result<Row, TableFileError> {
    let cells: Vec<&str> = text.split(cols.sep).map(str::trim).collect();
    if cells.len() != cols.n {
        return Err(at(
            line,
            format!("expected {} values, found {}", cols.n, cells.len()),
        ));
    }
    let cell = |i: usize, name: &str| -> Result<f64, TableFileError> {
        let s = cells[i].trim_matches('"');
        let v: f64 = s
            .parse()
            .map_err(|_| at(line, format!("{name}: {s:?} is not a number")))?;
        if !v.is_finite() {
            return Err(at(line, format!("{name}: {s} is not finite")));
        }
        Ok(v)
    };
    let qd = match cols.qd {
        Some(i) => cell(i, "qd")?,
        None => 0.0,
    };
    Ok((line, cell(cols.q, "q")?, qd, cell(cols.force, "force")?))
}

fn curve(rows: &[Row], ext: TableExtrapolation) -> Result<ForceTable, TableFileError> {
    if rows.len() < 2 {
        return Err(whole(format!(
            "a table needs at least 2 rows, found {}",
            rows.len()
        )));
    }
    for w in rows.windows(2) {
        let ((l0, q0, ..), (l1, q1, ..)) = (w[0], w[1]);
        if q1 <= q0 {
            return Err(at(
                l1,
                format!(
                    "q = {q1} is not greater than q = {q0} on line {l0}: the table must be strictly increasing in q"
                ),
            ));
        }
    }
    let q = rows.iter().map(|r| r.1).collect();
    let f = rows.iter().map(|r| r.3).collect();
    ForceTable::curve(q, f, ext).map_err(|e| whole(e.to_string()))
}

fn surface(rows: &[Row], ext: TableExtrapolation) -> Result<ForceTable, TableFileError> {
    // group by q, in file order
    let mut groups: Vec<Vec<Row>> = Vec::new();
    for &r in rows {
        match groups.last_mut() {
            Some(g) if g[0].1 == r.1 => g.push(r),
            Some(g) if r.1 < g[0].1 => {
                return Err(at(
                    r.0,
                    format!(
                        "q = {} is less than q = {} on line {}: group the rows by q, increasing",
                        r.1, g[0].1, g[0].0
                    ),
                ));
            }
            _ => groups.push(vec![r]),
        }
    }
    let Some(first) = groups.first() else {
        return Err(whole(
            "a rate-dependent table needs at least 2 values of q, found 0",
        ));
    };
    let qd: Vec<f64> = first.iter().map(|r| r.2).collect();
    for g in &groups {
        for (k, r) in g.iter().enumerate() {
            if k > 0 && r.2 <= g[k - 1].2 {
                return Err(at(
                    r.0,
                    format!(
                        "qd = {} is not greater than qd = {} on line {}: within each q, qd must be strictly increasing",
                        r.2,
                        g[k - 1].2,
                        g[k - 1].0
                    ),
                ));
            }
            if k >= qd.len() || r.2 != qd[k] {
                return Err(at(
                    r.0,
                    format!(
                        "the rows for q = {} do not list the same qd values as those for q = {} (the table must be a full grid)",
                        r.1, groups[0][0].1
                    ),
                ));
            }
        }
        if g.len() != qd.len() {
            let last = g[g.len() - 1];
            return Err(at(
                last.0,
                format!(
                    "q = {} has {} qd values, the first q has {}: the table must be a full grid",
                    last.1,
                    g.len(),
                    qd.len()
                ),
            ));
        }
    }
    if groups.len() < 2 {
        return Err(whole(format!(
            "a rate-dependent table needs at least 2 values of q, found {}",
            groups.len()
        )));
    }
    if qd.len() < 2 {
        return Err(whole(format!(
            "a rate-dependent table needs at least 2 values of qd per q, found {}",
            qd.len()
        )));
    }
    let q = groups.iter().map(|g| g[0].1).collect();
    let f = groups.iter().flatten().map(|r| r.3).collect();
    ForceTable::surface(q, qd, f, ext).map_err(|e| whole(e.to_string()))
}
