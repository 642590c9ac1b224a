//! The Frechet derivative of the matrix exponential, `L(A, E) = d/de e^{A + e E}` at `e = 0`,
//! by scaling and squaring with Pade approximants differentiated term by term (A. H. Al-Mohy and
//! N. J. Higham, "Computing the Frechet derivative of the matrix exponential, with an
//! application to condition number estimation", SIAM J. Matrix Anal. Appl. 30(4), 2009,
//! Algorithm 6.4; the thresholds `ell_m` of their Table 6.1, as in SciPy's `expm_frechet`).
//!
//! The block identity `expm([[A, E], [0, A]]) = [[e^A, L(A, E)], [0, e^A]]` gives the same
//! number from one exponential of twice the size, eight times the work; here the powers of `A`,
//! the Pade denominator's factorisation and the squarings of `e^A` are shared by every
//! direction, and each direction adds about a dozen products of the size of `A`.

use faer::linalg::solvers::Solve;
use nalgebra::DMatrix;

use super::OdeError;

/// `ell_m` of Al-Mohy & Higham (2009), Table 6.1, for m = 3, 5, 7, 9, 13.
const ELL: [(usize, f64); 5] = [
    (3, 1.08e-2),
    (5, 2.00e-1),
    (7, 7.83e-1),
    (9, 1.78e0),
    (13, 4.74e0),
];

