//! Reading a URDF file into its spec structs ([`UrdfDoc`]), with the line of every element
//! kept for messages. Only what dynamics needs is read: links' `<inertial>`, joints' type,
//! `<origin>`, `<parent>`, `<child>`, `<axis>`, `<limit>`, `<dynamics>` and `<mimic>`.
//! Visuals, collisions, meshes, materials, transmissions and plugins are ignored, so a file
//! whose meshes are missing loads.

use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::UrdfError;

/// `<origin xyz rpy>` (both default to zeros).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OriginSpec {
    /// Translation (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad), fixed axes x-y-z.
    pub rpy: [f64; 3],
}

/// A link's `<inertial>`: mass, centre of mass frame, inertia tensor at the centre of mass in
/// that frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InertialSpec {
    /// `<origin>`: the centre-of-mass frame in the link frame.
    pub origin: OriginSpec,
    /// `<mass value>` (kg).
    pub mass: f64,
    /// `ixx ixy ixz iyy iyz izz` (kg m^2).
    pub inertia: [f64; 6],
}

/// A `<link>`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSpec {
    /// `name`.
    pub name: String,
    /// `<inertial>`, if present.
    pub inertial: Option<InertialSpec>,
    /// Line of the element.
    pub line: u32,
}

/// URDF joint types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// `revolute`: rotation with limits.
    Revolute,
    /// `continuous`: rotation without limits.
    Continuous,
    /// `prismatic`: translation.
    Prismatic,
    /// `fixed`: rigid.
    Fixed,
    /// `floating`: 6 DoF (not supported for a fixed-base model).
    Floating,
    /// `planar`: 3 DoF (not supported).
    Planar,
}

impl JointType {
    /// The name as written in URDF.
    pub fn as_str(&self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
            JointType::Floating => "floating",
            JointType::Planar => "planar",
        }
    }
}

/// `<limit lower upper effort velocity>` (each optional here).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitSpec {
    /// Lower position limit (rad or m).
    pub lower: Option<f64>,
    /// Upper position limit (rad or m).
    pub upper: Option<f64>,
    /// Largest effort (N m or N).
    pub effort: Option<f64>,
    /// Largest speed (rad/s or m/s).
    pub velocity: Option<f64>,
}

/// A `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// `name`.
    pub name: String,
    /// `type`.
    pub kind: JointType,
    /// `<parent link>`.
    pub parent: String,
    /// `<child link>`.
    pub child: String,
    /// `<origin>`: the joint frame in the parent link frame.
    pub origin: OriginSpec,
    /// `<axis xyz>` in the joint frame (default `1 0 0`).
    pub axis: [f64; 3],
    /// `<limit>`, if present.
    pub limit: Option<LimitSpec>,
    /// `<dynamics damping>` (default 0).
    pub damping: f64,
    /// `<dynamics friction>` (default 0).
    pub friction: f64,
    /// `<mimic joint>`, if present (read, and treated as an independent joint as Pinocchio
    /// does by default).
    pub mimic: Option<String>,
    /// Line of the element.
    pub line: u32,
}

/// A parsed URDF document: the file format, before any tree is built.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfDoc {
    /// Where it was read from (for messages).
    pub file: PathBuf,
    /// `<robot name>`.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<LinkSpec>,
    /// Joints, in file order.
    pub joints: Vec<JointSpec>,
}

impl UrdfDoc {
    /// Reads and parses a URDF file.
    pub fn read(path: &Path) -> Result<UrdfDoc, UrdfError> {
        let text =
            crate::input::read_to_string(path, crate::input::MAX_TEXT_BYTES).map_err(|e| {
                UrdfError::Io {
                    file: path.to_path_buf(),
                    message: e.to_string(),
                }
            })?;
        UrdfDoc::parse(&text, path)
    }

    /// Parses URDF text; `file` names it in messages.
    pub fn parse(text: &str, file: &Path) -> Result<UrdfDoc, UrdfError> {
        let doc = Document::parse(text).map_err(|e| UrdfError::Xml {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        let cx = Cx { doc: &doc, file };
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(cx.err(root, "the root element must be <robot>".into()));
        }
        let mut links = Vec::new();
        let mut joints = Vec::new();
        for node in root.children().filter(Node::is_element) {
            match node.tag_name().name() {
                "link" => links.push(cx.link(node)?),
                "joint" => joints.push(cx.joint(node)?),
                _ => {}
            }
        }
        Ok(UrdfDoc {
            file: file.to_path_buf(),
            name: root.attribute("name").unwrap_or("").to_string(),
            links,
            joints,
        })
    }
}

/// Parsing context: the document (for line numbers) and the file name.
struct Cx<'a, 'input> {
    doc: &'a Document<'input>,
    file: &'a Path,
}

impl Cx<'_, '_> {
    fn line(&self, node: Node<'_, '_>) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    /// `<tag name="...">` of the element or its nearest named ancestor, for messages.
    fn describe(&self, node: Node<'_, '_>) -> String {
        let mut parts = Vec::new();
        let mut cur = Some(node);
        while let Some(n) = cur {
            if !n.is_element() || n.tag_name().name() == "robot" {
                break;
            }
            match n.attribute("name") {
                Some(name) if n.tag_name().name() == "link" || n.tag_name().name() == "joint" => {
                    parts.push(format!("<{} name=\"{name}\">", n.tag_name().name()));
                    break;
                }
                _ => parts.push(format!("<{}>", n.tag_name().name())),
            }
            cur = n.parent();
        }
        parts.reverse();
        parts.join(" ")
    }

