//! `[plant]` and `[controller]` -> working model.

use nalgebra::DMatrix;
use solvers::riccati::RiccatiError;

use super::error::{ProblemError, Source};
use super::matrix::{Flat, matrix, number};
use super::spec::{ControllerKind, ControllerSpec, PlantKind, PlantSpec};
use crate::control::{Controller, ControllerError, ControllerOrigin, LqrSpec, design_lqr};
use crate::plant::state_space::StateSpaceDof;
use crate::plant::{CartPole, CartPoleParams, Mechanical, Plant, PlantError, StateSpace};

fn plant_err(src: &Source<'_>, span: std::ops::Range<usize>, e: PlantError) -> ProblemError {
    let (key, msg) = match &e {
        PlantError::Shape {
            what,
            expected,
            got,
        } => (what.clone(), format!("expected {expected}, got {got}")),
        PlantError::NonFinite { what } => (what.clone(), "contains a non-finite value".into()),
        PlantError::MassNotPositiveDefinite { what } => {
            (what.clone(), "must be symmetric positive definite".into())
        }
        PlantError::Parameter { what, message } | PlantError::Name { what, message } => {
            (what.clone(), message.clone())
        }
    };
    src.at(span, key, msg)
}

/// Keys that belong to other plant kinds must be absent.
fn reject_foreign(src: &Source<'_>, p: &PlantSpec) -> Result<(), ProblemError> {
    let kind = *p.kind.get_ref();
    let name = match kind {
        PlantKind::StateSpace => "state_space",
        PlantKind::Mechanical => "mechanical",
        PlantKind::CartPole => "cart_pole",
    };
    let mut present: Vec<(&str, std::ops::Range<usize>, &[PlantKind])> = Vec::new();
    use PlantKind::*;
    macro_rules! chk {
        ($field:ident, $kinds:expr) => {
            if let Some(v) = &p.$field {
                present.push((stringify!($field), v.span(), $kinds));
            }
        };
    }
    chk!(a, &[StateSpace]);
    chk!(b, &[StateSpace]);
    chk!(states, &[StateSpace]);
    chk!(dofs, &[StateSpace, Mechanical]);
    chk!(angular, &[StateSpace, Mechanical]);
    chk!(mass, &[Mechanical]);
    chk!(damping, &[Mechanical]);
    chk!(stiffness, &[Mechanical]);
    chk!(input, &[Mechanical]);
    chk!(cart_mass, &[CartPole]);
    chk!(pole_mass, &[CartPole]);
    chk!(length, &[CartPole]);
    chk!(inertia, &[CartPole]);
    chk!(cart_friction, &[CartPole]);
    chk!(pivot_friction, &[CartPole]);
    chk!(cart_coulomb, &[CartPole]);
    chk!(pivot_coulomb, &[CartPole]);
    chk!(gravity, &[CartPole]);
    chk!(force_per_input, &[CartPole]);
    if p.force_input.is_some() && kind != StateSpace {
        return Err(src.key(
            "plant.force_input",
            format!("is not a key of a {name} plant (state_space only)"),
        ));
    }
    for (key, span, kinds) in present {
        if !kinds.contains(&kind) {
            return Err(src.at(
                span,
                format!("plant.{key}"),
                format!("is not a key of a {name} plant"),
            ));
        }
    }
    Ok(())
}

fn names_list(
    src: &Source<'_>,
    v: &toml::Spanned<toml::Value>,
    key: &str,
) -> Result<Vec<String>, ProblemError> {
    match v.get_ref() {
        toml::Value::Array(a) => a
            .iter()
            .map(|x| x.as_str().map(String::from))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| src.at(v.span(), key, "expected a list of DoF names")),
        _ => Err(src.at(v.span(), key, "expected a list of DoF names")),
    }
}

