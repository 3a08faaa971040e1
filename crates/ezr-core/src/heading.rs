//! Headings: rotations about the world's vertical axis.
//!
//! A turning gait designs each support phase in its own *heading frame*: the support
//! frame (origin at the support point) turned about world z by the phase's heading `ψ`
//! (rad, counter-clockwise seen from above, 0 = world x). The phase's ZMP reference,
//! polygon, orbit target and spherical chart live in that frame, so a stride designed for
//! running along x holds for running along any heading. The planner turns states between
//! the heading frame and the world-aligned support frame with these functions; at `ψ = 0`
//! they are the identity, bit for bit.

#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

use crate::spherical::Cartesian;

/// The angle `a` (rad) wrapped into [−π, π): a heading difference.
pub fn wrap(a: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    let x = a + PI;
    x - TAU * (x / TAU).floor() - PI
}

/// `v` (x-y, any unit) turned by `psi` rad about z.
pub fn rotate(psi: f64, v: [f64; 2]) -> [f64; 2] {
    if psi == 0.0 {
        return v;
    }
    let (s, c) = psi.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// A CoM state `[x, y, ẋ, ẏ]` (m, m/s) turned by `psi` rad about z (position and velocity
/// alike).
pub fn rotate4(psi: f64, x: [f64; 4]) -> [f64; 4] {
    let p = rotate(psi, [x[0], x[1]]);
    let v = rotate(psi, [x[2], x[3]]);
    [p[0], p[1], v[0], v[1]]
}

/// A 3-D vector turned by `psi` rad about z.
pub fn rotate3(psi: f64, v: [f64; 3]) -> [f64; 3] {
    let h = rotate(psi, [v[0], v[1]]);
    [h[0], h[1], v[2]]
}

/// A CoM position, velocity and acceleration turned by `psi` rad about z.
pub fn rotate_cartesian(psi: f64, c: &Cartesian) -> Cartesian {
    Cartesian {
        p: rotate3(psi, c.p),
        v: rotate3(psi, c.v),
        a: rotate3(psi, c.a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_takes_x_to_y_and_back() {
        let r = rotate(core::f64::consts::FRAC_PI_2, [1.0, 0.0]);
        assert!((r[0]).abs() < 1e-15 && (r[1] - 1.0).abs() < 1e-15, "{r:?}");
        let x = [0.3, -0.2, 1.5, 0.1];
        let back = rotate4(-0.7, rotate4(0.7, x));
        for i in 0..4 {
            assert!((back[i] - x[i]).abs() < 1e-15);
        }
        // Lengths are kept.
        let y = rotate4(0.7, x);
        let n = |a: f64, b: f64| (a * a + b * b).sqrt();
        assert!((n(y[0], y[1]) - n(x[0], x[1])).abs() < 1e-15);
        assert_eq!(rotate(0.0, [0.1, 0.2]), [0.1, 0.2]);
        assert!((wrap(2.0 * core::f64::consts::PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((wrap(-0.1) + 0.1).abs() < 1e-15);
    }
}
