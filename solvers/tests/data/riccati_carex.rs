//! The CAREX examples (Benner, Laub, Mehrmann, "A collection of benchmark examples for the
//! numerical solution of algebraic Riccati equations I: continuous-time case", SPC 95_22,
//! TU Chemnitz-Zwickau, 1995), rebuilt from their definitions with the numbering of the
//! collection's `carex.m` (1-20). Included by `tests/riccati.rs`; not a test target itself.

use nalgebra::{DMatrix, dmatrix};

/// A CAREX example in factored form: `(A, B, Q, R)` and the exact `X` where known.
pub struct Carex {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub x: Option<DMatrix<f64>>,
}

/// Example `index` with parameter `d` (ignored by the fixed examples 1-5; the size `n` or
/// `l` for the scalable ones 15-19).
pub fn carex(index: usize, d: f64) -> Carex {
    let (a, b, q, r, x) = match index {
        1 => (
            dmatrix![0.0, 1.0; 0.0, 0.0],
            dmatrix![0.0; 1.0],
            dmatrix![1.0, 0.0; 0.0, 2.0],
            dmatrix![1.0],
            Some(dmatrix![2.0, 1.0; 1.0, 2.0]),
        ),
        2 => (
            dmatrix![4.0, 3.0; -4.5, -3.5],
            dmatrix![1.0; -1.0],
            dmatrix![9.0, 6.0; 6.0, 4.0],
            dmatrix![1.0],
            Some(dmatrix![9.0, 6.0; 6.0, 4.0] * (1.0 + 2f64.sqrt())),
        ),
        3 => (
            dmatrix![
                0.0, 1.0, 0.0, 0.0;
                0.0, -1.89, 0.39, -5.53;
                0.0, -0.034, -2.98, 2.43;
                0.034, -0.0011, -0.99, -0.21
            ],
            dmatrix![0.0, 0.0; 0.36, -1.6; -0.95, -0.032; 0.03, 0.0],
            dmatrix![
                2.313, 2.727, 0.688, 0.023;
                2.727, 4.271, 1.148, 0.323;
                0.688, 1.148, 0.313, 0.102;
                0.023, 0.323, 0.102, 0.083
            ],
            DMatrix::identity(2, 2),
            None,
        ),
        4 => {
            let a = DMatrix::from_row_slice(
                8,
                8,
                &[
                    -0.991, 0.529, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.522, -1.051, 0.596, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 0.522, -1.118, 0.596, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.522,
                    -1.548, 0.718, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.640, 0.799, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 0.922, -1.721, 0.901, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922,
                    -1.823, 1.021, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.943,
                ],
            );
            let b = DMatrix::from_row_slice(
                2,
                8,
                &[
                    3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00, -2.88, -3.04, -2.80, -2.32,
                    -3.32, -3.82, -4.12, -3.96,
                ],
            )
            .transpose()
                * 0.001;
            let q4 = dmatrix![0.5, 0.0, 0.0, 0.1; 0.1, 0.0, 0.0, 0.0; 0.0, 0.5, 0.0, 0.0; 0.0, 0.0, 0.0, 0.0];
            let mut q = DMatrix::zeros(8, 8);
            q.view_mut((0, 0), (4, 4)).fill_with_identity();
            q.view_mut((0, 4), (4, 4)).copy_from(&q4);
            q.view_mut((4, 0), (4, 4)).copy_from(&q4.transpose());
            q.view_mut((4, 4), (4, 4))
                .copy_from(&(DMatrix::identity(4, 4) * 0.1));
            (a, b, q, DMatrix::identity(2, 2), None)
        }
        5 => {
            let a = DMatrix::from_row_slice(
                9,
                9,
                &[
                    -4.019, 5.12, 0.0, 0.0, -2.082, 0.0, 0.0, 0.0, 0.87, -0.346, 0.986, 0.0, 0.0,
                    -2.34, 0.0, 0.0, 0.0, 0.97, -7.909, 15.407, -4.069, 0.0, -6.45, 0.0, 0.0, 0.0,
                    2.68, -21.816, 35.606, -0.339, -3.87, -17.8, 0.0, 0.0, 0.0, 7.39, -60.196,
                    98.188, -7.907, 0.34, -53.008, 0.0, 0.0, 0.0, 20.4, 0.0, 0.0, 0.0, 0.0, 94.0,
                    -147.2, 0.0, 53.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 94.0, -147.2, 0.0, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 12.8, 0.0, -31.6, 0.0, 0.0, 0.0, 0.0, 0.0, 12.8, 0.0, 0.0,
                    18.8, -31.6,
                ],
            );
            let b = DMatrix::from_row_slice(
                3,
                9,
                &[
                    0.010, 0.003, 0.009, 0.024, 0.068, 0.0, 0.0, 0.0, 0.0, -0.011, -0.021, -0.059,
                    -0.162, -0.445, 0.0, 0.0, 0.0, 0.0, -0.151, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                    0.0,
                ],
            )
            .transpose();
            (a, b, DMatrix::identity(9, 9), DMatrix::identity(3, 3), None)
        }
        7 => {
            // Ill-conditioned as d -> 0.
            let dd = d * d;
            let s = (1.0 + dd).sqrt();
            let s2 = 2.0 + s;
            (
                dmatrix![1.0, 0.0; 0.0, -2.0],
                dmatrix![d; 0.0],
                DMatrix::from_element(2, 2, 1.0),
                dmatrix![1.0],
                Some(dmatrix![(1.0 + s) / dd, 1.0 / s2; 1.0 / s2, (1.0 - dd / (s2 * s2)) / 4.0]),
            )
        }
        8 => (
            // R nearly singular as d -> 0.
            dmatrix![-0.1, 0.0; 0.0, -0.02],
            dmatrix![0.1, 0.0; 0.001, 0.01],
            dmatrix![100.0, 1000.0; 1000.0, 10000.0],
            dmatrix![1.0 + d, 1.0; 1.0, 1.0],
            None,
        ),
        9 => {
            let s = (1.0 + 2.0 * d).sqrt();
            (
                dmatrix![0.0, d; 0.0, 0.0],
                dmatrix![0.0; 1.0],
                DMatrix::identity(2, 2),
                dmatrix![1.0],
                Some(dmatrix![s / d, 1.0; 1.0, s]),
            )
        }
        10 => {
            let d1 = d + 1.0;
            let x1 = (2.0 * d1 + (2.0 * d1 * d1 + 2.0).sqrt() + 2f64.sqrt() * d) / 2.0;
            let x2 = x1 / (x1 - d1);
            (
                dmatrix![d1, 1.0; 1.0, d1],
                DMatrix::identity(2, 2),
                DMatrix::identity(2, 2) * (d * d),
                DMatrix::identity(2, 2),
                Some(dmatrix![x1, x2; x2, x1]),
            )
        }
        11 => (
            dmatrix![3.0 - d, 1.0; 4.0, 2.0 - d],
            dmatrix![1.0; 1.0],
            dmatrix![4.0 * d - 11.0, 2.0 * d - 5.0; 2.0 * d - 5.0, 2.0 * d - 2.0],
            dmatrix![1.0],
            Some(dmatrix![2.0, 1.0; 1.0, 1.0]),
        ),
        12 => {
            // Badly scaled: ill-conditioned as d grows.
            let c = DMatrix::identity(3, 3) - DMatrix::from_element(3, 3, 2.0 / 3.0);
            let a = (&c * DMatrix::from_diagonal(&nalgebra::dvector![1.0, 2.0, 3.0]) * &c) * d;
            let q = &c * DMatrix::from_diagonal(&nalgebra::dvector![1.0 / d, 1.0, d]) * &c;
            let q = (&q + q.transpose()) * 0.5;
            let dd = d * d;
            let xd = nalgebra::dvector![
                dd + (1.0 + dd * dd).sqrt(),
                2.0 * dd + (d + 4.0 * dd * dd).sqrt(),
                3.0 * dd + d * (1.0 + 9.0 * dd).sqrt()
            ];
            let x = &c * DMatrix::from_diagonal(&xd) * &c;
            (
                a,
                DMatrix::identity(3, 3),
                q,
                DMatrix::identity(3, 3) * d,
                Some(x),
            )
        }
        13 => (
            dmatrix![
                0.0, 0.4, 0.0, 0.0;
                0.0, 0.0, 0.345, 0.0;
                0.0, -0.524 / d, -0.465 / d, 0.262 / d;
                0.0, 0.0, 0.0, -1.0 / d
            ],
            dmatrix![0.0; 0.0; 0.0; 1.0 / d],
            DMatrix::from_diagonal(&nalgebra::dvector![1.0, 0.0, 1.0, 0.0]),
            dmatrix![1.0],
            None,
        ),
        14 => (
            // Hamiltonian eigenvalues approach the imaginary axis as d -> 0.
            dmatrix![-d, 1.0, 0.0, 0.0; -1.0, -d, 0.0, 0.0; 0.0, 0.0, d, 1.0; 0.0, 0.0, -1.0, d],
            DMatrix::from_element(4, 1, 1.0),
            DMatrix::from_element(4, 4, 1.0),
            dmatrix![1.0],
            None,
        ),
        15 => {
            let l = d as usize;
            let n = 2 * l - 1;
            let mut a = DMatrix::zeros(n, n);
            let mut b = DMatrix::zeros(n, l);
            let mut c = DMatrix::zeros(l - 1, n);
            for i in 1..l {
                let (j, k) = (2 * i - 1, 2 * i - 2); // 0-based j = 2i, k = j - 1
                a[(k, k)] = -1.0;
                a[(j, k)] = 1.0;
                a[(j, j + 1)] = -1.0;
                b[(k, i - 1)] = 1.0;
                c[(i - 1, j)] = 1.0;
            }
            a[(n - 1, n - 1)] = -1.0;
            b[(n - 1, l - 1)] = 1.0;
            (
                a,
                b,
                c.transpose() * c * 10.0,
                DMatrix::identity(l, l),
                None,
            )
        }
        16 => {
            let n = d as usize;
            let mut a = DMatrix::zeros(n, n);
            for i in 0..n {
                a[(i, i)] = -2.0;
                a[(i, (i + 1) % n)] = 1.0;
                a[((i + 1) % n, i)] = 1.0;
            }
            // Circulant: X = F^* diag(lambda + sqrt(lambda^2 + 1)) F with lambda_k the
            // eigenvalues -2 + 2 cos(2 pi k / n); its first column is the inverse DFT.
            let tau = 2.0 * std::f64::consts::PI / n as f64;
            let su: Vec<f64> = (0..n)
                .map(|k| {
                    let c = (tau * k as f64).cos();
                    -2.0 + 2.0 * c + (5.0 - 8.0 * c + 4.0 * c * c).sqrt()
                })
                .collect();
            let col: Vec<f64> = (0..n)
                .map(|j| {
                    su.iter()
                        .enumerate()
                        .map(|(k, s)| s * (tau * (j * k) as f64).cos())
                        .sum::<f64>()
                        / n as f64
                })
                .collect();
            let x = DMatrix::from_fn(n, n, |i, j| col[i.abs_diff(j)]);
            (
                a,
                DMatrix::identity(n, n),
                DMatrix::identity(n, n),
                DMatrix::identity(n, n),
                Some(x),
            )
        }
        17 => {
            let n = d as usize;
            let a = DMatrix::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
            let mut b = DMatrix::zeros(n, 1);
            b[(n - 1, 0)] = 1.0;
            let mut q = DMatrix::zeros(n, n);
            q[(0, 0)] = 1.0;
            (a, b, q, dmatrix![1.0], None)
        }
        18 => {
            let n = d as usize;
            let (alpha, beta, gamma) = (0.01, 1.0, 1.0);
            let (b_int, c_int) = ([0.2, 0.3], [0.2, 0.3]);
            let np1 = (n + 1) as f64;
            let tri = |diag: f64, off: f64| {
                DMatrix::from_fn(n, n, |i, j| {
                    if i == j {
                        diag
                    } else if i.abs_diff(j) == 1 {
                        off
                    } else {
                        0.0
                    }
                })
            };
            let gram = tri(4.0, 1.0) / (6.0 * np1);
            let lu = gram.clone().lu();
            let a = lu.solve(&(tri(-2.0, 1.0) * (alpha * np1))).unwrap();
            // Integrals of the hat functions over the control / observation intervals.
            let hat = |i: usize, int: [f64; 2], scale: f64| {
                let i_f = i as f64;
                let lo = ((i_f - 1.0) / np1).max(int[0]);
                let hi = ((i_f + 1.0) / np1).min(int[1]);
                if lo >= hi {
                    return 0.0;
                }
                let mut v = hi - lo;
                let t = hi.min(i_f / np1);
                if lo < t {
                    v += np1 * (t * t - lo * lo) / 2.0 + i_f * (lo - t);
                }
                let t = lo.max(i_f / np1);
                if t < hi {
                    v -= np1 * (hi * hi - t * t) / 2.0 + i_f * (t - hi);
                }
                scale * v
            };
            let bvec = DMatrix::from_fn(n, 1, |i, _| hat(i + 1, b_int, beta));
            let c = DMatrix::from_fn(1, n, |_, i| hat(i + 1, c_int, gamma));
            let b = lu.solve(&bvec).unwrap();
            (a, b, c.transpose() * c, dmatrix![1.0], None)
        }
        19 => {
            let l = d as usize;
            let (mu, kappa, delta) = (4.0, 1.0, 4.0);
            let n = 2 * l;
            let mut a = DMatrix::zeros(n, n);
            for i in 0..l {
                a[(i, l + i)] = 1.0;
                let diag = if i == 0 || i == l - 1 { 1.0 } else { 2.0 };
                a[(l + i, i)] = -kappa * diag / mu;
                if i + 1 < l {
                    a[(l + i, i + 1)] = kappa / mu;
                    a[(l + i + 1, i)] = kappa / mu;
                }
                a[(l + i, l + i)] = -delta / mu;
            }
            let mut b = DMatrix::zeros(n, 2);
            b[(l, 0)] = 1.0 / mu;
            b[(n - 1, 1)] = -1.0 / mu;
            (a, b, DMatrix::identity(n, n), DMatrix::identity(2, 2), None)
        }
        _ => unreachable!("example {index} is not rebuilt here"),
    };
    Carex { a, b, q, r, x }
}
