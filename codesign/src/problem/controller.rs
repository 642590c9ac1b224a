//! `[controller]` -> [`Controller`]: an LQR designed on the plant's linearisation, or given
//! gains; optional saturation and sample rate.
//!
//! The feed-forward is the plant's ([`Plant::default_feedforward`]: a URDF robot's gravity
//! torque `u0 = g(q0)` at its operating point, zeros for the other kinds): the controller applies
//! `u = u0 - K (x - x_eq)` and the LQR is designed on the linearisation at `(x_eq, u0)`. A URDF
//! plant with `effort_limits = true` gives the saturation unless `controller.saturation` does.

use nalgebra::DMatrix;
use solvers::riccati::RiccatiError;

use super::error::{ProblemError, Source};
use super::matrix::{Flat, matrix, number, vector};
use super::spec::{ControllerKind, ControllerSpec};
use crate::control::{Controller, ControllerError, ControllerOrigin, LqrSpec, design_lqr};
use crate::plant::Plant;

/// Builds the controller for the plant (designing the LQR where asked).
pub fn build_controller(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
    x_eq: &[f64],
) -> Result<Controller, ProblemError> {
    let m = plant.nu();
    let sample_period = match &c.sample_rate {
        Some(r) => Some(1.0 / number(src, r, "controller.sample_rate", |x| x > 0.0, "> 0 (Hz)")?),
        None => None,
    };
    let saturation = match &c.saturation {
        Some(s) => {
            let v = vector(src, s, "controller.saturation", m)?;
            if v.iter().any(|x| *x <= 0.0) {
                return Err(src.at(s.span(), "controller.saturation", "limits must be > 0"));
            }
            Some(v)
        }
        None => plant_saturation(src, plant)?,
    };
    let u_ref = plant.default_feedforward();
    let (k, origin) = match *c.kind.get_ref() {
        ControllerKind::Lqr => lqr_gain(src, c, plant, x_eq, &u_ref, sample_period)?,
        ControllerKind::Gains => given_gain(src, c, plant)?,
    };
    Controller::new(k, x_eq.to_vec(), u_ref, saturation, sample_period, origin)
        .map_err(|e| src.at(c.kind.span(), "controller", e.to_string()))
}

/// The saturation a URDF plant's `effort_limits = true` gives (its actuated joints'
/// `<limit effort>`); `None` for the other kinds or when off. The feed-forward must lie inside
/// it, or the robot cannot be held at its operating point.
fn plant_saturation(src: &Source<'_>, plant: &Plant) -> Result<Option<Vec<f64>>, ProblemError> {
    let Plant::Urdf(p) = plant else {
        return Ok(None);
    };
    let sat = p
        .input_saturation()
        .map_err(|e| src.key("plant.effort_limits", e.to_string()))?;
    if let Some(s) = &sat {
        for ((name, &u0), &lim) in p.inputs().iter().zip(p.u0()).zip(s) {
            if u0.abs() >= lim {
                return Err(src.key(
                    "plant.effort_limits",
                    format!(
                        "joint {name:?} needs {u0:.6} to hold the operating point, beyond its \
                         <limit effort> {lim}"
                    ),
                ));
            }
        }
    }
    Ok(sat)
}

/// An LQR on the plant's linearisation at the equilibrium and the feed-forward `u_eq`.
fn lqr_gain(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
    x_eq: &[f64],
    u_eq: &[f64],
    sample_period: Option<f64>,
) -> Result<(DMatrix<f64>, ControllerOrigin), ProblemError> {
    let (n, m) = (plant.nx(), plant.nu());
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
    let lin = plant.linearise(x_eq, u_eq);
    let kspan = c.kind.span();
    let design = design_lqr(&lin.a, &lin.b, &spec).map_err(|e| match e {
        ControllerError::Riccati { source, .. } => {
            let (key, span) = match &source {
                RiccatiError::RNotPositiveDefinite { .. } => ("controller.r", r_spec.span()),
                RiccatiError::QNotSymmetric { .. }
                | RiccatiError::QNotPositiveSemidefinite { .. } => ("controller.q", q_spec.span()),
                RiccatiError::NotStabilisable { .. } => ("plant", kspan.clone()),
                _ => ("controller", kspan.clone()),
            };
            src.at(span, key, source.to_string())
        }
        other => src.at(kspan.clone(), "controller", other.to_string()),
    })?;
    Ok((design.k.clone(), ControllerOrigin::Lqr(Box::new(design))))
}

/// Gains given by the user.
fn given_gain(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
) -> Result<(DMatrix<f64>, ControllerOrigin), ProblemError> {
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
    let k = matrix(
        src,
        k_spec,
        "controller.k",
        (Some(plant.nu()), Some(plant.nx())),
        Flat::Row,
    )?;
    Ok((k, ControllerOrigin::Given))
}
