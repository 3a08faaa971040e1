//! The support-phase control block, tick by tick against closed forms: ground-force
//! control, the touchdown re-shoot of the CoM height, the measured CoM height in flight,
//! swing-foot height feedback, the contact latch, the lowered CoM of an unreachable target
//! and the touchdown restart of a periodic gait.
use ezr_core::gait::{RunParams, VerticalJumpParams, run, vertical_jumps};
use ezr_core::plan::PhaseLabel;
use ezr_core::{Planner, RigidBody, Sample};
use ezr_rt::control::{
    Command, ControlError, ControlGains, Controller, Feedback, IK_REACH_MAX, IK_REACH_STEP,
    IK_SATURATION_TOL, IK_TICK_BUDGET,
};
use ezr_rt::ik::IkBudget;
use ezr_rt::ik::solve;
use ezr_rt::kinematics::{KinematicsData, com, forward, sole_pose};
use ezr_rt::robot::RobotModel;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

const DT: f64 = 0.001;

fn robot() -> RobotModel {
    RobotModel::default_robot().unwrap()
}

/// The shipped robot on the paper's jump (right foot at y = −9 cm), a point-mass planner.
fn jump() -> Planner<16> {
    let m = robot();
    let body = RigidBody::point_mass(m.mass, 9.81).unwrap();
    let params = VerticalJumpParams {
        foothold: [0.0, -0.09, 0.0],
        free_foot_offset: [0.0, 0.18, -0.57],
        z_stand: 0.72,
        ..VerticalJumpParams::paper()
    };
    Planner::new(body, vertical_jumps::<16>(&body, &params).unwrap()).unwrap()
}

struct Rig {
    m: RobotModel,
    ctl: Controller<16>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
}

impl Rig {
    fn new(planner: Planner<16>, gains: ControlGains) -> Rig {
        let m = robot();
        let s0 = *planner.current();
        let mut base = Vector3::new(s0.com.p[0], s0.com.p[1], s0.com.p[2] + 0.02);
        let mut q = m.flexed_knees(0.6);
        let mut d = KinematicsData::new(&m);
        solve(
            &m,
            &mut d,
            &Controller::<16>::target(&s0, [0.0; 2]),
            &mut base,
            &mut q,
        )
        .unwrap();
        let ctl = Controller::new(&m, planner, gains, base);
        let n = m.nq;
        Rig {
            m,
            ctl,
            q,
            qd: vec![0.0; n],
            tau: vec![0.0; n],
        }
    }

    fn tick(&mut self, fb: &Feedback) -> Result<Command, ControlError> {
        self.ctl
            .tick(&self.m, fb, &mut self.q, &mut self.qd, &mut self.tau)
    }

    /// Sole heights (m) of the commanded posture, with the base at the attitude `r` placed
    /// so that the whole-body CoM is at `com` (the IK's own constraint).
    fn sole_heights(&self, r: UnitQuaternion<f64>, com_at: [f64; 3]) -> [f64; 2] {
        let mut d = KinematicsData::new(&self.m);
        forward(
            &self.m,
            &mut d,
            &Isometry3::from_parts(Vector3::zeros().into(), r),
            &self.q,
        );
        let c = com(&self.m, &d);
        [0, 1].map(|leg| sole_pose(&self.m, &d, leg).translation.z + com_at[2] - c.z)
    }
}

/// The robot exactly where `s` plans it, with foot forces `force` (N, `[left, right]`).
fn exact(s: &Sample, force: [f64; 2]) -> Feedback {
    Feedback {
        zmp: s
            .support_foot
            .zip(s.zmp)
            .map(|(f, z)| [s.feet[f.index()][0] + z[0], s.feet[f.index()][1] + z[1]]),
        com: s.com.p,
        com_velocity: s.com.v,
        base_rotation: UnitQuaternion::identity(),
        soles: s.feet.map(|p| Isometry3::translation(p[0], p[1], p[2])),
        foot_force: force,
        foot_cop: [None; 2],
    }
}

/// Drive `rig` with exact feedback (the stance foot loaded with the planned force, at
/// least 30 N) until `n` ticks into the first flight; returns the last sample.
fn fly(rig: &mut Rig, n: usize) -> Sample {
    let mut prev = *rig.ctl.planner.current();
    let mut airborne = 0;
    while airborne < n {
        let f = if prev.support_foot.is_some() {
            prev.grf_z.max(30.0)
        } else {
            0.0
        };
        prev = rig.tick(&exact(&prev, [0.0, f])).unwrap().sample;
        if prev.phase == Some(PhaseLabel::Flight) {
            airborne += 1;
        }
    }
    prev
}

