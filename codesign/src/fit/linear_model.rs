//! The second-order linear model `qdd = alpha q + beta qdot`, fitted by linear least squares,
//! and its eigenvalues: a start for the nonlinear fits and an independent cross-check of the
//! decided class.
//!
//! The model is fitted in integrated form, `qdot(t) = c0 + alpha integral_0^t q + beta q(t)`
//! (with trapezoid integrals and weights), which needs no second derivative of noisy data. A
//! first-order model `qdot = c0 + l q` is fitted too: when the second order does not improve on
//! it by the BIC margin, the portrait is a star (`q` and `qdot` collinear) and the eigenvalue is
//! the repeated `l`.
//!
//! Without a velocity ([`fit_linear_model_position`]) the model is integrated twice,
//! `q(t) = q0 + c1 t + alpha I2(t) + beta I1(t)` with `I1 = integral_0^t q` and
//! `I2 = integral_0^t I1` (`c1 = qdot(0) - beta q0`), and the first-order model is
//! `q(t) = q0 + l I1(t)`: position samples only, no derivative of noisy data at all.

use num_complex::Complex64;
use serde::Serialize;

use super::family::Family;

/// The fitted linear model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearModel {
    /// `alpha` in `qdd = alpha q + beta qdot` (0 for the first-order model).
    pub alpha: f64,
    /// `beta` (the rate `l` for the first-order model).
    pub beta: f64,
    /// Whether the first-order model `qdot = l q` was preferred.
    pub first_order: bool,
    /// Eigenvalues: roots of `s^2 - beta s - alpha`, or `(l, l)` for the first-order model.
    #[serde(serialize_with = "super::classify::ser_eigen")]
    pub eigenvalues: [Complex64; 2],
    /// The class the eigenvalues indicate.
    pub class: Family,
}

/// Weighted least squares on up to three columns; returns coefficients and residual sum.
fn wls(cols: &[&[f64]], y: &[f64], w: &[f64]) -> (Vec<f64>, f64) {
    let k = cols.len();
    let mut a = vec![0.0; k * k];
    let mut b = vec![0.0; k];
    for i in 0..k {
        b[i] = (0..y.len()).map(|s| w[s] * cols[i][s] * y[s]).sum();
        for j in 0..k {
            a[i * k + j] = (0..y.len()).map(|s| w[s] * cols[i][s] * cols[j][s]).sum();
        }
    }
    solvers::lsq::solve_linear_spd(&mut a, k, &mut b);
    let rss = (0..y.len())
        .map(|s| {
            let r = y[s] - (0..k).map(|i| b[i] * cols[i][s]).sum::<f64>();
            w[s] * r * r
        })
        .sum();
    (b, rss)
}

/// The class of a pair of eigenvalues, with the thresholds of the template boxes: complex with
/// `|Re| T < 0.05` is a centre, complex with `|Im| < w_min` or real with `|l1 - l2| < delta` is
/// an improper node, real of one sign a node, of opposite signs a saddle.
pub fn class_of(
    ev: [Complex64; 2],
    first_order: bool,
    span: f64,
    w_min: f64,
    delta: f64,
) -> Family {
    if first_order {
        return Family::Star;
    }
    let (l1, l2) = (ev[0], ev[1]);
    if l1.im != 0.0 {
        if l1.im.abs() < w_min {
            Family::Improper
        } else if l1.re.abs() * span < 0.05 {
            Family::Centre
        } else {
            Family::Spiral
        }
    } else if (l1.re - l2.re).abs() < delta {
        Family::Improper
    } else if l1.re * l2.re < 0.0 {
        Family::Saddle
    } else {
        Family::Node
    }
}

