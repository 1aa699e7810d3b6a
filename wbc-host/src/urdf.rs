//! URDF files into the kernel's rigid-body chain (model stage, host side), with the
//! [`urdf_rs`] crate as the parser.
//!
//! [`load_str`] / [`load_file`] take the serial chain from the root link (the one link that is
//! no joint's child) to a named tip link:
//!
//! * `revolute` and `continuous` joints on the chain become revolute joints, `prismatic` ones
//!   prismatic; `fixed` joints are merged: their origins compose into the next movable joint's
//!   origin (or into the tip frame), and their child links' inertia joins the body they are
//!   fixed to;
//! * every link that hangs off the chain (a gripper's fingers, a sensor; whatever its joints'
//!   types, mimic joints included) is locked at zero and its inertia merged into the chain body
//!   it hangs from; links fixed to the root are part of the fixed base and carry no dynamics;
//! * each link's `<inertial>` (rotated frames and off-diagonal inertia included) is carried
//!   into the body's frame by the parallel-axis theorem; visual, collision and
//!   `<transmission>` elements, `package://` mesh paths and materials are read and ignored;
//! * gravity is 9.81 m/s^2 along `-z` of the root link; joint position, velocity and effort
//!   limits are read (a continuous joint has no position limit).
//!
//! Refused, with a message naming the element: a file that is not URDF, no or several root
//! links, a link with two parents, a missing tip link, a floating, planar or spherical joint
//! on the chain, a mimic joint on the chain, no movable joint between root and tip, and
//! anything [`Chain::new`] refuses (a zero axis, a negative mass or inertia).

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use wbc_kernel::chain::{Body, Chain, ChainError, Frame, Joint, JointKind, ModelSettings};

/// Gravity of a loaded chain: 9.81 m/s^2 along `-z` of the root link.
pub const URDF_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Why a URDF file could not be turned into a chain. The `Display` text names the element.
#[derive(Clone, Debug, PartialEq)]
pub enum UrdfError {
    /// The file could not be read.
    Io(String),
    /// The text is not a URDF document the parser accepts.
    Parse(String),
    /// No link, or several, is no joint's child.
    Root(Vec<String>),
    /// A link is the child of two joints.
    TwoParents(String),
    /// A joint names a link that is not in the file.
    UnknownLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
    },
    /// The tip link is not in the file.
    MissingTip(String),
    /// A joint on the chain is of a type the chain cannot carry.
    JointType {
        /// The joint.
        joint: String,
        /// Its type as the file spells it.
        kind: String,
    },
    /// A mimic joint on the chain (its position would not be a free coordinate).
    MimicOnChain(String),
    /// No movable joint between root and tip.
    NoJoints(String),
    /// The chain refuses an element: the joint, link or tip it names, and why.
    Invalid {
        /// The element, e.g. `joint 'panda_joint3'` or `link 'panda_link5'`.
        element: String,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "cannot read the file: {e}"),
            Self::Parse(e) => write!(f, "not a URDF document: {e}"),
            Self::Root(r) if r.is_empty() => {
                write!(f, "no root link: every link is some joint's child")
            }
            Self::Root(r) => write!(f, "several root links: {}", r.join(", ")),
            Self::TwoParents(l) => write!(f, "link '{l}' is the child of two joints"),
            Self::UnknownLink { joint, link } => {
                write!(f, "joint '{joint}' names link '{link}', which is not in the file")
            }
            Self::MissingTip(t) => write!(f, "tip link '{t}' is not in the file"),
            Self::JointType { joint, kind } => write!(
                f,
                "joint '{joint}' on the chain is {kind}: only revolute, continuous, prismatic \
                 and fixed joints can be on a fixed-base chain"
            ),
            Self::MimicOnChain(j) => write!(
                f,
                "joint '{j}' on the chain mimics another joint: its position is not a free coordinate"
            ),
            Self::NoJoints(t) => write!(f, "no movable joint between the root and tip link '{t}'"),
            Self::Invalid { element, reason } => write!(f, "{element}: {reason}"),
        }
    }
}

impl std::error::Error for UrdfError {}

/// Position, velocity and effort limits of a movable joint, as the file gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Upper position limit; `+inf` for a continuous joint.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// Effort limit (N m or N).
    pub effort: f64,
}

/// A chain read from a URDF file: the kernel's description with names and limits, of runtime
/// length (the kernel's [`Chain`] takes its length at compile time: [`UrdfChain::chain`]).
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfChain {
    /// The robot's name.
    pub robot: String,
    /// The movable joints from root to tip.
    pub joint_names: Vec<String>,
    /// The kernel joints, in the same order.
    pub joints: Vec<Joint<f64>>,
    /// The body each joint moves, with every link fixed to it or hanging off it merged in.
    pub bodies: Vec<Body<f64>>,
    /// The tip link's frame on the last body.
    pub tip: Frame<f64>,
    /// Gravity in root coordinates ([`URDF_GRAVITY`]).
    pub gravity: [f64; 3],
    /// The joints' limits, in the same order.
    pub limits: Vec<JointLimits>,
}

