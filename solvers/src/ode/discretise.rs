//! Exact zero-order-hold discretisation of linear time-invariant systems, a fast stepper for
//! small dense systems, and Van Loan's exact per-step quadratic cost.
//!
//! With the input held constant over a step of length `h`, `x' = A x + B u` is solved exactly by
//! `x_{k+1} = Ad x_k + Bd u_k` with `[[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] h)`
//! (the block-matrix form of `Ad = e^{Ah}`, `Bd = int_0^h e^{As} ds B`).

use nalgebra::DMatrix;

use super::{OdeError, expm};

/// Input buffer length kept on the stack by [`DiscreteLti::simulate`].
const STACK_INPUTS: usize = 16;

/// Exact zero-order-hold discretisation `(Ad, Bd)` of `x' = A x + B u` at step `h >= 0`.
///
/// `A` is `n x n`, `B` is `n x m` (`m` may be 0). Errors on shape mismatches, a negative or
/// non-finite `h`, or non-finite entries.
#[allow(non_snake_case)]
pub fn zoh(
    A: &DMatrix<f64>,
    B: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), OdeError> {
    let (n, m) = check_ab(A, B)?;
    check_h(h)?;
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(A * h));
    big.view_mut((0, n), (n, m)).copy_from(&(B * h));
    let e = expm(&big)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

/// Van Loan's exact cost of one zero-order-hold step (C. F. Van Loan, "Computing integrals
/// involving the matrix exponential", IEEE TAC 23(3), 1978).
///
/// Returns the `(n + m) x (n + m)` symmetric matrix `Wd` with
/// `int_0^h (x(t)^T Q x(t) + u^T R u) dt = z^T Wd z`, `z = [x_k; u_k]`, for `x' = A x + B u`
/// with `u` held at `u_k`: with `Mc = [[A, B], [0, 0]]` and `W = diag(Q, R)`,
/// `expm([[-Mc^T, W], [0, Mc]] h) = [[., F12], [0, F22]]` and `Wd = F22^T F12`.
#[allow(non_snake_case)]
pub fn van_loan_cost(
    A: &DMatrix<f64>,
    B: &DMatrix<f64>,
    Q: &DMatrix<f64>,
    R: &DMatrix<f64>,
    h: f64,
) -> Result<DMatrix<f64>, OdeError> {
    let (n, m) = check_ab(A, B)?;
    check_h(h)?;
    if Q.shape() != (n, n) {
        return Err(OdeError::DimensionMismatch {
            what: "Q (n x n)",
            expected: n,
            got: Q.nrows(),
        });
    }
    if R.shape() != (m, m) {
        return Err(OdeError::DimensionMismatch {
            what: "R (m x m)",
            expected: m,
            got: R.nrows(),
        });
    }
    let p = n + m;
    let mut mc = DMatrix::zeros(p, p);
    mc.view_mut((0, 0), (n, n)).copy_from(A);
    mc.view_mut((0, n), (n, m)).copy_from(B);
    let mut c = DMatrix::zeros(2 * p, 2 * p);
    c.view_mut((0, 0), (p, p)).copy_from(&(-mc.transpose() * h));
    c.view_mut((0, p), (n, n)).copy_from(&(Q * h));
    c.view_mut((n, p + n), (m, m)).copy_from(&(R * h));
    c.view_mut((p, p), (p, p)).copy_from(&(mc * h));
    let f = expm(&c)?;
    let f12 = f.view((0, p), (p, p));
    let f22 = f.view((p, p), (p, p));
    let wd = f22.transpose() * f12;
    Ok((&wd + wd.transpose()) * 0.5)
}

/// A discrete-time linear system `x_{k+1} = Ad x_k + Bd u_k` stored row-major for fast
/// stepping of small dense systems (hand-written mat-vec loops; no allocation per step).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteLti {
    /// Number of states.
    pub n: usize,
    /// Number of inputs.
    pub m: usize,
    /// `Ad`, row-major `n x n`.
    pub ad: Vec<f64>,
    /// `Bd`, row-major `n x m`.
    pub bd: Vec<f64>,
}

