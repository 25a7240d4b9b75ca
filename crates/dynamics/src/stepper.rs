//! Fixed-step classical Runge–Kutta (order 4) with location of the contact events.
//!
//! The nip force is continuous at touch-down (ElastoGap law) but its derivative jumps, which
//! would cost RK4 its order in every step that contains a lift-off or a touch-down. Such a step
//! is split at the zero of the event function `delta` after an RK4 step of θ (from the root of
//! its cubic Hermite interpolant over the step, Newton's steps on the RK4 map itself, the root
//! kept bracketed), so each part integrates a smooth right-hand side and the event time is
//! known to round-off, not to the step.

/// A system `y' = f(t, y, u(t))` whose explicit time dependence `u(t)` (excitations) is
/// evaluated once per distinct stage time: RK4 needs it at t, t+h/2 and t+h only.
pub trait System<const N: usize> {
    type Input: Copy;
    fn input(&self, t: f64) -> Self::Input;
    fn rhs(&self, t: f64, y: &[f64; N], u: &Self::Input) -> [f64; N];
    /// Event function whose sign changes are located (here: the penetration delta).
    fn event(&self, t: f64, y: &[f64; N], u: &Self::Input) -> f64;
    /// The event function's time derivative along the solution (∂g/∂t + ∇g·f), for the
    /// location's first estimate and Newton steps. Default: unknown (NaN), located by regula
    /// falsi alone.
    #[inline]
    fn event_rate(&self, _t: f64, _y: &[f64; N], _u: &Self::Input) -> f64 {
        f64::NAN
    }
    /// The event's change over a step of θ from (t, y, u(t)) to (y_θ = y + dy, u(t + θ)),
    /// from the step's increment `dy` and θ themselves: an event that cancels large terms
    /// (δ = x_w − x_cw + growth, each ~1e-2 m) carries their round-off at y_θ (~1e-18 m, a
    /// staircase in θ that no root finder locates to 1e-13·h), its change only the
    /// increment's. Default: the difference of the values.
    #[inline]
    fn event_change(
        &self,
        (t, y, u0): (f64, &[f64; N], &Self::Input),
        (theta, _dy, y_theta, u): (f64, &[f64; N], &[f64; N], &Self::Input),
    ) -> f64 {
        self.event(t + theta, y_theta, u) - self.event(t, y, u0)
    }
    /// A switch of the right-hand side inside the system (a play closing or opening): a step
    /// in which it changes sign is split there too, not reported. Default: none (> 0).
    #[inline]
    fn switch(&self, _t: f64, _y: &[f64; N], _u: &Self::Input) -> f64 {
        1.0
    }
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += a * k[i];
    }
    out
}

/// y + dy.
#[inline]
fn plus<const N: usize>(y: &[f64; N], dy: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += dy[i];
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
    plus(y, &rk4_increment(sys, t, y, &k1, h, [u[1], u[2]]))
}

/// The increment h/6·(k1 + 2·k2 + 2·k3 + k4) of an RK4 step given its first stage `k1` =
/// f(t, y, u(t)) (the same for every step from (t, y): the location's trial steps share it)
/// and the inputs at t+h/2 and t+h.
#[inline]
fn rk4_increment<const N: usize, S: System<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
    u: [&S::Input; 2],
) -> [f64; N] {
    let k2 = sys.rhs(t + 0.5 * h, &axpy(y, 0.5 * h, k1), u[0]);
    let k3 = sys.rhs(t + 0.5 * h, &axpy(y, 0.5 * h, &k2), u[0]);
    let k4 = sys.rhs(t + h, &axpy(y, h, &k3), u[1]);
    let h6 = h / 6.0;
    let mut dy = [0.0; N];
    for i in 0..N {
        dy[i] = h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    dy
}

/// One classical RK4 step of size `h` from `(t, y)`.
pub fn rk4<const N: usize, S: System<N>>(sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
    let u = [sys.input(t), sys.input(t + 0.5 * h), sys.input(t + h)];
    rk4_with(sys, t, y, h, [&u[0], &u[1], &u[2]])
}

fn switch_after<const N: usize, S: System<N>>(sys: &S, t: f64, y: &[f64; N], theta: f64) -> f64 {
    sys.switch(t + theta, &rk4(sys, t, y, theta), &sys.input(t + theta))
}

/// A located passage of the event function through its level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Crossing {
    pub time: f64,
    /// true: from ≤ level to > level (touch-down); false: from > level to ≤ level (lift-off).
    pub rising: bool,
}

