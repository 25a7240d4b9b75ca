//! Look-up table with linear interpolation, clamped at the ends (film stiffness over radius).

#[derive(Clone, Debug)]
pub struct Table {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Table {
    /// `x` strictly increasing, same length as `y` (checked by the config).
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        Table { x, y }
    }

    /// `eval` starting the search at the segment `hint` (updated): O(1) for a slowly moving
    /// argument such as the wound-roll radius.
    pub fn eval_from(&self, x: f64, hint: &mut usize) -> f64 {
        let (xs, ys) = (&self.x, &self.y);
        let n = xs.len();
        if n == 1 || x <= xs[0] || x >= xs[n - 1] {
            return self.eval(x);
        }
        let mut i = (*hint).clamp(1, n - 1);
        while i > 1 && x < xs[i - 1] {
            i -= 1;
        }
        while i < n - 1 && x >= xs[i] {
            i += 1;
        }
        *hint = i;
        let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// The segment (x0, x1, y0, y1) that `eval_from` interpolates on for `x` strictly inside
    /// the table, or None at or beyond its ends (clamped there). For a caller that keeps the
    /// segment while x stays in it: `y0 + (y1 − y0)·(x − x0)/(x1 − x0)` is `eval_from`'s value
    /// bit for bit.
    pub fn segment(&self, x: f64, hint: &mut usize) -> Option<[f64; 4]> {
        let (xs, ys) = (&self.x, &self.y);
        let n = xs.len();
        if n == 1 || x <= xs[0] || x >= xs[n - 1] {
            return None;
        }
        self.eval_from(x, hint);
        let i = *hint;
        Some([xs[i - 1], xs[i], ys[i - 1], ys[i]])
    }

    pub fn eval(&self, x: f64) -> f64 {
        let (xs, ys) = (&self.x, &self.y);
        let n = xs.len();
        if n == 1 || x <= xs[0] {
            return ys[0];
        }
        if x >= xs[n - 1] {
            return ys[n - 1];
        }
        // First index with xs[i] > x; x lies in [xs[i-1], xs[i]).
        let i = xs.partition_point(|&v| v <= x);
        let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_linearly_and_clamps() {
        let t = Table::new(vec![0.1, 0.2, 0.4], vec![1.0, 3.0, 4.0]);
        assert_eq!(t.eval(0.0), 1.0);
        assert_eq!(t.eval(0.1), 1.0);
        assert!((t.eval(0.15) - 2.0).abs() < 1e-12);
        assert!((t.eval(0.3) - 3.5).abs() < 1e-12);
        assert_eq!(t.eval(0.4), 4.0);
        assert_eq!(t.eval(9.0), 4.0);
    }

    #[test]
    fn hinted_search_agrees_with_bisection_moving_both_ways() {
        let t = Table::new(vec![0.1, 0.2, 0.4, 0.5], vec![1.0, 3.0, 4.0, 0.0]);
        let mut hint = 0;
        for k in (0..=700).chain((0..=700).rev()) {
            let x = k as f64 * 0.001;
            assert_eq!(t.eval_from(x, &mut hint), t.eval(x), "x = {x}");
        }
    }
}
