//! Force laws of physical components: the generalised force a component applies at a DoF as a
//! function of the DoF's position and velocity. The component library (names, units, bounds,
//! the classes each renders) maps onto these laws.
//!
//! Three laws are built in (linear, Duffing, magnet); a user's law is an expression
//! ([`ExpressionLaw`], e.g. `-k * sin(q) - c * qd`) or a measured table ([`TableLaw`]). Every law
//! gives its force on the trial's hot path, its exact linearisation (for the exact path and the
//! linearised loop) and whether it is affine (then the exact path applies).
//!
//! A law's serde form is canonical (it is what a cache key hashes): the built-in laws by their
//! fields, an expression by its source text and constants, a table by its contents and scale,
//! each tagged `"law"`.
//!
//! An undefined force (`ln` of a negative number, a position outside a table without
//! extrapolation) is NaN: the state turns non-finite and the trial fails, with
//! [`ForceLaw::diagnose`]'s reason (`crate::sim::FailReason::Force`).

mod expression;
mod table;

use serde::{Deserialize, Serialize};

pub use expression::{BindError, ExpressionLaw, VARIABLES};
pub use table::{ForceTable, TableExtrapolation, TableLaw};

/// A generalised force law `F(q, qd)` at one DoF. `q` is the DoF's position, `qd` its velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceLaw {
    /// Kelvin-Voigt visco-elastic element: `F = -k (q - q0) - c qd` (a spring when `c = 0`, a
    /// damper when `k = 0`, negative stiffness when `k < 0`).
    Linear {
        /// Stiffness (N/m or N m/rad).
        k: f64,
        /// Damping (N s/m or N m s/rad).
        c: f64,
        /// Rest position.
        q0: f64,
    },
    /// Hardening/softening Duffing spring with damping: `F = -k q - k3 q^3 - c qd`.
    Duffing {
        /// Linear stiffness.
        k: f64,
        /// Cubic stiffness (`> 0` hardening, `< 0` softening).
        k3: f64,
        /// Damping.
        c: f64,
    },
    /// Magnet facing the DoF at `q0`: bounded force
    /// `F = -polarity * f_max * 2 u / (1 + u^2)`, `u = (q - q0) / d`: peak `f_max` at
    /// `|q - q0| = d`, stiffness `2 polarity f_max / d` at `q0`, decaying away from it.
    /// `polarity = +1` attracts (restoring), `-1` repels (negative stiffness).
    Magnet {
        /// Peak force (N or N m), `>= 0`.
        f_max: f64,
        /// Length scale of the field (m or rad), `> 0`.
        d: f64,
        /// Position of the magnet.
        q0: f64,
        /// `+1` attracting, `-1` repelling.
        polarity: f64,
    },
    /// A formula in `q`, `qd` and constants.
    Expression(ExpressionLaw),
    /// A measured curve or surface times a scale.
    Table(TableLaw),
}

impl ForceLaw {
    /// The generalised force.
    #[inline]
    pub fn force(&self, q: f64, qd: f64) -> f64 {
        match self {
            &ForceLaw::Linear { k, c, q0 } => -k * (q - q0) - c * qd,
            &ForceLaw::Duffing { k, k3, c } => -k * q - k3 * q * q * q - c * qd,
            &ForceLaw::Magnet {
                f_max,
                d,
                q0,
                polarity,
            } => {
                let u = (q - q0) / d;
                -polarity * f_max * 2.0 * u / (1.0 + u * u)
            }
            ForceLaw::Expression(e) => e.force(q, qd),
            ForceLaw::Table(t) => t.force(q, qd),
        }
    }

    /// Whether the law is affine in `(q, qd)`: then `F = f0 - k q - c qd` exactly. An
    /// expression is affine when its folded form is (decided soundly) and its linearisation is
    /// finite; a table never is.
    pub fn is_linear(&self) -> bool {
        match self {
            ForceLaw::Linear { .. } => true,
            ForceLaw::Duffing { k3, .. } => *k3 == 0.0,
            ForceLaw::Magnet { f_max, .. } => *f_max == 0.0,
            ForceLaw::Expression(e) => {
                let (f0, k, c) = self.linearise(0.0);
                e.is_affine() && f0.is_finite() && k.is_finite() && c.is_finite()
            }
            ForceLaw::Table(_) => false,
        }
    }

