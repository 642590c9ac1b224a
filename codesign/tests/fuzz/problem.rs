//! The problem loader: the shipped problems mutated (lines deleted, repeated, values swapped,
//! numbers made huge, negative or not finite, lines inserted, the text truncated), random
//! TOML-like text, and deep nesting. Every outcome is a valid problem or a located one-line
//! [`ProblemError`]; the shipped problems survive a TOML round trip unchanged.

use std::path::{Path, PathBuf};

use codesign::problem::{Problem, ProblemError, Source};
use proptest::prelude::*;
use proptest::test_runner::TestCaseResult;

use crate::harness::{Edit, ODD_VALUES, apply, check, edit, one_line, root};

/// The shipped problems and the test fixtures that are problems: `(path, text)`.
fn corpus() -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for dir in ["problems", "tests/fixtures", "tests/fixtures/bad"] {
        let d = root().join(dir);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            // A fixture that is not UTF-8 is the text reader's case, not the loader's.
            if let Ok(text) = std::fs::read_to_string(&f) {
                out.push((f, text));
            }
        }
    }
    out
}

/// Loads `text` as if it were the file `path`.
fn load(path: &Path, text: &str) -> Result<Problem, ProblemError> {
    let name = path.display().to_string();
    let src = Source { name: &name, text };
    Problem::from_source(&src, "fuzz", path.parent())
}

/// The property of any outcome: a problem, or a one-line error located inside the text.
fn outcome(text: &str, r: Result<Problem, ProblemError>) -> TestCaseResult {
    let Err(e) = r else {
        crate::harness::valid();
        return Ok(());
    };
    one_line(&e.to_string())?;
    if let Some((line, col)) = e.location {
        prop_assert!(line >= 1 && col >= 1, "{e}");
        prop_assert!(line <= text.lines().count() + 1, "{e}: past the last line");
    }
    Ok(())
}

/// Lines an insert may add: keys of every table with odd and plausible values.
fn inserts() -> Vec<String> {
    let keys = [
        "name",
        "seed",
        "kind",
        "a",
        "b",
        "mass",
        "stiffness",
        "q",
        "r",
        "gain",
        "horizon",
        "dt",
        "count",
        "trials",
        "grid",
        "bounds",
        "dof",
        "component",
        "parameter",
        "method",
        "max_evals",
        "substeps",
        "divergence",
        "figures",
        "components",
        "urdf",
        "vary",
        "equilibrium",
        "states",
        "pulse",
        "initial",
    ];
    let mut out: Vec<String> = [
        "[plant]",
        "[controller]",
        "[[study]]",
        "[simulation]",
        "[trials]",
        "[[disturbance]]",
        "[cost]",
        "[fit]",
        "[batch]",
        "[report]",
        "[limits]",
        "[noise]",
        "[constraints]",
        "[study.parameter]",
        "[[study.parameters]]",
        "[",
        "]]",
        "kind = \"state_space\"",
        "kind = \"mechanical\"",
        "kind = \"urdf\"",
        "kind = \"nope\"",
        "a = [[0, 1], [0, 0]]",
        "b = [[0], [1]]",
        "q = [1, 1]",
        "r = 1",
        "grid = [0, 1e308]",
        "count = 1000000",
        "dt = 1e-9",
        "horizon = 1e9",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in keys {
        for v in ODD_VALUES.iter().step_by(3) {
            out.push(format!("{k} = {v}"));
        }
    }
    out
}

#[test]
fn shipped_problems_load_and_survive_a_round_trip() {
    for (path, text) in corpus() {
        if path.parent().is_some_and(|p| p.ends_with("bad")) {
            let e = load(&path, &text).expect_err(&path.display().to_string());
            one_line(&e.to_string()).unwrap();
            continue;
        }
        let Ok(mut p) = load(&path, &text) else {
            continue;
        };
        let table: toml::Table = text.parse().unwrap();
        let again = toml::to_string(&table).unwrap();
        let mut q = load(&path, &again)
            .unwrap_or_else(|e| panic!("{}: after a round trip: {e}", path.display()));
        // The `[batch]` table keeps its source spans: compare its values.
        let vary = |p: &Problem| {
            p.batch.as_ref().map(|b| {
                let mode = b.mode.as_ref().map(|m| m.get_ref().clone());
                let vary: Vec<_> = b
                    .vary
                    .iter()
                    .map(|(k, v)| (k.clone(), v.get_ref().clone()))
                    .collect();
                (mode, vary)
            })
        };
        assert_eq!(vary(&p), vary(&q), "{}", path.display());
        (p.batch, q.batch) = (None, None);
        assert_eq!(format!("{p:?}"), format!("{q:?}"), "{}", path.display());
    }
}

#[test]
fn mutated_problems_load_or_fail_with_a_located_one_line_error() {
    let corpus = corpus();
    let n = corpus.len();
    let strategy = (0..n, proptest::collection::vec(edit(inserts()), 1..5));
    check(1500, strategy, |(i, edits): (usize, Vec<Edit>)| {
        let (path, text) = &corpus[i];
        let t = apply(text, &edits);
        outcome(&t, load(path, &t))
    });
}

/// A token of random problem text.
fn token() -> impl Strategy<Value = String> {
    let fixed: Vec<String> = [
        "[",
        "]",
        "[[",
        "]]",
        "{",
        "}",
        "=",
        ",",
        ".",
        "\n",
        "\n",
        "\n",
        " ",
        "\"",
        "'",
        "#",
        "plant",
        "controller",
        "study",
        "simulation",
        "kind",
        "a",
        "b",
        "q",
        "r",
        "grid",
        "\"state_space\"",
        "\"cart_pole\"",
        "\"mechanical\"",
        "\"lqr\"",
        "1",
        "0.5",
        "-2",
        "1e400",
        "nan",
        "inf",
        "\"\"\"",
        "\u{feff}",
        "\u{3b8}",
        "\\u0000",
        "\r\n",
        "\t",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(ODD_VALUES.iter().map(|s| s.to_string()))
    .collect();
    prop_oneof![
        8 => proptest::sample::select(fixed),
        1 => any::<String>().prop_map(|s| s.chars().take(8).collect()),
    ]
}

#[test]
fn random_toml_text_fails_cleanly() {
    let strategy = proptest::collection::vec(token(), 0..60).prop_map(|t| t.concat());
    let path = root().join("problems").join("fuzz.toml");
    check(1500, strategy, |text: String| {
        outcome(&text, load(&path, &text))
    });
}

/// Regression and limit cases: deep nesting must be an error, never a stack overflow.
#[test]
fn deeply_nested_toml_is_an_error() {
    let path = root().join("problems").join("deep.toml");
    for depth in [100usize, 1_000, 100_000] {
        let arrays = format!("name = {}{}\n", "[".repeat(depth), "]".repeat(depth));
        let tables = format!("name = {}1{}\n", "{ a = ".repeat(depth), " }".repeat(depth));
        let headers = format!("[{}]\nx = 1\n", vec!["a"; depth].join("."));
        for text in [arrays, tables, headers] {
            let e = load(&path, &text).expect_err("a nested name is not a problem");
            one_line(&e.to_string()).unwrap();
        }
    }
}
