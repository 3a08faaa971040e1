//! The whole-body angular momentum of the planned motion, and the ZMP it gives the plan
//! ([`crate::task::PlannerKind::WholeBody`]).
//!
//! A rigid-body or point-mass plan states the ZMP of its own model. The robot realizing
//! the planned CoM and feet through its joints has an angular momentum about the CoM that
//! the model does not have: the legs' segments turn as they crouch and extend, a swing leg
//! swings. Its rate `L̇` moves the real ZMP by `δ = (−L̇_y, L̇_x) / F` (`F` the vertical
//! ground force, the CoM part being exact: the linear momentum is `m ċ` whatever the
//! limbs do). Measured in the simulation on the paper's jump, the legs' extension before
//! lift-off builds 1.6 kg·m²/s about the pitch axis, and the measured ZMP moved 10-20 mm
//! towards the heel, as `δ` says.
//!
//! Moving the CoM to hold the ZMP at the reference against `δ` is no remedy: on the
//! jump's pole an offset of the ZMP lets the inverted pendulum diverge (tried: the plan
//! ran out of the legs' reach within two jumps). Instead the plan states the ZMP its whole
//! body really has, "ZMP resolution" with the whole body's angular momentum in place of
//! the model's: the same CoM and feet, the planned ZMP `model ZMP + δ`. The ZMP stabilizer
//! then corrects deviations from the ZMP the motion needs, instead of pushing against it.
//!
//! The table is computed once, before the robot moves, for the plan as planned (a run's
//! touchdown restarts from the measured state change the motion it was made for): the IK of each tick's planned
//! sample (the torso at the attitude the support control commands: upright, or the
//! balanced table), each link's velocity from
//! consecutive postures, the centroidal angular momentum `L` ([`momentum`]), its rate by
//! central difference and `δ` ([`Feedforward`]): one `[f64; 2]` per tick, read each tick
//! by [`crate::control::Controller`] (no work in the tick).
//!
//! # The balanced torso
//!
//! The other remedy makes the motion fit the model instead of the model fit the motion:
//! the torso's roll and pitch become free, and [`balanced_attitude`] turns it, tick by tick,
//! so that the whole-body `L` about the CoM stays zero in roll and pitch, the point mass's
//! (and, on the jump's pole, EZR's) own angular momentum. The planned ZMP is then the
//! ZMP the commanded motion really has, with no shift, and the robot leaves the ground
//! without the angular momentum that pitched it 3° forward in every flight. A run's legs
//! carry a mean momentum over each gait cycle that no periodic torso motion cancels: there
//! `L` is balanced about that mean instead, in flight and support alike. The torso
//! orientation is a table, one per tick, read like `δ`.

use crate::ik::IkError;
use crate::kinematics::{KinematicsData, centroidal_inertia, com};
use crate::robot::RobotModel;
use crate::task::{PLAN_PHASES, WalkError, walk_plan_with};
use ezr_core::Planner;
use ezr_core::plan::PhaseKind;
use ezr_core::zmp_reference::SupportPolygon;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use std::fmt;
use std::sync::Arc;

/// The longest plan the feed-forward is computed for, ticks. The table keeps 16 bytes per
/// tick; computing it takes about 72 bytes per tick at its peak (72 MB at this cap).
pub const FEEDFORWARD_MAX_TICKS: u64 = 1_000_000;

/// Share of the robot's weight below which no shift is computed: at touchdown and lift-off
/// the force passes through zero and `L̇ / F` grows without bound. The value is a choice
/// measured on the shipped robot, not derived: at 0.2 (the ZMP statistics' threshold) the
/// shift reached 0.24 m in the jump's last ticks before lift-off, and the ZMP stabilizer
/// following it made the largest ZMP error 236 mm instead of 131 mm; at 0.5 it stays within
/// the sole on both shipped robots and Talos. Only the whole-body model uses it.
pub const FEEDFORWARD_MIN_FORCE_SHARE: f64 = 0.5;

/// Iterations of [`balanced_attitude`]. A choice measured on the shipped robot's jump:
/// the largest roll or pitch `L` of the walked plan falls from 1.85 (upright) to 0.24
/// kg·m²/s after 4; it stalls at 0.11 (the ticks around touchdown and lift-off) after 8
/// to 12, and tracks no better (ZMP error RMS 22.3 mm against 20.5 after 4).
pub const ATTITUDE_ITERATIONS: usize = 4;

