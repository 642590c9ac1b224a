//! Space-filling samples of a box: the Owen-scrambled Sobol sequence (`sobol_burley`, after
//! Burley, "Practical hash-based Owen scrambling", JCGT 9(4), 2020), scrambled by a seed so that
//! a problem's seed fixes its sample and different seeds give statistically independent ones.

/// Most dimensions of a sample (the sequence's direction numbers).
pub const MAX_SAMPLE_DIMENSIONS: usize = 256;
/// Most points of a sample.
pub const MAX_SAMPLE_POINTS: usize = 1 << 16;

/// Why a sample cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// Too many dimensions or points, or none.
    #[error("a Sobol sample has 1 to {max} {what}, asked for {got}")]
    Size {
        /// `dimensions` or `points`.
        what: &'static str,
        /// The limit.
        max: usize,
        /// What was asked.
        got: usize,
    },
    /// A bound is not finite or `lo > hi`.
    #[error("dimension {index}: bounds [{lo}, {hi}] must be finite with lo <= hi")]
    Bounds {
        /// The dimension.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

/// `n` points of the seeded Owen-scrambled Sobol sequence in the box `[lo, hi]` (one point per
/// row, `lo.len()` coordinates each). Deterministic: the same `(n, box, seed)` gives the same
/// points on every machine. A prefix of `2^k` points is a (t, m, s)-net: evenly spread.
///
/// ```
/// let pts = solvers::optim::sobol_box(8, &[0.0, -1.0], &[30.0, 1.0], 7).unwrap();
/// assert_eq!(pts.len(), 8);
/// assert!(pts.iter().all(|p| (0.0..30.0).contains(&p[0]) && (-1.0..1.0).contains(&p[1])));
/// ```
pub fn sobol_box(
    n: usize,
    lo: &[f64],
    hi: &[f64],
    seed: u64,
) -> Result<Vec<Vec<f64>>, SampleError> {
    let dims = lo.len();
    if dims == 0 || dims > MAX_SAMPLE_DIMENSIONS || hi.len() != dims {
        return Err(SampleError::Size {
            what: "dimensions",
            max: MAX_SAMPLE_DIMENSIONS,
            got: dims,
        });
    }
    if n == 0 || n > MAX_SAMPLE_POINTS {
        return Err(SampleError::Size {
            what: "points",
            max: MAX_SAMPLE_POINTS,
            got: n,
        });
    }
    for (i, (&a, &b)) in lo.iter().zip(hi).enumerate() {
        if !(a.is_finite() && b.is_finite() && a <= b) {
            return Err(SampleError::Bounds {
                index: i,
                lo: a,
                hi: b,
            });
        }
    }
    // fold the 64-bit seed into the crate's 32-bit one
    let s = (seed ^ (seed >> 32)) as u32;
    Ok((0..n as u32)
        .map(|i| {
            (0..dims)
                .map(|d| {
                    let u = f64::from(sobol_burley::sample(i, d as u32, s));
                    lo[d] + u * (hi[d] - lo[d])
                })
                .collect()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_fill_the_box_evenly_and_depend_on_the_seed() {
        let a = sobol_box(64, &[0.0, 10.0], &[1.0, 20.0], 1).unwrap();
        let b = sobol_box(64, &[0.0, 10.0], &[1.0, 20.0], 1).unwrap();
        let c = sobol_box(64, &[0.0, 10.0], &[1.0, 20.0], 2).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        // a (0, m, 2)-net in base 2: every one of the 8 x 8 cells holds exactly one point
        let mut cells = [[0usize; 8]; 8];
        for p in &a {
            let i = (p[0] * 8.0) as usize;
            let j = ((p[1] - 10.0) / 10.0 * 8.0) as usize;
            cells[i][j] += 1;
        }
        assert!(cells.iter().flatten().all(|&c| c == 1), "{cells:?}");
    }

    #[test]
    fn bad_sizes_and_bounds_are_errors() {
        assert!(sobol_box(0, &[0.0], &[1.0], 1).is_err());
        assert!(sobol_box(4, &[], &[], 1).is_err());
        assert!(sobol_box(4, &[1.0], &[0.0], 1).is_err());
        assert!(sobol_box(4, &[f64::NAN], &[0.0], 1).is_err());
        assert!(sobol_box(MAX_SAMPLE_POINTS + 1, &[0.0], &[1.0], 1).is_err());
    }
}
