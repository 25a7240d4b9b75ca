//! How far apart two states of one drive are, as the join of a split run compares them
//! (`contactroll_dynamics::parallel`: a later segment of a long run is accepted only where its
//! state has converged onto the earlier segment's). Every field of the state machine and of
//! its force controller is named here once, by exhaustive destructuring: a new field does not
//! compile until it is sorted into discrete (equal bits), continuous (a relative difference
//! over its scale) or dormant (not read in the state at hand).

use crate::limits::ForceLimiter;
use crate::profile::Profile;
use crate::state_machine::DriveStateMachine;
use crate::{DriveController, DriveState};

use relative_difference as relative;

/// The sizes a split run's join measures differences against (SI): of a position (the
/// largest of the run's frame, where its round-off lives), of a speed (the encoder's speed
/// quantum resolution/T, or for an ideal encoder the position size over T: its speed is the
/// position differenced over a sample) and of a force (the damping constant times that
/// speed, at least 1 N). Each continuous part counts over the larger of its own magnitude
/// and its kind's size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JoinScales {
    pub position: f64,
    pub speed: f64,
    pub force: f64,
}

/// |a − b| over the scale max(|a|, |b|, `floor`); 0 for equal bits (infinities included),
/// inf when one is NaN. The rule of every continuous part of a join (the plant's too).
pub fn relative_difference(a: f64, b: f64, floor: f64) -> f64 {
    if a.to_bits() == b.to_bits() {
        return 0.0;
    }
    let d = (a - b).abs() / a.abs().max(b.abs()).max(floor);
    if d.is_nan() {
        f64::INFINITY
    } else {
        d
    }
}

// The fields compared below are all there is: a new one changes the size (the limiter and
// the profile are destructured in their own modules' terms: their fields are theirs).
const _: () = assert!(core::mem::size_of::<ForceLimiter>() == 8);
const _: () = assert!(core::mem::size_of::<Profile>() == 24);

impl DriveController {
    /// The largest relative difference of the continuous parts of two controllers' states
    /// (each over its kind's size in `scales`; the thermal estimate, a mean square force,
    /// over the square of the force size), or `None` when a discrete part differs:
    /// parameters, the encoder reading (a count), the ramped set point (the same bits), the
    /// error state. The thermal estimate is read only against a finite continuous limit
    /// below the peak force, and there only where it can reach it: `thermal_ceiling` is the
    /// largest estimate the later run has from the join on (N²; inf if unknown). The
    /// estimate is a first-order lag of F² that feeds nothing but the comparison with the
    /// continuous limit², so after the join the other run's differs from the later one's by
    /// the join's difference decaying; while ceiling + difference stays below the smallest
    /// continuous limit² both read "not limited" at every sample (`ForceLimiter::limit`,
    /// the straight path's test), the same bits: it is dormant then, compared otherwise.
    pub fn join_difference(
        &self,
        other: &Self,
        scales: &JoinScales,
        thermal_ceiling: f64,
    ) -> Option<f64> {
        let DriveController {
            params,
            gains,
            position_prev,
            speed_filtered,
            speed_continuous,
            integral_force,
            force_set_ramped,
            delayed_command,
            limiter,
            error,
            error_reason,
            started,
        } = self;
        let o = other;
        let quantised = params.encoder_resolution > 0.0;
        let discrete_equal = *params == o.params
            && *gains == o.gains
            && (!quantised || position_prev.to_bits() == o.position_prev.to_bits())
            && force_set_ramped.to_bits() == o.force_set_ramped.to_bits()
            && *error == o.error
            && *error_reason == o.error_reason
            && *started == o.started;
        if !discrete_equal {
            return None;
        }
        let JoinScales {
            position,
            speed,
            force,
        } = *scales;
        let mut d = relative(*speed_filtered, o.speed_filtered, speed)
            .max(relative(*speed_continuous, o.speed_continuous, speed))
            .max(relative(*integral_force, o.integral_force, force))
            .max(relative(*delayed_command, o.delayed_command, force));
        if !quantised {
            d = d.max(relative(*position_prev, o.position_prev, position));
        }
        // Read only where a continuous limit below the peak force can bind (`ForceLimiter::
        // limit` is the peak force whatever the estimate otherwise), and can be reached.
        let peak = params.peak_force;
        let (m, o_m) = (limiter.mean_square(), o.limiter.mean_square());
        let unlimited = gains.unlimited_mean_square;
        // Dormant only if the room is known and ample (a NaN ceiling counts as reachable).
        let room = thermal_ceiling + libm::fabs(m - o_m) < unlimited;
        let reachable = !room;
        if unlimited.is_finite() && peak * peak > unlimited && reachable {
            d = d.max(relative(m, o_m, force * force));
        }
        Some(d)
    }
}

