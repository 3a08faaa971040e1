//! Commanded gaits live: the gait sequencer designing the plan while the robot runs it,
//! commands taken at any tick ([`CommandedGait`]).
//!
//! A [`Config::live`](crate::task::Config::live) task has no plan made before the first
//! tick. The [`Sequencer`] runs [`CommandedGait::lead`] ticks of plan time ahead of the
//! controller, open loop (no feedback reaches it), and every phase it designs is appended
//! to the controller's rolling plan (and to its uncorrected copy) as soon as it exists.
//! What the controller changes in its own plan (touchdown restarts, re-shot heights, the
//! lift-off placement's foothold shifts) stays there: the shifts add up, and each phase
//! designed after one is moved by their sum ([`Phase::translated`]), as
//! [`Plan::translate_from`](ezr_core::plan::Plan::translate_from) moves the phases already
//! planned. So the sequencer's designs are the ones `plan_timeline` would make for the same
//! commands, each command arriving `lead` ticks later in the robot's time.
//!
//! Why a lead: a flight that ends early on contact
//! ([`ControlGains::touchdown_on_contact`](crate::control::ControlGains::touchdown_on_contact))
//! skips the controller up to a quarter of the flight ahead, and the phase after the one
//! it enters must have been designed by then. The lead is a quarter of the longest flight
//! the sequencer may design (the run's, the jump's or the hop's longest) and one tick, so
//! that the sequencer is never behind; after a skip it catches up by two sequencer ticks
//! per control tick.
//!
//! The torso: the whole-plan balance ([`crate::momentum::balanced_attitude`]) needs the
//! plan first. Here [`TorsoBalance`] balances it tick by tick on the sequencer's samples,
//! `lead` ticks ahead of the robot (one IK solve of the planned posture per tick, within
//! the control tick's IK budget), and the controller reads each tick's torso from a ring
//! of the last `2 lead + 2` ticks.
//!
//! Every loop in [`CommandedGait::feed`] is bounded: at most two sequencer ticks (each a
//! planner tick plus at most one O(1) phase design), at most
//! [`SEQUENCER_PHASES`](ezr_core::sequencer::SEQUENCER_PHASES) phases copied. Nothing
//! allocates after [`CommandedGait::new`].

use crate::control::{Controller, IK_TICK_BUDGET};
use crate::ik::solve_ignoring_limits;
use crate::kinematics::KinematicsData;
use crate::momentum::TorsoBalance;
use crate::robot::RobotModel;
use crate::task::PLAN_PHASES;
use ezr_core::Planner;
use ezr_core::plan::{Phase, Plan};
use ezr_core::planner::PushPhaseError;
use ezr_core::sequencer::{CommandError, CommandStatus, GaitCommand, Sequencer, SequencerError};
use nalgebra::{UnitQuaternion, Vector3};
use std::fmt;

/// Why [`CommandedGait::feed`] failed (the controller's tick then fails with it).
#[derive(Clone, Debug, PartialEq)]
pub enum FeedError {
    /// The sequencer could not design or step its plan.
    Sequencer(SequencerError),
    /// A designed phase did not fit the controller's plan (full, or refused).
    Push(PushPhaseError),
    /// A design replaced before it ran had been entered by the controller's plan already
    /// (it cannot while the lead holds: the sequencer replaces only a phase after its own).
    Entered {
        /// Its global index.
        index: usize,
    },
    /// The sequencer retired a phase before it was copied (it cannot while the lead
    /// holds: a phase is retired two phase boundaries after its design).
    Retired {
        /// Its global index.
        index: usize,
    },
}

impl fmt::Display for FeedError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FeedError::Sequencer(e) => write!(f, "gait sequencer: {e}"),
            FeedError::Push(e) => write!(f, "appending a designed phase: {e}"),
            FeedError::Entered { index } => {
                write!(
                    f,
                    "designed phase {index} was replaced after the control entered it"
                )
            }
            FeedError::Retired { index } => {
                write!(
                    f,
                    "designed phase {index} was retired before it was appended"
                )
            }
        }
    }
}
impl std::error::Error for FeedError {}

/// Why a command was not taken ([`crate::control::Controller::command`]).
#[derive(Clone, Debug, PartialEq)]
pub enum GaitCommandError {
    /// The task plans its gait before the first tick (not [`crate::task::Config::live`]):
    /// commands cannot change it.
    NotLive,
    /// The sequencer refused it (a value out of range); the previous command stays.
    Rejected(CommandError),
}

