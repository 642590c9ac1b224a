//! From a parsed URDF ([`UrdfDoc`]) to a [`solvers::rbd::Model`]: the link tree, its joint
//! order, fixed (and locked) joints merged into their parent bodies.
//!
//! Joint order is Pinocchio's: a depth-first, pre-order walk from the root link in which the
//! child joints of each link are visited in the byte order of their names (urdfdom keeps joints
//! in a `std::map`, and Pinocchio's parser walks `link->child_joints`). Fixed joints are walked
//! through too, so their descendants keep their place in that order.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

use nalgebra::{Matrix3, Vector3};
use solvers::rbd::{
    Frame, Joint, JointFriction, JointKind, Model, ModelBuilder, RigidInertia, Se3, spatial,
};

use super::UrdfError;
use super::parse::{InertialSpec, JointSpec, JointType, OriginSpec, UrdfDoc};

/// Options that change the model a URDF builds into.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildOptions {
    /// Joints frozen at a position (rad or m): they become fixed joints at that position.
    pub locked: BTreeMap<String, f64>,
    /// Gravity in the root link's frame (m/s^2).
    pub gravity: [f64; 3],
    /// Velocity scale of the smooth Coulomb friction `tanh(qdot / eps)` (rad/s or m/s).
    pub coulomb_smoothing: f64,
    /// A point mass carried by a link (`plant.payload`).
    pub payload: Option<Payload>,
}

/// A payload: a point mass at `com` in the frame of `link` (a URDF link, e.g. the tool flange),
/// added to the body that carries the link by the parallel-axis theorem (no inertia of its own
/// about its centre of mass).
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// The link that carries it.
    pub link: String,
    /// Mass (kg), `>= 0`.
    pub mass: f64,
    /// Its position in the link frame (m). Default the link origin.
    #[serde(default)]
    pub com: [f64; 3],
}

impl Payload {
    /// Checks the numbers (the link is checked against the robot when building).
    pub fn validate(&self, file: &std::path::Path) -> Result<(), UrdfError> {
        let bad = |key: &str, message: String| UrdfError::Setting {
            file: file.to_path_buf(),
            key: format!("payload.{key}"),
            message,
        };
        if !(self.mass.is_finite() && self.mass >= 0.0) {
            return Err(bad(
                "mass",
                format!("{} must be a finite mass >= 0 (kg)", self.mass),
            ));
        }
        if !self.com.iter().all(|c| c.is_finite()) {
            return Err(bad("com", "must be three finite numbers (m)".into()));
        }
        Ok(())
    }

    /// The payload as a rigid inertia in its link's frame.
    fn inertia(&self) -> RigidInertia<f64> {
        RigidInertia::from_com(self.mass, Vector3::from(self.com), Matrix3::zeros())
    }
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            locked: BTreeMap::new(),
            gravity: [0.0, 0.0, -9.81],
            coulomb_smoothing: solvers::rbd::DEFAULT_COULOMB_SMOOTHING,
            payload: None,
        }
    }
}

/// A movable joint of the robot, as the URDF gives it (limits kept for opt-in use).
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    /// Joint name (the DoF's name; states `<name>` and `<name>_dot`).
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointType,
    /// `<limit lower>`.
    pub lower: Option<f64>,
    /// `<limit upper>`.
    pub upper: Option<f64>,
    /// `<limit effort>`.
    pub effort: Option<f64>,
    /// `<limit velocity>`.
    pub velocity: Option<f64>,
    /// `<dynamics damping>`.
    pub damping: f64,
    /// `<dynamics friction>`.
    pub friction: f64,
    /// Line of the `<joint>` element.
    pub line: u32,
}

impl UrdfJoint {
    /// `(lower, upper)` when the joint has a usable position range (`lower < upper`; never for
    /// continuous joints; files often write `lower = upper = 0` for "none").
    pub fn position_limits(&self) -> Option<(f64, f64)> {
        match (self.kind, self.lower, self.upper) {
            (JointType::Continuous, _, _) => None,
            (_, Some(lo), Some(hi)) if lo < hi => Some((lo, hi)),
            _ => None,
        }
    }

    /// The effort limit when it is usable (`> 0`; files often write 0 for "none").
    pub fn effort_limit(&self) -> Option<f64> {
        self.effort.filter(|&e| e > 0.0)
    }

    /// Whether the position is an angle.
    pub fn angular(&self) -> bool {
        self.kind != JointType::Prismatic
    }
}

/// A robot read from URDF: the dynamics model and its joints in DoF order.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRobot {
    /// The file it came from.
    pub file: PathBuf,
    /// `<robot name>`.
    pub name: String,
    /// The root link's name.
    pub root: String,
    /// The dynamics model; DoF `i` is `joints[i]`.
    pub model: Model,
    /// The movable (unlocked) joints, in DoF order.
    pub joints: Vec<UrdfJoint>,
}

