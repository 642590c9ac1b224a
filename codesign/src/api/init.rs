//! [`init`]: write the commented starter problem ([`crate::problem::STARTER`]; `codesign init`).

use std::path::PathBuf;

use super::Error;
use crate::options::{Field, OptionError};

/// Options of [`init`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InitOptions {
    /// Where to write the file (default `problem.toml`).
    pub path: PathBuf,
    /// Overwrite an existing file (default false).
    pub force: bool,
}

impl Default for InitOptions {
    fn default() -> Self {
        InitOptions {
            path: PathBuf::from("problem.toml"),
            force: false,
        }
    }
}

impl InitOptions {
    /// Checks the options: the file must not exist unless `force`.
    pub fn validate(&self) -> Result<(), Error> {
        if self.path.exists() && !self.force {
            return Err(OptionError::new(Field::Force)
                .text(format!("{}: exists already (use ", self.path.display()))
                .field(Field::Force)
                .text(" to overwrite)")
                .into());
        }
        Ok(())
    }
}

/// Writes the starter problem (atomically); returns its path.
pub fn init(options: &InitOptions) -> Result<PathBuf, Error> {
    options.validate()?;
    crate::atomic::write(&options.path, crate::problem::STARTER.as_bytes())
        .map_err(|e| Error::io(&options.path, e))?;
    Ok(options.path.clone())
}
