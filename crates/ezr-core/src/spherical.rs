//! Spherical kinematics of the CoM about the support point, both ways, with first and
//! second derivatives; and the pole-free *tilt chart* used for integration.
//!
//! Frame: the support frame (origin at the sole centre of the stance foot, x forward,
//! y left, z up). Chart: `x = r sinθ cosφ`, `y = r sinθ sinφ`, `z = r cosθ`, θ the zenith
//! angle from +z (rad), φ the azimuth from +x towards +y (rad).
//!
//! The (θ, φ) chart is singular at θ = 0, where φ is undefined and φ̇ ≈ v/ρ grows without
//! bound. EZR therefore integrates the support phase in the **tilt chart**
//! `s = (x/z, y/z) = tanθ (cosφ, sinφ)` (dimensionless), which is regular there, and
//! reports θ, φ from it. At the pole itself (|s| < [`POLE_TAN`]) φ keeps the last defined
//! value and φ̇ = φ̈ = 0 is reported.

use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Below this value of `tan θ` the CoM is treated as exactly above the support point when
/// deriving φ and its rates (dimensionless; 1e-12, i.e. 1 pm at 1 m height).
pub const POLE_TAN: f64 = 1e-12;

/// CoM position (m), velocity (m/s) and acceleration (m/s²), Cartesian, in a frame given by
/// the context (support frame here).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cartesian {
    /// Position, m.
    pub p: [f64; 3],
    /// Velocity, m/s.
    pub v: [f64; 3],
    /// Acceleration, m/s².
    pub a: [f64; 3],
}

/// CoM in spherical coordinates about the support point: `r` (m), `theta` zenith (rad),
/// `phi` azimuth (rad), and their first (per s) and second (per s²) time derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spherical {
    /// Distance from the support point to the CoM, m.
    pub r: f64,
    /// Zenith angle θ from +z, rad.
    pub theta: f64,
    /// Azimuth φ from +x towards +y, rad.
    pub phi: f64,
    /// ṙ, m/s.
    pub r_dot: f64,
    /// θ̇, rad/s.
    pub theta_dot: f64,
    /// φ̇, rad/s.
    pub phi_dot: f64,
    /// r̈, m/s².
    pub r_ddot: f64,
    /// θ̈, rad/s².
    pub theta_ddot: f64,
    /// φ̈, rad/s².
    pub phi_ddot: f64,
}

/// Zenith angle, azimuth and their rates without the radius (z is prescribed in support).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Angles {
    /// θ, rad.
    pub theta: f64,
    /// φ, rad.
    pub phi: f64,
    /// θ̇, rad/s.
    pub theta_dot: f64,
    /// φ̇, rad/s.
    pub phi_dot: f64,
    /// θ̈, rad/s².
    pub theta_ddot: f64,
    /// φ̈, rad/s².
    pub phi_ddot: f64,
}

/// Tilt-chart state `s = (x/z, y/z)` (dimensionless), `ṡ` (1/s), `s̈` (1/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tilt {
    /// s = (x/z, y/z).
    pub s: [f64; 2],
    /// ṡ, 1/s.
    pub sd: [f64; 2],
    /// s̈, 1/s².
    pub sdd: [f64; 2],
}

/// Why a kinematic conversion was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SphericalError {
    /// An input is NaN or infinite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// The CoM is at the support point (r = 0 m): the chart is undefined. Allowed: r > 0.
    AtOrigin,
    /// The CoM height must be > 0 m for the tilt chart.
    HeightNotPositive {
        /// The value given, m.
        z: f64,
    },
}

impl fmt::Display for SphericalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SphericalError::NonFinite { field } => write!(f, "{field} must be finite"),
            SphericalError::AtOrigin => {
                write!(f, "CoM position is the support point: r must be > 0 m")
            }
            SphericalError::HeightNotPositive { z } => {
                write!(f, "CoM height z = {z} m: must be > 0 m")
            }
        }
    }
}
impl core::error::Error for SphericalError {}

