//! The robot model: a URDF kinematic tree plus a small role file (TOML) naming the base
//! link and, for each leg, the foot link, its sole frame and sole size. Immutable and
//! validated on load; every algorithm takes it by reference (`f(&model, &mut data, ..)`).
//!
//! Role file (paths relative to the role file):
//!
//! ```toml
//! urdf = "ezr_biped.urdf"
//! base_link = "pelvis"
//! [left]
//! foot_link = "l_foot"
//! sole_offset = [0.0, 0.0, -0.04]   # sole centre in the foot link frame, m
//! sole_size = [0.22, 0.12]          # length (x) and width (y), m
//! [right]
//! foot_link = "r_foot"
//! sole_offset = [0.0, 0.0, -0.04]
//! sole_size = [0.22, 0.12]
//! ```
//!
//! Each leg must be a chain of exactly six revolute joints from the base link to its foot
//! link (fixed joints may sit in between). Every other link hangs off the tree and counts
//! for the CoM and inertia.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// Why a robot could not be loaded.
#[derive(Debug)]
pub enum LoadError {
    /// A file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The role file is not valid TOML for the schema above.
    Roles {
        /// The role file.
        path: PathBuf,
        /// What the TOML parser said.
        message: String,
    },
    /// The URDF does not parse (not XML, or not URDF).
    Urdf {
        /// The URDF file (`None` for URDF text given directly).
        path: Option<PathBuf>,
        /// What urdf-rs said.
        message: String,
    },
    /// A link named in the role file is not in the URDF.
    UnknownLink {
        /// The role (`"base_link"`, `"left.foot_link"`, ...).
        role: &'static str,
        /// The name given.
        link: String,
    },
    /// A joint names a parent or child link the URDF does not define, or a link has two parents.
    BadTree {
        /// The joint.
        joint: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// The chain from the base link to a foot link is not six revolute joints.
    NotSixDofLeg {
        /// `"left"` or `"right"`.
        leg: &'static str,
        /// Revolute joints found on the chain.
        revolute: usize,
        /// Other movable joints (prismatic, floating, ...) found on the chain.
        other: usize,
    },
    /// The foot link is not below the base link in the tree.
    FootNotInTree {
        /// `"left"` or `"right"`.
        leg: &'static str,
    },
    /// A link's inertial is invalid (negative or non-finite mass, non-finite inertia).
    BadInertial {
        /// The link.
        link: String,
    },
    /// A revolute joint has a zero or non-finite axis, or lower > upper limit.
    BadJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// A sole size must be two positive lengths (m); the offset three finite numbers.
    BadSole {
        /// `"left"` or `"right"`.
        leg: &'static str,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Io { path, error } => write!(f, "{}: {error}", path.display()),
            LoadError::Roles { path, message } => {
                write!(f, "role file {}: {message}", path.display())
            }
            LoadError::Urdf {
                path: Some(path),
                message,
            } => write!(f, "URDF {}: {message}", path.display()),
            LoadError::Urdf { path: None, message } => write!(f, "URDF: {message}"),
            LoadError::UnknownLink { role, link } => {
                write!(f, "{role} = {link:?}: no such link in the URDF")
            }
            LoadError::BadTree { joint, problem } => write!(f, "joint {joint:?}: {problem}"),
            LoadError::NotSixDofLeg {
                leg,
                revolute,
                other,
            } => write!(
                f,
                "{leg} leg: the chain from the base link to the foot has {revolute} revolute and {other} other movable joints; exactly 6 revolute are needed"
            ),
            LoadError::FootNotInTree { leg } => {
                write!(f, "{leg} foot link is not below the base link")
            }
            LoadError::BadInertial { link } => {
                write!(
                    f,
                    "link {link:?}: inertial mass must be finite and >= 0 kg, inertia finite"
                )
            }
            LoadError::BadJoint { joint, problem } => write!(f, "joint {joint:?}: {problem}"),
            LoadError::BadSole { leg } => write!(
                f,
                "{leg}.sole_size must be two lengths > 0 m and {leg}.sole_offset three finite numbers"
            ),
        }
    }
}
impl std::error::Error for LoadError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoleFile {
    urdf: PathBuf,
    base_link: String,
    left: LegRoles,
    right: LegRoles,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LegRoles {
    foot_link: String,
    sole_offset: [f64; 3],
    sole_size: [f64; 2],
}

/// A link: mass (kg), CoM in the link frame (m), inertia about its CoM in the link frame
/// (kg·m², matrix elements).
#[derive(Clone, Debug)]
pub struct Link {
    /// URDF name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// CoM in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia about the CoM, link-frame axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// Index of the joint whose child this link is; `None` for the base link.
    pub parent_joint: Option<usize>,
}

/// A joint of the tree (only revolute and fixed are supported off the legs as well).
#[derive(Clone, Debug)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Rotation axis in the joint frame (unit); `None` for fixed joints.
    pub axis: Option<Unit<Vector3<f64>>>,
    /// Index in the configuration vector `q` for revolute joints.
    pub q_index: Option<usize>,
    /// Position limits, rad (±inf when the URDF gives none).
    pub limits: (f64, f64),
}

