//! Stability and robustness margins of a linear(ised) closed loop `x' = A x + B u`,
//! `u = -K x` (or its sampled counterpart with a zero-order hold of period `h`):
//!
//! - `decay_rate`: minus the spectral abscissa of `A - B K` (sampled: `-ln rho(Ad - Bd K) / h`),
//!   in 1/s: the slowest mode decays like `e^{-decay_rate t}`;
//! - the gain, phase and delay margins of the loop broken at the plant input, one channel at a
//!   time with the other channels closed ([`solvers::margins::loop_margins`]); the reported
//!   figure is the worst channel's.
//!
//! In JSON a margin is a number, the string `"inf"` when unbounded (e.g. an LQR's upward gain
//! margin), or `null` when undefined (an unstable loop).

use nalgebra::DMatrix;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use solvers::margins::{LoopMargins, Margin, MarginError, MarginSettings, OpenLoop};

/// A margin as reported: finite, unbounded (`"inf"`), or undefined (`null`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginValue(pub Margin);

impl MarginValue {
    /// The value with unbounded as `+inf`; `None` when undefined.
    pub fn value(self) -> Option<f64> {
        self.0.value()
    }
}

impl Serialize for MarginValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            Margin::Finite(v) => s.serialize_f64(v),
            Margin::Unbounded => s.serialize_str("inf"),
            Margin::Undefined => s.serialize_none(),
        }
    }
}

impl<'de> Deserialize<'de> for MarginValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Text(String),
        }
        Ok(MarginValue(match Option::<Raw>::deserialize(d)? {
            None => Margin::Undefined,
            Some(Raw::Num(v)) => Margin::Finite(v),
            Some(Raw::Text(t)) if t == "inf" => Margin::Unbounded,
            Some(Raw::Text(t)) => {
                return Err(serde::de::Error::custom(format!(
                    "a margin is a number, \"inf\" or null, not {t:?}"
                )));
            }
        }))
    }
}

/// The margins of one input channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelMargins {
    /// Input index.
    pub input: usize,
    /// How far the channel's gain may grow (dB).
    pub gain_up_db: MarginValue,
    /// How far it may shrink (dB, positive).
    pub gain_down_db: MarginValue,
    /// Phase margin (degrees).
    pub phase_margin_deg: MarginValue,
    /// Delay margin (s).
    pub delay_margin_s: MarginValue,
    /// The gain-crossover frequency of the worst phase margin (rad/s).
    pub crossover_rad_s: Option<f64>,
}

/// The margins of a candidate's closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Margins {
    /// Minus the spectral abscissa (1/s); negative for an unstable loop.
    pub decay_rate: f64,
    /// The worst channel's gain margin either way (dB).
    pub gain_margin_db: MarginValue,
    /// The worst channel's phase margin (degrees).
    pub phase_margin_deg: MarginValue,
    /// The worst channel's delay margin (s).
    pub delay_margin_s: MarginValue,
    /// Per input channel.
    pub channels: Vec<ChannelMargins>,
}

fn db(m: Margin, down: bool) -> MarginValue {
    MarginValue(match m {
        Margin::Finite(k) if down && k <= 0.0 => Margin::Unbounded,
        Margin::Finite(k) if down => Margin::Finite(-20.0 * k.log10()),
        Margin::Finite(k) => Margin::Finite(20.0 * k.log10()),
        other => other,
    })
}

fn channel(input: usize, m: &LoopMargins) -> ChannelMargins {
    ChannelMargins {
        input,
        gain_up_db: db(m.gain_up, false),
        gain_down_db: db(m.gain_down, true),
        phase_margin_deg: MarginValue(m.phase_deg),
        delay_margin_s: MarginValue(m.delay_s),
        crossover_rad_s: m.gain_crossover,
    }
}

/// The margins of `x' = A x + B u`, `u = -K x` (with `period`, `a` and `b` are the sampled
/// `Ad`, `Bd`), given its spectral abscissa `abscissa` (continuous-equivalent).
pub fn margins(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    period: Option<f64>,
    abscissa: f64,
) -> Margins {
    // every channel's loop, broken at its input with the others closed, has the same closed
    // loop A - B K: its eigenvalues once for all
    let closed = solvers::eigen::eigenvalues(&(a - b * k));
    margins_given(a, b, k, period, abscissa, &closed)
}

/// [`margins`] given the eigenvalues `closed` of the closed loop `A - B K` (as
/// [`super::LoopStability::eigenvalues`] holds them), so that they are computed once per loop.
pub fn margins_given(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    period: Option<f64>,
    abscissa: f64,
    closed: &Result<Vec<num_complex::Complex64>, solvers::eigen::EigenError>,
) -> Margins {
    let stable = closed.as_ref().is_ok_and(|ev| {
        ev.iter().all(|e| match period {
            None => e.re < 0.0,
            Some(_) => e.norm() < 1.0,
        })
    });
    // an unstable loop's margins are undefined: its open loops are not formed
    let opens = if stable {
        open_loops(a, b, k)
    } else {
        Vec::new()
    };
    margins_of_open_loops(b.ncols(), &opens, period, abscissa, closed)
}