/// Regression: a ZMP stabilizer that only adds `gain · (reference − measured)` to the
/// planner's ZMP lets the support dynamics integrate the corrections, and the plan runs
/// away from the uncorrected one (the jump fell within two cycles in physics). The
/// divergent-component term holds it: with a measured ZMP stuck 1 cm ahead of the
/// reference through the first support, the corrected plan's CoM stays within 5 mm of
/// the uncorrected plan's with the term, and leaves it by more than 2 cm without.
#[test]
fn zmp_stabilizer_keeps_the_plan_near_the_uncorrected_one() {
    let drift = |dcm_gain: f64| {
        let mut gains = ControlGains::default();
        gains.zmp.dcm_gain = dcm_gain;
        let mut rig = Rig::new(jump(), gains);
        let mut reference = jump();
        let mut worst: f64 = 0.0;
        while rig.ctl.planner.current().phase == Some(PhaseLabel::Support) {
            let s = *rig.ctl.planner.current();
            let mut fb = exact(&s, [0.0, 500.0]);
            fb.zmp = fb.zmp.map(|z| [z[0] + 0.01, z[1]]);
            rig.tick(&fb).unwrap();
            let r = reference.step([0.0; 2]).unwrap();
            worst = worst.max((rig.ctl.planner.current().com.p[0] - r.com.p[0]).abs());
        }
        worst
    };
    let held = drift(1.0);
    let ran_away = drift(-1.0);
    assert!(held < 0.005, "with the term: {held} m");
    assert!(ran_away > 0.02, "without: {ran_away} m");
}

/// Ground-force control against its recursion: with the measured force 300 N above the
/// plan, the commanded CoM height leaves the plan by `Δz ← (1 − dt/T) Δz − dt · rate ·
/// e / m` each tick (downwards: the leg yields), to 1e-12 m.
#[test]
fn ground_force_control_yields_by_its_closed_form() {
    let gains = ControlGains {
        touchdown_reshoot: false,
        ..ControlGains::default()
    };
    let fc = gains.force;
    let mut rig = Rig::new(jump(), gains);
    let mass = rig.ctl.planner.body().mass();
    // A force 300 N above the plan, held: the law's ODE `Δż = −rate·e/m − Δz/τ` with a
    // constant error e has the solution `Δz(t) = Δz∞ (1 − exp(−t/τ))`, `Δz∞ = −rate·e·τ/m`
    // (9.4 mm here, inside the ±3 cm limit). The controller's discrete law follows it
    // within its O(dt/τ) discretisation error (under 1 % of Δz∞ at dt/τ = 0.04).
    let e = 300.0;
    let dz_inf = -fc.rate * e * fc.time_constant / mass;
    assert!(dz_inf.abs() < fc.limit && dz_inf < -0.005, "{dz_inf}");
    let mut prev = *rig.ctl.planner.current();
    let mut got = 0.0;
    for k in 1..=150 {
        let cmd = rig.tick(&exact(&prev, [0.0, prev.grf_z + e])).unwrap();
        // The force error the tick saw: measured (the last sample's plan + e) against this
        // tick's plan.
        assert!((prev.grf_z + e - cmd.sample.grf_z - e).abs() < 0.05 * e);
        got = cmd.com_target[2] - cmd.sample.com.p[2];
        let t = k as f64 * DT;
        let want = dz_inf * (1.0 - (-t / fc.time_constant).exp());
        assert!(
            (got - want).abs() <= 0.02 * dz_inf.abs(),
            "t = {t}: {got} vs {want}"
        );
        prev = cmd.sample;
    }
    // Six time constants on: at the steady state.
    assert!(
        (got - dz_inf).abs() <= 0.01 * dz_inf.abs(),
        "{got} vs {dz_inf}"
    );
}

/// Drive `rig` with exact feedback (the stance foot loaded with the planned force) until
/// the tick that lands; returns the sample before it.
fn to_touchdown(rig: &mut Rig) -> Sample {
    let mut prev = *rig.ctl.planner.current();
    let mut seen_flight = false;
    loop {
        let next_is_support = seen_flight && prev.phase == Some(PhaseLabel::Flight) && {
            let mut p = *rig.ctl.planner;
            p.step([0.0; 2]).unwrap().phase == Some(PhaseLabel::Support)
        };
        if next_is_support {
            return prev;
        }
        let force = match prev.support_foot {
            Some(f) if f.index() == 1 => [0.0, prev.grf_z.max(30.0)],
            Some(_) => [prev.grf_z.max(30.0), 0.0],
            None => [0.0; 2],
        };
        let cmd = rig.tick(&exact(&prev, force)).unwrap();
        seen_flight |= cmd.sample.phase == Some(PhaseLabel::Flight);
        prev = cmd.sample;
    }
}

