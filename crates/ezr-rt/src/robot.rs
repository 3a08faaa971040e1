//! The robot model: a URDF kinematic tree plus a small role file (TOML) naming the base
//! link and, for each leg, the foot link, its sole frame and sole size. Immutable and
//! validated on load; every algorithm takes it by reference (`f(&model, &mut data, ..)`).
//!
//! Role file (paths relative to the role file, or a `package://NAME/PATH` URI):
//!
//! ```toml
//! urdf = "ezr_biped.urdf"
//! base_link = "pelvis"
//! base_forward = "x"                # optional: the base link axis that points forward
//! base_up = "z"                     # optional: the base link axis that points up
//! [left]
//! foot_link = "l_foot"              # any link below the leg's six joints (e.g. "l_sole")
//! sole_offset = [0.0, 0.0, -0.04]   # sole centre in the foot link frame, m
//! sole_rotation = [0.0, 0.0, 0.0]   # optional: sole frame in the foot link frame, URDF rpy, rad
//! sole_size = [0.22, 0.12]          # length (sole x) and width (sole y), m
//! [right]
//! foot_link = "r_foot"
//! sole_offset = [0.0, 0.0, -0.04]
//! sole_size = [0.22, 0.12]
//! ```
//!
//! Frames. The *sole frame* has its origin at the centre of the sole's bottom face, x
//! towards the toes, z up out of the ground into the foot; it is the foot link frame moved
//! by `sole_offset` and turned by `sole_rotation` (roll, pitch, yaw as in a URDF `<origin
//! rpy>`). The *body frame* is the base link frame turned so that x points forward and z
//! up (`base_forward`, `base_up`: one of `"x"`, `"-x"`, `"y"`, `"-y"`, `"z"`, `"-z"`,
//! perpendicular; defaults `"x"` and `"z"`): base poses and the IMU orientation everywhere
//! in EZR are the body frame's ([`RobotModel::base_frame`]). The defaults keep role files
//! written for a base link and foot links already aligned with the world valid.
//!
//! `package://NAME/PATH` is resolved as ROS tools do: through the directories of the
//! `ROS_PACKAGE_PATH` environment variable (each one either a package named `NAME` or a
//! directory holding it), then `share/NAME` under each prefix of `AMENT_PREFIX_PATH` and
//! `CMAKE_PREFIX_PATH`, then the extra directories given to
//! [`RobotModel::from_role_file_in`] (the Python package passes the `cmeel.prefix/share`
//! directories of its environment, where `pip install example-robot-data` puts its robots).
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
    /// `base_forward` or `base_up` is not one of the six axis names, or the two are not
    /// perpendicular; or a `sole_rotation` is not three finite angles.
    BadFrame {
        /// The role-file field (`"base_forward"`, `"base_up"`, `"left.sole_rotation"`, ...).
        field: &'static str,
        /// What is wrong, with the allowed values.
        problem: String,
    },
    /// A `package://NAME/...` URI whose package is in none of the search directories.
    PackageNotFound {
        /// The URI.
        uri: String,
        /// The directories searched, in order.
        searched: Vec<PathBuf>,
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
            LoadError::Urdf {
                path: None,
                message,
            } => write!(f, "URDF: {message}"),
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
            LoadError::BadFrame { field, problem } => write!(f, "{field}: {problem}"),
            LoadError::PackageNotFound { uri, searched } => {
                write!(f, "{uri}: package not found in ")?;
                if searched.is_empty() {
                    write!(
                        f,
                        "any directory (ROS_PACKAGE_PATH, AMENT_PREFIX_PATH and CMAKE_PREFIX_PATH are unset)"
                    )?;
                } else {
                    let dirs: Vec<String> =
                        searched.iter().map(|d| d.display().to_string()).collect();
                    write!(f, "{}", dirs.join(", "))?;
                }
                write!(
                    f,
                    "; add the directory holding it to ROS_PACKAGE_PATH (pip's example-robot-data: <site-packages>/cmeel.prefix/share)"
                )
            }
        }
    }
}
impl std::error::Error for LoadError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoleFile {
    urdf: String,
    base_link: String,
    #[serde(default = "axis_x")]
    base_forward: String,
    #[serde(default = "axis_z")]
    base_up: String,
    left: LegRoles,
    right: LegRoles,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LegRoles {
    foot_link: String,
    sole_offset: [f64; 3],
    #[serde(default)]
    sole_rotation: [f64; 3],
    sole_size: [f64; 2],
}

fn axis_x() -> String {
    "x".into()
}
fn axis_z() -> String {
    "z".into()
}

/// The unit vector of an axis name (`"x"`, `"-x"`, ... `"-z"`).
fn axis(field: &'static str, name: &str) -> Result<Vector3<f64>, LoadError> {
    let v = match name.trim() {
        "x" | "+x" => Vector3::x(),
        "-x" => -Vector3::x(),
        "y" | "+y" => Vector3::y(),
        "-y" => -Vector3::y(),
        "z" | "+z" => Vector3::z(),
        "-z" => -Vector3::z(),
        other => {
            return Err(LoadError::BadFrame {
                field,
                problem: format!(
                    "{other:?}: allowed \"x\", \"-x\", \"y\", \"-y\", \"z\" or \"-z\" (an axis of the base link frame)"
                ),
            });
        }
    };
    Ok(v)
}

/// The base link's orientation in the body frame (x forward, z up), from the base link's
/// forward and up axes.
fn base_frame(roles: &RoleFile) -> Result<UnitQuaternion<f64>, LoadError> {
    let fwd = axis("base_forward", &roles.base_forward)?;
    let up = axis("base_up", &roles.base_up)?;
    if fwd.dot(&up).abs() > 0.5 {
        return Err(LoadError::BadFrame {
            field: "base_up",
            problem: format!(
                "{:?} is not perpendicular to base_forward = {:?}",
                roles.base_up, roles.base_forward
            ),
        });
    }
    // Columns: the body frame's axes in base-link coordinates (v_link = M v_body); the
    // base link in the body frame is Mᵀ.
    let m = Matrix3::from_columns(&[fwd, up.cross(&fwd), up]);
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(m.transpose()),
    ))
}