    /// Whether the law is identically zero for every `(q, qd)`: then the component is not
    /// there, and a loop with it is the unadapted loop (simulated, and cached, as such). Decided
    /// soundly: an expression only when affine with a zero linearisation, a table never (outside
    /// its range it is undefined even at scale 0).
    pub fn is_null(&self) -> bool {
        match *self {
            ForceLaw::Linear { k, c, .. } => k == 0.0 && c == 0.0,
            ForceLaw::Duffing { k, k3, c } => k == 0.0 && k3 == 0.0 && c == 0.0,
            ForceLaw::Magnet { f_max, .. } => f_max == 0.0,
            ForceLaw::Expression(ref e) => e.is_affine() && self.linearise(0.0) == (0.0, 0.0, 0.0),
            ForceLaw::Table(_) => false,
        }
    }

    /// The law's tag in files and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            ForceLaw::Linear { .. } => "linear",
            ForceLaw::Duffing { .. } => "duffing",
            ForceLaw::Magnet { .. } => "magnet",
            ForceLaw::Expression(_) => "expression",
            ForceLaw::Table(_) => "table",
        }
    }

    /// Why the force at `(q, qd)` is not a finite number, if it is not: for a table outside its
    /// range, the range; otherwise the value and where it was evaluated.
    pub fn diagnose(&self, q: f64, qd: f64) -> Option<String> {
        let f = self.force(q, qd);
        if f.is_finite() {
            return None;
        }
        if let ForceLaw::Table(t) = self
            && let Some(why) = t.table().out_of_range(q, qd)
        {
            return Some(why);
        }
        let what = match self {
            ForceLaw::Expression(e) => format!("the force {:?}", e.source()),
            _ => format!("the {} force", self.name()),
        };
        Some(format!("{what} is {f} at q = {q}, qd = {qd}"))
    }

    /// The force and its partial derivatives `(F, dF/dq, dF/dqd)` at any `(q, qd)`: analytic for
    /// the built-in laws, forward-mode derivatives for expressions, the interpolant's slopes for
    /// tables.
    pub fn gradient(&self, q: f64, qd: f64) -> (f64, f64, f64) {
        let f = self.force(q, qd);
        match *self {
            ForceLaw::Expression(ref e) => e.force_and_gradient(q, qd),
            ForceLaw::Table(ref t) => t.force_and_gradient(q, qd),
            ForceLaw::Linear { k, c, .. } => (f, -k, -c),
            ForceLaw::Duffing { k, k3, c } => (f, -k - 3.0 * k3 * q * q, -c),
            ForceLaw::Magnet {
                f_max,
                d,
                q0,
                polarity,
            } => {
                let u = (q - q0) / d;
                let den = 1.0 + u * u;
                (
                    f,
                    -polarity * f_max * 2.0 * (1.0 - u * u) / (den * den) / d,
                    0.0,
                )
            }
        }
    }

    /// Linearisation about `q = q_eq, qd = 0`: `(f0, k_eff, c_eff)` with
    /// `F ~ f0 - k_eff (q - q_eq) - c_eff qd`. Exact for every law: analytic for the built-in
    /// ones, forward-mode derivatives for expressions, the interpolant's slopes for tables.
    pub fn linearise(&self, q_eq: f64) -> (f64, f64, f64) {
        match *self {
            ForceLaw::Expression(ref e) => {
                let (f, dq, dqd) = e.force_and_gradient(q_eq, 0.0);
                (f, -dq, -dqd)
            }
            ForceLaw::Table(ref t) => {
                let (f, dq, dqd) = t.force_and_gradient(q_eq, 0.0);
                (f, -dq, -dqd)
            }
            ForceLaw::Linear { k, c, .. } => (self.force(q_eq, 0.0), k, c),
            ForceLaw::Duffing { k, k3, c } => {
                (self.force(q_eq, 0.0), k + 3.0 * k3 * q_eq * q_eq, c)
            }
            ForceLaw::Magnet {
                f_max,
                d,
                q0,
                polarity,
            } => {
                let u = (q_eq - q0) / d;
                let den = 1.0 + u * u;
                let dfdu = -polarity * f_max * 2.0 * (1.0 - u * u) / (den * den);
                (self.force(q_eq, 0.0), -dfdu / d, 0.0)
            }
        }
    }
}

