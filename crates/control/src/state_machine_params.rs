//! Parameters of the drive's state machine and their validation (checked once, at
//! `DriveStateMachine::new`, `set_params` and `set_ramps`, like `DriveParams`).

use core::fmt;

/// Bounds of the positions (m), speeds (m/s), accelerations (m/s²) and jerks (m/s³): far
/// beyond any feeding drive, and the profile's arithmetic stays finite within them.
const MAX_POSITION: f64 = 1e3;
const MAX_SPEED: f64 = 1e3;
const MIN_ACCELERATION: f64 = 1e-6;
const MAX_ACCELERATION: f64 = 1e6;
const MIN_JERK: f64 = 1e-6;
const MAX_JERK: f64 = 1e9;

/// Parameters of the state machine around one drive controller. SI units. Every fault limit
/// may be infinite: that fault is then off.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateMachineParams {
    /// Rise rate of the force set point (N/s, SetRampUp), (0, inf]; inf = a step.
    pub force_ramp_up: f64,
    /// Fall rate of the force set point (N/s, SetRampDown), (0, inf]; inf = a step. Also the
    /// rate at which the pressing force fades when a position mode takes over.
    pub force_ramp_down: f64,
    /// Rise rate of the damping constant ((N·s/m)/s), (0, inf]; inf = a step.
    pub damping_ramp_up: f64,
    /// Fall rate of the damping constant ((N·s/m)/s), (0, inf]; inf = a step.
    pub damping_ramp_down: f64,
    /// Park position x_act (m), [-1000, 1000]: where Retract ends.
    pub park_position: f64,
    /// End of the approach profile (m), [-1000, `park_position`): beyond the expected
    /// contact, toward the mill roll.
    pub approach_position: f64,
    /// Where the contact roll waits during a roll change (m), in (`approach_position`,
    /// `park_position`].
    pub roll_change_position: f64,
    /// Wait at `roll_change_position` before approaching the new mill roll (s), [0, inf).
    pub roll_change_dwell: f64,
    /// Contact from position: x_act at or below it (m), [-inf, inf); -inf = off.
    pub contact_position: f64,
    /// Contact from force: the position loop pushing with at least this force (N), (0, inf];
    /// inf = off.
    pub contact_force: f64,
    /// Speed limit of the approach profile (m/s), (0, 1000]: the speed at touch-down.
    pub approach_speed: f64,
    /// Speed limit of the retract and roll-change profiles (m/s), (0, 1000].
    pub max_speed: f64,
    /// Acceleration limit of the profiles (m/s²), [1e-6, 1e6].
    pub max_acceleration: f64,
    /// Jerk limit of the profiles (m/s³), [1e-6, 1e9].
    pub max_jerk: f64,
    /// Position gain of the position loop (N/m), [0, inf).
    pub position_gain: f64,
    /// Speed gain of the position loop (N·s/m), [0, inf).
    pub velocity_gain: f64,
    /// Moving mass for the acceleration feed-forward (kg), [0, inf); 0 = none.
    pub feedforward_mass: f64,
    /// Following error |x_act − x_ref| in the position modes that trips (m), (0, inf].
    pub following_error_limit: f64,
    /// Encoder change within one sample that is implausible (m), (0, inf].
    pub encoder_jump_limit: f64,
    /// Encoder reading unchanged this long while the profile moves (s), (0, inf].
    pub encoder_frozen_time: f64,
    /// Force at its limit longer than this while pressing (s), (0, inf].
    pub force_limit_time: f64,
    /// diff_speed away from the mill roll above this while pressing: bouncing (m/s), (0, inf].
    pub bounce_speed: f64,
    /// Set points not refreshed (`set_point_alive`) for longer than this while pressing (s),
    /// (0, inf].
    pub watchdog_time: f64,
}

