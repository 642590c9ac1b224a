//! The template families of the paper's Table 1 behind one trait.
//!
//! Every family is linear in its amplitudes `(a, b)`: `qhat(t) = sum_l c_l phi_l(theta, t)`, so a
//! family only describes its basis columns `phi_l` (for `q` and for `qdot`) as functions of its
//! one or two nonlinear parameters `theta`, their derivatives, and the box on `theta` that keeps
//! it inside its class. The fitter (the internal `fitter` module) eliminates the amplitudes by variable
//! projection. Adding a family (Duffing, van der Pol) is one file, one impl, one [`Family`]
//! variant and one arm in [`template`].

use std::fmt;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::basis::Grid;

/// A template family (a class of phase portrait, Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Complex conjugate eigenvalues with non-zero real part: `e^{chi t}(a cos wt + b sin wt)`.
    Spiral,
    /// Imaginary eigenvalues: `a cos wt + b sin wt`.
    Centre,
    /// A repeated real eigenvalue with two eigenvectors: `a e^{l t}`.
    Star,
    /// A repeated real eigenvalue with one eigenvector: `(a + b t) e^{l t}`.
    Improper,
    /// Distinct real eigenvalues of the same sign: `a e^{l1 t} + b e^{l2 t}`.
    Node,
    /// Real eigenvalues of opposite signs: `a e^{l1 t} + b e^{l2 t}`, `l1 < 0 < l2`.
    Saddle,
}

impl Family {
    /// All families, in the order of Table 1 (and of [`super::Classification::fits`]).
    pub const ALL: [Family; 6] = [
        Family::Spiral,
        Family::Centre,
        Family::Star,
        Family::Improper,
        Family::Node,
        Family::Saddle,
    ];

    /// The snake-case name (as in files and JSON).
    pub fn name(self) -> &'static str {
        match self {
            Family::Spiral => "spiral",
            Family::Centre => "centre",
            Family::Star => "star",
            Family::Improper => "improper",
            Family::Node => "node",
            Family::Saddle => "saddle",
        }
    }

    /// The family's template.
    pub fn template(self) -> &'static dyn Template {
        template(self)
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which sign of the real parts a fit is restricted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variant {
    /// Decaying (real parts <= 0). The only variant of the centre and the saddle.
    Stable,
    /// Growing (real parts >= 0).
    Unstable,
}

/// Scales of the window that set the families' boxes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Window length T (s).
    pub span: f64,
    /// Smallest sample spacing (s).
    pub dt: f64,
    /// Lowest angular frequency of a spiral or centre (rad/s).
    pub w_min: f64,
    /// Highest angular frequency (Nyquist of the finest spacing, rad/s).
    pub w_max: f64,
    /// Smallest separation `|l1 - l2|` of a node or saddle (1/s).
    pub delta: f64,
    /// Fastest decay rate (1/s).
    pub decay_max: f64,
    /// Fastest growth rate (1/s), kept small enough that `e^{rate T}` stays representable.
    pub growth_max: f64,
}

impl Scales {
    /// Log-spaced rates between `lo` and `hi` (both positive), `n >= 2` of them.
    pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
        let (a, b) = (lo.ln(), hi.max(lo).ln());
        (0..n)
            .map(|i| (a + (b - a) * i as f64 / (n - 1).max(1) as f64).exp())
            .collect()
    }
}

/// Start hints derived from the data.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Hints {
    /// Eigenvalues of the linear model `qdd = alpha q + beta qdot`.
    pub eigenvalues: Option<[Complex64; 2]>,
    /// Angular frequency from the zero crossings of `q`, if it crosses at least twice.
    pub w_crossings: Option<f64>,
}

