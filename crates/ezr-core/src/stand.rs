//! Double support: a robot standing on both feet. The CoM moves as in single support (the
//! ZMP equations hold about any point of the ground), about the midpoint of the soles,
//! with its ZMP anywhere in the box both soles hold
//! ([`SupportPolygon::double_support`]). A stand is a plan's phase like any other
//! ([`PhaseKind::Stand`]): a plan may start with one, and a support or a flight may follow
//! it with the CoM's state carried over.

use crate::plan::{FootMotion, Phase, PhaseKind};
use crate::support::{SupportError, SupportPhase, ZSchedule, ZmpKnots};
use crate::zmp_reference::{SupportPolygon, ZmpReferenceError};
use core::fmt;

/// Why a stand could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StandError {
    /// A sole centre is not finite; `field` names it (`"left"` or `"right"`).
    NonFinite {
        /// The offending foot.
        field: &'static str,
    },
    /// The soles are not at one height (within 1e-9 m): left and right sole heights, m.
    FeetNotLevel {
        /// Left sole-centre height, m.
        left: f64,
        /// Right sole-centre height, m.
        right: f64,
    },
    /// The soles hold no common ZMP box (they do not overlap along x, or the left foot is
    /// to the right of the right one), or a ZMP knot lies outside it.
    Zmp(ZmpReferenceError),
    /// The phase is infeasible (schedule length, height, a pull on the ground).
    Support(SupportError),
}

impl fmt::Display for StandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StandError::NonFinite { field } => write!(f, "{field} sole centre must be finite"),
            StandError::FeetNotLevel { left, right } => write!(
                f,
                "the soles must be at one height (left {left} m, right {right} m)"
            ),
            StandError::Zmp(e) => write!(f, "stand ZMP: {e}"),
            StandError::Support(e) => write!(f, "stand: {e}"),
        }
    }
}
impl core::error::Error for StandError {}

/// A stand of `z.duration()` seconds on both feet, planted with their sole centres at
/// `feet` (`[left, right]`, world, m, one height), each sole `sole` (the left foot's
/// polygon about its centre; the right foot's is its mirror image).
///
/// The support frame is the world frame translated to the midpoint of the sole centres
/// (the returned phase's `origin`); `z` is the CoM height above it (m) and `zmp` the ZMP
/// knots `(t, X, Y)` in that frame (s, m), inside both soles' box
/// ([`SupportPolygon::double_support`]); `gravity` in m/s².
pub fn stand_phase(
    feet: [[f64; 3]; 2],
    sole: &SupportPolygon,
    z: ZSchedule,
    zmp: &[[f64; 3]],
    gravity: f64,
) -> Result<Phase, StandError> {
    for (field, p) in [("left", feet[0]), ("right", feet[1])] {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(StandError::NonFinite { field });
        }
    }
    let [l, r] = feet;
    if (l[2] - r[2]).abs() > crate::plan::PLAN_TOL {
        return Err(StandError::FeetNotLevel {
            left: l[2],
            right: r[2],
        });
    }
    let origin = [0.5 * (l[0] + r[0]), 0.5 * (l[1] + r[1]), l[2]];
    let polygon =
        SupportPolygon::double_support([l[0], l[1]], [r[0], r[1]], sole, [origin[0], origin[1]])
            .map_err(StandError::Zmp)?;
    let knots = ZmpKnots::new(zmp, &polygon).map_err(StandError::Zmp)?;
    let phase =
        SupportPhase::new(z.duration(), z, knots, polygon, gravity).map_err(StandError::Support)?;
    Ok(Phase {
        kind: PhaseKind::Stand { origin, phase },
        feet: [
            FootMotion::Planted(l),
            FootMotion::Planted([r[0], r[1], l[2]]),
        ],
    })
}

#[cfg(test)]
mod tests;
