//! Atomic file writes: write to a temporary name in the same folder, flush, then rename, so an
//! interrupted run never leaves a half-written output.
//!
//! The temporary name of `DIR/NAME` is `DIR/.NAME.PID.tmp` ([`temp_name`]). A process killed
//! between the create and the rename leaves that file behind (never a partial `NAME`);
//! [`remove_stale`] removes such leftovers, and the writers that own a folder call it before
//! they write there again (a batch its job and shard files, a run its report files).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (creating parent folders), flushed to the disk before
/// the rename.
pub fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_with(path, bytes, true)
}

/// [`write()`] without the flush to the disk: still atomic for the processes that read `path`
/// and against an interrupted run (the rename publishes a whole file or nothing), not durable
/// across a power cut. For outputs a rerun regenerates (the report folder), where a flush per
/// file would cost more than writing them.
pub fn write_unsynced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_with(path, bytes, false)
}

fn write_with(path: &Path, bytes: &[u8], sync: bool) -> std::io::Result<()> {
    if let Some(parent) = path.parent()
        && !parent.as_os_str().is_empty()
    {
        std::fs::create_dir_all(parent)?;
    }
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = path.with_file_name(temp_name(&name, std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// The temporary name that [`write()`] uses for a file named `name` in process `pid`.
pub fn temp_name(name: &str, pid: u32) -> String {
    format!(".{name}.{pid}.tmp")
}

/// The target name and process id of a temporary name of [`write()`]'s pattern.
pub fn parse_temp_name(file_name: &str) -> Option<(&str, u32)> {
    let rest = file_name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (name, pid) = rest.rsplit_once('.')?;
    if name.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((name, pid.parse().ok()?))
}

/// Whether process `pid` runs on this machine (this process always does). Where the system
/// cannot tell (no `/proc`), every other process counts as gone.
fn alive(pid: u32) -> bool {
    pid == std::process::id()
        || (Path::new("/proc/self").exists() && Path::new(&format!("/proc/{pid}")).exists())
}

/// The temporary files of [`write()`]'s pattern in `dir` (none when it does not exist), sorted.
pub fn temp_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = entries
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_str()
                .is_some_and(|n| parse_temp_name(n).is_some())
                && e.file_type().is_ok_and(|t| t.is_file())
        })
        .map(|e| e.path())
        .collect();
    out.sort();
    out
}

/// Removes the temporary files that [`write()`] left in `dir` for targets named so that
/// `owned(name)` holds, except those of a process still running on this machine (which may be
/// about to rename its file). Returns how many were removed; a folder that does not exist has
/// none.
pub fn remove_stale(dir: &Path, owned: impl Fn(&str) -> bool) -> std::io::Result<usize> {
    let mut removed = 0;
    for p in temp_files(dir) {
        let Some((name, pid)) = p
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(parse_temp_name)
        else {
            continue;
        };
        if !owned(name) || alive(pid) {
            continue;
        }
        match std::fs::remove_file(&p) {
            Ok(()) => removed += 1,
            // Another process removed it first.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    #[test]
    fn temp_names_round_trip() {
        let n = super::temp_name("ab.json", 42);
        assert_eq!(n, ".ab.json.42.tmp");
        assert_eq!(super::parse_temp_name(&n), Some(("ab.json", 42)));
        for bad in [
            ".x.tmp",
            "x.1.tmp",
            ".x.1a.tmp",
            "..1.tmp",
            ".x.1.tmpx",
            ".x.99999999999.tmp",
        ] {
            assert_eq!(super::parse_temp_name(bad), None, "{bad}");
        }
    }

    #[test]
    fn stale_temp_files_of_owned_targets_go() {
        let dir = std::env::temp_dir().join(format!("codesign-stale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // pid 0 is never a process this could race with (and never has a /proc entry).
        let dead = super::temp_name("a.json", 0);
        let other = super::temp_name("b.json", 0);
        let mine = super::temp_name("a.json", std::process::id());
        for n in [&dead, &other, &mine, &"a.json".to_string()] {
            std::fs::write(dir.join(n), b"x").unwrap();
        }
        assert_eq!(super::temp_files(&dir).len(), 3);
        let removed = super::remove_stale(&dir, |n| n == "a.json").unwrap();
        assert_eq!(removed, 1);
        assert!(!dir.join(&dead).exists());
        assert!(dir.join(&other).exists() && dir.join(&mine).exists());
        assert!(dir.join("a.json").exists());
        assert_eq!(super::remove_stale(&dir.join("none"), |_| true).unwrap(), 0);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn writes_and_replaces() {
        let dir = std::env::temp_dir().join(format!("codesign-atomic-{}", std::process::id()));
        let p = dir.join("a").join("f.txt");
        super::write(&p, b"one").unwrap();
        super::write(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let leftovers: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(leftovers.len(), 1);
        let _ = std::fs::remove_dir_all(dir);
    }
}
