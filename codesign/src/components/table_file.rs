//! The CSV file of a table law, read through the recordings' text reader
//! ([`crate::data::text`]), so that it takes what a spreadsheet or a logger writes: a UTF-8
//! byte-order mark, `,`, `;`, tab or whitespace separators, decimal commas (with `;`, tab or
//! whitespace), CRLF, comment lines (`#`, `%`, `//`) and blank lines anywhere, title lines
//! above the header, units in the header (`q [rad]`, `force (N m)`) or in a row under it.
//!
//! The header names the columns `q` and `force`, and optionally `qd` (any order, names may be
//! quoted); every further row is one row of numbers.
//! - Without `qd`: a curve `F(q)`, rows strictly increasing in `q`, at least 2.
//! - With `qd`: a surface on a full grid, rows grouped by `q` (non-decreasing), each group
//!   listing the same `qd` values, strictly increasing; at least 2 of each.
//!
//! Every cell must be a finite number and every row complete; units, where the file gives
//! them, must be the law's SI units (`q` in rad or m, `qd` in rad/s or m/s, `force` in N m or
//! N). Errors name the line.

use std::path::Path;

use crate::component_law::{ForceTable, TableExtrapolation};
use crate::data::text::{LastLine, TextOptions};
use crate::data::{DataError, Format, Recording};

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

/// Channel positions of the header's columns.
struct Columns {
    q: usize,
    qd: Option<usize>,
    force: usize,
}

/// One data row: `(line, q, qd, force)`.
type Row = (usize, f64, f64, f64);

const EXPECTED: &str = "expected a header naming the columns q and force (and optionally qd)";

/// Reads and validates a table file.
pub(super) fn load(path: &Path, ext: TableExtrapolation) -> Result<ForceTable, TableFileError> {
    let bytes = crate::input::read(path, crate::input::MAX_TEXT_BYTES)
        .map_err(|e| whole(format!("cannot read the table: {e}")))?;
    parse_bytes(&path.display().to_string(), &bytes, ext)
}

/// Parses a table file's text.
#[cfg(test)]
pub(super) fn parse(text: &str, ext: TableExtrapolation) -> Result<ForceTable, TableFileError> {
    parse_bytes("table", text.as_bytes(), ext)
}

/// Parses a table file's bytes (`source` names it).
pub(super) fn parse_bytes(
    source: &str,
    bytes: &[u8],
    ext: TableExtrapolation,
) -> Result<ForceTable, TableFileError> {
    // every row of a law counts: a short last line is an error, not a truncated log
    let options = TextOptions {
        last_line: LastLine::Strict,
    };
    let rec = crate::data::text::parse_with(source, bytes, &options).map_err(data_error)?;
    let cols = columns(&rec)?;
    let rows = rows(&rec, &cols)?;
    match cols.qd {
        None => curve(&rows, ext),
        Some(_) => surface(&rows, ext),
    }
}

fn data_error(e: DataError) -> TableFileError {
    match e {
        DataError::Empty => whole(format!("the table is empty: {EXPECTED}")),
        DataError::Ragged {
            line,
            expected,
            found,
            ..
        } => at(line, format!("expected {expected} values, found {found}")),
        DataError::NoRows { line } if line > 0 => at(line, "no rows of numbers after the header"),
        other => whole(other.to_string()),
    }
}

/// Whether `unit` (as the file writes it) is the SI unit of column `name`.
fn si_unit(name: &str, unit: &str) -> bool {
    let u = unit.trim().to_lowercase().replace(['·', '*', '.'], " ");
    let u = u.split_whitespace().collect::<Vec<_>>().join(" ");
    match name {
        "q" => matches!(u.as_str(), "rad" | "m"),
        "qd" => matches!(u.as_str(), "rad/s" | "m/s"),
        _ => matches!(u.as_str(), "n" | "n m" | "nm"),
    }
}

/// The header's columns: `q`, `force` and optionally `qd`, nothing else, units SI.
fn columns(rec: &Recording) -> Result<Columns, TableFileError> {
    let Format::Text {
        header_line: Some(line),
        ..
    } = rec.format()
    else {
        return Err(whole(format!("no header line: {EXPECTED}")));
    };
    let line = *line;
    let names: Vec<&str> = rec.channels().iter().map(|c| c.name.as_str()).collect();
    for (i, n) in names.iter().enumerate() {
        if !["q", "qd", "force"].contains(n) {
            return Err(at(
                line,
                format!("unknown column {n:?}: the columns are q, force and optionally qd"),
            ));
        }
        if names[..i].contains(n) {
            return Err(at(line, format!("column {n:?} appears twice")));
        }
        if let Some(u) = &rec.channels()[i].unit
            && !si_unit(n, u)
        {
            return Err(at(
                line,
                format!(
                    "column {n:?} is in {u:?}: a table law takes q in rad (or m), qd in rad/s \
                     (or m/s) and force in N m (or N)"
                ),
            ));
        }
    }
    let find = |n: &str| names.iter().position(|c| *c == n);
    let (Some(q), Some(force)) = (find("q"), find("force")) else {
        return Err(at(
            line,
            format!(
                "the header names {} but must name the columns q and force (and optionally qd)",
                names.join(", ")
            ),
        ));
    };
    Ok(Columns {
        q,
        qd: find("qd"),
        force,
    })
}

/// Every row as `(line, q, qd, force)`; the first unusable cell (in file order) is an error
/// naming its line and column.
fn rows(rec: &Recording, cols: &Columns) -> Result<Vec<Row>, TableFileError> {
    let used: Vec<usize> = [Some(cols.q), cols.qd, Some(cols.force)]
        .into_iter()
        .flatten()
        .collect();
    let first_bad = used
        .iter()
        .filter_map(|&ch| rec.bad_cell(ch).map(|(row, why)| (row, ch, why)))
        .min_by_key(|&(row, ch, _)| (row, ch));
    let line = |row: usize| rec.row_line(row).unwrap_or(0);
    if let Some((row, ch, why)) = first_bad {
        let name = &rec.channels()[ch].name;
        return Err(at(line(row), format!("{name}: {why}")));
    }
    let values = |ch: usize| rec.values(ch).map_err(|e| whole(e.to_string()));
    let q = values(cols.q)?;
    let force = values(cols.force)?;
    let qd = match cols.qd {
        Some(ch) => Some(values(ch)?),
        None => None,
    };
    Ok((0..q.len())
        .map(|r| (line(r), q[r], qd.map_or(0.0, |v| v[r]), force[r]))
        .collect())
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