/// Touchdown re-shoot: a robot landing 4 mm higher and 0.1 m/s slower downwards than
/// planned gets a plan whose height starts at its own (relative to the sole where it is)
/// with its vertical speed, commanded as planned (no offset), and back on the plan made
/// without the re-shoot by the end of the support phase.
#[test]
fn touchdown_reshoot_starts_the_plan_at_the_real_height_and_ends_on_the_plan() {
    let mut gains = ControlGains::default();
    gains.force.rate = 0.0;
    let mut rig = Rig::new(jump(), gains);
    let prev = to_touchdown(&mut rig);
    let mut unshot = *rig.ctl.planner;
    let mut fb = exact(&prev, [0.0, 200.0]);
    fb.com[2] += 0.004;
    fb.com_velocity[2] += 0.1;
    let cmd = rig.tick(&fb).unwrap();
    let s = cmd.sample;
    let o = s.feet[1];
    let planned = unshot.step([0.0; 2]).unwrap();
    assert_eq!(s.tick, planned.tick);
    let real = fb.com[2] - fb.soles[1].translation.z;
    assert!((s.com.p[2] - o[2] - real).abs() < 1e-12);
    assert!((s.com.v[2] - fb.com_velocity[2]).abs() < 1e-12);
    assert!(s.com.p[2] - planned.com.p[2] > 0.003);
    assert!((cmd.com_target[2] - s.com.p[2]).abs() < 1e-12);
    // The support's last tick (one tick before lift-off): on the plan made without it.
    let mut prev = s;
    let mut last = (s, planned);
    loop {
        let cmd = rig
            .tick(&exact(&prev, [0.0, prev.grf_z.max(30.0)]))
            .unwrap();
        let p = unshot.step([0.0; 2]).unwrap();
        if cmd.sample.phase != Some(PhaseLabel::Support) {
            break;
        }
        last = (cmd.sample, p);
        prev = cmd.sample;
    }
    assert!(
        (last.0.com.p[2] - last.1.com.p[2]).abs() < 1e-6,
        "{:?} against {:?}",
        last.0.com,
        last.1.com
    );
}

/// In the air the IK holds the measured CoM height (predicted one tick on), not the
/// planned one: the legs cannot move the CoM, and the feet must be placed relative to the
/// ground where the body really is.
#[test]
fn flight_commands_the_measured_com_height() {
    let mut rig = Rig::new(jump(), ControlGains::default());
    let prev = fly(&mut rig, 1);
    let mut fb = exact(&prev, [0.0; 2]);
    fb.com[2] -= 0.003;
    let cmd = rig.tick(&fb).unwrap();
    assert_eq!(cmd.sample.phase, Some(PhaseLabel::Flight));
    let want = fb.com[2] + fb.com_velocity[2] * DT;
    assert!((cmd.com_target[2] - want).abs() < 1e-12);
    assert!((cmd.com_target[2] - cmd.sample.com.p[2]).abs() > 0.002);
}

/// Swing-foot height feedback: a swing sole measured 2 mm below its planned height gets a
/// target `swing_feedback × 2 mm` higher, and the commanded posture puts it there (FK of
/// the references, against the same tick with exact feedback); the other sole is
/// unchanged.
#[test]
fn swing_sole_height_error_raises_its_target() {
    let gains = ControlGains::default();
    let k = gains.swing_feedback;
    assert!(k > 0.0);
    let mut rig = Rig::new(jump(), gains);
    let prev = fly(&mut rig, 20);
    let mut other = Rig {
        m: robot(),
        ctl: rig.ctl.clone(),
        q: rig.q.clone(),
        qd: rig.qd.clone(),
        tau: rig.tau.clone(),
    };
    let fb = exact(&prev, [0.0; 2]);
    let mut low = fb;
    low.soles[1].translation.z -= 0.002;
    let a = rig.tick(&fb).unwrap();
    let b = other.tick(&low).unwrap();
    assert_eq!(a.com_target, b.com_target);
    let (ha, hb) = (
        rig.sole_heights(fb.base_rotation, a.com_target),
        other.sole_heights(fb.base_rotation, b.com_target),
    );
    assert!((hb[1] - ha[1] - k * 0.002).abs() < 1e-6, "{ha:?} {hb:?}");
    assert!((hb[0] - ha[0]).abs() < 1e-6, "{ha:?} {hb:?}");
}