fn finite3(v: &[f64; 3], names: [&'static str; 3]) -> Result<(), SphericalError> {
    for (x, n) in v.iter().zip(names) {
        if !x.is_finite() {
            return Err(SphericalError::NonFinite { field: n });
        }
    }
    Ok(())
}

/// Spherical → Cartesian with derivatives (always defined).
pub fn to_cartesian(q: &Spherical) -> Cartesian {
    let (st, ct) = q.theta.sin_cos();
    let (sp, cp) = q.phi.sin_cos();
    let u = [st * cp, st * sp, ct]; // radial unit vector
    let et = [ct * cp, ct * sp, -st]; // ∂u/∂θ
    let ep = [-sp, cp, 0.0]; // (∂u/∂φ)/sinθ
    let mut c = Cartesian::default();
    let (r, rd, rdd) = (q.r, q.r_dot, q.r_ddot);
    let (td, pd, tdd, pdd) = (q.theta_dot, q.phi_dot, q.theta_ddot, q.phi_ddot);
    for i in 0..3 {
        c.p[i] = r * u[i];
        c.v[i] = rd * u[i] + r * td * et[i] + r * st * pd * ep[i];
    }
    // Standard spherical acceleration components.
    let a_r = rdd - r * td * td - r * st * st * pd * pd;
    let a_t = r * tdd + 2.0 * rd * td - r * st * ct * pd * pd;
    let a_p = r * st * pdd + 2.0 * rd * st * pd + 2.0 * r * ct * td * pd;
    for i in 0..3 {
        c.a[i] = a_r * u[i] + a_t * et[i] + a_p * ep[i];
    }
    c
}

/// Cartesian → spherical with derivatives. At the pole (ρ = √(x²+y²) below
/// [`POLE_TAN`]·|z|) φ = `phi_at_pole` and φ̇ = φ̈ = 0.
pub fn from_cartesian(c: &Cartesian, phi_at_pole: f64) -> Result<Spherical, SphericalError> {
    finite3(&c.p, ["p.x", "p.y", "p.z"])?;
    finite3(&c.v, ["v.x", "v.y", "v.z"])?;
    finite3(&c.a, ["a.x", "a.y", "a.z"])?;
    let [x, y, z] = c.p;
    let [xd, yd, zd] = c.v;
    let [xdd, ydd, zdd] = c.a;
    let rho2 = x * x + y * y;
    let r2 = rho2 + z * z;
    if !(r2 > 0.0) {
        return Err(SphericalError::AtOrigin);
    }
    let r = r2.sqrt();
    let rho = rho2.sqrt();
    let r_dot = (x * xd + y * yd + z * zd) / r;
    let v2 = xd * xd + yd * yd + zd * zd;
    let r_ddot = (v2 + x * xdd + y * ydd + z * zdd - r_dot * r_dot) / r;
    let theta = rho.atan2(z);
    let (phi, rho_dot, rho_ddot, phi_dot, phi_ddot);
    if rho > POLE_TAN * z.abs() && rho > 0.0 {
        phi = y.atan2(x);
        rho_dot = (x * xd + y * yd) / rho;
        rho_ddot = (xd * xd + yd * yd + x * xdd + y * ydd - rho_dot * rho_dot) / rho;
        phi_dot = (x * yd - y * xd) / rho2;
        phi_ddot = (x * ydd - y * xdd) / rho2 - 2.0 * rho_dot * phi_dot / rho;
    } else {
        phi = phi_at_pole;
        let hv = (xd * xd + yd * yd).sqrt();
        rho_dot = hv;
        rho_ddot = if hv > 0.0 {
            (xd * xdd + yd * ydd) / hv
        } else {
            (xdd * xdd + ydd * ydd).sqrt()
        };
        phi_dot = 0.0;
        phi_ddot = 0.0;
    }
    let theta_dot = (z * rho_dot - rho * zd) / r2;
    let theta_ddot = (z * rho_ddot - rho * zdd) / r2 - 2.0 * r_dot * theta_dot / r;
    Ok(Spherical {
        r,
        theta,
        phi,
        r_dot,
        theta_dot,
        phi_dot,
        r_ddot,
        theta_ddot,
        phi_ddot,
    })
}

/// Support-frame Cartesian CoM (with z > 0) → tilt chart.
pub fn tilt_from_cartesian(c: &Cartesian) -> Result<Tilt, SphericalError> {
    finite3(&c.p, ["p.x", "p.y", "p.z"])?;
    finite3(&c.v, ["v.x", "v.y", "v.z"])?;
    finite3(&c.a, ["a.x", "a.y", "a.z"])?;
    let z = c.p[2];
    if !(z > 0.0) {
        return Err(SphericalError::HeightNotPositive { z });
    }
    let (zd, zdd) = (c.v[2], c.a[2]);
    let mut t = Tilt::default();
    for i in 0..2 {
        t.s[i] = c.p[i] / z;
        t.sd[i] = (c.v[i] - zd * t.s[i]) / z;
        t.sdd[i] = (c.a[i] - zdd * t.s[i] - 2.0 * zd * t.sd[i]) / z;
    }
    Ok(t)
}

/// Tilt chart + height `(z, ż, z̈)` → support-frame Cartesian CoM.
#[inline]
pub fn cartesian_from_tilt(t: &Tilt, z: [f64; 3]) -> Cartesian {
    let mut c = Cartesian::default();
    for i in 0..2 {
        c.p[i] = z[0] * t.s[i];
        c.v[i] = z[1] * t.s[i] + z[0] * t.sd[i];
        c.a[i] = z[2] * t.s[i] + 2.0 * z[1] * t.sd[i] + z[0] * t.sdd[i];
    }
    c.p[2] = z[0];
    c.v[2] = z[1];
    c.a[2] = z[2];
    c
}

/// Tilt chart → zenith, azimuth and rates. At the pole (|s| < [`POLE_TAN`]) φ =
/// `phi_at_pole`, φ̇ = φ̈ = 0, θ̇ = |ṡ| and θ̈ is the rate of |ṡ| (limits along the path).
pub fn angles_from_tilt(t: &Tilt, phi_at_pole: f64) -> Angles {
    let [sx, sy] = t.s;
    let [sxd, syd] = t.sd;
    let [sxdd, sydd] = t.sdd;
    let q2 = sx * sx + sy * sy;
    let q = q2.sqrt();
    let k2 = 1.0 + q2;
    if q >= POLE_TAN {
        let qd = (sx * sxd + sy * syd) / q;
        let qdd = (sxd * sxd + syd * syd + sx * sxdd + sy * sydd - qd * qd) / q;
        let phi_dot = (sx * syd - sy * sxd) / q2;
        Angles {
            theta: q.atan(),
            phi: sy.atan2(sx),
            theta_dot: qd / k2,
            phi_dot,
            theta_ddot: qdd / k2 - 2.0 * q * qd * qd / (k2 * k2),
            phi_ddot: (sx * sydd - sy * sxdd) / q2 - 2.0 * qd * phi_dot / q,
        }
    } else {
        let v = (sxd * sxd + syd * syd).sqrt();
        let vd = if v > 0.0 {
            (sxd * sxdd + syd * sydd) / v
        } else {
            (sxdd * sxdd + sydd * sydd).sqrt()
        };
        Angles {
            theta: q.atan(),
            phi: phi_at_pole,
            theta_dot: v,
            phi_dot: 0.0,
            theta_ddot: vd,
            phi_ddot: 0.0,
        }
    }
}

/// Zenith, azimuth and rates → tilt chart (θ must be below 90°; the caller validates).
pub fn tilt_from_angles(a: &Angles) -> Tilt {
    let (sp, cp) = a.phi.sin_cos();
    let tn = a.theta.tan();
    let sec2 = 1.0 + tn * tn;
    let tnd = sec2 * a.theta_dot;
    let tndd = sec2 * (a.theta_ddot + 2.0 * tn * a.theta_dot * a.theta_dot);
    let (pd, pdd) = (a.phi_dot, a.phi_ddot);
    Tilt {
        s: [tn * cp, tn * sp],
        sd: [tnd * cp - tn * sp * pd, tnd * sp + tn * cp * pd],
        sdd: [
            tndd * cp - 2.0 * tnd * sp * pd - tn * (cp * pd * pd + sp * pdd),
            tndd * sp + 2.0 * tnd * cp * pd + tn * (-sp * pd * pd + cp * pdd),
        ],
    }
}

#[cfg(test)]
mod tests;
