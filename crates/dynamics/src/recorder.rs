//! Recorder: decimated and windowed time series, column-major, memory bounded by what is
//! recorded (not by the simulated time).

use crate::config::RecordConfig;

/// Recorded columns, in order (docs/scenario-format.md).
pub const COLUMNS: [&str; 27] = [
    "t",
    "x_w",
    "x_cw",
    "x_s",
    "x_p",
    "v_w",
    "v_cw",
    "v_s",
    "v_p",
    "delta",
    "f_nip",
    "f_mot",
    "f_d",
    "f_exc",
    "f_set",
    "u_surface",
    "radius",
    "speed_act",
    "diff_speed",
    "limited",
    "drive_error",
    "play_open",
    "p_a",
    "p_b",
    "f_link",
    "drive_state",
    "drive_fault",
];

#[derive(Clone)]
pub struct Recorder {
    every: u64,
    countdown: u64,
    /// Sample-index ranges [first, last] to record; empty = all.
    windows: Vec<(u64, u64)>,
    pub data: Vec<Vec<f64>>,
}

impl Recorder {
    pub fn new(c: &RecordConfig, t0: f64, sample_time: f64, n_samples: u64) -> Self {
        let index = |t: f64| ((t - t0) / sample_time).round().max(0.0) as u64;
        let windows: Vec<(u64, u64)> = c
            .windows
            .iter()
            .map(|w| (index(w[0]), index(w[1])))
            .collect();
        let every = c.every.max(1) as u64;
        let expected = if windows.is_empty() {
            n_samples / every + 1
        } else {
            windows
                .iter()
                .map(|(a, b)| (b.saturating_sub(*a)) / every + 1)
                .sum()
        };
        // Reserve what is expected up to a million rows (160 MB); beyond, the columns grow.
        let cap = expected.min(1_000_000) as usize;
        Recorder {
            every,
            countdown: 0,
            windows,
            data: COLUMNS.iter().map(|_| Vec::with_capacity(cap)).collect(),
        }
    }

    /// Whether sample `sample` is recorded. Called once per sample with increasing `sample`:
    /// a countdown replaces the 64-bit division of `sample % every`.
    #[inline]
    pub fn wants(&mut self, sample: u64) -> bool {
        let due = self.countdown == 0;
        self.countdown = if due {
            self.every - 1
        } else {
            self.countdown - 1
        };
        debug_assert_eq!(due, sample.is_multiple_of(self.every));
        due && (self.windows.is_empty()
            || self
                .windows
                .iter()
                .any(|(a, b)| sample >= *a && sample <= *b))
    }

    /// The first sample at or after `from` that is recorded (`u64::MAX`: none): every
    /// `every`-th sample, inside a window if there are any. For a caller that steps to it
    /// without asking per sample (`wants`' countdown is then not kept).
    pub fn next_wanted(&self, from: u64) -> u64 {
        let on_grid = |k: u64| k.div_ceil(self.every).saturating_mul(self.every);
        if self.windows.is_empty() {
            return on_grid(from);
        }
        self.windows
            .iter()
            .map(|&(a, _)| on_grid(from.max(a)))
            .zip(&self.windows)
            .filter_map(|(k, &(_, b))| (k <= b).then_some(k))
            .min()
            .unwrap_or(u64::MAX)
    }

    pub fn push(&mut self, row: &[f64; COLUMNS.len()]) {
        for (col, v) in self.data.iter_mut().zip(row) {
            col.push(*v);
        }
    }

    pub fn len(&self) -> usize {
        self.data[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RecordConfig;

    #[test]
    fn the_next_wanted_sample_is_the_next_one_wants_records() {
        // Every 7th sample inside two windows (given out of order, overlapping the end), and
        // every 3rd without windows: next_wanted(k) is the first k' >= k that wants(k') takes.
        let windowed = RecordConfig {
            every: 7,
            windows: vec![[0.5, 0.6], [0.1, 0.2]],
        };
        for c in [
            windowed,
            RecordConfig {
                every: 3,
                windows: vec![],
            },
        ] {
            let n = 10_000;
            let mut r = Recorder::new(&c, 0.0, 1e-4, n);
            let wanted: Vec<bool> = (0..=n).map(|k| r.wants(k)).collect();
            for k in 0..=n {
                let next = (k..=n).find(|&j| wanted[j as usize]);
                match next {
                    Some(j) => assert_eq!(r.next_wanted(k), j, "from {k}"),
                    None => assert!(r.next_wanted(k) > n, "from {k}"),
                }
            }
        }
    }
}