/// Most crossings located in one step; past them the rest of the step is taken whole.
pub const MAX_CROSSINGS: usize = 4;

/// The passages of the event function through `level` located in one step, in time order:
/// a buffer the caller keeps (no allocation or zeroing per step).
#[derive(Clone, Copy, Debug, Default)]
pub struct Crossings {
    pub level: f64,
    list: [Crossing; MAX_CROSSINGS],
    len: usize,
}

impl Crossings {
    /// An empty buffer for passages through `level`.
    pub fn through(level: f64) -> Self {
        Crossings {
            level,
            ..Crossings::default()
        }
    }

    fn push(&mut self, c: Crossing) {
        self.list[self.len] = c;
        self.len += 1;
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn iter(&self) -> impl Iterator<Item = Crossing> + '_ {
        self.list[..self.len].iter().copied()
    }
}

/// One trial step of the location: the function's value after it, its rate (NaN: unknown),
/// and what the caller keeps of the trial taken last on the far side.
struct Trial<P> {
    value: f64,
    rate: f64,
    kept: P,
}

/// The zero of θ ↦ value(θ) − level in (0, h) (value: after an RK4 step of θ), from `g0` at
/// 0 and `g1` at h on opposite sides of `level`: the root stays bracketed, and the first θ
/// found on the far side once the bracket is 1e-13·h wide is returned, with its value and
/// kept trial (None: the far end h itself).
///
/// With rates, Newton's steps from `guess` (each aimed a quarter of the tolerance past its
/// estimate, so that a converged estimate lands across the root and closes the bracket);
/// where they stop halving (the event's round-off band, where value(θ) is a staircase of
/// ulps) bisection. Without rates the Illinois variant of regula falsi.
fn locate<P>(
    trial: impl Fn(f64) -> Trial<P>,
    (g0, g1): (f64, f64),
    h: f64,
    level: f64,
    guess: f64,
) -> (f64, f64, Option<P>) {
    let tol = 1e-13 * h.max(1e-300);
    let (mut a, mut ga, mut b, mut gb) = (0.0, g0 - level, h, g1 - level);
    let (mut g_b, mut kept) = (g1, None);
    let mut side = 0i8;
    // reach: NaN while Newton's steps halve; then how far the next probe goes across.
    let (mut next, mut last_step, mut reach) = (guess, f64::INFINITY, f64::NAN);
    for _ in 0..60 {
        let mut theta = next;
        if !(theta > a && theta < b) {
            theta = if reach >= 0.0 {
                0.5 * (a + b)
            } else {
                (a * gb - b * ga) / (gb - ga)
            };
            if !(theta > a && theta < b) {
                theta = 0.5 * (a + b);
            }
        }
        let found = trial(theta);
        let g = found.value - level;
        if (g > 0.0) == (gb > 0.0) {
            b = theta;
            gb = g;
            g_b = found.value;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
            kept = Some(found.kept);
        } else {
            a = theta;
            ga = g;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
        if (b - a) <= tol || g == 0.0 {
            break;
        }
        let step = -g / found.rate;
        next = f64::NAN;
        if reach.is_nan() && step.is_finite() {
            if step.abs() < 0.5 * last_step {
                next = theta + step + (0.25 * tol).copysign(step);
                last_step = step.abs();
            } else {
                reach = 2.0 * step.abs() + tol;
            }
        }
        if reach >= 0.0 {
            // Stalled in the round-off band: probe across it from θ (4× further each time it
            // stays on θ's side), then bisect the bracket.
            let other = if theta == a { b } else { a };
            if (other - theta).abs() > 2.0 * reach {
                next = theta + reach.copysign(other - theta);
                reach *= 4.0;
            }
        }
    }
    (b, g_b, kept)
}

/// The first estimate of a crossing in (0, h): the root of the cubic Hermite interpolant of
/// the event through `f0`, `d0` (value less the level, rate) at 0 and `f1`, `d1` at h, `f0`
/// and `f1` on opposite sides of 0 (Newton on the cubic, bisection-guarded); NaN without
/// rates. Its error is the interpolation's, O(h⁴) in the event's fourth derivative.
fn hermite_root(f0: f64, d0: f64, f1: f64, d1: f64, h: f64) -> f64 {
    if !(d0.is_finite() && d1.is_finite()) {
        return f64::NAN;
    }
    // p(s) = f0·(2s³ − 3s² + 1) + m0·(s³ − 2s² + s) + f1·(3s² − 2s³) + m1·(s³ − s²), s = θ/h.
    let (m0, m1) = (h * d0, h * d1);
    let (c2, c3) = (3.0 * (f1 - f0) - 2.0 * m0 - m1, 2.0 * (f0 - f1) + m0 + m1);
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut s = f0 / (f0 - f1);
    for _ in 0..12 {
        let p = ((c3 * s + c2) * s + m0) * s + f0;
        let dp = (3.0 * c3 * s + 2.0 * c2) * s + m0;
        if (p > 0.0) == (f0 > 0.0) {
            lo = s;
        } else {
            hi = s;
        }
        let newton = s - p / dp;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - s).abs() <= 1e-12 {
            return next * h;
        }
        s = next;
    }
    s * h
}

