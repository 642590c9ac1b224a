//! Errors of the library format and of parameter values, and warnings about a library.

use std::fmt;

#[cfg(doc)]
use super::Component;

/// An error in a component library file, or in parameter values given to a component.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComponentError {
    /// The file cannot be read or is not UTF-8 text.
    #[error("{file}: cannot read the component library: {message}")]
    Read {
        /// File name as given.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// TOML syntax or type error: a malformed file, an unknown key, a wrong type, an unknown
    /// domain, law or class.
    #[error("{file}{}: {}{message}", location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(), key.as_ref().map(|k| format!("{k}: ")).unwrap_or_default())]
    Syntax {
        /// File name as given.
        file: String,
        /// 1-based line and column, when known.
        location: Option<(usize, usize)>,
        /// Key path (`component[2].parameter[0].bounds`), when known.
        key: Option<String>,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A component breaks a rule of the library format.
    #[error("{file}: {}{key}: {message}", index.map(|i| format!("component[{i}] {:?}: ", component.as_deref().unwrap_or(""))).unwrap_or_default())]
    Invalid {
        /// File name as given.
        file: String,
        /// 0-based index of the `[[component]]` table, if the error is about one.
        index: Option<usize>,
        /// Its name.
        component: Option<String>,
        /// The key (`parameter k: bounds`, `fixed.polarity`, `classes`).
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// An expression law that does not parse, or whose symbols do not match the component's
    /// parameters and fixed constants.
    #[error("{file}{}: component[{index}] {component:?}: force{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default(), column.map(|c| format!(", column {c}")).unwrap_or_default())]
    Expression {
        /// Library file name as given.
        file: String,
        /// 1-based line of the `force` key in the library file, when known.
        line: Option<usize>,
        /// 0-based index of the `[[component]]` table.
        index: usize,
        /// Its name.
        component: String,
        /// 1-based character column in the expression, when the error has a position.
        column: Option<usize>,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A table law's file cannot be read or holds bad data.
    #[error("{table}{}: {message} (the table of component[{index}] {component:?} in {file})", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Table {
        /// Library file name as given.
        file: String,
        /// The table file, as read.
        table: String,
        /// 1-based line in the table file, when the error is about one.
        line: Option<usize>,
        /// 0-based index of the `[[component]]` table.
        index: usize,
        /// Its name.
        component: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// [`Component::force_law`] was given a name that is not one of the component's parameters.
    #[error("component {component:?}: unknown parameter {parameter:?} (its parameters: {known})")]
    UnknownParameter {
        /// Component name.
        component: String,
        /// The unknown name.
        parameter: String,
        /// The component's parameter names, comma-separated.
        known: String,
    },
    /// [`Component::force_law`] was given an inadmissible value.
    #[error("component {component:?}: parameter {parameter}: {message}")]
    Value {
        /// Component name.
        component: String,
        /// Parameter name.
        parameter: String,
        /// The value given.
        value: f64,
        /// What is wrong.
        message: String,
    },
}

/// Something in a valid library that is probably a mistake (see [`Library::warnings`](super::Library::warnings)).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LibraryWarning {
    /// The library file the component was loaded from.
    pub file: String,
    /// The component.
    pub component: String,
    /// The key the warning is about (`classes`).
    pub key: String,
    /// What looks wrong and why.
    pub message: String,
}

impl fmt::Display for LibraryWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: component {:?}: {}: {}",
            self.file, self.component, self.key, self.message
        )
    }
}
