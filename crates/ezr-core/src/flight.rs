//! The flight phase (section II-B): projectile CoM (20), conserved horizontal velocity,
//! and landing-foot placement by eq. (23) with ψ angles following quintics.
//!
//! World frame throughout. With no force but gravity, the CoM follows
//! `p(τ) = p₀ + v₀ τ − ½ g τ² e_z` from the lift-off state (p₀, v₀); the paper's
//! central-difference form (21)-(22) is the discrete version of the same constant
//! horizontal velocity. The landing foot is placed by (23):
//! `x_foot = x_CoM − (z_CoM − z_foot) tan ψ_x` (and the same for y), with ψ a quintic from
//! its lift-off value to the value that puts the foot on its target at touchdown, and
//! ψ̇ chosen so the foot's horizontal velocity is zero at both ends.

use crate::quintic::{Boundary, Quintic, QuinticError};
use crate::schedule::Schedule;
use crate::spherical::Cartesian;
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Capacity of a landing foot's height schedule (quintic segments).
pub const FOOT_Z_SEGMENTS: usize = 2;
/// Height schedule of a foot in flight (world z, m; local time s).
pub type FootZ = Schedule<FOOT_Z_SEGMENTS>;

/// Why a flight phase could not start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlightError {
    /// An input is NaN or infinite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// A flight needs an upward lift-off speed: `v_z > 0` m/s.
    NoUpwardSpeed {
        /// The lift-off vertical speed, m/s.
        vz: f64,
    },
    /// Eq. (23) needs the foot below the CoM: `z_CoM − z_foot > 0` m at lift-off and
    /// touchdown.
    FootNotBelowCom {
        /// `z_CoM − z_foot`, m.
        clearance: f64,
    },
    /// `duration` must be finite and > 0 s.
    DurationNotPositive {
        /// The value given, s.
        duration: f64,
    },
    /// A ψ quintic could not be built.
    Psi(QuinticError),
}

impl fmt::Display for FlightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FlightError::NonFinite { field } => write!(f, "{field} must be finite"),
            FlightError::NoUpwardSpeed { vz } => {
                write!(
                    f,
                    "lift-off vertical speed {vz} m/s: a flight needs v_z > 0 m/s"
                )
            }
            FlightError::FootNotBelowCom { clearance } => write!(
                f,
                "CoM height above the landing foot {clearance} m: eq. (23) needs z_CoM - z_foot > 0 m"
            ),
            FlightError::DurationNotPositive { duration } => {
                write!(
                    f,
                    "flight duration = {duration} s: must be finite and > 0 s"
                )
            }
            FlightError::Psi(e) => write!(f, "psi trajectory: {e}"),
        }
    }
}
impl core::error::Error for FlightError {}

/// Projectile CoM (world, m, m/s, m/s²) at `tau` seconds after lift-off state `lo`, eq. (20).
#[inline]
pub fn projectile(lo: &Cartesian, gravity: f64, tau: f64) -> Cartesian {
    let [x, y, z] = lo.p;
    let [vx, vy, vz] = lo.v;
    Cartesian {
        p: [
            x + vx * tau,
            y + vy * tau,
            z + vz * tau - 0.5 * gravity * tau * tau,
        ],
        v: [vx, vy, vz - gravity * tau],
        a: [0.0, 0.0, -gravity],
    }
}

/// Apex height gain above lift-off (m) and time to return to the lift-off height (s) for a
/// lift-off vertical speed `vz` (m/s): `vz²/(2g)` and `2 vz/g`.
pub fn apex_and_flight_time(vz: f64, gravity: f64) -> (f64, f64) {
    (vz * vz / (2.0 * gravity), 2.0 * vz / gravity)
}

/// A landing foot's trajectory over one flight: ψ_x, ψ_y quintics (rad) and height (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landing {
    psi: [Quintic; 2],
    z: FootZ,
}

fn psi_boundary(
    com: &Cartesian,
    foot_p: [f64; 3],
    foot_v: [f64; 3],
    axis: usize,
) -> Result<Boundary, FlightError> {
    let dz = com.p[2] - foot_p[2];
    if !(dz > 0.0) {
        return Err(FlightError::FootNotBelowCom { clearance: dz });
    }
    let tn = (com.p[axis] - foot_p[axis]) / dz;
    let psi = tn.atan();
    let c2 = 1.0 / (1.0 + tn * tn);
    let rate = (com.v[axis] - foot_v[axis] - (com.v[2] - foot_v[2]) * tn) * c2 / dz;
    Ok(Boundary::new(psi, rate, 0.0))
}

impl Landing {
    /// Plan the landing foot over a flight of `duration` s starting from lift-off CoM state
    /// `lo` (world), with the foot at `foot_p` (m) moving at `foot_v` (m/s) and landing on
    /// `target` (m) with no horizontal speed; `z` is the foot's height schedule over the
    /// flight (its start and end must be the foot's start and target heights, the caller's
    /// contract; its end speed is the landing's vertical speed).
    pub fn plan(
        lo: &Cartesian,
        gravity: f64,
        duration: f64,
        foot_p: [f64; 3],
        foot_v: [f64; 3],
        target: [f64; 3],
        z: FootZ,
    ) -> Result<Landing, FlightError> {
        for (v, n) in [
            (lo.v[2], "lift_off.v.z"),
            (target[0], "target.x"),
            (target[1], "target.y"),
            (target[2], "target.z"),
        ] {
            if !v.is_finite() {
                return Err(FlightError::NonFinite { field: n });
            }
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(FlightError::DurationNotPositive { duration });
        }
        if !(lo.v[2] > 0.0) {
            return Err(FlightError::NoUpwardSpeed { vz: lo.v[2] });
        }
        let td = projectile(lo, gravity, duration);
        // The foot lands with no horizontal speed and the height schedule's vertical one.
        let land_v = [0.0, 0.0, z.eval(duration).v];
        let mut psi = [Quintic::ZERO; 2];
        for (axis, q) in psi.iter_mut().enumerate() {
            let b0 = psi_boundary(lo, foot_p, foot_v, axis)?;
            let b1 = psi_boundary(&td, target, land_v, axis)?;
            *q = Quintic::new(duration, b0, b1).map_err(FlightError::Psi)?;
        }
        Ok(Landing { psi, z })
    }

    /// Foot position (m) and velocity (m/s), world, at `tau` s into the flight, given the
    /// CoM state `com` (world) at that instant. Eq. (23) for x and y.
    #[inline]
    pub fn foot(&self, com: &Cartesian, tau: f64) -> ([f64; 3], [f64; 3]) {
        let fz = self.z.eval(tau);
        let dz = com.p[2] - fz.p;
        let dzd = com.v[2] - fz.v;
        let mut p = [0.0, 0.0, fz.p];
        let mut v = [0.0, 0.0, fz.v];
        for axis in 0..2 {
            let b = self.psi[axis].eval(tau.clamp(0.0, self.psi[axis].duration()));
            let tn = b.p.tan();
            p[axis] = com.p[axis] - dz * tn;
            v[axis] = com.v[axis] - dzd * tn - dz * (1.0 + tn * tn) * b.v;
        }
        (p, v)
    }
}

#[cfg(test)]
mod tests;
