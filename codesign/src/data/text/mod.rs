//! Delimited text tables: the separator, the header and the start of the data are sniffed.
//!
//! 1. Bytes: NUL bytes mean binary (an error); a UTF-8 byte-order mark is dropped; text that is
//!    not UTF-8 is read as Latin-1 (Windows exports with `°`); `\r\n` and lone `\r` line ends.
//! 2. Blank lines and comment lines (starting with `#`, `%` or `//`) are skipped anywhere.
//! 3. For each separator (tab, `;`, `,`, whitespace) the first run of four rows with the same
//!    field count and a number in each is found (`sniff`): a run of numbers only, or else
//!    a run where some columns hold text (`False`, `idle:sp:-0.5:Q:0.0`: a logger's flags and
//!    states) and at least two hold numbers, no column holding both. The separator whose run
//!    has the most numeric columns wins, then a run of numbers only, then the most fields
//!    (ties in that order). Decimal commas are accepted with every separator but `,`.
//! 4. Walking back from that run over rows that hold numbers (rows with a bad cell or a wrong
//!    field count are data, and get their error), the first row without numbers is the header
//!    if it has as many fields; above it, a row of names over a row of units (`s`, `[deg]`)
//!    is read as header and units. Anything above is preamble (title lines).
//! 5. The rows from there on are read with the `csv` crate (quoted fields, trimming); every
//!    row must have the header's field count (a trailing separator is allowed), except that a
//!    last line with fewer fields (a logger stopped mid-line) is dropped with a note
//!    ([`LastLine`]). A cell that is not a finite number poisons only its column: the error
//!    names its line and column when that column is used, so text columns may hold anything
//!    as long as they are not selected.
//!
//! Header fields with units in brackets, `Time ( s )` or `angle [deg]`, give the name `Time`
//! and the unit `s`; both the name and the full text select the column.

use std::borrow::Cow;

use super::{DataError, Delimiter, Recording};

mod read;
mod sniff;
#[cfg(test)]
mod tests;

/// Rows that must follow a numeric row for it to start the data.
const RUN: usize = 3;
/// Non-blank lines examined while sniffing.
const SNIFF_LINES: usize = 2000;

/// What the reader does with a last line that has fewer fields than the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LastLine {
    /// Drop it, with a note: a logger killed mid-write leaves such a line (recordings).
    #[default]
    DropTruncated,
    /// An error like any other short row (tables, where every row counts).
    Strict,
}

/// Options of [`parse_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TextOptions {
    /// A short last line.
    pub last_line: LastLine,
}

/// Parses a text table (see the [module docs](self)) with the default [`TextOptions`].
pub fn parse(source: &str, bytes: &[u8]) -> Result<Recording, DataError> {
    parse_with(source, bytes, &TextOptions::default())
}

/// Parses a text table (see the [module docs](self)).
pub fn parse_with(
    source: &str,
    bytes: &[u8],
    options: &TextOptions,
) -> Result<Recording, DataError> {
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
    let sniff = sniff::sniff(&content).ok_or_else(|| DataError::NoNumbers {
        first: shorten(content[0].text),
    })?;
    let layout = sniff::layout(&sniff);
    read::read_table(source, &text, &lines, &sniff, &layout, options.last_line)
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