impl DiscreteLti {
    /// Builds from row-major `ad` (`n x n`) and `bd` (`n x m`), checking lengths and finiteness.
    pub fn new(n: usize, m: usize, ad: Vec<f64>, bd: Vec<f64>) -> Result<Self, OdeError> {
        if n == 0 {
            return Err(OdeError::ZeroDimension);
        }
        if ad.len() != n * n {
            return Err(OdeError::DimensionMismatch {
                what: "ad (n*n)",
                expected: n * n,
                got: ad.len(),
            });
        }
        if bd.len() != n * m {
            return Err(OdeError::DimensionMismatch {
                what: "bd (n*m)",
                expected: n * m,
                got: bd.len(),
            });
        }
        if ad.iter().chain(&bd).any(|v| !v.is_finite()) {
            return Err(OdeError::NonFiniteInput { what: "ad/bd" });
        }
        Ok(Self { n, m, ad, bd })
    }

    /// Builds from the matrices `Ad` (`n x n`) and `Bd` (`n x m`).
    #[allow(non_snake_case)]
    pub fn from_matrices(Ad: &DMatrix<f64>, Bd: &DMatrix<f64>) -> Result<Self, OdeError> {
        let (n, m) = check_ab(Ad, Bd)?;
        let row_major = |a: &DMatrix<f64>| a.transpose().as_slice().to_vec();
        Self::new(n, m, row_major(Ad), row_major(Bd))
    }

    /// The exact zero-order-hold discretisation of `x' = A x + B u` at step `h` (see [`zoh`]).
    #[allow(non_snake_case)]
    pub fn from_continuous(A: &DMatrix<f64>, B: &DMatrix<f64>, h: f64) -> Result<Self, OdeError> {
        let (ad, bd) = zoh(A, B, h)?;
        Self::from_matrices(&ad, &bd)
    }

    /// `out = Ad x + Bd u`.
    #[inline]
    pub fn step(&self, x: &[f64], u: &[f64], out: &mut [f64]) -> Result<(), OdeError> {
        let (n, m) = (self.n, self.m);
        for (what, len, want) in [("x", x.len(), n), ("u", u.len(), m), ("out", out.len(), n)] {
            if len != want {
                return Err(OdeError::DimensionMismatch {
                    what,
                    expected: want,
                    got: len,
                });
            }
        }
        self.step_unchecked(x, u, out);
        Ok(())
    }

    /// Simulates `steps` steps from `x0`, writing the row-major `(steps + 1) x n` trajectory
    /// (row 0 is `x0`) into `out`. Before step `k` the closure `input(k, x_k, u_k)` writes the
    /// held input `u_k` (length `m`) from the current state, e.g. `u_k = -K x_k` for a sampled
    /// state feedback. No allocation for `m <= 16`.
    pub fn simulate<F: FnMut(usize, &[f64], &mut [f64])>(
        &self,
        x0: &[f64],
        steps: usize,
        mut input: F,
        out: &mut [f64],
    ) -> Result<(), OdeError> {
        let (n, m) = (self.n, self.m);
        if x0.len() != n {
            return Err(OdeError::DimensionMismatch {
                what: "x0",
                expected: n,
                got: x0.len(),
            });
        }
        let rows = steps + 1;
        if out.len() < rows * n {
            return Err(OdeError::DimensionMismatch {
                what: "out ((steps + 1) * n)",
                expected: rows * n,
                got: out.len(),
            });
        }
        let mut stack = [0.0; STACK_INPUTS];
        let mut heap = Vec::new();
        let u: &mut [f64] = if m <= STACK_INPUTS {
            &mut stack[..m]
        } else {
            heap.resize(m, 0.0);
            &mut heap
        };
        out[..n].copy_from_slice(x0);
        match (n, m) {
            (2, 1) => simulate_fixed::<2, 1, F>(&self.ad, &self.bd, steps, input, out),
            (4, 1) => simulate_fixed::<4, 1, F>(&self.ad, &self.bd, steps, input, out),
            (4, 2) => simulate_fixed::<4, 2, F>(&self.ad, &self.bd, steps, input, out),
            (8, 1) => simulate_fixed::<8, 1, F>(&self.ad, &self.bd, steps, input, out),
            (6, 1) => simulate_fixed::<6, 1, F>(&self.ad, &self.bd, steps, input, out),
            (2, 0) => simulate_fixed::<2, 0, F>(&self.ad, &self.bd, steps, input, out),
            (4, 0) => simulate_fixed::<4, 0, F>(&self.ad, &self.bd, steps, input, out),
            _ => {
                for k in 0..steps {
                    let (prev, next) = out[k * n..(k + 2) * n].split_at_mut(n);
                    input(k, prev, u);
                    kernel_dyn(n, m, &self.ad, &self.bd, prev, u, next);
                }
            }
        }
        Ok(())
    }