impl UrdfRobot {
    /// Index of the movable joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

/// Builds the model of a parsed URDF.
pub fn build_robot(doc: &UrdfDoc, opts: &BuildOptions) -> Result<UrdfRobot, UrdfError> {
    let file = || doc.file.clone();
    let tree = Tree::new(doc)?;
    for (name, &value) in &opts.locked {
        match doc.joints.iter().find(|j| &j.name == name) {
            Some(j) if j.kind != JointType::Fixed && value.is_finite() => {}
            Some(j) if j.kind == JointType::Fixed => {
                return Err(UrdfError::Setting {
                    file: file(),
                    key: format!("locked.{name}"),
                    message: "the joint is fixed already".into(),
                });
            }
            Some(_) => {
                return Err(UrdfError::Setting {
                    file: file(),
                    key: format!("locked.{name}"),
                    message: format!("{value} is not a finite position"),
                });
            }
            None => return Err(unknown_joint(doc, "locked", name)),
        }
    }
    let model_err = |source| UrdfError::Model {
        file: file(),
        source,
    };
    if let Some(p) = &opts.payload
        && !doc.links.iter().any(|l| l.name == p.link)
    {
        let links: Vec<&str> = doc.links.iter().map(|l| l.name.as_str()).collect();
        return Err(UrdfError::Setting {
            file: file(),
            key: "payload.link".into(),
            message: format!("no link named {:?} (links: {})", p.link, links.join(", ")),
        });
    }
    let mut builder = ModelBuilder::new().with_gravity(Vector3::from(opts.gravity));
    let mut joints = Vec::new();
    add_link_inertia(&mut builder, &Frame::base(), doc, tree.root, opts).map_err(model_err)?;
    // Depth-first pre-order: pop a joint, attach it, push its child's joints (reversed, so the
    // smallest name comes out first).
    let mut stack: Vec<(usize, Frame)> = tree.children[tree.root]
        .iter()
        .rev()
        .map(|&j| (j, Frame::base()))
        .collect();
    let mut visited = vec![false; doc.joints.len()];
    while let Some((ji, parent)) = stack.pop() {
        visited[ji] = true;
        let spec = &doc.joints[ji];
        let placement = origin_se3(&spec.origin);
        let frame = match (spec.kind, opts.locked.get(&spec.name)) {
            (JointType::Fixed, _) => parent.fixed(&placement),
            (_, Some(&value)) => {
                let j = joint_of(spec, placement);
                parent.fixed(&(placement * j.motion(value)))
            }
            _ => {
                let frame = builder
                    .add_joint(
                        &parent,
                        spec.name.clone(),
                        joint_kind(spec.kind),
                        placement,
                        Vector3::from(spec.axis),
                        JointFriction {
                            damping: spec.damping,
                            coulomb: spec.friction,
                        },
                    )
                    .map_err(model_err)?;
                joints.push(urdf_joint(spec));
                frame
            }
        };
        let child = tree.link_index[spec.child.as_str()];
        add_link_inertia(&mut builder, &frame, doc, child, opts).map_err(model_err)?;
        stack.extend(tree.children[child].iter().rev().map(|&j| (j, frame)));
    }
    // Every link has at most one parent and there is one root, so joints not reached from the
    // root sit on a cycle detached from the tree.
    if let Some(j) = visited.iter().position(|v| !v) {
        return Err(UrdfError::Cycle {
            file: file(),
            joint: doc.joints[j].name.clone(),
        });
    }
    let model = builder
        .build()
        .and_then(|m| m.with_coulomb_smoothing(opts.coulomb_smoothing))
        .map_err(model_err)?;
    Ok(UrdfRobot {
        file: file(),
        name: doc.name.clone(),
        root: doc.links[tree.root].name.clone(),
        model,
        joints,
    })
}

/// The "no movable joint named ..." error, listing the movable joints.
pub(crate) fn unknown_joint(doc: &UrdfDoc, key: &str, name: &str) -> UrdfError {
    let known: Vec<&str> = doc
        .joints
        .iter()
        .filter(|j| j.kind != JointType::Fixed)
        .map(|j| j.name.as_str())
        .collect();
    UrdfError::UnknownJoint {
        file: doc.file.clone(),
        key: key.to_string(),
        joint: name.to_string(),
        known: known.join(", "),
    }
}

/// The link tree: link indices by name, child joints of each link sorted by name, the root.
struct Tree<'a> {
    link_index: HashMap<&'a str, usize>,
    children: Vec<Vec<usize>>,
    root: usize,
}

