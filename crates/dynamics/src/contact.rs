//! The unilateral nip between wound roll and contact roll (DESIGN.md §2, Modelica ElastoGap):
//! while `delta > 0`, `F = C·delta + clamp(b·ddelta/dt, −C·delta, +C·delta)`, else 0.
//! The damping part is bounded by the spring part, so the nip never pulls and the force is
//! continuous at first contact.

/// Nip force (N, ≥ 0) from penetration `delta` (m), its rate (m/s), stiffness (N/m) and
/// damping (N·s/m).
#[inline]
pub fn nip_force(delta: f64, delta_rate: f64, stiffness: f64, damping: f64) -> f64 {
    if delta > 0.0 {
        let spring = stiffness * delta;
        spring + (damping * delta_rate).clamp(-spring, spring)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_force_when_bouncing_or_touching() {
        assert_eq!(nip_force(-1e-6, -1.0, 1e7, 1e4), 0.0);
        assert_eq!(nip_force(0.0, 1.0, 1e7, 1e4), 0.0);
    }

    #[test]
    fn spring_and_damper_while_pressing() {
        let f = nip_force(1e-4, 0.01, 1e7, 1e4);
        assert!((f - (1e3 + 1e2)).abs() < 1e-9);
    }

    #[test]
    fn never_pulls_and_damping_bounded_by_spring() {
        // Separating fast: damping part would pull; it is clamped to −C·delta, total 0.
        assert_eq!(nip_force(1e-6, -10.0, 1e7, 1e4), 0.0);
        // Closing fast: at most twice the spring force.
        assert!((nip_force(1e-6, 10.0, 1e7, 1e4) - 20.0).abs() < 1e-9);
    }

    #[test]
    fn continuous_at_touch_down() {
        let f = nip_force(1e-15, 1.0, 1e7, 1e5);
        assert!(f < 1e-7);
    }
}