    /// The mat-vec kernel; lengths checked by the callers. Fixed small sizes are dispatched to
    /// const-generic copies whose loops the compiler unrolls.
    #[inline]
    fn step_unchecked(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        match self.n {
            2 => kernel_fixed::<2>(&self.ad, &self.bd, x, u, out),
            3 => kernel_fixed::<3>(&self.ad, &self.bd, x, u, out),
            4 => kernel_fixed::<4>(&self.ad, &self.bd, x, u, out),
            6 => kernel_fixed::<6>(&self.ad, &self.bd, x, u, out),
            8 => kernel_fixed::<8>(&self.ad, &self.bd, x, u, out),
            _ => kernel_dyn(self.n, self.m, &self.ad, &self.bd, x, u, out),
        }
    }
}

/// `out = Ad x + Bd u` for a compile-time state count `N`.
#[inline(always)]
fn kernel_fixed<const N: usize>(ad: &[f64], bd: &[f64], x: &[f64], u: &[f64], out: &mut [f64]) {
    let m = u.len();
    let (rows, _) = ad.as_chunks::<N>();
    let x: &[f64; N] = x.try_into().expect("length checked by the caller");
    let out: &mut [f64; N] = out.try_into().expect("length checked by the caller");
    for i in 0..N {
        let mut bu = 0.0;
        for (b, uj) in bd[i * m..(i + 1) * m].iter().zip(u) {
            bu += b * uj;
        }
        out[i] = dot_fixed(&rows[i], x) + bu;
    }
}

/// A dot product with two interleaved partial sums, which halves the dependency chain.
#[inline(always)]
fn dot_fixed<const N: usize>(a: &[f64; N], x: &[f64; N]) -> f64 {
    let (mut even, mut odd) = (0.0, 0.0);
    let mut j = 0;
    while j + 1 < N {
        even += a[j] * x[j];
        odd += a[j + 1] * x[j + 1];
        j += 2;
    }
    if j < N {
        even += a[j] * x[j];
    }
    even + odd
}

/// The simulation loop for compile-time sizes: state and input stay in registers.
fn simulate_fixed<const N: usize, const M: usize, F: FnMut(usize, &[f64], &mut [f64])>(
    ad: &[f64],
    bd: &[f64],
    steps: usize,
    mut input: F,
    out: &mut [f64],
) {
    // Local copies (N*N + N*M values): no bounds checks in the loop, and M = 0 needs no
    // special case.
    let mut a_rows = [[0.0; N]; N];
    let mut b_rows = [[0.0; M]; N];
    for i in 0..N {
        a_rows[i].copy_from_slice(&ad[i * N..(i + 1) * N]);
        b_rows[i].copy_from_slice(&bd[i * M..(i + 1) * M]);
    }
    let (rows, _) = out.as_chunks_mut::<N>();
    let mut x = rows[0];
    let mut u = [0.0; M];
    for (k, row) in rows[1..=steps].iter_mut().enumerate() {
        input(k, &x, &mut u);
        let mut next = [0.0; N];
        for i in 0..N {
            next[i] = dot_fixed(&a_rows[i], &x) + dot_fixed(&b_rows[i], &u);
        }
        x = next;
        *row = x;
    }
}

fn kernel_dyn(n: usize, m: usize, ad: &[f64], bd: &[f64], x: &[f64], u: &[f64], out: &mut [f64]) {
    for i in 0..n {
        let mut acc = 0.0;
        for (a, xj) in ad[i * n..(i + 1) * n].iter().zip(x) {
            acc += a * xj;
        }
        for (b, uj) in bd[i * m..(i + 1) * m].iter().zip(u) {
            acc += b * uj;
        }
        out[i] = acc;
    }
}

#[allow(non_snake_case)]
fn check_ab(A: &DMatrix<f64>, B: &DMatrix<f64>) -> Result<(usize, usize), OdeError> {
    let (n, c) = A.shape();
    if n != c {
        return Err(OdeError::NotSquare {
            what: "A",
            rows: n,
            cols: c,
        });
    }
    if n == 0 {
        return Err(OdeError::ZeroDimension);
    }
    if B.nrows() != n {
        return Err(OdeError::DimensionMismatch {
            what: "rows of B",
            expected: n,
            got: B.nrows(),
        });
    }
    Ok((n, B.ncols()))
}