/// The RK4 substeps of one controller sample, `(t, t_end)` each: `n` steps of `h` from
/// `t_start`, the last ending on `t_next` itself (no round-off gap at the sample instant).
pub fn substep_spans(
    t_start: f64,
    t_next: f64,
    h: f64,
    n: usize,
) -> impl Iterator<Item = (f64, f64)> {
    (0..n).map(move |s| {
        let t_end = if s + 1 == n {
            t_next
        } else {
            t_start + (s + 1) as f64 * h
        };
        (t_start + s as f64 * h, t_end)
    })
}

/// Step from `(t, y)` to `t_end`, splitting the step where the event function passes through
/// `crossings.level` (the sides are `> level` and `≤ level`). `g0` is the event value at `(t, y)`, `u0`
/// the input at t. After a located crossing the rest of the step is stepped and checked
/// again, so a touch-down after a lift-off in the same step is located too (up to
/// `MAX_CROSSINGS`; an even number of passages inside one RK4 step between located points
/// is not seen). Returns the new state, its event value and the input at exactly `t_end`
/// (for the next step); the crossings are written to `crossings`.
#[inline]
pub fn step_located<const N: usize, S: System<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    g0: f64,
    u0: &S::Input,
    t_end: f64,
    crossings: &mut Crossings,
) -> ([f64; N], f64, S::Input) {
    crossings.len = 0;
    let level = crossings.level;
    let h = t_end - t;
    let u_half = sys.input(t + 0.5 * h);
    let u1 = sys.input(t_end);
    let y1 = rk4_with(sys, t, y, h, [u0, &u_half, &u1]);
    let g1 = sys.event(t_end, &y1, &u1);
    if (g0 > level) == (g1 > level) {
        let s0 = sys.switch(t, y, u0);
        let s1 = sys.switch(t_end, &y1, &u1);
        if (s0 > 0.0) == (s1 > 0.0) {
            return (y1, g1, u1);
        }
        let (y, g) = split_at_switches(sys, (t, *y, s0), (t_end, s1, &u1), crossings);
        return (y, g, u1);
    }
    let (y, g) = split_at_crossings(sys, (t, *y, g0, *u0), (t_end, y1, g1, &u1), crossings);
    (y, g, u1)
}