/// The open loop of each input channel of `x' = A x + B u`, `u = -K x`, broken at that input
/// with the others closed ([`OpenLoop`]: its eigenvalues and frequency response), the part of
/// [`margins_given`] that does not need the closed loop's eigenvalues (so that the two can be
/// computed side by side). The channels are formed in parallel, each independently.
pub fn open_loops(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Vec<Result<OpenLoop, MarginError>> {
    use rayon::prelude::*;
    let m = b.ncols();
    let channel = |j: usize| {
        // the other channels closed
        let mut aj = a.clone();
        for i in (0..m).filter(|&i| i != j) {
            aj -= b.column(i) * k.row(i);
        }
        let bj: Vec<f64> = b.column(j).iter().copied().collect();
        let kj: Vec<f64> = k.row(j).iter().copied().collect();
        OpenLoop::new(&aj, &bj, &kj)
    };
    (0..m).into_par_iter().map(channel).collect()
}

/// [`margins_given`] from the channels' open loops ([`open_loops`]; any may be missing or
/// failed, its margins are then undefined) and the closed loop's eigenvalues `closed`.
pub fn margins_of_open_loops(
    inputs: usize,
    opens: &[Result<OpenLoop, MarginError>],
    period: Option<f64>,
    abscissa: f64,
    closed: &Result<Vec<num_complex::Complex64>, solvers::eigen::EigenError>,
) -> Margins {
    let settings = MarginSettings::default();
    let mut channels = Vec::with_capacity(inputs);
    let (mut gm, mut pm, mut dm) = (Margin::Unbounded, Margin::Unbounded, Margin::Unbounded);
    for j in 0..inputs {
        let lm = match (closed, opens.get(j)) {
            (Ok(ev), Some(Ok(open))) => open.margins(period, ev, &settings).ok(),
            _ => None,
        }
        .unwrap_or_else(LoopMargins::undefined);
        gm = gm.min(lm.gain_db());
        pm = pm.min(lm.phase_deg);
        dm = dm.min(lm.delay_s);
        channels.push(channel(j, &lm));
    }
    Margins {
        decay_rate: -abscissa,
        gain_margin_db: MarginValue(gm),
        phase_margin_deg: MarginValue(pm),
        delay_margin_s: MarginValue(dm),
        channels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{LqrSpec, design_lqr, spectral_abscissa};
    use solvers::test_models::paper;

    #[test]
    fn the_paper_lqr_has_the_guaranteed_margins() {
        // an LQR loop: infinite upward gain margin, at least 6 dB down, at least 60 degrees
        let (a, b) = (paper::a(), paper::b());
        let spec = LqrSpec {
            q: DMatrix::identity(4, 4),
            r: DMatrix::from_element(1, 1, 0.1),
            discrete_period: None,
        };
        let d = design_lqr(&a, &b, &spec).unwrap();
        let sa = spectral_abscissa(&(&a - &b * &d.k));
        let m = margins(&a, &b, &d.k, None, sa);
        let c = &m.channels[0];
        assert_eq!(c.gain_up_db.0, Margin::Unbounded, "{m:?}");
        assert!(
            c.gain_down_db.value().unwrap() >= 20.0 * 2f64.log10() - 1e-9,
            "{m:?}"
        );
        assert!(m.phase_margin_deg.value().unwrap() >= 60.0 - 1e-9, "{m:?}");
        assert!((m.decay_rate + sa).abs() < 1e-15);
        assert!(m.delay_margin_s.value().unwrap() > 0.0);
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["channels"][0]["gain_up_db"], "inf");
        let back: Margins = serde_json::from_value(json).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn two_inputs_are_broken_one_at_a_time() {
        // two decoupled first-order loops x_i' = -x_i + u_i, u_i = -k_i x_i: each channel's phase
        // margin is 180 - atan(sqrt(k^2 - 1)) (crossover where |k / (jw + 1)| = 1)
        let a = DMatrix::from_diagonal_element(2, 2, -1.0);
        let b = DMatrix::identity(2, 2);
        let k = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![2.0, 4.0]));
        let m = margins(&a, &b, &k, None, -3.0);
        let pm = |kk: f64| 180.0 - ((kk * kk - 1.0f64).sqrt()).atan().to_degrees();
        assert!((m.channels[0].phase_margin_deg.value().unwrap() - pm(2.0)).abs() < 1e-8);
        assert!((m.channels[1].phase_margin_deg.value().unwrap() - pm(4.0)).abs() < 1e-8);
        assert!((m.phase_margin_deg.value().unwrap() - pm(4.0)).abs() < 1e-8);
        assert_eq!(m.gain_margin_db.0, Margin::Unbounded);
    }
}