/// Where `package://` URIs are looked for: `ROS_PACKAGE_PATH`'s directories, then
/// `share/` under each of `AMENT_PREFIX_PATH` and `CMAKE_PREFIX_PATH`, then `extra`.
pub fn package_search_path(extra: &[PathBuf]) -> Vec<PathBuf> {
    let mut dirs = vec![];
    let split = |var: &str| -> Vec<PathBuf> {
        std::env::var_os(var)
            .map(|v| {
                std::env::split_paths(&v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default()
    };
    dirs.extend(split("ROS_PACKAGE_PATH"));
    for var in ["AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH"] {
        dirs.extend(split(var).into_iter().map(|p| p.join("share")));
    }
    dirs.extend(extra.iter().cloned());
    dirs
}

/// Resolve `package://NAME/PATH` in `dirs` (see [`package_search_path`]): the first
/// directory that is the package `NAME` itself or holds a directory `NAME`.
pub fn resolve_package_uri(uri: &str, dirs: &[PathBuf]) -> Result<PathBuf, LoadError> {
    let rest = uri.strip_prefix("package://").unwrap_or(uri);
    let (name, path) = rest.split_once('/').unwrap_or((rest, ""));
    for d in dirs {
        let candidates = [d.join(name), d.clone()];
        for (k, c) in candidates.iter().enumerate() {
            let is_pkg = if k == 0 {
                c.is_dir()
            } else {
                c.file_name().is_some_and(|f| f == name)
            };
            if is_pkg && c.join(path).exists() {
                return Ok(c.join(path));
            }
        }
    }
    Err(LoadError::PackageNotFound {
        uri: uri.to_string(),
        searched: dirs.to_vec(),
    })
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
    /// Sole frame orientation in the foot link frame (identity unless the role file
    /// gives `sole_rotation`).
    pub sole_rotation: UnitQuaternion<f64>,
    /// Sole length (x) and width (y), m.
    pub sole_size: [f64; 2],
    /// Indices in `q` of the leg's six joints, from the hip down.
    pub q: [usize; 6],
}

impl Leg {
    /// The sole frame in the foot link frame (see the module's "Frames").
    pub fn sole_in_foot(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.sole_offset), self.sole_rotation)
    }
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
    /// The base link's orientation in the body frame (x forward, y left, z up): the base
    /// link's world pose is the body frame's times this (identity with the default
    /// `base_forward = "x"`, `base_up = "z"`).
    pub base_frame: UnitQuaternion<f64>,
    /// Each link's visual geometry (same order as `links`), for display only
    /// ([`crate::geometry`]); all empty when the URDF's visual elements could not be read.
    pub visuals: Vec<Vec<crate::geometry::Visual>>,
    /// Why the visual geometry could not be read, if it could not.
    pub visual_error: Option<String>,
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

impl RobotModel {
    /// Load from a role file (TOML) that names the URDF (`package://` URIs resolved
    /// through the environment: [`package_search_path`]).
    pub fn from_role_file(path: impl AsRef<Path>) -> Result<Self, LoadError> {
        Self::from_role_file_in(path, &[])
    }

    /// [`RobotModel::from_role_file`], with `package_dirs` searched for `package://` URIs
    /// after the environment's directories.
    pub fn from_role_file_in(
        path: impl AsRef<Path>,
        package_dirs: &[PathBuf],
    ) -> Result<Self, LoadError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|error| LoadError::Io {
            path: path.into(),
            error,
        })?;
        let roles: RoleFile = toml::from_str(&text).map_err(|e| LoadError::Roles {
            path: path.into(),
            message: e.to_string(),
        })?;
        let urdf_path = if roles.urdf.starts_with("package://") {
            resolve_package_uri(&roles.urdf, &package_search_path(package_dirs))?
        } else {
            path.parent().unwrap_or(Path::new(".")).join(&roles.urdf)
        };
        let urdf = std::fs::read_to_string(&urdf_path).map_err(|error| LoadError::Io {
            path: urdf_path.clone(),
            error,
        })?;
        let dir = urdf_path.parent().map(Path::to_path_buf);
        Self::build(&urdf, &roles, dir.as_deref()).map_err(|e| match e {
            LoadError::Urdf {
                path: None,
                message,
            } => LoadError::Urdf {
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
        Self::build(urdf, &roles, None)
    }

    fn build(urdf: &str, roles: &RoleFile, dir: Option<&Path>) -> Result<Self, LoadError> {
        // The links' geometry, for display only (its own read, see `crate::geometry`).
        let shown = crate::geometry::visuals(urdf, dir);
        // Geometry, materials, simulator and transmission elements are not read: removed
        // first, so that what they hold cannot stop the load (see `urdf_text`).
        let urdf = crate::urdf_text::strip_unused(urdf);
        let base_frame = base_frame(roles)?;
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
            if !r.sole_rotation.iter().all(|v| v.is_finite()) {
                return Err(LoadError::BadFrame {
                    field: if name == "left" {
                        "left.sole_rotation"
                    } else {
                        "right.sole_rotation"
                    },
                    problem: format!(
                        "{:?}: three finite angles (roll, pitch, yaw) in rad",
                        r.sole_rotation
                    ),
                });
            }
            let [rr, rp, ry] = r.sole_rotation;
            let mut q = [0; 6];
            q.copy_from_slice(&chain);
            Ok(Leg {
                foot_link: foot,
                sole_offset: Vector3::from(r.sole_offset),
                sole_rotation: UnitQuaternion::from_euler_angles(rr, rp, ry),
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
        let (visuals, visual_error) = match shown {
            Ok(v) => (
                links
                    .iter()
                    .map(|l| {
                        v.iter()
                            .find(|(n, _)| n == &l.name)
                            .map(|(_, v)| v.clone())
                            .unwrap_or_default()
                    })
                    .collect(),
                None,
            ),
            Err(e) => (vec![Vec::new(); links.len()], Some(e)),
        };
        Ok(RobotModel {
            name: robot.name.clone(),
            visuals,
            visual_error,
            links,
            joints,
            legs,
            nq,
            mass,
            subtrees,
            q_joints,
            base_frame,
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

    /// Rotation of a revolute joint by `q` rad about its axis. Inlined into the forward
    /// kinematics (called for every joint of every solve): left to the compiler, it was
    /// once compiled out of line, +630 instructions per servo tick.
    #[inline]
    pub(crate) fn joint_motion(axis: &Unit<Vector3<f64>>, q: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(axis, q)),
        )
    }
}
