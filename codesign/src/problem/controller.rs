//! `[controller]` -> [`Controller`]: an LQR designed on the plant's linearisation, given
//! gains, PD/PID or computed torque ([`super::tracking`]); optional saturation, sample rate and
//! feed-forward.
//!
//! The regulation feed-forward is the plant's ([`Plant::default_feedforward`]: a URDF robot's
//! gravity torque `u0 = g(q0)` at its operating point, zeros for the other kinds; zeros with
//! `feedforward = "none"`): the controller applies `u = u0 - K (x - x_eq)` and the LQR is
//! designed on the linearisation at `(x_eq, u0)`. Along a task the controller's
//! [`ControlLaw`] applies (the feed-forward of the reference through the nominal plant). A URDF
//! plant with `effort_limits = true` gives the saturation unless `controller.saturation` does.

use std::sync::Arc;

use nalgebra::DMatrix;
use solvers::riccati::RiccatiError;

use super::error::{ProblemError, Source};
use super::matrix::{Flat, matrix, number, vector};
use super::spec::{ControllerKind, ControllerSpec};
use crate::control::{
    ControlLaw, Controller, ControllerError, ControllerOrigin, Feedforward, FeedforwardLaw,
    LqrSpec, NominalDynamics, design_lqr,
};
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
    let kind = *c.kind.get_ref();
    reject_keys(src, c, kind)?;
    let dynamics = Arc::new(NominalDynamics::from_plant(plant));
    let ff = FeedforwardLaw {
        kind: c
            .feedforward
            .as_ref()
            .map_or(Feedforward::default(), |f| *f.get_ref()),
        dynamics: Arc::clone(&dynamics),
    };
    let u_eq = plant.default_feedforward();
    let u_ref = match kind {
        ControllerKind::ComputedTorque => u_eq.clone(),
        _ if ff.kind == Feedforward::None => vec![0.0; m],
        _ => u_eq.clone(),
    };
    let (k, origin, law) = match kind {
        ControllerKind::Lqr => {
            let (k, o) = lqr_gain(src, c, plant, x_eq, &u_eq, sample_period)?;
            let law = ControlLaw::StateFeedback {
                feedforward: Some(ff),
            };
            (k, o, law)
        }
        ControllerKind::Gains => {
            let (k, o) = given_gain(src, c, plant)?;
            let law = ControlLaw::StateFeedback {
                feedforward: Some(ff),
            };
            (k, o, law)
        }
        ControllerKind::Pd => {
            let (k, law) = super::tracking::pd(src, c, plant, ff)?;
            (k, ControllerOrigin::Given, law)
        }
        ControllerKind::ComputedTorque => {
            let (k, law) = super::tracking::computed_torque(src, c, plant, x_eq, dynamics)?;
            (k, ControllerOrigin::Given, law)
        }
    };
    Controller::new(k, x_eq.to_vec(), u_ref, saturation, sample_period, origin)
        .map(|ctl| ctl.with_law(law))
        .map_err(|e| src.at(c.kind.span(), "controller", e.to_string()))
}

/// Keys of another kind of controller are errors naming the key.
fn reject_keys(
    src: &Source<'_>,
    c: &ControllerSpec,
    kind: ControllerKind,
) -> Result<(), ProblemError> {
    let span = |v: Option<std::ops::Range<usize>>| v;
    let present = [
        ("q", span(c.q.as_ref().map(|v| v.span()))),
        ("r", span(c.r.as_ref().map(|v| v.span()))),
        ("k", span(c.k.as_ref().map(|v| v.span()))),
        ("discrete", c.discrete.map(|_| 0..0)),
        ("kp", span(c.kp.as_ref().map(|v| v.span()))),
        ("kd", span(c.kd.as_ref().map(|v| v.span()))),
        ("ki", span(c.ki.as_ref().map(|v| v.span()))),
        (
            "feedforward",
            span(c.feedforward.as_ref().map(|v| v.span())),
        ),
    ];
    let (name, keys, hint): (&str, &[&str], &str) = match kind {
        ControllerKind::Lqr => ("an lqr", &["kp", "kd", "ki"], "(use kind = \"pd\")"),
        ControllerKind::Gains => (
            "a gains",
            &["q", "r", "discrete", "kp", "kd", "ki"],
            "(q and r design an LQR: kind = \"lqr\"; kp and kd: kind = \"pd\")",
        ),
        ControllerKind::Pd => (
            "a pd",
            &["q", "r", "k", "discrete"],
            "(q and r design an LQR: kind = \"lqr\"; k: kind = \"gains\")",
        ),
        ControllerKind::ComputedTorque => (
            "a computed_torque",
            &["q", "r", "k", "discrete", "ki", "feedforward"],
            "(its model term h(q, qd) is its feed-forward; an integral: kind = \"pd\")",
        ),
    };
    for (key, sp) in present {
        if let Some(sp) = sp
            && keys.contains(&key)
        {
            let msg = format!("is not a key of {name} controller {hint}");
            let k = format!("controller.{key}");
            return Err(if sp.is_empty() {
                src.key(k, msg)
            } else {
                src.at(sp, k, msg)
            });
        }
    }
    Ok(())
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