/// Why the feed-forward could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum FeedforwardError {
    /// The plan is longer than [`FEEDFORWARD_MAX_TICKS`].
    TooLong {
        /// Its ticks.
        ticks: u64,
    },
    /// A planned posture is out of the legs' reach.
    Ik {
        /// Plan time, s.
        t: f64,
        /// The IK's error.
        error: IkError,
    },
    /// The planner refused a tick.
    Plan(String),
}

impl fmt::Display for FeedforwardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FeedforwardError::TooLong { ticks } => write!(
                f,
                "the whole-body feed-forward is computed for plans of at most {FEEDFORWARD_MAX_TICKS} ticks; this one has {ticks}"
            ),
            FeedforwardError::Ik { t, error } => {
                write!(f, "whole-body feed-forward: at t = {t:.3} s: {error}")
            }
            FeedforwardError::Plan(e) => write!(f, "whole-body feed-forward: planner: {e}"),
        }
    }
}
impl std::error::Error for FeedforwardError {}

impl From<WalkError> for FeedforwardError {
    fn from(e: WalkError) -> Self {
        match e {
            WalkError::OutOfReach { t, error } => FeedforwardError::Ik { t, error },
            WalkError::Plan(e) => FeedforwardError::Plan(e),
        }
    }
}

/// The angular momentum about the whole-body CoM (world axes, kg·m²/s) of the motion from
/// the posture whose link poses `a` holds to `b`'s in `dt` seconds, at its midpoint: each
/// link's velocity and angular velocity by finite difference, `L = Σ Rᵢ Iᵢ Rᵢᵀ ωᵢ + mᵢ (cᵢ −
/// c) × (vᵢ − v_c)` with the links' CoMs `cᵢ` and the inertias at the midpoint.
pub fn momentum(
    model: &RobotModel,
    a: &KinematicsData,
    b: &KinematicsData,
    dt: f64,
) -> Vector3<f64> {
    let (ca, cb) = (com(model, a), com(model, b));
    let c = 0.5 * (ca + cb);
    let vc = (cb - ca) / dt;
    let mut l = Vector3::zeros();
    for (i, link) in model.links.iter().enumerate() {
        let (pa, pb) = (&a.link_poses[i], &b.link_poses[i]);
        let xa = (pa * Point3::from(link.com)).coords;
        let xb = (pb * Point3::from(link.com)).coords;
        let v = (xb - xa) / dt;
        let x = 0.5 * (xa + xb);
        // ω from the relative rotation (world axes), its inertia at the midpoint rotation.
        let w = (pb.rotation * pa.rotation.inverse()).scaled_axis() / dt;
        let r = pa.rotation.slerp(&pb.rotation, 0.5).to_rotation_matrix();
        let iw = r.matrix() * link.inertia * r.matrix().transpose();
        l += iw * w + link.mass * (x - c).cross(&(v - vc));
    }
    l
}

/// The plan's ticks, at most [`FEEDFORWARD_MAX_TICKS`].
fn plan_ticks(planner: &Planner<PLAN_PHASES>) -> Result<usize, FeedforwardError> {
    let ticks = planner.sample_count() as u64;
    if ticks > FEEDFORWARD_MAX_TICKS {
        return Err(FeedforwardError::TooLong { ticks });
    }
    Ok(ticks as usize)
}

/// What [`walk_momenta`] calls each tick with: the sample, the posture and the momentum
/// since the last tick (kg·m²/s).
type MomentumVisit<'a> = dyn FnMut(&ezr_core::Sample, &KinematicsData, Option<Vector3<f64>>) + 'a;

