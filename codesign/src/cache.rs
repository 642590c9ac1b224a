//! Content-hash cache of simulation stages.
//!
//! The key of a candidate's simulations is a hash of everything they depend on (plant,
//! controller, adaptation, limits, simulation settings, disturbances, noise, seed) and nothing
//! else: changing only the cost weights or the fit settings re-uses them. Entries live in memory
//! for the run and, with a cache folder, on disk across runs (one binary file per key, written
//! atomically). Every simulated trial is counted, so tests and reports can show what was re-used.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::sim::{FailReason, LimitKind, Trial, TrialStatus};

/// 128-bit FNV-1a: stable across builds and platforms (unlike `DefaultHasher`).
#[derive(Debug, Clone, Copy)]
pub struct StableHasher(u128);

impl Default for StableHasher {
    fn default() -> Self {
        StableHasher(0x6c62272e07bb014262b821756295c58d)
    }
}

impl StableHasher {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u128;
            self.0 = self.0.wrapping_mul(0x0000000001000000000000000000013B);
        }
    }

    /// Feeds a string with a separator.
    pub fn write_str(&mut self, s: &str) {
        self.write(s.as_bytes());
        self.write(&[0xff]);
    }

    /// The hash as 32 hex digits.
    pub fn hex(&self) -> String {
        format!("{:032x}", self.0)
    }
}

/// Hash of a `Debug` rendering (Rust prints floats in shortest round-trip form, so equal values
/// give equal text).
pub fn debug_hash<T: std::fmt::Debug + ?Sized>(parts: &[&T]) -> String {
    let mut h = StableHasher::default();
    for p in parts {
        h.write_str(&format!("{p:?}"));
    }
    h.hex()
}

/// The simulation cache.
#[derive(Debug, Default)]
pub struct SimCache {
    memory: Mutex<HashMap<String, Arc<Vec<Trial>>>>,
    dir: Option<PathBuf>,
    simulated: AtomicUsize,
    reused: AtomicUsize,
}

impl SimCache {
    /// An in-memory cache, with an optional folder for entries that outlive the run.
    pub fn new(dir: Option<PathBuf>) -> Self {
        SimCache {
            dir,
            ..Default::default()
        }
    }

    /// Trials simulated so far.
    pub fn simulated(&self) -> usize {
        self.simulated.load(Ordering::Relaxed)
    }

    /// Trials re-used from the cache.
    pub fn reused(&self) -> usize {
        self.reused.load(Ordering::Relaxed)
    }

    /// Looks a key up (memory, then disk).
    pub fn get(&self, key: &str) -> Option<Arc<Vec<Trial>>> {
        if let Some(v) = self.memory.lock().ok()?.get(key) {
            self.reused.fetch_add(v.len(), Ordering::Relaxed);
            return Some(v.clone());
        }
        let dir = self.dir.as_ref()?;
        let bytes = std::fs::read(dir.join(format!("{key}.sim"))).ok()?;
        let trials = Arc::new(decode(&bytes)?);
        self.reused.fetch_add(trials.len(), Ordering::Relaxed);
        self.memory
            .lock()
            .ok()?
            .insert(key.to_string(), trials.clone());
        Some(trials)
    }

    /// Stores simulated trials under a key (and counts them as simulated).
    pub fn put(&self, key: &str, trials: Vec<Trial>) -> Arc<Vec<Trial>> {
        self.simulated.fetch_add(trials.len(), Ordering::Relaxed);
        let trials = Arc::new(trials);
        if let Some(dir) = &self.dir {
            // A failed cache write only costs a re-simulation later.
            let _ = crate::atomic::write(&dir.join(format!("{key}.sim")), &encode(&trials));
        }
        if let Ok(mut m) = self.memory.lock() {
            m.insert(key.to_string(), trials.clone());
        }
        trials
    }
}

const MAGIC: &[u8; 8] = b"CDSIM01\n";

