//! Progress and cancellation of long calls ([`crate::api::run`], [`crate::api::batch`]) through
//! an [`Observer`] (argmin's `Observe` pattern): the library reports how many units of work are
//! done and asks, between units, whether to stop; it never prints. Every method has a no-op
//! default, so [`Silent`] is an observer that watches nothing and never cancels.
//!
//! ```
//! use std::sync::atomic::{AtomicUsize, Ordering};
//! use codesign::progress::{Observer, Unit};
//!
//! /// Counts what is reported.
//! #[derive(Default)]
//! struct Count(AtomicUsize);
//!
//! impl Observer for Count {
//!     fn advance(&self, done: usize) {
//!         self.0.store(done, Ordering::Relaxed);
//!     }
//! }
//!
//! let c = Count::default();
//! c.start(Unit::Studies, 3, 0);
//! c.advance(2);
//! assert_eq!(c.0.load(Ordering::Relaxed), 2);
//! assert!(!c.cancelled());
//! ```

/// What is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Studies of a problem (and its exploration).
    Studies,
    /// Jobs of a batch.
    Jobs,
}

impl Unit {
    /// The unit's name in progress displays (`studies`, `jobs`).
    pub fn name(self) -> &'static str {
        match self {
            Unit::Studies => "studies",
            Unit::Jobs => "jobs",
        }
    }
}

/// Watches a long call. The methods may be called from worker threads (hence `Sync`).
pub trait Observer: Sync {
    /// Work of `total` units begins, `done` of them done already (re-used results).
    fn start(&self, _unit: Unit, _total: usize, _done: usize) {}

    /// `done` of the units are done.
    fn advance(&self, _done: usize) {}

    /// The work has ended (finished, failed or cancelled).
    fn finish(&self) {}

    /// Whether to stop: asked between units; a call that stops returns
    /// [`crate::api::Error::Cancelled`].
    fn cancelled(&self) -> bool {
        false
    }
}

/// An observer that watches nothing and never cancels.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {}

/// A call stopped because its [`Observer`] asked it to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;
