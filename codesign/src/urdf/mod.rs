//! Robots from URDF: parse a file ([`UrdfDoc`], the file format) and build the rigid-body
//! model ([`UrdfRobot`], the working model) that [`crate::plant::UrdfPlant`] simulates and
//! linearises.
//!
//! Supported: revolute, continuous and prismatic joints (one DoF each), fixed joints (merged
//! into the parent body), serial chains and trees, `<dynamics damping friction>` (viscous and
//! smooth Coulomb joint friction), `<limit lower upper effort velocity>` (kept for opt-in use).
//! Visuals, collisions and meshes are not read: files with missing meshes load. Floating and
//! planar joints (the base is fixed), malformed XML, unknown links, several parents, several
//! roots and cycles are [`UrdfError`]s naming the file, the line, the element and the joint;
//! the loader does not panic on any input. `<mimic>` joints are read as independent joints
//! (Pinocchio's default).
//!
//! DoF order is Pinocchio's (see [`build`]); states are the joint positions, then the
//! velocities, named `<joint>` and `<joint>_dot`.

pub mod build;
pub mod parse;

use std::path::{Path, PathBuf};

pub use build::{BuildOptions, Payload, UrdfJoint, UrdfRobot, build_robot};
pub use parse::{JointSpec, JointType, LinkSpec, UrdfDoc};

/// Errors reading a URDF file or resolving names against it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The file cannot be read.
    #[error("{}: cannot read: {message}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The system's message.
        message: String,
    },
    /// The file is not well-formed XML.
    #[error("{}: malformed XML: {message}", file.display())]
    Xml {
        /// The file.
        file: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// An element is missing a required part or has a bad value.
    #[error("{}:{line}: {element}: {message}", file.display())]
    Element {
        /// The file.
        file: PathBuf,
        /// Line of the element.
        line: u32,
        /// The element, e.g. `<joint name="elbow"> <origin>`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A floating or planar joint.
    #[error(
        "{}:{line}: <joint name=\"{joint}\">: joint type \"{kind}\" is not supported \
         (revolute, continuous, prismatic and fixed are; the base is fixed)",
        file.display()
    )]
    UnsupportedJoint {
        /// The file.
        file: PathBuf,
        /// Line of the joint.
        line: u32,
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A joint's parent or child names no link.
    #[error("{}:{line}: <joint name=\"{joint}\"> <{role}>: no <link name=\"{link}\">", file.display())]
    UnknownLink {
        /// The file.
        file: PathBuf,
        /// Line of the joint.
        line: u32,
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// Two links or two joints with one name.
    #[error("{}:{line}: a second <{element} name=\"{name}\">", file.display())]
    Duplicate {
        /// The file.
        file: PathBuf,
        /// Line of the second element.
        line: u32,
        /// `link` or `joint`.
        element: &'static str,
        /// The name.
        name: String,
    },
    /// A link is the child of two joints.
    #[error(
        "{}:{line}: <joint name=\"{joint}\">: link \"{link}\" is already the child of joint \"{other}\"",
        file.display()
    )]
    MultipleParents {
        /// The file.
        file: PathBuf,
        /// Line of the joint.
        line: u32,
        /// The joint.
        joint: String,
        /// The link.
        link: String,
        /// The joint that claimed the link first.
        other: String,
    },
    /// The joints form a cycle.
    #[error("{}: the joints form a cycle (through <joint name=\"{joint}\">)", file.display())]
    Cycle {
        /// The file.
        file: PathBuf,
        /// A joint on the cycle.
        joint: String,
    },
    /// More than one link has no parent.
    #[error("{}: more than one root link ({roots}): a URDF is one tree", file.display())]
    MultipleRoots {
        /// The file.
        file: PathBuf,
        /// The root links.
        roots: String,
    },
    /// No links at all.
    #[error("{}: <robot> has no <link>", file.display())]
    Empty {
        /// The file.
        file: PathBuf,
    },
    /// A setting names a joint the robot does not have (or that is fixed).
    #[error("{}: {key}: no movable joint named \"{joint}\" (movable joints: {known})", file.display())]
    UnknownJoint {
        /// The file.
        file: PathBuf,
        /// The setting, e.g. `operating_point`.
        key: String,
        /// The name given.
        joint: String,
        /// The movable joints.
        known: String,
    },
    /// A setting has a bad value.
    #[error("{}: {key}: {message}", file.display())]
    Setting {
        /// The file.
        file: PathBuf,
        /// The setting, e.g. `locked.elbow_joint`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The dynamics model rejected the robot (zero axis, singular mass matrix, ...).
    #[error("{}: {source}", file.display())]
    Model {
        /// The file.
        file: PathBuf,
        /// The model's error.
        #[source]
        source: solvers::rbd::RbdError,
    },
}

/// Reads a URDF file and builds its model.
pub fn load(path: &Path, opts: &BuildOptions) -> Result<UrdfRobot, UrdfError> {
    build_robot(&UrdfDoc::read(path)?, opts)
}