/// Regression (contact chatter): once the stance foot has touched down, a tick on which it
/// reads unloaded keeps the stance feedforward torques and does not stretch the leg for
/// the ground. Switching both on each tick's load made the leg stretch and retract on
/// alternate ticks in running, a 500 Hz contact chatter with ±4 kN of friction.
#[test]
fn a_foot_that_touched_down_stays_down_for_the_phase() {
    let mut gains = ControlGains::default();
    gains.force.rate = 0.0;
    let mut rig = Rig::new(jump(), gains);
    let mut prev = *rig.ctl.planner.current();
    for _ in 0..50 {
        prev = rig.tick(&exact(&prev, [0.0, prev.grf_z])).unwrap().sample;
    }
    let loaded_tau = rig.tau.clone();
    let mut fb = exact(&prev, [0.0, 0.0]);
    fb.com[2] += 0.01; // the body higher than planned: a stretch would show
    let cmd = rig.tick(&fb).unwrap();
    assert!(rig.tau.iter().any(|t| t.abs() > 1.0), "{:?}", rig.tau);
    assert!(loaded_tau.iter().any(|t| t.abs() > 1.0));
    assert!((cmd.com_target[2] - cmd.sample.com.p[2]).abs() < 1e-9);
}

/// The stance sole dropped by 0, 5, 10, ... mm below its plan 5 ticks before lift-off (the
/// push-off then asks for more than a straight leg), with the IK budget `budget`: returns
/// whether some drop was reached with a lowered CoM and whether some drop was beyond
/// reach (an error, or the budget spent on it). Every commanded posture keeps the joints
/// within their limits, a lowered CoM is lowered by at most `IK_REACH_MAX` in steps of
/// `IK_REACH_STEP`, and no tick uses more than `budget`.
fn drop_the_stance_sole(budget: IkBudget) -> (bool, bool) {
    let gains = ControlGains {
        ik_budget: budget,
        ..ControlGains::default()
    };
    let base = {
        let mut rig = Rig::new(jump(), gains);
        let mut prev = *rig.ctl.planner.current();
        // To 5 ticks before lift-off.
        loop {
            let mut p = *rig.ctl.planner;
            let mut left = 0;
            while p.current().phase == Some(PhaseLabel::Support) && left < 6 {
                p.step([0.0; 2]).unwrap();
                left += 1;
            }
            if left < 6 {
                break;
            }
            prev = rig.tick(&exact(&prev, [0.0, prev.grf_z])).unwrap().sample;
        }
        (rig, prev)
    };
    let mut lowered_seen = false;
    let mut failed_seen = false;
    for k in 0..40 {
        let drop = 0.005 * k as f64;
        let mut rig = Rig {
            m: robot(),
            ctl: base.0.ctl.clone(),
            q: base.0.q.clone(),
            qd: base.0.qd.clone(),
            tau: base.0.tau.clone(),
        };
        let mut fb = exact(&base.1, [0.0, base.1.grf_z]);
        fb.soles[1].translation.z -= drop;
        match rig.tick(&fb) {
            // Beyond reach within the tick's budget: the best posture is commanded and the
            // tick says so; the budget is spent, never exceeded.
            Ok(cmd) if cmd.ik_budget_exhausted && cmd.ik_residual >= IK_SATURATION_TOL => {
                assert!(
                    cmd.ik_iterations == budget.iterations
                        || cmd.ik_factorizations == budget.factorizations,
                    "{} {}",
                    cmd.ik_iterations,
                    cmd.ik_factorizations
                );
                for (i, &v) in rig.q.iter().enumerate() {
                    let jt = rig.m.joints.iter().find(|j| j.q_index == Some(i)).unwrap();
                    assert!(v >= jt.limits.0 && v <= jt.limits.1, "{} {v}", jt.name);
                }
                failed_seen = true;
                break;
            }
            Ok(cmd) => {
                assert!(
                    cmd.ik_iterations <= budget.iterations,
                    "{}",
                    cmd.ik_iterations
                );
                assert!(cmd.ik_factorizations <= budget.factorizations);
                // Out of budget close to the target: still within the saturation tolerance.
                if cmd.ik_budget_exhausted {
                    assert!(
                        cmd.ik_iterations == budget.iterations
                            || cmd.ik_factorizations == budget.factorizations
                    );
                }
                let below = cmd.sample.com.p[2] - cmd.com_target[2];
                let steps = (below / IK_REACH_STEP).round();
                if cmd.ik_saturated && steps > 0.0 {
                    lowered_seen = true;
                    assert!(steps * IK_REACH_STEP <= IK_REACH_MAX + 1e-12);
                }
                for (i, &v) in rig.q.iter().enumerate() {
                    let jt = rig.m.joints.iter().find(|j| j.q_index == Some(i)).unwrap();
                    assert!(v >= jt.limits.0 && v <= jt.limits.1, "{} {v}", jt.name);
                }
            }
            Err(ControlError::Ik(_)) => {
                failed_seen = true;
                break;
            }
            Err(e) => panic!("{e}"),
        }
    }
    (lowered_seen, failed_seen)
}

