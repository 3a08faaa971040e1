//! Timing budget of the planner. Run: `cargo bench --bench planner`.
//!
//! - `tick/*`: one RK4 support tick (`SupportIntegrator::step`), point mass (baseline),
//!   symmetric and full tensor; `planner_step`: one full `Planner::step` (tick + sample).
//! - `support_phase_0.75s_1kHz`: 750 ticks of a support phase into a sample buffer.
//! - `run_10_strides_plan`: build (with shooting) and fill a 10-stride running plan.
//! - `paper_jump_plan`: build and fill the paper's 5-jump plan.
use criterion::{Criterion, criterion_group, criterion_main};
use ezr::core::gait::{RunParams, VerticalJumpParams, run, vertical_jumps};
use ezr::core::plan::{Foot, FootMotion, Phase, PhaseKind, Plan};
use ezr::core::quintic::{Boundary, Quintic};
use ezr::core::support::{SupportIntegrator, SupportPhase, SupportState, ZSchedule, ZmpKnots};
use ezr::core::zmp_reference::SupportPolygon;
use ezr::core::{AngularVelocityModel, Inertia, Planner, RigidBody, Sample};
use std::hint::black_box;

const G: f64 = 9.81;

fn support_phase(duration: f64) -> SupportPhase {
    let poly = SupportPolygon::centered(0.22, 0.12).unwrap();
    let z = ZSchedule::single(
        Quintic::new(
            duration,
            Boundary::rest(0.76),
            Boundary::new(0.80, 0.3, -2.0),
        )
        .unwrap(),
    );
    let zmp = ZmpKnots::new(&[[0.0, 0.02, 0.01], [duration, -0.02, 0.03]], &poly).unwrap();
    SupportPhase::new(duration, z, zmp, poly, G).unwrap()
}

fn bodies() -> [(&'static str, RigidBody); 3] {
    [
        ("point_mass", RigidBody::point_mass(60.0, G).unwrap()),
        (
            "symmetric",
            RigidBody::new(60.0, Inertia::diagonal(5.2, 4.9, 1.1), G).unwrap(),
        ),
        (
            "full_tensor",
            RigidBody::new(
                60.0,
                Inertia::from_urdf(5.2, -0.35, 0.42, 4.9, -0.28, 1.1),
                G,
            )
            .unwrap(),
        ),
    ]
}

fn ticks(c: &mut Criterion) {
    let ph = support_phase(0.75);
    let init = SupportState {
        s: [0.05, 0.04],
        sd: [0.1, -0.05],
    };
    let model = AngularVelocityModel::TwistFree;
    let mut g = c.benchmark_group("tick");
    for (name, body) in bodies() {
        let start = SupportIntegrator::new(&body, model, &ph, init, 0.001).unwrap();
        let mut it = start;
        g.bench_function(name, |b| {
            b.iter(|| {
                if it.ticks() >= 740 {
                    it = start;
                }
                black_box(it.step(&body, model, &ph, black_box([0.0, 0.0])).unwrap());
            })
        });
    }
    let body = bodies()[2].1;
    let mut plan = Plan::<1>::new(0.001, model, init, 0.0, G).unwrap();
    plan.push(Phase {
        kind: PhaseKind::Support {
            foot: Foot::Right,
            foothold: [0.0; 3],
            phase: ph,
        },
        feet: [
            FootMotion::Planted([0.0, 0.2, 0.0]),
            FootMotion::Planted([0.0; 3]),
        ],
    })
    .unwrap();
    let start = Planner::new(body, plan).unwrap();
    let mut p = start;
    g.bench_function("planner_step_full_tensor", |b| {
        b.iter(|| {
            if p.is_finished() {
                p = start;
            }
            black_box(p.step(black_box([0.001, 0.0])).unwrap());
        })
    });
    g.finish();
    let mut buf = vec![Sample::default(); 751];
    c.bench_function("support_phase_0.75s_1kHz_full_tensor", |b| {
        b.iter(|| {
            let mut q = start;
            black_box(q.fill(&mut buf).unwrap());
        })
    });
}

fn plans(c: &mut Criterion) {
    let body = bodies()[2].1;
    let mut buf = vec![Sample::default(); 4000];
    c.bench_function("run_10_strides_plan_and_fill", |b| {
        b.iter(|| {
            let (plan, _) = run::<32>(&body, black_box(&RunParams::default())).unwrap();
            let mut p = Planner::new(body, plan).unwrap();
            black_box(p.fill(&mut buf).unwrap());
        })
    });
    let mut buf = vec![Sample::default(); 6000];
    c.bench_function("paper_jump_plan_and_fill", |b| {
        b.iter(|| {
            let plan =
                vertical_jumps::<16>(&body, black_box(&VerticalJumpParams::paper())).unwrap();
            let mut p = Planner::new(body, plan).unwrap();
            black_box(p.fill(&mut buf).unwrap());
        })
    });
}

criterion_group!(benches, ticks, plans);
criterion_main!(benches);
