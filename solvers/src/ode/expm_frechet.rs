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

use nalgebra::DMatrix;

use super::OdeError;
use super::expm::{B3, B5, B7, B9, B13};
use super::upper::{PadeMatrix, SharedUpper, UpperBlock};

/// `ell_m` of Al-Mohy & Higham (2009), Table 6.1, for m = 3, 5, 7, 9, 13.
const ELL: [(usize, f64); 5] = [
    (3, 1.08e-2),
    (5, 2.00e-1),
    (7, 7.83e-1),
    (9, 1.78e0),
    (13, 4.74e0),
];

/// Pade coefficients `b_0..b_m` of `r_m`, `m` = 3, 5, 7, 9 (those of [`super::expm`]).
const B: [&[f64]; 4] = [&B3, &B5, &B7, &B9];

/// What the directions share: the scaled `A`, its powers, the Pade parts and the factors.
struct Shared<T: PadeMatrix> {
    a: T,
    /// Even powers `A^{2j}`, `j = 0..` (`m <= 9`), or `I, A^2, A^4, A^6` (`m = 13`).
    pows: Vec<T>,
    m: usize,
    /// `2^-s`.
    scale: f64,
    /// `W1` (`m = 13`; `None` otherwise).
    w1: Option<T>,
    /// `W` with `U = A W` (`m = 13`), or the odd inner sum (`m <= 9`).
    w: T,
    /// `Z1` (`m = 13`; `None` otherwise).
    z1: Option<T>,
    factor: T::Factor,
    /// `r_m`, then its squarings: `R_0 .. R_s` (`R_s = e^A`).
    r: Vec<T>,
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
    check(a, es)?;
    frechet(a, es)
}

/// [`expm_frechet`] of a block upper-triangular matrix along block upper-triangular
/// directions ([`UpperBlock`]: four block products per product instead of eight).
///
/// Errors: [`OdeError::NotSquare`] for blocks not square and of one size,
/// [`OdeError::DimensionMismatch`] for a direction of another size, and as [`expm_frechet`].
pub fn expm_frechet_upper(
    a: &UpperBlock,
    es: &[UpperBlock],
) -> Result<(UpperBlock, Vec<UpperBlock>), OdeError> {
    check_upper(a, es)?;
    frechet(a, es)
}

/// `e^A` of a block upper-triangular matrix ([`expm_frechet_upper`] without directions).
pub fn expm_upper(a: &UpperBlock) -> Result<UpperBlock, OdeError> {
    Ok(expm_frechet_upper(a, &[])?.0)
}

/// `e^A` of block upper-triangular matrices sharing their diagonal blocks ([`SharedUpper`]).
pub(crate) fn expm_shared(a: &SharedUpper) -> Result<SharedUpper, OdeError> {
    if !a.finite() {
        return Err(OdeError::NonFiniteInput {
            what: "expm_upper argument",
        });
    }
    Ok(frechet(a, &[])?.0)
}

