//! Loading recorded data: one [`Recording`] interface over delimited text, MATLAB v5 `.mat`
//! files and ROS 2 bags, then one DoF's series selected, prepared and (for several trials)
//! averaged.
//!
//! - [`read`]: the entry point. The format is chosen by content first (MCAP magic, MATLAB
//!   header, a folder with `metadata.yaml`), then by extension, and text otherwise:
//!   - [`text`]: comma, semicolon, tab or whitespace separated, sniffed; decimal commas with
//!     `;`, tab or whitespace separators; `#`, `%` and `//` comment lines anywhere; title or
//!     preamble lines before the header found automatically; CRLF; a UTF-8 BOM (other bytes
//!     read as Latin-1); headers with units (`Time ( s )`, `angle [deg]`), an optional units row;
//!     files without a header (columns are then named `1`, `2`, ...).
//!   - [`mat`]: MATLAB v5 (`save -v7`, `-v6`, `scipy.io.savemat`): every real numeric vector is
//!     a channel named like the variable; an `N x k` matrix gives channels `name:1` ..
//!     `name:k` (its columns; the rows of a wide `k x N` matrix). v7.3 (HDF5) files get a
//!     "save with -v7" error.
//!   - [`ros2`]: a bag folder (`metadata.yaml` + `.mcap`) or a bare `.mcap`;
//!     `sensor_msgs/msg/JointState` on a topic ([`ReadOptions::topic`], default
//!     `/joint_states`), one joint ([`ReadOptions::joint`]); channels `t` (header stamp, or log
//!     time where the stamps are zero, s from the first message), `q` (position, rad), `qdot`
//!     (velocity, rad/s, where every message has one) and `log_time`.
//! - [`select`]: a [`Selection`] of time, position and optional velocity channels by name or
//!   1-based index gives a [`Series`] (validated: finite, time not going back).
//! - [`prepare()`]: degrees to radians, `--unwrap`, `--equilibrium`, `--to`, repeated samples
//!   merged, the sampling described ([`Prepared`], [`PrepareReport`]).
//! - [`load`]: the three steps above in one call ([`LoadSettings`] -> [`Loaded`]).
//! - [`average_trials`]: several trials aligned at their window starts and averaged on a common
//!   grid, as the paper averages 20 trials (the one averaging of [`crate::portrait`], shared with
//!   a study's simulated trials).
//!
//! ```
//! use codesign::data::{ColumnRef, Recording, Selection};
//! let r = Recording::parse_text("demo.csv", b"# logger v2\nt;angle [deg]\n0,0;1,5\n0,1;0,5\n").unwrap();
//! let s = r.select(&Selection { q: Some(ColumnRef::Index(2)), ..Selection::default() }).unwrap();
//! assert_eq!(s.q, vec![1.5, 0.5]);
//! assert_eq!(s.q_unit.as_deref(), Some("deg"));
//! ```

use std::fmt;
use std::path::Path;

mod cdr;
mod error;
pub mod mat;
pub mod prepare;
pub mod ros2;
pub mod select;
pub mod text;

pub use crate::portrait::average::{AverageSettings, Averaged, Trial, average_trials};
pub use error::DataError;
pub use prepare::{AngleUnit, Equilibrium, PrepareReport, PrepareSettings, Prepared, prepare};
pub use select::{ColumnRef, Role, Selection, Series, SeriesError, SeriesNames};

/// Options of the readers that need more than the file (ROS 2 bags).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// Topic of `sensor_msgs/msg/JointState` messages (default `/joint_states`).
    pub topic: Option<String>,
    /// Joint name (default: the only joint; an error listing them where there are several).
    pub joint: Option<String>,
}

/// The delimiter of a text table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// `,`
    Comma,
    /// `;`
    Semicolon,
    /// a tab
    Tab,
    /// runs of spaces or tabs
    Whitespace,
}

impl Delimiter {
    /// The name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Comma => "comma",
            Delimiter::Semicolon => "semicolon",
            Delimiter::Tab => "tab",
            Delimiter::Whitespace => "whitespace",
        }
    }
}

/// Where the time of a ROS 2 message came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeSource {
    /// `header.stamp`.
    HeaderStamp,
    /// The bag's log (receive) time, where every header stamp is zero.
    LogTime,
}

/// The format a recording was read from, with what the reader found.
#[derive(Debug, Clone, PartialEq)]
pub enum Format {
    /// Delimited text.
    Text {
        /// The separator.
        delimiter: Delimiter,
        /// Whether numbers use a decimal comma.
        decimal_comma: bool,
        /// The header's line (`None`: no header, columns by index).
        header_line: Option<usize>,
        /// The units row's line, where there is one.
        units_line: Option<usize>,
        /// Title or preamble lines before the header (not comments).
        preamble_lines: usize,
        /// Comment lines (`#`, `%`, `//`).
        comment_lines: usize,
    },
    /// MATLAB v5.
    Mat {
        /// Whether the variables were compressed (`-v7`).
        compressed: bool,
    },
    /// A ROS 2 bag folder or a bare MCAP file.
    Ros2 {
        /// Whether it was a bag folder (else a bare `.mcap`).
        folder: bool,
        /// The topic read.
        topic: String,
        /// The joint read.
        joint: String,
        /// Where the time came from.
        time: TimeSource,
        /// Messages used.
        messages: usize,
    },
}

