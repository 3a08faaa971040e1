//! Piecewise schedules of quintic segments (z(t), foot height, ψ), fixed capacity.

use crate::quintic::{Boundary, Quintic, QuinticError};
use core::fmt;

/// Why a segment could not be appended to a [`Schedule`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScheduleError {
    /// The schedule already holds its capacity `N` of segments; the rejected segment is
    /// handed back.
    Full {
        /// The segment that was not appended.
        rejected: Quintic,
    },
    /// The new segment's start does not continue the previous segment's end: position and
    /// velocity must match within 1e-9 (absolute, in the quantity's units).
    Discontinuous {
        /// Index the segment would have had.
        index: usize,
        /// `"position"` or `"velocity"`.
        quantity: &'static str,
        /// Previous end value.
        previous_end: f64,
        /// New start value.
        new_start: f64,
    },
    /// A segment could not be built.
    Segment(QuinticError),
}

impl fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScheduleError::Full { .. } => {
                write!(f, "schedule is full: no room for another segment")
            }
            ScheduleError::Discontinuous {
                index,
                quantity,
                previous_end,
                new_start,
            } => write!(
                f,
                "segment {index}: start {quantity} {new_start} differs from the previous end {previous_end} (allowed difference 1e-9)"
            ),
            ScheduleError::Segment(e) => write!(f, "{e}"),
        }
    }
}
impl core::error::Error for ScheduleError {}

impl From<QuinticError> for ScheduleError {
    fn from(e: QuinticError) -> Self {
        ScheduleError::Segment(e)
    }
}

/// Continuity tolerance of [`Schedule::push`] (absolute, quantity's units).
pub const CONTINUITY_TOL: f64 = 1e-9;

/// Up to `N` quintic segments laid end to end from local time 0 (s). Position and
/// velocity are continuous; acceleration may jump (a phase's own choice).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule<const N: usize> {
    seg: [Quintic; N],
    start: [f64; N],
    len: usize,
    duration: f64,
}

impl<const N: usize> Default for Schedule<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Schedule<N> {
    /// An empty schedule.
    pub const fn new() -> Self {
        Schedule {
            seg: [ZERO_Q; N],
            start: [0.0; N],
            len: 0,
            duration: 0.0,
        }
    }

    /// Append a segment; continuity with the previous one is checked. On failure the
    /// schedule is unchanged.
    pub fn push(&mut self, q: Quintic) -> Result<(), ScheduleError> {
        if self.len == N {
            return Err(ScheduleError::Full { rejected: q });
        }
        if self.len > 0 {
            let prev = self.seg[self.len - 1];
            let e = prev.eval(prev.duration());
            let s = q.eval(0.0);
            for (quantity, a, b) in [("position", e.p, s.p), ("velocity", e.v, s.v)] {
                if (a - b).abs() > CONTINUITY_TOL {
                    return Err(ScheduleError::Discontinuous {
                        index: self.len,
                        quantity,
                        previous_end: a,
                        new_start: b,
                    });
                }
            }
        }
        self.seg[self.len] = q;
        self.start[self.len] = self.duration;
        self.duration += q.duration();
        self.len += 1;
        Ok(())
    }

    /// Append the quintic from the current end `(p, v, a)` to `end` over `duration`.
    /// The first segment of an empty schedule needs [`push`](Self::push).
    pub fn push_to(&mut self, duration: f64, end: Boundary) -> Result<(), ScheduleError> {
        let start = self.end().unwrap_or_default();
        let q = Quintic::new(duration, start, end)?;
        self.push(q)
    }

    /// This schedule with its first segment started from `start` instead (the segment's
    /// duration and end, and every later segment, unchanged): a phase re-planned from a
    /// measured state. An empty schedule comes back as it is.
    pub fn with_start(&self, start: Boundary) -> Result<Self, QuinticError> {
        let mut s = *self;
        if self.len > 0 {
            let q = self.seg[0];
            s.seg[0] = Quintic::new(q.duration(), start, q.eval(q.duration()))?;
        }
        Ok(s)
    }

    /// A one-segment schedule.
    pub fn single(q: Quintic) -> Self {
        let mut s = Self::new();
        if N > 0 {
            s.seg[0] = q;
            s.len = 1;
            s.duration = q.duration();
        }
        s
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.len
    }
    /// `true` when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// The segments.
    pub fn segments(&self) -> &[Quintic] {
        &self.seg[..self.len]
    }
    /// Value at the end of the last segment.
    pub fn end(&self) -> Option<Boundary> {
        if self.len == 0 {
            None
        } else {
            let q = &self.seg[self.len - 1];
            Some(q.eval(q.duration()))
        }
    }

    /// Value, rate, second rate at local time `t` (s), clamped to `[0, duration]`. An empty
    /// schedule evaluates to zero.
    #[inline]
    pub fn eval(&self, t: f64) -> Boundary {
        if self.len == 0 {
            return Boundary::default();
        }
        let t = t.clamp(0.0, self.duration);
        let mut i = self.len - 1;
        while i > 0 && t < self.start[i] {
            i -= 1;
        }
        let tau = (t - self.start[i]).min(self.seg[i].duration());
        self.seg[i].eval(tau)
    }

    /// Smallest second derivative over the whole schedule (exact per segment).
    pub fn min_acceleration(&self) -> f64 {
        self.segments()
            .iter()
            .map(Quintic::min_acceleration)
            .fold(f64::INFINITY, f64::min)
    }
    /// Smallest value over the whole schedule.
    pub fn min_value(&self) -> f64 {
        self.segments()
            .iter()
            .map(Quintic::min_value)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Placeholder for unused slots (never evaluated: `len` excludes them).
const ZERO_Q: Quintic = Quintic::ZERO;

#[cfg(test)]
mod tests;
