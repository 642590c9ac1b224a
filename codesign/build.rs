//! Fingerprints the sources of `codesign` and `solvers`, so that the simulation cache (whose
//! keys include the program version) never re-uses results of a different simulator build.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs" || x == "toml") {
            out.push(p);
        }
    }
}

fn main() {
    let here = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let dirs = [
        here.join("src"),
        here.join("../solvers/src"),
        here.join("components.toml"),
    ];
    let mut all = Vec::new();
    for d in &dirs {
        println!("cargo:rerun-if-changed={}", d.display());
        if d.is_file() {
            all.push(d.clone());
        } else {
            files(d, &mut all);
        }
    }
    all.sort();
    // 64-bit FNV-1a over (relative path, contents): a fingerprint, not a security hash.
    let mut h: u64 = 0xcbf29ce484222325;
    let mut feed = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    for f in &all {
        let rel = f.strip_prefix(&here).unwrap_or(f);
        feed(rel.to_string_lossy().as_bytes());
        feed(&[0]);
        feed(&std::fs::read(f).unwrap_or_default());
        feed(&[0]);
    }
    println!("cargo:rustc-env=CODESIGN_SOURCE_HASH={h:016x}");
}
