//! Matrix sign function of a Hamiltonian matrix by the scaled Newton iteration.
//!
//! `Z_0 = H`, `Z_{k+1} = (Z_k / c_k + c_k Z_k^{-1}) / 2` with the determinant scaling
//! `c_k = |det Z_k|^{1/N}` (Byers, "Solving the algebraic Riccati equation with the matrix sign
//! function", Linear Algebra Appl. 85, 1987; Higham, *Functions of Matrices*, SIAM 2008, sec. 5.5).
//! The iteration converges globally and quadratically to `sign(H)` when `H` has no eigenvalue on
//! the imaginary axis. Scaling is switched off once the iterate changes by less than 1e-2
//! (it only speeds up the early, linear phase), and the iterates are projected back onto the
//! Hamiltonian matrices (`J Z` symmetric), which the exact iteration preserves.

use nalgebra::DMatrix;

use super::dense::inverse_logdet;

/// Why the sign iteration stopped without a result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum SignFailure {
    /// An iterate was singular to working precision: `H` has an eigenvalue at (or extremely
    /// near) the origin or the iteration met one on the imaginary axis.
    Singular,
    /// The iteration limit was reached.
    NoConvergence {
        /// Iterations performed.
        iterations: usize,
        /// Relative change in the last iteration.
        last_change: f64,
    },
}

/// `sign(H)` and the number of iterations.
pub(crate) fn hamiltonian_sign(
    h: DMatrix<f64>,
    max_iterations: usize,
    tolerance: f64,
) -> Result<(DMatrix<f64>, usize), SignFailure> {
    let big_n = h.nrows();
    let mut z = h;
    let mut scaling = true;
    let mut last = f64::INFINITY;
    // In the unscaled, quadratically convergent phase the error of the iterate is about the
    // square of the last change, so a change below sqrt(tolerance) means an error below
    // `tolerance` (Higham, Functions of Matrices, sec. 5.8).
    let quadratic = tolerance.sqrt();
    for k in 1..=max_iterations {
        let (zinv, logdet) = inverse_logdet(&z).ok_or(SignFailure::Singular)?;
        let c = if scaling {
            (logdet / big_n as f64).exp()
        } else {
            1.0
        };
        let mut next = zinv;
        let (a, b) = (0.5 * c, 0.5 / c);
        for (nv, zv) in next.iter_mut().zip(z.iter()) {
            *nv = a * *nv + b * zv;
        }
        make_hamiltonian(&mut next);
        let change = norm1_diff(&next, &z) / norm1(&next).max(f64::MIN_POSITIVE);
        z = next;
        if !change.is_finite() {
            return Err(SignFailure::Singular);
        }
        if change <= tolerance || (!scaling && change <= quadratic) {
            return Ok((z, k));
        }
        if change < 1e-2 {
            scaling = false;
        }
        last = change;
    }
    Err(SignFailure::NoConvergence {
        iterations: max_iterations,
        last_change: last,
    })
}

/// Projects a `2n x 2n` matrix onto the Hamiltonian matrices `[[E, F], [G, -E^T]]` with `F`,
/// `G` symmetric (the nearest one in the Frobenius norm).
fn make_hamiltonian(z: &mut DMatrix<f64>) {
    let n = z.nrows() / 2;
    for j in 0..n {
        for i in 0..n {
            // E = (Z11 - Z22^T) / 2, Z22 = -E^T
            let e = 0.5 * (z[(i, j)] - z[(n + j, n + i)]);
            z[(i, j)] = e;
            z[(n + j, n + i)] = -e;
        }
        for i in 0..j {
            let f = 0.5 * (z[(i, n + j)] + z[(j, n + i)]);
            z[(i, n + j)] = f;
            z[(j, n + i)] = f;
            let g = 0.5 * (z[(n + i, j)] + z[(n + j, i)]);
            z[(n + i, j)] = g;
            z[(n + j, i)] = g;
        }
    }
}

/// Matrix 1-norm (largest absolute column sum).
fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `||a - b||_1` without a temporary.
fn norm1_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .zip(b.column_iter())
        .map(|(x, y)| {
            x.iter()
                .zip(y.iter())
                .map(|(p, q)| (p - q).abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    #[test]
    fn sign_of_a_scalar_hamiltonian() {
        // H = [[a, -g], [-q, -a]] has eigenvalues +-sqrt(a^2 + g q); sign(H) = H / sqrt(...).
        let (a, g, q) = (1.0, 2.0, 3.0);
        let h = dmatrix![a, -g; -q, -a];
        let (s, iters) = hamiltonian_sign(h.clone(), 100, 1e-12).unwrap();
        let expect = h / (a * a + g * q).sqrt();
        assert!((s - expect).amax() < 1e-14);
        assert!(iters < 10, "{iters}");
    }

    #[test]
    fn imaginary_axis_eigenvalues_do_not_converge() {
        // H = [[0, -1], [1, 0]] has eigenvalues +-i: no sign exists.
        let h = dmatrix![0.0, -1.0; 1.0, 0.0];
        assert!(hamiltonian_sign(h, 50, 1e-12).is_err());
    }
}
