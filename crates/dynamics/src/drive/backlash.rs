//! A play (backlash) between two bodies: a dead zone of width `play` with a contact stiffness
//! and damping on each flank (DESIGN.md §2; the paper names the play of the feeding drive the
//! most important factor of the winding result).
//!
//! `q` is the compression of the link (front minus back displacement, > 0 pressing). The
//! pressing flank is in contact for q > 0, the pulling flank for q < −play, nothing passes in
//! between. On a flank the force is the contact's ElastoGap law (Modelica): `k·s +
//! clamp(b·s', −k·s, k·s)` with s the flank's penetration, so it is continuous at impact and
//! never pulls. Without play (play = 0) the link is the linear spring-damper `k·q + b·q'`
//! exactly (the backlash-free drive, bit for bit).

/// Force (N) through the link at compression `q` (m) and its rate (m/s); > 0 pushes the front
/// body forward.
#[inline]
pub fn force(q: f64, rate: f64, play: f64, stiffness: f64, damping: f64) -> f64 {
    if play == 0.0 {
        return stiffness * q + damping * rate;
    }
    if q > 0.0 {
        let spring = stiffness * q;
        spring + (damping * rate).clamp(-spring, spring)
    } else if q < -play {
        let spring = stiffness * (q + play);
        spring + (damping * rate).clamp(spring, -spring)
    } else {
        0.0
    }
}

/// Whether the play is open (neither flank in contact) at compression `q`.
#[inline]
pub fn is_open(q: f64, play: f64) -> bool {
    play > 0.0 && q <= 0.0 && q >= -play
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_the_dead_zone_no_force_passes() {
        for q in [0.0, -1e-5, -2e-4, -5e-4] {
            assert_eq!(force(q, 0.3, 5e-4, 1e8, 1e3), 0.0, "q = {q}");
            assert!(is_open(q, 5e-4));
        }
    }

    #[test]
    fn closed_it_transmits_on_either_flank() {
        let (k, b, play) = (1e8, 1e3, 5e-4);
        assert!((force(1e-5, 0.0, play, k, b) - 1e3).abs() < 1e-9);
        assert!((force(-play - 1e-5, 0.0, play, k, b) + 1e3).abs() < 1e-6);
        // Damping adds while closing, and the flank never pulls while separating.
        assert!(force(1e-5, 0.5, play, k, b) > 1e3);
        assert_eq!(force(1e-5, -1e3, play, k, b), 0.0);
        assert!(!is_open(1e-5, play) && !is_open(-play - 1e-5, play));
    }

    #[test]
    fn zero_play_is_the_linear_link_bit_for_bit() {
        for (q, r) in [(1e-5, 0.1), (-3e-6, -0.2), (0.0, 0.4)] {
            assert_eq!(force(q, r, 0.0, 2e8, 3e3), 2e8 * q + 3e3 * r);
            assert!(!is_open(q, 0.0));
        }
    }

    /// One mass m between two walls (a link of play `play` to ground), no other force.
    struct OneMass {
        m: f64,
        play: f64,
        k: f64,
        b: f64,
    }

    impl crate::stepper::System<2> for OneMass {
        type Input = ();
        fn input(&self, _t: f64) {}
        fn rhs(&self, _t: f64, y: &[f64; 2], _u: &()) -> [f64; 2] {
            // q = −x: the mass moving toward −z presses the flank at x < 0.
            [
                y[1],
                force(-y[0], -y[1], self.play, self.k, self.b) / self.m,
            ]
        }
        fn event(&self, _t: f64, y: &[f64; 2], _u: &()) -> f64 {
            y[0]
        }
    }

    /// Rebound speed, time of the first impact and the largest flank penetration of a mass
    /// starting in the middle of the play toward a flank at `v0`.
    fn impact(b: f64) -> (f64, f64, f64) {
        let sys = OneMass {
            m: 10.0,
            play: 1e-3,
            k: 1e8,
            b,
        };
        let (h, v0) = (1e-6, -0.1);
        let mut y = [0.5 * sys.play, v0];
        let (mut t, mut first_contact, mut deepest) = (0.0, f64::NAN, 0.0f64);
        while t < 0.012 {
            y = crate::stepper::rk4(&sys, t, &y, h);
            t += h;
            if y[0] < 0.0 && first_contact.is_nan() {
                first_contact = t;
            }
            deepest = deepest.max(-y[0]);
            if y[1] > 0.0 && y[0] > 0.0 {
                break;
            }
        }
        (y[1], first_contact, deepest)
    }

    #[test]
    fn a_mass_crosses_the_play_freely_and_rebounds_from_the_flank() {
        let (v0, k, m): (f64, f64, f64) = (0.1, 1e8, 10.0);
        // Undamped: the flank is a spring, elastic impact, the speed returns.
        let (v_back, t_contact, deepest) = impact(0.0);
        assert!((v_back - v0).abs() < 1e-6 * v0, "rebound {v_back}");
        // Half the play crossed at constant speed: no force inside the dead zone.
        assert!((t_contact - 0.5e-3 / v0).abs() < 2e-6, "{t_contact}");
        // Closed, it transmits: the penetration of a spring impact, v0·sqrt(m/k).
        assert!((deepest - v0 * (m / k).sqrt()).abs() < 1e-3 * deepest);
        // Damped: the rebound is slower (energy lost in the contact), never faster.
        let (v_damped, _, _) = impact(1e4);
        assert!(v_damped > 0.0 && v_damped < 0.9 * v0, "{v_damped}");
    }
}