impl fmt::Display for GaitCommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GaitCommandError::NotLive => {
                write!(
                    f,
                    "this task's gait is planned ahead (not live): no command applies"
                )
            }
            GaitCommandError::Rejected(e) => write!(f, "{e}"),
        }
    }
}
impl std::error::Error for GaitCommandError {}

/// The sequencer running ahead of a controller's rolling plan (module docs).
#[derive(Clone, Debug)]
pub struct CommandedGait {
    sequencer: Box<Sequencer>,
    lead: u64,
    /// The sum of the controller's foothold shifts (world x-y, m).
    shift: [f64; 2],
    /// The sequencer's next phase (global index) not yet copied.
    copied: usize,
    /// The sequencer's replaced designs seen ([`Sequencer::replaced`]).
    replaced: u64,
    /// `None`: the torso upright.
    balance: Option<TorsoBalance>,
    /// The torso of plan tick `k` at `k % len`, and the newest tick written.
    torsos: Vec<UnitQuaternion<f64>>,
    newest: Option<u64>,
    data: KinematicsData,
    q: Vec<f64>,
    base: Vector3<f64>,
}

/// A planner over a plan that starts with `sequencer`'s phases so far (its rolling plan's
/// copy, global indices alike): the controller's plan for [`CommandedGait::prime`].
#[allow(clippy::result_large_err)]
pub fn planner_of<const N: usize>(sequencer: &Sequencer) -> Result<Planner<N>, FeedError> {
    let sp = sequencer.planner().plan();
    let mut plan = Plan::<N>::new(sp.dt(), sp.model(), sp.initial(), sp.phi0(), sp.gravity())
        .map_err(|e| FeedError::Push(PushPhaseError::Plan(e)))?;
    for i in 0..sp.len() {
        let phase = sp.phase(i).ok_or(FeedError::Retired { index: i })?;
        plan.push(*phase)
            .map_err(|e| FeedError::Push(PushPhaseError::Plan(e)))?;
    }
    Planner::new(*sequencer.planner().body(), plan)
        .map_err(|e| FeedError::Sequencer(SequencerError::Step(e)))
}

impl CommandedGait {
    /// A commanded gait from `sequencer` at its first tick, the robot standing in the
    /// posture `(base, q)` (m, rad) of its first sample, the torso balanced
    /// ([`TorsoBalance`] with the torso inertia `inertia`, the gait cycle `cycle` ticks) or,
    /// for `inertia` `None`, upright.
    pub fn new(
        model: &RobotModel,
        sequencer: Sequencer,
        base: Vector3<f64>,
        q: &[f64],
        inertia: Option<nalgebra::Matrix2<f64>>,
        cycle: Option<usize>,
    ) -> Self {
        let p = sequencer.params();
        let longest = p
            .flight_time
            .max(p.jump.max_flight_time)
            .max(p.hop.max_flight_time);
        // A flight ends at most a quarter early (see the module docs). Finite and positive:
        // SequencerParams::check holds for a built sequencer.
        let lead = ((0.25 * longest / p.dt).ceil() as u64).max(1) + 1;
        let ring = usize::try_from(2 * lead + 2).unwrap_or(usize::MAX);
        CommandedGait {
            lead,
            shift: [0.0; 2],
            copied: sequencer.planner().plan().len(),
            replaced: sequencer.replaced(),
            balance: inertia.map(|i| TorsoBalance::new(model, p.dt, i, cycle)),
            torsos: vec![UnitQuaternion::identity(); ring],
            newest: None,
            data: KinematicsData::new(model),
            q: q.to_vec(),
            base,
            sequencer: Box::new(sequencer),
        }
    }

    /// How far the sequencer runs ahead of the robot, ticks (module docs): a command takes
    /// effect at the sequencer's next feasible phase boundary, this much later for the
    /// robot.
    pub fn lead(&self) -> u64 {
        self.lead
    }

    /// The sequencer.
    pub fn sequencer(&self) -> &Sequencer {
        &self.sequencer
    }

    /// What the sequencer does about the newest command.
    pub fn status(&self) -> &CommandStatus {
        self.sequencer.status()
    }

    /// Whether the sequencer is done with every command so far, standing at rest between
    /// the feet ([`Sequencer::is_done`]).
    pub fn at_rest(&self) -> bool {
        self.sequencer.is_done()
    }

    /// Ask for `command` (see [`Sequencer::command`]).
    pub fn command(&mut self, command: GaitCommand) -> Result<(), CommandError> {
        self.sequencer.command(command)
    }

    /// The controller moved every foothold after its current flight by `d` (world x-y, m):
    /// the phases designed from now on move with them.
    pub fn note_shift(&mut self, d: [f64; 2]) {
        self.shift[0] += d[0];
        self.shift[1] += d[1];
    }

