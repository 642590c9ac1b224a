//! The [`Library`] collection: loading (the embedded file, user files), extension, lookup, the
//! file format back, and warnings.

use std::path::Path;
use std::sync::OnceLock;

use super::spec::{LibrarySpec, law_lines, syntax_error, to_spec};
use super::validate::{Ctx, validate};
use super::{Component, ComponentError, LibraryWarning};

/// The default library, embedded in the binary.
const EMBEDDED_TOML: &str = include_str!("../../components.toml");

/// Name the embedded library's components report as their source.
pub(super) const EMBEDDED_NAME: &str = "<embedded>";

/// A collection of components with unique names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Library {
    components: Vec<Component>,
}

impl Library {
    /// The default library (`codesign/components.toml`, embedded at build time, parsed once).
    pub fn embedded() -> Library {
        static EMBEDDED: OnceLock<Library> = OnceLock::new();
        EMBEDDED
            .get_or_init(|| {
                // The embedded file is part of the program; its validity is a unit test.
                Library::from_toml(EMBEDDED_NAME, EMBEDDED_TOML)
                    .unwrap_or_else(|e| panic!("embedded component library: {e}"))
            })
            .clone()
    }

    /// Parses and validates a library file's text; `name` names the file in errors, and table
    /// files are read relative to its folder (`Path::new(name).parent()`).
    pub fn from_toml(name: &str, text: &str) -> Result<Library, ComponentError> {
        let dir = Path::new(name).parent().unwrap_or(Path::new(""));
        Library::from_toml_in(name, text, dir)
    }

    /// Parses and validates a library file's text, reading table files relative to `dir`.
    pub fn from_toml_in(name: &str, text: &str, dir: &Path) -> Result<Library, ComponentError> {
        let spec: LibrarySpec = toml::from_str(text).map_err(|e| syntax_error(name, text, &e))?;
        if spec.component.is_empty() {
            return Err(ComponentError::Invalid {
                file: name.to_string(),
                index: None,
                component: None,
                key: "component".into(),
                message: "the library has no [[component]] tables".into(),
            });
        }
        let lines = law_lines(text);
        let mut components: Vec<Component> = Vec::with_capacity(spec.component.len());
        for (i, c) in spec.component.iter().enumerate() {
            let comp = validate(&Ctx {
                file: name,
                dir,
                index: i,
                spec: c,
                lines: lines.get(i).copied().unwrap_or_default(),
            })?;
            if let Some(j) = components.iter().position(|o| o.name == comp.name) {
                return Err(ComponentError::Invalid {
                    file: name.to_string(),
                    index: Some(i),
                    component: Some(c.name.clone()),
                    key: "name".into(),
                    message: format!("duplicate component name (also component[{j}])"),
                });
            }
            components.push(comp);
        }
        Ok(Library { components })
    }

    /// Reads and validates a library file.
    pub fn load(path: &Path) -> Result<Library, ComponentError> {
        let file = path.display().to_string();
        let bytes = crate::input::read(path, crate::input::MAX_TEXT_BYTES).map_err(|e| {
            ComponentError::Read {
                file: file.clone(),
                message: e.to_string(),
            }
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ComponentError::Read {
            file: file.clone(),
            message: format!(
                "not a UTF-8 text file (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Library::from_toml(&file, &text)
    }

    /// The embedded library, extended by a user file when one is given.
    pub fn embedded_with(user: Option<&Path>) -> Result<Library, ComponentError> {
        let mut lib = Library::embedded();
        if let Some(p) = user {
            lib.extend(Library::load(p)?);
        }
        Ok(lib)
    }

    /// Adds `other`'s components: a component with a name already present replaces it in place,
    /// a new name is appended.
    pub fn extend(&mut self, other: Library) {
        for c in other.components {
            match self.components.iter_mut().find(|o| o.name == c.name) {
                Some(slot) => *slot = c,
                None => self.components.push(c),
            }
        }
    }

    /// A component by name.
    pub fn get(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// All components, in file order (extensions appended).
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// Component names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.components.iter().map(|c| c.name.as_str()).collect()
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// Whether the library has no components.
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// Warnings about its components: declared classes that contradict the law (see
    /// [`Component::class_warnings`]). A valid library may have warnings; `check` prints them.
    pub fn warnings(&self) -> Vec<LibraryWarning> {
        self.components
            .iter()
            .flat_map(Component::class_warnings)
            .collect()
    }

    /// The library in the file format (TOML); [`Library::from_toml`] reads it back.
    pub fn to_toml(&self) -> String {
        let spec = LibrarySpec {
            component: self.components.iter().map(to_spec).collect(),
        };
        // Every field is a string, a float, a list or a table of those: serialisation cannot fail.
        toml::to_string(&spec).unwrap_or_else(|e| panic!("serialising a component library: {e}"))
    }
}
