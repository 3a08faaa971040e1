//! The links' visual geometry from the URDF, for display only (logs, viewers): boxes,
//! cylinders, spheres, capsules and meshes (by URL), each with its pose in the link frame.
//!
//! The model ([`crate::robot::RobotModel`]) never reads geometry. This is read from the
//! same URDF text on its own, with materials and collision elements removed first (what
//! they hold cannot stop it, see [`crate::urdf_text`]). A URDF whose visual elements urdf-rs
//! cannot read gives no geometry ([`visuals`] says why); the model loads regardless.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::path::Path;

/// A shape, in its own frame (URDF conventions: a cylinder's axis is its z axis, centred).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box of these edge lengths (x, y, z), m.
    Box {
        /// Edge lengths, m.
        size: [f64; 3],
    },
    /// A cylinder along z, centred on the origin.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length along z, m.
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A capsule along z (a cylinder of `length` with hemispherical ends).
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Length of the cylindrical part, m.
        length: f64,
    },
    /// A mesh file.
    Mesh {
        /// Where it is: a `package://` URI as the URDF gives it, or a `file://` URL (a
        /// relative path resolved against the URDF's directory).
        url: String,
        /// Scale along x, y, z.
        scale: [f64; 3],
    },
}

/// One visual element of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// The shape's pose in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// Each URDF link's visual elements, by link name, from the URDF text `urdf` (relative
/// mesh paths resolved against `dir`, the URDF's directory, when given). `Err` carries the
/// parser's message when the visual elements cannot be read.
pub fn visuals(urdf: &str, dir: Option<&Path>) -> Result<Vec<(String, Vec<Visual>)>, String> {
    let text = crate::urdf_text::strip_elements(
        urdf,
        &["collision", "gazebo", "transmission", "sensor", "material"],
    );
    let robot = urdf_rs::read_from_string(&text).map_err(|e| e.to_string())?;
    Ok(robot
        .links
        .iter()
        .map(|l| {
            let v = l
                .visual
                .iter()
                .map(|v| {
                    let (p, r) = (&v.origin.xyz, &v.origin.rpy);
                    let origin = Isometry3::from_parts(
                        Translation3::new(p[0], p[1], p[2]),
                        UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
                    );
                    let shape = match &v.geometry {
                        urdf_rs::Geometry::Box { size } => Shape::Box { size: **size },
                        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                            radius: *radius,
                            length: *length,
                        },
                        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                            radius: *radius,
                            length: *length,
                        },
                        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                        urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
                            url: mesh_url(filename, dir),
                            scale: scale.as_ref().map_or([1.0; 3], |s| **s),
                        },
                    };
                    Visual { origin, shape }
                })
                .collect();
            (l.name.clone(), v)
        })
        .collect())
}

fn mesh_url(filename: &str, dir: Option<&Path>) -> String {
    if filename.contains("://") {
        return filename.to_string();
    }
    let p = Path::new(filename);
    let abs = match dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    };
    format!("file://{}", abs.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shape_and_its_origin_are_read() {
        let urdf = r#"<robot name="r">
          <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
          <link name="a">
            <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry><material name="grey"><texture/></material></visual>
            <visual><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
            <collision><geometry><mesh filename="package://x/c.stl"/></geometry></collision>
          </link>
          <link name="b">
            <visual><geometry><sphere radius="0.07"/></geometry></visual>
            <visual><geometry><mesh filename="meshes/foot.stl" scale="0.001 0.001 0.001"/></geometry></visual>
            <visual><geometry><mesh filename="package://p/m.dae"/></geometry></visual>
          </link>
          <link name="c"/>
          <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
          <joint name="k" type="fixed"><parent link="a"/><child link="c"/></joint>
        </robot>"#;
        let v = visuals(urdf, Some(Path::new("/robots"))).unwrap();
        assert_eq!(v.len(), 3);
        let (a, b) = (&v[0].1, &v[1].1);
        assert_eq!(
            a[0].shape,
            Shape::Box {
                size: [0.1, 0.2, 0.3]
            }
        );
        assert!((a[0].origin.translation.vector.z - 0.1).abs() < 1e-15);
        assert_eq!(
            a[1].shape,
            Shape::Cylinder {
                radius: 0.05,
                length: 0.4
            }
        );
        assert_eq!(b[0].shape, Shape::Sphere { radius: 0.07 });
        assert_eq!(
            b[1].shape,
            Shape::Mesh {
                url: "file:///robots/meshes/foot.stl".into(),
                scale: [0.001; 3]
            }
        );
        assert_eq!(
            b[2].shape,
            Shape::Mesh {
                url: "package://p/m.dae".into(),
                scale: [1.0; 3]
            }
        );
        assert!(v[2].1.is_empty());
    }
}
