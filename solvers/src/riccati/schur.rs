//! Real Schur form `M = U T U^T` (nalgebra's Francis QR, with an iteration cap) with the block
//! structure of the quasi-triangular `T` made explicit for the Bartels-Stewart solvers.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::RiccatiError;

/// A real Schur decomposition with its diagonal blocks.
#[derive(Debug, Clone)]
pub(crate) struct RealSchur {
    /// Orthogonal factor.
    pub u: DMatrix<f64>,
    /// Upper quasi-triangular factor; entries below the first subdiagonal are exactly zero,
    /// and a subdiagonal entry is non-zero only inside a 2 x 2 block.
    pub t: DMatrix<f64>,
    /// Diagonal blocks as `(start, size)` with size 1 or 2, in order.
    pub blocks: Vec<(usize, usize)>,
}

impl RealSchur {
    /// Decomposes `m` (square, finite).
    pub(crate) fn new(m: DMatrix<f64>) -> Result<Self, RiccatiError> {
        let n = m.nrows();
        // nalgebra counts QR sweeps over the whole matrix; LAPACK allows 30 per eigenvalue.
        let max_iter = 100 + 40 * n;
        // `Schur::new` has no iteration cap and was seen to loop forever: always `try_new`.
        let schur = nalgebra::Schur::try_new(m, f64::EPSILON, max_iter).ok_or(
            RiccatiError::NoConvergence {
                stage: "real Schur decomposition (Francis QR)",
                iterations: max_iter,
            },
        )?;
        let (u, mut t) = schur.unpack();
        for j in 0..n {
            for i in (j + 2)..n {
                t[(i, j)] = 0.0;
            }
        }
        let mut blocks = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            if i + 1 < n && t[(i + 1, i)] != 0.0 {
                if i + 2 < n && t[(i + 2, i + 1)] != 0.0 {
                    return Err(RiccatiError::NoConvergence {
                        stage: "real Schur decomposition (unreduced 3x3 block)",
                        iterations: max_iter,
                    });
                }
                blocks.push((i, 2));
                i += 2;
            } else {
                blocks.push((i, 1));
                i += 1;
            }
        }
        Ok(Self { u, t, blocks })
    }

    /// Eigenvalues from the diagonal blocks, sorted by real part, then imaginary part.
    pub(crate) fn eigenvalues(&self) -> Vec<Complex64> {
        let mut ev = Vec::with_capacity(self.t.nrows());
        for &(s, size) in &self.blocks {
            if size == 1 {
                ev.push(Complex64::new(self.t[(s, s)], 0.0));
            } else {
                let (a, b) = (self.t[(s, s)], self.t[(s, s + 1)]);
                let (c, d) = (self.t[(s + 1, s)], self.t[(s + 1, s + 1)]);
                let mean = 0.5 * (a + d);
                let half = 0.5 * (a - d);
                let disc = half * half + b * c;
                if disc >= 0.0 {
                    let r = disc.sqrt();
                    // Avoid cancellation: the larger-magnitude root first, then det / it.
                    let big = if mean >= 0.0 { mean + r } else { mean - r };
                    let det = a * d - b * c;
                    let small = if big != 0.0 { det / big } else { 0.0 };
                    ev.push(Complex64::new(big, 0.0));
                    ev.push(Complex64::new(small, 0.0));
                } else {
                    let im = (-disc).sqrt();
                    ev.push(Complex64::new(mean, im));
                    ev.push(Complex64::new(mean, -im));
                }
            }
        }
        sort_eigenvalues(&mut ev);
        ev
    }
}

/// Sorts eigenvalues by real part, then imaginary part, ascending (deterministic).
pub(crate) fn sort_eigenvalues(ev: &mut [Complex64]) {
    ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reconstructs_and_finds_eigenvalues() {
        // Rotation-like block (eigenvalues -1 +- 2i) coupled to real eigenvalues 3 and -0.5.
        let m = DMatrix::from_row_slice(
            4,
            4,
            &[
                -1.0, 2.0, 0.3, 0.1, -2.0, -1.0, 0.2, 0.0, 0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, -0.5,
            ],
        );
        let p = DMatrix::from_fn(4, 4, |i, j| if i == j { 2.0 } else { 0.1 * (i + j) as f64 });
        let a = &p * &m * p.clone().try_inverse().unwrap();
        let s = RealSchur::new(a.clone()).unwrap();
        let back = &s.u * &s.t * s.u.transpose();
        assert!((back - &a).norm() < 1e-12 * a.norm());
        let ev = s.eigenvalues();
        let want = [
            Complex64::new(-1.0, -2.0),
            Complex64::new(-1.0, 2.0),
            Complex64::new(-0.5, 0.0),
            Complex64::new(3.0, 0.0),
        ];
        for (g, w) in ev.iter().zip(want.iter()) {
            assert!((g - w).norm() < 1e-10, "{g} vs {w}");
        }
        assert_eq!(s.blocks.iter().map(|b| b.1).sum::<usize>(), 4);
    }
}
