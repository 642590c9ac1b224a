//! Real Schur form `M = U T U^T`: Householder reduction to Hessenberg form (nalgebra), then the
//! Francis double-shift QR iteration of LAPACK's `dlahqr` (Ahues-Tisseur deflation test,
//! exceptional shifts every 10 iterations without deflation, `dlanv2` standardisation of the
//! 2 x 2 blocks).
//!
//! nalgebra 0.34's own `Schur::try_new` is not used: it returns `None` (no convergence however
//! many sweeps it is allowed) on matrices with many equal eigenvalues such as `0.2 I + a
//! structured low-rank part`, which arise naturally in control (identical joints, chains of
//! integrators, closed loops of such plants); faer's real Schur is private.
//!
//! On success `T` is quasi-upper-triangular in the form the Bartels-Stewart kernels expect
//! (see `lyapunov::diagonal_blocks`): entries below the first subdiagonal are exactly zero, and
//! a subdiagonal entry is non-zero only inside a standardised 2 x 2 block (equal diagonal
//! entries, off-diagonal entries of opposite signs, i.e. a complex conjugate pair); no two
//! consecutive subdiagonal entries are non-zero. The iteration is capped at `30 max(n, 10)`
//! QR sweeps per deflated eigenvalue (LAPACK's limit); it returns an error beyond that or on a
//! non-finite input, and never panics.

use nalgebra::DMatrix;

/// The Francis iteration did not converge (or the input was not finite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SchurFailure {
    /// QR sweeps spent on the block that did not converge (0 for a non-finite input).
    pub iterations: usize,
}

/// Real Schur form `m = U T U^T` of a square, finite matrix: returns `(U, T)` with `U`
/// orthogonal and `T` quasi-upper-triangular with standardised 2 x 2 blocks.
pub(crate) fn real_schur(m: DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), SchurFailure> {
    let n = m.nrows();
    if m.ncols() != n || m.iter().any(|v| !v.is_finite()) {
        return Err(SchurFailure { iterations: 0 });
    }
    let (mut u, mut t) = if n > 2 {
        nalgebra::linalg::Hessenberg::new(m).unpack()
    } else {
        (DMatrix::identity(n, n), m)
    };
    for j in 0..n {
        for i in (j + 2)..n {
            t[(i, j)] = 0.0;
        }
    }
    francis_qr(&mut t, &mut u)?;
    if t.iter().chain(u.iter()).any(|v| !v.is_finite()) {
        return Err(SchurFailure { iterations: 0 });
    }
    Ok((u, t))
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 { a.abs() } else { -a.abs() }
}

