//! Linearisation of a plant about an equilibrium, and the finite-difference check.

use nalgebra::DMatrix;

use super::Plant;

/// `x' ~ A dx + B du + E dtau` about an operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// State Jacobian.
    pub a: DMatrix<f64>,
    /// Control-input Jacobian.
    pub b: DMatrix<f64>,
    /// Generalised-force Jacobian, one column per DoF.
    pub e: DMatrix<f64>,
}

/// Central-difference linearisation of any plant about `(x_eq, u_eq)` (step `1e-6` scaled by
/// the magnitude of each coordinate). Used as a check of the analytic forms and as the fallback
/// away from the cart-pole's equilibria.
pub fn linearise_fd(plant: &Plant, x_eq: &[f64], u_eq: &[f64]) -> Linearisation {
    let n = plant.nx();
    let m = plant.nu();
    let nd = plant.dofs().len();
    let tau0 = vec![0.0; nd];
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, m);
    let mut e = DMatrix::zeros(n, nd);
    let step = |v: f64| 1e-6 * v.abs().max(1.0);
    let mut x = x_eq.to_vec();
    for j in 0..n {
        let h = step(x_eq[j]);
        x[j] = x_eq[j] + h;
        plant.rhs(&x, u_eq, &tau0, &mut fp);
        x[j] = x_eq[j] - h;
        plant.rhs(&x, u_eq, &tau0, &mut fm);
        x[j] = x_eq[j];
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut u = u_eq.to_vec();
    for j in 0..m {
        let h = step(u_eq[j]);
        u[j] = u_eq[j] + h;
        plant.rhs(x_eq, &u, &tau0, &mut fp);
        u[j] = u_eq[j] - h;
        plant.rhs(x_eq, &u, &tau0, &mut fm);
        u[j] = u_eq[j];
        for i in 0..n {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut tau = tau0.clone();
    for j in 0..nd {
        let h = 1e-6;
        tau[j] = h;
        plant.rhs(x_eq, u_eq, &tau, &mut fp);
        tau[j] = -h;
        plant.rhs(x_eq, u_eq, &tau, &mut fm);
        tau[j] = 0.0;
        for i in 0..n {
            e[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    Linearisation { a, b, e }
}
