//! Physics checks against independent references: the linear inverted pendulum's closed
//! form, the ZMP recomputed by finite differences from the generated angles, the paper's
//! closed form, projectile flight.
mod common;
use common::*;
use ezr::core::AngularVelocityModel::{self, Paper, TwistFree};
use ezr::core::closed_form::{ClosedFormError, closed_form};
use ezr::core::quintic::Boundary;
use ezr::core::spherical::{Angles, Tilt, angles_from_tilt, tilt_from_angles};
use ezr::core::support::{SupportError, SupportState, resolve};
use ezr::core::{RigidBody, Sample};

#[test]
fn point_mass_limit_matches_the_linear_inverted_pendulum() {
    // Constant z, constant ZMP (X, Y): x(t) = X + (x0 − X) cosh ωt + ẋ0/ω sinh ωt.
    let (z, zx, zy) = (0.8, 0.03, -0.02);
    let (x0, y0, vx0, vy0) = (-0.05, 0.04, 0.3, -0.1);
    let ph = phase(0.3, Boundary::rest(z), Boundary::rest(z), &[[0.0, zx, zy]]);
    let init = SupportState {
        s: [x0 / z, y0 / z],
        sd: [vx0 / z, vy0 / z],
    };
    for model in [TwistFree, Paper] {
        let out = run_support(&point_mass(), model, ph, init, 0.001).unwrap();
        assert_eq!(out.len(), 301);
        let w = (G / z).sqrt();
        let mut worst: f64 = 0.0;
        for s in &out {
            let (c, sh) = ((w * s.t).cosh(), (w * s.t).sinh());
            let x = zx + (x0 - zx) * c + vx0 / w * sh;
            let y = zy + (y0 - zy) * c + vy0 / w * sh;
            worst = worst
                .max((s.com.p[0] - x).abs())
                .max((s.com.p[1] - y).abs());
        }
        assert!(worst <= 1e-9, "{model:?}: LIPM error {worst} m");
    }
}

/// Largest difference between the reference ZMP and eq. (1)-(2) evaluated with CoM
/// accelerations by central differences of `pos` and `L̇` from eq. (6) with `ω̇` by central
/// differences of `omega`, m.
fn residual_from(
    body: &RigidBody,
    out: &[Sample],
    pos: &[[f64; 3]],
    omega: impl Fn(usize) -> [f64; 3],
    dt: f64,
) -> f64 {
    let m = body.mass();
    let mut worst: f64 = 0.0;
    for k in 3..out.len() - 3 {
        let acc = |i: usize| (pos[k + 1][i] - 2.0 * pos[k][i] + pos[k - 1][i]) / (dt * dt);
        let (wm, w0, wp) = (omega(k - 1), omega(k), omega(k + 1));
        let wd = [0, 1, 2].map(|i| (wp[i] - wm[i]) / (2.0 * dt));
        let l = euler_printed(body, w0, wd);
        let gz = acc(2) + G;
        let [x, y, z] = pos[k];
        let xz = x - (z * acc(0) + l[1] / m) / gz;
        let yz = y - (z * acc(1) - l[0] / m) / gz;
        let r = out[k].zmp.unwrap();
        worst = worst.max((xz - r[0]).abs()).max((yz - r[1]).abs());
    }
    worst
}

/// Recompute the ZMP from (z, θ, φ) samples by central differences and eq. (1), (2), (6),
/// (7)/(twist-free), independently of the solver. Returns the largest error, m.
fn zmp_residual(body: &RigidBody, model: AngularVelocityModel, out: &[Sample], dt: f64) -> f64 {
    let ang: Vec<(f64, f64, f64)> = out
        .iter()
        .map(|s| {
            let a = s.angles.unwrap();
            (s.com_support.unwrap().p[2], a.theta, a.phi)
        })
        .collect();
    // Cartesian positions rebuilt from (z, θ, φ) alone.
    let pos: Vec<[f64; 3]> = ang
        .iter()
        .map(|&(z, t, p)| [z * t.tan() * p.cos(), z * t.tan() * p.sin(), z])
        .collect();
    let omega = |k: usize| -> [f64; 3] {
        let (_, t, p) = ang[k];
        let td = (ang[k + 1].1 - ang[k - 1].1) / (2.0 * dt);
        let mut dp = ang[k + 1].2 - ang[k - 1].2;
        if dp > std::f64::consts::PI {
            dp -= 2.0 * std::f64::consts::PI
        }
        if dp < -std::f64::consts::PI {
            dp += 2.0 * std::f64::consts::PI
        }
        let pd = dp / (2.0 * dt);
        let w7 = [-td * p.sin(), td * p.cos(), pd];
        match model {
            Paper => w7,
            TwistFree => {
                let u = [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()];
                [w7[0] - pd * u[0], w7[1] - pd * u[1], w7[2] - pd * u[2]]
            }
        }
    };
    residual_from(body, out, &pos, omega, dt)
}

