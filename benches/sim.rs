//! Simulation speed. Run: `cargo bench --bench sim`.
//!
//! - `physics_only_standing_5800_steps` (baseline): the rapier world of the default robot
//!   stepped 5800 times at 1 kHz with constant joint targets, no control.
//! - `paper_jump_closed_loop`: the paper's 5-jump scenario, 5.8 s simulated at 1 kHz with
//!   the planner, stabilizers and IK in the loop.
use criterion::{Criterion, criterion_group, criterion_main};
use ezr::rt::robot::RobotModel;
use ezr::sim::scenario::{Config, Scenario, simulate};
use ezr::sim::{ServoGains, SimRobot};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::hint::black_box;

fn sim(c: &mut Criterion) {
    let m = RobotModel::default_robot().unwrap();
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    let q = m.flexed_knees(0.6);
    let base = Isometry3::from_parts(
        Vector3::new(0.0, 0.0, 0.79).into(),
        UnitQuaternion::identity(),
    );
    g.bench_function("physics_only_standing_5800_steps", |b| {
        b.iter(|| {
            let mut s = SimRobot::new(&m, &base, &q, ServoGains::default(), 0.001).unwrap();
            for _ in 0..5800 {
                s.step(&q).unwrap();
                black_box(s.measure());
            }
        })
    });
    let cfg = Config::for_robot(Scenario::Jump, &m).unwrap();
    g.bench_function("paper_jump_closed_loop_5.8s", |b| {
        b.iter(|| black_box(simulate(&m, &cfg).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, sim);
criterion_main!(benches);