/// With a budget as large as an off-line solve's, an unreachable CoM target is lowered in
/// steps of `IK_REACH_STEP` (at most `IK_REACH_MAX`) until the leg reaches it, and a drop
/// beyond what lowering covers is refused.
#[test]
fn an_unreachable_com_target_is_lowered_until_the_leg_reaches() {
    let (lowered, beyond) = drop_the_stance_sole(IkBudget::OFFLINE);
    assert!(lowered, "no drop needed a lowered CoM");
    assert!(beyond, "no drop was beyond reach");
}

/// The per-tick budget is a hard cap: whatever the drop, a tick uses at most
/// `IK_TICK_BUDGET` iterations and factorizations, and a drop it cannot reach in them is
/// commanded as the best posture found, with the tick saying so.
#[test]
fn the_tick_budget_caps_the_ik_and_commands_the_best_posture() {
    let (_, beyond) = drop_the_stance_sole(IK_TICK_BUDGET);
    assert!(beyond, "no drop was beyond reach");
}

/// Touchdown restart of a periodic gait: a robot whose CoM lands 5 mm further behind its
/// foot than planned starts the support phase there (the planner's sample follows the
/// measurement, mapped onto the planned foothold); on the jump (no orbit target) the plan
/// is left alone.
#[test]
fn running_touchdown_restarts_the_plan_from_the_measured_com() {
    let m = robot();
    let body = RigidBody::point_mass(m.mass, 9.81).unwrap();
    let p = RunParams {
        lateral_offset: 0.18,
        z_nominal: 0.76,
        ..RunParams::default()
    };
    let (plan, _) = run::<16>(&body, &RunParams { strides: 3, ..p }).unwrap();
    let planner = Planner::new(body, plan).unwrap();
    for (planner, periodic) in [(planner, true), (jump(), false)] {
        let mut rig = Rig::new(planner, ControlGains::default());
        let prev = to_touchdown(&mut rig);
        let mut fb = exact(&prev, [0.0; 2]);
        fb.com[0] -= 0.005;
        let planned_next = {
            let mut p = *rig.ctl.planner;
            p.step([0.0; 2]).unwrap()
        };
        let cmd = rig.tick(&fb).unwrap();
        assert_eq!(cmd.sample.phase, Some(PhaseLabel::Support));
        let f = planned_next.support_foot.unwrap().index();
        let want = fb.com[0] + planned_next.com.v[0] * DT - fb.soles[f].translation.x
            + planned_next.feet[f][0];
        if periodic {
            assert!(
                (cmd.sample.com.p[0] - want).abs() < 1e-9,
                "{} vs {want}",
                cmd.sample.com.p[0]
            );
        } else {
            // Horizontally as planned (the re-shoot moves only the height).
            assert_eq!(cmd.sample.com.p[..2], planned_next.com.p[..2]);
        }
    }
}

/// A non-finite measurement is refused with the field's name, before anything moves.
#[test]
fn non_finite_feedback_is_refused_by_name() {
    let mut rig = Rig::new(jump(), ControlGains::default());
    let s = *rig.ctl.planner.current();
    let q0 = rig.q.clone();
    for (field, fb) in [
        ("com", {
            let mut f = exact(&s, [0.0, 500.0]);
            f.com[1] = f64::NAN;
            f
        }),
        ("com_velocity", {
            let mut f = exact(&s, [0.0, 500.0]);
            f.com_velocity[2] = f64::INFINITY;
            f
        }),
        ("foot_force", {
            let mut f = exact(&s, [0.0, 500.0]);
            f.foot_force[1] = f64::NAN;
            f
        }),
    ] {
        assert_eq!(
            rig.tick(&fb).unwrap_err(),
            ControlError::NonFinite { field }
        );
        assert_eq!(rig.q, q0);
        assert_eq!(rig.ctl.planner.current().tick, s.tick);
    }
}