    /// The torso orientation (world) of plan tick `tick`, when worked out (`None`: upright,
    /// or a tick not in the ring).
    pub fn torso(&self, tick: u64) -> Option<UnitQuaternion<f64>> {
        let newest = self.newest?;
        let len = self.torsos.len() as u64;
        if self.balance.is_none() || tick > newest || newest - tick >= len {
            return None;
        }
        self.torsos.get((tick % len) as usize).copied()
    }

    /// The phases the sequencer designed since the last call, moved by the shifts so far,
    /// appended to `planner` and `nominal`.
    // The error holds the sequencer's (as large as its phases): failing, the loop goes safe.
    #[allow(clippy::result_large_err)]
    fn copy_phases<const N: usize>(
        &mut self,
        planner: &mut Planner<N>,
        nominal: &mut Planner<N>,
    ) -> Result<(), FeedError> {
        // A design replaced before it ran (a command to move while standing settled): the
        // newest phase copied is another now. It is after the sequencer's current phase,
        // so neither plan has entered it.
        if self.sequencer.replaced() != self.replaced {
            self.replaced = self.sequencer.replaced();
            let index = self.copied.saturating_sub(1);
            if planner.pop_phase().is_none() || nominal.pop_phase().is_none() {
                return Err(FeedError::Entered { index });
            }
            self.copied = index;
        }
        let len = self.sequencer.planner().plan().len();
        while self.copied < len {
            let Some(phase) = self.sequencer.planner().plan().phase(self.copied) else {
                return Err(FeedError::Retired { index: self.copied });
            };
            let phase: Phase = phase.translated(self.shift);
            planner.retire_done();
            nominal.retire_done();
            planner.push_phase(phase).map_err(FeedError::Push)?;
            nominal.push_phase(phase).map_err(FeedError::Push)?;
            self.copied += 1;
        }
        Ok(())
    }

    /// Balance the torso on the sequencer's current sample: one IK solve within the
    /// control tick's budget; a solve that does not converge keeps the torso turning at its
    /// rate.
    fn balance_tick(&mut self, model: &RobotModel) {
        let s = *self.sequencer.current();
        let Some(balance) = self.balance.as_mut() else {
            return;
        };
        let mut target = Controller::<PLAN_PHASES>::target(&s, [0.0; 2]);
        target.base_rotation = balance.provisional() * target.base_rotation;
        let mut budget = IK_TICK_BUDGET;
        let torso = match solve_ignoring_limits(
            model,
            &mut self.data,
            &target,
            &mut self.base,
            &mut self.q,
            &mut budget,
        ) {
            Ok(_) => balance.update(model, &self.data),
            Err(_) => balance.skip(),
        };
        let len = self.torsos.len() as u64;
        if let Some(slot) = self.torsos.get_mut((s.tick % len) as usize) {
            *slot = torso;
        }
        self.newest = Some(s.tick);
    }

    /// One sequencer tick (its design at a phase boundary) and the torso balanced on it.
    #[allow(clippy::result_large_err)]
    fn step(&mut self, model: &RobotModel) -> Result<(), FeedError> {
        self.sequencer
            .advance([0.0; 2])
            .map_err(FeedError::Sequencer)?;
        self.balance_tick(model);
        Ok(())
    }

    /// Keep the sequencer `lead` ticks of plan time ahead of `planner` (at most two of its
    /// ticks now), balance the torso on each of its samples, and append what it designed
    /// to `planner` and `nominal` (its uncorrected copy).
    #[allow(clippy::result_large_err)]
    pub fn feed<const N: usize>(
        &mut self,
        model: &RobotModel,
        planner: &mut Planner<N>,
        nominal: &mut Planner<N>,
    ) -> Result<(), FeedError> {
        for _ in 0..2 {
            if self.sequencer.current().tick > planner.current().tick + self.lead {
                break;
            }
            self.step(model)?;
        }
        self.copy_phases(planner, nominal)
    }

    /// Run the sequencer its lead ahead of a planner at its first tick (the set-up, before
    /// the robot moves: `lead` sequencer ticks) and copy what it designed.
    #[allow(clippy::result_large_err)]
    pub fn prime<const N: usize>(
        &mut self,
        model: &RobotModel,
        planner: &mut Planner<N>,
        nominal: &mut Planner<N>,
    ) -> Result<(), FeedError> {
        self.balance_tick(model);
        while self.sequencer.current().tick < planner.current().tick + self.lead {
            self.step(model)?;
        }
        self.copy_phases(planner, nominal)
    }
}