impl From<ExpressionLaw> for ForceLaw {
    fn from(e: ExpressionLaw) -> ForceLaw {
        ForceLaw::Expression(e)
    }
}

impl From<TableLaw> for ForceLaw {
    fn from(t: TableLaw) -> ForceLaw {
        ForceLaw::Table(t)
    }
}

/// A force law attached to one DoF of a plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AppliedForce {
    /// DoF index in the plant's DoF list.
    pub dof: usize,
    /// State index of the DoF's position.
    pub position: usize,
    /// State index of the DoF's velocity.
    pub velocity: usize,
    /// The law.
    pub law: ForceLaw,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linearisations_match_finite_differences() {
        let laws = [
            ForceLaw::Linear {
                k: 3.0,
                c: 0.5,
                q0: 0.1,
            },
            ForceLaw::Duffing {
                k: 2.0,
                k3: 5.0,
                c: 0.2,
            },
            ForceLaw::Magnet {
                f_max: 1.5,
                d: 0.05,
                q0: 0.01,
                polarity: 1.0,
            },
            ForceLaw::Magnet {
                f_max: 1.5,
                d: 0.05,
                q0: 0.0,
                polarity: -1.0,
            },
        ];
        for law in laws {
            for q in [0.0, 0.03, -0.2] {
                let (f0, k, c) = law.linearise(q);
                let h = 1e-6;
                let kfd = -(law.force(q + h, 0.0) - law.force(q - h, 0.0)) / (2.0 * h);
                let cfd = -(law.force(q, h) - law.force(q, -h)) / (2.0 * h);
                assert!((f0 - law.force(q, 0.0)).abs() < 1e-14);
                assert!(
                    (k - kfd).abs() < 1e-5 * kfd.abs().max(1.0),
                    "{law:?} q={q}: {k} vs {kfd}"
                );
                assert!((c - cfd).abs() < 1e-6, "{law:?}");
                // the partial derivatives anywhere, moving too
                let qd = 0.7;
                let (f, dq, dqd) = law.gradient(q, qd);
                let dq_fd = (law.force(q + h, qd) - law.force(q - h, qd)) / (2.0 * h);
                let dqd_fd = (law.force(q, qd + h) - law.force(q, qd - h)) / (2.0 * h);
                assert_eq!(f, law.force(q, qd));
                assert!((dq - dq_fd).abs() < 1e-5 * dq_fd.abs().max(1.0), "{law:?}");
                assert!((dqd - dqd_fd).abs() < 1e-6, "{law:?}");
            }
        }
    }

    #[test]
    fn null_laws_are_exactly_the_zero_force() {
        let null = [
            ForceLaw::Linear {
                k: 0.0,
                c: 0.0,
                q0: 0.3,
            },
            ForceLaw::Duffing {
                k: 0.0,
                k3: 0.0,
                c: 0.0,
            },
            ForceLaw::Magnet {
                f_max: 0.0,
                d: 0.01,
                q0: 0.0,
                polarity: 1.0,
            },
        ];
        for law in null {
            assert!(law.is_null(), "{law:?}");
            for q in [-1.0, 0.0, 0.7] {
                assert_eq!(law.force(q, 2.0), 0.0);
            }
        }
        let acting = [
            ForceLaw::Linear {
                k: 0.0,
                c: 1e-9,
                q0: 0.0,
            },
            ForceLaw::Duffing {
                k: 0.0,
                k3: 1.0,
                c: 0.0,
            },
        ];
        assert!(acting.iter().all(|l| !l.is_null()));
    }

    #[test]
    fn magnet_is_bounded_and_peaks_at_d() {
        let m = ForceLaw::Magnet {
            f_max: 2.0,
            d: 0.1,
            q0: 0.0,
            polarity: 1.0,
        };
        let peak = m.force(0.1, 0.0).abs();
        assert!((peak - 2.0).abs() < 1e-12);
        for i in -100..100 {
            assert!(m.force(i as f64 * 0.013, 0.0).abs() <= 2.0 + 1e-12);
        }
        // attracting: restoring force towards q0
        assert!(m.force(0.05, 0.0) < 0.0);
    }
}