/// The eigenvalues of `s^2 - beta s - alpha`.
fn roots(alpha: f64, beta: f64) -> [Complex64; 2] {
    let disc = beta * beta + 4.0 * alpha;
    if disc >= 0.0 {
        let s = disc.sqrt();
        [
            Complex64::new(0.5 * (beta + s), 0.0),
            Complex64::new(0.5 * (beta - s), 0.0),
        ]
    } else {
        let s = (-disc).sqrt();
        [
            Complex64::new(0.5 * beta, 0.5 * s),
            Complex64::new(0.5 * beta, -0.5 * s),
        ]
    }
}

/// Fits the linear model on a window from the position alone (`t` from the window start, one
/// weight per sample), in the twice-integrated form of the module docs.
pub fn fit_linear_model_position(t: &[f64], q: &[f64], w_min: f64, delta: f64) -> LinearModel {
    let n = t.len();
    let span = t.last().copied().unwrap_or(0.0);
    // Time in units of the window keeps the columns of similar size.
    let unit = if span > 0.0 { span } else { 1.0 };
    let x: Vec<f64> = t.iter().map(|v| v / unit).collect();
    let mut i1 = vec![0.0; n];
    let mut i2 = vec![0.0; n];
    for i in 1..n {
        let h = x[i] - x[i - 1];
        i1[i] = i1[i - 1] + 0.5 * h * (q[i] + q[i - 1]);
        i2[i] = i2[i - 1] + 0.5 * h * (i1[i] + i1[i - 1]);
    }
    let ones = vec![1.0; n];
    let w = vec![1.0; n];
    let (c2, rss2) = wls(&[&ones, &x, &i1, &i2], q, &w);
    let (c1, rss1) = wls(&[&ones, &i1], q, &w);
    let nn = n as f64;
    let floor = 1e-24 * q.iter().map(|v| v * v).sum::<f64>();
    let first_order = nn * (rss1 + floor).ln() <= nn * (rss2 + floor).ln() + 2.0 * nn.ln()
        || !(c2[2].is_finite() && c2[3].is_finite());
    let (alpha, beta, eigenvalues) = if first_order {
        let l = c1[1] / unit;
        (0.0, l, [Complex64::new(l, 0.0); 2])
    } else {
        let (alpha, beta) = (c2[3] / (unit * unit), c2[2] / unit);
        (alpha, beta, roots(alpha, beta))
    };
    let class = class_of(eigenvalues, first_order, span, w_min, delta);
    LinearModel {
        alpha,
        beta,
        first_order,
        eigenvalues,
        class,
    }
}