/// A template family: basis columns, their derivatives, and the box that keeps it in class.
///
/// Column layout (shared with [`solvers::lsq::SeparableModel`]): with `n` samples each column has
/// `2n` rows, the `n` values of `phi_l(t_i)` followed by the `n` values of `d phi_l / dt (t_i)`;
/// `phi` holds the `k` columns one after another and `dphi` holds `d phi_l / d theta_j` at column
/// `j k + l`.
pub trait Template: Send + Sync {
    /// The family.
    fn family(&self) -> Family;
    /// Number of nonlinear parameters `theta` (1 or 2).
    fn n_nonlinear(&self) -> usize;
    /// Number of amplitudes (1 or 2).
    fn n_linear(&self) -> usize;
    /// The variants the family has.
    fn variants(&self) -> &'static [Variant];
    /// Box `(lower, upper)` on `theta` for a variant.
    fn bounds(&self, s: &Scales, v: Variant) -> (Vec<f64>, Vec<f64>);
    /// Candidate starts for `theta` (inside the box; the fitter keeps the best few).
    fn starts(&self, s: &Scales, h: &Hints, v: Variant) -> Vec<Vec<f64>>;
    /// Fills the basis columns on `grid` (see the layout above).
    fn columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]);
    /// Fills the `theta` derivatives of the columns, given the columns `phi` at `theta`.
    fn derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]);
    /// The position rows only, `n` per column: the same numbers as the first `n` rows of each
    /// column of [`Self::columns`] (position-only fits skip the velocity rows).
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]);
    /// The position rows of [`Self::derivatives`] (`n` per column), given `phi` from
    /// [`Self::position_columns`] at the same `theta`.
    fn position_derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]);
    /// Fills the combinations `u_j = sum_l c_l d phi_l / d theta_j` of the derivative columns
    /// directly (`u[j m + i]`, `m = 2n` rows), with the very numbers of summing
    /// [`Self::derivatives`] by [`solvers::lsq::combine`], and returns `true`; `false` (the
    /// default): not provided, the fitter uses [`Self::derivatives`].
    fn combined(
        &self,
        _theta: &[f64],
        _grid: &Grid,
        _phi: &[f64],
        _c: &[f64],
        _u: &mut [f64],
    ) -> bool {
        false
    }
    /// The position rows of [`Self::combined`] (`m = n`), given `phi` from
    /// [`Self::position_columns`].
    fn position_combined(
        &self,
        _theta: &[f64],
        _grid: &Grid,
        _phi: &[f64],
        _c: &[f64],
        _u: &mut [f64],
    ) -> bool {
        false
    }
    /// Named parameters in the paper's form (nonlinear first, then amplitudes `a`, `b`).
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)>;
    /// The two eigenvalues the template encodes.
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2];
}

/// The template of a family (the one factory).
pub fn template(f: Family) -> &'static dyn Template {
    match f {
        Family::Spiral => &super::spiral::Spiral,
        Family::Centre => &super::centre::Centre,
        Family::Star => &super::star::Star,
        Family::Improper => &super::improper::Improper,
        Family::Node => &super::node::Node,
        Family::Saddle => &super::saddle::Saddle,
    }
}

/// Signed rate for a variant: `-r` for stable, `+r` for unstable.
pub(crate) fn signed(v: Variant, r: f64) -> f64 {
    match v {
        Variant::Stable => -r,
        Variant::Unstable => r,
    }
}

/// Rate box for a variant: `[-decay_max, 0]` or `[0, growth_max]`.
pub(crate) fn rate_box(s: &Scales, v: Variant) -> (f64, f64) {
    match v {
        Variant::Stable => (-s.decay_max, 0.0),
        Variant::Unstable => (0.0, s.growth_max),
    }
}

/// Candidate rate magnitudes: the hint rates plus a log grid from `0.05 / T` to the box edge.
pub(crate) fn rate_candidates(s: &Scales, h: &Hints, v: Variant, n: usize) -> Vec<f64> {
    let hi = match v {
        Variant::Stable => s.decay_max.min(200.0 / s.span),
        Variant::Unstable => s.growth_max,
    };
    let mut r = Scales::log_grid(0.05 / s.span, hi, n);
    if let Some(ev) = h.eigenvalues {
        for e in ev {
            let re = e.re;
            if re.is_finite() && (re < 0.0) == (v == Variant::Stable) && re != 0.0 {
                r.push(re.abs().min(hi));
            }
        }
    }
    r
}

/// A class name that is none of the six (from `Family`'s [`FromStr`](std::str::FromStr)).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown class {given:?}: expected one of spiral, centre, star, improper, node, saddle")]
pub struct UnknownFamily {
    /// What was given.
    pub given: String,
}

impl std::str::FromStr for Family {
    type Err = UnknownFamily;