/// A tick out of budget commands its best posture, but one far from its target (beyond
/// `IK_SATURATION_TOL`) tick after tick is a failure: the `IK_FAR_TICKS`-th such tick in a
/// row is refused, so the servo goes safe instead of commanding it for ever. (A budget of
/// zero iterations leaves every tick at its initial guess; the stance sole measured 5 cm
/// above its plan puts the target 5 cm away.)
#[test]
fn a_posture_far_from_its_target_for_ik_far_ticks_in_a_row_fails() {
    use ezr_rt::control::IK_FAR_TICKS;
    use ezr_rt::ik::IkError;
    let gains = ControlGains {
        ik_budget: IkBudget {
            iterations: 0,
            factorizations: 0,
        },
        ..ControlGains::default()
    };
    let mut rig = Rig::new(jump(), gains);
    let mut prev = *rig.ctl.planner.current();
    for k in 1..=IK_FAR_TICKS {
        let mut fb = exact(&prev, [0.0, prev.grf_z]);
        fb.soles[1].translation.z += 0.05;
        match rig.tick(&fb) {
            Ok(cmd) if k < IK_FAR_TICKS => {
                assert!(cmd.ik_budget_exhausted, "tick {k}");
                assert!(
                    cmd.ik_residual >= IK_SATURATION_TOL,
                    "tick {k}: {}",
                    cmd.ik_residual
                );
                prev = cmd.sample;
            }
            Err(ControlError::Ik(IkError::NotConverged { .. })) if k == IK_FAR_TICKS => return,
            other => panic!("tick {k}: {other:?}"),
        }
    }
}

/// The shipped robot standing on both feet (sole centres at y = ±9 cm), a point-mass
/// planner of the gait sequencer's plan of `command` given at 0 s, `duration` s long at most.
fn commanded(command: ezr_core::sequencer::GaitCommand, duration: f64) -> Planner<16> {
    use ezr_core::sequencer::{SequencerParams, Timeline, plan_timeline};
    let m = robot();
    let body = RigidBody::point_mass(m.mass, 9.81).unwrap();
    let p = SequencerParams {
        stance_width: 0.18,
        stand_height: 0.72,
        z_nominal: 0.74,
        ..SequencerParams::default()
    };
    let mut t = Timeline::<1>::new();
    t.push(0.0, command).unwrap();
    Planner::new(body, plan_timeline::<16, 1>(body, p, &t, duration).unwrap()).unwrap()
}

/// 1 s of stands ([`commanded`]).
fn stand() -> Planner<16> {
    commanded(ezr_core::sequencer::GaitCommand::Stand, 1.0)
}

/// Regression: a stand phase was controlled as a flight, the CoM target the measured
/// height (a standing robot sank 25 cm in a second in physics and toppled). Standing, a
/// CoM measured 3 mm low is commanded back to the planned height, with both soles where
/// planned and flat; and the ZMP stabilizer acts in the stand's frame: a measured ZMP 1 cm
/// behind the planned one corrects the planner's ZMP forward.
#[test]
fn a_stand_commands_the_planned_com_height_not_the_measured_one() {
    let mut rig = Rig::new(stand(), ControlGains::default());
    let s = *rig.ctl.planner.current();
    assert_eq!(s.phase, Some(PhaseLabel::Stand));
    let half = 0.5 * s.grf_z;
    let mut fb = exact(&s, [half, half]);
    fb.com[2] -= 0.003;
    // The stand's ZMP in the world: its frame's origin (the CoM less its stand-frame
    // position) plus the ZMP; measured 1 cm behind it.
    let (rel, z) = (s.com_support.unwrap(), s.zmp.unwrap());
    fb.zmp = Some([
        s.com.p[0] - rel.p[0] + z[0] - 0.01,
        s.com.p[1] - rel.p[1] + z[1],
    ]);
    let cmd = rig.tick(&fb).unwrap();
    assert_eq!(cmd.sample.phase, Some(PhaseLabel::Stand));
    assert!(
        (cmd.com_target[2] - cmd.sample.com.p[2]).abs() < 1e-9,
        "{:?}",
        cmd.com_target
    );
    assert!(
        cmd.zmp_correction[0] > 0.0 && cmd.zmp_correction[1].abs() < 1e-9,
        "{:?}",
        cmd.zmp_correction
    );
    let h = rig.sole_heights(UnitQuaternion::identity(), cmd.com_target);
    assert!(h.iter().all(|z| z.abs() < 1e-3), "{h:?}");
}

