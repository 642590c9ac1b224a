//! What a subcommand returns on failure, and how the tool spells the options a library message
//! names ([`flag`]).

use std::fmt;

use codesign::api;
use codesign::options::Field;

/// What a subcommand returns on failure.
#[derive(Debug)]
pub enum CliError {
    /// Bad input the user can fix (file, argument, data): exit code 2, one line on stderr.
    Input(String),
    /// Anything else (I/O failure writing outputs, an internal error): exit code 1.
    Internal(anyhow::Error),
    /// The work done is kept but not complete, to be rerun later (a batch shard whose
    /// combinations wait for other shards' singles): exit code 3, the message on stderr.
    Incomplete(String),
}

impl CliError {
    /// A user-input error with the given message, made one line (a name or cell from a file
    /// may hold a line break: control characters are escaped).
    pub fn input(msg: impl Into<String>) -> Self {
        CliError::Input(one_line(&msg.into()))
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
            CliError::Incomplete(_) => 3,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Incomplete(m) => write!(f, "{m}"),
            CliError::Internal(e) => write!(f, "{e:#}"),
        }
    }
}

impl From<api::Error> for CliError {
    /// The library's error with the options spelled as the tool's flags.
    fn from(e: api::Error) -> Self {
        let msg = e.render(&flag);
        if e.is_user_input() {
            CliError::input(msg)
        } else {
            CliError::Internal(anyhow::anyhow!(msg))
        }
    }
}

impl From<codesign::options::OptionError> for CliError {
    fn from(e: codesign::options::OptionError) -> Self {
        api::Error::from(e).into()
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> Self {
        CliError::Internal(e)
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::Internal(e.into())
    }
}

/// The flag of an option field (`--from` for [`Field::WindowFrom`]).
pub fn flag(f: Field) -> String {
    match f {
        Field::Jobs => "--jobs",
        Field::Out => "--out",
        Field::Force => "--force",
        Field::Average => "--average",
        Field::Rule => "--rule",
        Field::WindowFrom => "--from",
        Field::WindowTo => "--to",
        Field::FromPeakVelocity => "--from-peak-velocity",
        Field::SgHalfWidth => "--sg-half-width",
        Field::Equilibrium => "--equilibrium",
        Field::Degrees => "--degrees",
        Field::Radians => "--radians",
        Field::Class => "--class",
        Field::Angular => "--angular",
        Field::Shards => "--shards",
        Field::CpusPerTask => "--cpus-per-task",
        Field::Bin => "--bin",
        Field::Time => "--time",
        Field::Partition => "--partition",
        Field::JobName => "--job-name",
        Field::Q => "--q",
        Field::Cache => "--cache",
    }
    .to_string()
}

/// `msg` with its control characters escaped (`\n`, `\u{1b}`), trailing white space dropped.
pub fn one_line(msg: &str) -> String {
    let msg = msg.trim_end();
    if !msg.chars().any(char::is_control) {
        return msg.to_string();
    }
    msg.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Result of a subcommand.
pub type CliResult<T = ()> = Result<T, CliError>;
