//! `kind = "urdf"`: a robot read from a URDF file ([`UrdfPlant`]), held at an operating point by
//! its gravity feed-forward.
//!
//! ```toml
//! [plant]
//! kind = "urdf"
//! file = "robots/ur5/ur5_robot.urdf"          # relative to this problem file
//! actuated = ["shoulder_lift_joint"]          # default: every movable joint
//! operating_point = { shoulder_lift_joint = -1.2 }   # rad or m; default 0
//! gravity = [0.0, 0.0, -9.81]                 # in the root link's frame
//! locked = { wrist_1_joint = 0.0 }            # frozen joints (no DoF)
//! effort_limits = true                        # <limit effort> -> controller.saturation
//! position_limits = true                      # <limit lower upper> -> [limits]
//! coulomb_smoothing = 0.01                    # tanh(qdot / eps) of <dynamics friction>
//! coulomb_in_linearisation = false
//! feedforward_includes_components = true
//! payload = { link = "tool0", mass = 1.0, com = [0.0, 0.0, 0.05] }   # kg at a point, link frame
//! ```
//!
//! States are `<joint>` then `<joint>_dot` in Pinocchio's joint order; every movable joint is a
//! DoF (revolute and continuous ones angular, prismatic ones not). The equilibrium is the
//! operating point `(q0, 0)`: there is no `equilibrium` key. A joint name with a dot in it is
//! quoted in TOML (`operating_point = { "joint_0.0" = 0.2 }`). Errors in the URDF or in a joint
//! name are located at the key of this table that led to them, and name the URDF file, its line,
//! element and joint (an unknown joint lists the movable ones).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::plant::{Plant, UrdfPlant, UrdfPlantSettings};
use crate::problem::error::{ProblemError, Source};
use crate::sim::{LimitKind, StateLimit};
use crate::urdf::{UrdfDoc, UrdfError};

/// `[plant]` of a robot from URDF.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfSpec {
    /// `"urdf"`.
    pub kind: Spanned<String>,
    /// The URDF file, relative to the problem file.
    pub file: Option<Spanned<String>>,
    /// Actuated joints (default: every movable joint).
    pub actuated: Option<Spanned<Vec<String>>>,
    /// Joint positions of the operating point (default 0).
    pub operating_point: Option<Spanned<BTreeMap<String, f64>>>,
    /// Gravity in the root link's frame (m/s^2), default `[0, 0, -9.81]`.
    pub gravity: Option<Spanned<Vec<f64>>>,
    /// Joints frozen at a position.
    pub locked: Option<Spanned<BTreeMap<String, f64>>>,
    /// `<limit effort>` of the actuated joints as `controller.saturation` (unless the
    /// controller gives its own).
    pub effort_limits: Option<Spanned<bool>>,
    /// `<limit lower upper>` as state limits (explicit `[limits]` win).
    pub position_limits: Option<Spanned<bool>>,
    /// Velocity scale of the smooth Coulomb friction (rad/s or m/s).
    pub coulomb_smoothing: Option<Spanned<f64>>,
    /// Keep the Coulomb slope in the linearisation.
    pub coulomb_in_linearisation: Option<Spanned<bool>>,
    /// The feed-forward holds the robot with the study's components fitted (default true).
    pub feedforward_includes_components: Option<Spanned<bool>>,
    /// A point mass `{ link, mass, com }` carried by a link.
    pub payload: Option<Spanned<crate::urdf::Payload>>,
}

impl UrdfSpec {
    /// Reads the URDF (relative to `dir`, the problem file's folder) and builds the plant.
    pub fn build(&self, src: &Source<'_>, dir: Option<&Path>) -> Result<Plant, ProblemError> {
        let file = self.file.as_ref().ok_or_else(|| {
            src.key(
                "plant.file",
                "missing: a urdf plant needs the robot's file (relative to this problem file)",
            )
        })?;
        if file.get_ref().trim().is_empty() {
            return Err(src.at(file.span(), "plant.file", "expected a file name"));
        }
        let path = resolve(dir, file.get_ref());
        let settings = self.settings(src)?;
        let doc = UrdfDoc::read(&path).map_err(|e| self.error(src, e))?;
        let plant = UrdfPlant::from_doc(&doc, settings).map_err(|e| self.error(src, e))?;
        Ok(Plant::Urdf(plant))
    }

