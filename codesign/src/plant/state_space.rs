//! Linear state-space plant `x' = A x + B u + E tau`.

use nalgebra::DMatrix;

use super::{Dof, Linearisation, PlantError, check_finite, check_shape};

/// A linear time-invariant plant in state-space form.
///
/// `E` (`nx x ndof`) maps the generalised force at each DoF into the state derivative. A bare
/// state-space model does not know its mass matrix, so `E`'s column for a DoF is given by the
/// user (`force_input` in a problem file); without it, no component or force pulse can act at
/// that DoF (a matrix adaptation `A + p M` still can). For the paper's cart-pole the physical
/// pivot torque enters as `(0, 1.0352, 0, 10.352)` (DESIGN.md).
#[derive(Debug, Clone, serde::Serialize)]
pub struct StateSpace {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Generalised-force input matrix, one column per DoF (zero where not given).
    pub e: DMatrix<f64>,
    /// State names.
    pub states: Vec<String>,
    /// Degrees of freedom.
    pub dofs: Vec<Dof>,
    #[serde(skip)]
    a_rm: Vec<f64>,
    #[serde(skip)]
    b_rm: Vec<f64>,
    #[serde(skip)]
    e_rm: Vec<f64>,
}

/// A DoF of a state-space plant as the user declares it.
#[derive(Debug, Clone)]
pub struct StateSpaceDof {
    /// DoF name.
    pub name: String,
    /// Position state index.
    pub position: usize,
    /// Velocity state index.
    pub velocity: usize,
    /// Input vector of a generalised force at this DoF, if known.
    pub force_input: Option<Vec<f64>>,
    /// Whether the position is an angle.
    pub angular: bool,
}

pub(crate) fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.len());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

/// `out += M v` for a row-major `rows x cols` matrix.
#[inline(always)]
pub(crate) fn gemv_acc(m: &[f64], cols: usize, v: &[f64], out: &mut [f64]) {
    if cols == 0 {
        return;
    }
    for (o, row) in out.iter_mut().zip(m.chunks_exact(cols)) {
        let mut s = 0.0;
        for (a, b) in row.iter().zip(v) {
            s += a * b;
        }
        *o += s;
    }
}

impl StateSpace {
    /// Builds the plant, checking shapes, finiteness and names.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        states: Option<Vec<String>>,
        dofs: Vec<StateSpaceDof>,
    ) -> Result<Self, PlantError> {
        let n = a.nrows();
        if n == 0 {
            return Err(PlantError::Shape {
                what: "plant.a".into(),
                expected: "a non-empty square matrix".into(),
                got: "an empty matrix".into(),
            });
        }
        check_shape("plant.a", &a, n, n)?;
        if b.nrows() != n || b.ncols() == 0 {
            return Err(PlantError::Shape {
                what: "plant.b".into(),
                expected: format!("{n} rows (one per state) and at least one column"),
                got: format!("{}x{}", b.nrows(), b.ncols()),
            });
        }
        check_finite("plant.a", &a)?;
        check_finite("plant.b", &b)?;
        let states = match states {
            Some(s) => {
                if s.len() != n {
                    return Err(PlantError::Name {
                        what: "plant.states".into(),
                        message: format!("has {} names, expected {n} (one per state)", s.len()),
                    });
                }
                super::mechanical::check_unique("plant.states", &s)?;
                s
            }
            None => (1..=n).map(|i| format!("x{i}")).collect(),
        };
        let mut e = DMatrix::zeros(n, dofs.len());
        let mut out = Vec::with_capacity(dofs.len());
        for (j, d) in dofs.into_iter().enumerate() {
            for (idx, role) in [(d.position, "position"), (d.velocity, "velocity")] {
                if idx >= n {
                    return Err(PlantError::Name {
                        what: format!("plant.dofs.{}", d.name),
                        message: format!(
                            "{role} state index {idx} out of range (plant has {n} states)"
                        ),
                    });
                }
            }
            let accepts = d.force_input.is_some();
            if let Some(f) = d.force_input {
                if f.len() != n {
                    return Err(PlantError::Shape {
                        what: format!("plant.force_input.{}", d.name),
                        expected: format!("{n} entries (one per state)"),
                        got: format!("{} entries", f.len()),
                    });
                }
                if f.iter().any(|v| !v.is_finite()) {
                    return Err(PlantError::NonFinite {
                        what: format!("plant.force_input.{}", d.name),
                    });
                }
                for (i, v) in f.iter().enumerate() {
                    e[(i, j)] = *v;
                }
            }
            out.push(Dof {
                name: d.name,
                position: d.position,
                velocity: d.velocity,
                accepts_force: accepts,
                angular: d.angular,
            });
        }
        let names: Vec<String> = out.iter().map(|d| d.name.clone()).collect();
        super::mechanical::check_unique("plant.dofs", &names)?;
        Ok(StateSpace {
            a_rm: row_major(&a),
            b_rm: row_major(&b),
            e_rm: row_major(&e),
            a,
            b,
            e,
            states,
            dofs: out,
        })
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b.ncols()
    }

    /// `dx = A x + B u + E tau`.
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], tau: &[f64], dx: &mut [f64]) {
        dx.fill(0.0);
        let n = self.nx();
        gemv_acc(&self.a_rm, n, x, dx);
        gemv_acc(&self.b_rm, self.nu(), u, dx);
        if !tau.is_empty() {
            gemv_acc(&self.e_rm, self.dofs.len(), tau, dx);
        }
    }

    /// The (exact) linearisation.
    pub fn linearisation(&self) -> Linearisation {
        Linearisation {
            a: self.a.clone(),
            b: self.b.clone(),
            e: self.e.clone(),
        }
    }
}