/// Pade coefficients `b_0..b_m` of `r_m` (as in [`super::expm`]).
const B: [&[f64]; 4] = [
    &[120.0, 60.0, 12.0, 1.0],
    &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
    &[
        17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
    ],
    &[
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
    ],
];
const B13: [f64; 14] = [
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

/// Dimension from which the Pade denominator is factored by faer's blocked LU.
const FAER_MIN_DIM: usize = 64;

/// The LU factors of the Pade denominator `V - U`.
enum Factor {
    Small(nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>),
    Large(faer::linalg::solvers::PartialPivLu<f64>),
}

impl Factor {
    fn new(q: DMatrix<f64>) -> Self {
        if q.nrows() >= FAER_MIN_DIM {
            let f = faer::MatRef::from_column_major_slice(q.as_slice(), q.nrows(), q.ncols());
            Factor::Large(f.partial_piv_lu())
        } else {
            Factor::Small(q.lu())
        }
    }

    /// `(V - U)^{-1} rhs`, `None` when singular or not finite.
    fn solve(&self, rhs: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let x = match self {
            Factor::Small(lu) => lu.solve(rhs)?,
            Factor::Large(lu) => {
                let r =
                    faer::MatRef::from_column_major_slice(rhs.as_slice(), rhs.nrows(), rhs.ncols());
                let s = lu.solve(r);
                DMatrix::from_fn(s.nrows(), s.ncols(), |i, j| s[(i, j)])
            }
        };
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

/// What the directions share: the scaled `A`, its powers, the Pade parts and the factors.
struct Shared {
    a: DMatrix<f64>,
    /// Even powers `A^{2j}`, `j = 0..` (`m <= 9`), or `I, A^2, A^4, A^6` (`m = 13`).
    pows: Vec<DMatrix<f64>>,
    m: usize,
    /// `2^-s`.
    scale: f64,
    /// `W1` (`m = 13`; empty otherwise).
    w1: DMatrix<f64>,
    /// `W` with `U = A W` (`m = 13`), or the odd inner sum (`m <= 9`).
    w: DMatrix<f64>,
    /// `Z1` (`m = 13`; empty otherwise).
    z1: DMatrix<f64>,
    factor: Factor,
    /// `r_m`, then its squarings: `R_0 .. R_s` (`R_s = e^A`).
    r: Vec<DMatrix<f64>>,
}

/// `e^A` and the Frechet derivatives `L(A, E_i)` along each direction `E_i` (see the module
/// docs).
///
/// Errors: [`OdeError::NotSquare`] or [`OdeError::DimensionMismatch`] for shapes,
/// [`OdeError::NonFiniteInput`] for NaN or infinite entries, [`OdeError::SingularPade`] if the
/// Pade denominator cannot be factored.
///
/// ```
/// use nalgebra::dmatrix;
/// // diagonal A = diag(a, b), E = [[0, 1], [0, 0]]: L_12 = (e^a - e^b) / (a - b)
/// let (e, l) = solvers::ode::expm_frechet(&dmatrix![1.0, 0.0; 0.0, -0.5],
///     &[dmatrix![0.0, 1.0; 0.0, 0.0]]).unwrap();
/// let want = (1.0f64.exp() - (-0.5f64).exp()) / 1.5;
/// assert!((l[0][(0, 1)] - want).abs() < 1e-14 * want);
/// assert!((e[(0, 0)] - 1.0f64.exp()).abs() < 1e-14);
/// ```
pub fn expm_frechet(
    a: &DMatrix<f64>,
    es: &[DMatrix<f64>],
) -> Result<(DMatrix<f64>, Vec<DMatrix<f64>>), OdeError> {
    let n = check(a, es)?;
    if n == 0 {
        return Ok((DMatrix::zeros(0, 0), es.to_vec()));
    }
    let sh = shared(a)?;
    let mut out = Vec::with_capacity(es.len());
    for e in es {
        out.push(direction(&sh, &(e * sh.scale))?);
    }
    let r = sh.r.last().expect("R_0 at least").clone();
    Ok((r, out))
}

fn check(a: &DMatrix<f64>, es: &[DMatrix<f64>]) -> Result<usize, OdeError> {
    let (rows, cols) = a.shape();
    if rows != cols {
        return Err(OdeError::NotSquare {
            what: "expm_frechet argument",
            rows,
            cols,
        });
    }
    for e in es {
        if e.shape() != (rows, rows) {
            return Err(OdeError::DimensionMismatch {
                what: "E (like A)",
                expected: rows,
                got: e.nrows(),
            });
        }
    }
    if a.iter()
        .chain(es.iter().flat_map(|e| e.iter()))
        .any(|v| !v.is_finite())
    {
        return Err(OdeError::NonFiniteInput {
            what: "expm_frechet argument",
        });
    }
    Ok(rows)
}

/// The 1-norm (largest absolute column sum).
fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The direction-free part: degree, scaling, powers, `U`, `V`, the factors and `R_0 .. R_s`.
fn shared(a0: &DMatrix<f64>) -> Result<Shared, OdeError> {
    let n = a0.nrows();
    let ident = DMatrix::<f64>::identity(n, n);
    let norm = norm1(a0);
    let low = ELL[..4].iter().position(|&(_, ell)| norm <= ell);
    let (m, s) = match low {
        Some(i) => (ELL[i].0, 0),
        None => (13, (norm / ELL[4].1).log2().ceil().max(0.0) as i32),
    };
    let scale = 2f64.powi(-s);
    let a = a0 * scale;
    let a2 = &a * &a;
    let (pows, u, v, w1, w, z1) = if m == 13 {
        let b = &B13;
        let a4 = &a2 * &a2;
        let a6 = &a2 * &a4;
        let w1 = &a6 * b[13] + &a4 * b[11] + &a2 * b[9];
        let w2 = &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + &ident * b[1];
        let z1 = &a6 * b[12] + &a4 * b[10] + &a2 * b[8];
        let z2 = &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + &ident * b[0];
        let w = &a6 * &w1 + w2;
        let u = &a * &w;
        let v = &a6 * &z1 + z2;
        (vec![ident, a2, a4, a6], u, v, w1, w, z1)
    } else {
        let b = B[(m - 3) / 2];
        let mut pows = vec![ident.clone(), a2];
        for j in 2..=m / 2 {
            let next = &pows[j - 1] * &pows[1];
            pows.push(next);
        }
        let mut inner = &ident * b[1];
        let mut v = &ident * b[0];
        for j in 1..=m / 2 {
            inner += &pows[j] * b[2 * j + 1];
            v += &pows[j] * b[2 * j];
        }
        let u = &a * &inner;
        (
            pows,
            u,
            v,
            DMatrix::zeros(0, 0),
            inner,
            DMatrix::zeros(0, 0),
        )
    };
    let factor = Factor::new(&v - &u);
    let r0 = factor.solve(&(&u + &v)).ok_or(OdeError::SingularPade)?;
    let mut r = vec![r0];
    for k in 0..s as usize {
        let next = &r[k] * &r[k];
        r.push(next);
    }
    Ok(Shared {
        a,
        pows,
        m,
        scale,
        w1,
        w,
        z1,
        factor,
        r,
    })
}

/// `L(A, E)` for one scaled direction `e`.
fn direction(sh: &Shared, e: &DMatrix<f64>) -> Result<DMatrix<f64>, OdeError> {
    let (a, p) = (&sh.a, &sh.pows);
    let m2 = a * e + e * a;
    let (lu, lv) = if sh.m == 13 {
        let b = &B13;
        let m4 = &p[1] * &m2 + &m2 * &p[1];
        let m6 = &p[2] * &m2 + &m4 * &p[1];
        let lw1 = &m6 * b[13] + &m4 * b[11] + &m2 * b[9];
        let lw2 = &m6 * b[7] + &m4 * b[5] + &m2 * b[3];
        let lz1 = &m6 * b[12] + &m4 * b[10] + &m2 * b[8];
        let lz2 = &m6 * b[6] + &m4 * b[4] + &m2 * b[2];
        let lw = &p[3] * lw1 + &m6 * &sh.w1 + lw2;
        let lu = a * lw + e * &sh.w;
        let lv = &p[3] * lz1 + &m6 * &sh.z1 + lz2;
        (lu, lv)
    } else {
        let b = B[(sh.m - 3) / 2];
        // d(A^{2j}) = d(A^{2j-2}) A^2 + A^{2j-2} dA^2
        let mut dpow = m2.clone();
        let mut dinner = &dpow * b[3];
        let mut lv = &dpow * b[2];
        for j in 2..=sh.m / 2 {
            dpow = &dpow * &p[1] + &p[j - 1] * &m2;
            dinner += &dpow * b[2 * j + 1];
            lv += &dpow * b[2 * j];
        }
        (a * dinner + e * &sh.w, lv)
    };
    let r0 = &sh.r[0];
    let rhs = &lu + &lv + (&lu - &lv) * r0;
    let mut l = sh.factor.solve(&rhs).ok_or(OdeError::SingularPade)?;
    for rk in &sh.r[..sh.r.len() - 1] {
        l = rk * &l + &l * rk;
    }
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::expm;

    /// The reference: the upper-right block of `expm([[A, E], [0, A]])`.
    fn by_block(a: &DMatrix<f64>, e: &DMatrix<f64>) -> DMatrix<f64> {
        let n = a.nrows();
        let mut big = DMatrix::zeros(2 * n, 2 * n);
        big.view_mut((0, 0), (n, n)).copy_from(a);
        big.view_mut((0, n), (n, n)).copy_from(e);
        big.view_mut((n, n), (n, n)).copy_from(a);
        expm(&big).unwrap().view((0, n), (n, n)).into_owned()
    }

    /// A deterministic pseudo-random matrix.
    fn matrix(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(n, n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
    }

    #[test]
    fn every_degree_and_scaling_matches_the_block_identity() {
        let base = matrix(6, 1);
        let n1 = norm1(&base);
        let es = [matrix(6, 2), matrix(6, 3)];
        // norms in each branch: m = 3, 5, 7, 9, 13 unscaled and scaled
        for target in [0.005, 0.1, 0.5, 1.5, 4.0, 30.0] {
            let a = &base * (target / n1);
            let (r, ls) = expm_frechet(&a, &es).unwrap();
            let ra = expm(&a).unwrap();
            assert!((&r - &ra).amax() <= 1e-13 * ra.amax(), "norm {target}");
            for (e, l) in es.iter().zip(&ls) {
                let want = by_block(&a, e);
                let d = (l - &want).amax();
                assert!(d <= 1e-12 * want.amax(), "norm {target}: {d}");
            }
        }
    }

    #[test]
    fn a_large_matrix_through_the_blocked_factors_matches() {
        let n = FAER_MIN_DIM + 6;
        let a = matrix(n, 7) * (2.0 / n as f64);
        let e = matrix(n, 8);
        let (_, ls) = expm_frechet(&a, std::slice::from_ref(&e)).unwrap();
        let want = by_block(&a, &e);
        assert!((&ls[0] - &want).amax() <= 1e-12 * want.amax());
    }

    #[test]
    fn derivative_matches_a_central_difference() {
        let a = matrix(5, 11) * 3.0;
        let e = matrix(5, 12);
        let (_, ls) = expm_frechet(&a, std::slice::from_ref(&e)).unwrap();
        let h = 1e-6;
        let fd = (expm(&(&a + &e * h)).unwrap() - expm(&(&a - &e * h)).unwrap()) / (2.0 * h);
        assert!((&ls[0] - &fd).amax() <= 1e-7 * fd.amax());
    }

    #[test]
    fn shapes_and_finiteness_are_errors() {
        let a = DMatrix::<f64>::zeros(2, 2);
        assert!(matches!(
            expm_frechet(&DMatrix::zeros(2, 3), &[]),
            Err(OdeError::NotSquare { .. })
        ));
        assert!(matches!(
            expm_frechet(&a, &[DMatrix::zeros(3, 3)]),
            Err(OdeError::DimensionMismatch { .. })
        ));
        let mut e = DMatrix::zeros(2, 2);
        e[(1, 0)] = f64::NAN;
        assert!(matches!(
            expm_frechet(&a, &[e]),
            Err(OdeError::NonFiniteInput { .. })
        ));
        let (r, ls) = expm_frechet(&DMatrix::zeros(0, 0), &[]).unwrap();
        assert_eq!((r.shape(), ls.len()), ((0, 0), 0));
    }
}