impl UrdfChain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The kernel chain; `None` when `N` is not [`UrdfChain::dof`]. (The description was
    /// checked when loaded.)
    pub fn chain<const N: usize>(&self) -> Option<Chain<f64, N>> {
        let joints: [Joint<f64>; N] = self.joints.clone().try_into().ok()?;
        let bodies: [Body<f64>; N] = self.bodies.clone().try_into().ok()?;
        Chain::new(
            &joints,
            &bodies,
            &self.tip,
            self.gravity,
            &ModelSettings::default(),
        )
        .ok()
    }
}

/// A rigid transform as rotation and translation.
#[derive(Clone, Copy, Debug)]
struct Tf {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Tf {
    fn identity() -> Self {
        Self {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }
    fn from_pose(p: &urdf_rs::Pose) -> Self {
        let f = Frame::from_xyz_rpy(p.xyz.0, p.rpy.0);
        Self {
            r: Matrix3::from_fn(|i, j| f.rotation[i][j]),
            p: Vector3::from(f.translation),
        }
    }
    fn then(&self, o: &Tf) -> Tf {
        Tf {
            r: self.r * o.r,
            p: self.p + self.r * o.p,
        }
    }
    fn frame(&self) -> Frame<f64> {
        Frame {
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| self.r[(i, j)])),
            translation: [self.p[0], self.p[1], self.p[2]],
        }
    }
}

/// Mass, first moment and rotational inertia about the body's origin, summed over links.
#[derive(Clone, Copy, Debug)]
struct Lump {
    m: f64,
    h: Vector3<f64>,
    io: Matrix3<f64>,
}

impl Lump {
    fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vector3::zeros(),
            io: Matrix3::zeros(),
        }
    }
    /// Adds a link's `<inertial>`, the link's frame being `tf` in the body's.
    fn add(&mut self, inertial: &urdf_rs::Inertial, tf: &Tf) {
        let i = &inertial.inertia;
        let ic = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let at = tf.then(&Tf::from_pose(&inertial.origin));
        let m = inertial.mass.value;
        let c = at.p;
        let cx = c.cross_matrix();
        self.m += m;
        self.h += c * m;
        self.io += at.r * ic * at.r.transpose() - cx * cx * m;
    }
    fn body(&self) -> Body<f64> {
        let c = if self.m > 0.0 {
            self.h / self.m
        } else {
            Vector3::zeros()
        };
        let cx = c.cross_matrix();
        let ic = self.io + cx * cx * self.m;
        Body {
            mass: self.m,
            com: [c[0], c[1], c[2]],
            inertia: [
                ic[(0, 0)],
                ic[(1, 1)],
                ic[(2, 2)],
                0.5 * (ic[(0, 1)] + ic[(1, 0)]),
                0.5 * (ic[(0, 2)] + ic[(2, 0)]),
                0.5 * (ic[(1, 2)] + ic[(2, 1)]),
            ],
        }
    }
}

fn kind_name(k: &urdf_rs::JointType) -> &'static str {
    match k {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

/// Reads `path` and loads the chain from its root to `tip` (see the module docs).
pub fn load_file(path: &Path, tip: &str) -> Result<UrdfChain, UrdfError> {
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Io(e.to_string()))?;
    load_str(&text, tip)
}

