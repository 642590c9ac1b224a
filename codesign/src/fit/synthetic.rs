//! Seeded synthetic records of known class, for tests, benches and accuracy sweeps.
//!
//! Every family of Table 1 (and the growing variants of spiral, star, improper node and node)
//! is drawn in dimensionless time on a window `[0, 1]` with shapes that the record can show
//! (2 to 4 periods of an oscillation, 3 to 6 time constants of a decay, both modes of a node or
//! saddle visible), then scaled to a physical duration and amplitude and corrupted as a sensor
//! would: white noise on the position (a fraction of the peak `|q|`), optionally a measured
//! velocity with its own noise, quantisation to an encoder's counts, and jittered sample times
//! (recorded, or hidden behind nominal time stamps). The true parameters are given in the
//! paper's form, as [`super::FamilyFit::params`] names them.
//!
//! ```
//! use codesign::fit::synthetic::{Corruption, generate};
//! use codesign::fit::Family;
//! use rand::SeedableRng;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let r = generate(Family::Spiral, false, &Corruption::noise(0.01), &mut rng);
//! assert_eq!(r.t.len(), r.q.len());
//! assert!(r.truth("chi").unwrap() < 0.0);
//! ```

use std::f64::consts::TAU;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::family::Family;
use super::record::Record;

/// Sample-time jitter.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Jitter {
    /// A uniform grid.
    #[default]
    None,
    /// Sample instants moved by up to `+- fraction / 2` of the step, and recorded as such (an
    /// uneven, exact time column).
    Recorded(f64),
    /// Sample instants moved by up to `+- fraction / 2` of the step, but the time column holds
    /// the nominal grid (a logger that writes no time stamps).
    Unrecorded(f64),
}

/// How the clean trajectory is corrupted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Corruption {
    /// Standard deviation of white noise on `q`, as a fraction of the peak `|q|`.
    pub noise: f64,
    /// `Some(level)`: the record has a measured velocity with white noise of standard deviation
    /// `level` times the peak `|qdot|`; `None`: position only.
    pub velocity_noise: Option<f64>,
    /// `Some(counts)`: `q` is an angle in radians read by an encoder with this many counts per
    /// turn (rounded to multiples of `2 pi / counts`), sampled at 1 kHz, with a peak of 0.2 to
    /// 2 rad. `None`: amplitudes spread over `1e-2 .. 1e2`, durations over 0.5 .. 20 s.
    pub counts_per_turn: Option<f64>,
    /// Sample-time jitter.
    pub jitter: Jitter,
}

impl Corruption {
    /// Position only, white noise of `level` times the peak `|q|`.
    pub fn noise(level: f64) -> Self {
        Self {
            noise: level,
            ..Self::default()
        }
    }

    /// With a measured velocity: the same relative noise level on `q` and on `qdot`.
    pub fn with_velocity(level: f64) -> Self {
        Self {
            noise: level,
            velocity_noise: Some(level),
            ..Self::default()
        }
    }
}

/// A synthetic record and its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Synthetic {
    /// The true family.
    pub family: Family,
    /// Whether the truth grows (the unstable variant; a saddle counts as unstable).
    pub unstable: bool,
    /// The true parameters in the paper's form (time from the first sample).
    pub params: Vec<(&'static str, f64)>,
    /// Time column as recorded (s).
    pub t: Vec<f64>,
    /// Position as recorded.
    pub q: Vec<f64>,
    /// Measured velocity, if the corruption asks for one.
    pub qdot: Option<Vec<f64>>,
    /// The clean position at the true sample instants.
    pub q_clean: Vec<f64>,
    /// The clean velocity at the true sample instants.
    pub qdot_clean: Vec<f64>,
    /// Peak `|q|` of the clean trajectory.
    pub amplitude: f64,
    /// Standard deviation of the white noise added to `q` (0 without).
    pub noise_sigma: f64,
}

impl Synthetic {
    /// The record to classify.
    pub fn record(&self) -> Record<'_> {
        Record {
            t: &self.t,
            q: &self.q,
            qdot: self.qdot.as_deref(),
        }
    }

    /// A true parameter by name.
    pub fn truth(&self, name: &str) -> Option<f64> {
        self.params
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }
}

/// The kinds of truth [`generate`] draws: every family, and the growing variant of those that
/// have one (spiral, star, improper, node).
pub const KINDS: [(Family, bool); 10] = [
    (Family::Spiral, false),
    (Family::Spiral, true),
    (Family::Centre, false),
    (Family::Star, false),
    (Family::Star, true),
    (Family::Improper, false),
    (Family::Improper, true),
    (Family::Node, false),
    (Family::Node, true),
    (Family::Saddle, true),
];