impl DriveStateMachine {
    /// The largest relative difference of two drives' states (`DriveController::
    /// join_difference` for the force controller, the raw position reading and the
    /// position modes' parts over the sizes of `scales`), or
    /// `None` when a discrete part differs: parameters, state, fault and its reaction and
    /// origin, the counters, the ramps (the same bits). In Pressing the position modes' parts
    /// (profile, target, force bias, the position loop's held command, the frozen and dwell
    /// counts) are dormant: every way out of Pressing sets them before they are read
    /// (`enter_position_mode`, `target_mode`); in every other state they are compared.
    /// `thermal_ceiling` as for `DriveController::join_difference`.
    pub fn join_difference(
        &self,
        other: &Self,
        scales: &JoinScales,
        thermal_ceiling: f64,
    ) -> Option<f64> {
        let DriveStateMachine {
            controller,
            params,
            steps,
            profile,
            target,
            force_set_ramped,
            damping_ramped,
            force_bias,
            delayed_command,
            position_prev,
            frozen_count,
            limited_count,
            since_alive,
            dwell_count,
            state,
            fault_state,
            fault,
            reaction,
            started,
            pressing_ready,
        } = self;
        let o = other;
        let discrete_equal = *params == o.params
            && *steps == o.steps
            && force_set_ramped.to_bits() == o.force_set_ramped.to_bits()
            && damping_ramped.to_bits() == o.damping_ramped.to_bits()
            && *limited_count == o.limited_count
            && *since_alive == o.since_alive
            && *state == o.state
            && *fault_state == o.fault_state
            && *fault == o.fault
            && *reaction == o.reaction
            && *started == o.started
            && *pressing_ready == o.pressing_ready;
        if !discrete_equal {
            return None;
        }
        let JoinScales {
            position,
            speed,
            force,
        } = *scales;
        let mut d = controller
            .join_difference(&o.controller, scales, thermal_ceiling)?
            .max(relative(*position_prev, o.position_prev, position));
        if *state != DriveState::Pressing {
            if *frozen_count != o.frozen_count || *dwell_count != o.dwell_count {
                return None;
            }
            let Profile {
                position: x,
                speed: v,
                acceleration: a,
            } = profile;
            d = d
                .max(relative(*x, o.profile.position, position))
                .max(relative(*v, o.profile.speed, speed))
                .max(relative(
                    *a,
                    o.profile.acceleration,
                    speed / params_time(self),
                ))
                .max(relative(*target, o.target, position))
                .max(relative(*force_bias, o.force_bias, force))
                .max(relative(*delayed_command, o.delayed_command, force));
        }
        Some(d)
    }
}