fn check_h(h: f64) -> Result<(), OdeError> {
    if h >= 0.0 && h.is_finite() {
        Ok(())
    } else {
        Err(OdeError::InvalidSetting {
            name: "h",
            value: h,
            reason: "must be finite and >= 0",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_has_closed_form() {
        // x'' = u: Ad = [[1, h], [0, 1]], Bd = [h^2/2, h].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let h = 0.37;
        let (ad, bd) = zoh(&a, &b, h).unwrap();
        let ad_ref = DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0]);
        let bd_ref = DMatrix::from_row_slice(2, 1, &[h * h / 2.0, h]);
        assert!((ad - ad_ref).amax() < 1e-15);
        assert!((bd - bd_ref).amax() < 1e-15);
    }

    #[test]
    fn fixed_and_dynamic_kernels_agree() {
        for n in 1..=9 {
            let m = 2;
            let ad: Vec<f64> = (0..n * n)
                .map(|i| ((i * 7 % 11) as f64 - 5.0) / 10.0)
                .collect();
            let bd: Vec<f64> = (0..n * m).map(|i| (i as f64 - 1.5) / 3.0).collect();
            let x: Vec<f64> = (0..n).map(|i| (i as f64 + 1.0).sin()).collect();
            let u = [0.3, -1.1];
            let sys = DiscreteLti::new(n, m, ad.clone(), bd.clone()).unwrap();
            let mut fast = vec![0.0; n];
            let mut slow = vec![0.0; n];
            sys.step(&x, &u, &mut fast).unwrap();
            kernel_dyn(n, m, &ad, &bd, &x, &u, &mut slow);
            for i in 0..n {
                assert!((fast[i] - slow[i]).abs() < 1e-14, "n = {n}");
            }
        }
    }

    #[test]
    fn specialised_simulation_loops_match_plain_stepping() {
        for (n, m) in [
            (1, 1),
            (2, 0),
            (2, 1),
            (3, 2),
            (4, 0),
            (4, 1),
            (4, 2),
            (6, 1),
            (8, 1),
            (5, 3),
        ] {
            let ad: Vec<f64> = (0..n * n)
                .map(|i| ((i * 5 % 13) as f64 - 6.0) / 20.0)
                .collect();
            let bd: Vec<f64> = (0..n * m).map(|i| (i as f64 - 0.5) / 4.0).collect();
            let sys = DiscreteLti::new(n, m, ad.clone(), bd.clone()).unwrap();
            let x0: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5).cos()).collect();
            let feedback = |k: usize, x: &[f64], u: &mut [f64]| {
                for (j, uj) in u.iter_mut().enumerate() {
                    *uj = -0.3 * x[j % x.len()] + 0.01 * k as f64;
                }
            };
            let steps = 25;
            let mut fast = vec![0.0; n * (steps + 1)];
            sys.simulate(&x0, steps, feedback, &mut fast).unwrap();
            let mut x = x0.clone();
            let mut u = vec![0.0; m];
            let mut next = vec![0.0; n];
            for k in 0..steps {
                feedback(k, &x, &mut u);
                kernel_dyn(n, m, &ad, &bd, &x, &u, &mut next);
                x.copy_from_slice(&next);
                for i in 0..n {
                    let d = (fast[(k + 1) * n + i] - x[i]).abs();
                    assert!(d < 1e-13 * (1.0 + x[i].abs()), "n {n} m {m} step {k}: {d}");
                }
            }
        }
    }

    #[test]
    fn bad_shapes_are_errors() {
        let a = DMatrix::<f64>::zeros(2, 2);
        assert!(zoh(&DMatrix::zeros(2, 3), &DMatrix::zeros(2, 1), 0.1).is_err());
        assert!(zoh(&a, &DMatrix::zeros(3, 1), 0.1).is_err());
        assert!(zoh(&a, &DMatrix::zeros(2, 1), -0.1).is_err());
        assert!(zoh(&a, &DMatrix::zeros(2, 1), f64::NAN).is_err());
        assert!(DiscreteLti::new(2, 1, vec![0.0; 3], vec![0.0; 2]).is_err());
        assert!(DiscreteLti::new(2, 1, vec![0.0; 4], vec![f64::NAN; 2]).is_err());
        let sys = DiscreteLti::new(2, 1, vec![1.0, 0.0, 0.0, 1.0], vec![0.0, 1.0]).unwrap();
        assert!(sys.step(&[1.0], &[0.0], &mut [0.0; 2]).is_err());
        assert!(
            sys.simulate(&[1.0, 0.0], 3, |_, _, _| {}, &mut [0.0; 7])
                .is_err()
        );
        let q = DMatrix::<f64>::identity(2, 2);
        let r = DMatrix::<f64>::identity(2, 2);
        assert!(van_loan_cost(&a, &DMatrix::zeros(2, 1), &q, &r, 0.1).is_err());
    }
}
