//! Friction of a drive's moving mass against the frame (seals, guides, nut): Coulomb +
//! viscous with a Stribeck region, `F = sign(w)·(F_C + (F_S − F_C)·exp(−(w/v_S)²)) + b_v·w`
//! while sliding, and Karnopp's stick band: below `STICK_VELOCITY` of relative speed the mass
//! sticks (friction takes whatever the other forces are, up to the breakaway force F_S) and
//! breaks away beyond it. Stick is held by an added pull of the relative speed to zero with the
//! time constant `STICK_TIME`, so the band is not left by drift.

/// Relative speed (m/s) below which the mass may stick.
pub const STICK_VELOCITY: f64 = 1e-4;
/// Time constant (s) of the pull of the relative speed to zero while stuck, and its inverse.
pub const STICK_TIME: f64 = 2e-3;
const STICK_RATE: f64 = 1.0 / STICK_TIME;

#[derive(Clone, Copy, Debug, Default)]
pub struct Friction {
    pub coulomb: f64,
    pub breakaway: f64,
    pub stribeck_velocity: f64,
    pub viscous: f64,
    /// 1/stribeck_velocity (s/m).
    pub inverse_stribeck_velocity: f64,
}

impl Friction {
    pub fn is_none(&self) -> bool {
        self.coulomb == 0.0 && self.breakaway == 0.0 && self.viscous == 0.0
    }

    /// Sliding friction (N) at relative speed `w` (m/s), opposing it.
    #[inline]
    pub fn sliding(&self, w: f64) -> f64 {
        let x = w * self.inverse_stribeck_velocity;
        let level = self.coulomb + (self.breakaway - self.coulomb) * (-x * x).exp();
        -(w.signum() * level + self.viscous * w)
    }

    /// Friction force (N) on a mass `mass` (kg) moving at `w` (m/s) relative to the frame,
    /// `f_other` (N) the other forces on it less what it needs to follow the frame's
    /// acceleration (the force that would make it slide relative to the frame).
    #[inline]
    pub fn force(&self, w: f64, f_other: f64, mass: f64) -> f64 {
        if self.is_none() {
            return 0.0;
        }
        if w.abs() < STICK_VELOCITY && f_other.abs() <= self.breakaway {
            -f_other - mass * w * STICK_RATE
        } else if w.abs() < STICK_VELOCITY {
            // Breaking away: the friction drops from the breakaway level.
            -f_other.signum() * self.breakaway
        } else {
            self.sliding(w)
        }
    }

    /// Whether the mass sticks at speed `w` under `f_other` (stick–slip statistics).
    pub fn sticks(&self, w: f64, f_other: f64) -> bool {
        !self.is_none() && w.abs() < STICK_VELOCITY && f_other.abs() <= self.breakaway
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRICTION: Friction = Friction {
        coulomb: 100.0,
        breakaway: 150.0,
        stribeck_velocity: 5e-3,
        viscous: 200.0,
        inverse_stribeck_velocity: 200.0,
    };

    /// A mass of 10 kg on the frame, pulled by a spring of `stiffness` (N/m) whose end moves
    /// at `pull_speed` from `pull_start` (the force it has at t = 0) — state [x, v], time t.
    /// Stiffness 0: a constant force `pull_start`.
    struct Pulled {
        stiffness: f64,
        pull_speed: f64,
        pull_start: f64,
    }

    impl crate::stepper::System<2> for Pulled {
        type Input = ();
        fn input(&self, _t: f64) {}
        fn rhs(&self, t: f64, y: &[f64; 2], _u: &()) -> [f64; 2] {
            let spring = self.pull_start + self.stiffness * (self.pull_speed * t - y[0]);
            let f = FRICTION.force(y[1], spring, 10.0);
            [y[1], (spring + f) / 10.0]
        }
        fn event(&self, _t: f64, _y: &[f64; 2], _u: &()) -> f64 {
            1.0
        }
    }

    /// Stick phases entered after the first breakaway, and the final speed (m/s).
    fn run(sys: &Pulled, end: f64) -> (usize, f64) {
        let h = 2e-5;
        let (mut y, mut t) = ([0.0, 0.0], 0.0);
        let (mut stuck, mut slipped, mut sticks) = (true, false, 0);
        while t < end {
            y = crate::stepper::rk4(sys, t, &y, h);
            t += h;
            let now = y[1].abs() < STICK_VELOCITY;
            if stuck && !now {
                slipped = true;
            }
            if slipped && now && !stuck {
                sticks += 1;
            }
            stuck = now;
        }
        (sticks, y[1])
    }

    #[test]
    fn a_force_below_breakaway_sticks_and_above_it_slides() {
        let below = Pulled {
            stiffness: 0.0,
            pull_speed: 0.0,
            pull_start: 0.9 * FRICTION.breakaway,
        };
        let (_, v) = run(&below, 0.5);
        assert!(v.abs() < STICK_VELOCITY, "stuck below breakaway: {v}");
        let above = Pulled {
            stiffness: 0.0,
            pull_speed: 0.0,
            pull_start: 1.1 * FRICTION.breakaway,
        };
        let (_, v) = run(&above, 0.05);
        assert!(v > STICK_VELOCITY, "sliding above breakaway: {v}");
    }

    #[test]
    fn stick_slip_appears_when_the_pull_stays_below_breakaway_between_slips_and_not_above() {
        // Pulled slowly, the spring force falls below the breakaway force after each slip
        // (friction drops to Coulomb, the mass overshoots): it sticks again, stick-slip.
        let slow = Pulled {
            stiffness: 1e5,
            pull_speed: 1e-3,
            pull_start: 0.0,
        };
        // First breakaway after 1.5 s, then a stick–slip cycle of about 1 s.
        let (sticks, _) = run(&slow, 6.0);
        assert!(sticks >= 2, "stick–slip at 1 mm/s: {sticks} sticks");
        // Pulled fast, far above the Stribeck speed, the mass slides steadily after breaking
        // away: where friction no longer falls with speed, the viscous part damps the
        // oscillation and the speed never returns to zero.
        let fast = Pulled {
            stiffness: 1e5,
            pull_speed: 0.1,
            pull_start: 0.0,
        };
        let (sticks, v) = run(&fast, 2.0);
        assert_eq!(sticks, 0, "steady sliding at 0.1 m/s");
        assert!((v - 0.1).abs() < 0.01, "{v}");
    }
}