fn frechet<T: PadeMatrix>(a: &T, es: &[T]) -> Result<(T, Vec<T>), OdeError> {
    if a.size() == 0 {
        return Ok((a.clone(), es.to_vec()));
    }
    let sh = shared(a)?;
    let mut out = Vec::with_capacity(es.len());
    for e in es {
        out.push(direction(&sh, &e.scaled(sh.scale))?);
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
    if !(a.finite() && es.iter().all(PadeMatrix::finite)) {
        return Err(OdeError::NonFiniteInput {
            what: "expm_frechet argument",
        });
    }
    Ok(rows)
}

fn check_upper(a: &UpperBlock, es: &[UpperBlock]) -> Result<usize, OdeError> {
    if !a.well_shaped() {
        return Err(OdeError::NotSquare {
            what: "expm_frechet_upper blocks",
            rows: a.a12.nrows(),
            cols: a.a12.ncols(),
        });
    }
    let p = a.a11.nrows();
    for e in es {
        if !e.well_shaped() || e.a11.nrows() != p {
            return Err(OdeError::DimensionMismatch {
                what: "E's blocks (like A's)",
                expected: p,
                got: e.a11.nrows(),
            });
        }
    }
    if !(a.finite() && es.iter().all(PadeMatrix::finite)) {
        return Err(OdeError::NonFiniteInput {
            what: "expm_frechet_upper argument",
        });
    }
    Ok(p)
}

/// `sum_i t_i c_i`, summed in order.
fn lin<T: PadeMatrix>(terms: &[(&T, f64)]) -> T {
    let mut acc = terms[0].0.scaled(terms[0].1);
    for (t, c) in &terms[1..] {
        acc = acc.plus(&t.scaled(*c));
    }
    acc
}

/// The direction-free part: degree, scaling, powers, `U`, `V`, the factors and `R_0 .. R_s`.
fn shared<T: PadeMatrix>(a0: &T) -> Result<Shared<T>, OdeError> {
    let ident = a0.identity_like();
    let norm = a0.norm1();
    let low = ELL[..4].iter().position(|&(_, ell)| norm <= ell);
    let (m, s) = match low {
        Some(i) => (ELL[i].0, 0),
        None => (13, (norm / ELL[4].1).log2().ceil().max(0.0) as i32),
    };
    let scale = 2f64.powi(-s);
    let a = a0.scaled(scale);
    let a2 = a.mul(&a);
    let (pows, u, v, w1, w, z1) = if m == 13 {
        let b = &B13;
        let a4 = a2.mul(&a2);
        let a6 = a2.mul(&a4);
        let w1 = lin(&[(&a6, b[13]), (&a4, b[11]), (&a2, b[9])]);
        let w2 = lin(&[(&a6, b[7]), (&a4, b[5]), (&a2, b[3]), (&ident, b[1])]);
        let z1 = lin(&[(&a6, b[12]), (&a4, b[10]), (&a2, b[8])]);
        let z2 = lin(&[(&a6, b[6]), (&a4, b[4]), (&a2, b[2]), (&ident, b[0])]);
        let w = a6.mul(&w1).plus(&w2);
        let u = a.mul(&w);
        let v = a6.mul(&z1).plus(&z2);
        (vec![ident, a2, a4, a6], u, v, Some(w1), w, Some(z1))
    } else {
        let b = B[(m - 3) / 2];
        let mut pows = vec![ident.clone(), a2];
        for j in 2..=m / 2 {
            let next = pows[j - 1].mul(&pows[1]);
            pows.push(next);
        }
        let mut inner = ident.scaled(b[1]);
        let mut v = ident.scaled(b[0]);
        for j in 1..=m / 2 {
            inner = inner.plus(&pows[j].scaled(b[2 * j + 1]));
            v = v.plus(&pows[j].scaled(b[2 * j]));
        }
        let u = a.mul(&inner);
        (pows, u, v, None, inner, None)
    };
    let factor = v.minus(&u).factor();
    let r0 = T::solve(&factor, &u.plus(&v)).ok_or(OdeError::SingularPade)?;
    let mut r = vec![r0];
    for k in 0..s as usize {
        let next = r[k].mul(&r[k]);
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
fn direction<T: PadeMatrix>(sh: &Shared<T>, e: &T) -> Result<T, OdeError> {
    let (a, p) = (&sh.a, &sh.pows);
    let m2 = a.mul(e).plus(&e.mul(a));
    let (lu, lv) = match (&sh.w1, &sh.z1) {
        (Some(w1), Some(z1)) => {
            let b = &B13;
            let m4 = p[1].mul(&m2).plus(&m2.mul(&p[1]));
            let m6 = p[2].mul(&m2).plus(&m4.mul(&p[1]));
            let lw1 = lin(&[(&m6, b[13]), (&m4, b[11]), (&m2, b[9])]);
            let lw2 = lin(&[(&m6, b[7]), (&m4, b[5]), (&m2, b[3])]);
            let lz1 = lin(&[(&m6, b[12]), (&m4, b[10]), (&m2, b[8])]);
            let lz2 = lin(&[(&m6, b[6]), (&m4, b[4]), (&m2, b[2])]);
            let lw = p[3].mul(&lw1).plus(&m6.mul(w1)).plus(&lw2);
            let lu = a.mul(&lw).plus(&e.mul(&sh.w));
            let lv = p[3].mul(&lz1).plus(&m6.mul(z1)).plus(&lz2);
            (lu, lv)
        }
        _ => {
            let b = B[(sh.m - 3) / 2];
            // d(A^{2j}) = d(A^{2j-2}) A^2 + A^{2j-2} dA^2
            let mut dpow = m2.clone();
            let mut dinner = dpow.scaled(b[3]);
            let mut lv = dpow.scaled(b[2]);
            for j in 2..=sh.m / 2 {
                dpow = dpow.mul(&p[1]).plus(&p[j - 1].mul(&m2));
                dinner = dinner.plus(&dpow.scaled(b[2 * j + 1]));
                lv = lv.plus(&dpow.scaled(b[2 * j]));
            }
            (a.mul(&dinner).plus(&e.mul(&sh.w)), lv)
        }
    };
    let r0 = &sh.r[0];
    let rhs = lu.clone().plus(&lv).plus(&lu.minus(&lv).mul(r0));
    let mut l = T::solve(&sh.factor, &rhs).ok_or(OdeError::SingularPade)?;
    for rk in &sh.r[..sh.r.len() - 1] {
        l = rk.mul(&l).plus(&l.mul(rk));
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
        let n1 = base.norm1();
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
        // past the 64 from which the factors are faer's blocked LU
        let n = 70;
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

    /// A block upper-triangular matrix of pseudo-random blocks of size `p`.
    fn upper(p: usize, seed: u64, scale: f64) -> UpperBlock {
        UpperBlock {
            a11: matrix(p, seed) * scale,
            a12: matrix(p, seed + 1) * scale,
            a22: matrix(p, seed + 2) * scale,
        }
    }

    #[test]
    fn the_block_upper_triangular_algebra_matches_the_dense_matrix() {
        // every degree and scaling, and blocks past the blocked-LU size
        for (p, target) in [
            (3, 0.005),
            (3, 0.1),
            (4, 0.5),
            (4, 1.5),
            (5, 4.0),
            (5, 30.0),
            (70, 3.0),
        ] {
            let a0 = upper(p, 21, 1.0);
            let a = a0.scaled(target / a0.norm1());
            assert_eq!(a.norm1(), a.dense().norm1());
            let es = [upper(p, 31, 1.0), upper(p, 41, 0.5)];
            let (r, ls) = expm_frechet_upper(&a, &es).unwrap();
            let dense: Vec<DMatrix<f64>> = es.iter().map(UpperBlock::dense).collect();
            let (rd, lds) = expm_frechet(&a.dense(), &dense).unwrap();
            assert!(
                (r.dense() - &rd).amax() <= 1e-13 * rd.amax(),
                "p {p} norm {target}"
            );
            assert!((expm_upper(&a).unwrap().dense() - &rd).amax() <= 1e-13 * rd.amax());
            for (l, ld) in ls.iter().zip(&lds) {
                let d = (l.dense() - ld).amax();
                assert!(d <= 1e-12 * ld.amax(), "p {p} norm {target}: {d}");
            }
        }
    }

    #[test]
    fn badly_shaped_blocks_are_errors() {
        let mut a = upper(3, 1, 1.0);
        a.a12 = DMatrix::zeros(3, 2);
        assert!(matches!(expm_upper(&a), Err(OdeError::NotSquare { .. })));
        let a = upper(3, 1, 1.0);
        assert!(matches!(
            expm_frechet_upper(&a, &[upper(2, 1, 1.0)]),
            Err(OdeError::DimensionMismatch { .. })
        ));
        let mut e = upper(3, 5, 1.0);
        e.a12[(0, 0)] = f64::INFINITY;
        assert!(matches!(
            expm_frechet_upper(&a, &[e]),
            Err(OdeError::NonFiniteInput { .. })
        ));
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
