//! Shared harness for the end-to-end tests (ripgrep's `tests/util.rs` pattern).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Path of the `codesign` binary under test.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_codesign"))
}

/// The repository root (the workspace: the first folder above the binary's crate,
/// `codesign/cli`, that holds `Cargo.lock`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("Cargo.lock").is_file())
        .expect("the workspace root")
        .to_path_buf()
}

/// A fixture under `tests/fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("tests").join("fixtures").join(name)
}

/// The shared data folder beside the repository (`../shared/data`), if present.
pub fn shared_data(name: &str) -> PathBuf {
    root().join("..").join("shared").join("data").join(name)
}

/// Runs `codesign` with the arguments, from the repository root.
pub fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(root())
        .output()
        .expect("failed to start codesign")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a user-input failure: exit code 2, no panic, and a one-line message containing
/// every `needle`.
pub fn assert_input_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "expected exit 2, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

/// A fresh temporary directory under the target dir, unique per test name.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = root().join("target").join("e2e-tmp").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A JSON number (panics naming the value otherwise).
pub fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A JSON list of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

/// `codesign ARGS...` as JSON: its stdout parsed (the run must succeed).
pub fn run_json(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("valid JSON on stdout")
}

/// `codesign run PATH --json --no-write --quiet EXTRA...`: its result document (the run must
/// succeed).
pub fn run_file_json(path: impl AsRef<Path>, extra: &[&str]) -> serde_json::Value {
    let path = path.as_ref().to_str().expect("a UTF-8 path");
    let mut args = vec!["run", path, "--json", "--no-write", "--quiet"];
    args.extend_from_slice(extra);
    run_json(&args)
}

/// The shipped `problems/PROBLEM` with each `old` replaced by its `new` (each must occur),
/// written to `p.toml` in a fresh temporary directory named `name`.
pub fn variant(name: &str, problem: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("problems").join(problem)).unwrap();
    for (old, new) in edits {
        assert!(text.contains(old), "{old}");
        text = text.replace(old, new);
    }
    let p = temp_dir(name).join("p.toml");
    std::fs::write(&p, text).unwrap();
    p
}