    /// The plant settings from the table (ranges are checked by the plant, names against the
    /// robot).
    fn settings(&self, src: &Source<'_>) -> Result<UrdfPlantSettings, ProblemError> {
        let d = UrdfPlantSettings::default();
        let gravity = match &self.gravity {
            None => d.gravity,
            Some(g) => match g.get_ref().as_slice() {
                &[x, y, z] => [x, y, z],
                v => {
                    return Err(src.at(
                        g.span(),
                        "plant.gravity",
                        format!("has {} values, expected 3 ([x, y, z] in m/s^2)", v.len()),
                    ));
                }
            },
        };
        let flag = |v: &Option<Spanned<bool>>, def: bool| v.as_ref().map_or(def, |b| *b.get_ref());
        Ok(UrdfPlantSettings {
            actuated: self.actuated.as_ref().map(|a| a.get_ref().clone()),
            operating_point: self
                .operating_point
                .as_ref()
                .map(|m| m.get_ref().clone())
                .unwrap_or_default(),
            gravity,
            locked: self
                .locked
                .as_ref()
                .map(|m| m.get_ref().clone())
                .unwrap_or_default(),
            effort_limits: flag(&self.effort_limits, d.effort_limits),
            position_limits: flag(&self.position_limits, d.position_limits),
            coulomb_smoothing: self
                .coulomb_smoothing
                .as_ref()
                .map_or(d.coulomb_smoothing, |c| *c.get_ref()),
            coulomb_in_linearisation: flag(
                &self.coulomb_in_linearisation,
                d.coulomb_in_linearisation,
            ),
            feedforward_includes_components: flag(
                &self.feedforward_includes_components,
                d.feedforward_includes_components,
            ),
            payload: self.payload.as_ref().map(|p| p.get_ref().clone()),
        })
    }

    /// The span of a key of this table (the table's `kind` when the key is not written).
    fn span_of(&self, key: &str) -> Range<usize> {
        let s = match key {
            "file" => self.file.as_ref().map(Spanned::span),
            "actuated" => self.actuated.as_ref().map(Spanned::span),
            "operating_point" => self.operating_point.as_ref().map(Spanned::span),
            "gravity" => self.gravity.as_ref().map(Spanned::span),
            "locked" => self.locked.as_ref().map(Spanned::span),
            "effort_limits" => self.effort_limits.as_ref().map(Spanned::span),
            "position_limits" => self.position_limits.as_ref().map(Spanned::span),
            "coulomb_smoothing" => self.coulomb_smoothing.as_ref().map(Spanned::span),
            "payload" => self.payload.as_ref().map(Spanned::span),
            _ => None,
        };
        s.unwrap_or_else(|| self.kind.span())
    }

    /// A URDF error located at the key of this table that led to it: a joint name or setting
    /// at its key, anything about the file itself at `plant.file`.
    fn error(&self, src: &Source<'_>, e: UrdfError) -> ProblemError {
        match &e {
            UrdfError::UnknownJoint {
                file,
                key,
                joint,
                known,
            } => src.at(
                self.span_of(top(key)),
                format!("plant.{key}"),
                format!(
                    "{}: no movable joint named {joint:?} (movable joints: {known})",
                    file.display()
                ),
            ),
            UrdfError::Setting { file, key, message } => src.at(
                self.span_of(top(key)),
                format!("plant.{key}"),
                format!("{}: {message}", file.display()),
            ),
            _ => src.at(self.span_of("file"), "plant.file", e.to_string()),
        }
    }
}

/// The first part of a dotted key (`operating_point.elbow` -> `operating_point`).
fn top(key: &str) -> &str {
    key.split('.').next().unwrap_or(key)
}

/// A path relative to the problem file's folder (absolute paths stay as they are).
fn resolve(dir: Option<&Path>, file: &str) -> PathBuf {
    match dir {
        Some(d) if !d.as_os_str().is_empty() => d.join(file),
        _ => PathBuf::from(file),
    }
}

/// A URDF plant's `position_limits` as state limits, for the joints `[limits]` does not bound
/// itself (explicit limits win). Angular joints' limits are angle limits, prismatic ones' rail
/// limits.
pub fn add_position_limits(plant: &Plant, limits: &mut Vec<StateLimit>) {
    let Plant::Urdf(p) = plant else {
        return;
    };
    for l in p.state_limits() {
        if limits.iter().any(|e| e.state == l.state) {
            continue;
        }
        let kind = if plant.dofs()[l.state].angular {
            LimitKind::Angle
        } else {
            LimitKind::Rail
        };
        limits.push(StateLimit {
            state: l.state,
            name: l.name,
            lo: l.lo,
            hi: l.hi,
            kind,
        });
    }
}
