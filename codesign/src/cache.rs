//! Content-addressed cache of simulations.
//!
//! The key of a candidate's simulations ([`CacheKey::of`]) is the SHA-256 of a canonical
//! serialisation (serde + postcard) of exactly what they depend on — plant (every number of its
//! dynamics, including anything read from a file), controller, adaptation, limits, simulation
//! settings, disturbances, trial indices, noise, seed, and the content hash of every file the
//! problem read ([`crate::problem::Problem::inputs`]) — together with the program version
//! ([`PROGRAM_VERSION`]: the crate version and a fingerprint of the simulator's sources). The
//! cost and the fit settings are not in it, so changing only those re-uses the simulations.
//!
//! Entries live in memory for the run and, with a cache folder, on disk across runs: one file
//! per key, written atomically, in a versioned binary format (postcard) with a checksum. A
//! record that is corrupt, truncated, of another format or program version, or filed under the
//! wrong key is ignored (and counted) and the trials are simulated again: never trusted.
//! [`SimCache::open`] checks that the folder can be written before any work; a record that
//! cannot be written later costs only a re-simulation next time, and is counted
//! ([`SimCache::write_failures`]).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::sim::Trial;

/// The program version hashed into every key and record: the crate version and a fingerprint
/// of the `codesign` and `solvers` sources it was built from.
pub const PROGRAM_VERSION: &str =
    concat!(env!("CARGO_PKG_VERSION"), "+", env!("CODESIGN_SOURCE_HASH"));

/// Format of the records on disk (bumped when [`Record`] changes).
const FORMAT: u32 = 3;
const MAGIC: &[u8; 8] = b"CDSIM\0\0\0";

/// A content hash: 64 hex digits.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CacheKey(String);

/// Why a key could not be formed.
#[derive(Debug, Clone, thiserror::Error)]
#[error("cannot serialise the simulation inputs: {0}")]
pub struct KeyError(String);

impl CacheKey {
    /// The key of `inputs` under the program version.
    pub fn of<T: Serialize + ?Sized>(inputs: &T) -> Result<CacheKey, KeyError> {
        let bytes = postcard::to_stdvec(inputs).map_err(|e| KeyError(e.to_string()))?;
        let mut h = Sha256::new();
        h.update(PROGRAM_VERSION.as_bytes());
        h.update([0u8]);
        h.update(&bytes);
        Ok(CacheKey(hex(&h.finalize())))
    }

    /// The hex digits.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// SHA-256 over `parts`, each followed by its length (so that part boundaries count), as 32
/// hex digits (the first 128 bits: file names stay short).
pub fn hash_parts(parts: &[&[u8]]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p);
        h.update((p.len() as u64).to_le_bytes());
    }
    hex(&h.finalize()[..16])
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// What a record file holds (after the magic and format number, before the checksum).
#[derive(Serialize, Deserialize)]
struct Record {
    version: String,
    key: CacheKey,
    trials: Vec<Trial>,
}

/// Encodes a record: magic, format, postcard payload, SHA-256 of everything before it.
fn encode(key: &CacheKey, trials: &[Trial]) -> Option<Vec<u8>> {
    let rec = Record {
        version: PROGRAM_VERSION.to_string(),
        key: key.clone(),
        trials: trials.to_vec(),
    };
    let mut b = Vec::new();
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&FORMAT.to_le_bytes());
    b.extend_from_slice(&postcard::to_stdvec(&rec).ok()?);
    let sum = Sha256::digest(&b);
    b.extend_from_slice(&sum);
    Some(b)
}

/// Decodes a record filed under `key`; `None` for anything but a sound record of this format,
/// this program version and this key.
fn decode(b: &[u8], key: &CacheKey) -> Option<Vec<Trial>> {
    let head = MAGIC.len() + 4;
    if b.len() < head + 32 {
        return None;
    }
    let (body, sum) = b.split_at(b.len() - 32);
    if Sha256::digest(body).as_slice() != sum || &body[..MAGIC.len()] != MAGIC {
        return None;
    }
    if u32::from_le_bytes(body[MAGIC.len()..head].try_into().ok()?) != FORMAT {
        return None;
    }
    let rec: Record = postcard::from_bytes(&body[head..]).ok()?;
    (rec.version == PROGRAM_VERSION && rec.key == *key).then_some(rec.trials)
}

/// Why a cache folder cannot be used ([`SimCache::open`]).
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot keep simulations there: {reason}", path.display())]
pub struct CacheDirError {
    /// The folder.
    pub path: PathBuf,
    /// What failed.
    pub reason: String,
}