/// Pole-free recomputation for the twist-free model from Cartesian samples: `ω = n × ṅ +
/// (ω·n) n` with `n = p/|p|` and `ω·n = −φ̇ (1 − cos θ)`, all by central differences.
fn zmp_residual_twist_free_cartesian(body: &RigidBody, out: &[Sample], dt: f64) -> f64 {
    let pos: Vec<[f64; 3]> = out.iter().map(|s| s.com_support.unwrap().p).collect();
    let d = |k: usize, i: usize| (pos[k + 1][i] - pos[k - 1][i]) / (2.0 * dt);
    let omega = |k: usize| -> [f64; 3] {
        let p = pos[k];
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let n = p.map(|v| v / r);
        let unit = |q: [f64; 3]| {
            let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
            q.map(|v| v / l)
        };
        let (np, nm) = (unit(pos[k + 1]), unit(pos[k - 1]));
        let nd = [0, 1, 2].map(|i| (np[i] - nm[i]) / (2.0 * dt));
        let rho2 = p[0] * p[0] + p[1] * p[1];
        let phid = (p[0] * d(k, 1) - p[1] * d(k, 0)) / rho2;
        let wn = -phid * (1.0 - p[2] / r);
        [
            n[1] * nd[2] - n[2] * nd[1] + wn * n[0],
            n[2] * nd[0] - n[0] * nd[2] + wn * n[1],
            n[0] * nd[1] - n[1] * nd[0] + wn * n[2],
        ]
    };
    residual_from(body, out, &pos, omega, dt)
}

#[test]
fn zmp_recomputed_from_samples_matches_the_reference() {
    // A support phase with rising z(t), a moving ZMP and the CoM well off the vertical.
    let ph = phase(
        0.4,
        Boundary::new(0.76, 0.0, 0.0),
        Boundary::new(0.80, 0.3, -2.0),
        &[[0.0, 0.02, 0.03], [0.2, 0.05, -0.01], [0.4, 0.0, 0.02]],
    );
    let init = SupportState {
        s: [0.12, 0.09],
        sd: [0.2, -0.3],
    };
    let dt = 0.001;
    for body in [symmetric(), unsymmetric()] {
        for model in [TwistFree, Paper] {
            let out = run_support(&body, model, ph, init, dt).unwrap();
            let r = zmp_residual(&body, model, &out, dt);
            assert!(r < 1e-3, "{model:?} {:?}: residual {r} m", body.inertia());
            // And the solver's own angular terms matter: with a point-mass recomputation
            // the residual is far larger for the unsymmetric body.
            if !body.inertia().is_diagonal() {
                let r_pm = zmp_residual(&point_mass(), model, &out, dt);
                assert!(
                    r_pm > 5.0 * r.max(1e-4),
                    "{model:?}: inertia had no visible effect ({r_pm} vs {r})"
                );
            }
        }
    }
}

#[test]
fn vertical_jump_at_the_pole_stays_exactly_vertical() {
    // θ0 = 0 exactly with a zero ZMP reference: the chart's pole, for the whole phase.
    let ph = phase(
        0.5,
        Boundary::rest(0.74),
        Boundary::new(0.80, 0.59, -G),
        &[[0.0, 0.0, 0.0]],
    );
    for body in [symmetric(), unsymmetric(), point_mass()] {
        for model in [TwistFree, Paper] {
            let out = run_support(&body, model, ph, SupportState::default(), 0.001).unwrap();
            for s in &out {
                let a = s.angles.unwrap();
                assert!(a.theta == 0.0 && a.theta_dot == 0.0 && a.phi_dot == 0.0);
                assert!(s.com.p[0] == 0.0 && s.com.p[1] == 0.0);
                assert!(s.com.p[2].is_finite() && s.grf_z.is_finite() && s.grf_z >= -1e-9);
            }
        }
    }
}