    /// A class by its name (`spiral`, ...), ignoring case and surrounding blanks.
    fn from_str(s: &str) -> Result<Family, UnknownFamily> {
        let t = s.trim().to_ascii_lowercase();
        Family::ALL
            .into_iter()
            .find(|f| f.name() == t)
            .ok_or_else(|| UnknownFamily {
                given: s.to_string(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The combined derivative rows of every family are the very numbers the solver forms from
    /// the derivative columns (full and position rows, uniform and uneven grids), so the fits
    /// do not depend on the route.
    #[test]
    fn combined_derivatives_are_the_combined_columns_bit_for_bit() {
        let uniform: Vec<f64> = (0..301).map(|i| 0.01 * i as f64).collect();
        let uneven: Vec<f64> = (0..150)
            .map(|i| 0.02 * i as f64 + 1e-4 * (i % 7) as f64)
            .collect();
        let thetas: [(Family, &[f64]); 10] = [
            (Family::Spiral, &[-0.7, 6.3]),
            (Family::Spiral, &[0.2, 2.0]),
            (Family::Centre, &[4.1]),
            (Family::Star, &[-3.0]),
            (Family::Improper, &[-1.5]),
            (Family::Improper, &[0.4]),
            (Family::Node, &[-0.5, 2.0]),
            (Family::Node, &[0.3, 1.0]),
            (Family::Saddle, &[-2.0, 0.8]),
            (Family::Saddle, &[-0.3, 0.1]),
        ];
        let c = [-1.3, 0.7];
        for t in [&uniform, &uneven] {
            let grid = Grid::new(t);
            let n = grid.len();
            for (f, theta) in thetas {
                let tpl = template(f);
                let (k, p) = (tpl.n_linear(), tpl.n_nonlinear());
                for rows in [2 * n, n] {
                    let mut phi = vec![f64::NAN; rows * k];
                    let mut dphi = vec![f64::NAN; rows * k * p];
                    let mut u = vec![f64::NAN; rows * p];
                    let provided = if rows == n {
                        tpl.position_columns(theta, &grid, &mut phi);
                        tpl.position_derivatives(theta, &grid, &phi, &mut dphi);
                        tpl.position_combined(theta, &grid, &phi, &c[..k], &mut u)
                    } else {
                        tpl.columns(theta, &grid, &mut phi);
                        tpl.derivatives(theta, &grid, &phi, &mut dphi);
                        tpl.combined(theta, &grid, &phi, &c[..k], &mut u)
                    };
                    assert!(provided, "{f}");
                    for j in 0..p {
                        for i in 0..rows {
                            let mut want = 0.0;
                            for (l, cl) in c.iter().enumerate().take(k) {
                                want += cl * dphi[(j * k + l) * rows + i];
                            }
                            assert_eq!(
                                u[j * rows + i].to_bits(),
                                want.to_bits(),
                                "{f} rows {rows} j {j} i {i}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// Position-only fits use `position_columns` and `position_derivatives`: they must give the
    /// very numbers of the first `n` rows of the full columns (the fits do not change).
    #[test]
    fn position_rows_are_the_full_columns_first_rows_bit_for_bit() {
        let uniform: Vec<f64> = (0..301).map(|i| 0.01 * i as f64).collect();
        let uneven: Vec<f64> = (0..150)
            .map(|i| 0.02 * i as f64 + 1e-4 * (i % 7) as f64)
            .collect();
        let thetas: [(Family, &[f64]); 9] = [
            (Family::Spiral, &[-0.7, 6.3]),
            (Family::Spiral, &[0.2, 2.0]),
            (Family::Centre, &[4.1]),
            (Family::Star, &[-3.0]),
            (Family::Improper, &[-1.5]),
            (Family::Improper, &[0.4]),
            (Family::Node, &[-0.5, 2.0]),
            (Family::Node, &[0.3, 1.0]),
            (Family::Saddle, &[-2.0, 0.8]),
        ];
        for t in [&uniform, &uneven] {
            let grid = Grid::new(t);
            let n = grid.len();
            for (f, theta) in thetas {
                let tpl = template(f);
                let (k, p) = (tpl.n_linear(), tpl.n_nonlinear());
                let mut full = vec![f64::NAN; 2 * n * k];
                let mut dfull = vec![f64::NAN; 2 * n * k * p];
                tpl.columns(theta, &grid, &mut full);
                tpl.derivatives(theta, &grid, &full, &mut dfull);
                let mut q = vec![f64::NAN; n * k];
                let mut dq = vec![f64::NAN; n * k * p];
                tpl.position_columns(theta, &grid, &mut q);
                tpl.position_derivatives(theta, &grid, &q, &mut dq);
                for (c, col) in q.chunks_exact(n).enumerate() {
                    let want = &full[2 * n * c..2 * n * c + n];
                    assert!(
                        col.iter()
                            .zip(want)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{f} column {c}"
                    );
                }
                for (c, col) in dq.chunks_exact(n).enumerate() {
                    let want = &dfull[2 * n * c..2 * n * c + n];
                    assert!(
                        col.iter()
                            .zip(want)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{f} derivative {c}"
                    );
                }
            }
        }
    }
}
