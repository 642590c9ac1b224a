//! Subcommands of the `codesign` binary. Each file parses its arguments (clap `Args`), resolves
//! them into validated library inputs, runs the library, and prints. Errors that the user can fix
//! (bad files, bad arguments) are [`CliError::Input`] and exit with code 2.

use std::fmt;

pub mod batch;
pub mod check;
pub mod components;
pub mod fit;
pub mod init;
pub mod linearise;
pub mod lqr;
pub mod merge;
pub mod run;
pub mod slurm_script;

/// What a subcommand returns on failure.
#[derive(Debug)]
pub enum CliError {
    /// Bad input the user can fix (file, argument, data): exit code 2, one line on stderr.
    Input(String),
    /// Anything else (I/O failure writing outputs, an internal error): exit code 1.
    Internal(anyhow::Error),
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
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) => write!(f, "{m}"),
            CliError::Internal(e) => write!(f, "{e:#}"),
        }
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
pub type CliResult = Result<(), CliError>;