/// Francis double-shift QR on the upper Hessenberg `h`, accumulating into `z` (LAPACK
/// `dlahqr` with `wantt = wantz = true`). On return `h` is in real Schur form.
fn francis_qr(h: &mut DMatrix<f64>, z: &mut DMatrix<f64>) -> Result<(), SchurFailure> {
    let n = h.nrows();
    if n == 0 {
        return Ok(());
    }
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    const KEXSH: usize = 10;
    let mut kdefl = 0usize;
    // `i` is the bottom row of the active block (inclusive), 0-based.
    let mut i_opt = Some(n - 1);
    while let Some(i) = i_opt {
        let mut l = 0usize;
        let mut converged = false;
        for _its in 0..=itmax {
            // Look for a single small subdiagonal entry.
            let mut k = i;
            while k > l {
                let hkk1 = h[(k, k - 1)].abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= l + 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k < i {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let ab = hkk1.max(h[(k - 1, k)].abs());
                    let ba = hkk1.min(h[(k - 1, k)].abs());
                    let dd = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
                    let aa = h[(k, k)].abs().max(dd);
                    let bb = h[(k, k)].abs().min(dd);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            kdefl += 1;

            // Shifts.
            let (mut h11, mut h12, mut h21, mut h22);
            if kdefl.is_multiple_of(2 * KEXSH) {
                let s = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
                h11 = 0.75 * s + h[(i, i)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl.is_multiple_of(KEXSH) {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                h11 = 0.75 * s + h[(l, l)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[(i - 1, i - 1)];
                h21 = h[(i, i - 1)];
                h12 = h[(i - 1, i)];
                h22 = h[(i, i)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                (rt1r, rt1i, rt2r, rt2i) = (0.0, 0.0, 0.0, 0.0);
            } else {
                h11 /= s;
                h21 /= s;
                h12 /= s;
                h22 /= s;
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    // Real shifts: use the one closer to h22 twice.
                    let (a, b) = (tr + rtdisc, tr - rtdisc);
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a * s
                    } else {
                        b * s
                    };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }

            // Look for two consecutive small subdiagonal entries.
            let mut m = i - 2;
            let mut v = [0.0f64; 3];
            loop {
                let mut h21s = h[(m + 1, m)];
                let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                h21s /= s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs()
                    * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }

            // Double-shift QR sweep.
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for (r, vr) in v.iter_mut().enumerate().take(nr) {
                        *vr = h[(k + r, k - 1)];
                    }
                }
                let t1 = householder(&mut v, nr);
                if k > m {
                    h[(k, k - 1)] = v[0];
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 2 <= i {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    for j in k..n {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)] + v3 * h[(k + 2, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                        h[(k + 2, j)] -= sum * t3;
                    }
                    for j in 0..=(k + 3).min(i) {
                        let sum = h[(j, k)] + v2 * h[(j, k + 1)] + v3 * h[(j, k + 2)];
                        h[(j, k)] -= sum * t1;
                        h[(j, k + 1)] -= sum * t2;
                        h[(j, k + 2)] -= sum * t3;
                    }
                    for j in 0..n {
                        let sum = z[(j, k)] + v2 * z[(j, k + 1)] + v3 * z[(j, k + 2)];
                        z[(j, k)] -= sum * t1;
                        z[(j, k + 1)] -= sum * t2;
                        z[(j, k + 2)] -= sum * t3;
                    }
                } else {
                    for j in k..n {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                    }
                    for j in 0..=i {
                        let sum = h[(j, k)] + v2 * h[(j, k + 1)];
                        h[(j, k)] -= sum * t1;
                        h[(j, k + 1)] -= sum * t2;
                    }
                    for j in 0..n {
                        let sum = z[(j, k)] + v2 * z[(j, k + 1)];
                        z[(j, k)] -= sum * t1;
                        z[(j, k + 1)] -= sum * t2;
                    }
                }
            }
        }
        if !converged {
            return Err(SchurFailure { iterations: itmax });
        }
        if l + 1 == i {
            // 2 x 2 block: standardise and apply the rotation to the rest of H and to Z.
            let (cs, sn) = standardise_2x2(h, i - 1);
            for j in (i + 1)..n {
                let (x, y) = (h[(i - 1, j)], h[(i, j)]);
                h[(i - 1, j)] = cs * x + sn * y;
                h[(i, j)] = cs * y - sn * x;
            }
            for j in 0..(i - 1) {
                let (x, y) = (h[(j, i - 1)], h[(j, i)]);
                h[(j, i - 1)] = cs * x + sn * y;
                h[(j, i)] = cs * y - sn * x;
            }
            for j in 0..n {
                let (x, y) = (z[(j, i - 1)], z[(j, i)]);
                z[(j, i - 1)] = cs * x + sn * y;
                z[(j, i)] = cs * y - sn * x;
            }
        }
        kdefl = 0;
        i_opt = l.checked_sub(1);
    }
    Ok(())
}

/// LAPACK `dlarfg` on `v[..nr]`: on return `v[0] = beta`, `v[1..nr]` the reflector tail
/// (implicit leading 1); returns `tau` of `I - tau w w^T`.
fn householder(v: &mut [f64; 3], nr: usize) -> f64 {
    let alpha = v[0];
    let xnorm = v[1..nr].iter().map(|x| x * x).sum::<f64>().sqrt();
    if xnorm == 0.0 {
        return 0.0;
    }
    let beta = -sign(alpha.hypot(xnorm), alpha);
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for x in v[1..nr].iter_mut() {
        *x *= scale;
    }
    v[0] = beta;
    tau
}

/// LAPACK `dlanv2` on the block `h[s..s+2, s..s+2]`: overwrites it with its standardised
/// Schur form and returns the rotation `(cs, sn)` with
/// `[a b; c d] = [cs -sn; sn cs] [aa bb; cc dd] [cs sn; -sn cs]`.
fn standardise_2x2(h: &mut DMatrix<f64>, s: usize) -> (f64, f64) {
    let (mut a, mut b, mut c, mut d) = (h[(s, s)], h[(s, s + 1)], h[(s + 1, s)], h[(s + 1, s + 1)]);
    let eps = f64::EPSILON;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && sign(1.0, b) != sign(1.0, c) {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * sign(1.0, b) * sign(1.0, c);
        let scale = p.abs().max(bcmax);
        let mut z = p / scale * p + bcmax / scale * bcmis;
        if z >= 4.0 * eps {
            // Real eigenvalues.
            z = p + sign(scale.sqrt() * z.sqrt(), p);
            a = d + z;
            d -= bcmax / z * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: equalise the diagonal.
            let sigma = b + c;
            let tau = sigma.hypot(temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * sign(1.0, sigma);
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if sign(1.0, b) == sign(1.0, c) {
                        // Real eigenvalues: reduce to upper triangular.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = sign(sab * sac, c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    h[(s, s)] = a;
    h[(s, s + 1)] = b;
    h[(s + 1, s)] = c;
    h[(s + 1, s + 1)] = d;
    (cs, sn)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 mapped to [-1, 1): fixed seeds, no dependency on `rand`'s API.
    fn random_matrix(n: usize, seed: u64) -> DMatrix<f64> {
        let mut state = seed;
        DMatrix::from_fn(n, n, |_, _| {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            2.0 * (z >> 11) as f64 / (1u64 << 53) as f64 - 1.0
        })
    }

    /// A fixed orthogonal matrix (product of two Householder reflections).
    fn orthogonal(n: usize) -> DMatrix<f64> {
        let reflector = |f: fn(f64) -> f64| {
            let v = nalgebra::DVector::from_fn(n, |i, _| f(i as f64 * 0.7) + 0.3);
            let v = &v / v.norm();
            DMatrix::identity(n, n) - 2.0 * &v * v.transpose()
        };
        reflector(f64::sin) * reflector(f64::cos)
    }

    /// Decomposes `m` and checks `||U T U^T - M|| / ||M|| <= 1e-13`, `||U^T U - I|| <= 1e-13`
    /// and the structure of `T`; returns `T`.
    fn check(m: &DMatrix<f64>, label: &str) -> DMatrix<f64> {
        let n = m.nrows();
        let (u, t) = real_schur(m.clone()).unwrap_or_else(|e| panic!("{label}: {e:?}"));
        let scale = m.norm().max(f64::MIN_POSITIVE);
        let rec = (&u * &t * u.transpose() - m).norm() / scale;
        assert!(rec <= 1e-13, "{label}: reconstruction {rec:e}");
        let orth = (u.transpose() * &u - DMatrix::identity(n, n)).norm();
        assert!(orth <= 1e-13, "{label}: orthogonality {orth:e}");
        for j in 0..n {
            for i in (j + 2)..n {
                assert_eq!(t[(i, j)], 0.0, "{label}: T({i}, {j}) below the subdiagonal");
            }
        }
        for k in 0..n.saturating_sub(1) {
            if t[(k + 1, k)] != 0.0 {
                assert!(
                    k + 2 >= n || t[(k + 2, k + 1)] == 0.0,
                    "{label}: consecutive subdiagonal entries at {k}"
                );
                assert_eq!(t[(k, k)], t[(k + 1, k + 1)], "{label}: block at {k}");
                assert!(
                    t[(k, k + 1)] * t[(k + 1, k)] < 0.0,
                    "{label}: block at {k} has real eigenvalues"
                );
            }
        }
        t
    }

    /// Sorted real parts of the diagonal of `T` (exact for real spectra).
    fn sorted_diagonal(t: &DMatrix<f64>) -> Vec<f64> {
        let mut d: Vec<f64> = t.diagonal().iter().copied().collect();
        d.sort_by(f64::total_cmp);
        d
    }

    #[test]
    fn random_matrices_of_sizes_1_to_50() {
        for n in 1..=50 {
            for seed in [1u64, 2, 3] {
                let m = random_matrix(n, 1000 * seed + n as u64);
                check(&m, &format!("random n = {n}, seed {seed}"));
            }
        }
    }

    #[test]
    fn small_special_cases() {
        check(&DMatrix::zeros(0, 0), "empty");
        check(&DMatrix::from_element(1, 1, -3.0), "scalar");
        // A 2 x 2 rotation-like block gets standardised; a real 2 x 2 gets triangularised.
        let t = check(
            &DMatrix::from_row_slice(2, 2, &[1.0, 2.0, -3.0, 4.0]),
            "2x2 complex",
        );
        assert!(t[(1, 0)] != 0.0);
        let t = check(
            &DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]),
            "2x2 real",
        );
        assert_eq!(t[(1, 0)], 0.0);
        check(&DMatrix::zeros(5, 5), "zero");
        check(&DMatrix::identity(7, 7), "identity");
        // A cyclic permutation: eigenvalues on the unit circle, a classic stagnation case for
        // the unshifted iteration, handled by the exceptional shifts.
        check(
            &DMatrix::from_fn(9, 9, |i, j| if (i + 1) % 9 == j { 1.0 } else { 0.0 }),
            "permutation",
        );
    }

    #[test]
    fn non_finite_input_is_an_error() {
        let mut m = random_matrix(4, 7);
        m[(2, 1)] = f64::NAN;
        assert!(real_schur(m).is_err());
        assert!(real_schur(DMatrix::zeros(2, 3)).is_err());
    }

    #[test]
    fn repeated_eigenvalues() {
        // 0.2 I + a structured low-rank part (the matrix on which nalgebra 0.34's
        // `Schur::try_new` returns None for n >= 40), and the same shifted by -I.
        for n in [2usize, 3, 30, 40, 61, 100] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                let v = ((i * 29 + j * 11) % 19) as f64 / 19.0 - 0.5;
                0.9 * v / (n as f64).sqrt() + if i == j { 0.2 } else { 0.0 }
            });
            check(&m, &format!("structured n = {n}"));
            check(
                &(&m - DMatrix::identity(n, n)),
                &format!("structured - I, n = {n}"),
            );
        }
        // A diagonal matrix with each eigenvalue repeated, hidden by an orthogonal similarity.
        let n = 24;
        let q = orthogonal(n);
        let d = DMatrix::from_fn(
            n,
            n,
            |i, j| {
                if i == j { [-1.0, 0.5, 2.0][i % 3] } else { 0.0 }
            },
        );
        let t = check(&(&q * &d * q.transpose()), "repeated diagonal");
        let want = sorted_diagonal(&d);
        for (g, w) in sorted_diagonal(&t).iter().zip(&want) {
            assert!((g - w).abs() <= 1e-12, "eigenvalue {g} vs {w}");
        }
        // The same complex pair (rotation block) repeated, hidden likewise.
        let mut r = DMatrix::zeros(n, n);
        for k in (0..n).step_by(2) {
            r[(k, k)] = -0.5;
            r[(k + 1, k + 1)] = -0.5;
            r[(k, k + 1)] = 2.0;
            r[(k + 1, k)] = -2.0;
        }
        let t = check(&(&q * &r * q.transpose()), "repeated complex pair");
        for k in 0..n {
            assert!(
                (t[(k, k)] + 0.5).abs() <= 1e-12,
                "T({k}, {k}) = {}",
                t[(k, k)]
            );
        }
    }

    #[test]
    fn jordan_like_blocks() {
        // A single 12 x 12 Jordan block at 0.3 (the nilpotent chain of integrators, shifted),
        // as given and hidden by an orthogonal similarity; and two Jordan blocks at -1.
        let n = 12;
        let j = DMatrix::from_fn(n, n, |r, c| {
            if r == c {
                0.3
            } else if c == r + 1 {
                1.0
            } else {
                0.0
            }
        });
        check(&j, "Jordan");
        let q = orthogonal(n);
        let t = check(&(&q * &j * q.transpose()), "hidden Jordan");
        // A defective eigenvalue of multiplicity 12 is perturbed by about eps^(1/12) ~ 0.05;
        // the diagonal of T holds the eigenvalues' real parts.
        for k in 0..n {
            assert!(
                (t[(k, k)] - 0.3).abs() <= 0.2,
                "T({k}, {k}) = {}",
                t[(k, k)]
            );
        }
        let two = DMatrix::from_fn(10, 10, |r, c| {
            if r == c {
                -1.0
            } else if c == r + 1 && r != 4 {
                1.0
            } else {
                0.0
            }
        });
        check(&two, "two Jordan blocks");
        check(&(two.transpose()), "lower Jordan blocks");
    }
}