impl StateMachineParams {
    /// Defaults for a winder: every fault off, ramps steps, a 50 mm park position, a slow
    /// approach (10 mm/s) ending 10 mm beyond the touching position, contact from 500 N.
    pub const fn defaults() -> Self {
        StateMachineParams {
            force_ramp_up: f64::INFINITY,
            force_ramp_down: f64::INFINITY,
            damping_ramp_up: f64::INFINITY,
            damping_ramp_down: f64::INFINITY,
            park_position: 0.05,
            approach_position: -0.01,
            roll_change_position: 0.03,
            roll_change_dwell: 0.0,
            contact_position: f64::NEG_INFINITY,
            contact_force: 500.0,
            approach_speed: 0.01,
            max_speed: 0.1,
            max_acceleration: 0.5,
            max_jerk: 5.0,
            position_gain: 1e6,
            velocity_gain: 5e4,
            feedforward_mass: 0.0,
            following_error_limit: f64::INFINITY,
            encoder_jump_limit: f64::INFINITY,
            encoder_frozen_time: f64::INFINITY,
            force_limit_time: f64::INFINITY,
            bounce_speed: f64::INFINITY,
            watchdog_time: f64::INFINITY,
        }
    }

    /// Check every parameter against its range (NaN is outside every range); the first one
    /// outside is named in the error.
    pub fn validate(&self) -> Result<(), StateMachineParamError> {
        use StateMachineParamError::*;
        let positive_or_inf = |v: f64| v > 0.0;
        // Bounded ranges keep the profile's arithmetic finite (A/J squared, t³ terms).
        let position = |v: f64| (-MAX_POSITION..=MAX_POSITION).contains(&v);
        let speed = |v: f64| v > 0.0 && v <= MAX_SPEED;
        let finite_non_negative = |v: f64| v >= 0.0 && v.is_finite();
        let park = self.park_position;
        let approach = self.approach_position;
        let roll_change = self.roll_change_position;
        let checks = [
            (positive_or_inf(self.force_ramp_up), ForceRampUp),
            (positive_or_inf(self.force_ramp_down), ForceRampDown),
            (positive_or_inf(self.damping_ramp_up), DampingRampUp),
            (positive_or_inf(self.damping_ramp_down), DampingRampDown),
            (position(park), ParkPosition),
            (position(approach) && approach < park, ApproachPosition),
            (
                roll_change > approach && roll_change <= park,
                RollChangePosition,
            ),
            (finite_non_negative(self.roll_change_dwell), RollChangeDwell),
            (
                !self.contact_position.is_nan() && self.contact_position < f64::INFINITY,
                ContactPosition,
            ),
            (positive_or_inf(self.contact_force), ContactForce),
            (speed(self.approach_speed), ApproachSpeed),
            (speed(self.max_speed), MaxSpeed),
            (
                (MIN_ACCELERATION..=MAX_ACCELERATION).contains(&self.max_acceleration),
                MaxAcceleration,
            ),
            ((MIN_JERK..=MAX_JERK).contains(&self.max_jerk), MaxJerk),
            (finite_non_negative(self.position_gain), PositionGain),
            (finite_non_negative(self.velocity_gain), VelocityGain),
            (finite_non_negative(self.feedforward_mass), FeedforwardMass),
            (
                positive_or_inf(self.following_error_limit),
                FollowingErrorLimit,
            ),
            (positive_or_inf(self.encoder_jump_limit), EncoderJumpLimit),
            (positive_or_inf(self.encoder_frozen_time), EncoderFrozenTime),
            (positive_or_inf(self.force_limit_time), ForceLimitTime),
            (positive_or_inf(self.bounce_speed), BounceSpeed),
            (positive_or_inf(self.watchdog_time), WatchdogTime),
        ];
        match checks.iter().find(|(ok, _)| !ok) {
            Some(&(_, error)) => Err(error),
            None => Ok(()),
        }
    }
}

/// The state-machine parameter outside its allowed range. The discriminant is the C ABI's
/// error code (`CR_ERR_*` in `contactroll_control.h`), continuing `ParamError`'s −10 … −22.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateMachineParamError {
    ForceRampUp = -23,
    ForceRampDown = -24,
    DampingRampUp = -25,
    DampingRampDown = -26,
    ParkPosition = -27,
    ApproachPosition = -28,
    RollChangePosition = -29,
    RollChangeDwell = -30,
    ContactPosition = -31,
    ContactForce = -32,
    ApproachSpeed = -33,
    MaxSpeed = -34,
    MaxAcceleration = -35,
    MaxJerk = -36,
    PositionGain = -37,
    VelocityGain = -38,
    FeedforwardMass = -39,
    FollowingErrorLimit = -40,
    EncoderJumpLimit = -41,
    EncoderFrozenTime = -42,
    ForceLimitTime = -43,
    BounceSpeed = -44,
    WatchdogTime = -45,
}

