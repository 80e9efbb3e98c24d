//! Streams on one time base: ordering and de-duplicating a topic's stamps, linear
//! interpolation of states and zero-order hold of commands onto the rows, with gaps longer
//! than a limit left missing (NaN), never bridged.

/// A topic's samples in arrival order: stamps (ns) and one value series per mapped field.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Stamps, ns.
    pub t: Vec<i64>,
    /// Field `i` of every sample.
    pub values: Vec<Vec<f64>>,
}

/// What [`Samples::order`] found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OrderReport {
    /// Samples whose stamp was earlier than the previous sample's (sorted into place).
    pub out_of_order: usize,
    /// Samples with the stamp of another (the last to arrive is kept).
    pub duplicates: usize,
}

impl Samples {
    /// Sorts by stamp (stable) and keeps the last-arrived sample of each duplicated stamp.
    pub fn order(&mut self) -> OrderReport {
        let out_of_order = self.t.windows(2).filter(|w| w[1] < w[0]).count();
        let mut idx: Vec<usize> = (0..self.t.len()).collect();
        if out_of_order > 0 {
            idx.sort_by_key(|&i| self.t[i]);
        }
        // Keep the last of each run of equal stamps (the stable sort keeps arrival order).
        let mut keep: Vec<usize> = Vec::with_capacity(idx.len());
        for (k, &i) in idx.iter().enumerate() {
            if idx.get(k + 1).is_some_and(|&j| self.t[j] == self.t[i]) {
                continue;
            }
            keep.push(i);
        }
        let duplicates = idx.len() - keep.len();
        if out_of_order > 0 || duplicates > 0 {
            self.t = keep.iter().map(|&i| self.t[i]).collect();
            for v in &mut self.values {
                *v = keep.iter().map(|&i| v[i]).collect();
            }
        }
        OrderReport {
            out_of_order,
            duplicates,
        }
    }
}

/// The median interval of sorted stamps, ns (`None` below two samples).
pub fn median_interval(t: &[i64]) -> Option<i64> {
    let mut d: Vec<i64> = t.windows(2).map(|w| w[1].saturating_sub(w[0])).collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable(mid);
    Some(*m)
}

/// Number of intervals of sorted stamps `t` longer than `gap_ns`.
pub fn count_gaps(t: &[i64], gap_ns: i64) -> usize {
    t.windows(2)
        .filter(|w| w[1].saturating_sub(w[0]) > gap_ns)
        .count()
}

/// Linear interpolation of `(t, y)` (sorted, distinct stamps) at sorted `rows`: a row on a
/// sample takes its value exactly; between samples further apart than `gap_ns`, and outside
/// the samples, NaN.
pub fn interpolate(t: &[i64], y: &[f64], rows: &[i64], gap_ns: i64) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows.len());
    let mut i = 0;
    for &tq in rows {
        while i + 1 < t.len() && t[i + 1] <= tq {
            i += 1;
        }
        let v = match (t.get(i), t.get(i + 1)) {
            (Some(&t0), _) if t0 == tq => y[i],
            (Some(&t0), Some(&t1)) if t0 < tq && tq < t1 && t1.saturating_sub(t0) <= gap_ns => {
                let w = (tq - t0) as f64 / (t1 - t0) as f64;
                y[i] + w * (y[i + 1] - y[i])
            }
            _ => f64::NAN,
        };
        out.push(v);
    }
    out
}

/// Zero-order hold of `(t, y)` at sorted `rows`: the last sample at or before the row, for
/// at most `gap_ns` after it; NaN before the first sample and beyond the hold.
pub fn hold(t: &[i64], y: &[f64], rows: &[i64], gap_ns: i64) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows.len());
    let mut i = 0;
    for &tq in rows {
        while i + 1 < t.len() && t[i + 1] <= tq {
            i += 1;
        }
        let v = match t.get(i) {
            Some(&t0) if t0 <= tq && tq.saturating_sub(t0) <= gap_ns => y[i],
            _ => f64::NAN,
        };
        out.push(v);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_sorts_and_keeps_the_last_duplicate() {
        let mut s = Samples {
            t: vec![0, 20, 10, 20, 30],
            values: vec![vec![0.0, 2.0, 1.0, 2.5, 3.0]],
        };
        let r = s.order();
        assert_eq!(
            r,
            OrderReport {
                out_of_order: 1,
                duplicates: 1
            }
        );
        assert_eq!(s.t, [0, 10, 20, 30]);
        assert_eq!(s.values[0], [0.0, 1.0, 2.5, 3.0]);
    }

    #[test]
    fn interpolation_and_hold_respect_gaps() {
        let t = [0, 10, 20, 100];
        let y = [0.0, 1.0, 2.0, 10.0];
        let rows = [0, 5, 10, 15, 50, 100, 110];
        let lin = interpolate(&t, &y, &rows, 30);
        assert_eq!(lin[..4], [0.0, 0.5, 1.0, 1.5]);
        assert!(lin[4].is_nan(), "the 20..100 gap is not bridged");
        assert_eq!(lin[5], 10.0);
        assert!(lin[6].is_nan(), "no extrapolation");
        let h = hold(&t, &y, &rows, 30);
        assert_eq!(h[..4], [0.0, 0.0, 1.0, 1.0]);
        assert_eq!(h[4], 2.0, "held 30 ns after its sample");
        assert_eq!(h[5], 10.0);
        assert_eq!(h[6], 10.0);
        assert!(hold(&t, &y, &[-1], 30)[0].is_nan());
        assert!(hold(&t, &y, &[51], 30)[0].is_nan());
    }
}
