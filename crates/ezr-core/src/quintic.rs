//! Quintic polynomial segments: position, velocity and acceleration prescribed at both
//! ends (used for z(t), foot height and the flight-phase angles ψ).

use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Boundary condition or evaluated value: position, velocity, acceleration, in the units
/// of the quantity (m, m/s, m/s² for heights; rad, rad/s, rad/s² for angles).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Boundary {
    /// Value.
    pub p: f64,
    /// First time derivative.
    pub v: f64,
    /// Second time derivative.
    pub a: f64,
}

impl Boundary {
    /// `(p, v, a)`.
    pub const fn new(p: f64, v: f64, a: f64) -> Self {
        Boundary { p, v, a }
    }
    /// At rest: `(p, 0, 0)`.
    pub const fn rest(p: f64) -> Self {
        Boundary { p, v: 0.0, a: 0.0 }
    }
    /// `[p, v, a]`.
    pub const fn to_array(self) -> [f64; 3] {
        [self.p, self.v, self.a]
    }
}

/// Why a quintic segment was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QuinticError {
    /// A boundary value is NaN or infinite; `field` names it (`"start.p"`, `"end.a"`, ...).
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// `duration` must be finite and > 0 s.
    DurationNotPositive {
        /// The value given, s.
        duration: f64,
    },
}

impl fmt::Display for QuinticError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            QuinticError::NonFinite { field } => write!(f, "quintic {field} must be finite"),
            QuinticError::DurationNotPositive { duration } => {
                write!(
                    f,
                    "quintic duration = {duration} s: must be finite and > 0 s"
                )
            }
        }
    }
}
impl core::error::Error for QuinticError {}

/// A quintic segment over local time `τ ∈ [0, duration]` (s):
/// `p(τ) = Σ c_k τ^k`, meeting `start` at τ = 0 and `end` at τ = duration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Quintic {
    duration: f64,
    c: [f64; 6],
}

impl Quintic {
    /// The zero polynomial over zero duration (a placeholder for empty slots).
    pub const ZERO: Quintic = Quintic {
        duration: 0.0,
        c: [0.0; 6],
    };

    /// The unique quintic meeting `start` and `end` over `duration` seconds.
    pub fn new(duration: f64, start: Boundary, end: Boundary) -> Result<Self, QuinticError> {
        let checks = [
            (start.p, "start.p"),
            (start.v, "start.v"),
            (start.a, "start.a"),
            (end.p, "end.p"),
            (end.v, "end.v"),
            (end.a, "end.a"),
        ];
        for (v, n) in checks {
            if !v.is_finite() {
                return Err(QuinticError::NonFinite { field: n });
            }
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(QuinticError::DurationNotPositive { duration });
        }
        let t = duration;
        let (p0, v0, a0, p1, v1, a1) = (start.p, start.v, start.a, end.p, end.v, end.a);
        let t2 = t * t;
        let t3 = t2 * t;
        let c3 =
            (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t2) / (2.0 * t3);
        let c4 = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t2)
            / (2.0 * t3 * t);
        let c5 = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * t - (a0 - a1) * t2) / (2.0 * t3 * t2);
        let q = Quintic {
            duration,
            c: [p0, v0, 0.5 * a0, c3, c4, c5],
        };
        if q.c.iter().all(|c| c.is_finite()) {
            Ok(q)
        } else {
            Err(QuinticError::DurationNotPositive { duration })
        }
    }

    /// A constant value (all derivatives zero) over `duration`.
    pub fn constant(duration: f64, p: f64) -> Result<Self, QuinticError> {
        Quintic::new(duration, Boundary::rest(p), Boundary::rest(p))
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// This quintic moved by the constant `d` (its rates unchanged).
    pub fn shifted(&self, d: f64) -> Quintic {
        let mut q = *self;
        q.c[0] += d;
        q
    }

    /// Value, rate and second rate at local time `tau` (s). Outside `[0, duration]` the
    /// polynomial is evaluated as is; callers clamp.
    #[inline]
    pub fn eval(&self, tau: f64) -> Boundary {
        let c = &self.c;
        let p = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
        let v =
            c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
        let a = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
        Boundary { p, v, a }
    }

    /// The smallest second derivative over `[0, duration]` (exact: endpoints and the
    /// roots of the jerk).
    pub fn min_acceleration(&self) -> f64 {
        let c = &self.c;
        // jerk = 6 c3 + 24 c4 τ + 60 c5 τ²
        let (qa, qb, qc) = (60.0 * c[5], 24.0 * c[4], 6.0 * c[3]);
        let mut m = self.eval(0.0).a.min(self.eval(self.duration).a);
        let mut consider = |tau: f64| {
            if tau > 0.0 && tau < self.duration {
                m = m.min(self.eval(tau).a);
            }
        };
        if qa.abs() > 1e-300 {
            let d = qb * qb - 4.0 * qa * qc;
            if d >= 0.0 {
                let sd = d.sqrt();
                consider((-qb + sd) / (2.0 * qa));
                consider((-qb - sd) / (2.0 * qa));
            }
        } else if qb.abs() > 1e-300 {
            consider(-qc / qb);
        }
        m
    }

    /// A lower bound of the value over `[0, duration]`, in O(1): the smallest of 9 equally
    /// spaced values less `A h² / 8`, with `h` their spacing and `A = Σ k(k−1) |c_k| Tᵏ⁻²`
    /// a bound of the second derivative (between two samples a function whose second
    /// derivative stays within ±A lies at most `A h² / 8` below the lower one). Enough to
    /// tell a segment well above a limit without [`Quintic::min_value`]'s search.
    pub fn lower_bound(&self) -> f64 {
        const PIECES: usize = 8;
        let t = self.duration;
        let h = t / PIECES as f64;
        let mut lowest = f64::INFINITY;
        for i in 0..=PIECES {
            lowest = lowest.min(self.eval(h * i as f64).p);
        }
        let mut curvature = 0.0;
        let mut tk = 1.0;
        for (k, c) in self.c.iter().enumerate().skip(2) {
            curvature += (k * (k - 1)) as f64 * c.abs() * tk;
            tk *= t;
        }
        lowest - curvature * h * h / 8.0
    }

    /// The smallest value over `[0, duration]`: endpoints and every local minimum, found by
    /// bisection on the rate within 64 equal sub-intervals (exact to rounding for the
    /// smooth segments used here).
    pub fn min_value(&self) -> f64 {
        let n = 64;
        let at = |i: usize| self.duration * i as f64 / n as f64;
        let mut m = self.eval(0.0).p.min(self.eval(self.duration).p);
        for i in 0..n {
            let (mut lo, mut hi) = (at(i), at(i + 1));
            let (vl, vh) = (self.eval(lo).v, self.eval(hi).v);
            // A rate exactly 0 at `lo` (a flat segment, a start at rest) is a minimum
            // candidate there; only a rate crossing from below 0 is bisected. (Bisecting
            // every flat sub-interval cost a constant stand 5120 evaluations, 0.1 M
            // instructions, in one control tick of the gait sequencer.)
            if vl == 0.0 {
                m = m.min(self.eval(lo).p);
            }
            if !(vl < 0.0 && vh >= 0.0) {
                continue;
            }
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if self.eval(mid).v <= 0.0 {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            m = m.min(self.eval(lo).p).min(self.eval(hi).p);
        }
        m
    }
}

#[cfg(test)]
mod tests;