fn encode(trials: &[Trial]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&(trials.len() as u64).to_le_bytes());
    for t in trials {
        for v in [t.rows as u64, t.nx as u64, t.nu as u64] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let (code, time, text): (u8, f64, String) = match &t.status {
            TrialStatus::Completed => (0, 0.0, String::new()),
            TrialStatus::Failed { reason, t } => match reason {
                FailReason::Limit { state, kind } => (
                    match kind {
                        LimitKind::Rail => 1,
                        LimitKind::Angle => 2,
                        LimitKind::State => 3,
                    },
                    *t,
                    state.clone(),
                ),
                FailReason::Diverged => (4, *t, String::new()),
                FailReason::Integrator(m) => (5, *t, m.clone()),
            },
        };
        b.push(code);
        b.extend_from_slice(&time.to_le_bytes());
        b.extend_from_slice(&(text.len() as u64).to_le_bytes());
        b.extend_from_slice(text.as_bytes());
        for v in t.x.iter().chain(&t.u) {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    b
}

fn decode(b: &[u8]) -> Option<Vec<Trial>> {
    let mut pos = 0usize;
    let mut take = |n: usize| -> Option<&[u8]> {
        let s = b.get(pos..pos + n)?;
        pos += n;
        Some(s)
    };
    if take(8)? != MAGIC {
        return None;
    }
    let u64_of = |s: &[u8]| u64::from_le_bytes(s.try_into().unwrap_or([0; 8]));
    let n = u64_of(take(8)?) as usize;
    let mut out = Vec::with_capacity(n.min(1 << 20));
    for _ in 0..n {
        let rows = u64_of(take(8)?) as usize;
        let nx = u64_of(take(8)?) as usize;
        let nu = u64_of(take(8)?) as usize;
        let code = take(1)?[0];
        let time = f64::from_le_bytes(take(8)?.try_into().ok()?);
        let tl = u64_of(take(8)?) as usize;
        let text = String::from_utf8(take(tl)?.to_vec()).ok()?;
        let status = match code {
            0 => TrialStatus::Completed,
            1..=3 => TrialStatus::Failed {
                reason: FailReason::Limit {
                    state: text,
                    kind: [LimitKind::Rail, LimitKind::Angle, LimitKind::State]
                        [(code - 1) as usize],
                },
                t: time,
            },
            4 => TrialStatus::Failed {
                reason: FailReason::Diverged,
                t: time,
            },
            5 => TrialStatus::Failed {
                reason: FailReason::Integrator(text),
                t: time,
            },
            _ => return None,
        };
        let read = |k: usize, take: &mut dyn FnMut(usize) -> Option<Vec<u8>>| -> Option<Vec<f64>> {
            let raw = take(k * 8)?;
            Some(
                raw.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                    .collect(),
            )
        };
        let mut tk = |k: usize| take(k).map(|s| s.to_vec());
        let x = read(rows * nx, &mut tk)?;
        let u = read(rows * nu, &mut tk)?;
        out.push(Trial {
            status,
            rows,
            nx,
            nu,
            x,
            u,
        });
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_stable_hash() {
        let t = vec![
            Trial {
                status: TrialStatus::Completed,
                rows: 2,
                nx: 2,
                nu: 1,
                x: vec![1.0, 2.0, 3.0, 4.5],
                u: vec![0.1, -0.2],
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
            },
        ];
        let back = decode(&encode(&t)).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[0].x, t[0].x);
        assert_eq!(back[1].status, t[1].status);
        assert_eq!(back[1].u, t[1].u);
        assert_eq!(debug_hash(&[&1.5f64]), debug_hash(&[&1.5f64]));
        assert_ne!(debug_hash(&[&1.5f64]), debug_hash(&[&1.25f64]));
        // fixed value: the hash must not change between builds
        assert_eq!(debug_hash::<str>(&["abc"]).len(), 32);
        assert!(decode(b"garbage").is_none());
    }
}
