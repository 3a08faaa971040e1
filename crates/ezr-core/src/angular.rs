//! Angular velocity of the body tilting about the support point, and the
//! angular-momentum rate about the CoM from Euler's equations (6).
//!
//! Two orientation models are available ([`AngularVelocityModel`]):
//!
//! - [`AngularVelocityModel::Paper`], eq. (7)-(8): `ω = (−θ̇ sinφ, θ̇ cosφ, φ̇)`, the angular
//!   velocity of `R = Rz(φ) Ry(θ)`. The body yaws with the azimuth, so near the vertical
//!   (θ → 0) `ω_z = φ̇ ≈ v/ρ` grows without bound. At the pole itself (tanθ <
//!   [`POLE_TAN`]) `φ̇` is undefined and is taken as 0.
//! - [`AngularVelocityModel::TwistFree`] (the default): `R = Rz(φ) Ry(θ) Rz(−φ)`, the
//!   minimal rotation tilting +z onto the CoM direction; `ω = ω₍₇₎ − φ̇ u` with the radial unit
//!   vector `u`. Bounded at the pole; same point-mass limit; reproduces the paper's
//!   equations wherever the body's yaw is negligible.
//!
//! Both are written here in the tilt chart `s = tanθ (cosφ, sinφ)` as `ω = W(s) ṡ` with
//! `W(s) = c²·B + γ·n (−s_y, s_x)`, where `c² = cos²θ = 1/(1+|s|²)`,
//! `B ṡ = (−ṡ_y, ṡ_x, s_x ṡ_y − s_y ṡ_x)`, `n = (s_x, s_y, 1)`, and
//! `γ = c²/|s|²` (paper) or `γ = −c²/(1 + 1/c)` (twist-free). The second form is regular
//! at s = 0. Then `ω̇ = W(s) s̈ + Ẇ ṡ`.

use crate::body::Inertia;
use crate::spherical::POLE_TAN;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Which orientation of the body the angular velocity is taken from (see the
/// [module documentation](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AngularVelocityModel {
    /// Twist-free tilt `R = Rz(φ) Ry(θ) Rz(−φ)`: bounded at the vertical. Default,
    /// because every vertical jump and every running stride passes near θ = 0.
    #[default]
    TwistFree,
    /// The paper's eq. (7): `R = Rz(φ) Ry(θ)`, yaw follows the azimuth.
    Paper,
}

/// Angular velocity and the affine map of angular acceleration in the tilt chart:
/// `ω̇ = w_sx · s̈_x + w_sy · s̈_y + omega_dot0` (rad/s², support-frame axes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AngularTerms {
    /// ω, rad/s, support-frame axes.
    pub omega: [f64; 3],
    /// ∂ω̇/∂s̈_x, rad.
    pub w_sx: [f64; 3],
    /// ∂ω̇/∂s̈_y, rad.
    pub w_sy: [f64; 3],
    /// The part of ω̇ that does not depend on s̈, rad/s².
    pub omega_dot0: [f64; 3],
}

impl AngularTerms {
    /// ω̇ for a given `s̈`, rad/s².
    #[inline]
    pub fn omega_dot(&self, sdd: [f64; 2]) -> [f64; 3] {
        let mut o = self.omega_dot0;
        for i in 0..3 {
            o[i] += self.w_sx[i] * sdd[0] + self.w_sy[i] * sdd[1];
        }
        o
    }
}

/// ω and the affine map of ω̇ for tilt state `s`, `ṡ` under `model`.
#[inline]
pub fn angular_terms(model: AngularVelocityModel, s: [f64; 2], sd: [f64; 2]) -> AngularTerms {
    let [sx, sy] = s;
    let [sxd, syd] = sd;
    let q2 = sx * sx + sy * sy;
    let c2 = 1.0 / (1.0 + q2);
    let sdot = sx * sxd + sy * syd;
    let q2d = 2.0 * sdot;
    let c2d = -c2 * c2 * q2d;
    let (gamma, gamma_d) = match model {
        AngularVelocityModel::TwistFree => {
            // k = √(1+|s|²) = 1/cosθ; k̇ = (s·ṡ)/k = (s·ṡ) k c².
            let k = (1.0 + q2).sqrt();
            let kd = sdot * k * c2;
            let inv = 1.0 / (k + 1.0);
            (-c2 * inv, -(c2d * (k + 1.0) - c2 * kd) * inv * inv)
        }
        AngularVelocityModel::Paper => {
            if q2 >= POLE_TAN * POLE_TAN {
                (c2 / q2, (c2d * q2 - c2 * q2d) / (q2 * q2))
            } else {
                (0.0, 0.0)
            }
        }
    };
    let cr = sx * syd - sy * sxd;
    let n = [sx, sy, 1.0];
    let bsd = [-syd, sxd, cr];
    let mut t = AngularTerms::default();
    for i in 0..3 {
        t.omega[i] = c2 * bsd[i] + gamma * cr * n[i];
    }
    // ∂(cr)/∂s̈ = (−s_y, s_x); B s̈ = (−s̈_y, s̈_x, s_x s̈_y − s_y s̈_x).
    t.w_sx = [
        gamma * -sy * sx,
        c2 + gamma * -sy * sy,
        c2 * -sy + gamma * -sy,
    ];
    t.w_sy = [-c2 + gamma * sx * sx, gamma * sx * sy, c2 * sx + gamma * sx];
    let nd = [sxd, syd, 0.0];
    for i in 0..3 {
        t.omega_dot0[i] = c2d * bsd[i] + gamma_d * cr * n[i] + gamma * cr * nd[i];
    }
    t
}

/// Eq. (7): the paper's angular velocity from (θ, φ, θ̇, φ̇), rad/s.
pub fn omega_paper(phi: f64, theta_dot: f64, phi_dot: f64) -> [f64; 3] {
    let (sp, cp) = phi.sin_cos();
    [-theta_dot * sp, theta_dot * cp, phi_dot]
}

/// Eq. (8): the paper's angular acceleration, rad/s².
pub fn omega_dot_paper(
    phi: f64,
    theta_dot: f64,
    phi_dot: f64,
    theta_ddot: f64,
    phi_ddot: f64,
) -> [f64; 3] {
    let (sp, cp) = phi.sin_cos();
    [
        -theta_ddot * sp - theta_dot * phi_dot * cp,
        theta_ddot * cp - theta_dot * phi_dot * sp,
        phi_ddot,
    ]
}

/// Euler's equations (6) for an unsymmetrical body with the tensor fixed in the support
/// frame: `L̇ = I ω̇ + ω × (I ω)`, N·m.
#[inline]
pub fn angular_momentum_rate(inertia: &Inertia, omega: [f64; 3], omega_dot: [f64; 3]) -> [f64; 3] {
    let iw = inertia.mul(omega);
    let iwd = inertia.mul(omega_dot);
    [
        iwd[0] + omega[1] * iw[2] - omega[2] * iw[1],
        iwd[1] + omega[2] * iw[0] - omega[0] * iw[2],
        iwd[2] + omega[0] * iw[1] - omega[1] * iw[0],
    ]
}

#[cfg(test)]
mod tests;