/// Walk `planner`'s plan from the posture `q` (rad) with the torso of `attitude` (upright
/// for `None`), calling `visit` with each tick's sample, posture and the angular momentum
/// ([`momentum`]) of the motion from the last tick's posture to this one (`None` at the
/// first tick).
fn walk_momenta(
    model: &RobotModel,
    planner: &Planner<PLAN_PHASES>,
    q: &[f64],
    attitude: Option<&Attitude>,
    visit: &mut MomentumVisit,
) -> Result<(), FeedforwardError> {
    let dt = planner.plan().dt();
    let mut last = KinematicsData::new(model);
    let mut first = true;
    let mut p = *planner;
    let torso =
        |s: &ezr_core::Sample| attitude.map_or(UnitQuaternion::identity(), |a| a.at(s.tick));
    walk_plan_with(model, &mut p, q, &torso, &mut |s, data, _| {
        let l = (!first).then(|| momentum(model, &last, data, dt));
        first = false;
        visit(s, data, l);
        last.link_poses.copy_from_slice(&data.link_poses);
        last.link_moments.copy_from_slice(&data.link_moments);
    })?;
    Ok(())
}

/// The whole-body ZMP shift `δ` of a plan's motion, one per tick from the plan's first (see
/// the module documentation). Cheap to clone (shared).
#[derive(Clone, Debug, PartialEq)]
pub struct Feedforward {
    /// `δ` of the sample of tick `k`, world axes, m.
    offsets: Arc<Vec<[f64; 2]>>,
}

impl Feedforward {
    /// `δ` of the sample of tick `tick`, m (zero past the table).
    pub fn at(&self, tick: u64) -> [f64; 2] {
        usize::try_from(tick)
            .ok()
            .and_then(|k| self.offsets.get(k))
            .copied()
            .unwrap_or([0.0; 2])
    }

    /// The table's length, ticks.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// `true` for an empty table.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }
}

/// Walk `planner` (at its first tick) from the posture `q` (rad) and compute the ZMP shift
/// of its whole-body motion (see the module documentation), the shifted ZMP kept on the
/// stance `sole` (support frame, m).
pub fn feedforward(
    model: &RobotModel,
    planner: &Planner<PLAN_PHASES>,
    q: &[f64],
    sole: &SupportPolygon,
    attitude: Option<&Attitude>,
) -> Result<Feedforward, FeedforwardError> {
    let n = plan_ticks(planner)?;
    let dt = planner.plan().dt();
    let weight = planner.body().mass() * planner.body().gravity();
    // Each tick's planned ZMP (support frame, m; `None` in flight) and vertical force (N),
    // and the momentum between consecutive ticks.
    let mut samples: Vec<(Option<[f64; 2]>, f64)> = Vec::with_capacity(n);
    let mut l_mid: Vec<Vector3<f64>> = Vec::with_capacity(n);
    walk_momenta(model, planner, q, attitude, &mut |s, _, l| {
        l_mid.extend(l);
        samples.push((s.zmp, s.grf_z));
    })?;
    // L̇ at tick k from the momenta at k − ½ and k + ½; δ = (−L̇_y, L̇_x) / F, the ZMP
    // kept on the sole (beyond it, the rest of L̇ turns the robot about the sole's edge).
    let mut offsets = vec![[0.0; 2]; n];
    for k in 1..samples.len().saturating_sub(1) {
        let (Some(z), f) = samples[k] else { continue };
        if f < FEEDFORWARD_MIN_FORCE_SHARE * weight {
            continue;
        }
        let ld = (l_mid[k] - l_mid[k - 1]) / dt;
        let w = sole.clamp([z[0] - ld.y / f, z[1] + ld.x / f]);
        offsets[k] = [w[0] - z[0], w[1] - z[1]];
    }
    Ok(Feedforward {
        offsets: Arc::new(offsets),
    })
}

/// The torso orientation of each tick of a plan with which its whole-body motion has no
/// angular momentum about the CoM in roll and pitch (a run's: none about its mean over a
/// gait cycle; [`balanced_attitude`]). Cheap to clone (shared).
#[derive(Clone, Debug, PartialEq)]
pub struct Attitude {
    /// Tick of the plan's first sample.
    first_tick: u64,
    /// The torso (base) orientation of tick `first_tick + k`, world.
    table: Arc<Vec<UnitQuaternion<f64>>>,
}

impl Attitude {
    /// The torso orientation of the sample of tick `tick`, world (the first or the last
    /// entry outside the table; upright for an empty one).
    pub fn at(&self, tick: u64) -> UnitQuaternion<f64> {
        let k = usize::try_from(tick.saturating_sub(self.first_tick)).unwrap_or(usize::MAX);
        self.table
            .get(k)
            .or(self.table.last())
            .copied()
            .unwrap_or_else(UnitQuaternion::identity)
    }

