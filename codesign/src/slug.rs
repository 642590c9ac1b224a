//! File-name slugs: a problem's name chooses the name of its default output folder, never where
//! that folder is. A name from a problem file (which may come from anywhere) must not steer a
//! write outside the output folder: `../../escaped`, `/abs/path` and `a/b` are names, not paths.
//!
//! The slug keeps ASCII letters, digits, `-`, `_` and `.`; every other character (a path
//! separator, a space, a non-ASCII letter) becomes `_`, and so do leading dots (no `..`, no
//! hidden folder). It is at most [`MAX_LEN`] characters; an empty name gives [`FALLBACK`].

/// The longest slug (characters, all ASCII): well under the 255 bytes of a file name.
pub const MAX_LEN: usize = 100;

/// The slug of an empty name.
pub const FALLBACK: &str = "problem";

/// The file-name-safe slug of `name` (see the [module docs](self)).
///
/// ```
/// use codesign::slug::slug;
/// assert_eq!(slug("paper-simulation"), "paper-simulation");
/// assert_eq!(slug("../../escaped"), "___.._escaped");
/// assert_eq!(slug("/abs/path"), "_abs_path");
/// assert_eq!(slug(".hidden"), "_hidden");
/// assert_eq!(slug(""), "problem");
/// ```
pub fn slug(name: &str) -> String {
    let mut leading = true;
    let s: String = name
        .chars()
        .take(MAX_LEN)
        .map(|c| {
            let keep = c.is_ascii_alphanumeric() || c == '-' || c == '_' || (c == '.' && !leading);
            leading &= c == '.';
            if keep { c } else { '_' }
        })
        .collect();
    if s.is_empty() {
        FALLBACK.to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_would_steer_a_path_are_one_plain_component() {
        for (name, want) in [
            ("../../escaped", "___.._escaped"),
            ("/abs/path", "_abs_path"),
            ("a/b", "a_b"),
            ("a\\b", "a_b"),
            ("..", "__"),
            (".", "_"),
            (".hidden", "_hidden"),
            ("θ-study ü", "_-study__"),
            ("v1.2_final-3", "v1.2_final-3"),
            ("", FALLBACK),
            ("nul\0byte", "nul_byte"),
        ] {
            assert_eq!(slug(name), want, "{name:?}");
        }
    }

    #[test]
    fn a_slug_is_one_normal_path_component() {
        for name in [
            "../x",
            "/",
            "..",
            "a/../../b",
            "~",
            "C:\\x",
            &"x".repeat(1000),
        ] {
            let s = slug(name);
            let mut parts = std::path::Path::new(&s).components();
            assert!(
                matches!(parts.next(), Some(std::path::Component::Normal(_))),
                "{name:?} -> {s:?}"
            );
            assert!(parts.next().is_none(), "{name:?} -> {s:?}");
            assert!(!s.starts_with('.') && s.len() <= MAX_LEN);
        }
    }
}
