//! Contact thresholds: every force level at which the runtime, the simulation or its metrics
//! decide whether a foot touches the ground, named once here with the reason for its value.
//!
//! They answer different questions, so they differ: when the controller may trust a foot
//! to carry the body (well above sensor noise), when a centre of pressure can be computed
//! at all (a division by the force), when the robot is in the air for the flight count, and
//! which samples are loaded enough for ZMP statistics.

/// Vertical force (N) at which the control block counts a planned stance foot as down
/// (touchdown latch, the stance sole's heading, the soft landing servo): 20 N is about 4 %
/// of the shipped robot's weight, far above a foot force sensor's noise (a few N) and
/// below the first millisecond of a landing impact (hundreds of N), so one noisy sample
/// neither latches a touchdown nor misses one.
pub const FOOT_LOADED_FORCE: f64 = 20.0;

/// Vertical force (N) of one foot's wrench below which no centre of pressure is computed
/// from it: the CoP is moment / force, and at 1 N a moment error of 0.01 N·m (a typical
/// 6-axis sensor's noise) already moves it 1 cm.
pub const COP_MIN_FORCE: f64 = 1.0;

/// Total vertical ground force (N) below which the simulation's metrics count the robot as
/// airborne (a flight is at least [`FLIGHT_MIN_DURATION`] below it): above the physics
/// engine's residual contact forces of a foot that is leaving the ground, below any
/// force that supports the body.
pub const AIRBORNE_FORCE: f64 = 5.0;

/// Shortest span (s) below [`AIRBORNE_FORCE`] that counts as a flight: ten 1 ms ticks, so
/// a foot bouncing for a tick or two at touchdown is no flight.
pub const FLIGHT_MIN_DURATION: f64 = 0.010;

/// Share of the robot's weight the feet must carry for a support sample to enter the ZMP
/// statistics: at touchdown and lift-off the ground force passes through zero and the
/// centre of pressure of a lightly loaded foot says nothing about balance.
pub const LOADED_SUPPORT_SHARE: f64 = 0.1;

/// Contact force (N) below which the physics engine's contact impulse counts as none (its
/// solver's round-off on a resting contact that carries nothing).
pub const SOLVER_FORCE_EPS: f64 = 1e-6;

/// Contact points of the physics engine may lie this far (m) outside a box's faces (its
/// contact skin and prediction distance); a ZMP within it of the sole's edge counts as on
/// the edge, i.e. inside the (closed) support polygon.
pub const CONTACT_SKIN: f64 = 0.002;
