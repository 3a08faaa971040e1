#![allow(dead_code)]
use ezr::core::quintic::{Boundary, Quintic};
use ezr::core::support::{SupportPhase, ZSchedule, ZmpKnots};
use ezr::core::zmp_reference::SupportPolygon;
use ezr::core::{Inertia, RigidBody};

pub const G: f64 = 9.81;

/// A human-scale body with an unsymmetric tensor (URDF matrix elements, kg·m²).
pub fn unsymmetric() -> RigidBody {
    RigidBody::new(
        60.0,
        Inertia::from_urdf(5.2, -0.35, 0.42, 4.9, -0.28, 1.1),
        G,
    )
    .unwrap()
}

/// The same moments, no products.
pub fn symmetric() -> RigidBody {
    RigidBody::new(60.0, Inertia::diagonal(5.2, 4.9, 1.1), G).unwrap()
}

pub fn point_mass() -> RigidBody {
    RigidBody::point_mass(60.0, G).unwrap()
}

pub fn big_polygon() -> SupportPolygon {
    SupportPolygon::centered(0.6, 0.4).unwrap()
}

/// A support phase of `duration` with z from (z0, zd0) at rest-ish to a rising end, and
/// the given ZMP knots.
pub fn phase(duration: f64, z0: Boundary, z1: Boundary, knots: &[[f64; 3]]) -> SupportPhase {
    let poly = big_polygon();
    let z = ZSchedule::single(Quintic::new(duration, z0, z1).unwrap());
    SupportPhase::new(duration, z, ZmpKnots::new(knots, &poly).unwrap(), poly, G).unwrap()
}

use ezr::core::AngularVelocityModel;
use ezr::core::plan::{Foot, FootMotion, Phase, PhaseKind, Plan};
use ezr::core::support::SupportState;
use ezr::core::{Planner, Sample};

/// Run one support phase through the public tick API; all samples including t = 0.
pub fn run_support(
    body: &RigidBody,
    model: AngularVelocityModel,
    phase: SupportPhase,
    init: SupportState,
    dt: f64,
) -> Result<Vec<Sample>, ezr::core::planner::FillError> {
    let mut plan = Plan::<1>::new(dt, model, init, 0.0, body.gravity()).unwrap();
    plan.push(Phase {
        kind: PhaseKind::Support {
            foot: Foot::Right,
            foothold: [0.0; 3],
            phase,
        },
        feet: [
            FootMotion::Planted([0.0, 0.2, 0.0]),
            FootMotion::Planted([0.0; 3]),
        ],
    })
    .unwrap();
    let mut p = Planner::new(*body, plan).unwrap();
    let mut out = vec![Sample::default(); p.sample_count()];
    let n = p.fill(&mut out)?;
    out.truncate(n);
    Ok(out)
}

/// Eq. (6) in the paper's printed component form, with positive products P.
pub fn euler_printed(body: &RigidBody, w: [f64; 3], wd: [f64; 3]) -> [f64; 3] {
    let m = body.inertia().matrix();
    let (ixx, iyy, izz) = (m[0][0], m[1][1], m[2][2]);
    let [pxy, pxz, pyz] = body.inertia().products();
    let (x, y, z) = (w[0], w[1], w[2]);
    let (xd, yd, zd) = (wd[0], wd[1], wd[2]);
    [
        ixx * xd - (iyy - izz) * y * z - (y * y - z * z) * pyz - (x * y + zd) * pxz
            + (x * z - yd) * pxy,
        iyy * yd - (izz - ixx) * z * x - (z * z - x * x) * pxz - (y * z + xd) * pxy
            + (y * x - zd) * pyz,
        izz * zd - (ixx - iyy) * x * y - (x * x - y * y) * pxy - (z * x + yd) * pyz
            + (z * y - xd) * pxz,
    ]
}