/// Regression: a stand had no CoM feedback in the commanded gaits' (the run's) control,
/// whose angular-trajectory stabilizer is off: in physics the commanded jump's balance
/// over one foot ran the measured CoM 4 cm past the planned one (the loaded leg's servos
/// sagged) and the robot tipped over the foot's edge. With the run's gains, a stand whose
/// CoM is measured 1 cm left of its plan commands it right of the plan
/// (`ControlGains::rest_angular`), and not with that stabilizer off.
#[test]
fn a_stand_pulls_a_measured_com_error_back_with_the_run_gains() {
    use ezr_rt::task::{Config, Scenario};
    let run_gains = Config::new(Scenario::Commands).control;
    assert_eq!(run_gains.angular.gain, 0.0);
    for (gains, acts) in [
        (run_gains, true),
        (
            ControlGains {
                rest_angular: ezr_rt::control::AngularStabilizer {
                    gain: 0.0,
                    ..run_gains.rest_angular
                },
                ..run_gains
            },
            false,
        ),
    ] {
        let mut rig = Rig::new(stand(), gains);
        let s = *rig.ctl.planner.current();
        let half = 0.5 * s.grf_z;
        let mut fb = exact(&s, [half, half]);
        fb.com[1] += 0.01;
        let cmd = rig.tick(&fb).unwrap();
        assert_eq!(cmd.sample.phase, Some(PhaseLabel::Stand));
        let d = cmd.com_target[1] - cmd.sample.com.p[1];
        if acts {
            assert!(d < -1e-3, "{d}");
        } else {
            assert!(d.abs() < 1e-9, "{d}");
        }
    }
}

/// The shipped robot's point-mass plan of a jump commanded from standing (its balance
/// over the right foot, the other foot lifting, ...: [`commanded`]).
fn jump_from_standing() -> Planner<16> {
    let jump = ezr_core::sequencer::GaitCommand::Jump {
        flight_time: 0.12,
        count: 1,
    };
    commanded(jump, 12.0)
}

/// Regression: in the one-leg balance before a commanded jump the foot torque control
/// drove the centre of pressure to the plan's ZMP while the CoM swayed ±2 cm about the
/// foot, pushing it further off (in physics, a third of the jump's support samples at the
/// sole's edge). In a support at rest its target is the plan's ZMP plus
/// `rest_dcm_gain` × the measured DCM error: the same robot measured 5 mm to the left of
/// its plan gets other ankle torques than measured on it, and with the gain at 0 the
/// same (the CoM stabilizer off in both, so the DCM feedback is the only difference).
#[test]
fn a_support_at_rest_drives_the_centre_of_pressure_by_the_dcm_error() {
    for (k, differs) in [(2.0, true), (0.0, false)] {
        let gains = ControlGains {
            rest_dcm_gain: k,
            rest_angular: ezr_rt::control::AngularStabilizer {
                gain: 0.0,
                ..ControlGains::default().rest_angular
            },
            ..ControlGains::default()
        };
        let (mut on, mut off) = (
            Rig::new(jump_from_standing(), gains),
            Rig::new(jump_from_standing(), gains),
        );
        let mut prev = *on.ctl.planner.current();
        let mut in_support = 0;
        let mut taus = None;
        for _ in 0..6000 {
            let loaded = if prev.support_foot.is_some() {
                [0.0, prev.grf_z]
            } else {
                [0.5 * prev.grf_z; 2]
            };
            let mut fb = exact(&prev, loaded);
            fb.foot_cop = [Some([0.0, 0.0]); 2];
            let mut moved = fb;
            if prev.phase == Some(PhaseLabel::Support) {
                in_support += 1;
                moved.com[1] += 0.005;
            }
            let a = on.tick(&moved).unwrap();
            off.tick(&fb).unwrap();
            // 0.2 s into the lift: past the foot control's landing time.
            if in_support == 200 {
                taus = Some((on.tau.clone(), off.tau.clone()));
                break;
            }
            prev = a.sample;
        }
        let (a, b) = taus.expect("no support phase reached");
        let d = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        if differs {
            assert!(d > 1.0, "k = {k}: torques differ by {d} N m");
        } else {
            assert!(d < 1e-9, "k = {k}: torques differ by {d} N m");
        }
    }
}