/// Fits the linear model on a window (`t` from the window start, trapezoid weights `w`).
pub fn fit_linear_model(
    t: &[f64],
    q: &[f64],
    qdot: &[f64],
    w: &[f64],
    w_min: f64,
    delta: f64,
) -> LinearModel {
    let n = t.len();
    let mut integral = vec![0.0; n];
    for i in 1..n {
        integral[i] = integral[i - 1] + 0.5 * (t[i] - t[i - 1]) * (q[i] + q[i - 1]);
    }
    let ones = vec![1.0; n];
    let (c2, rss2) = wls(&[&ones, &integral, q], qdot, w);
    let (c1, rss1) = wls(&[&ones, q], qdot, w);
    let nn = n as f64;
    let floor = 1e-24 * qdot.iter().zip(w).map(|(v, w)| w * v * v).sum::<f64>();
    let first_order =
        nn * (rss1 + floor).ln() <= nn * (rss2 + floor).ln() + nn.ln() || !(c2[1].is_finite());
    let span = t.last().copied().unwrap_or(0.0);
    let (alpha, beta, eigenvalues) = if first_order {
        (0.0, c1[1], [Complex64::new(c1[1], 0.0); 2])
    } else {
        let (alpha, beta) = (c2[1], c2[2]);
        let disc = beta * beta + 4.0 * alpha;
        let ev = if disc >= 0.0 {
            let s = disc.sqrt();
            [
                Complex64::new(0.5 * (beta + s), 0.0),
                Complex64::new(0.5 * (beta - s), 0.0),
            ]
        } else {
            let s = (-disc).sqrt();
            [
                Complex64::new(0.5 * beta, 0.5 * s),
                Complex64::new(0.5 * beta, -0.5 * s),
            ]
        };
        (alpha, beta, ev)
    };
    let class = class_of(eigenvalues, first_order, span, w_min, delta);
    LinearModel {
        alpha,
        beta,
        first_order,
        eigenvalues,
        class,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, h: f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        let mut w = vec![h; n];
        w[0] = 0.5 * h;
        w[n - 1] = 0.5 * h;
        (t, w)
    }

    #[test]
    fn recovers_damped_oscillator() {
        // q = e^{-0.5 t} cos 3t solves qdd = -(0.25 + 9) q - 1.0 qdot.
        let (t, w) = grid(2001, 0.005);
        let q: Vec<f64> = t
            .iter()
            .map(|&t| (-0.5 * t).exp() * (3.0 * t).cos())
            .collect();
        let qd: Vec<f64> = t
            .iter()
            .map(|&t| (-0.5 * t).exp() * (-0.5 * (3.0 * t).cos() - 3.0 * (3.0 * t).sin()))
            .collect();
        let lm = fit_linear_model(&t, &q, &qd, &w, 0.3, 0.1);
        assert!((lm.alpha + 9.25).abs() < 1e-3, "{lm:?}");
        assert!((lm.beta + 1.0).abs() < 1e-3, "{lm:?}");
        assert!((lm.eigenvalues[0].im - 3.0).abs() < 1e-3);
        assert_eq!(lm.class, Family::Spiral);
    }

    #[test]
    fn position_only_model_recovers_oscillator_star_and_node() {
        let (t, _) = grid(2001, 0.005);
        let q: Vec<f64> = t
            .iter()
            .map(|&t| (-0.5 * t).exp() * (3.0 * t).cos())
            .collect();
        let lm = fit_linear_model_position(&t, &q, 0.3, 0.1);
        assert!(
            (lm.alpha + 9.25).abs() < 1e-3 && (lm.beta + 1.0).abs() < 1e-3,
            "{lm:?}"
        );
        assert_eq!(lm.class, Family::Spiral);
        let q: Vec<f64> = t.iter().map(|&t| 2.0 * (-1.3 * t).exp()).collect();
        let lm = fit_linear_model_position(&t, &q, 0.3, 0.1);
        // (The trapezoid integral's error shows at 1e-5.)
        assert!(lm.first_order && (lm.beta + 1.3).abs() < 1e-4, "{lm:?}");
        let q: Vec<f64> = t
            .iter()
            .map(|&t| (-t).exp() - 0.5 * (-4.0 * t).exp())
            .collect();
        let lm = fit_linear_model_position(&t, &q, 0.3, 0.1);
        assert_eq!(lm.class, Family::Node, "{lm:?}");
    }

    #[test]
    fn first_order_for_a_star_and_node_for_two_rates() {
        let (t, w) = grid(1001, 0.005);
        let q: Vec<f64> = t.iter().map(|&t| 2.0 * (-1.3 * t).exp()).collect();
        let qd: Vec<f64> = q.iter().map(|v| -1.3 * v).collect();
        let lm = fit_linear_model(&t, &q, &qd, &w, 0.6, 0.2);
        assert!(lm.first_order);
        assert_eq!(lm.class, Family::Star);
        assert!((lm.beta + 1.3).abs() < 1e-9);
        let q: Vec<f64> = t
            .iter()
            .map(|&t| (-t).exp() - 0.5 * (-4.0 * t).exp())
            .collect();
        let qd: Vec<f64> = t
            .iter()
            .map(|&t| -(-t).exp() + 2.0 * (-4.0 * t).exp())
            .collect();
        let lm = fit_linear_model(&t, &q, &qd, &w, 0.6, 0.2);
        assert_eq!(lm.class, Family::Node, "{lm:?}");
        assert!(
            (lm.eigenvalues[0].re + 1.0).abs() < 1e-3 && (lm.eigenvalues[1].re + 4.0).abs() < 1e-2
        );
    }
}