impl<'a> Tree<'a> {
    fn new(doc: &'a UrdfDoc) -> Result<Self, UrdfError> {
        let file = || doc.file.clone();
        if doc.links.is_empty() {
            return Err(UrdfError::Empty { file: file() });
        }
        let mut link_index = HashMap::new();
        for (i, l) in doc.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(UrdfError::Duplicate {
                    file: file(),
                    line: l.line,
                    element: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_names = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; doc.links.len()];
        let mut children = vec![Vec::new(); doc.links.len()];
        for (ji, j) in doc.joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ji).is_some() {
                return Err(UrdfError::Duplicate {
                    file: file(),
                    line: j.line,
                    element: "joint",
                    name: j.name.clone(),
                });
            }
            if matches!(j.kind, JointType::Floating | JointType::Planar) {
                return Err(UrdfError::UnsupportedJoint {
                    file: file(),
                    line: j.line,
                    joint: j.name.clone(),
                    kind: j.kind.as_str().into(),
                });
            }
            let lookup = |role: &'static str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| UrdfError::UnknownLink {
                        file: file(),
                        line: j.line,
                        joint: j.name.clone(),
                        role,
                        link: link.to_string(),
                    })
            };
            let p = lookup("parent", &j.parent)?;
            let c = lookup("child", &j.child)?;
            if let Some(other) = parent_of[c] {
                return Err(UrdfError::MultipleParents {
                    file: file(),
                    line: j.line,
                    joint: j.name.clone(),
                    link: j.child.clone(),
                    other: doc.joints[other].name.clone(),
                });
            }
            parent_of[c] = Some(ji);
            children[p].push(ji);
        }
        for c in &mut children {
            c.sort_by(|&a, &b| doc.joints[a].name.cmp(&doc.joints[b].name));
        }
        let roots: Vec<usize> = (0..doc.links.len())
            .filter(|&l| parent_of[l].is_none())
            .collect();
        match roots.as_slice() {
            [root] => Ok(Tree {
                link_index,
                children,
                root: *root,
            }),
            [] => Err(UrdfError::Cycle {
                file: file(),
                joint: doc
                    .joints
                    .first()
                    .map(|j| j.name.clone())
                    .unwrap_or_default(),
            }),
            many => Err(UrdfError::MultipleRoots {
                file: file(),
                roots: many
                    .iter()
                    .map(|&l| format!("\"{}\"", doc.links[l].name))
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }
}

fn origin_se3(o: &OriginSpec) -> Se3<f64> {
    Se3::from_rpy_xyz(o.rpy, o.xyz)
}

fn joint_kind(t: JointType) -> JointKind {
    match t {
        JointType::Prismatic => JointKind::Prismatic,
        _ => JointKind::Revolute,
    }
}

/// A stand-alone [`Joint`] for a joint spec (used to place locked joints).
fn joint_of(spec: &JointSpec, placement: Se3<f64>) -> Joint {
    let axis = Vector3::from(spec.axis);
    let norm = axis.norm();
    Joint {
        name: spec.name.clone(),
        kind: joint_kind(spec.kind),
        axis: if norm > 0.0 {
            axis / norm
        } else {
            Vector3::x()
        },
        placement,
        parent: None,
        friction: JointFriction::default(),
    }
}

fn urdf_joint(spec: &JointSpec) -> UrdfJoint {
    let limit = spec.limit.unwrap_or_default();
    UrdfJoint {
        name: spec.name.clone(),
        kind: spec.kind,
        lower: limit.lower,
        upper: limit.upper,
        effort: limit.effort,
        velocity: limit.velocity,
        damping: spec.damping,
        friction: spec.friction,
        line: spec.line,
    }
}

/// Adds a link's `<inertial>` (if any) at `frame`: mass at the `<origin>`, inertia tensor
/// rotated into the link frame (`R I R^T`), as Pinocchio reads it; and the payload, when this
/// link carries it.
fn add_link_inertia(
    builder: &mut ModelBuilder,
    frame: &Frame,
    doc: &UrdfDoc,
    link: usize,
    opts: &BuildOptions,
) -> Result<(), solvers::rbd::RbdError> {
    if let Some(p) = &opts.payload
        && p.link == doc.links[link].name
        && p.mass > 0.0
    {
        builder.add_inertia(frame, &p.inertia())?;
    }
    let Some(InertialSpec {
        origin,
        mass,
        inertia: [ixx, ixy, ixz, iyy, iyz, izz],
    }) = doc.links[link].inertial
    else {
        return Ok(());
    };
    let r = spatial::rpy_matrix(origin.rpy);
    let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let inertia = RigidInertia::from_com(mass, Vector3::from(origin.xyz), r * i * r.transpose());
    builder.add_inertia(frame, &inertia)
}
