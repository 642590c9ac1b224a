//! URDF parser and tree builder on small inline documents: joint order, merging, ignored
//! elements, locking, and typed errors naming the file, line, element and joint (the vendored
//! robots are tested against Pinocchio in `urdf_pinocchio.rs`).

use std::path::Path;

use codesign::urdf::{BuildOptions, UrdfDoc, UrdfError, UrdfRobot, build_robot};

fn parse(text: &str) -> Result<UrdfRobot, UrdfError> {
    build_robot(
        &UrdfDoc::parse(text, Path::new("t.urdf"))?,
        &BuildOptions::default(),
    )
}

const LINK: &str =
    r#"<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>"#;

fn chain(joints: &[(&str, &str, &str, &str)]) -> String {
    let mut links: Vec<&str> = vec![];
    for (_, _, p, c) in joints {
        for l in [p, c] {
            if !links.contains(l) {
                links.push(l);
            }
        }
    }
    let mut s = String::from("<robot name=\"r\">\n");
    for l in links {
        s += &format!("<link name=\"{l}\">{LINK}</link>\n");
    }
    for (n, t, p, c) in joints {
        s += &format!(
            "<joint name=\"{n}\" type=\"{t}\"><parent link=\"{p}\"/><child link=\"{c}\"/><axis xyz=\"0 0 1\"/></joint>\n"
        );
    }
    s + "</robot>\n"
}

#[test]
fn tree_order_is_depth_first_by_joint_name() {
    // base -> {b (via "j_b"), a (via "j_a")}; a -> c via fixed "f", c -> d via "j_d".
    let text = chain(&[
        ("j_b", "revolute", "base", "b"),
        ("j_a", "continuous", "base", "a"),
        ("f", "fixed", "a", "c"),
        ("j_d", "prismatic", "c", "d"),
    ]);
    let r = parse(&text).unwrap();
    let names: Vec<&str> = r.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j_a", "j_d", "j_b"]);
    assert_eq!(r.model.joints()[1].parent, Some(0));
    assert_eq!(r.model.joints()[2].parent, None);
    assert_eq!(r.root, "base");
    // Link c merged into a: body 0 carries 2 kg.
    assert!((r.model.inertias()[0].mass - 2.0).abs() < 1e-15);
}

#[test]
fn missing_meshes_and_unknown_elements_are_ignored() {
    let text = r#"<?xml version="1.0"?>
<robot name="m">
  <material name="x"><color rgba="1 0 0 1"/></material>
  <link name="base"/>
  <link name="arm">
    <visual><geometry><mesh filename="package://nowhere/arm.stl"/></geometry></visual>
    <collision><geometry><mesh filename="/does/not/exist.dae"/></geometry></collision>
    <inertial><origin xyz="0 0 0.5" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
    <dynamics damping="0.2" friction="0.1"/>
  </joint>
  <transmission name="t"><joint name="shoulder"/></transmission>
  <gazebo reference="arm"/>
</robot>"#;
    let r = parse(text).unwrap();
    assert_eq!(r.joints.len(), 1);
    let j = &r.joints[0];
    assert_eq!(j.position_limits(), Some((-1.0, 1.0)));
    assert_eq!(j.effort_limit(), Some(10.0));
    assert_eq!(r.model.joints()[0].friction.damping, 0.2);
    assert_eq!(r.model.joints()[0].friction.coulomb, 0.1);
}

fn err(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn errors_name_file_line_element_and_joint() {
    let floating = chain(&[("free", "floating", "base", "b")]);
    let e = err(&floating);
    assert!(
        e.starts_with("t.urdf:") && e.contains("\"free\"") && e.contains("floating"),
        "{e}"
    );
    let planar = chain(&[("p", "planar", "base", "b")]);
    assert!(err(&planar).contains("planar"));
    let unknown = chain(&[("j", "revolute", "base", "b")])
        .replace("<child link=\"b\"/>", "<child link=\"nope\"/>");
    let e = err(&unknown);
    assert!(
        e.contains("<joint name=\"j\">") && e.contains("nope"),
        "{e}"
    );
    let e = err("<robot name=\"r\"><link name=\"a\"></robot>");
    assert!(e.contains("t.urdf") && e.contains("malformed XML"), "{e}");
    let bad_origin = chain(&[("j", "revolute", "base", "b")])
        .replace("<axis xyz=\"0 0 1\"/>", "<origin xyz=\"0 0\"/>");
    let e = err(&bad_origin);
    assert!(
        e.contains("t.urdf:") && e.contains("<joint name=\"j\"> <origin>") && e.contains("xyz"),
        "{e}"
    );
    let e = err(&chain(&[("j", "weird", "base", "b")]));
    assert!(e.contains("unknown joint type \"weird\""), "{e}");
    let e = err(&chain(&[
        ("j", "revolute", "a", "b"),
        ("k", "revolute", "b", "a"),
    ]));
    assert!(e.contains("cycle") || e.contains("root"), "{e}");
    // A cycle detached from the tree.
    let e = err(&chain(&[
        ("j", "revolute", "base", "b"),
        ("k", "revolute", "c", "d"),
        ("l", "revolute", "d", "c"),
    ]));
    assert!(
        e.contains("more than one root") || e.contains("cycle"),
        "{e}"
    );
    let e = err(&chain(&[
        ("j", "revolute", "a", "b"),
        ("k", "revolute", "c", "b"),
    ]));
    assert!(e.contains("already the child of joint \"j\""), "{e}");
    let e = err(&chain(&[
        ("j", "revolute", "a", "b"),
        ("j", "revolute", "b", "c"),
    ]));
    assert!(e.contains("a second <joint name=\"j\">"), "{e}");
    let e = err("<notarobot/>");
    assert!(e.contains("<robot>"), "{e}");
    let e = err(&chain(&[("j", "revolute", "base", "b")])
        .replace("axis xyz=\"0 0 1\"", "axis xyz=\"0 0 0\""));
    assert!(e.contains("axis"), "{e}");
}

#[test]
fn locked_joints_become_fixed_at_their_position() {
    let text = chain(&[
        ("j1", "revolute", "base", "b"),
        ("j2", "revolute", "b", "c"),
    ]);
    let doc = UrdfDoc::parse(&text, Path::new("t.urdf")).unwrap();
    let mut opts = BuildOptions::default();
    opts.locked.insert("j1".into(), 0.5);
    let r = build_robot(&doc, &opts).unwrap();
    assert_eq!(r.joints.len(), 1);
    assert_eq!(r.joints[0].name, "j2");
    opts.locked.insert("zz".into(), 0.0);
    let e = build_robot(&doc, &opts).unwrap_err().to_string();
    assert!(
        e.contains("locked") && e.contains("\"zz\"") && e.contains("j1, j2"),
        "{e}"
    );
}

#[test]
fn arbitrary_bytes_never_panic() {
    // A cheap fuzz: truncations and byte flips of a valid file all return (Ok or Err).
    let text = chain(&[
        ("j1", "revolute", "base", "b"),
        ("j2", "prismatic", "b", "c"),
    ]);
    let bytes = text.as_bytes();
    for cut in (0..bytes.len()).step_by(7) {
        let _ = parse(&String::from_utf8_lossy(&bytes[..cut]));
    }
    let mut state = 12345u64;
    for _ in 0..300 {
        let mut b = bytes.to_vec();
        for _ in 0..3 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let i = (state >> 33) as usize % b.len();
            b[i] = (state >> 16) as u8;
        }
        let _ = parse(&String::from_utf8_lossy(&b));
    }
}
