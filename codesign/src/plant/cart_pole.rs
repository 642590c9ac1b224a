//! The nonlinear cart-pole of the paper's eqs (7)-(8).
//!
//! State `x = (x, xd, theta, thetad)`, `theta` measured from upright. Sign convention (the one
//! the paper's printed `A` and `B` imply, see DESIGN.md): the pole's centre of mass sits at
//! `(x - l sin theta, l cos theta)`, so a positive cart force tips the pole towards positive
//! `theta` (`B_4 > 0`). From the Lagrangian:
//!
//! ```text
//! (M + m) xdd - m l cos(th) thdd + m l sin(th) thd^2 = f - B_x xd - F_c sgn(xd) + tau_x
//! -m l cos(th) xdd + (I + m l^2) thdd - m g l sin(th) = -B_th thd - T_c sgn(thd) + tau_th
//! ```
//!
//! with `I` the pole's inertia about its centre of mass. Coulomb friction uses a smooth sign
//! `v / (|v| + v_eps)` so the right-hand side stays Lipschitz for the integrator; the
//! linearisation leaves Coulomb friction out (its slope at rest is not defined).
//! With `M + m = 2.1`, `m = 0.5`, `l = 0.42`, `I = 0.0294`, `B_x = 0.3`, `g = 9.81` the
//! linearisation reproduces the paper's `A` and `B` except the `-0.5 thetad` cart-row force the
//! printed matrix carries (DESIGN.md).

use nalgebra::DMatrix;

use super::{Dof, Linearisation, PlantError};

/// Physical parameters of the cart-pole (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CartPoleParams {
    /// Cart mass `M` (kg).
    pub cart_mass: f64,
    /// Pole mass `m` (kg).
    pub pole_mass: f64,
    /// Pivot to the pole's centre of mass `l` (m).
    pub length: f64,
    /// Pole inertia about its centre of mass `I` (kg m^2).
    pub inertia: f64,
    /// Viscous cart friction `B_x` (N s/m).
    pub cart_friction: f64,
    /// Viscous pivot friction `B_theta` (N m s/rad).
    pub pivot_friction: f64,
    /// Coulomb cart friction force `F_c` (N).
    pub cart_coulomb: f64,
    /// Coulomb pivot friction torque `T_c` (N m).
    pub pivot_coulomb: f64,
    /// Gravity `g` (m/s^2).
    pub gravity: f64,
    /// Velocity scale of the smooth Coulomb sign (m/s or rad/s).
    pub coulomb_smoothing: f64,
    /// Cart force per unit of control input (N per unit; e.g. a motor's force constant in N/A
    /// when the controller outputs current). Default 1: the input is the force.
    pub force_per_input: f64,
}

impl Default for CartPoleParams {
    /// The parameters the paper's printed `A`, `B` imply (DESIGN.md): `M = 1.6`, `m = 0.5`,
    /// `l = 0.42`, `I = 0.0294`, `B_x = 0.3`, no pivot friction, `g = 9.81`.
    fn default() -> Self {
        CartPoleParams {
            cart_mass: 1.6,
            pole_mass: 0.5,
            length: 0.42,
            inertia: 0.0294,
            cart_friction: 0.3,
            pivot_friction: 0.0,
            cart_coulomb: 0.0,
            pivot_coulomb: 0.0,
            gravity: 9.81,
            coulomb_smoothing: 1e-3,
            force_per_input: 1.0,
        }
    }
}

/// The nonlinear cart-pole plant.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CartPole {
    /// Parameters.
    pub params: CartPoleParams,
    /// State names `x, x_dot, theta, theta_dot`.
    pub states: Vec<String>,
    /// DoFs `cart` and `pendulum`.
    pub dofs: Vec<Dof>,
}

impl CartPole {
    /// Builds the plant, checking the parameters are physical.
    pub fn new(params: CartPoleParams) -> Result<Self, PlantError> {
        let p = params;
        let checks: [(&str, f64, bool); 11] = [
            (
                "plant.force_per_input",
                p.force_per_input,
                p.force_per_input != 0.0,
            ),
            ("plant.cart_mass", p.cart_mass, p.cart_mass > 0.0),
            ("plant.pole_mass", p.pole_mass, p.pole_mass > 0.0),
            ("plant.length", p.length, p.length > 0.0),
            ("plant.inertia", p.inertia, p.inertia >= 0.0),
            (
                "plant.cart_friction",
                p.cart_friction,
                p.cart_friction >= 0.0,
            ),
            (
                "plant.pivot_friction",
                p.pivot_friction,
                p.pivot_friction >= 0.0,
            ),
            ("plant.cart_coulomb", p.cart_coulomb, p.cart_coulomb >= 0.0),
            (
                "plant.pivot_coulomb",
                p.pivot_coulomb,
                p.pivot_coulomb >= 0.0,
            ),
            ("plant.gravity", p.gravity, p.gravity >= 0.0),
            (
                "plant.coulomb_smoothing",
                p.coulomb_smoothing,
                p.coulomb_smoothing > 0.0,
            ),
        ];
        for (what, v, ok) in checks {
            if !v.is_finite() {
                return Err(PlantError::NonFinite { what: what.into() });
            }
            if !ok {
                return Err(PlantError::Parameter {
                    what: what.into(),
                    message: format!(
                        "{v} is out of range (masses and lengths > 0, frictions >= 0)"
                    ),
                });
            }
        }
        let states = ["x", "x_dot", "theta", "theta_dot"]
            .map(String::from)
            .to_vec();
        let dofs = vec![
            Dof {
                name: "cart".into(),
                position: 0,
                velocity: 1,
                accepts_force: true,
                angular: false,
            },
            Dof {
                name: "pendulum".into(),
                position: 2,
                velocity: 3,
                accepts_force: true,
                angular: true,
            },
        ];
        Ok(CartPole {
            params,
            states,
            dofs,
        })
    }

