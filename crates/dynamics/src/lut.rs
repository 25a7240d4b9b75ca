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
}
