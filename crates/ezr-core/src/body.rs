//! The rigid-body model of the robot: mass, inertia tensor about the CoM, gravity.
//!
//! # Inertia sign convention
//! [`Inertia`] stores the **inertia matrix** `I` about the centre of mass, expressed in
//! the support frame (x forward, y left, z up), so that the angular momentum about the
//! CoM is `L = I ω`. Its off-diagonal entries are the *matrix elements*, which is the
//! convention of URDF (`ixy`, `ixz`, `iyz`):
//!
//! ```text
//!     | Ixx  -Pxy -Pxz |        Pxy = ∫ x y dm  (the paper's "product of inertia" Ixy)
//! I = | -Pxy  Iyy -Pyz |        Pxz = ∫ x z dm
//!     | -Pxz -Pyz  Izz |        Pyz = ∫ y z dm
//! ```
//!
//! The paper (eq. 6) writes its products of inertia `Ixy, Ixz, Iyz` as the positive
//! integrals `P..`; so paper `Ixy = −(URDF ixy)`. Use [`Inertia::from_urdf`] for URDF
//! values (matrix elements) and [`Inertia::from_products`] for the paper's values.
//!
//! The tensor is taken as constant in the support frame, as in the paper: the
//! angular-momentum rate is `L̇ = I ω̇ + ω × (I ω)` (Euler's equations (6) evaluated with the
//! body axes aligned with the support frame).

use core::fmt;
use nalgebra::Matrix3;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Inertia tensor about the centre of mass, kg·m², support-frame axes, matrix elements
/// (see the [module documentation](self) for the sign convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    m: [[f64; 3]; 3],
}

impl Inertia {
    /// The zero tensor: a point mass (no angular-momentum rate).
    pub const ZERO: Inertia = Inertia { m: [[0.0; 3]; 3] };

    /// From the full 3×3 inertia matrix (row-major, kg·m², matrix elements as in URDF).
    /// Symmetry and definiteness are checked by [`RigidBody::new`].
    pub const fn from_matrix(m: [[f64; 3]; 3]) -> Self {
        Inertia { m }
    }

    /// From URDF's six values (kg·m²): `ixy`, `ixz`, `iyz` are matrix elements.
    pub const fn from_urdf(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Self {
        Inertia {
            m: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
        }
    }

    /// From the paper's moments and *products* of inertia (kg·m²): `pxy = ∫xy dm`, etc.
    /// The matrix elements are their negatives.
    pub const fn from_products(ixx: f64, iyy: f64, izz: f64, pxy: f64, pxz: f64, pyz: f64) -> Self {
        Inertia {
            m: [[ixx, -pxy, -pxz], [-pxy, iyy, -pyz], [-pxz, -pyz, izz]],
        }
    }

    /// Diagonal tensor (a body symmetric about its axes), kg·m².
    pub const fn diagonal(ixx: f64, iyy: f64, izz: f64) -> Self {
        Inertia::from_urdf(ixx, 0.0, 0.0, iyy, 0.0, izz)
    }

    /// Inertia of a solid box of mass `mass` (kg) and edge lengths `lx, ly, lz` (m)
    /// rotated by `yaw` (rad) about the support-frame z axis. Used as the convention test:
    /// its product of inertia `Pxy = ∫xy dm` is `(Ixx' − Iyy') sin(yaw) cos(yaw)` with the
    /// box-frame moments `Ixx', Iyy'`.
    pub fn box_rotated_z(mass: f64, lx: f64, ly: f64, lz: f64, yaw: f64) -> Self {
        let a = mass * (ly * ly + lz * lz) / 12.0;
        let b = mass * (lx * lx + lz * lz) / 12.0;
        let c = mass * (lx * lx + ly * ly) / 12.0;
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw);
        let i = r.matrix()
            * Matrix3::from_diagonal(&nalgebra::Vector3::new(a, b, c))
            * r.matrix().transpose();
        Inertia::from_matrix([
            [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
            [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
            [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
        ])
    }

    /// The matrix (row-major, kg·m², matrix elements).
    pub const fn matrix(&self) -> [[f64; 3]; 3] {
        self.m
    }

    /// The paper's products of inertia `(Pxy, Pxz, Pyz) = (∫xy dm, ∫xz dm, ∫yz dm)`, kg·m².
    pub fn products(&self) -> [f64; 3] {
        [-self.m[0][1], -self.m[0][2], -self.m[1][2]]
    }

    /// `true` when all products of inertia are exactly zero.
    pub fn is_diagonal(&self) -> bool {
        self.m[0][1] == 0.0 && self.m[0][2] == 0.0 && self.m[1][2] == 0.0
    }

    /// The x and y rows of `I v` (what the ZMP equations use).
    #[inline]
    pub fn mul_xy(&self, v: [f64; 3]) -> [f64; 2] {
        let m = &self.m;
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        ]
    }

    /// `I v`.
    #[inline]
    pub fn mul(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }
}

/// Why [`RigidBody::new`] refused a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyError {
    /// A value is NaN or infinite. `field` names it (`"mass"`, `"gravity"`, `"inertia[i][j]"`).
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// `mass` must be > 0 kg.
    MassNotPositive {
        /// The value given, kg.
        value: f64,
    },
    /// `gravity` must be > 0 m/s² (magnitude of the acceleration of gravity along −z).
    GravityNotPositive {
        /// The value given, m/s².
        value: f64,
    },
    /// The inertia matrix must be symmetric: `inertia[i][j] == inertia[j][i]` (relative
    /// tolerance 1e-9 of the trace).
    InertiaNotSymmetric {
        /// Row of the offending element.
        i: usize,
        /// Column of the offending element.
        j: usize,
    },
    /// The inertia matrix must be positive definite: every principal moment > 0 kg·m².
    InertiaNotPositiveDefinite {
        /// The smallest principal moment found, kg·m².
        smallest_principal_moment: f64,
    },
    /// A physical body's principal moments satisfy `I1 + I2 ≥ I3` for every ordering
    /// (tolerance 1e-9 of the trace).
    InertiaTriangleInequality {
        /// The three principal moments, kg·m².
        principal_moments: [f64; 3],
    },
}

impl fmt::Display for BodyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BodyError::NonFinite { field } => write!(f, "{field} must be finite"),
            BodyError::MassNotPositive { value } => write!(f, "mass = {value} kg: must be > 0 kg"),
            BodyError::GravityNotPositive { value } => {
                write!(f, "gravity = {value} m/s^2: must be > 0 m/s^2")
            }
            BodyError::InertiaNotSymmetric { i, j } => {
                write!(
                    f,
                    "inertia[{i}][{j}] differs from inertia[{j}][{i}]: the tensor must be symmetric"
                )
            }
            BodyError::InertiaNotPositiveDefinite {
                smallest_principal_moment,
            } => write!(
                f,
                "inertia: smallest principal moment {smallest_principal_moment} kg*m^2, must be > 0 (positive definite)"
            ),
            BodyError::InertiaTriangleInequality {
                principal_moments: p,
            } => write!(
                f,
                "inertia: principal moments {} {} {} kg*m^2 violate the triangle inequality I1 + I2 >= I3",
                p[0], p[1], p[2]
            ),
        }
    }
}

