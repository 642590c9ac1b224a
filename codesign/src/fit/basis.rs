//! Time grids and fast evaluation of exponential and oscillating basis functions.
//!
//! On a uniform grid `e^{s t_i}` is advanced by one multiplication per sample (complex for
//! `s = chi + i w`), re-anchored with a direct evaluation every [`ANCHOR`] samples so that
//! round-off does not accumulate over long records. On an uneven grid every sample is
//! evaluated directly.

/// Samples between direct re-evaluations of a recurrence.
pub const ANCHOR: usize = 128;

/// Sample times relative to the window start, with the uniform step when there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Times from the window start (`t[0] = 0`).
    pub t: Vec<f64>,
    /// The step, if the grid is uniform to `1e-9` of the step.
    pub step: Option<f64>,
}

impl Grid {
    /// A grid from increasing absolute times, shifted so that it starts at 0.
    pub fn new(t_abs: &[f64]) -> Self {
        let t0 = t_abs.first().copied().unwrap_or(0.0);
        let t: Vec<f64> = t_abs.iter().map(|v| v - t0).collect();
        let n = t.len();
        let step = if n >= 2 {
            let h = t[n - 1] / (n - 1) as f64;
            let uniform = t
                .iter()
                .enumerate()
                .all(|(i, &v)| (v - i as f64 * h).abs() <= 1e-9 * h);
            uniform.then_some(h)
        } else {
            None
        };
        Self { t, step }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Length of the window (last time).
    pub fn span(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// Trapezoid weights: `integral f dt ~ sum w_i f(t_i)`.
    pub fn trapezoid_weights(&self) -> Vec<f64> {
        let n = self.t.len();
        let mut w = vec![0.0; n];
        for i in 1..n {
            let h = 0.5 * (self.t[i] - self.t[i - 1]);
            w[i - 1] += h;
            w[i] += h;
        }
        w
    }

    /// Every `stride`-th sample from the first (a uniform grid stays uniform; up to
    /// `stride - 1` samples at the end are left out).
    pub fn decimate(&self, stride: usize) -> (Grid, Vec<usize>) {
        let n = self.t.len();
        let stride = stride.max(1);
        let idx: Vec<usize> = (0..n).step_by(stride).collect();
        let t: Vec<f64> = idx.iter().map(|&i| self.t[i]).collect();
        let g = Grid::new(&t);
        (g, idx)
    }
}

/// Flushes values below `1e-290` in magnitude to zero (avoids slow subnormal arithmetic).
#[inline]
fn flush(v: f64) -> f64 {
    if v.abs() < 1e-290 { 0.0 } else { v }
}

/// Fills `out[i] = e^{l t_i}`.
pub fn exp_series(l: f64, grid: &Grid, out: &mut [f64]) {
    match grid.step {
        Some(h) => {
            let r = (l * h).exp();
            let n = out.len().min(grid.t.len());
            for (o, t) in out[..n].chunks_mut(ANCHOR).zip(grid.t.chunks(ANCHOR)) {
                let mut v = (l * t[0]).exp();
                for o in o {
                    *o = flush(v);
                    v *= r;
                }
            }
        }
        None => {
            for (o, &t) in out.iter_mut().zip(&grid.t) {
                *o = flush((l * t).exp());
            }
        }
    }
}

/// Fills `re[i] + i im[i] = e^{(chi + i w) t_i}`.
pub fn cexp_series(chi: f64, w: f64, grid: &Grid, re: &mut [f64], im: &mut [f64]) {
    let direct = |t: f64| {
        let e = (chi * t).exp();
        let (s, c) = (w * t).sin_cos();
        (e * c, e * s)
    };
    match grid.step {
        Some(h) => {
            let (rr, ri) = direct(h);
            let n = grid.t.len();
            let chunks = re[..n]
                .chunks_mut(ANCHOR)
                .zip(im[..n].chunks_mut(ANCHOR))
                .zip(grid.t.chunks(ANCHOR));
            for ((re, im), t) in chunks {
                let (mut vr, mut vi) = direct(t[0]);
                for (a, b) in re.iter_mut().zip(im.iter_mut()) {
                    *a = flush(vr);
                    *b = flush(vi);
                    (vr, vi) = (vr * rr - vi * ri, vr * ri + vi * rr);
                }
            }
        }
        None => {
            for (i, &t) in grid.t.iter().enumerate() {
                let (a, b) = direct(t);
                re[i] = flush(a);
                im[i] = flush(b);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recurrence_matches_direct_over_long_records() {
        let t: Vec<f64> = (0..5001).map(|i| 1.5 + i as f64 * 0.002).collect();
        let g = Grid::new(&t);
        assert!(g.step.is_some());
        let n = g.len();
        let (mut re, mut im, mut e) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        cexp_series(-0.3, 7.0, &g, &mut re, &mut im);
        exp_series(0.4, &g, &mut e);
        for i in 0..n {
            let tt = g.t[i];
            let a = (-0.3 * tt).exp();
            assert!((re[i] - a * (7.0 * tt).cos()).abs() < 1e-13);
            assert!((im[i] - a * (7.0 * tt).sin()).abs() < 1e-13);
            assert!((e[i] / (0.4 * tt).exp() - 1.0).abs() < 1e-13);
        }
    }

    #[test]
    fn uneven_grid_and_trapezoid() {
        let g = Grid::new(&[0.0, 0.1, 0.3, 0.6, 1.0]);
        assert!(g.step.is_none());
        let w = g.trapezoid_weights();
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // Trapezoid is exact for linear functions.
        let s: f64 = w.iter().zip(&g.t).map(|(w, t)| w * (2.0 * t + 1.0)).sum();
        assert!((s - 2.0).abs() < 1e-14);
        let (d, idx) = g.decimate(3);
        assert_eq!(idx, vec![0, 3]);
        assert_eq!(d.len(), 2);
    }
}