    /// The table's length, ticks.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// `true` for an empty table.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The largest roll or pitch of the table, rad.
    pub fn max_tilt(&self) -> f64 {
        self.table
            .iter()
            .map(|r| {
                let (roll, pitch, _) = r.euler_angles();
                roll.abs().max(pitch.abs())
            })
            .fold(0.0, f64::max)
    }
}

/// The largest roll or pitch component of the whole-body angular momentum about the CoM
/// (kg·m²/s) over the walk of `planner` from `q` (rad) with the torso oriented by
/// `attitude` (upright for `None`), the same walk [`balanced_attitude`] balances.
pub fn max_tilt_momentum(
    model: &RobotModel,
    planner: &Planner<PLAN_PHASES>,
    q: &[f64],
    attitude: Option<&Attitude>,
) -> Result<f64, FeedforwardError> {
    plan_ticks(planner)?;
    let mut worst: f64 = 0.0;
    walk_momenta(model, planner, q, attitude, &mut |_, _, l| {
        if let Some(l) = l {
            worst = worst.max(l.x.abs()).max(l.y.abs());
        }
    })?;
    Ok(worst)
}

/// The balanced torso of `planner`'s plan walked from the posture `q` (rad): see the
/// module documentation.
///
/// Fixed-point iteration, [`ATTITUDE_ITERATIONS`] times: walk the plan with the torso of
/// the last iterate, compute each tick's angular momentum `L` and composite inertia `I_c`
/// about the CoM, and turn the torso of every later tick by `−∫ I_c⁻¹ L dt` (roll and
/// pitch only: the stance control owns the heading). A whole-body turn at rate `ω` adds
/// `I_c ω` to `L`; turning the torso alone with the feet held adds less, hence the
/// iterations. Each costs one IK walk of the plan, before the robot moves.
///
/// A periodic gait (a run: [`gait_cycle_ticks`]) balances `L` about its mean over one
/// gait cycle, centred on the tick, instead of about zero (the turn rate `I_c⁻¹ L` about
/// its mean, so that each iteration's turn is periodic). The legs' motion over a cycle
/// has a mean pitch momentum that no periodic torso motion cancels: balanced to zero, the
/// torso turned on by the mean's integral, 26° within the shipped robot's ten strides, and
/// the second robot's run went out of the legs' reach at 2.37 s. About the mean the torso
/// swings within each stride (−3.3° to 6.6° on the shipped robot) and the plan's `L` stays
/// nearer that mean in flight and in support alike, as the point-mass ZMP assumes: the
/// largest roll or pitch `L` of the walked run falls from 7.6 kg·m²/s (upright: 9.4
/// gained in each stance, 6.9 lost in each flight) to 2.3 (second robot: 2.9 to 0.8).
pub fn balanced_attitude(
    model: &RobotModel,
    planner: &Planner<PLAN_PHASES>,
    q: &[f64],
) -> Result<Attitude, FeedforwardError> {
    let n = plan_ticks(planner)?;
    let dt = planner.plan().dt();
    let first_tick = planner.current().tick;
    let cycle = gait_cycle_ticks(planner);
    let mut att = Attitude {
        first_tick,
        table: Arc::new(vec![UnitQuaternion::identity(); n]),
    };
    // Roll and pitch of each tick (rad), small enough to add up as a rotation vector.
    let mut tilt = vec![Vector3::<f64>::zeros(); n];
    let mut l_mid: Vec<Vector3<f64>> = Vec::with_capacity(n);
    let mut inertia = Vec::with_capacity(n);
    for _ in 0..ATTITUDE_ITERATIONS {
        l_mid.clear();
        inertia.clear();
        walk_momenta(model, planner, q, Some(&att), &mut |_, data, l| {
            l_mid.extend(l);
            inertia.push(centroidal_inertia(model, data));
        })?;
        // Each tick's turn rate `I_c⁻¹ L` (roll and pitch); a periodic gait's about its
        // centred mean over a cycle, so that what it adds to the torso is periodic too.
        let mut rate: Vec<Vector3<f64>> = l_mid
            .iter()
            .zip(&inertia)
            .map(|(l, i)| {
                // A composite inertia is positive definite; a degenerate one turns nothing.
                let w = i.try_inverse().map_or_else(Vector3::zeros, |inv| inv * l);
                Vector3::new(w.x, w.y, 0.0)
            })
            .collect();
        if let Some(w) = cycle {
            about_centred_mean(&mut rate, w);
        }
        let mut turn = Vector3::zeros();
        for (k, t) in tilt.iter_mut().enumerate() {
            *t += turn;
            if let Some(w) = rate.get(k) {
                turn -= w * dt;
            }
        }
        att.table = Arc::new(
            tilt.iter()
                .map(|t| UnitQuaternion::from_scaled_axis(*t))
                .collect(),
        );
    }
    Ok(att)
}

