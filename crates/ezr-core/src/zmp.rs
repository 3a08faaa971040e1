//! The ZMP equations (1)-(2) in the multiplied-out torque form (11).
//!
//! With `G = z̈ + g`, in the support frame:
//! `τ_x = m X G = m x G − m z ẍ − L̇_y` and `τ_y = m Y G = m y G − m z ÿ + L̇_x`,
//! so `X = x − (z ẍ + L̇_y/m)/G`, `Y = y − (z ÿ − L̇_x/m)/G`. The torque form stays finite as
//! `G → 0` (lift-off, touchdown); the ZMP itself is defined only for `G > 0`.

use crate::body::RigidBody;
use crate::spherical::Cartesian;
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// The two sides of eq. (11) for a given motion: the ZMP torques (N·m) and the vertical
/// ground reaction force `m (z̈ + g)` (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpTorques {
    /// `τ_x = m x G − m z ẍ − L̇_y`, N·m (equals `m X G`).
    pub tau_x: f64,
    /// `τ_y = m y G − m z ÿ + L̇_x`, N·m (equals `m Y G`).
    pub tau_y: f64,
    /// Vertical ground reaction force `m (z̈ + g)`, N.
    pub normal_force: f64,
}

/// Why the ZMP could not be computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ZmpError {
    /// An input is NaN or infinite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// The vertical ground reaction force `m (z̈ + g)` must be > 0 N for the ZMP to exist.
    NoNormalForce {
        /// `m (z̈ + g)`, N.
        normal_force: f64,
    },
}

impl fmt::Display for ZmpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ZmpError::NonFinite { field } => write!(f, "{field} must be finite"),
            ZmpError::NoNormalForce { normal_force } => write!(
                f,
                "vertical ground reaction force m(z''+g) = {normal_force} N: the ZMP exists only for a force > 0 N"
            ),
        }
    }
}
impl core::error::Error for ZmpError {}

/// Eq. (11): ZMP torques of CoM motion `com` (support frame, relative to the support
/// point) with angular-momentum rate `ldot` about the CoM (N·m, support-frame axes).
#[inline]
pub fn zmp_torques(body: &RigidBody, com: &Cartesian, ldot: [f64; 3]) -> ZmpTorques {
    let m = body.mass();
    let g = com.a[2] + body.gravity();
    let z = com.p[2];
    ZmpTorques {
        tau_x: m * com.p[0] * g - m * z * com.a[0] - ldot[1],
        tau_y: m * com.p[1] * g - m * z * com.a[1] + ldot[0],
        normal_force: m * g,
    }
}

/// Eq. (1)-(2): the ZMP `(X, Y)` in the support frame, m.
pub fn forward_zmp(
    body: &RigidBody,
    com: &Cartesian,
    ldot: [f64; 3],
) -> Result<[f64; 2], ZmpError> {
    const P: [&str; 3] = ["com.p.x", "com.p.y", "com.p.z"];
    const V: [&str; 3] = ["com.v.x", "com.v.y", "com.v.z"];
    const A: [&str; 3] = ["com.a.x", "com.a.y", "com.a.z"];
    const L: [&str; 3] = ["ldot.x", "ldot.y", "ldot.z"];
    for (vals, names) in [(&com.p, P), (&com.v, V), (&com.a, A), (&ldot, L)] {
        for (v, n) in vals.iter().zip(names) {
            if !v.is_finite() {
                return Err(ZmpError::NonFinite { field: n });
            }
        }
    }
    let t = zmp_torques(body, com, ldot);
    if !(t.normal_force > 0.0) {
        return Err(ZmpError::NoNormalForce {
            normal_force: t.normal_force,
        });
    }
    let x = t.tau_x / t.normal_force;
    let y = t.tau_y / t.normal_force;
    if !(x.is_finite() && y.is_finite()) {
        return Err(ZmpError::NoNormalForce {
            normal_force: t.normal_force,
        });
    }
    Ok([x, y])
}

#[cfg(test)]
mod tests;