/// The sample time of a state machine's controller (s).
fn params_time(m: &DriveStateMachine) -> f64 {
    m.controller.params().sample_time
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DriveParams, StateMachineParams};

    fn pressing() -> DriveStateMachine {
        let drive = DriveParams {
            encoder_resolution: 1e-6,
            continuous_force: 6000.0,
            ..DriveParams::ideal(125e-6)
        };
        let mut m = DriveStateMachine::new(drive, StateMachineParams::defaults()).unwrap();
        m.start_pressing(0.1234, 6.5e-5, 1500.0, 2500.0);
        m
    }

    /// No ceiling known for the thermal estimate after the join: compared where it can bind.
    const UNKNOWN: f64 = f64::INFINITY;

    const SCALES: JoinScales = JoinScales {
        position: 0.1,
        speed: 8e-3,
        force: 20.0,
    };

    #[test]
    fn equal_drives_are_zero_apart_and_every_field_is_compared() {
        let a = pressing();
        assert_eq!(a.join_difference(&a, &SCALES, UNKNOWN), Some(0.0));
        // Each continuous field nudged: a difference of about its size over its scale.
        let nudges: [fn(&mut DriveStateMachine); 6] = [
            |m| m.controller.speed_filtered += 8e-12,
            |m| m.controller.speed_continuous += 8e-12,
            |m| m.controller.integral_force += 1e-9,
            |m| m.controller.delayed_command += 1e-9,
            |m| m.controller.limiter.update(1e-9, 0.0),
            |m| m.position_prev += 1e-11,
        ];
        for (i, nudge) in nudges.iter().enumerate() {
            let mut b = a;
            nudge(&mut b);
            let d = a.join_difference(&b, &SCALES, UNKNOWN).expect("continuous");
            assert!(d > 1e-13 && d < 1e-8, "field {i}: {d}");
        }
        // Each discrete field changed: not comparable.
        let changes: [fn(&mut DriveStateMachine); 12] = [
            |m| m.controller.position_prev += 1e-6,
            |m| m.controller.force_set_ramped += 1e-9,
            |m| m.controller.error = true,
            |m| m.force_set_ramped += 1e-9,
            |m| m.damping_ramped += 1e-9,
            |m| m.limited_count = 1,
            |m| m.since_alive = 1,
            |m| m.state = DriveState::Fault,
            |m| m.fault = crate::Fault::Bouncing,
            |m| m.reaction = crate::Reaction::HoldForce,
            |m| m.started = false,
            |m| m.pressing_ready = !m.pressing_ready,
        ];
        for (i, change) in changes.iter().enumerate() {
            let mut b = a;
            change(&mut b);
            assert_eq!(a.join_difference(&b, &SCALES, UNKNOWN), None, "field {i}");
        }
    }

    #[test]
    fn the_position_modes_parts_are_dormant_in_pressing_and_compared_otherwise() {
        let a = pressing();
        let mut b = a;
        b.profile = Profile::at(0.5);
        b.target = 0.3;
        b.frozen_count = 7;
        assert_eq!(
            a.join_difference(&b, &SCALES, UNKNOWN),
            Some(0.0),
            "dormant in Pressing"
        );
        let (mut a, mut b) = (a, b);
        a.state = DriveState::Standstill;
        b.state = DriveState::Standstill;
        assert_eq!(
            a.join_difference(&b, &SCALES, UNKNOWN),
            None,
            "the frozen count differs"
        );
        b.frozen_count = a.frozen_count;
        assert!(
            a.join_difference(&b, &SCALES, UNKNOWN).unwrap() > 0.1,
            "profile and target"
        );
    }

    #[test]
    fn the_thermal_estimate_counts_only_where_a_continuous_limit_below_the_peak_can_bind() {
        let a = pressing();
        let mut b = a;
        b.controller.limiter.update(1e-3, 0.0);
        assert!(
            a.join_difference(&b, &SCALES, UNKNOWN).unwrap() > 1e-4,
            "6 kN below an inf peak"
        );
        for peak in [4000.0, 6000.0] {
            // At or below the derated continuous limit (0.7 · 6 kN = 4.2 kN, the ideal
            // drive's derating 1): the limit is the peak force whatever the estimate.
            let drive = DriveParams {
                peak_force: peak,
                ..*a.controller.params()
            };
            let mut m = DriveStateMachine::new(drive, StateMachineParams::defaults()).unwrap();
            m.start_pressing(0.1234, 6.5e-5, 1500.0, 2500.0);
            let mut n = m;
            n.controller.limiter.update(1e-3, 0.0);
            let d = m.join_difference(&n, &SCALES, UNKNOWN).unwrap();
            let derated = 6000.0 * drive.standstill_derating;
            assert_eq!(d == 0.0, peak <= derated, "peak {peak}: {d}");
        }
    }

    #[test]
    fn the_thermal_estimate_is_dormant_while_the_later_run_stays_below_the_limit_by_its_difference()
    {
        let a = pressing();
        let unlimited = ForceLimiter::unlimited_mean_square(a.controller.params());
        let mut b = a;
        b.controller.limiter.update(1e-3, 0.0);
        let gap = a.controller.limiter.mean_square() - b.controller.limiter.mean_square();
        assert!(gap > 0.0 && unlimited.is_finite());
        // The later run's estimate stays lower than the limit by more than the difference:
        // neither run can read "limited", the estimate is not compared.
        let low = unlimited - 2.0 * gap;
        assert_eq!(a.join_difference(&b, &SCALES, low), Some(0.0));
        // Within the difference of the limit (or unknown): compared, and far apart.
        for ceiling in [unlimited - 0.5 * gap, unlimited, UNKNOWN, f64::NAN] {
            let d = a.join_difference(&b, &SCALES, ceiling).unwrap();
            assert!(d > 1e-4, "ceiling {ceiling}: {d}");
        }
    }

    #[test]
    fn a_nan_is_infinitely_far_and_equal_infinities_are_not() {
        assert_eq!(relative(f64::NAN, 1.0, 1.0), f64::INFINITY);
        assert_eq!(relative(f64::INFINITY, f64::INFINITY, 1.0), 0.0);
        assert!((relative(3.0, 3.0 + 3e-12, 1.0) - 1e-12).abs() < 1e-15);
    }
}