fn u(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn log_u(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    u(rng, lo.ln(), hi.ln()).exp()
}

fn sign(rng: &mut ChaCha8Rng) -> f64 {
    if rng.random::<bool>() { 1.0 } else { -1.0 }
}

/// A standard normal deviate (Box-Muller).
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// `tau -> (q, dq/dtau)` on the dimensionless window.
type Curve = Box<dyn Fn(f64) -> (f64, f64)>;

/// A clean shape on the dimensionless window `[0, 1]`: parameters (rates in 1/window) and the
/// curve.
struct Shape {
    params: Vec<(&'static str, f64)>,
    eval: Curve,
}

fn two_exp(l1: f64, l2: f64, a: f64, b: f64) -> Curve {
    Box::new(move |t| {
        let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
        (a * e1 + b * e2, a * l1 * e1 + b * l2 * e2)
    })
}

fn shape(family: Family, unstable: bool, rng: &mut ChaCha8Rng) -> Shape {
    let (params, eval): (Vec<(&'static str, f64)>, Curve) = match family {
        Family::Spiral | Family::Centre => {
            let w = TAU * u(rng, 2.0, 4.0);
            let chi = match (family, unstable) {
                (Family::Centre, _) => 0.0,
                // Decay to 2 .. 70 % over the window, or growth by 1.5 .. 20 times.
                (_, false) => log_u(rng, 0.02, 0.7).ln(),
                (_, true) => log_u(rng, 1.5, 20.0).ln(),
            };
            let phase = u(rng, 0.0, TAU);
            let (a, b) = (phase.cos(), phase.sin());
            let eval = Box::new(move |t: f64| {
                let e = (chi * t).exp();
                let (s, c) = (w * t).sin_cos();
                (
                    e * (a * c + b * s),
                    e * (chi * (a * c + b * s) + w * (b * c - a * s)),
                )
            });
            let params = if family == Family::Centre {
                vec![("w", w), ("a", a), ("b", b)]
            } else {
                vec![("chi", chi), ("w", w), ("a", a), ("b", b)]
            };
            (params, eval)
        }
        Family::Star => {
            // 3 .. 6 time constants of decay, or growth by 5 .. 50 times.
            let l = if unstable {
                log_u(rng, 5.0, 50.0).ln()
            } else {
                -u(rng, 3.0, 6.0)
            };
            let a = sign(rng);
            (vec![("l", l), ("a", a)], two_exp(l, l, 0.5 * a, 0.5 * a))
        }
        Family::Improper => {
            let l = if unstable {
                u(rng, 1.5, 3.5)
            } else {
                -u(rng, 4.0, 6.0)
            };
            let a = sign(rng);
            // b t matters: |b| / (a |l|) in [1, 3], either sign (with opposite signs q
            // crosses zero once).
            let b = a * l.abs() * sign(rng) * u(rng, 1.0, 3.0);
            let eval = Box::new(move |t: f64| {
                let e = (l * t).exp();
                ((a + b * t) * e, (b + l * (a + b * t)) * e)
            });
            (vec![("l", l), ("a", a), ("b", b)], eval)
        }
        Family::Node => {
            // Template order: l1 > l2, a with e^{l1 t}.
            let ratio = u(rng, 3.0, 6.0);
            if unstable {
                // Fast growth by e^2 .. e^3.5; the slow mode 2 .. 8 times larger at t = 0.
                let fast = u(rng, 2.0, 3.5);
                let slow = fast / ratio;
                let a = sign(rng);
                let b = a * sign(rng) * u(rng, 2.0, 8.0);
                (
                    vec![("l1", fast), ("l2", slow), ("a", a), ("b", b)],
                    two_exp(fast, slow, a, b),
                )
            } else {
                // The slow mode over 3 .. 5 time constants.
                let slow = -u(rng, 3.0, 5.0);
                let fast = slow * ratio;
                let a = sign(rng);
                let b = a * sign(rng) * u(rng, 0.5, 1.5);
                (
                    vec![("l1", slow), ("l2", fast), ("a", a), ("b", b)],
                    two_exp(slow, fast, a, b),
                )
            }
        }
        Family::Saddle => {
            let l1 = -u(rng, 3.0, 6.0);
            let l2 = u(rng, 1.0, 3.0);
            let a = sign(rng);
            // The growing mode reaches 0.3 .. 1.5 times |a| at the end of the window.
            let b = sign(rng) * u(rng, 0.3, 1.5) * (-l2).exp();
            (
                vec![("l1", l1), ("l2", l2), ("a", a), ("b", b)],
                two_exp(l1, l2, a, b),
            )
        }
    };
    Shape { params, eval }
}

/// Draws one record of `family` (`unstable`: the growing variant; ignored for the centre,
/// always true for the saddle) with the corruption `c`.
pub fn generate(family: Family, unstable: bool, c: &Corruption, rng: &mut ChaCha8Rng) -> Synthetic {
    let unstable = match family {
        Family::Centre => false,
        Family::Saddle => true,
        _ => unstable,
    };
    let s = shape(family, unstable, rng);
    let (n, span, amp) = match c.counts_per_turn {
        Some(_) => {
            let n = rng.random_range(1000..=3000usize);
            (n, (n - 1) as f64 * 1e-3, u(rng, 0.2, 2.0))
        }
        None => (
            rng.random_range(800..=3000usize),
            log_u(rng, 0.5, 20.0),
            sign(rng) * log_u(rng, 1e-2, 1e2),
        ),
    };
    let dt = span / (n - 1) as f64;
    // The true sample instants and the time column.
    let mut t_true = Vec::with_capacity(n);
    let mut t_col = Vec::with_capacity(n);
    for i in 0..n {
        let nominal = i as f64 * dt;
        let shift = match c.jitter {
            Jitter::None => 0.0,
            Jitter::Recorded(f) | Jitter::Unrecorded(f) if i > 0 && i + 1 < n => {
                f * dt * u(rng, -0.5, 0.5)
            }
            _ => 0.0,
        };
        t_true.push(nominal + shift);
        t_col.push(match c.jitter {
            Jitter::Recorded(_) => nominal + shift,
            _ => nominal,
        });
    }
    let raw: Vec<(f64, f64)> = t_true.iter().map(|&t| (s.eval)(t / span)).collect();
    let peak = raw.iter().fold(0.0f64, |m, v| m.max(v.0.abs()));
    let k = amp / peak;
    let q_clean: Vec<f64> = raw.iter().map(|v| k * v.0).collect();
    let qdot_clean: Vec<f64> = raw.iter().map(|v| k * v.1 / span).collect();
    let params = s
        .params
        .iter()
        .map(|&(name, v)| match name {
            // The improper node's b multiplies t: amplitude per time.
            "b" if family == Family::Improper => (name, k * v / span),
            "a" | "b" => (name, k * v),
            _ => (name, v / span),
        })
        .collect();
    let a = amp.abs();
    let noise_sigma = c.noise * a;
    let mut q: Vec<f64> = q_clean
        .iter()
        .map(|v| v + noise_sigma * gauss(rng))
        .collect();
    if let Some(counts) = c.counts_per_turn {
        let step = TAU / counts;
        for v in &mut q {
            *v = (*v / step).round() * step;
        }
    }
    let qdot = c.velocity_noise.map(|level| {
        let vpeak = qdot_clean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        qdot_clean
            .iter()
            .map(|v| v + level * vpeak * gauss(rng))
            .collect()
    });
    Synthetic {
        family,
        unstable,
        params,
        t: t_col,
        q,
        qdot,
        q_clean,
        qdot_clean,
        amplitude: a,
        noise_sigma,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn truth_matches_the_clean_samples() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for &(f, unstable) in &KINDS {
            let r = generate(f, unstable, &Corruption::default(), &mut rng);
            let p = |n: &str| r.truth(n).unwrap();
            let model = |t: f64| -> f64 {
                match f {
                    Family::Spiral => {
                        (p("chi") * t).exp()
                            * (p("a") * (p("w") * t).cos() + p("b") * (p("w") * t).sin())
                    }
                    Family::Centre => p("a") * (p("w") * t).cos() + p("b") * (p("w") * t).sin(),
                    Family::Star => p("a") * (p("l") * t).exp(),
                    Family::Improper => (p("a") + p("b") * t) * (p("l") * t).exp(),
                    Family::Node | Family::Saddle => {
                        p("a") * (p("l1") * t).exp() + p("b") * (p("l2") * t).exp()
                    }
                }
            };
            for (i, &t) in r.t.iter().enumerate().step_by(97) {
                let e = (model(t) - r.q_clean[i]).abs();
                assert!(e <= 1e-9 * r.amplitude, "{f} {unstable}: {e}");
            }
            let peak = r.q_clean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!((peak - r.amplitude).abs() <= 1e-12 * peak);
            // The velocity is the derivative of the position.
            let i = r.t.len() / 2;
            let fd = (r.q_clean[i + 1] - r.q_clean[i - 1]) / (r.t[i + 1] - r.t[i - 1]);
            let scale = r.qdot_clean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!((fd - r.qdot_clean[i]).abs() < 1e-3 * scale, "{f}");
            assert_eq!(r.q, r.q_clean);
        }
    }

    #[test]
    fn corruptions() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let c = Corruption {
            noise: 0.0,
            velocity_noise: Some(0.05),
            counts_per_turn: Some(500.0),
            jitter: Jitter::Recorded(0.4),
        };
        let r = generate(Family::Centre, false, &c, &mut rng);
        let step = TAU / 500.0;
        assert!(
            r.q.iter()
                .all(|v| ((v / step) - (v / step).round()).abs() < 1e-9)
        );
        assert!(r.t.windows(2).all(|w| w[1] > w[0]));
        assert!(
            r.t.windows(3)
                .any(|w| ((w[2] - w[1]) - (w[1] - w[0])).abs() > 1e-5)
        );
        assert!(r.qdot.is_some());
        assert!((r.t[1] - r.t[0] - 1e-3).abs() < 1e-3);
    }
}
