//! Reading input files with a size limit: a path in a problem file (which may come from
//! anywhere) can name `/dev/zero` or a huge file; reading stops one byte past the limit with a
//! clear error instead of filling the memory.

use std::io::Read;
use std::path::Path;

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
    fn an_endless_device_stops_at_the_limit() {
        let zero = Path::new("/dev/zero");
        if zero.exists() {
            let e = read(zero, 1 << 20).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        }
    }
}
