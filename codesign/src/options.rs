//! The fields of the commands' options as messages name them.
//!
//! A message about an option ("`window_to` 1 must come after `window_from` 2") names the
//! option's [`Field`], not a spelling: the library's [`std::fmt::Display`] writes
//! [`Field::name`] (the options struct's field, which is also the Python package's keyword),
//! and a skin that spells options otherwise renders the same message with its own names
//! ([`OptionError::render`]: the command-line tool writes `--to` and `--from`).
//!
//! ```
//! use codesign::options::{Field, OptionError};
//! let e = OptionError::at(Field::WindowTo)
//!     .text(" 1 must come after ")
//!     .field(Field::WindowFrom)
//!     .text(" 2");
//! assert_eq!(e.to_string(), "window_to 1 must come after window_from 2");
//! let flags = |f: Field| match f {
//!     Field::WindowTo => "--to".to_string(),
//!     Field::WindowFrom => "--from".to_string(),
//!     other => other.name().to_string(),
//! };
//! assert_eq!(e.render(&flags), "--to 1 must come after --from 2");
//! ```

use std::fmt;

/// An option of a command that a message can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// Worker threads.
    Jobs,
    /// The output folder.
    Out,
    /// Overwrite an existing file.
    Force,
    /// Fit the trial average of several recordings.
    Average,
    /// The decision rule.
    Rule,
    /// Fit from this many seconds after the record's start.
    WindowFrom,
    /// Use the record up to this many seconds after its start.
    WindowTo,
    /// Fit from the sample of peak |velocity|.
    FromPeakVelocity,
    /// The Savitzky-Golay half-width.
    SgHalfWidth,
    /// The equilibrium subtracted from the position.
    Equilibrium,
    /// The position is in degrees.
    Degrees,
    /// The position is not in degrees.
    Radians,
    /// The portrait class to rank components for.
    Class,
    /// Rank for an angular DoF.
    Angular,
    /// The number of shards.
    Shards,
    /// CPUs per SLURM array task.
    CpusPerTask,
    /// The binary the SLURM jobs run.
    Bin,
    /// A SLURM time limit.
    Time,
    /// A SLURM partition.
    Partition,
    /// A SLURM job name.
    JobName,
    /// The position channel of a recording.
    Q,
    /// The folder that keeps simulations across runs.
    Cache,
}

impl Field {
    /// The options struct's field name (`window_from`), as the Python package's keyword.
    pub fn name(self) -> &'static str {
        match self {
            Field::Jobs => "jobs",
            Field::Out => "out",
            Field::Force => "force",
            Field::Average => "average",
            Field::Rule => "rule",
            Field::WindowFrom => "window_from",
            Field::WindowTo => "window_to",
            Field::FromPeakVelocity => "from_peak_velocity",
            Field::SgHalfWidth => "sg_half_width",
            Field::Equilibrium => "equilibrium",
            Field::Degrees => "degrees",
            Field::Radians => "radians",
            Field::Class => "class",
            Field::Angular => "angular",
            Field::Shards => "shards",
            Field::CpusPerTask => "cpus_per_task",
            Field::Bin => "bin",
            Field::Time => "time",
            Field::Partition => "partition",
            Field::JobName => "job_name",
            Field::Q => "q",
            Field::Cache => "cache",
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a skin spells fields ([`Field::name`] for the library's own messages).
pub type Names<'a> = &'a dyn Fn(Field) -> String;

/// The library's own spelling: [`Field::name`].
pub fn field_names(f: Field) -> String {
    f.name().to_string()
}

/// A part of a message: text, or a field to be named.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece {
    /// Literal text.
    Text(String),
    /// A field, spelled by the skin.
    Field(Field),
}

/// A message that may name fields.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Message(pub Vec<Piece>);

impl Message {
    /// The message with the fields spelled by `names`.
    pub fn render(&self, names: Names<'_>) -> String {
        let mut s = String::new();
        for p in &self.0 {
            match p {
                Piece::Text(t) => s.push_str(t),
                Piece::Field(f) => s.push_str(&names(*f)),
            }
        }
        s
    }
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&field_names))
    }
}

/// An option with a value that cannot be used: which option, and what is wrong (a message that
/// may name other fields too).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct OptionError {
    /// The option that is wrong.
    pub field: Field,
    /// What is wrong.
    pub message: Message,
}

impl OptionError {
    /// An error about `field` with an empty message (build it with [`Self::text`] and
    /// [`Self::field`]).
    pub fn new(field: Field) -> Self {
        OptionError {
            field,
            message: Message::default(),
        }
    }

    /// An error about `field` whose message starts with the field's name.
    pub fn at(field: Field) -> Self {
        OptionError::new(field).field(field)
    }

    /// Appends text.
    pub fn text(mut self, text: impl Into<String>) -> Self {
        self.message.0.push(Piece::Text(text.into()));
        self
    }

    /// Appends a field's name.
    pub fn field(mut self, field: Field) -> Self {
        self.message.0.push(Piece::Field(field));
        self
    }

    /// The message with the fields spelled by `names`.
    pub fn render(&self, names: Names<'_>) -> String {
        self.message.render(names)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_fields_by_the_skin_given() {
        let e = OptionError::at(Field::SgHalfWidth).text(": must be at least 1");
        assert_eq!(e.to_string(), "sg_half_width: must be at least 1");
        let dashed = |f: Field| format!("--{}", f.name().replace('_', "-"));
        assert_eq!(e.render(&dashed), "--sg-half-width: must be at least 1");
        let e = OptionError::new(Field::Force)
            .text("p.toml: exists already (use ")
            .field(Field::Force)
            .text(" to overwrite)");
        assert_eq!(e.field, Field::Force);
        assert_eq!(
            e.render(&dashed),
            "p.toml: exists already (use --force to overwrite)"
        );
    }
}