/// Time constant of [`TorsoBalance`]'s rate filter, s. A choice measured on the shipped
/// robot's example command timeline (straight, its turn taken out): unfiltered, the rate
/// computed from the provisional posture oscillated and the walk left the legs' reach at
/// 1.44 s; at 5 ms, 10 ms and 20 ms the 1 m/s run ran, 10 ms with the lowest tipping
/// (ZMP error RMS 16.7 mm, tipping 1.3 %, as the whole-plan balance's 15.2 mm and 1.3 %);
/// 30 ms lagged (28.1 mm).
pub const BALANCE_RATE_TIME: f64 = 0.01;

/// The balanced torso worked out tick by tick from the motion so far (causal): what a
/// plan designed while it runs (commands arriving live) allows, where
/// [`balanced_attitude`] needs the whole plan first.
///
/// Each tick the posture is solved with the torso at [`provisional`](Self::provisional)
/// (the last tick's turned on at its rate), then [`update`](Self::update) takes the angular
/// momentum `L` about the CoM of the motion from the last tick's posture to this one
/// ([`momentum`]), takes out what the torso's own turn added (`I_t ω`, with `I_t` the
/// momentum a unit roll or pitch rate of the torso adds with the CoM and the soles held:
/// [`torso_inertia`]), and turns the torso's roll and pitch rate towards the one that
/// cancels the rest, `ω = −I_t⁻¹ L_limbs`, through a first-order filter of
/// [`BALANCE_RATE_TIME`]; the tick's torso is the last one turned at that rate. The
/// posture it was solved with differs from it by the rate's change over one tick.
///
/// A periodic gait (`cycle`: its gait cycle's ticks) balances the limbs' momentum about
/// its trailing mean over one cycle (see [`balanced_attitude`] for why a run cannot be
/// balanced about zero), and the tilt leaks back to upright with that cycle's time
/// constant, so that what the mean lets through does not wind the torso up.
///
/// Preallocated at [`new`](Self::new): [`update`](Self::update) allocates nothing; O(links
/// + 1) per tick.
#[derive(Clone, Debug)]
pub struct TorsoBalance {
    dt: f64,
    /// `I_t⁻¹` (roll and pitch, world axes), kg⁻¹·m⁻².
    inv: nalgebra::Matrix2<f64>,
    /// `I_t`, kg·m².
    inertia: nalgebra::Matrix2<f64>,
    last: KinematicsData,
    have_last: bool,
    /// Roll and pitch of the torso (world axes, rad, as a rotation vector) and its rate
    /// from this tick to the next, rad/s.
    tilt: Vector3<f64>,
    rate: Vector3<f64>,
    /// The last cycle's limb momenta (a ring) and their sum.
    limbs: Vec<nalgebra::Vector2<f64>>,
    next: usize,
    filled: usize,
    sum: nalgebra::Vector2<f64>,
}