    /// `dx = f(x, u, tau)` with `u = (cart force)`, `tau = (force on cart, torque at pivot)`.
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], tau: &[f64], dx: &mut [f64]) {
        let p = &self.params;
        let (xd, th, thd) = (x[1], x[2], x[3]);
        let (s, c) = th.sin_cos();
        let mt = p.cart_mass + p.pole_mass;
        let ml = p.pole_mass * p.length;
        let j = p.inertia + p.pole_mass * p.length * p.length;
        let (tx, tth) = match tau.len() {
            0 => (0.0, 0.0),
            1 => (tau[0], 0.0),
            _ => (tau[0], tau[1]),
        };
        let sgn = |v: f64| v / (v.abs() + p.coulomb_smoothing);
        let mut r1 = p.force_per_input * u[0] + tx - p.cart_friction * xd - ml * s * thd * thd;
        if p.cart_coulomb > 0.0 {
            r1 -= p.cart_coulomb * sgn(xd);
        }
        let mut r2 = tth - p.pivot_friction * thd + ml * p.gravity * s;
        if p.pivot_coulomb > 0.0 {
            r2 -= p.pivot_coulomb * sgn(thd);
        }
        let det = mt * j - ml * ml * c * c;
        dx[0] = xd;
        dx[1] = (j * r1 + ml * c * r2) / det;
        dx[2] = thd;
        dx[3] = (ml * c * r1 + mt * r2) / det;
    }

    /// Analytic linearisation at an equilibrium (`xd = thd = 0`, `sin theta = 0`, `u = 0`):
    /// `None` elsewhere (the caller falls back to finite differences).
    pub fn linearise_analytic(&self, x_eq: &[f64], u_eq: &[f64]) -> Option<Linearisation> {
        let th = x_eq[2];
        let at_rest = x_eq[1] == 0.0 && x_eq[3] == 0.0;
        if !at_rest || th.sin().abs() > 1e-12 || u_eq.iter().any(|&u| u != 0.0) {
            return None;
        }
        let p = &self.params;
        let c = th.cos();
        let mt = p.cart_mass + p.pole_mass;
        let ml = p.pole_mass * p.length;
        let j = p.inertia + p.pole_mass * p.length * p.length;
        let det = mt * j - ml * ml * c * c;
        // M^-1 = [[j, ml c], [ml c, mt]] / det
        let mi = [[j / det, ml * c / det], [ml * c / det, mt / det]];
        // d r / d (x, xd, th, thd): r1 = f - Bx xd ; r2 = -Bth thd + ml g sin(th)
        let dr = [
            [0.0, -p.cart_friction, 0.0, 0.0],
            [0.0, 0.0, ml * p.gravity * c, -p.pivot_friction],
        ];
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(2, 3)] = 1.0;
        for (row, acc) in [(1usize, 0usize), (3, 1)] {
            for col in 0..4 {
                a[(row, col)] = mi[acc][0] * dr[0][col] + mi[acc][1] * dr[1][col];
            }
        }
        let g = p.force_per_input;
        let b = DMatrix::from_column_slice(4, 1, &[0.0, g * mi[0][0], 0.0, g * mi[1][0]]);
        let e = DMatrix::from_row_slice(
            4,
            2,
            &[0.0, 0.0, mi[0][0], mi[0][1], 0.0, 0.0, mi[1][0], mi[1][1]],
        );
        Some(Linearisation { a, b, e })
    }

    /// Total mechanical energy (kinetic + potential, zero potential at the pivot height).
    pub fn energy(&self, x: &[f64]) -> f64 {
        let p = &self.params;
        let (xd, th, thd) = (x[1], x[2], x[3]);
        let mt = p.cart_mass + p.pole_mass;
        let ml = p.pole_mass * p.length;
        let j = p.inertia + p.pole_mass * p.length * p.length;
        0.5 * mt * xd * xd - ml * th.cos() * xd * thd
            + 0.5 * j * thd * thd
            + ml * p.gravity * th.cos()
    }
}