impl StateMachineParamError {
    /// Error code of the C ABI.
    pub const fn code(self) -> i32 {
        self as i32
    }

    /// Name of the parameter (the field of `StateMachineParams`).
    pub const fn name(self) -> &'static str {
        use StateMachineParamError::*;
        match self {
            ForceRampUp => "force_ramp_up",
            ForceRampDown => "force_ramp_down",
            DampingRampUp => "damping_ramp_up",
            DampingRampDown => "damping_ramp_down",
            ParkPosition => "park_position",
            ApproachPosition => "approach_position",
            RollChangePosition => "roll_change_position",
            RollChangeDwell => "roll_change_dwell",
            ContactPosition => "contact_position",
            ContactForce => "contact_force",
            ApproachSpeed => "approach_speed",
            MaxSpeed => "max_speed",
            MaxAcceleration => "max_acceleration",
            MaxJerk => "max_jerk",
            PositionGain => "position_gain",
            VelocityGain => "velocity_gain",
            FeedforwardMass => "feedforward_mass",
            FollowingErrorLimit => "following_error_limit",
            EncoderJumpLimit => "encoder_jump_limit",
            EncoderFrozenTime => "encoder_frozen_time",
            ForceLimitTime => "force_limit_time",
            BounceSpeed => "bounce_speed",
            WatchdogTime => "watchdog_time",
        }
    }

    /// The value of this parameter in `p`.
    pub fn value(self, p: &StateMachineParams) -> f64 {
        use StateMachineParamError::*;
        match self {
            ForceRampUp => p.force_ramp_up,
            ForceRampDown => p.force_ramp_down,
            DampingRampUp => p.damping_ramp_up,
            DampingRampDown => p.damping_ramp_down,
            ParkPosition => p.park_position,
            ApproachPosition => p.approach_position,
            RollChangePosition => p.roll_change_position,
            RollChangeDwell => p.roll_change_dwell,
            ContactPosition => p.contact_position,
            ContactForce => p.contact_force,
            ApproachSpeed => p.approach_speed,
            MaxSpeed => p.max_speed,
            MaxAcceleration => p.max_acceleration,
            MaxJerk => p.max_jerk,
            PositionGain => p.position_gain,
            VelocityGain => p.velocity_gain,
            FeedforwardMass => p.feedforward_mass,
            FollowingErrorLimit => p.following_error_limit,
            EncoderJumpLimit => p.encoder_jump_limit,
            EncoderFrozenTime => p.encoder_frozen_time,
            ForceLimitTime => p.force_limit_time,
            BounceSpeed => p.bounce_speed,
            WatchdogTime => p.watchdog_time,
        }
    }

    /// The allowed range, with its unit.
    pub const fn allowed(self) -> &'static str {
        use StateMachineParamError::*;
        match self {
            ForceRampUp | ForceRampDown => "(0, inf] N/s",
            DampingRampUp | DampingRampDown => "(0, inf] (N*s/m)/s",
            ParkPosition => "[-1000, 1000] m",
            ApproachPosition => "[-1000, park_position) m",
            RollChangePosition => "(approach_position, park_position] m",
            RollChangeDwell => "[0, inf) s",
            ContactPosition => "[-inf, inf) m",
            ContactForce => "(0, inf] N",
            ApproachSpeed | MaxSpeed => "(0, 1000] m/s",
            MaxAcceleration => "[1e-6, 1e6] m/s^2",
            MaxJerk => "[1e-6, 1e9] m/s^3",
            PositionGain => "[0, inf) N/m",
            VelocityGain => "[0, inf) N*s/m",
            FeedforwardMass => "[0, inf) kg",
            FollowingErrorLimit | EncoderJumpLimit => "(0, inf] m",
            EncoderFrozenTime | ForceLimitTime | WatchdogTime => "(0, inf] s",
            BounceSpeed => "(0, inf] m/s",
        }
    }
}

impl fmt::Display for StateMachineParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "drive state machine parameter {} is outside the allowed range {}",
            self.name(),
            self.allowed()
        )
    }
}