#[test]
fn com_passing_within_a_millimetre_of_the_vertical() {
    // x from −0.1 m at 0.6 m/s, 1 mm lateral offset, ZMP under the line of the CoM.
    let z = 0.8;
    let ph = phase(
        0.3,
        Boundary::rest(z),
        Boundary::rest(z),
        &[[0.0, 0.0, 0.001]],
    );
    let init = SupportState {
        s: [-0.1 / z, 0.001 / z],
        sd: [0.6 / z, 0.0],
    };
    for body in [symmetric(), unsymmetric()] {
        let out = run_support(&body, TwistFree, ph, init, 0.001).unwrap();
        let closest = out
            .iter()
            .map(|s| s.com.p[0].hypot(s.com.p[1]))
            .fold(f64::INFINITY, f64::min);
        assert!(closest < 0.0015, "closest approach {closest} m");
        assert!(
            out.iter()
                .all(|s| s.com.p.iter().chain(s.com.v.iter()).all(|v| v.is_finite()))
        );
        let r = zmp_residual_twist_free_cartesian(&body, &out, 0.001);
        assert!(r < 1e-3, "near-pole residual {r} m");
        let r_pm = zmp_residual_twist_free_cartesian(&point_mass(), &out, 0.001);
        if !body.inertia().is_diagonal() {
            assert!(
                r_pm > 5.0 * r.max(1e-4),
                "inertia had no visible effect ({r_pm} vs {r})"
            );
        }
        // Bounded: the lateral motion stays within a few millimetres of the point-mass one.
        let pm = run_support(&point_mass(), TwistFree, ph, init, 0.001).unwrap();
        let dev = out
            .iter()
            .zip(&pm)
            .map(|(a, b)| (a.com.p[1] - b.com.p[1]).abs())
            .fold(0.0, f64::max);
        assert!(dev < 0.005, "lateral deviation from point mass {dev} m");
    }
    // The paper's model yaws with the azimuth: it must stay finite or stop with a typed error.
    match run_support(&unsymmetric(), Paper, ph, init, 0.001) {
        Ok(out) => assert!(out.iter().all(|s| s.com.p.iter().all(|v| v.is_finite()))),
        Err(e) => assert!(matches!(
            e.error,
            ezr::core::planner::StepError::Support {
                error: SupportError::Diverged { .. }
                    | SupportError::ZenithLimit { .. }
                    | SupportError::Singular { .. },
                ..
            }
        )),
    }
}

#[test]
fn closed_form_agrees_with_the_two_by_two_solver() {
    let body = unsymmetric();
    let mut checked = 0;
    for i in 0..200 {
        let f = i as f64;
        let a = Angles {
            theta: 0.05 + 0.3 * ((f * 0.37).sin() * 0.5 + 0.5),
            phi: -3.0 + 6.0 * ((f * 0.71).cos() * 0.5 + 0.5),
            theta_dot: (f * 1.3).sin(),
            phi_dot: 2.0 * (f * 0.9).cos(),
            theta_ddot: 0.0,
            phi_ddot: 0.0,
        };
        let z = [
            0.7 + 0.1 * (f * 0.2).sin(),
            0.3 * (f * 0.5).cos(),
            -3.0 + 6.0 * (f * 0.3).sin().abs(),
        ];
        let zmp = [0.05 * (f * 0.4).sin(), 0.03 * (f * 0.6).cos()];
        let t = tilt_from_angles(&a);
        let sdd = resolve(
            &body,
            Paper,
            z,
            zmp,
            &SupportState { s: t.s, sd: t.sd },
            0.0,
        )
        .unwrap();
        let two = angles_from_tilt(
            &Tilt {
                s: t.s,
                sd: t.sd,
                sdd,
            },
            0.0,
        );
        let cf = closed_form(&body, z, zmp, a.theta, a.phi, a.theta_dot, a.phi_dot).unwrap();
        let scale = 1.0 + two.theta_ddot.abs().max(two.phi_ddot.abs());
        assert!(
            (cf[0] - two.theta_ddot).abs() < 1e-9 * scale,
            "theta_ddot {} vs {}",
            cf[0],
            two.theta_ddot
        );
        assert!(
            (cf[1] - two.phi_ddot).abs() < 1e-9 * scale,
            "phi_ddot {} vs {}",
            cf[1],
            two.phi_ddot
        );
        checked += 1;
    }
    assert_eq!(checked, 200);
    // Where the closed form is undefined (symmetric body: J_m = 0) the 2×2 solver still works.
    let sym = symmetric();
    assert!(matches!(
        closed_form(&sym, [0.8, 0.0, 0.0], [0.0; 2], 0.1, 0.3, 0.2, 0.1),
        Err(ClosedFormError::JmZero { .. })
    ));
    let t = tilt_from_angles(&Angles {
        theta: 0.1,
        phi: 0.3,
        theta_dot: 0.2,
        phi_dot: 0.1,
        ..Default::default()
    });
    assert!(
        resolve(
            &sym,
            Paper,
            [0.8, 0.0, 0.0],
            [0.0; 2],
            &SupportState { s: t.s, sd: t.sd },
            0.0
        )
        .is_ok()
    );
}