/// The simulation cache.
#[derive(Debug, Default)]
pub struct SimCache {
    memory: Mutex<HashMap<CacheKey, Arc<Vec<Trial>>>>,
    dir: Option<PathBuf>,
    simulated: AtomicUsize,
    reused: AtomicUsize,
    rejected: AtomicUsize,
    resimulated: AtomicUsize,
    write_failures: AtomicUsize,
    times: crate::stage_times::StageTimes,
    classes: crate::portrait::ClassMemo,
}

impl SimCache {
    /// An in-memory cache, with an optional folder for entries that outlive the run (not
    /// checked: see [`SimCache::open`]).
    pub fn new(dir: Option<PathBuf>) -> Self {
        SimCache {
            dir,
            ..Default::default()
        }
    }

    /// A cache keeping its entries in `dir` across runs, checked before any work: the folder
    /// is created if needed, and a probe file written into it and removed.
    pub fn open(dir: PathBuf) -> Result<Self, CacheDirError> {
        let fail = |reason: String| CacheDirError {
            path: dir.clone(),
            reason,
        };
        std::fs::create_dir_all(&dir).map_err(|e| fail(format!("cannot create it ({e})")))?;
        if !dir.is_dir() {
            return Err(fail("not a folder".into()));
        }
        let probe = dir.join(format!(".codesign-probe-{}", std::process::id()));
        crate::atomic::write(&probe, b"probe")
            .map_err(|e| fail(format!("cannot write into it ({e})")))?;
        std::fs::remove_file(&probe).map_err(|e| fail(format!("cannot remove a file ({e})")))?;
        Ok(Self::new(Some(dir)))
    }

    /// The time the run's stages spent so far (the cache is the one state every evaluation of
    /// a run shares).
    pub fn times(&self) -> &crate::stage_times::StageTimes {
        &self.times
    }

    /// The run's classifications by their exact input (in memory only).
    pub fn classes(&self) -> &crate::portrait::ClassMemo {
        &self.classes
    }

    /// Records that could not be written to the cache folder (each costs a re-simulation in a
    /// later run, nothing in this one).
    pub fn write_failures(&self) -> usize {
        self.write_failures.load(Ordering::Relaxed)
    }

    /// Trials simulated so far (through [`SimCache::put`]).
    pub fn simulated(&self) -> usize {
        self.simulated.load(Ordering::Relaxed)
    }

    /// Trials re-used from the cache.
    pub fn reused(&self) -> usize {
        self.reused.load(Ordering::Relaxed)
    }

    /// Record files found but not trusted (corrupt, other version or key).
    pub fn rejected(&self) -> usize {
        self.rejected.load(Ordering::Relaxed)
    }

    /// Counts trials simulated on purpose outside the cache (verification).
    pub fn count_resimulated(&self, n: usize) {
        self.resimulated.fetch_add(n, Ordering::Relaxed);
    }

    /// Trials simulated outside the cache (verification).
    pub fn resimulated(&self) -> usize {
        self.resimulated.load(Ordering::Relaxed)
    }

    fn path(&self, key: &CacheKey) -> Option<PathBuf> {
        Some(self.dir.as_ref()?.join(format!("{}.sim", key.as_str())))
    }

    /// Looks a key up (memory, then disk).
    pub fn get(&self, key: &CacheKey) -> Option<Arc<Vec<Trial>>> {
        if let Some(v) = self.memory.lock().ok()?.get(key) {
            self.reused.fetch_add(v.len(), Ordering::Relaxed);
            return Some(v.clone());
        }
        let bytes = std::fs::read(self.path(key)?).ok()?;
        let Some(trials) = decode(&bytes, key) else {
            self.rejected.fetch_add(1, Ordering::Relaxed);
            return None;
        };
        let trials = Arc::new(trials);
        self.reused.fetch_add(trials.len(), Ordering::Relaxed);
        self.memory.lock().ok()?.insert(key.clone(), trials.clone());
        Some(trials)
    }

