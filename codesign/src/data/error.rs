//! [`DataError`]: why a recording cannot be read or a channel used.

/// Why a recording cannot be read, a channel selected or a series prepared. Every variant names
/// where in the file the problem is (a line, a byte, a variable, a message); the caller adds the
/// file's name. Lines are 1-based file lines; rows and elements are 1-based.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// The file or folder cannot be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// Binary data that is no format we read.
    #[error(
        "not a CSV or other text table, nor a MATLAB or MCAP file: binary data at byte {offset}"
    )]
    NotText {
        /// Byte offset of the first non-text byte.
        offset: usize,
    },
    /// A text file with nothing in it but blank or comment lines.
    #[error("the file is empty: no header and no data rows")]
    Empty,
    /// A text file with no block of numeric rows.
    #[error(
        "no rows of numbers found (tried comma, semicolon, tab and whitespace separators; first line: '{first}')"
    )]
    NoNumbers {
        /// The first non-blank line, shortened.
        first: String,
    },
    /// A header with no data rows after it.
    #[error("no data rows after the header on line {line}")]
    NoRows {
        /// The header's line.
        line: usize,
    },
    /// A row has the wrong number of fields.
    #[error("line {line}: {found} fields, the {of} has {expected}")]
    Ragged {
        /// File line.
        line: usize,
        /// Fields in the header (or first data row).
        expected: usize,
        /// Fields in this row.
        found: usize,
        /// "header" or "first data row".
        of: &'static str,
    },
    /// A value that cannot be used (not a number, not finite, empty).
    #[error("{at}: {problem}")]
    BadValue {
        /// Where: "line 17, column 'q'", "variable 'q', element 3", "message 5 on /joint_states".
        at: String,
        /// What is wrong, with the text as found.
        problem: String,
    },
    /// A requested channel (column, variable) is absent.
    #[error("no {kind} '{name}' ({kind}s: {available})")]
    MissingChannel {
        /// "column", "variable" or "channel".
        kind: &'static str,
        /// The requested name or index.
        name: String,
        /// What there is, comma-separated.
        available: String,
    },
    /// No position channel named `q`, and several numeric channels it could be.
    #[error(
        "no {kind} 'q', and several numeric {kind}s besides the time '{time}': {candidates}; choose the position with {}",
        crate::options::Field::Q
    )]
    WhichPosition {
        /// "column", "variable" or "channel".
        kind: &'static str,
        /// The time channel's name.
        time: String,
        /// The numeric channels, comma-separated.
        candidates: String,
    },
    /// A name that matches several channels.
    #[error("{kind} '{name}' is ambiguous: it matches {kind}s {positions}; give its 1-based index")]
    AmbiguousChannel {
        /// "column", "variable" or "channel".
        kind: &'static str,
        /// The requested name.
        name: String,
        /// The matching 1-based positions.
        positions: String,
    },
    /// Two selected channels of different lengths.
    #[error("{kind} '{a}' has {na} values, '{b}' has {nb}")]
    LengthMismatch {
        /// "column", "variable" or "channel".
        kind: &'static str,
        /// First name.
        a: String,
        /// Its length.
        na: usize,
        /// Second name.
        b: String,
        /// Its length.
        nb: usize,
    },
    /// A time channel that goes back.
    #[error("{at}: time {value} does not increase (previous {previous})")]
    TimeNotIncreasing {
        /// Where ("line 32, column 't'").
        at: String,
        /// The value.
        value: f64,
        /// The value before it.
        previous: f64,
    },
    /// A malformed binary file (MATLAB, MCAP, CDR).
    #[error("{at}: {reason}")]
    Malformed {
        /// Where: "byte 1288", "variable 'q'", "message 12 on /joint_states".
        at: String,
        /// What is wrong.
        reason: String,
    },
    /// A MATLAB file in a version we do not read.
    #[error(
        "{found}: not supported; save it with -v7 (save('file.mat', ..., '-v7')) or scipy.io.savemat"
    )]
    MatVersion {
        /// What the file is ("MATLAB v7.3 (HDF5) file").
        found: String,
    },
    /// A ROS 2 bag we cannot use (no MCAP storage, no topic, no joint).
    #[error("{0}")]
    Bag(String),
    /// A preparation option that does not fit the data (`to` past the end, ...).
    #[error("{field}: {reason}")]
    Option {
        /// The option.
        field: crate::options::Field,
        /// Why.
        reason: String,
    },
    /// No samples to prepare.
    #[error("data: no samples")]
    NoSamples,
    /// A setting that does not fit the data (the trials of an average, ...).
    #[error("{option}: {reason}")]
    Setting {
        /// The setting ("--to").
        option: String,
        /// Why.
        reason: String,
    },
}

impl DataError {
    /// The message with option fields spelled by `names` ([`crate::options`]).
    pub fn render(&self, names: crate::options::Names<'_>) -> String {
        match self {
            DataError::Option { field, reason } => format!("{}: {reason}", names(*field)),
            DataError::WhichPosition {
                kind,
                time,
                candidates,
            } => format!(
                "no {kind} 'q', and several numeric {kind}s besides the time '{time}': \
                 {candidates}; choose the position with {}",
                names(crate::options::Field::Q)
            ),
            other => other.to_string(),
        }
    }

    /// A [`DataError::Malformed`].
    pub(crate) fn malformed(at: impl Into<String>, reason: impl Into<String>) -> Self {
        DataError::Malformed {
            at: at.into(),
            reason: reason.into(),
        }
    }

    /// A [`DataError::Setting`].
    pub(crate) fn setting(option: impl Into<String>, reason: impl Into<String>) -> Self {
        DataError::Setting {
            option: option.into(),
            reason: reason.into(),
        }
    }
}
