//! Linear second-order mechanical plant `M qdd + D qd + K q = B_u u + tau`.

use nalgebra::DMatrix;

use super::state_space::{gemv_acc, row_major};
use super::{Dof, Linearisation, PlantError, check_finite, check_shape};

/// A linear mechanical system with `n` DoFs; the state is `x = (q_1..q_n, qd_1..qd_n)`.
///
/// A force or torque at DoF `i` (a component, a disturbance pulse) enters as `tau_i` on the
/// right-hand side, hence through `M^-1` into every acceleration it couples to.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Mechanical {
    /// Mass (inertia) matrix, symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// Damping matrix.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix.
    pub stiffness: DMatrix<f64>,
    /// Input matrix `B_u` (`n x m`).
    pub input: DMatrix<f64>,
    /// State names: the DoF names, then `<name>_dot`.
    pub states: Vec<String>,
    /// Degrees of freedom.
    pub dofs: Vec<Dof>,
    #[serde(skip)]
    minv_k: Vec<f64>,
    #[serde(skip)]
    minv_d: Vec<f64>,
    #[serde(skip)]
    minv_b: Vec<f64>,
    #[serde(skip)]
    minv: Vec<f64>,
}

pub(crate) fn check_unique(what: &str, names: &[String]) -> Result<(), PlantError> {
    for (i, a) in names.iter().enumerate() {
        if a.is_empty() {
            return Err(PlantError::Name {
                what: what.into(),
                message: "empty name".into(),
            });
        }
        if names[..i].contains(a) {
            return Err(PlantError::Name {
                what: what.into(),
                message: format!("duplicate name {a:?}"),
            });
        }
    }
    Ok(())
}

impl Mechanical {
    /// Builds the plant. `names` are the DoF names (default `q1..qn`); `angular` marks which
    /// DoFs are angles.
    pub fn new(
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        input: DMatrix<f64>,
        names: Option<Vec<String>>,
        angular: Vec<bool>,
    ) -> Result<Self, PlantError> {
        let n = mass.nrows();
        if n == 0 {
            return Err(PlantError::Shape {
                what: "plant.mass".into(),
                expected: "a non-empty square matrix".into(),
                got: "an empty matrix".into(),
            });
        }
        check_shape("plant.mass", &mass, n, n)?;
        check_shape("plant.damping", &damping, n, n)?;
        check_shape("plant.stiffness", &stiffness, n, n)?;
        if input.nrows() != n || input.ncols() == 0 {
            return Err(PlantError::Shape {
                what: "plant.input".into(),
                expected: format!("{n} rows (one per DoF) and at least one column"),
                got: format!("{}x{}", input.nrows(), input.ncols()),
            });
        }
        for (w, m) in [
            ("plant.mass", &mass),
            ("plant.damping", &damping),
            ("plant.stiffness", &stiffness),
            ("plant.input", &input),
        ] {
            check_finite(w, m)?;
        }
        let asym = (&mass - mass.transpose()).amax();
        if asym > 1e-12 * mass.amax().max(1.0) {
            return Err(PlantError::MassNotPositiveDefinite {
                what: "plant.mass".into(),
            });
        }
        let chol = nalgebra::Cholesky::new(mass.clone()).ok_or_else(|| {
            PlantError::MassNotPositiveDefinite {
                what: "plant.mass".into(),
            }
        })?;
        let minv = chol.inverse();
        let names = match names {
            Some(v) => {
                if v.len() != n {
                    return Err(PlantError::Name {
                        what: "plant.dofs".into(),
                        message: format!("has {} names, expected {n} (one per DoF)", v.len()),
                    });
                }
                check_unique("plant.dofs", &v)?;
                v
            }
            None => (1..=n).map(|i| format!("q{i}")).collect(),
        };
        let mut states = names.clone();
        states.extend(names.iter().map(|s| format!("{s}_dot")));
        let dofs = names
            .iter()
            .enumerate()
            .map(|(i, s)| Dof {
                name: s.clone(),
                position: i,
                velocity: n + i,
                accepts_force: true,
                angular: angular.get(i).copied().unwrap_or(false),
            })
            .collect();
        Ok(Mechanical {
            minv_k: row_major(&(&minv * &stiffness)),
            minv_d: row_major(&(&minv * &damping)),
            minv_b: row_major(&(&minv * &input)),
            minv: row_major(&minv),
            mass,
            damping,
            stiffness,
            input,
            states,
            dofs,
        })
    }

    /// Number of DoFs.
    pub fn ndof(&self) -> usize {
        self.mass.nrows()
    }

    /// Number of states (`2n`).
    pub fn nx(&self) -> usize {
        2 * self.ndof()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.input.ncols()
    }

    /// `qdd = M^-1 (B_u u + tau - D qd - K q)`.
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], tau: &[f64], dx: &mut [f64]) {
        let n = self.ndof();
        let (q, qd) = x.split_at(n);
        let (dq, dqd) = dx.split_at_mut(n);
        dq.copy_from_slice(qd);
        dqd.fill(0.0);
        gemv_acc(&self.minv_b, self.nu(), u, dqd);
        if !tau.is_empty() {
            gemv_acc(&self.minv, n, tau, dqd);
        }
        // subtract M^-1 K q and M^-1 D qd
        for ((acc, rk), rd) in dqd
            .iter_mut()
            .zip(self.minv_k.chunks_exact(n))
            .zip(self.minv_d.chunks_exact(n))
        {
            let mut s = 0.0;
            for j in 0..n {
                s += rk[j] * q[j] + rd[j] * qd[j];
            }
            *acc -= s;
        }
    }

    /// The exact first-order form: `A = [[0, I], [-M^-1 K, -M^-1 D]]`, `B = [0; M^-1 B_u]`,
    /// `E = [0; M^-1]`.
    pub fn linearisation(&self) -> Linearisation {
        let n = self.ndof();
        let m = self.nu();
        let minv = DMatrix::from_row_slice(n, n, &self.minv);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        let mut b = DMatrix::zeros(2 * n, m);
        let mut e = DMatrix::zeros(2 * n, n);
        let mk = DMatrix::from_row_slice(n, n, &self.minv_k);
        let md = DMatrix::from_row_slice(n, n, &self.minv_d);
        let mb = DMatrix::from_row_slice(n, m, &self.minv_b);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -mk[(i, j)];
                a[(n + i, n + j)] = -md[(i, j)];
                e[(n + i, j)] = minv[(i, j)];
            }
            for j in 0..m {
                b[(n + i, j)] = mb[(i, j)];
            }
        }
        Linearisation { a, b, e }
    }
}