impl core::error::Error for BodyError {}

/// Immutable, validated model of the robot as one rigid body: mass (kg), inertia tensor
/// about the CoM (kg·m², support-frame axes, see [`Inertia`]) and gravity (m/s², along −z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBody {
    mass: f64,
    inertia: Inertia,
    gravity: f64,
}

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f64 = 9.81;

impl RigidBody {
    /// A validated rigid body. `mass` > 0 kg, `gravity` > 0 m/s², `inertia` finite,
    /// symmetric, positive definite and satisfying the triangle inequalities.
    pub fn new(mass: f64, inertia: Inertia, gravity: f64) -> Result<Self, BodyError> {
        Self::check_scalars(mass, gravity)?;
        let m = inertia.m;
        const NAMES: [[&str; 3]; 3] = [
            ["inertia[0][0]", "inertia[0][1]", "inertia[0][2]"],
            ["inertia[1][0]", "inertia[1][1]", "inertia[1][2]"],
            ["inertia[2][0]", "inertia[2][1]", "inertia[2][2]"],
        ];
        for i in 0..3 {
            for j in 0..3 {
                if !m[i][j].is_finite() {
                    return Err(BodyError::NonFinite { field: NAMES[i][j] });
                }
            }
        }
        let scale = m[0][0].abs() + m[1][1].abs() + m[2][2].abs();
        let tol = 1e-9 * scale.max(f64::MIN_POSITIVE);
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if (m[i][j] - m[j][i]).abs() > tol {
                return Err(BodyError::InertiaNotSymmetric { i, j });
            }
        }
        // Symmetrise exactly so that the model is bit-symmetric.
        let mut s = m;
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let v = 0.5 * (m[i][j] + m[j][i]);
            s[i][j] = v;
            s[j][i] = v;
        }
        let mat = Matrix3::new(
            s[0][0], s[0][1], s[0][2], s[1][0], s[1][1], s[1][2], s[2][0], s[2][1], s[2][2],
        );
        let ev = mat.symmetric_eigenvalues();
        let mut p = [ev[0], ev[1], ev[2]];
        p.sort_unstable_by(f64::total_cmp);
        if !(p[0] > 0.0) {
            return Err(BodyError::InertiaNotPositiveDefinite {
                smallest_principal_moment: p[0],
            });
        }
        if p[0] + p[1] < p[2] - tol {
            return Err(BodyError::InertiaTriangleInequality {
                principal_moments: p,
            });
        }
        Ok(RigidBody {
            mass,
            inertia: Inertia { m: s },
            gravity,
        })
    }

    /// A point mass (zero inertia tensor): the angular-momentum rate about the CoM is zero.
    /// This is the model of the linear inverted pendulum and of planners that ignore `L̇`.
    pub fn point_mass(mass: f64, gravity: f64) -> Result<Self, BodyError> {
        Self::check_scalars(mass, gravity)?;
        Ok(RigidBody {
            mass,
            inertia: Inertia::ZERO,
            gravity,
        })
    }

    fn check_scalars(mass: f64, gravity: f64) -> Result<(), BodyError> {
        if !mass.is_finite() {
            return Err(BodyError::NonFinite { field: "mass" });
        }
        if !gravity.is_finite() {
            return Err(BodyError::NonFinite { field: "gravity" });
        }
        if !(mass > 0.0) {
            return Err(BodyError::MassNotPositive { value: mass });
        }
        if !(gravity > 0.0) {
            return Err(BodyError::GravityNotPositive { value: gravity });
        }
        Ok(())
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Inertia tensor about the CoM (kg·m², support-frame axes, matrix elements).
    pub fn inertia(&self) -> &Inertia {
        &self.inertia
    }
    /// Gravity, m/s² (acceleration along −z).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
}

#[cfg(test)]
mod tests;