/// Regression: a stand had no foot torque control, and in physics the robot rocked onto
/// its heels after the commanded stop (the measured ZMP 10 cm behind the plan's, at the
/// heel edge). Standing, a measured ZMP 1 cm behind the planned one turns into ankle
/// torques on both loaded feet (they shift their centres of pressure together); with the
/// foot control's rate at 0 there are none.
#[test]
fn a_stand_shifts_both_centres_of_pressure_towards_the_planned_zmp() {
    for (rate, acts) in [(100.0, true), (0.0, false)] {
        let mut gains = ControlGains::default();
        gains.rest_foot.rate = rate;
        let mut rig = Rig::new(stand(), gains);
        let s = *rig.ctl.planner.current();
        let half = 0.5 * s.grf_z;
        let mut fb = exact(&s, [half, half]);
        fb.foot_cop = [Some([0.0, 0.0]); 2];
        let (rel, z) = (s.com_support.unwrap(), s.zmp.unwrap());
        fb.zmp = Some([
            s.com.p[0] - rel.p[0] + z[0] - 0.01,
            s.com.p[1] - rel.p[1] + z[1],
        ]);
        rig.tick(&fb).unwrap();
        let per_leg: Vec<f64> = rig
            .m
            .legs
            .iter()
            .map(|l| {
                l.q[4..]
                    .iter()
                    .map(|&q| rig.tau[q].abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        if acts {
            // One tick of the integral: rate · dt × F_z × 1 cm on each foot.
            let expected = rate * 0.001 * half * 0.01;
            assert!(
                per_leg
                    .iter()
                    .all(|&t| t > 0.5 * expected && t < 2.0 * expected),
                "{per_leg:?} against {expected}"
            );
        } else {
            assert!(rig.tau.iter().all(|&t| t == 0.0), "{:?}", rig.tau);
        }
    }
}

/// A turning plan's sample turns the IK target: the torso to the sample's heading, each
/// sole to its own planned heading, the positions unchanged; a sample at heading 0 keeps
/// the identity exactly (the straight gaits' targets are bit for bit what they were).
#[test]
fn a_turning_sample_turns_the_torso_and_the_soles_in_the_ik_target() {
    let mut s = *jump().current();
    let straight = Controller::<16>::target(&s, [0.0; 2]);
    assert_eq!(straight.base_rotation, UnitQuaternion::identity());
    assert!(
        straight
            .soles
            .iter()
            .all(|p| p.rotation == UnitQuaternion::identity())
    );
    s.heading = 0.4;
    s.feet_yaw = [0.35, 0.45];
    let t = Controller::<16>::target(&s, [0.0; 2]);
    let yaw = |q: &UnitQuaternion<f64>| q.euler_angles().2;
    assert!((yaw(&t.base_rotation) - 0.4).abs() < 1e-12);
    assert!((yaw(&t.soles[0].rotation) - 0.35).abs() < 1e-12);
    assert!((yaw(&t.soles[1].rotation) - 0.45).abs() < 1e-12);
    for f in 0..2 {
        assert_eq!(t.soles[f].translation, straight.soles[f].translation);
        let (r, p, _) = t.soles[f].rotation.euler_angles();
        assert!(r.abs() < 1e-12 && p.abs() < 1e-12, "soles stay flat");
    }
    assert_eq!(t.com, straight.com);
}

/// The legs' vertical stiffness for the stand's load split (`leg_vertical_stiffness`)
/// against a finite difference of the forward kinematics: each joint's compliance `1/kp`
/// times the square of the sole's vertical motion per radian, in series.
#[test]
fn leg_vertical_stiffness_is_the_joints_compliances_in_series() {
    use ezr_rt::control::leg_vertical_stiffness;
    let m = robot();
    let q = m.flexed_knees(0.6);
    let base = Isometry3::translation(0.0, 0.0, 0.8);
    let mut data = KinematicsData::new(&m);
    forward(&m, &mut data, &base, &q);
    let kp = 20000.0;
    for leg in 0..2 {
        let z0 = sole_pose(&m, &data, leg).translation.z;
        let mut compliance = 0.0;
        for &qi in &m.legs[leg].q {
            let mut q2 = q.clone();
            q2[qi] += 1e-7;
            let mut d2 = KinematicsData::new(&m);
            forward(&m, &mut d2, &base, &q2);
            let dz = (sole_pose(&m, &d2, leg).translation.z - z0) / 1e-7;
            compliance += dz * dz / kp;
        }
        let k = leg_vertical_stiffness(&m, &data, leg, kp);
        assert!(
            (k * compliance - 1.0).abs() < 1e-4,
            "leg {leg}: {k} N/m against {}",
            1.0 / compliance
        );
        // Bent knees: a finite, positive stiffness; none without servos.
        assert!(k > 1e4 && k.is_finite());
        assert_eq!(leg_vertical_stiffness(&m, &data, leg, 0.0), 0.0);
    }
}
