//! Steps 1-2 of the method: template fitting and classification of a phase portrait.
//!
//! Given one DoF's trajectory `(q(t), qdot(t))` ([`Portrait`]), [`classify`] fits every
//! template family of the paper's Table 1 ([`Family`]) by nonlinear least squares of eq (5),
//! `C = integral (q - qhat)^2 + (qdot - qhatdot)^2 dt` (trapezoid weights, time from the window
//! start), and decides the class with a rule that copes with the families being nested
//! ([`DecisionRule`]; the paper's plain `argmin C` is reported alongside), cross-checked with
//! the eigenvalues of a fitted linear model ([`LinearModel`]).
//!
//! A **recording** goes through [`classify_record`] instead ([`Record`]: times, position and,
//! where a sensor gives one, the measured velocity). Without a velocity the templates are
//! fitted to the position alone (no derivative of noisy data decides anything); with a noisy
//! measured velocity both are fitted, each weighted by its estimated noise; a clean record
//! with a velocity is fitted as eq (5), with `classify`'s numbers. The result
//! ([`RecordClassification`]) adds the estimated noise ([`noise`]), the method, the velocity
//! reference of eq (5)'s `C` (a Savitzky-Golay derivative with a noise-aware window), BIC
//! weights per family, the decided family's **confidence**, and the families the record cannot
//! tell apart (`ambiguous`). [`synthetic`] draws seeded records of known class for tests.
//!
//! - [`family`]: the [`Family`] enum and the [`Template`] trait; one file per family
//!   ([`spiral`], [`centre`], [`star`], [`improper`], [`node`], [`saddle`]).
//! - `fitter` (internal): variable projection plus bounded Levenberg-Marquardt from
//!   [`solvers::lsq`], deterministic multi-start, coarse-to-fine on long records.
//! - [`basis`]: time grids and exponential/oscillation recurrences.
//! - [`settings`], [`window`], [`linear_model`], [`mod@derivative`] (Savitzky-Golay velocity for
//!   records without one), [`noise`], [`synthetic`], [`error`].
//!
//! ```
//! use codesign::fit::{classify, Family, FitSettings, Portrait};
//! let t: Vec<f64> = (0..1001).map(|i| i as f64 * 0.004).collect();
//! let q: Vec<f64> = t.iter().map(|&t| (-0.8 * t).exp() * (5.0 * t).cos()).collect();
//! let qd: Vec<f64> = t.iter().map(|&t| (-0.8 * t).exp() * (-0.8 * (5.0 * t).cos() - 5.0 * (5.0 * t).sin())).collect();
//! let c = classify(&Portrait::new(&t, &q, &qd), &FitSettings::default()).unwrap();
//! assert_eq!(c.best, Family::Spiral);
//! assert!((c.best_fit().param("w").unwrap() - 5.0).abs() < 1e-6);
//! ```

pub mod basis;
pub mod centre;
mod classify;
mod core;
pub mod derivative;
pub mod error;
pub mod family;
mod fitter;
pub mod improper;
pub mod linear_model;
pub mod node;
pub mod noise;
mod record;
pub mod saddle;
pub mod settings;
pub mod spiral;
pub mod star;
pub mod synthetic;
mod text;
pub mod window;

pub use classify::{Classification, FamilyFit, Portrait, WindowInfo, classify};
pub use derivative::{SavitzkyGolay, derivative};
pub use error::FitError;
pub use family::{Family, Hints, Scales, Template, Variant, template};
pub use linear_model::LinearModel;
pub use record::{
    Method, NoiseLevels, Record, RecordClassification, RecordSettings, VelocitySource, VelocityUse,
    classify_record,
};
pub use settings::{DecisionRule, FitSettings, Window};