/// The rest of `step_located` when the whole step kept the event's side but the switch
/// changed sign: locate the switch, step to it, and step the rest with the events located,
/// checking the switch again (up to `MAX_CROSSINGS` switches; a rest with an event located
/// is taken as it is).
#[cold]
fn split_at_switches<const N: usize, S: System<N>>(
    sys: &S,
    (mut t, mut y, mut s0): (f64, [f64; N], f64),
    (t_end, mut s1, u1): (f64, f64, &S::Input),
    crossings: &mut Crossings,
) -> ([f64; N], f64) {
    for _ in 0..MAX_CROSSINGS {
        let h = t_end - t;
        let switch = |th| Trial {
            value: switch_after(sys, t, &y, th),
            rate: f64::NAN,
            kept: (),
        };
        let (theta, s_theta, _) = locate(switch, (s0, s1), h, 0.0, f64::NAN);
        y = rk4(sys, t, &y, theta);
        t += theta;
        let u = sys.input(t);
        let g = sys.event(t, &y, &u);
        if h - theta <= 1e-15 * h {
            return (y, g);
        }
        let rest = t_end - t;
        let u_half = sys.input(t + 0.5 * rest);
        let y1 = rk4_with(sys, t, &y, rest, [&u, &u_half, u1]);
        let g1 = sys.event(t_end, &y1, u1);
        let level = crossings.level;
        if (g > level) != (g1 > level) {
            return split_at_crossings(sys, (t, y, g, u), (t_end, y1, g1, u1), crossings);
        }
        s0 = s_theta;
        s1 = sys.switch(t_end, &y1, u1);
        if (s0 > 0.0) == (s1 > 0.0) {
            return (y1, g1);
        }
    }
    // More switches than located: the rest of the step whole.
    let rest = t_end - t;
    let y1 = rk4(sys, t, &y, rest);
    let g1 = sys.event(t_end, &y1, u1);
    (y1, g1)
}

