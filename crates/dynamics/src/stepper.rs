//! Fixed-step classical Runge–Kutta (order 4) with location of the contact events.
//!
//! The nip force is continuous at touch-down (ElastoGap law) but its derivative jumps, which
//! would cost RK4 its order in every step that contains a lift-off or a touch-down. Such a step
//! is split at the zero of the event function `delta` (found by the Illinois variant of regula
//! falsi on the RK4 map itself), so each part integrates a smooth right-hand side and the event
//! time is known to round-off, not to the step.

/// A system `y' = f(t, y, u(t))` whose explicit time dependence `u(t)` (excitations) is
/// evaluated once per distinct stage time: RK4 needs it at t, t+h/2 and t+h only.
pub trait System<const N: usize> {
    type Input: Copy;
    fn input(&self, t: f64) -> Self::Input;
    fn rhs(&self, t: f64, y: &[f64; N], u: &Self::Input) -> [f64; N];
    /// Event function whose sign changes are located (here: the penetration delta).
    fn event(&self, t: f64, y: &[f64; N], u: &Self::Input) -> f64;
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += a * k[i];
    }
    out
}

/// One classical RK4 step of size `h` from `(t, y)` with the inputs at t, t+h/2, t+h.
#[inline]
pub fn rk4_with<const N: usize, S: System<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    u: [&S::Input; 3],
) -> [f64; N] {
    let k1 = sys.rhs(t, y, u[0]);
    let k2 = sys.rhs(t + 0.5 * h, &axpy(y, 0.5 * h, &k1), u[1]);
    let k3 = sys.rhs(t + 0.5 * h, &axpy(y, 0.5 * h, &k2), u[1]);
    let k4 = sys.rhs(t + h, &axpy(y, h, &k3), u[2]);
    let mut out = *y;
    let h6 = h / 6.0;
    for i in 0..N {
        out[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    out
}

/// One classical RK4 step of size `h` from `(t, y)`.
pub fn rk4<const N: usize, S: System<N>>(sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
    let u = [sys.input(t), sys.input(t + 0.5 * h), sys.input(t + h)];
    rk4_with(sys, t, y, h, [&u[0], &u[1], &u[2]])
}

fn event_after<const N: usize, S: System<N>>(sys: &S, t: f64, y: &[f64; N], theta: f64) -> f64 {
    sys.event(t + theta, &rk4(sys, t, y, theta), &sys.input(t + theta))
}

/// A located sign change of the event function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    pub time: f64,
    /// true: from ≤ 0 to > 0 (touch-down); false: from > 0 to ≤ 0 (lift-off).
    pub rising: bool,
}

/// Step from `(t, y)` to `t_end`, splitting the step at a sign change of the event function.
/// `g0` is the event value at `(t, y)`, `u0` the input at t. Returns the new state, its event
/// value, the input at exactly `t_end` (for the next step) and the crossing, if any.
pub fn step_located<const N: usize, S: System<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    g0: f64,
    u0: &S::Input,
    t_end: f64,
) -> ([f64; N], f64, S::Input, Option<Crossing>) {
    let h = t_end - t;
    let u_half = sys.input(t + 0.5 * h);
    let u1 = sys.input(t_end);
    let y1 = rk4_with(sys, t, y, h, [u0, &u_half, &u1]);
    let g1 = sys.event(t_end, &y1, &u1);
    if (g0 > 0.0) == (g1 > 0.0) {
        return (y1, g1, u1, None);
    }
    // Illinois regula falsi on θ ↦ event(rk4(y, θ)), θ ∈ (0, h).
    let (mut a, mut ga, mut b, mut gb) = (0.0, g0, h, g1);
    let mut side = 0i8;
    for _ in 0..60 {
        let mut theta = (a * gb - b * ga) / (gb - ga);
        if !(theta > a && theta < b) {
            theta = 0.5 * (a + b);
        }
        let g = event_after(sys, t, y, theta);
        if (g > 0.0) == (gb > 0.0) {
            b = theta;
            gb = g;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = theta;
            ga = g;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
        if (b - a) <= 1e-13 * h.max(1e-300) || g == 0.0 {
            break;
        }
    }
    let theta = b; // first point on the far side of the crossing
    let crossing = Crossing {
        time: t + theta,
        rising: g1 > 0.0,
    };
    let yc = rk4(sys, t, y, theta);
    if h - theta <= 1e-15 * h {
        return (yc, g1, u1, Some(crossing));
    }
    let y2 = rk4(sys, t + theta, &yc, h - theta);
    let g2 = sys.event(t_end, &y2, &u1);
    (y2, g2, u1, Some(crossing))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator x'' = −x; event x.
    struct Oscillator;
    impl System<2> for Oscillator {
        type Input = ();
        fn input(&self, _t: f64) {}
        fn rhs(&self, _t: f64, y: &[f64; 2], _u: &()) -> [f64; 2] {
            [y[1], -y[0]]
        }
        fn event(&self, _t: f64, y: &[f64; 2], _u: &()) -> f64 {
            y[0]
        }
    }

    fn integrate(h: f64) -> [f64; 2] {
        let mut y = [1.0, 0.0];
        let n = (1.0 / h).round() as usize;
        for k in 0..n {
            y = rk4(&Oscillator, k as f64 * h, &y, h);
        }
        y
    }

    #[test]
    fn rk4_is_fourth_order() {
        let exact = [1f64.cos(), -1f64.sin()];
        let err = |h: f64| {
            let y = integrate(h);
            ((y[0] - exact[0]).powi(2) + (y[1] - exact[1]).powi(2)).sqrt()
        };
        let order = (err(0.02) / err(0.01)).log2();
        assert!((order - 4.0).abs() < 0.1, "order {order}");
    }

    #[test]
    fn crossing_is_located_to_round_off() {
        // x = cos t crosses zero at π/2.
        let h = 0.01;
        let mut y = [1.0, 0.0];
        let mut g = 1.0;
        let mut t = 0.0;
        let mut found = None;
        while t < 2.0 {
            let (y1, g1, _, c) = step_located(&Oscillator, t, &y, g, &(), t + h);
            if c.is_some() {
                found = c;
            }
            y = y1;
            g = g1;
            t += h;
        }
        let c = found.expect("crossing");
        assert!(!c.rising);
        // RK4 at h = 0.01 tracks cos t to ~1e-10; the crossing inside a step to the same.
        assert!(
            (c.time - core::f64::consts::FRAC_PI_2).abs() < 1e-9,
            "{}",
            c.time
        );
    }
}