impl Format {
    /// The format's name in reports and JSON: `text`, `mat`, `ros2_bag` or `mcap`.
    pub fn name(&self) -> &'static str {
        match self {
            Format::Text { .. } => "text",
            Format::Mat { .. } => "mat",
            Format::Ros2 { folder: true, .. } => "ros2_bag",
            Format::Ros2 { folder: false, .. } => "mcap",
        }
    }
}

/// The first unusable value of a channel (reported only when the channel is selected).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BadCell {
    pub row: usize,
    pub problem: String,
}

/// One named series of a recording: a column, a variable, a message field.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The name to select it by: the header without its unit (`Time` for `Time ( s )`), the
    /// variable name (`data:2` for a matrix column), or `t`, `q`, `qdot`, `log_time` in bags.
    pub name: String,
    /// The header as written, where it differs from the name (`Time ( s )`).
    pub label: Option<String>,
    /// The unit, where the file says (`s`, `deg`, `rad`).
    pub unit: Option<String>,
    /// The values (NaN where a cell could not be read).
    pub(crate) values: Vec<f64>,
    pub(crate) bad: Option<BadCell>,
}

impl Channel {
    /// A channel of good values.
    pub(crate) fn new(name: impl Into<String>, unit: Option<&str>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            label: None,
            unit: unit.map(str::to_string),
            values,
            bad: None,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether it has no values.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// How rows are named in errors.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Locator {
    /// File line of each row.
    Lines(Vec<u32>),
    /// Element index within a variable.
    Elements,
    /// Message index (1-based, among the topic's messages) of each row.
    Messages { topic: String, index: Vec<u32> },
}

/// A recording read from a file: named channels with units, what the reader found, and where
/// each value came from (for errors). See the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    source: String,
    format: Format,
    channels: Vec<Channel>,
    locator: Locator,
    notes: Vec<String>,
}

impl Recording {
    pub(crate) fn new(
        source: impl Into<String>,
        format: Format,
        channels: Vec<Channel>,
        locator: Locator,
        notes: Vec<String>,
    ) -> Self {
        Self {
            source: source.into(),
            format,
            channels,
            locator,
            notes,
        }
    }

    /// Parses delimited text (see [`text`]); `source` names it in notes.
    pub fn parse_text(source: &str, bytes: &[u8]) -> Result<Recording, DataError> {
        text::parse(source, bytes)
    }

    /// The file it was read from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The format, with what the reader found.
    pub fn format(&self) -> &Format {
        &self.format
    }

    /// The channels in file order.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// What the reader did that a user should know (skipped title lines, decimal commas, ...).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Whether channels have names from the file (false for text without a header).
    pub fn has_names(&self) -> bool {
        !matches!(
            self.format,
            Format::Text {
                header_line: None,
                ..
            }
        )
    }

    /// What a channel is called in messages: "column", "variable" or "channel".
    pub fn kind(&self) -> &'static str {
        match self.format {
            Format::Text { .. } => "column",
            Format::Mat { .. } => "variable",
            Format::Ros2 { .. } => "channel",
        }
    }

    /// Where value `row` (0-based) of channel `ch` came from: "line 17, column 'q'",
    /// "variable 'q', element 4", "message 9 on /joint_states, channel 'q'".
    pub fn location(&self, ch: usize, row: usize) -> String {
        let name = self
            .channels
            .get(ch)
            .map(|c| c.name.as_str())
            .unwrap_or("?");
        match &self.locator {
            Locator::Lines(lines) => format!(
                "line {}, column '{name}'",
                lines.get(row).copied().unwrap_or(0)
            ),
            Locator::Elements => format!("variable '{name}', element {}", row + 1),
            Locator::Messages { topic, index } => format!(
                "message {} on {topic}, channel '{name}'",
                index.get(row).copied().unwrap_or(0)
            ),
        }
    }

    /// The file line of row `row` (0-based), for text tables.
    pub(crate) fn row_line(&self, row: usize) -> Option<usize> {
        match &self.locator {
            Locator::Lines(lines) => lines.get(row).map(|&l| l as usize),
            _ => None,
        }
    }

    /// The first unusable value of channel `ch`: its row (0-based) and what is wrong.
    pub(crate) fn bad_cell(&self, ch: usize) -> Option<(usize, &str)> {
        let b = self.channels.get(ch)?.bad.as_ref()?;
        Some((b.row, b.problem.as_str()))
    }

    /// The values of channel `ch`, or the error of its first unusable value.
    pub fn values(&self, ch: usize) -> Result<&[f64], DataError> {
        let c = &self.channels[ch];
        match &c.bad {
            Some(b) => Err(DataError::BadValue {
                at: self.location(ch, b.row),
                problem: b.problem.clone(),
            }),
            None => Ok(&c.values),
        }
    }

    /// The channels' names, comma-separated (for messages).
    pub fn available(&self) -> String {
        let names: Vec<String> = self
            .channels
            .iter()
            .map(|c| match &c.label {
                Some(l) => format!("{} '{l}'", c.name),
                None => c.name.clone(),
            })
            .collect();
        names.join(", ")
    }
}

