//! The fixed-seed random Riccati test system shared by `tests/riccati.rs` and
//! `benches/riccati.rs` (one reference problem for tests and benches).

use nalgebra::DMatrix;

/// Numerical Recipes LCG mod 2^32 mapped to [-1, 1), filled row-major (A scaled by
/// 1/sqrt(n), then B), and `A - shift I`. In Python:
/// `s = (1664525*s + 1013904223) % 2**32; 2*s/2**32 - 1`.
pub fn lcg_system(n: usize, m: usize, seed: u64, shift: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut state = seed;
    let mut next = move || {
        state = (1_664_525 * state + 1_013_904_223) % (1 << 32);
        2.0 * state as f64 / 4_294_967_296.0 - 1.0
    };
    let scale = 1.0 / (n as f64).sqrt();
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = scale * next();
        }
    }
    let mut b = DMatrix::zeros(n, m);
    for i in 0..n {
        for j in 0..m {
            b[(i, j)] = next();
        }
    }
    (a - DMatrix::identity(n, n) * shift, b)
}