impl TorsoBalance {
    /// A balance at control period `dt` (s) starting upright at rest, with the torso's
    /// inertia `inertia` ([`torso_inertia`]; one not invertible balances nothing); `cycle`:
    /// a periodic gait's cycle, ticks (`None` or below 2: balanced about zero, no leak).
    pub fn new(
        model: &RobotModel,
        dt: f64,
        inertia: nalgebra::Matrix2<f64>,
        cycle: Option<usize>,
    ) -> Self {
        let w = cycle.filter(|&w| w > 1).unwrap_or(0);
        TorsoBalance {
            dt,
            inv: inertia
                .try_inverse()
                .unwrap_or_else(nalgebra::Matrix2::zeros),
            inertia,
            last: KinematicsData::new(model),
            have_last: false,
            tilt: Vector3::zeros(),
            rate: Vector3::zeros(),
            limbs: vec![nalgebra::Vector2::zeros(); w],
            next: 0,
            filled: 0,
            sum: nalgebra::Vector2::zeros(),
        }
    }

    /// The torso's tilt to solve the next tick's posture with (world axes; roll and pitch
    /// on top of the plan's heading): the last tick's, turned on at its rate.
    pub fn provisional(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_scaled_axis(self.tilt + self.rate * self.dt)
    }

    /// A tick without a posture (its IK did not converge): the torso turns on at its rate,
    /// and the next posture's momentum is taken from the one after it.
    pub fn skip(&mut self) -> UnitQuaternion<f64> {
        self.tilt += self.rate * self.dt;
        self.have_last = false;
        UnitQuaternion::from_scaled_axis(self.tilt)
    }

    /// Take this tick's posture `data` (its forward kinematics, solved with
    /// [`provisional`](Self::provisional)) and return the tick's torso: the last tick's
    /// turned at the rate that cancels the limbs' momentum from the last tick's posture to
    /// this one (a non-finite momentum, from a degenerate posture, keeps the rate).
    pub fn update(&mut self, model: &RobotModel, data: &KinematicsData) -> UnitQuaternion<f64> {
        if self.have_last {
            let l = momentum(model, &self.last, data, self.dt);
            // The provisional posture turned the torso at the last rate.
            let w = nalgebra::Vector2::new(self.rate.x, self.rate.y);
            let mut limbs = nalgebra::Vector2::new(l.x, l.y) - self.inertia * w;
            if limbs.iter().all(|v| v.is_finite()) {
                let n = self.limbs.len();
                if n > 0 {
                    let old = self.limbs[self.next];
                    self.limbs[self.next] = limbs;
                    self.next = (self.next + 1) % n;
                    if self.filled == n {
                        self.sum -= old;
                    } else {
                        self.filled += 1;
                    }
                    self.sum += limbs;
                    limbs -= self.sum / self.filled as f64;
                    self.tilt *= 1.0 - 1.0 / n as f64;
                }
                let w = -(self.inv * limbs);
                let a = self.dt / (BALANCE_RATE_TIME + self.dt);
                self.rate += a * (Vector3::new(w.x, w.y, 0.0) - self.rate);
            }
            self.tilt += self.rate * self.dt;
        }
        self.last.link_poses.copy_from_slice(&data.link_poses);
        self.last.link_moments.copy_from_slice(&data.link_moments);
        self.have_last = true;
        UnitQuaternion::from_scaled_axis(self.tilt)
    }
}

/// The roll and pitch angular momentum about the CoM (world axes, kg·m²/s) a unit roll or
/// pitch rate of the torso adds to the posture `(base, q)` solving `target` when the CoM
/// and the soles are held (the other joints follow through the IK): by finite difference,
/// two IK solves of a small tilt. The columns are the roll and the pitch rates'.
pub fn torso_inertia(
    model: &RobotModel,
    target: &crate::ik::IkTarget,
    base: &Vector3<f64>,
    q: &[f64],
) -> Result<nalgebra::Matrix2<f64>, IkError> {
    const TURN: f64 = 1e-3;
    let mut a = KinematicsData::new(model);
    let (mut b0, mut q0) = (*base, q.to_vec());
    let mut budget = crate::ik::IkBudget::OFFLINE;
    crate::ik::solve_ignoring_limits(model, &mut a, target, &mut b0, &mut q0, &mut budget)?;
    let mut out = nalgebra::Matrix2::zeros();
    for (col, axis) in [Vector3::x(), Vector3::y()].into_iter().enumerate() {
        let mut t = *target;
        t.base_rotation = UnitQuaternion::from_scaled_axis(axis * TURN) * target.base_rotation;
        let (mut b1, mut q1) = (b0, q0.clone());
        let mut b = KinematicsData::new(model);
        let mut budget = crate::ik::IkBudget::OFFLINE;
        crate::ik::solve_ignoring_limits(model, &mut b, &t, &mut b1, &mut q1, &mut budget)?;
        // The momentum of turning by TURN in one second: per unit rate.
        let l = momentum(model, &a, &b, 1.0) / TURN;
        out[(0, col)] = l.x;
        out[(1, col)] = l.y;
    }
    Ok(out)
}