impl fmt::Display for Recording {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let rows = self.channels.iter().map(Channel::len).max().unwrap_or(0);
        write!(
            f,
            "{} ({}): {rows} rows x {} channels ({})",
            self.source,
            self.format.name(),
            self.channels.len(),
            self.available()
        )
    }
}

/// The kind of file a path holds, by content first and then by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Mcap,
    Mat,
    Text,
}

fn kind_of(path: &Path, bytes: &[u8]) -> Result<Kind, DataError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if bytes.starts_with(ros2::MCAP_MAGIC) {
        return Ok(Kind::Mcap);
    }
    if mat::looks_like_mat(bytes) || ext == "mat" {
        return Ok(Kind::Mat);
    }
    if bytes.starts_with(b"#ROSBAG") {
        return Err(DataError::Bag(
            "a ROS 1 bag: not supported; convert it to a ROS 2 MCAP bag (e.g. with `rosbags-convert`)"
                .into(),
        ));
    }
    if bytes.starts_with(b"SQLite format 3\0") || ext == "db3" {
        return Err(DataError::Bag(ros2::SQLITE_MESSAGE.into()));
    }
    if ext == "mcap" {
        return Ok(Kind::Mcap);
    }
    Ok(Kind::Text)
}

fn io_error(path: &Path, e: std::io::Error) -> DataError {
    DataError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Reads a recording from a file or a ROS 2 bag folder, choosing the format by content and
/// extension (see the [module docs](self)).
pub fn read(path: &Path, options: &ReadOptions) -> Result<Recording, DataError> {
    let source = path.display().to_string();
    if path.is_dir() {
        return ros2::read_folder(path, options);
    }
    let bytes = crate::input::read(path, crate::input::MAX_RECORDING_BYTES)
        .map_err(|e| io_error(path, e))?;
    match kind_of(path, &bytes)? {
        Kind::Mcap => ros2::parse_mcap(&source, &bytes, options),
        Kind::Mat => mat::parse(&source, &bytes),
        Kind::Text => text::parse(&source, &bytes),
    }
}

/// Everything needed to load one recording: reader options, channel selection, preparation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadSettings {
    /// Reader options (bags: topic and joint).
    pub read: ReadOptions,
    /// Which channels.
    pub selection: Selection,
    /// Degrees, unwrap, equilibrium, `to`.
    pub prepare: PrepareSettings,
}

/// One recording read, selected and prepared ([`load`]); the recording's other channels are
/// dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The series to fit.
    pub prepared: Prepared,
    /// The time channel's name.
    pub time_name: String,
    /// The position channel's name.
    pub q_name: String,
    /// The position's unit, where the file says.
    pub q_unit: Option<String>,
    /// The velocity channel's name, where one was used.
    pub qdot_name: Option<String>,
    /// The format's name ([`Format::name`]).
    pub format: &'static str,
    /// What the reader found ([`Recording::notes`]).
    pub notes: Vec<String>,
}

/// Reads, selects and prepares one recording: [`read`], [`Recording::select`], [`prepare()`].
pub fn load(path: &Path, settings: &LoadSettings) -> Result<Loaded, DataError> {
    let recording = read(path, &settings.read)?;
    let (series, chosen) = recording.select_noted(&settings.selection)?;
    let (format, mut notes) = (recording.format().name(), recording.notes().to_vec());
    notes.extend(chosen);
    drop(recording);
    let (time_name, q_name) = (series.time_name.clone(), series.q_name.clone());
    let (q_unit, qdot_name) = (series.q_unit.clone(), series.qdot_name.clone());
    Ok(Loaded {
        prepared: prepare(series, &settings.prepare)?,
        time_name,
        q_name,
        q_unit,
        qdot_name,
        format,
        notes,
    })
}

/// Parses a file's bytes as [`read`] does, with `name` standing for the path (its extension
/// counts). Folders cannot be parsed this way.
pub fn parse(name: &str, bytes: &[u8], options: &ReadOptions) -> Result<Recording, DataError> {
    match kind_of(Path::new(name), bytes)? {
        Kind::Mcap => ros2::parse_mcap(name, bytes, options),
        Kind::Mat => mat::parse(name, bytes),
        Kind::Text => text::parse(name, bytes),
    }
}
