//! The paper's closed form (14)-(19), corrected: a second method for θ̈ and φ̈.
//!
//! Projecting eq. (11) on the radial and tangential horizontal directions (12) gives
//!
//! ```text
//! τ_a = −θ̈ K + φ̇² J_β − θ̇ J̇_α + J_g + φ̈ J_m                                   (14)
//! τ_b =  θ̈ K_b + J_m (θ̇² − φ̇²) + θ̇ φ̇ (2 J_α μ₂ + I_yy + I_xx − I_zz) + φ̈ J_β + φ̇ J̇_α μ₁   (15)
//! ```
//!
//! with `K = J_α + 2 I_xy μ₃ + I_xx μ₅ + I_yy μ₄`, `K_b = I_xy cos2φ + (I_xx − I_yy) μ₃` and the
//! symbols of (13); products of inertia in the paper's sign (`I_xy = ∫xy dm`).
//!
//! Corrections to the printed text (re-derived symbolically from (1)-(13) and checked
//! against the 2×2 solver in tests):
//! - `J_β = J_α μ₁ + J_p` (printed `+ J_m`; `J_p`, defined in (13), is otherwise unused).
//! - (18) is `Γ₃ = τ_a + θ̈ K − φ̇² J_β + θ̇ J̇_α − J_g` (the print garbles the bracket and
//!   drops the dot of `J̇_α`), and (19) is `φ̈ = Γ₃ / J_m` ("I_co" is OCR damage for `J_m`).
//!
//! The form divides by `J_m = I_yz cosφ − I_xz sinφ`, which is zero for every body
//! symmetric about its axes, and by `Γ₂`: it is only defined where both are non-zero. It
//! uses the paper's angular velocity (7). Prefer [`support::resolve`](crate::support::resolve).

use crate::body::RigidBody;
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Why the closed form is undefined at a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClosedFormError {
    /// An input is NaN or infinite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// `|J_m|` (kg·m²) is below 1e-12 of the inertia scale: (19) divides by it. Symmetric
    /// bodies always land here.
    JmZero {
        /// `J_m`, kg·m².
        jm: f64,
    },
    /// `|Γ₂|` is below 1e-12 of its scale: (19) divides by it.
    Gamma2Zero {
        /// `Γ₂`, kg²·m⁴.
        gamma2: f64,
    },
}

impl fmt::Display for ClosedFormError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClosedFormError::NonFinite { field } => write!(f, "{field} must be finite"),
            ClosedFormError::JmZero { jm } => write!(
                f,
                "closed form undefined: J_m = Iyz cos(phi) - Ixz sin(phi) = {jm} kg*m^2 must be non-zero (use the 2x2 solver)"
            ),
            ClosedFormError::Gamma2Zero { gamma2 } => {
                write!(
                    f,
                    "closed form undefined: Gamma_2 = {gamma2} must be non-zero (use the 2x2 solver)"
                )
            }
        }
    }
}
impl core::error::Error for ClosedFormError {}

/// θ̈ and φ̈ (rad/s²) from (14)-(19), corrected, with the paper's angular velocity (7).
/// `z = [z, ż, z̈]` (m, m/s, m/s²), `zmp` support frame (m), angles (rad) and rates (rad/s).
pub fn closed_form(
    body: &RigidBody,
    z: [f64; 3],
    zmp: [f64; 2],
    theta: f64,
    phi: f64,
    theta_dot: f64,
    phi_dot: f64,
) -> Result<[f64; 2], ClosedFormError> {
    let inputs = [
        (z[0], "z"),
        (z[1], "z_dot"),
        (z[2], "z_ddot"),
        (zmp[0], "zmp.x"),
        (zmp[1], "zmp.y"),
        (theta, "theta"),
        (phi, "phi"),
        (theta_dot, "theta_dot"),
        (phi_dot, "phi_dot"),
    ];
    for (v, n) in inputs {
        if !v.is_finite() {
            return Err(ClosedFormError::NonFinite { field: n });
        }
    }
    let m = body.mass();
    let g = body.gravity();
    let im = body.inertia().matrix();
    let (ixx, iyy, izz) = (im[0][0], im[1][1], im[2][2]);
    let [pxy, pxz, pyz] = body.inertia().products();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let (td, pd) = (theta_dot, phi_dot);
    let r = z[0] / ct;
    let r_dot = z[1] / ct + z[0] * td * st / (ct * ct);
    let mu1 = st * ct;
    let mu2 = ct * ct;
    let mu3 = sp * cp;
    let mu4 = cp * cp;
    let mu5 = sp * sp;
    let ja = m * r * r;
    let ja_dot = 2.0 * m * r * r_dot;
    let jg = m * g * r * st;
    let jp = pyz * sp + pxz * cp;
    let jm = pyz * cp - pxz * sp;
    let jb = ja * mu1 + jp;
    let k = ja + 2.0 * pxy * mu3 + ixx * mu5 + iyy * mu4;
    let kb = pxy * (cp * cp - sp * sp) + (ixx - iyy) * mu3;
    let gz = z[2] + g;
    let tx = m * zmp[0] * gz;
    let ty = m * zmp[1] * gz;
    let ta = tx * cp + ty * sp;
    let tb = tx * sp - ty * cp;
    let ra = pd * pd * jb - td * ja_dot + jg;
    let rb =
        jm * (td * td - pd * pd) + td * pd * (2.0 * ja * mu2 + iyy + ixx - izz) + pd * ja_dot * mu1;
    let scale = ixx.abs() + iyy.abs() + izz.abs();
    if !(jm.abs() > 1e-12 * scale) {
        return Err(ClosedFormError::JmZero { jm });
    }
    let gamma1 = tb * jm - ta * jb + jb * ra - rb * jm;
    let gamma2 = kb * jm + jb * k;
    if !(gamma2.abs() > 1e-12 * (kb.abs() * jm.abs() + jb.abs() * k.abs())) {
        return Err(ClosedFormError::Gamma2Zero { gamma2 });
    }
    let theta_ddot = gamma1 / gamma2;
    let gamma3 = ta + theta_ddot * k - ra;
    let phi_ddot = gamma3 / jm;
    if !(theta_ddot.is_finite() && phi_ddot.is_finite()) {
        return Err(ClosedFormError::Gamma2Zero { gamma2 });
    }
    Ok([theta_ddot, phi_ddot])
}