/// Loads the chain from the root link to `tip` out of URDF text (see the module docs).
pub fn load_str(text: &str, tip: &str) -> Result<UrdfChain, UrdfError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))?;
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut parent: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in &robot.joints {
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(UrdfError::UnknownLink {
                    joint: j.name.clone(),
                    link: l.clone(),
                });
            }
        }
        if parent.insert(j.child.link.as_str(), j).is_some() {
            return Err(UrdfError::TwoParents(j.child.link.clone()));
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent.contains_key(l))
        .collect();
    let [root] = roots.as_slice() else {
        return Err(UrdfError::Root(
            roots.iter().map(|s| s.to_string()).collect(),
        ));
    };
    if !links.contains_key(tip) {
        return Err(UrdfError::MissingTip(tip.to_string()));
    }
    // The chain's joints, root to tip (a link has one parent, so this walk ends at the root;
    // its length is bounded by the number of joints, which also rules out a cycle).
    let mut path: Vec<&urdf_rs::Joint> = vec![];
    let mut at = tip;
    while let Some(j) = parent.get(at) {
        if path.len() > robot.joints.len() {
            return Err(UrdfError::Root(vec![]));
        }
        path.push(j);
        at = j.parent.link.as_str();
    }
    path.reverse();
    // Chain body of each link on the path (None: the base) and the link's frame in it.
    let mut joint_names = vec![];
    let mut joints = vec![];
    let mut limits = vec![];
    let mut on_path: HashMap<&str, usize> = HashMap::new();
    let mut acc = Tf::identity();
    for j in &path {
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Some(JointKind::Revolute)
            }
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            urdf_rs::JointType::Fixed => None,
            _ => {
                return Err(UrdfError::JointType {
                    joint: j.name.clone(),
                    kind: kind_name(&j.joint_type).into(),
                })
            }
        };
        let origin = acc.then(&Tf::from_pose(&j.origin));
        match kind {
            None => acc = origin,
            Some(kind) => {
                if j.mimic.is_some() {
                    return Err(UrdfError::MimicOnChain(j.name.clone()));
                }
                on_path.insert(j.name.as_str(), joints.len());
                joint_names.push(j.name.clone());
                joints.push(Joint {
                    kind,
                    origin: origin.frame(),
                    axis: j.axis.xyz.0,
                });
                let continuous = j.joint_type == urdf_rs::JointType::Continuous;
                limits.push(JointLimits {
                    lower: if continuous {
                        f64::NEG_INFINITY
                    } else {
                        j.limit.lower
                    },
                    upper: if continuous {
                        f64::INFINITY
                    } else {
                        j.limit.upper
                    },
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                });
                acc = Tf::identity();
            }
        }
    }
    if joints.is_empty() {
        return Err(UrdfError::NoJoints(tip.to_string()));
    }
    // Every link's inertia into the body it moves with: a movable joint of the chain starts a
    // new body, every other joint (fixed, or off the chain and locked at zero) keeps its
    // child in its parent's body. Links of the base carry no dynamics.
    let mut lumps = vec![Lump::zero(); joints.len()];
    let mut stack: Vec<(&str, Option<usize>, Tf)> = vec![(root, None, Tf::identity())];
    let mut visited = 0usize;
    while let Some((link, body, tf)) = stack.pop() {
        visited += 1;
        if visited > robot.links.len() {
            break;
        }
        if let (Some(b), Some(l)) = (body, links.get(link)) {
            lumps[b].add(&l.inertial, &tf);
        }
        for j in children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
            let child = j.child.link.as_str();
            match on_path.get(j.name.as_str()) {
                Some(&k) => stack.push((child, Some(k), Tf::identity())),
                None => stack.push((child, body, tf.then(&Tf::from_pose(&j.origin)))),
            }
        }
    }
    let bodies: Vec<Body<f64>> = lumps.iter().map(Lump::body).collect();
    let out = UrdfChain {
        robot: robot.name.clone(),
        joint_names,
        joints,
        bodies,
        tip: acc.frame(),
        gravity: URDF_GRAVITY,
        limits,
    };
    check(&out, &path, tip)?;
    Ok(out)
}

/// Runs [`Chain::new`]'s checks element by element (a one-joint chain each), so that an error
/// names the URDF element.
fn check(c: &UrdfChain, path: &[&urdf_rs::Joint], tip: &str) -> Result<(), UrdfError> {
    let s = ModelSettings::default();
    let child_of = |name: &str| {
        path.iter()
            .find(|j| j.name == name)
            .map(|j| j.child.link.clone())
            .unwrap_or_default()
    };
    for i in 0..c.dof() {
        let r = Chain::<f64, 1>::new(
            &[c.joints[i]],
            &[c.bodies[i]],
            &Frame::identity(),
            c.gravity,
            &s,
        );
        let name = &c.joint_names[i];
        match r {
            Ok(_) => {}
            Err(ChainError::Joint(_)) => {
                return Err(UrdfError::Invalid {
                    element: format!("joint '{name}'"),
                    reason: "its origin or axis is not finite, or its axis is zero".into(),
                })
            }
            Err(ChainError::JointRotation(_)) => {
                return Err(UrdfError::Invalid {
                    element: format!("joint '{name}'"),
                    reason: "its origin's rotation is not a rotation".into(),
                })
            }
            Err(ChainError::Body(_)) => {
                return Err(UrdfError::Invalid {
                    element: format!("link '{}' (with the links fixed to it)", child_of(name)),
                    reason: "negative or non-finite mass, or an inertia that is not positive \
                             semidefinite"
                        .into(),
                })
            }
            Err(ChainError::Tip) | Err(ChainError::Gravity) => {
                return Err(UrdfError::Invalid {
                    element: format!("tip link '{tip}'"),
                    reason: "its frame is not finite".into(),
                })
            }
        }
    }
    let r = Chain::<f64, 1>::new(&[c.joints[0]], &[c.bodies[0]], &c.tip, c.gravity, &s);
    if r.is_err() {
        return Err(UrdfError::Invalid {
            element: format!("tip link '{tip}'"),
            reason: "its frame on the last body is not finite".into(),
        });
    }
    Ok(())
}
