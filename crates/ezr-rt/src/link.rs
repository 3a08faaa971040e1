//! The servo's connection to a driver: one small trait, [`DriverLink`], through which
//! [`Servo::cycle`](crate::servo::Servo::cycle) takes the newest sensor frame and hands over
//! the tick's messages. Every driver the loop runs against implements it:
//!
//! - the iceoryx2 ports of the real-time loop (`ipc::LoopPorts`, feature `ipc`): the
//!   frame is the newest sample from the driver process, the messages are published;
//! - the in-process rapier world (`ezr_sim::driver::SimDriver`): the messages are applied
//!   to the simulated robot, which takes one physics step, and its next frame is the new
//!   state;
//! - the mock driver ([`crate::driver::MockDriver`]): a kinematic echo.
//!
//! So the simulation's physics tests run the very tick a robot runs: the same frame checks,
//! feedback, control block and command, whichever side of a process boundary the driver is.

use crate::msg::{JointCommand, PlanTelemetry, SensorFrame, Status};

/// A driver as the servo tick sees it.
pub trait DriverLink {
    /// Write the newest sensor frame that arrived since the last call into `frame` and
    /// return `true`; `false` (and `frame` untouched) when none came. `now_ns` is the
    /// loop's clock (monotonic, ns), for drivers that stamp their frames with it.
    fn receive(&mut self, now_ns: u64, frame: &mut SensorFrame) -> bool;

    /// Whether the driver that sent `last` (the last frame received) still runs; asked
    /// only on a tick without a frame. The default: always.
    fn driver_alive(&self, last: &SensorFrame) -> bool {
        let _ = last;
        true
    }

    /// Hand over one tick's messages: the joint command, what the plan asked for, and the
    /// loop's health. Returns `false` when any could not be delivered (counted by the
    /// caller; the tick itself is not repeated).
    fn send(&mut self, command: &JointCommand, plan: &PlanTelemetry, status: &Status) -> bool;
}
