//! The UR5's kinematic and inertial parameters, copied from `ur5_robot.urdf`
//! (example-robot-data, BSD; `problems/robots/ur5/`), as a reference model for tests and benches
//! that cannot read URDF (`solvers` knows nothing about it).

use nalgebra::{Matrix3, Vector3};
use solvers::rbd::{Frame, JointFriction, JointKind, Model, ModelBuilder, RigidInertia, Se3};

/// `(name, origin xyz, origin pitch, axis, mass, com z, ixx = iyy, izz)` per joint and link.
type Tuple = (&'static str, [f64; 3], f64, [f64; 3], f64, f64, f64, f64);

const UR5: [Tuple; 6] = [
    (
        "shoulder_pan_joint",
        [0.0, 0.0, 0.089159],
        0.0,
        [0.0, 0.0, 1.0],
        3.7,
        0.0,
        0.010267495893,
        0.00666,
    ),
    (
        "shoulder_lift_joint",
        [0.0, 0.13585, 0.0],
        std::f64::consts::FRAC_PI_2,
        [0.0, 1.0, 0.0],
        8.393,
        0.28,
        0.22689067591,
        0.0151074,
    ),
    (
        "elbow_joint",
        [0.0, -0.1197, 0.425],
        0.0,
        [0.0, 1.0, 0.0],
        2.275,
        0.25,
        0.049443313556,
        0.004095,
    ),
    (
        "wrist_1_joint",
        [0.0, 0.0, 0.39225],
        std::f64::consts::FRAC_PI_2,
        [0.0, 1.0, 0.0],
        1.219,
        0.0,
        0.111172755531,
        0.21942,
    ),
    (
        "wrist_2_joint",
        [0.0, 0.093, 0.0],
        0.0,
        [0.0, 0.0, 1.0],
        1.219,
        0.0,
        0.111172755531,
        0.21942,
    ),
    (
        "wrist_3_joint",
        [0.0, 0.0, 0.09465],
        0.0,
        [0.0, 1.0, 0.0],
        0.1879,
        0.0,
        0.0171364731454,
        0.033822,
    ),
];

/// The UR5 as a [`Model`] (6 revolute joints, gravity `-9.81 z`).
pub fn ur5() -> Model {
    let mut b = ModelBuilder::new();
    let mut parent = Frame::base();
    for (name, xyz, pitch, axis, mass, com_z, ixx, izz) in UR5 {
        let placement = Se3::from_rpy_xyz([0.0, pitch, 0.0], xyz);
        let f = b
            .add_joint(
                &parent,
                name,
                JointKind::Revolute,
                placement,
                Vector3::from(axis),
                JointFriction::default(),
            )
            .expect("valid joint");
        let ic = Matrix3::from_diagonal(&Vector3::new(ixx, ixx, izz));
        b.add_inertia(
            &f,
            &RigidInertia::from_com(mass, Vector3::new(0.0, 0.0, com_z), ic),
        )
        .expect("valid inertia");
        parent = f;
    }
    b.build().expect("valid model")
}
