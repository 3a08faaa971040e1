//! The loop's clockwork, without a clock: the absolute-deadline schedule ([`Deadline`])
//! and a fixed-size latency histogram ([`Histogram`]). Both take times in ns as input, so
//! they are tested with made-up times; [`crate::ipc`] feeds them `CLOCK_MONOTONIC`.

/// Sub-buckets per power of two above 64 ns (relative resolution 1/32 ≈ 3 %).
const SUB: u64 = 32;
/// Bucket count: 64 exact buckets for 0-63 ns, then 32 per octave up to 2⁶⁴ ns.
const BUCKETS: usize = 64 + 58 * SUB as usize;

/// A latency histogram in ns: exact below 64 ns, then 32 buckets per power of two (values
/// are reported as their bucket's lower bound, at most 3 % low). Fixed size: recording
/// never allocates.
#[derive(Clone, Debug)]
pub struct Histogram {
    counts: [u64; BUCKETS],
    n: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            counts: [0; BUCKETS],
            n: 0,
            max: 0,
        }
    }
}

fn bucket(ns: u64) -> usize {
    if ns < 64 {
        return ns as usize;
    }
    let e = 63 - u64::from(ns.leading_zeros()); // 2^e <= ns, e >= 6
    let m = ns >> (e - 5); // 32..=63
    (64 + (e - 6) * SUB + (m - SUB)) as usize
}

fn lower_bound(b: usize) -> u64 {
    if b < 64 {
        return b as u64;
    }
    let k = (b - 64) as u64;
    let e = k / SUB + 6;
    let m = k % SUB + SUB;
    m << (e - 5)
}

impl Histogram {
    /// Count one value, ns.
    pub fn record(&mut self, ns: u64) {
        if let Some(c) = self.counts.get_mut(bucket(ns)) {
            *c += 1;
        }
        self.n += 1;
        self.max = self.max.max(ns);
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Largest value recorded, ns (exact).
    pub fn max(&self) -> u64 {
        self.max
    }

    /// The `q`-quantile (0 to 1), ns: the lower bound of the bucket holding the value of
    /// rank `ceil(q·n)`; 0 when empty.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.n == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.n as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (b, c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return lower_bound(b).min(self.max);
            }
        }
        self.max
    }

    /// `p50 … µs, p99 … µs, p99.9 … µs, max … µs (n samples)`.
    pub fn summary(&self) -> String {
        let us = |ns: u64| ns as f64 / 1000.0;
        format!(
            "p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs ({} samples)",
            us(self.quantile(0.5)),
            us(self.quantile(0.99)),
            us(self.quantile(0.999)),
            us(self.max),
            self.n
        )
    }
}

/// An absolute-deadline schedule: tick `k` is due at `start + k·period`. A tick that ends
/// after one or more deadlines skips them (counted as misses) and the next tick is due at
/// the first deadline still ahead: the loop re-phases onto its grid, never bursting
/// catch-up ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Deadline {
    period: u64,
    next: u64,
}

/// When to wake up, and how many deadlines the last tick missed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wake {
    /// Absolute wake-up time, ns.
    pub at: u64,
    /// Deadlines passed while the tick ran (0 when it ended in time).
    pub missed: u64,
}

impl Deadline {
    /// First tick due at `start` (ns), then every `period` ns (≥ 1).
    pub fn new(start: u64, period: u64) -> Self {
        Deadline {
            period: period.max(1),
            next: start,
        }
    }

    /// The deadline of the next tick, ns.
    pub fn next(&self) -> u64 {
        self.next
    }

    /// A tick due at [`Deadline::next`] ended at `now` (ns): the next wake-up.
    pub fn after_tick(&mut self, now: u64) -> Wake {
        let due = self.next.saturating_add(self.period);
        if now < due {
            self.next = due;
            return Wake { at: due, missed: 0 };
        }
        // Deadlines `due, due + period, …` up to `now` have passed.
        let missed = (now - due) / self.period + 1;
        self.next = due.saturating_add(missed.saturating_mul(self.period));
        Wake {
            at: self.next,
            missed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_monotonic_and_within_three_percent() {
        let mut last = 0;
        for ns in (0..200_000u64).chain([1 << 20, 123_456_789, u64::MAX / 3]) {
            let b = bucket(ns);
            assert!(b >= last || ns == 1 << 20, "bucket order at {ns}");
            last = b;
            let lo = lower_bound(b);
            assert!(lo <= ns, "{lo} > {ns}");
            assert!((ns - lo) as f64 <= ns as f64 / 32.0 + 1e-9, "{ns}: {lo}");
            assert!(b < BUCKETS);
        }
    }

    #[test]
    fn quantiles_match_a_sorted_recomputation() {
        // A skewed sample: mostly ~20 µs, a tail to 3 ms.
        let mut h = Histogram::default();
        let mut v = vec![];
        let mut x: u64 = 12345;
        for _ in 0..100_000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let ns = (20_000.0 / (1.0 - u).powf(0.5)).min(3e6) as u64;
            h.record(ns);
            v.push(ns);
        }
        v.sort_unstable();
        for q in [0.5, 0.9, 0.99, 0.999] {
            let exact = v[((q * v.len() as f64).ceil() as usize).max(1) - 1];
            let got = h.quantile(q);
            assert!(
                got <= exact && (exact - got) as f64 <= exact as f64 / 32.0,
                "q {q}: {got} vs {exact}"
            );
        }
        assert_eq!(h.max(), *v.last().unwrap());
        assert_eq!(h.count(), 100_000);
    }

    #[test]
    fn on_time_ticks_follow_the_grid() {
        let mut d = Deadline::new(1_000, 1_000);
        assert_eq!(
            d.after_tick(1_300),
            Wake {
                at: 2_000,
                missed: 0
            }
        );
        assert_eq!(
            d.after_tick(2_999),
            Wake {
                at: 3_000,
                missed: 0
            }
        );
    }

    #[test]
    fn one_long_tick_rephases_without_catch_up_burst() {
        let mut d = Deadline::new(0, 1_000);
        // Tick due at 0 ends at 3 500: deadlines 1 000, 2 000 and 3 000 passed.
        assert_eq!(
            d.after_tick(3_500),
            Wake {
                at: 4_000,
                missed: 3
            }
        );
        // The next tick is on the grid again and in time: one tick per period, no burst.
        assert_eq!(
            d.after_tick(4_100),
            Wake {
                at: 5_000,
                missed: 0
            }
        );
        // Ending exactly on a deadline misses it.
        assert_eq!(
            d.after_tick(6_000),
            Wake {
                at: 7_000,
                missed: 1
            }
        );
    }

    #[test]
    fn sustained_slow_period_misses_every_deadline_once() {
        // Ticks that take 1.5 periods: every wake-up is one period later than planned, one
        // deadline missed each tick, and wake-ups stay on the grid.
        let mut d = Deadline::new(0, 1_000);
        let mut now = 0;
        for _ in 0..10 {
            let w = d.after_tick(now + 1_500);
            assert_eq!(w.missed, 1);
            assert_eq!(w.at % 1_000, 0);
            assert!(w.at > now + 1_500);
            now = w.at;
        }
    }
}