/// One leg's roles.
#[derive(Clone, Debug)]
pub struct Leg {
    /// Foot link index.
    pub foot_link: usize,
    /// Sole centre in the foot link frame, m.
    pub sole_offset: Vector3<f64>,
    /// Sole length (x) and width (y), m.
    pub sole_size: [f64; 2],
    /// Indices in `q` of the leg's six joints, from the hip down.
    pub q: [usize; 6],
}

/// An immutable, validated biped model.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// Robot name from the URDF.
    pub name: String,
    /// Links; index 0 is the base link.
    pub links: Vec<Link>,
    /// Joints in topological order (a parent's joint comes before its child's).
    pub joints: Vec<Joint>,
    /// Left and right legs (`[left, right]`, the `ezr_core::plan::Foot` order).
    pub legs: [Leg; 2],
    /// Number of revolute joints (length of `q`).
    pub nq: usize,
    /// Total mass, kg.
    pub mass: f64,
    /// For each joint (same order as `joints`), the links it moves: its child and every
    /// link below it, in increasing index order.
    pub subtrees: Vec<Vec<usize>>,
    /// For each `q` index, the index in `joints` of its revolute joint.
    pub q_joints: Vec<usize>,
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

impl RobotModel {
    /// Load from a role file (TOML) that names the URDF.
    pub fn from_role_file(path: impl AsRef<Path>) -> Result<Self, LoadError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|error| LoadError::Io {
            path: path.into(),
            error,
        })?;
        let roles: RoleFile = toml::from_str(&text).map_err(|e| LoadError::Roles {
            path: path.into(),
            message: e.to_string(),
        })?;
        let urdf_path = path.parent().unwrap_or(Path::new(".")).join(&roles.urdf);
        let urdf = std::fs::read_to_string(&urdf_path).map_err(|error| LoadError::Io {
            path: urdf_path.clone(),
            error,
        })?;
        Self::build(&urdf, &roles).map_err(|e| match e {
            LoadError::Urdf { path: None, message } => LoadError::Urdf {
                path: Some(urdf_path),
                message,
            },
            e => e,
        })
    }

    /// Load from URDF text and role-file text (the role file's `urdf` entry is ignored).
    pub fn from_strings(urdf: &str, roles: &str) -> Result<Self, LoadError> {
        let roles: RoleFile = toml::from_str(roles).map_err(|e| LoadError::Roles {
            path: PathBuf::from("<roles>"),
            message: e.to_string(),
        })?;
        Self::build(urdf, &roles)
    }

    fn build(urdf: &str, roles: &RoleFile) -> Result<Self, LoadError> {
        // Geometry, materials, simulator and transmission elements are not read: removed
        // first, so that what they hold cannot stop the load (see `urdf_text`).
        let urdf = crate::urdf_text::strip_unused(urdf);
        let robot = urdf_rs::read_from_string(&urdf).map_err(|e| LoadError::Urdf {
            path: None,
            message: e.to_string(),
        })?;
        let find = |role: &'static str, name: &str| {
            robot
                .links
                .iter()
                .position(|l| l.name == name)
                .ok_or_else(|| LoadError::UnknownLink {
                    role,
                    link: name.to_string(),
                })
        };
        let base_u = find("base_link", &roles.base_link)?;
        let lfoot_u = find("left.foot_link", &roles.left.foot_link)?;
        let rfoot_u = find("right.foot_link", &roles.right.foot_link)?;
        // Parent joint of every URDF link.
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        for (ji, j) in robot.joints.iter().enumerate() {
            let c = robot.links.iter().position(|l| l.name == j.child.link);
            let p = robot.links.iter().position(|l| l.name == j.parent.link);
            let (Some(c), Some(_)) = (c, p) else {
                return Err(LoadError::BadTree {
                    joint: j.name.clone(),
                    problem: "parent or child link is not defined",
                });
            };
            if parent_joint[c].is_some() {
                return Err(LoadError::BadTree {
                    joint: j.name.clone(),
                    problem: "its child link already has a parent",
                });
            }
            parent_joint[c] = Some(ji);
        }
        // Breadth-first from the base: links in topological order.
        let mut order = vec![base_u];
        let mut k = 0;
        while k < order.len() {
            let l = &robot.links[order[k]].name;
            for j in robot.joints.iter().filter(|j| &j.parent.link == l) {
                if let Some(c) = robot.links.iter().position(|x| x.name == j.child.link) {
                    if order.contains(&c) {
                        return Err(LoadError::BadTree {
                            joint: j.name.clone(),
                            problem: "closes a kinematic loop",
                        });
                    }
                    order.push(c);
                }
            }
            k += 1;
        }
        let index_of = |u: usize| order.iter().position(|&o| o == u);
        let mut links = Vec::with_capacity(order.len());
        let mut joints = Vec::new();
        let mut nq = 0;
        for &u in &order {
            let l = &robot.links[u];
            let i = &l.inertial;
            let it = &i.inertia;
            let vals = [i.mass.value, it.ixx, it.ixy, it.ixz, it.iyy, it.iyz, it.izz];
            if vals.iter().any(|v| !v.is_finite()) || i.mass.value < 0.0 {
                return Err(LoadError::BadInertial {
                    link: l.name.clone(),
                });
            }
            let rot = pose(&i.origin);
            let ic = Matrix3::new(
                it.ixx, it.ixy, it.ixz, it.ixy, it.iyy, it.iyz, it.ixz, it.iyz, it.izz,
            );
            let r = rot.rotation.to_rotation_matrix();
            let parent_j = if u == base_u { None } else { parent_joint[u] };
            if let Some(ji) = parent_j {
                let j = &robot.joints[ji];
                let (axis, q_index) = match j.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                        if !(a.norm() > 1e-9 && a.iter().all(|v| v.is_finite())) {
                            return Err(LoadError::BadJoint {
                                joint: j.name.clone(),
                                problem: "axis must be a finite non-zero vector",
                            });
                        }
                        nq += 1;
                        (Some(Unit::new_normalize(a)), Some(nq - 1))
                    }
                    urdf_rs::JointType::Fixed => (None, None),
                    _ => {
                        return Err(LoadError::BadJoint {
                            joint: j.name.clone(),
                            problem: "only revolute, continuous and fixed joints are supported",
                        });
                    }
                };
                let mut limits = (f64::NEG_INFINITY, f64::INFINITY);
                if j.joint_type == urdf_rs::JointType::Revolute
                    && !(j.limit.lower == 0.0 && j.limit.upper == 0.0)
                {
                    limits = (j.limit.lower, j.limit.upper);
                    if !(limits.0 <= limits.1) {
                        return Err(LoadError::BadJoint {
                            joint: j.name.clone(),
                            problem: "lower limit must be <= upper limit",
                        });
                    }
                }
                let parent = robot
                    .links
                    .iter()
                    .position(|x| x.name == j.parent.link)
                    .and_then(index_of);
                let Some(parent) = parent else {
                    return Err(LoadError::BadTree {
                        joint: j.name.clone(),
                        problem: "parent link is not connected to the base",
                    });
                };
                joints.push(Joint {
                    name: j.name.clone(),
                    parent,
                    child: links.len(),
                    origin: pose(&j.origin),
                    axis,
                    q_index,
                    limits,
                });
            }
            links.push(Link {
                name: l.name.clone(),
                mass: i.mass.value,
                com: rot.translation.vector,
                inertia: r.matrix() * ic * r.matrix().transpose(),
                parent_joint: parent_j.map(|_| joints.len() - 1),
            });
        }
        let leg = |name: &'static str, foot_u: usize, r: &LegRoles| -> Result<Leg, LoadError> {
            let Some(foot) = index_of(foot_u) else {
                return Err(LoadError::FootNotInTree { leg: name });
            };
            let mut chain = vec![];
            let mut other = 0;
            let mut l = foot;
            while let Some(j) = links[l].parent_joint {
                match joints[j].q_index {
                    Some(q) => chain.push(q),
                    None if joints[j].axis.is_none() => {}
                    None => other += 1,
                }
                l = joints[j].parent;
            }
            chain.reverse();
            if chain.len() != 6 || other != 0 {
                return Err(LoadError::NotSixDofLeg {
                    leg: name,
                    revolute: chain.len(),
                    other,
                });
            }
            if !(r.sole_size.iter().all(|v| v.is_finite() && *v > 0.0)
                && r.sole_offset.iter().all(|v| v.is_finite()))
            {
                return Err(LoadError::BadSole { leg: name });
            }
            let mut q = [0; 6];
            q.copy_from_slice(&chain);
            Ok(Leg {
                foot_link: foot,
                sole_offset: Vector3::from(r.sole_offset),
                sole_size: r.sole_size,
                q,
            })
        };
        let legs = [
            leg("left", lfoot_u, &roles.left)?,
            leg("right", rfoot_u, &roles.right)?,
        ];
        let mass = links.iter().map(|l| l.mass).sum();
        let subtrees = joints
            .iter()
            .map(|j| {
                (0..links.len())
                    .filter(|&l| {
                        // Walk up from `l`; the tree is finite and acyclic (validated above).
                        let mut k = l;
                        loop {
                            if k == j.child {
                                return true;
                            }
                            match links[k].parent_joint {
                                Some(pj) => k = joints[pj].parent,
                                None => return false,
                            }
                        }
                    })
                    .collect()
            })
            .collect();
        let mut q_joints = vec![0; nq];
        for (ji, j) in joints.iter().enumerate() {
            if let Some(qi) = j.q_index {
                q_joints[qi] = ji;
            }
        }
        Ok(RobotModel {
            name: robot.name.clone(),
            links,
            joints,
            legs,
            nq,
            mass,
            subtrees,
            q_joints,
        })
    }

    /// A symmetric flexed-knee posture (rad, length `nq`): every leg's knee (the fourth
    /// joint of its chain) at `knee`, the third and fifth (hip and ankle pitch) at `−knee/2`
    /// so that the sole stays parallel to the pelvis; all other joints at zero. The usual
    /// initial guess of the IK for standing and crouching.
    pub fn flexed_knees(&self, knee: f64) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for leg in &self.legs {
            q[leg.q[2]] = -0.5 * knee;
            q[leg.q[3]] = knee;
            q[leg.q[4]] = -0.5 * knee;
        }
        q
    }

    /// Names of the revolute joints in `q` order.
    pub fn joint_names(&self) -> Vec<String> {
        let mut names = vec![String::new(); self.nq];
        for j in &self.joints {
            if let Some(i) = j.q_index {
                names[i] = j.name.clone();
            }
        }
        names
    }

    /// The shipped default robot (`robots/ezr_biped.toml`).
    pub fn default_robot() -> Result<Self, LoadError> {
        Self::from_strings(
            include_str!("../../../robots/ezr_biped.urdf"),
            include_str!("../../../robots/ezr_biped.toml"),
        )
    }

    /// Rotation of a revolute joint by `q` rad about its axis.
    pub(crate) fn joint_motion(axis: &Unit<Vector3<f64>>, q: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(axis, q)),
        )
    }
}
