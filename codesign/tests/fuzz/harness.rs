//! The runner (fixed seed, case budget) and the mutation strategies shared by the targets.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseResult, TestRunner};

/// The seed of every target (a target's cases differ from another's by its strategy).
pub const SEED: u64 = 0x00c0_de51_6e00;

/// A deterministic runner of `cases` cases, without failure files or forking.
pub fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(SEED),
        max_shrink_iters: 256,
        ..Config::default()
    })
}

thread_local! {
    /// Cases of the running target that were valid inputs (each target runs on its own thread).
    static VALID: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Counts a case whose input was valid (printed with the case count: a target whose mutations
/// are all rejected early tests little).
pub fn valid() {
    VALID.with(|v| v.set(v.get() + 1));
}

/// Runs `test` on `cases` cases of `strategy`; a failure (or panic) fails the test with the
/// minimal input found.
pub fn check<S: Strategy>(cases: u32, strategy: S, test: impl Fn(S::Value) -> TestCaseResult)
where
    S::Value: std::fmt::Debug,
{
    let t0 = std::time::Instant::now();
    VALID.with(|v| v.set(0));
    let mut r = runner(cases);
    if let Err(e) = r.run(&strategy, test) {
        panic!("{e}");
    }
    let ok = VALID.with(|v| v.get());
    eprintln!(
        "{cases} cases ({ok} valid) in {:.2} s",
        t0.elapsed().as_secs_f64()
    );
}

/// Fails the case unless `msg` is one non-empty line.
pub fn one_line(msg: &str) -> TestCaseResult {
    prop_assert!(!msg.trim().is_empty(), "empty message");
    prop_assert!(
        !msg.trim_end().contains('\n'),
        "message of several lines: {msg}"
    );
    Ok(())
}

/// Replacement values for a number: huge, negative, not finite, of another type.
pub const ODD_VALUES: &[&str] = &[
    "0",
    "-1",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "1e9",
    "1000000",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "\"x\"",
    "\"\"",
    "[]",
    "[[]]",
    "[1, \"a\"]",
    "{}",
    "{ a = 1 }",
    "true",
    "1979-05-27",
];

/// One edit of a text's lines.
#[derive(Debug, Clone)]
pub enum Edit {
    /// Delete line `i` (modulo the line count).
    Delete(usize),
    /// Repeat line `i`.
    Duplicate(usize),
    /// Swap the values (after `=`) of lines `i` and `j`.
    SwapValues(usize, usize),
    /// Replace the `k`-th number of line `i` by an odd value.
    Number(usize, usize, usize),
    /// Insert a line.
    Insert(usize, String),
    /// Cut the text at this fraction of its length (a char boundary at or before it).
    Truncate(f64),
}

/// A random edit; `inserts` are the lines an insert may add.
pub fn edit(inserts: Vec<String>) -> impl Strategy<Value = Edit> {
    let n = 1usize << 16;
    prop_oneof![
        2 => (0..n).prop_map(Edit::Delete),
        1 => (0..n).prop_map(Edit::Duplicate),
        1 => (0..n, 0..n).prop_map(|(i, j)| Edit::SwapValues(i, j)),
        4 => (0..n, 0..8usize, 0..ODD_VALUES.len()).prop_map(|(i, k, v)| Edit::Number(i, k, v)),
        2 => (0..n, proptest::sample::select(inserts)).prop_map(|(i, l)| Edit::Insert(i, l)),
        1 => (0.0..1.0f64).prop_map(Edit::Truncate),
    ]
}

/// The byte ranges of the numbers in `line`.
fn numbers(line: &str) -> Vec<(usize, usize)> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric());
        if !starts {
            i += 1;
            continue;
        }
        let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
        while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'_')) {
            i += 1;
        }
        out.push((s, i));
    }
    out
}

/// Applies `edits` to `text`.
pub fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cut: Option<f64> = None;
    for e in edits {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let n = lines.len();
        match e {
            Edit::Delete(i) => {
                lines.remove(i % n);
            }
            Edit::Duplicate(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Edit::SwapValues(i, j) => {
                let (a, b) = (lines[i % n].clone(), lines[j % n].clone());
                if let (Some((ka, va)), Some((kb, vb))) = (a.split_once('='), b.split_once('=')) {
                    lines[i % n] = format!("{ka}={vb}");
                    lines[j % n] = format!("{kb}={va}");
                }
            }
            Edit::Number(i, k, v) => {
                let l = &lines[i % n];
                let nums = numbers(l);
                if !nums.is_empty() {
                    let (s, t) = nums[k % nums.len()];
                    lines[i % n] = format!("{}{}{}", &l[..s], ODD_VALUES[*v], &l[t..]);
                }
            }
            Edit::Insert(i, l) => lines.insert(i % (n + 1), l.clone()),
            Edit::Truncate(f) => cut = Some(*f),
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    if let Some(f) = cut {
        let mut at = (out.len() as f64 * f) as usize;
        while !out.is_char_boundary(at) {
            at -= 1;
        }
        out.truncate(at);
    }
    out
}

/// One edit of bytes.
#[derive(Debug, Clone)]
pub enum ByteEdit {
    /// Set byte `i` (modulo the length) to `v`.
    Set(usize, u8),
    /// Flip bit `b` of byte `i`.
    Flip(usize, u8),
    /// Set 4 bytes at `i` to a little-endian `u32`.
    Word(usize, u32),
    /// Remove `len` bytes at `i`.
    Remove(usize, usize),
    /// Insert bytes at `i`.
    Insert(usize, Vec<u8>),
    /// Keep the first fraction of the bytes.
    Truncate(f64),
}

/// A random byte edit.
pub fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    // Half the edits in the first 512 bytes, where the headers and sizes are.
    let n = || prop_oneof![0..512usize, 0..1usize << 24];
    let word = prop_oneof![
        Just(0u32),
        Just(u32::MAX),
        Just(0x7fff_ffff),
        Just(0x8000_0000),
        any::<u32>(),
        0..64u32
    ];
    prop_oneof![
        3 => (n(), any::<u8>()).prop_map(|(i, v)| ByteEdit::Set(i, v)),
        2 => (n(), 0..8u8).prop_map(|(i, b)| ByteEdit::Flip(i, b)),
        3 => (n(), word).prop_map(|(i, w)| ByteEdit::Word(i, w)),
        1 => (n(), 1..64usize).prop_map(|(i, l)| ByteEdit::Remove(i, l)),
        1 => (n(), proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, b)| ByteEdit::Insert(i, b)),
        1 => (0.0..1.0f64).prop_map(ByteEdit::Truncate),
    ]
}

/// Applies `edits` to `bytes`.
pub fn apply_bytes(bytes: &[u8], edits: &[ByteEdit]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for e in edits {
        let n = b.len().max(1);
        match e {
            ByteEdit::Set(i, v) if !b.is_empty() => b[i % n] = *v,
            ByteEdit::Flip(i, bit) if !b.is_empty() => b[i % n] ^= 1 << bit,
            ByteEdit::Word(i, w) if b.len() >= 4 => {
                let at = i % (b.len() - 3);
                b[at..at + 4].copy_from_slice(&w.to_le_bytes());
            }
            ByteEdit::Remove(i, l) if !b.is_empty() => {
                let at = i % n;
                let end = (at + l).min(b.len());
                b.drain(at..end);
            }
            ByteEdit::Insert(i, v) => {
                let at = i % (b.len() + 1);
                b.splice(at..at, v.iter().copied());
            }
            ByteEdit::Truncate(f) => b.truncate((b.len() as f64 * f) as usize),
            _ => {}
        }
    }
    b
}

/// The repository root.
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}