/// The torso of [`TorsoBalance`] over `planner`'s whole plan walked from `q` (rad), as a
/// table like [`balanced_attitude`]'s: one walk, each tick's torso from the ticks before
/// it only; `cycle` as [`TorsoBalance::new`], the torso's inertia that of the plan's
/// first sample ([`torso_inertia`]).
pub fn causal_attitude(
    model: &RobotModel,
    planner: &Planner<PLAN_PHASES>,
    q: &[f64],
    cycle: Option<usize>,
) -> Result<Attitude, FeedforwardError> {
    let n = plan_ticks(planner)?;
    let s0 = planner.current();
    let target = crate::control::Controller::<PLAN_PHASES>::target(s0, [0.0; 2]);
    let base = Vector3::new(s0.com.p[0], s0.com.p[1], s0.com.p[2] + 0.02);
    let inertia = torso_inertia(model, &target, &base, q)
        .map_err(|error| FeedforwardError::Ik { t: s0.t, error })?;
    let balance = std::cell::RefCell::new(TorsoBalance::new(
        model,
        planner.plan().dt(),
        inertia,
        cycle,
    ));
    let mut table = Vec::with_capacity(n);
    let mut p = *planner;
    walk_plan_with(
        model,
        &mut p,
        q,
        &|_| balance.borrow().provisional(),
        &mut |_, data, _| {
            table.push(balance.borrow_mut().update(model, data));
        },
    )?;
    Ok(Attitude {
        first_tick: planner.current().tick,
        table: Arc::new(table),
    })
}

/// The ticks (of `plan().dt()`) of one gait cycle of a periodic gait's plan (two strides,
/// one per foot): from its first support phase with an orbit target to its third, or twice
/// its first stride (that support phase and the next phase) in a run of one or two strides.
/// `None` for a plan with no such phase (jumps and hops: their support phases have no orbit
/// target).
pub fn gait_cycle_ticks(planner: &Planner<PLAN_PHASES>) -> Option<usize> {
    let plan = planner.plan();
    let mut periodic = (0..plan.len()).filter(|&i| {
        matches!(
            plan.phase(i).map(|p| &p.kind),
            Some(PhaseKind::Support { phase, .. }) if phase.orbit().is_some()
        )
    });
    let first = periodic.next()?;
    let ticks: u64 = match periodic.nth(1) {
        Some(third) => (first..third).map(|i| plan.phase_ticks(i)).sum(),
        None => {
            2 * (first..(first + 2).min(plan.len()))
                .map(|i| plan.phase_ticks(i))
                .sum::<u64>()
        }
    };
    usize::try_from(ticks).ok().filter(|&t| t > 1)
}

