//! Matrix exponential by scaling and squaring with Pade approximants.
//!
//! N. J. Higham, "The scaling and squaring method for the matrix exponential revisited",
//! SIAM J. Matrix Anal. Appl. 26(4), 2005, Algorithm 2.3: the diagonal Pade approximant
//! `r_m` of degree `m` in {3, 5, 7, 9, 13} is used directly when `||A||_1 <= theta_m`; otherwise
//! `A` is scaled by `2^-s` so that `||A / 2^s||_1 <= theta_13`, `r_13` is evaluated and squared
//! `s` times. The `theta_m` bound the backward error by the unit round-off in double precision.

use faer::linalg::solvers::Solve;
use nalgebra::DMatrix;

use super::OdeError;

/// `theta_m` of Higham (2005), Table 2.3, for m = 3, 5, 7, 9, 13.
#[allow(clippy::excessive_precision)] // Higham's table, digits as published
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.539398330063230e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

/// Pade coefficients `b_0..b_m` of `r_m` (Higham 2005, eq 2.4 scaled to integers).
pub(super) const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
pub(super) const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
pub(super) const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
pub(super) const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
pub(super) const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// The matrix exponential `e^A` of a square matrix (Higham 2005, Algorithm 2.3).
///
/// Errors: [`OdeError::NotSquare`], [`OdeError::NonFiniteInput`] for NaN or infinite entries,
/// and [`OdeError::SingularPade`] if the Pade denominator cannot be factored (not expected for
/// finite input: after scaling, `||A||_1 <= theta_13` keeps it well conditioned). An empty matrix
/// returns an empty matrix.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, OdeError> {
    let (rows, cols) = a.shape();
    if rows != cols {
        return Err(OdeError::NotSquare {
            what: "expm argument",
            rows,
            cols,
        });
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(OdeError::NonFiniteInput {
            what: "expm argument",
        });
    }
    let n = rows;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let norm = norm1(a);
    let ident = DMatrix::<f64>::identity(n, n);
    for &(m, theta) in &THETA[..4] {
        if norm <= theta {
            let b: &[f64] = match m {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            let (u, v) = pade_low(a, b, &ident);
            return solve_pade(&u, &v);
        }
    }
    let theta13 = THETA[4].1;
    let s = if norm > theta13 {
        (norm / theta13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scaled = a * 2f64.powi(-s);
    let (u, v) = pade13(&scaled, &ident);
    let mut r = solve_pade(&u, &v)?;
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}

/// The 1-norm (largest absolute column sum).
fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Odd part `U = A * sum b_{2j+1} A^{2j}` and even part `V = sum b_{2j} A^{2j}` for m <= 9.
fn pade_low(a: &DMatrix<f64>, b: &[f64], ident: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let a2 = a * a;
    let mut pow = ident.clone(); // A^{2j}
    let mut u_inner = ident * b[1];
    let mut v = ident * b[0];
    let m = b.len() - 1;
    for j in 1..=m / 2 {
        pow = &pow * &a2;
        u_inner += &pow * b[2 * j + 1];
        v += &pow * b[2 * j];
    }
    (a * u_inner, v)
}

/// `U` and `V` of `r_13` with the 6-multiplication scheme of Higham (2005), eq 2.7.
fn pade13(a: &DMatrix<f64>, ident: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let b = &B13;
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_hi = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9]);
    let u = a * (u_hi + &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + ident * b[1]);
    let v_hi = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8]);
    let v = v_hi + &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + ident * b[0];
    (u, v)
}

/// `r_m = (V - U)^{-1} (V + U)`.
fn solve_pade(u: &DMatrix<f64>, v: &DMatrix<f64>) -> Result<DMatrix<f64>, OdeError> {
    let p = v + u;
    let q = v - u;
    let r = if q.nrows() >= FAER_MIN_DIM {
        // blocked LU: nalgebra's unblocked factors and solves dominate from a few hundred on
        let f = faer::MatRef::from_column_major_slice(q.as_slice(), q.nrows(), q.ncols());
        let rhs = faer::MatRef::from_column_major_slice(p.as_slice(), p.nrows(), p.ncols());
        let s = f.partial_piv_lu().solve(rhs);
        Some(DMatrix::from_fn(s.nrows(), s.ncols(), |i, j| s[(i, j)]))
    } else {
        q.lu().solve(&p)
    };
    r.filter(|r| r.iter().all(|x| x.is_finite()))
        .ok_or(OdeError::SingularPade)
}

/// Dimension from which the Pade denominator is factored by faer's blocked LU (above every
/// shipped problem's, whose results stay those of nalgebra's LU bit for bit).
const FAER_MIN_DIM: usize = 256;

#[cfg(test)]
mod tests {
    use super::*;

    fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn every_pade_degree_matches_nalgebra() {
        // Norms that land in each branch: m = 3, 5, 7, 9 and 13 with and without scaling.
        let base =
            DMatrix::from_row_slice(3, 3, &[0.3, -0.7, 0.2, 0.5, 0.1, -0.4, -0.2, 0.6, -0.5]);
        let n1 = norm1(&base);
        for target in [0.01, 0.2, 0.9, 2.0, 5.0, 40.0, 300.0] {
            let a = &base * (target / n1);
            let e = expm(&a).unwrap();
            let reference = a.clone().exp();
            let scale = reference.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            let d = max_abs_diff(&e, &reference);
            assert!(
                d <= 1e-12 * scale,
                "norm {target}: diff {d} (scale {scale})"
            );
        }
    }

    #[test]
    fn shape_and_finiteness_errors() {
        assert!(matches!(
            expm(&DMatrix::zeros(2, 3)),
            Err(OdeError::NotSquare { .. })
        ));
        let mut a = DMatrix::zeros(2, 2);
        a[(0, 1)] = f64::NAN;
        assert!(matches!(expm(&a), Err(OdeError::NonFiniteInput { .. })));
        assert_eq!(expm(&DMatrix::zeros(0, 0)).unwrap().shape(), (0, 0));
    }
}
