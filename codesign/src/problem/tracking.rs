//! `kind = "pd"` and `kind = "computed_torque"`: the gains per actuated joint, checked against
//! the plant (it needs joints, and every input must drive one joint), and the law with its
//! linear state feedback at the operating point (the `K` margins and regulation runs use).

use std::sync::Arc;

use nalgebra::DMatrix;
use toml::Spanned;

use super::error::{ProblemError, Source};
use super::matrix::vector;
use super::spec::{ControllerSpec, MatrixSpec};
use crate::control::{ComputedTorque, ControlLaw, FeedforwardLaw, NominalDynamics, PdGains};
use crate::plant::Plant;

/// The DoF each input drives: a URDF robot's actuated joints, the cart-pole's cart, a
/// mechanical plant's inputs that each act at one DoF.
fn actuated_dofs(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
) -> Result<Vec<usize>, ProblemError> {
    let kind = match c.kind.get_ref() {
        super::spec::ControllerKind::Pd => "pd",
        _ => "computed_torque",
    };
    match plant {
        Plant::Urdf(p) => Ok(p.actuated().to_vec()),
        Plant::CartPole(_) => Ok(vec![0]),
        Plant::Mechanical(p) => {
            let mut out: Vec<usize> = Vec::new();
            for j in 0..p.input.ncols() {
                let rows: Vec<usize> = (0..p.input.nrows())
                    .filter(|&i| p.input[(i, j)] != 0.0)
                    .collect();
                let what = match rows.as_slice() {
                    [i] if !out.contains(i) => {
                        out.push(*i);
                        continue;
                    }
                    [_] => "drives a DoF another input drives too".to_string(),
                    _ => format!("acts at {} DoFs", rows.len()),
                };
                return Err(src.at(
                    c.kind.span(),
                    "controller.kind",
                    format!(
                        "{kind} drives one joint per input, but input {} (column {} of \
                         plant.input) {what}: use kind = \"gains\" or \"lqr\"",
                        j + 1,
                        j + 1
                    ),
                ));
            }
            Ok(out)
        }
        Plant::StateSpace(_) => Err(src.at(
            c.kind.span(),
            "controller.kind",
            format!(
                "{kind} needs a plant with joints (urdf, cart_pole or mechanical): a state_space \
                 plant has states, not joints; use kind = \"gains\" or \"lqr\""
            ),
        )),
    }
}

/// A required or optional per-input gain, finite and `>= 0`.
fn gains(
    src: &Source<'_>,
    spec: &Option<Spanned<MatrixSpec>>,
    key: &str,
    m: usize,
    kind: &str,
) -> Result<Option<Vec<f64>>, ProblemError> {
    let Some(s) = spec else {
        return Ok(None);
    };
    let v = vector(src, s, key, m)?;
    if let Some(x) = v.iter().find(|x| **x < 0.0) {
        return Err(src.at(
            s.span(),
            key,
            format!("{x} is negative: {kind} gains are >= 0 (one per input, or one for all)"),
        ));
    }
    Ok(Some(v))
}

fn required(
    src: &Source<'_>,
    v: Option<Vec<f64>>,
    key: &str,
    kind: &str,
) -> Result<Vec<f64>, ProblemError> {
    v.ok_or_else(|| {
        src.key(
            key,
            format!("missing: a {kind} controller needs kp and kd (one per input, or one for all)"),
        )
    })
}

/// `kind = "pd"`: the gains and the law `u = u_ff - K (x - x_ref) (+ ki z)`.
pub fn pd(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
    ff: FeedforwardLaw,
) -> Result<(DMatrix<f64>, ControlLaw), ProblemError> {
    let dofs = actuated_dofs(src, c, plant)?;
    let m = plant.nu();
    let kp = gains(src, &c.kp, "controller.kp", m, "pd")?;
    let kd = gains(src, &c.kd, "controller.kd", m, "pd")?;
    let ki = gains(src, &c.ki, "controller.ki", m, "pd")?;
    let kp = required(src, kp, "controller.kp", "pd")?;
    let kd = required(src, kd, "controller.kd", "pd")?;
    let joints = dofs
        .iter()
        .map(|&i| (plant.dofs()[i].position, plant.dofs()[i].velocity))
        .collect();
    let g = PdGains::new(kp, kd, ki, joints)
        .map_err(|e| src.at(c.kind.span(), "controller", e.to_string()))?;
    let k = g.gain_matrix(plant.nx());
    Ok((
        k,
        ControlLaw::Pd {
            feedforward: ff,
            gains: g,
        },
    ))
}

/// `kind = "computed_torque"`: the law and its linear equivalent at the operating point.
pub fn computed_torque(
    src: &Source<'_>,
    c: &ControllerSpec,
    plant: &Plant,
    x_eq: &[f64],
    dynamics: Arc<NominalDynamics>,
) -> Result<(DMatrix<f64>, ControlLaw), ProblemError> {
    let dofs = actuated_dofs(src, c, plant)?;
    let m = plant.nu();
    let kp = gains(src, &c.kp, "controller.kp", m, "computed_torque")?;
    let kd = gains(src, &c.kd, "controller.kd", m, "computed_torque")?;
    let kp = required(src, kp, "controller.kp", "computed_torque")?;
    let kd = required(src, kd, "controller.kd", "computed_torque")?;
    let ct = ComputedTorque::new(kp, kd, dofs, dynamics)
        .map_err(|e| src.at(c.kind.span(), "controller", e.to_string()))?;
    let k = ct.linear_gain(x_eq);
    Ok((k, ControlLaw::ComputedTorque(Box::new(ct))))
}