    fn err(&self, node: Node<'_, '_>, message: String) -> UrdfError {
        UrdfError::Element {
            file: self.file.to_path_buf(),
            line: self.line(node),
            element: self.describe(node),
            message,
        }
    }

    fn child<'n, 'i>(&self, node: Node<'n, 'i>, tag: &str) -> Option<Node<'n, 'i>> {
        node.children()
            .find(|c| c.is_element() && c.tag_name().name() == tag)
    }

    fn name(&self, node: Node<'_, '_>) -> Result<String, UrdfError> {
        match node.attribute("name") {
            Some(n) if !n.trim().is_empty() => Ok(n.to_string()),
            _ => Err(self.err(node, "missing attribute name".into())),
        }
    }

    fn number(&self, node: Node<'_, '_>, attr: &str) -> Result<Option<f64>, UrdfError> {
        let Some(text) = node.attribute(attr) else {
            return Ok(None);
        };
        match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(self.err(node, format!("{attr}=\"{text}\" is not a finite number"))),
        }
    }

    fn triple(&self, node: Node<'_, '_>, attr: &str) -> Result<Option<[f64; 3]>, UrdfError> {
        let Some(text) = node.attribute(attr) else {
            return Ok(None);
        };
        let vals: Vec<Option<f64>> = text
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        match vals.as_slice() {
            [Some(a), Some(b), Some(c)] => Ok(Some([*a, *b, *c])),
            _ => Err(self.err(
                node,
                format!("{attr}=\"{text}\" must be three finite numbers"),
            )),
        }
    }

    fn origin(&self, parent: Node<'_, '_>) -> Result<OriginSpec, UrdfError> {
        let Some(o) = self.child(parent, "origin") else {
            return Ok(OriginSpec::default());
        };
        Ok(OriginSpec {
            xyz: self.triple(o, "xyz")?.unwrap_or_default(),
            rpy: self.triple(o, "rpy")?.unwrap_or_default(),
        })
    }

    fn link(&self, node: Node<'_, '_>) -> Result<LinkSpec, UrdfError> {
        let name = self.name(node)?;
        let inertial = match self.child(node, "inertial") {
            None => None,
            Some(inr) => {
                let mass = match self.child(inr, "mass") {
                    Some(m) => self.number(m, "value")?.unwrap_or(0.0),
                    None => 0.0,
                };
                if mass < 0.0 {
                    return Err(self.err(inr, format!("mass {mass} is negative")));
                }
                let mut inertia = [0.0; 6];
                if let Some(i) = self.child(inr, "inertia") {
                    for (k, attr) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
                        .iter()
                        .enumerate()
                    {
                        inertia[k] = self.number(i, attr)?.unwrap_or(0.0);
                    }
                }
                Some(InertialSpec {
                    origin: self.origin(inr)?,
                    mass,
                    inertia,
                })
            }
        };
        Ok(LinkSpec {
            name,
            inertial,
            line: self.line(node),
        })
    }

    fn link_ref(&self, joint: Node<'_, '_>, tag: &str) -> Result<String, UrdfError> {
        let Some(n) = self.child(joint, tag) else {
            return Err(self.err(joint, format!("missing <{tag} link=\"...\">")));
        };
        match n.attribute("link") {
            Some(l) if !l.trim().is_empty() => Ok(l.to_string()),
            _ => Err(self.err(n, "missing attribute link".into())),
        }
    }

    fn joint(&self, node: Node<'_, '_>) -> Result<JointSpec, UrdfError> {
        let name = self.name(node)?;
        let kind = match node.attribute("type") {
            Some("revolute") => JointType::Revolute,
            Some("continuous") => JointType::Continuous,
            Some("prismatic") => JointType::Prismatic,
            Some("fixed") => JointType::Fixed,
            Some("floating") => JointType::Floating,
            Some("planar") => JointType::Planar,
            Some(other) => {
                return Err(self.err(node, format!("unknown joint type \"{other}\"")));
            }
            None => return Err(self.err(node, "missing attribute type".into())),
        };
        let axis = match self.child(node, "axis") {
            Some(a) => self.triple(a, "xyz")?.unwrap_or([1.0, 0.0, 0.0]),
            None => [1.0, 0.0, 0.0],
        };
        let limit = match self.child(node, "limit") {
            None => None,
            Some(l) => Some(LimitSpec {
                lower: self.number(l, "lower")?,
                upper: self.number(l, "upper")?,
                effort: self.number(l, "effort")?,
                velocity: self.number(l, "velocity")?,
            }),
        };
        let (mut damping, mut friction) = (0.0, 0.0);
        if let Some(d) = self.child(node, "dynamics") {
            damping = self.number(d, "damping")?.unwrap_or(0.0);
            friction = self.number(d, "friction")?.unwrap_or(0.0);
            if damping < 0.0 || friction < 0.0 {
                return Err(self.err(d, "damping and friction must be >= 0".into()));
            }
        }
        let mimic = self
            .child(node, "mimic")
            .and_then(|m| m.attribute("joint"))
            .map(str::to_string);
        Ok(JointSpec {
            parent: self.link_ref(node, "parent")?,
            child: self.link_ref(node, "child")?,
            origin: self.origin(node)?,
            name,
            kind,
            axis,
            limit,
            damping,
            friction,
            mimic,
            line: self.line(node),
        })
    }
}
