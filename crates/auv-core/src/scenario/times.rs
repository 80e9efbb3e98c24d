//! Output sample times generated as the simulation goes: `k / rate_hz` for `k = 0, 1, ...`
//! up to the duration, plus the duration itself when it is not on the grid. Nothing is
//! allocated in proportion to the number of samples, so a scenario that asks for 10^13
//! samples costs nothing until it runs (and the CLI refuses it before that, see
//! `--max-samples`).

use super::build::positive;
use super::error::SpecError;
use alloc::vec::Vec;

/// The output sample times of a scenario, s: `k / rate_hz` for `k = 0..=n_grid`, then the
/// duration when it lies past the last grid point (by more than `1e-9` of the duration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleTimes {
    rate_hz: f64,
    /// Index of the last grid sample (`floor(duration * rate + 1e-9)`, saturated).
    n_grid: u64,
    /// The duration, when it is an extra sample after the grid.
    tail_secs: Option<f64>,
}

impl SampleTimes {
    /// The sample times of a run of `duration_secs` sampled at `rate_hz` (the scenario's
    /// `output.rate_hz`, validated here as a finite number > 0). `duration_secs` must be
    /// finite and > 0 (checked by the caller).
    pub fn new(duration_secs: f64, rate_hz: f64) -> Result<Self, SpecError> {
        let rate = positive("output.rate_hz", rate_hz)?;
        // `as u64` saturates (a product beyond 2^64 gives u64::MAX, never UB).
        let n_grid = libm::floor(duration_secs * rate + 1e-9) as u64;
        let last_grid = n_grid as f64 / rate;
        let tail_secs = (duration_secs - last_grid > 1e-9 * duration_secs).then_some(duration_secs);
        Ok(Self {
            rate_hz: rate,
            n_grid,
            tail_secs,
        })
    }

    /// Number of samples (saturated at `u64::MAX`).
    pub fn count(&self) -> u64 {
        self.n_grid
            .saturating_add(1)
            .saturating_add(u64::from(self.tail_secs.is_some()))
    }

    /// Number of samples as `usize` (saturated).
    pub fn len(&self) -> usize {
        usize::try_from(self.count()).unwrap_or(usize::MAX)
    }

    /// Never empty (there is always the sample at t = 0); for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The output rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Sample `k`, s (`k < count()`; past the end, the last sample).
    pub fn get(&self, k: u64) -> f64 {
        if k <= self.n_grid {
            k as f64 / self.rate_hz
        } else {
            self.last()
        }
    }

    /// The last sample time (the duration, to within `1e-9` of it), s.
    pub fn last(&self) -> f64 {
        self.tail_secs
            .unwrap_or_else(|| self.n_grid as f64 / self.rate_hz)
    }

    /// Replaces the contents of `buf` with samples `start..end` (clamped to `count()`).
    pub fn fill(&self, start: u64, end: u64, buf: &mut Vec<f64>) {
        buf.clear();
        let end = end.min(self.count());
        let mut k = start;
        while k < end {
            buf.push(self.get(k));
            k += 1;
        }
    }

    /// The first `n` samples only (for tests and fuzzing: a short prefix of a long run).
    pub fn prefix(&self, n: u64) -> Self {
        if n == 0 || n > self.count() {
            return *self;
        }
        if n - 1 <= self.n_grid {
            Self {
                rate_hz: self.rate_hz,
                n_grid: n - 1,
                tail_secs: None,
            }
        } else {
            *self
        }
    }

    /// Every sample, in order (allocates: for the callers that want them all, after checking
    /// [`SampleTimes::count`]).
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::new();
        self.fill(0, self.count(), &mut v);
        v
    }

    /// An iterator over the samples.
    pub fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.count()).map(|k| self.get(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The times the scenario builder allocated before (the reference formula).
    fn reference(duration: f64, rate: f64) -> Vec<f64> {
        let n = libm::floor(duration * rate + 1e-9) as usize;
        let mut t: Vec<f64> = (0..=n).map(|k| k as f64 / rate).collect();
        if duration - t[n] > 1e-9 * duration {
            t.push(duration);
        }
        t
    }

    #[test]
    fn generated_times_equal_the_allocated_ones_bit_for_bit() {
        for &(d, r) in &[
            (60.0, 10.0),
            (60.0, 50.0),
            (10.05, 10.0),
            (1.0, 3.0),
            (0.3, 7.0),
            (100.0, 0.3),
            (0.01, 1.0),
        ] {
            let s = SampleTimes::new(d, r).unwrap();
            let want = reference(d, r);
            assert_eq!(s.to_vec(), want, "duration {d}, rate {r}");
            assert_eq!(s.count() as usize, want.len());
            assert_eq!(s.last(), *want.last().unwrap());
            let mut buf = Vec::new();
            s.fill(2, 5, &mut buf);
            assert_eq!(buf, want[2.min(want.len())..5.min(want.len())]);
        }
    }

    #[test]
    fn huge_requests_are_counted_without_allocating() {
        // 1e12 s at 10 Hz: 1e13 + 1 samples; 100 s at 1e300 Hz saturates.
        let s = SampleTimes::new(1e12, 10.0).unwrap();
        assert_eq!(s.count(), 10_000_000_000_001);
        assert_eq!(s.last(), 1e12);
        let s = SampleTimes::new(100.0, 1e300).unwrap();
        assert_eq!(s.count(), u64::MAX);
        assert!(SampleTimes::new(1.0, f64::NAN).is_err());
        assert!(SampleTimes::new(1.0, 0.0).is_err());
        assert!(SampleTimes::new(1.0, f64::INFINITY).is_err());
    }

    #[test]
    fn prefix_keeps_the_first_samples() {
        let s = SampleTimes::new(10.05, 10.0).unwrap();
        let p = s.prefix(3);
        assert_eq!(p.to_vec(), [0.0, 0.1, 0.2]);
        assert_eq!(s.prefix(1000), s);
    }
}