/// The rest of `step_located` once the whole step has changed sides: locate, step to the
/// crossing, and step the rest from there, checking it again. `u0` is the input at t, `y1`
/// the state after the whole step. The trial steps share their first stage and the inputs
/// at their ends; the state after the crossing is the one of the trial that located it.
#[cold]
fn split_at_crossings<const N: usize, S: System<N>>(
    sys: &S,
    (mut t, mut y, mut g0, mut u0): (f64, [f64; N], f64, S::Input),
    (t_end, mut y1, mut g1, u1): (f64, [f64; N], f64, &S::Input),
    crossings: &mut Crossings,
) -> ([f64; N], f64) {
    let level = crossings.level;
    let mut d0 = sys.event_rate(t, &y, &u0);
    loop {
        let h = t_end - t;
        let d1 = sys.event_rate(t_end, &y1, u1);
        let guess = hermite_root(g0 - level, d0, g1 - level, d1, h);
        let k1 = sys.rhs(t, &y, &u0);
        // The event after a trial step: g0 and its change over it (free of y's round-off).
        let trial = |theta: f64| {
            let (t_theta, u_half) = (t + theta, sys.input(t + 0.5 * theta));
            let u = sys.input(t_theta);
            let dy = rk4_increment(sys, t, &y, &k1, theta, [&u_half, &u]);
            let y_theta = plus(&y, &dy);
            let change = sys.event_change((t, &y, &u0), (theta, &dy, &y_theta, &u));
            let rate = sys.event_rate(t_theta, &y_theta, &u);
            Trial {
                value: g0 + change,
                rate,
                kept: (y_theta, u, rate),
            }
        };
        let (theta, g_theta, kept) = locate(trial, (g0, g1), h, level, guess);
        crossings.push(Crossing {
            time: t + theta,
            rising: g1 > level,
        });
        // None: the far side only at h, the whole step.
        let Some((y_theta, u_theta, d_theta)) = kept else {
            return (y1, g1);
        };
        if h - theta <= 1e-15 * h {
            return (y_theta, g1);
        }
        // The rest of the step, from the far side of the crossing.
        (t, y, g0, u0, d0) = (t + theta, y_theta, g_theta, u_theta, d_theta);
        let rest = t_end - t;
        let u_half = sys.input(t + 0.5 * rest);
        y1 = rk4_with(sys, t, &y, rest, [&u0, &u_half, u1]);
        g1 = sys.event(t_end, &y1, u1);
        if (g0 > level) == (g1 > level) || crossings.len() == MAX_CROSSINGS {
            return (y1, g1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mass meeting a wall spring k for x < 0 (a play's flank), free for x ≥ 0; the switch
    /// is x when `located`, none otherwise; no event.
    struct Wall {
        k: f64,
        located: bool,
    }
    impl System<2> for Wall {
        type Input = ();
        fn input(&self, _t: f64) {}
        fn rhs(&self, _t: f64, y: &[f64; 2], _u: &()) -> [f64; 2] {
            [y[1], if y[0] < 0.0 { -self.k * y[0] } else { 0.0 }]
        }
        fn event(&self, _t: f64, _y: &[f64; 2], _u: &()) -> f64 {
            1.0
        }
        fn switch(&self, _t: f64, y: &[f64; 2], _u: &()) -> f64 {
            if self.located {
                y[0]
            } else {
                1.0
            }
        }
    }

    /// |x(4) − exact| from x = 1 moving at −1 into the wall (k = 4), steps of 0.03.
    fn wall_error(located: bool) -> f64 {
        let sys = Wall { k: 4.0, located };
        let mut crossings = Crossings::through(0.0);
        let (h, end): (f64, f64) = (0.03, 4.0);
        let (mut t, mut y): (f64, [f64; 2]) = (0.0, [1.0, -1.0]);
        while t < end - 1e-12 {
            let t1 = (t + h).min(end);
            let (y1, _, _) = step_located(&sys, t, &y, 1.0, &(), t1, &mut crossings);
            assert!(crossings.is_empty());
            (t, y) = (t1, y1);
        }
        // In contact from t = 1 for half a period π/ω, out again at speed 1.
        let exit = 1.0 + core::f64::consts::PI / 2.0;
        (y[0] - (end - exit)).abs()
    }

    #[test]
    fn a_switch_of_the_right_hand_side_splits_the_step_and_restores_the_accuracy() {
        let (located, whole) = (wall_error(true), wall_error(false));
        assert!(located < 1e-6, "located switch: error {located}");
        // Measured: 1.9e-7 against 1.9e-5 (the kink costs RK4 its order in the unsplit step).
        assert!(located < 0.05 * whole, "{located} vs {whole} unsplit");
    }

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
            let mut c = Crossings::through(0.0);
            let (y1, g1, _) = step_located(&Oscillator, t, &y, g, &(), t + h, &mut c);
            if let Some(c) = c.iter().next() {
                found = Some(c);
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

    /// A ball moving down onto a floor that pushes it back: x' = v; v' = A below the floor or
    /// on the way up (x ≤ 0 or v > 0), 0 on the way down above it. Event x. The right-hand
    /// side jumps at the first passage only; the way back is one smooth parabola.
    struct Floor;
    const FLOOR_PUSH: f64 = 2.5;
    impl System<2> for Floor {
        type Input = ();
        fn input(&self, _t: f64) {}
        fn rhs(&self, _t: f64, y: &[f64; 2], _u: &()) -> [f64; 2] {
            let pushed = y[0] <= 0.0 || y[1] > 0.0;
            [y[1], if pushed { FLOOR_PUSH } else { 0.0 }]
        }
        fn event(&self, _t: f64, y: &[f64; 2], _u: &()) -> f64 {
            y[0]
        }
    }

    #[test]
    fn a_touch_down_after_a_lift_off_in_the_same_step_is_located() {
        // From x = 0.01 at speed −1: through the floor at t = 0.01, back through it
        // 2·1/A = 0.8 s later (t = 0.81), x = −0.99 + A·0.99²/2 = 0.2351 at t = 1. One RK4
        // step over [0, 1] ends below the floor (x0 − 1 + A/3 = −0.157): the lift-off is
        // located; the rest of the step ends above it, so the touch-down inside must be too.
        // (The last stage of the part up to the lift-off sees the push: v there is off by
        // A·θ/6, which moves the touch-down by 0.006 s; a real nip force has no jump.)
        let mut crossings = Crossings::through(0.0);
        let (y, g, _) = step_located(&Floor, 0.0, &[0.01, -1.0], 0.01, &(), 1.0, &mut crossings);
        let found: Vec<Crossing> = crossings.iter().collect();
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(
            !found[0].rising && (found[0].time - 0.01).abs() < 1e-12,
            "{found:?}"
        );
        assert!(
            found[1].rising && (found[1].time - 0.81).abs() < 0.01,
            "{found:?}"
        );
        let exact = -0.99 + 0.5 * FLOOR_PUSH * 0.99 * 0.99;
        assert!(g > 0.0 && (y[0] - exact).abs() < 0.01, "{y:?}");
    }

    /// A mass at `offset` + x moving at constant acceleration (x'' = DROP_PULL, which RK4
    /// steps exactly); event y[0] − offset: the position relative to a level as far from 0 as
    /// the contact roll's (~1e-2 m, whose ulp 1.7e-18 m rounds every value at y). With
    /// `increments` the event's change over a step comes from the increment (as the plant's
    /// penetration does); the rhs evaluations are counted.
    struct Drop {
        offset: f64,
        increments: bool,
        rhs_calls: core::cell::Cell<usize>,
    }
    const DROP_PULL: f64 = -0.2;
    impl Drop {
        fn new(increments: bool) -> Self {
            Drop {
                offset: 0.0131,
                increments,
                rhs_calls: core::cell::Cell::new(0),
            }
        }
        /// From 1 nm above the level at −64 µm/s (the rate of a slow lift-off): one step of
        /// the winder's substep, the crossing near its middle. The located crossing, the exact
        /// one (the root of g0 + v0·t + A·t²/2 from the stored g0) and h.
        fn located(&self) -> (Crossing, f64, f64) {
            let h = 3.125e-5;
            let y = [self.offset + 1e-9, -6.4e-5];
            let g0 = self.event(0.0, &y, &());
            let mut crossings = Crossings::through(0.0);
            step_located(self, 0.0, &y, g0, &(), h, &mut crossings);
            assert_eq!(crossings.len(), 1);
            let (v0, a) = (y[1], DROP_PULL);
            let exact = (-v0 - (v0 * v0 - 2.0 * a * g0).sqrt()) / a;
            let crossing = crossings.iter().next().unwrap();
            (crossing, exact, h)
        }
    }
    impl System<2> for Drop {
        type Input = ();
        fn input(&self, _t: f64) {}
        fn rhs(&self, _t: f64, y: &[f64; 2], _u: &()) -> [f64; 2] {
            self.rhs_calls.set(self.rhs_calls.get() + 1);
            [y[1], DROP_PULL]
        }
        fn event(&self, _t: f64, y: &[f64; 2], _u: &()) -> f64 {
            y[0] - self.offset
        }
        fn event_rate(&self, _t: f64, y: &[f64; 2], _u: &()) -> f64 {
            y[1]
        }
        fn event_change(
            &self,
            from: (f64, &[f64; 2], &()),
            to: (f64, &[f64; 2], &[f64; 2], &()),
        ) -> f64 {
            if self.increments {
                to.1[0]
            } else {
                self.event(from.0 + to.0, to.2, &()) - self.event(from.0, from.1, &())
            }
        }
    }

    #[test]
    fn a_crossing_is_located_to_a_tenth_of_a_picosecond_of_the_step_beside_large_positions() {
        // The values at y are a staircase of 1.7e-18 m, 2.7e-14 s at this rate: located on
        // them, the crossing lands anywhere in that band (regula falsi on them: 3.5e-15 s off); on the
        // increments, to the tolerance 1e-13·h = 3.1e-18 s.
        let (crossing, exact, h) = Drop::new(true).located();
        assert!(!crossing.rising);
        assert!(
            (crossing.time - exact).abs() <= 1e-13 * h,
            "{} vs {exact}: {:e}",
            crossing.time,
            crossing.time - exact
        );
    }

    #[test]
    fn a_crossing_in_the_round_off_band_of_the_event_is_still_bracketed_to_that_band() {
        // Without the change from the increments: Newton stalls on the staircase, the probe
        // across it and bisection still end on a sign change of the values, inside the band
        // (2.7e-14 s; measured 6.4e-16 s off).
        let (crossing, exact, _) = Drop::new(false).located();
        assert!(
            (crossing.time - exact).abs() < 3e-14,
            "{:e}",
            crossing.time - exact
        );
    }

    #[test]
    fn a_smooth_crossing_is_located_in_at_most_four_trial_steps() {
        // The step (4 rhs), the shared first stage (1), 3 per trial step, the rest (4):
        // measured 3 trials (18). Regula falsi on whole RK4 steps took 32 here (4 per trial,
        // and the step to the crossing again).
        let drop = Drop::new(true);
        drop.located();
        let calls = drop.rhs_calls.get();
        assert!(calls <= 4 + 1 + 3 * 4 + 4, "{calls} rhs evaluations");
    }
}
