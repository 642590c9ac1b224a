//! Reading input files with a size limit: a path in a problem file (which may come from
//! anywhere) can name `/dev/zero` or a huge file; reading stops one byte past the limit with a
//! clear error instead of filling the memory.
//!
//! Every loader reads through [`read`], so [`recording`] can list what a piece of work read:
//! each file's path and the SHA-256 of its bytes ([`InputFile`]). A validated problem keeps the
//! list of the files it read ([`crate::problem::Problem::inputs`]: recordings, URDF, component
//! libraries and their tables), and batch job hashes and simulation cache keys cover it, so
//! that editing one of those files re-runs exactly the work that read it.

use std::cell::RefCell;
use std::io::Read;
use std::path::Path;

use serde::Serialize;
use sha2::{Digest, Sha256};

/// A file read through [`read`] while [`recording`]: its path as opened and its content hash.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct InputFile {
    /// The path as opened.
    pub path: String,
    /// SHA-256 of the bytes read, 64 hex digits.
    pub sha256: String,
}

thread_local! {
    /// The open [`recording`] scopes of this thread, innermost last.
    static SCOPES: RefCell<Vec<Vec<InputFile>>> = const { RefCell::new(Vec::new()) };
}

/// Pops the scope it pushed, also when the work unwinds.
struct Scope;

impl Drop for Scope {
    fn drop(&mut self) {
        SCOPES.with(|s| s.borrow_mut().pop());
    }
}

/// Runs `work` and returns its result with every file it read through [`read`] on this thread
/// (loaders read on the calling thread), in the order first read, each (path, content) once.
/// Scopes nest: an outer scope also lists what an inner one read.
pub fn recording<T>(work: impl FnOnce() -> T) -> (T, Vec<InputFile>) {
    SCOPES.with(|s| s.borrow_mut().push(Vec::new()));
    let guard = Scope;
    let out = work();
    let files = SCOPES.with(|s| s.borrow_mut().last_mut().map(std::mem::take));
    drop(guard);
    (out, files.unwrap_or_default())
}

/// Notes a file read in every open scope.
fn note(path: &Path, bytes: &[u8]) {
    SCOPES.with(|s| {
        let mut scopes = s.borrow_mut();
        if scopes.is_empty() {
            return;
        }
        let f = InputFile {
            path: path.display().to_string(),
            sha256: Sha256::digest(bytes)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
        };
        for scope in scopes.iter_mut() {
            if !scope.contains(&f) {
                scope.push(f.clone());
            }
        }
    });
}

/// Most bytes of a text input: a problem file, a component library, a law table, a URDF file,
/// a bag's `metadata.yaml` (64 MiB).
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// Most bytes of a recording (a text table, a `.mat` file, an `.mcap` file; 4 GiB).
pub const MAX_RECORDING_BYTES: u64 = 4 << 30;

/// Reads the whole file at `path`, or an [`std::io::ErrorKind::InvalidData`] error when it holds
/// more than `limit` bytes.
pub fn read(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let f = std::fs::File::open(path)?;
    let meta = f.metadata()?;
    if meta.len() > limit {
        return Err(too_large(limit));
    }
    let bytes = if meta.is_file() {
        // A regular file has a length (checked above): read it as std::fs::read does, into a
        // buffer of that size; the check below catches a file that grew meanwhile.
        drop(f);
        std::fs::read(path)?
    } else {
        // A device or pipe (`/dev/zero`): no length, so read at most one byte past the limit.
        let mut bytes = Vec::new();
        f.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
        bytes
    };
    if bytes.len() as u64 > limit {
        return Err(too_large(limit));
    }
    note(path, &bytes);
    Ok(bytes)
}

/// [`read`] as UTF-8 text ([`std::io::ErrorKind::InvalidData`] if it is not).
pub fn read_to_string(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read(path, limit)?)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error()))
}

fn too_large(limit: u64) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("larger than {} MiB, the limit for this input", limit >> 20),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_up_to_the_limit_and_refuses_more() {
        let dir = std::env::temp_dir().join(format!("codesign-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("f");
        std::fs::write(&p, vec![b'x'; 100]).unwrap();
        assert_eq!(read(&p, 100).unwrap().len(), 100);
        let e = read(&p, 99).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("larger than"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn recording_lists_the_files_read_once_each_and_nests() {
        let dir = std::env::temp_dir().join(format!("codesign-input-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a"), dir.join("b"));
        std::fs::write(&a, b"abc").unwrap();
        std::fs::write(&b, b"").unwrap();
        let ((inner, n), outer) = recording(|| {
            read(&a, 10).unwrap();
            let (n, inner) = recording(|| {
                read(&b, 10).unwrap();
                read(&a, 10).unwrap();
                read(&dir.join("missing"), 10).is_err()
            });
            (inner, n)
        });
        assert!(n);
        assert_eq!(inner.len(), 2);
        assert_eq!(
            outer.iter().map(|f| f.path.clone()).collect::<Vec<_>>(),
            [a.display().to_string(), b.display().to_string()]
        );
        // SHA-256 of "abc" and of nothing (FIPS 180-2 test vectors)
        assert_eq!(
            outer[0].sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            outer[1].sha256,
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        // nothing is noted outside a scope, and a changed file is a new entry
        read(&a, 10).unwrap();
        let (_, again) = recording(|| {
            read(&a, 10).unwrap();
            std::fs::write(&a, b"abd").unwrap();
            read(&a, 10).unwrap();
        });
        assert_eq!(again.len(), 2);
        assert_ne!(again[0].sha256, again[1].sha256);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn an_endless_device_stops_at_the_limit() {
        let zero = Path::new("/dev/zero");
        if zero.exists() {
            let e = read(zero, 1 << 20).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        }
    }
}