/// Each entry of `l` less the mean of the entries within `window / 2` of it (fewer within
/// half a window of either end, where the mean is one-sided): less its centred moving
/// mean, O(n) by prefix sums.
fn about_centred_mean(l: &mut [Vector3<f64>], window: usize) {
    let n = l.len();
    let mut sum = Vec::with_capacity(n + 1);
    let mut acc = Vector3::zeros();
    sum.push(acc);
    for v in l.iter() {
        acc += v;
        sum.push(acc);
    }
    let half = window / 2;
    for (k, v) in l.iter_mut().enumerate() {
        let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
        *v -= (sum[b] - sum[a]) / (b - a) as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{centroidal_inertia, forward};
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn posture(model: &RobotModel) -> (Vec<f64>, Isometry3<f64>) {
        let q = crate::setup::bent_knees(model, 0.6);
        (q, Isometry3::translation(0.1, -0.2, 0.8))
    }

    #[test]
    fn the_centred_mean_of_a_periodic_signal_is_its_constant_part() {
        // A slow ramp plus a sine of period `w`: a centred period's mean is the ramp's value
        // at the tick, so away from the ends what is left is the sine (an odd window of w + 1
        // ticks holds one sample twice: its bias is at most a (w+1)-th of the amplitude). A
        // mean over the whole signal, or over a window that is not centred, leaves part of
        // the ramp.
        let w = 100;
        let f = |k: usize| {
            1.5 + 0.01 * k as f64 + (2.0 * std::f64::consts::PI * k as f64 / w as f64).sin()
        };
        let mut l: Vec<Vector3<f64>> = (0..5 * w).map(|k| Vector3::new(0.0, f(k), 2.0)).collect();
        about_centred_mean(&mut l, w);
        for (k, v) in l.iter().enumerate().skip(w).take(3 * w) {
            let want = f(k) - 1.5 - 0.01 * k as f64;
            assert!(
                (v.y - want).abs() < 2.0 / w as f64,
                "{k}: {} vs {want}",
                v.y
            );
            assert!(v.z.abs() < 1e-12 && v.x.abs() < 1e-12);
        }
    }

    #[test]
    fn a_rigid_turn_of_the_whole_body_has_the_composite_inertia_times_its_rate() {
        let m = RobotModel::default_robot().unwrap();
        let (q, base) = posture(&m);
        let mut a = KinematicsData::new(&m);
        forward(&m, &mut a, &base, &q);
        let c = com(&m, &a);
        let i = centroidal_inertia(&m, &a);
        let dt = 1e-4;
        // Turn the whole posture about its CoM by ω·dt (frozen joints), half each way so that
        // the midpoint is the posture `a`.
        let w = Vector3::new(0.3, -0.7, 0.2);
        let turn = |s: f64| {
            let r = UnitQuaternion::from_scaled_axis(w * dt * s);
            Translation3::from(c) * r * Translation3::from(-c) * base
        };
        let (mut lo, mut hi) = (KinematicsData::new(&m), KinematicsData::new(&m));
        forward(&m, &mut lo, &turn(-0.5), &q);
        forward(&m, &mut hi, &turn(0.5), &q);
        let l = momentum(&m, &lo, &hi, dt);
        let want = i * w;
        assert!((l - want).norm() < 1e-6 * want.norm(), "{l:?} vs {want:?}");
        // A translation of the whole body has none.
        forward(
            &m,
            &mut hi,
            &(Isometry3::translation(0.01, 0.02, -0.01) * base),
            &q,
        );
        assert!(momentum(&m, &a, &hi, dt).norm() < 1e-9);
    }

    #[test]
    fn a_swinging_leg_has_the_momentum_of_its_links_about_the_com() {
        // One joint moving: recompute link by link from the definition with exact
        // velocities from a finer difference.
        let m = RobotModel::default_robot().unwrap();
        let (q0, base) = posture(&m);
        let knee = m.legs[0].q[3];
        let dt = 1e-3;
        let at = |dq: f64| {
            let mut q = q0.clone();
            q[knee] += dq;
            let mut d = KinematicsData::new(&m);
            forward(&m, &mut d, &base, &q);
            d
        };
        let qd = 2.0; // rad/s
        let l = momentum(&m, &at(-0.5 * qd * dt), &at(0.5 * qd * dt), dt);
        let h = 1e-7;
        let (a, b, mid) = (at(-0.5 * qd * h), at(0.5 * qd * h), at(0.0));
        let (ca, cb) = (com(&m, &a), com(&m, &b));
        let (c, vc) = (com(&m, &mid), (cb - ca) / h);
        let mut want = Vector3::zeros();
        for (k, link) in m.links.iter().enumerate() {
            let x = |d: &KinematicsData| (d.link_poses[k] * Point3::from(link.com)).coords;
            let v = (x(&b) - x(&a)) / h;
            let w =
                (b.link_poses[k].rotation * a.link_poses[k].rotation.inverse()).scaled_axis() / h;
            let r = mid.link_poses[k].rotation.to_rotation_matrix();
            want += r.matrix() * link.inertia * r.matrix().transpose() * w
                + link.mass * (x(&mid) - c).cross(&(v - vc));
        }
        assert!(want.norm() > 0.1, "{want:?}");
        assert!((l - want).norm() < 1e-4 * want.norm(), "{l:?} vs {want:?}");
    }
}