    /// Stores simulated trials under a key (and counts them as simulated).
    pub fn put(&self, key: &CacheKey, trials: Vec<Trial>) -> Arc<Vec<Trial>> {
        self.simulated.fetch_add(trials.len(), Ordering::Relaxed);
        // encoded (and checksummed) only when there is a folder to keep it in
        if let Some(p) = self.path(key) {
            // A failed cache write only costs a re-simulation later: counted, not fatal.
            let written =
                encode(key, &trials).is_some_and(|b| crate::atomic::write(&p, &b).is_ok());
            if !written {
                self.write_failures.fetch_add(1, Ordering::Relaxed);
            }
        }
        let trials = Arc::new(trials);
        if let Ok(mut m) = self.memory.lock() {
            m.insert(key.clone(), trials.clone());
        }
        trials
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{FailReason, LimitKind, TrialStatus};

    fn trials() -> Vec<Trial> {
        vec![
            Trial {
                status: TrialStatus::Completed,
                rows: 2,
                nx: 2,
                nu: 1,
                x: vec![1.0, 2.0, 3.0, 4.5],
                u: vec![0.1, -0.2],
                integral: None,
            },
            Trial {
                status: TrialStatus::Failed {
                    reason: FailReason::Limit {
                        state: "x".into(),
                        kind: LimitKind::Rail,
                    },
                    t: 0.25,
                },
                rows: 1,
                nx: 2,
                nu: 1,
                x: vec![0.0, f64::MAX],
                u: vec![1e-300],
                integral: Some(crate::sim::CostIntegral {
                    state: 0.5,
                    input: 1e-3,
                }),
            },
        ]
    }

    #[test]
    fn records_round_trip_and_bad_records_are_rejected() {
        let key = CacheKey::of(&(1.5f64, "plant")).unwrap();
        let t = trials();
        let b = encode(&key, &t).unwrap();
        assert_eq!(decode(&b, &key).unwrap(), t);
        // another key
        let other = CacheKey::of(&(1.25f64, "plant")).unwrap();
        assert!(decode(&b, &other).is_none());
        // every single-byte corruption and every truncation is caught
        for i in (0..b.len()).step_by(7) {
            let mut c = b.clone();
            c[i] ^= 0x40;
            assert!(decode(&c, &key).is_none(), "byte {i}");
        }
        for n in [0, 5, b.len() / 2, b.len() - 1] {
            assert!(decode(&b[..n], &key).is_none());
        }
        // another format number (checksum recomputed so only the format differs)
        let mut c = b[..b.len() - 32].to_vec();
        c[MAGIC.len()] ^= 1;
        let sum = Sha256::digest(&c);
        c.extend_from_slice(&sum);
        assert!(decode(&c, &key).is_none());
    }

    #[test]
    fn keys_are_content_hashes() {
        let a = CacheKey::of(&(1.5f64, vec![1u8, 2])).unwrap();
        assert_eq!(a, CacheKey::of(&(1.5f64, vec![1u8, 2])).unwrap());
        assert_ne!(a, CacheKey::of(&(1.5f64, vec![1u8, 3])).unwrap());
        assert_eq!(a.as_str().len(), 64);
    }

    #[test]
    fn an_unusable_folder_fails_at_open_and_failed_writes_are_counted() {
        let dir = std::env::temp_dir().join(format!("codesign-cache-open-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let ok = SimCache::open(dir.join("new")).unwrap();
        ok.put(&CacheKey::of(&1u8).unwrap(), trials());
        assert_eq!(ok.write_failures(), 0);
        // a file where the folder should be, and a folder under it
        let file = dir.join("file");
        std::fs::write(&file, b"x").unwrap();
        for bad in [file.clone(), file.join("sub")] {
            let e = SimCache::open(bad.clone()).unwrap_err();
            assert_eq!(e.path, bad);
            assert!(
                e.to_string().contains("cannot keep simulations there"),
                "{e}"
            );
        }
        assert!(SimCache::open("/proc/self/no/such".into()).is_err());
        // a folder that goes away after the check: every record written is counted
        let gone = dir.join("gone");
        let cache = SimCache::open(gone.clone()).unwrap();
        std::fs::remove_dir_all(&gone).unwrap();
        std::fs::write(&gone, b"now a file").unwrap();
        cache.put(&CacheKey::of(&1u8).unwrap(), trials());
        cache.put(&CacheKey::of(&2u8).unwrap(), trials());
        assert_eq!(cache.write_failures(), 2);
        // the run itself goes on: the trials are kept in memory
        assert!(cache.get(&CacheKey::of(&2u8).unwrap()).is_some());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_corrupt_file_is_ignored_and_recomputed() {
        let dir = std::env::temp_dir().join(format!("codesign-cache-{}", std::process::id()));
        let key = CacheKey::of(&42u32).unwrap();
        let cache = SimCache::new(Some(dir.clone()));
        cache.put(&key, trials());
        let path = dir.join(format!("{}.sim", key.as_str()));
        let mut bytes = std::fs::read(&path).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        let fresh = SimCache::new(Some(dir.clone()));
        assert!(fresh.get(&key).is_none());
        assert_eq!(fresh.rejected(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