/// Builds the plant and its equilibrium.
pub fn build_plant(src: &Source<'_>, p: &PlantSpec) -> Result<(Plant, Vec<f64>), ProblemError> {
    reject_foreign(src, p)?;
    let kspan = p.kind.span();
    let angular: Vec<String> = p
        .angular
        .as_ref()
        .map(|a| a.get_ref().clone())
        .unwrap_or_default();
    let plant = match *p.kind.get_ref() {
        PlantKind::StateSpace => {
            let a_spec = p.a.as_ref().ok_or_else(|| {
                src.key(
                    "plant.a",
                    "missing: a state_space plant needs the state matrix a",
                )
            })?;
            let a = matrix(src, a_spec, "plant.a", (None, None), Flat::Diagonal)?;
            let n = a.nrows();
            if a.ncols() != n {
                return Err(src.at(
                    a_spec.span(),
                    "plant.a",
                    format!("is {n}x{}, expected a square matrix", a.ncols()),
                ));
            }
            let b_spec = p.b.as_ref().ok_or_else(|| {
                src.key(
                    "plant.b",
                    "missing: a state_space plant needs the input matrix b",
                )
            })?;
            let b = matrix(src, b_spec, "plant.b", (Some(n), None), Flat::Column)?;
            let states = p.states.as_ref().map(|s| s.get_ref().clone());
            let state_names: Vec<String> = states
                .clone()
                .unwrap_or_else(|| (1..=n).map(|i| format!("x{i}")).collect());
            let mut dofs = Vec::new();
            if let Some(d) = &p.dofs {
                let table = d.get_ref().as_table().ok_or_else(|| {
                    src.at(
                        d.span(),
                        "plant.dofs",
                        "expected a table: name = [position state, velocity state]",
                    )
                })?;
                for (name, v) in table {
                    let key = format!("plant.dofs.{name}");
                    let pair = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| {
                        src.at(
                            d.span(),
                            &key,
                            "expected [position state, velocity state] (two state names)",
                        )
                    })?;
                    let mut idx = [0usize; 2];
                    for (j, s) in pair.iter().enumerate() {
                        let sname = s.as_str().ok_or_else(|| {
                            src.at(d.span(), &key, "expected state names (strings)")
                        })?;
                        idx[j] = state_names.iter().position(|x| x == sname).ok_or_else(|| {
                            src.at(
                                d.span(),
                                &key,
                                format!(
                                    "unknown state {sname:?} (states: {})",
                                    state_names.join(", ")
                                ),
                            )
                        })?;
                    }
                    let force_input = p
                        .force_input
                        .as_ref()
                        .and_then(|f| f.get(name))
                        .map(|f| f.get_ref().clone());
                    dofs.push(StateSpaceDof {
                        name: name.clone(),
                        position: idx[0],
                        velocity: idx[1],
                        force_input,
                        angular: angular.contains(name),
                    });
                }
            }
            if let Some(fi) = &p.force_input {
                for (name, v) in fi {
                    if !dofs.iter().any(|d| &d.name == name) {
                        return Err(src.at(
                            v.span(),
                            format!("plant.force_input.{name}"),
                            "names no DoF declared in plant.dofs",
                        ));
                    }
                }
            }
            Plant::StateSpace(
                StateSpace::new(a, b, states, dofs)
                    .map_err(|e| plant_err(src, kspan.clone(), e))?,
            )
        }
        PlantKind::Mechanical => {
            let m_spec = p.mass.as_ref().ok_or_else(|| {
                src.key(
                    "plant.mass",
                    "missing: a mechanical plant needs the mass matrix",
                )
            })?;
            let mass = matrix(src, m_spec, "plant.mass", (None, None), Flat::Diagonal)?;
            let n = mass.nrows();
            if mass.ncols() != n {
                return Err(src.at(m_spec.span(), "plant.mass", "expected a square matrix"));
            }
            let sq = |v: &Option<toml::Spanned<super::spec::MatrixSpec>>,
                      key: &str|
             -> Result<DMatrix<f64>, ProblemError> {
                match v {
                    Some(m) => matrix(src, m, key, (Some(n), Some(n)), Flat::Diagonal),
                    None => Ok(DMatrix::zeros(n, n)),
                }
            };
            let damping = sq(&p.damping, "plant.damping")?;
            let stiffness = sq(&p.stiffness, "plant.stiffness")?;
            let i_spec = p.input.as_ref().ok_or_else(|| {
                src.key(
                    "plant.input",
                    "missing: a mechanical plant needs the input matrix (n x m)",
                )
            })?;
            let input = matrix(src, i_spec, "plant.input", (Some(n), None), Flat::Column)?;
            let names = match &p.dofs {
                Some(d) => Some(names_list(src, d, "plant.dofs")?),
                None => None,
            };
            let ang: Vec<bool> = match &names {
                Some(nm) => nm.iter().map(|s| angular.contains(s)).collect(),
                None => (1..=n)
                    .map(|i| angular.contains(&format!("q{i}")))
                    .collect(),
            };
            Plant::Mechanical(
                Mechanical::new(mass, damping, stiffness, input, names, ang)
                    .map_err(|e| plant_err(src, m_spec.span(), e))?,
            )
        }
        PlantKind::CartPole => {
            let d = CartPoleParams::default();
            let get = |v: &Option<toml::Spanned<f64>>,
                       key: &str,
                       def: f64|
             -> Result<f64, ProblemError> {
                match v {
                    Some(x) => number(src, x, key, |_| true, ""),
                    None => Ok(def),
                }
            };
            let params = CartPoleParams {
                cart_mass: get(&p.cart_mass, "plant.cart_mass", d.cart_mass)?,
                pole_mass: get(&p.pole_mass, "plant.pole_mass", d.pole_mass)?,
                length: get(&p.length, "plant.length", d.length)?,
                inertia: get(&p.inertia, "plant.inertia", d.inertia)?,
                cart_friction: get(&p.cart_friction, "plant.cart_friction", d.cart_friction)?,
                pivot_friction: get(&p.pivot_friction, "plant.pivot_friction", d.pivot_friction)?,
                cart_coulomb: get(&p.cart_coulomb, "plant.cart_coulomb", d.cart_coulomb)?,
                pivot_coulomb: get(&p.pivot_coulomb, "plant.pivot_coulomb", d.pivot_coulomb)?,
                gravity: get(&p.gravity, "plant.gravity", d.gravity)?,
                coulomb_smoothing: d.coulomb_smoothing,
                force_per_input: get(
                    &p.force_per_input,
                    "plant.force_per_input",
                    d.force_per_input,
                )?,
            };
            Plant::CartPole(CartPole::new(params).map_err(|e| plant_err(src, kspan.clone(), e))?)
        }
    };
    if let Some(a) = &p.angular {
        for name in a.get_ref() {
            if plant.dof_index(name).is_none() {
                return Err(src.at(a.span(), "plant.angular", format!("unknown DoF {name:?}")));
            }
        }
    }
    let n = plant.nx();
    let x_eq = match &p.equilibrium {
        Some(e) => {
            let v = e.get_ref();
            if v.len() != n {
                return Err(src.at(
                    e.span(),
                    "plant.equilibrium",
                    format!("has {} values, expected {n}", v.len()),
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(src.at(e.span(), "plant.equilibrium", "expected finite values"));
            }
            v.clone()
        }
        None => plant.default_equilibrium(),
    };
    Ok((plant, x_eq))
}

fn riccati_message(e: &RiccatiError) -> String {
    e.to_string()
}

/// Builds the controller for the plant (designing the LQR where asked).
pub fn build_controller(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
    x_eq: &[f64],
) -> Result<Controller, ProblemError> {
    let n = plant.nx();
    let m = plant.nu();
    let sample_period = match &c.sample_rate {
        Some(r) => Some(1.0 / number(src, r, "controller.sample_rate", |x| x > 0.0, "> 0 (Hz)")?),
        None => None,
    };
    let saturation = match &c.saturation {
        Some(s) => {
            let v = super::matrix::vector(src, s, "controller.saturation", m)?;
            if v.iter().any(|x| *x <= 0.0) {
                return Err(src.at(s.span(), "controller.saturation", "limits must be > 0"));
            }
            Some(v)
        }
        None => None,
    };
    let lin = plant.linearise(x_eq, &vec![0.0; m]);
    let kspan = c.kind.span();
    let (k, origin) = match *c.kind.get_ref() {
        ControllerKind::Lqr => {
            if let Some(k) = &c.k {
                return Err(src.at(
                    k.span(),
                    "controller.k",
                    "is not a key of an lqr controller (use kind = \"gains\")",
                ));
            }
            let q_spec = c.q.as_ref().ok_or_else(|| {
                src.key(
                    "controller.q",
                    "missing: an lqr controller needs the state weight q",
                )
            })?;
            let r_spec = c.r.as_ref().ok_or_else(|| {
                src.key(
                    "controller.r",
                    "missing: an lqr controller needs the input weight r",
                )
            })?;
            let q = matrix(
                src,
                q_spec,
                "controller.q",
                (Some(n), Some(n)),
                Flat::Diagonal,
            )?;
            let r = matrix(
                src,
                r_spec,
                "controller.r",
                (Some(m), Some(m)),
                Flat::Diagonal,
            )?;
            let discrete = c.discrete.unwrap_or(false);
            if discrete && sample_period.is_none() {
                return Err(src.key("controller.discrete", "needs controller.sample_rate"));
            }
            let spec = LqrSpec {
                q,
                r,
                discrete_period: if discrete { sample_period } else { None },
            };
            let design = design_lqr(&lin.a, &lin.b, &spec).map_err(|e| match e {
                ControllerError::Riccati { source, .. } => {
                    let key = match &source {
                        RiccatiError::RNotPositiveDefinite { .. } => "controller.r",
                        RiccatiError::QNotSymmetric { .. }
                        | RiccatiError::QNotPositiveSemidefinite { .. } => "controller.q",
                        RiccatiError::NotStabilisable { .. } => "plant",
                        _ => "controller",
                    };
                    let span = match key {
                        "controller.r" => r_spec.span(),
                        "controller.q" => q_spec.span(),
                        _ => kspan.clone(),
                    };
                    src.at(span, key, riccati_message(&source))
                }
                other => src.at(kspan.clone(), "controller", other.to_string()),
            })?;
            (design.k.clone(), ControllerOrigin::Lqr(Box::new(design)))
        }
        ControllerKind::Gains => {
            for (name, present) in [
                ("q", c.q.is_some()),
                ("r", c.r.is_some()),
                ("discrete", c.discrete.is_some()),
            ] {
                if present {
                    return Err(src.key(
                        format!("controller.{name}"),
                        "is not a key of a gains controller (use kind = \"lqr\")",
                    ));
                }
            }
            let k_spec = c.k.as_ref().ok_or_else(|| {
                src.key(
                    "controller.k",
                    "missing: a gains controller needs the gain k",
                )
            })?;
            let k = matrix(src, k_spec, "controller.k", (Some(m), Some(n)), Flat::Row)?;
            (k, ControllerOrigin::Given)
        }
    };
    let u_ref = vec![0.0; m];
    Controller::new(k, x_eq.to_vec(), u_ref, saturation, sample_period, origin)
        .map_err(|e| src.at(kspan, "controller", e.to_string()))
}
