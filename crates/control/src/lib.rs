//! Feeding-drive controller of a contact roll (paper Fig. 3), one instance per linear drive.
//!
//! Per controller sample: quantised encoder position → differenced speed → first-order speed
//! filter → "suppression of the continuous part" (a first-order low-pass estimate of the slow
//! retreat speed of the growing roll, subtracted: a high-pass) → speed controller with set point
//! 0, `F_d = B_L · diff_speed` (paper eq. {1}, optional I part) → plus the ramped `Force_set` →
//! force limits (peak, continuous with near-standstill derating) → optional one-sample
//! computation delay → force command for the current loop (modelled in the plant).
//!
//! `no_std`, no allocation; plain `#[repr(C)]` structs so the same code runs in simulation, in
//! the real-time twin and in a drive through the C ABI (`ffi`, header `include/contactroll_control.h`).
//! Not a safety function.
//!
//! Parameters are validated once (`DriveController::new`, `set_params`: `ParamError`); per
//! sample only cheap `is_finite` checks run: a non-finite input trips the error state with its
//! `ErrorReason` and never reaches the state, so every output is finite (`docs/controller.md`).
#![no_std]
// No panic may reach the C ABI (a panic there aborts the host): none of the panicking
// constructs in the controller's code.
#![cfg_attr(
    not(test),
    deny(
        clippy::panic,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented,
        clippy::arithmetic_side_effects
    )
)]

pub mod ffi;
mod filter;
mod limits;
mod params;
mod profile;
mod state_machine;
mod state_machine_params;

pub use filter::{first_order_gain, quantise};
pub use limits::ForceLimiter;
pub use params::{DriveParams, ParamError};
pub use profile::{rate_limited, Profile, ProfileLimits};
pub use state_machine::{relative_difference, JoinScales};
pub use state_machine::{
    CommandRefused, DriveCommand, DriveState, DriveStateMachine, Fault, Reaction,
    StateMachineError, StateMachineInputs, StateMachineOutputs,
};
pub use state_machine_params::{StateMachineParamError, StateMachineParams};

/// Inputs of one sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveInputs {
    /// Encoder position x_act (m): slider relative to the frame, along z (away from the mill roll).
    pub position: f64,
    /// Force set point of this drive (N), the pressing force.
    pub force_set: f64,
    /// Damping constant B_L of this drive (N·s/m).
    pub damping_constant: f64,
    /// 1 = speed controller (electronic damping) active.
    pub damping_enabled: u8,
}

/// Outputs of one sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveOutputs {
    /// Force command to the current loop (N), positive presses toward the mill roll.
    pub force_command: f64,
    /// Filtered actual speed (m/s).
    pub speed_act: f64,
    /// Speed without the continuous part (m/s).
    pub diff_speed: f64,
    /// Damping force F_d (N) before limiting.
    pub damping_force: f64,
    /// Ramped force set point actually in use (N).
    pub force_set_ramped: f64,
    /// 1 = the force was limited this sample.
    pub limited: u8,
    /// 1 = set point reached and not limited (MC_TorqueControl "InTorque").
    pub in_force: u8,
    /// 1 = error state: command 0 until `acknowledge`.
    pub error: u8,
    /// Why the drive is in its error state (`ErrorReason` as u8; 0 = none).
    pub error_code: u8,
}

/// Why the drive entered its error state (the first cause since the last acknowledge).
/// The discriminant is `DriveOutputs::error_code` and the `CR_REASON_*` code of the C header.
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ErrorReason {
    #[default]
    None = 0,
    /// |speed_act| above `velocity_limit`.
    VelocityLimit = 1,
    /// Encoder position NaN or infinite (or its quantisation overflowed).
    NonFinitePosition = 2,
    /// Force set point NaN or infinite.
    NonFiniteSetPoint = 3,
    /// Damping constant NaN, infinite or negative.
    InvalidDampingConstant = 4,
    /// Speed overflowed (a position jump beyond the range of f64), or a non-finite reset speed.
    NonFiniteSpeed = 5,
    /// Demanded force overflowed (huge damping constant times speed with unlimited force).
    NonFiniteForce = 6,
}

/// State of one drive controller. All mutable state lives here.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveController {
    params: DriveParams,
    /// Discrete gains of the speed filter, the suppression low-pass and the thermal estimate,
    /// computed once (exp is costly at 8 kHz on a drive).
    gains: Gains,
    position_prev: f64,
    speed_filtered: f64,
    speed_continuous: f64,
    integral_force: f64,
    force_set_ramped: f64,
    delayed_command: f64,
    limiter: ForceLimiter,
    error: bool,
    error_reason: ErrorReason,
    started: bool,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
struct Gains {
    speed_filter: f64,
    suppression: f64,
    thermal: f64,
    inverse_sample_time: f64,
    /// 1 / encoder_resolution (0 for an ideal encoder).
    inverse_resolution: f64,
    /// T / T_i of the I part (0 = P only).
    integral: f64,
    /// Mean-square force below which neither continuous limit (with or without the
    /// standstill derating) applies: the smallest finite `continuous²` of the two, inf when
    /// both are infinite (`ForceLimiter::limit` then gives the peak force at any speed).
    unlimited_mean_square: f64,
    /// `velocity_limit` and the peak force held to `f64::MAX`: |v| ≤ it is "finite and
    /// within the limit" in one comparison.
    finite_velocity_limit: f64,
    finite_peak_force: f64,
}

impl Gains {
    fn new(p: &DriveParams) -> Self {
        Gains {
            speed_filter: first_order_gain(p.sample_time, p.speed_filter_time_constant),
            suppression: first_order_gain(p.sample_time, p.suppression_time_constant),
            thermal: first_order_gain(p.sample_time, p.thermal_time_constant),
            inverse_sample_time: 1.0 / p.sample_time,
            inverse_resolution: if p.encoder_resolution > 0.0 {
                1.0 / p.encoder_resolution
            } else {
                0.0
            },
            integral: if p.integral_time > 0.0 {
                p.sample_time / p.integral_time
            } else {
                0.0
            },
            unlimited_mean_square: ForceLimiter::unlimited_mean_square(p),
            finite_velocity_limit: p.velocity_limit.min(f64::MAX),
            finite_peak_force: p.peak_force.min(f64::MAX),
        }
    }
}

/// The encoder reading of one sample and the speeds from it, before the state takes them.
#[derive(Clone, Copy)]
struct Measured {
    /// Quantised position (m).
    x: f64,
    speed_act: f64,
    speed_continuous: f64,
}

/// `x` within ±`limit` without `f64::clamp` (which panics on a NaN bound); `limit` > 0 is
/// validated, a NaN `x` gives −`limit`. Callers pass only finite or infinite `x`.
#[inline]
pub(crate) fn within(x: f64, limit: f64) -> f64 {
    x.max(-limit).min(limit)
}

impl DriveController {
    /// A controller with `params`, or the first parameter outside its range.
    pub fn new(params: DriveParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(DriveController {
            gains: Gains::new(&params),
            params,
            position_prev: 0.0,
            speed_filtered: 0.0,
            speed_continuous: 0.0,
            integral_force: 0.0,
            force_set_ramped: 0.0,
            delayed_command: 0.0,
            limiter: ForceLimiter::new(),
            error: false,
            error_reason: ErrorReason::None,
            started: false,
        })
    }

    /// Start in a steady state: at `position`, moving with the continuous speed `speed`
    /// (the retreat of the growing roll), pressing with `force` (N, held within the peak
    /// force). Leaves the error state; a non-finite argument enters it again with its reason
    /// (the state then starts from 0 instead).
    pub fn reset(&mut self, position: f64, speed: f64, force: f64) {
        self.error = false;
        self.error_reason = ErrorReason::None;
        self.started = true;
        let x = self.quantise(position);
        let (x, speed, force) = match (x.is_finite(), speed.is_finite(), force.is_finite()) {
            (true, true, true) => (x, speed, within(force, self.params.peak_force)),
            (false, _, _) => (self.trip(ErrorReason::NonFinitePosition), 0.0, 0.0),
            (_, false, _) => (0.0, self.trip(ErrorReason::NonFiniteSpeed), 0.0),
            (_, _, false) => (0.0, 0.0, self.trip(ErrorReason::NonFiniteSetPoint)),
        };
        self.position_prev = x;
        self.speed_filtered = speed;
        self.speed_continuous = if self.params.suppression_time_constant > 0.0 {
            speed
        } else {
            0.0
        };
        self.integral_force = 0.0;
        self.force_set_ramped = force;
        self.delayed_command = force;
        self.limiter.reset(force);
    }

    pub fn params(&self) -> &DriveParams {
        &self.params
    }

    /// The thermal estimate: the mean-square force compared with the continuous limit (N²).
    #[inline(always)]
    pub fn thermal_estimate(&self) -> f64 {
        self.limiter.mean_square()
    }

    /// The encoder reading quantised (`filter::quantise_with`, no division).
    #[inline]
    fn quantise(&self, position: f64) -> f64 {
        filter::quantise_with(
            position,
            self.params.encoder_resolution,
            self.gains.inverse_resolution,
        )
    }

    /// The force command computed at the last sample (with a computation delay: the one the
    /// next sample applies). The state machine carries it into a position mode bumplessly.
    pub fn held_command(&self) -> f64 {
        self.delayed_command
    }

    /// Why the drive is in its error state (`ErrorReason::None` when it is not).
    pub fn error_reason(&self) -> ErrorReason {
        self.error_reason
    }

    /// Replace the parameters (e.g. a new sample time), keeping the state; refused, with the
    /// old parameters kept, when one is outside its range.
    pub fn set_params(&mut self, params: DriveParams) -> Result<(), ParamError> {
        params.validate()?;
        self.gains = Gains::new(&params);
        self.params = params;
        // The command held for the next sample must respect a lowered peak force too.
        self.delayed_command = within(self.delayed_command, params.peak_force);
        Ok(())
    }

    /// Leave the error state. The output was 0 in the error state and the ramped set point
    /// was held there, so the force ramps up from 0 at `force_ramp`.
    pub fn acknowledge(&mut self) {
        self.error = false;
        self.error_reason = ErrorReason::None;
        self.integral_force = 0.0;
    }

    /// Enter the error state, keeping the first reason; returns 0.0 (the value substituted
    /// for the offending quantity).
    #[cold]
    fn trip(&mut self, reason: ErrorReason) -> f64 {
        if !self.error {
            self.error = true;
            self.error_reason = reason;
        }
        self.integral_force = 0.0;
        self.force_set_ramped = 0.0;
        0.0
    }

    /// The quantised encoder reading, the differenced and filtered speed and the low-pass
    /// estimate of its continuous part (the suppression, `speed_act − it` = diff_speed).
    #[inline]
    fn measure(&self, position: f64) -> Measured {
        let x = self.quantise(position);
        let speed_raw = (x - self.position_prev) * self.gains.inverse_sample_time;
        let speed_act =
            self.speed_filtered + self.gains.speed_filter * (speed_raw - self.speed_filtered);
        let speed_continuous = if self.params.suppression_time_constant > 0.0 {
            self.speed_continuous + self.gains.suppression * (speed_act - self.speed_continuous)
        } else {
            0.0
        };
        Measured {
            x,
            speed_act,
            speed_continuous,
        }
    }

    /// The conditions of `step_steady` that only `step`, `reset`, `set_params` and
    /// `acknowledge` change: started, not in the error state (no reason latched), no I part,
    /// and the ramped set point `force_set` (the caller's, same bits: the ramp at its target).
    pub(crate) fn steady_ready(&self, force_set: f64) -> bool {
        self.started
            && !self.error
            && self.error_reason == ErrorReason::None
            && self.gains.integral <= 0.0
            && force_set.to_bits() == self.force_set_ramped.to_bits()
    }

    /// `step` in the steady case, where nothing but the force/damping law acts. With
    /// `steady_ready(input.force_set)`, a valid damping constant (≥ 0, finite), every value
    /// finite, |speed_act| within `velocity_limit`, the thermal estimate below both
    /// continuous limits and the demand within the peak force (so no limit acts) and
    /// `accept` (the caller's checks on the outputs) true, the outputs and the state are
    /// those of `step`, bit for bit: each branch `step` would take off this path is excluded
    /// by one of the conditions (`straight_path_tests.rs` compares the two on random
    /// sequences). Otherwise `None` and nothing has changed: call `step`. The caller checks
    /// `steady_ready` and the damping constant (they hold from sample to sample here).
    #[inline(always)]
    pub(crate) fn step_steady(
        &mut self,
        input: &DriveInputs,
        accept: impl FnOnce(&DriveOutputs) -> bool,
    ) -> Option<DriveOutputs> {
        let m = self.measure(input.position);
        let diff_speed = m.speed_act - m.speed_continuous;
        let enabled = input.damping_enabled != 0;
        // A finite diff_speed implies finite x_q, speed_act and speed_continuous (a non-finite
        // one propagates into it through the differences). With the damping on, a finite
        // demand implies it (B_L·diff_speed is a term of the demand), and a finite set point.
        // |v| ≤ f64::MAX: v finite. The I part is off (gain 0); a stale integral_force still
        // adds, as in `step`.
        let (damping_force, diff_finite) = if enabled {
            (
                input.damping_constant * diff_speed + self.integral_force,
                true,
            )
        } else {
            (0.0, libm::fabs(diff_speed) <= f64::MAX)
        };
        let demanded = self.force_set_ramped + damping_force;
        let steady = diff_finite
            & (libm::fabs(m.speed_act) <= self.gains.finite_velocity_limit)
            & (self.limiter.mean_square() < self.gains.unlimited_mean_square)
            & (libm::fabs(demanded) <= self.gains.finite_peak_force);
        if !steady {
            return None;
        }
        // Not limited: `within(demanded, limit)` is `demanded` itself, the limit the peak force.
        let command = demanded;
        let applied = if self.params.computation_delay != 0 {
            self.delayed_command
        } else {
            command
        };
        let out = DriveOutputs {
            force_command: applied,
            speed_act: m.speed_act,
            diff_speed,
            damping_force,
            force_set_ramped: self.force_set_ramped,
            limited: 0,
            in_force: 1,
            error: 0,
            error_code: ErrorReason::None as u8,
        };
        if !accept(&out) {
            return None;
        }
        self.position_prev = m.x;
        self.speed_filtered = m.speed_act;
        self.speed_continuous = m.speed_continuous;
        if !enabled {
            self.integral_force = 0.0;
        }
        self.limiter.update(self.gains.thermal, command);
        self.delayed_command = command;
        Some(out)
    }

    /// One controller sample. Every output is finite whatever the inputs: a non-finite input
    /// (or an overflow) trips the error state and never reaches the controller state.
    #[inline]
    pub fn step(&mut self, input: &DriveInputs) -> DriveOutputs {
        if !self.started {
            self.reset(input.position, 0.0, 0.0);
        }
        let p = self.params;
        let Measured {
            x,
            speed_act,
            speed_continuous,
        } = self.measure(input.position);
        let b = input.damping_constant;
        // One branch on the hot path; the reason is sorted out only when something is wrong.
        let inputs_ok = x.is_finite()
            & input.force_set.is_finite()
            & (b >= 0.0)
            & b.is_finite()
            & speed_act.is_finite()
            & (speed_act - speed_continuous).is_finite();
        if inputs_ok {
            self.position_prev = x;
            self.speed_filtered = speed_act;
            self.speed_continuous = speed_continuous;
            if libm::fabs(speed_act) > p.velocity_limit {
                self.trip(ErrorReason::VelocityLimit);
            }
        } else {
            let reason = if !x.is_finite() {
                ErrorReason::NonFinitePosition
            } else if !input.force_set.is_finite() {
                ErrorReason::NonFiniteSetPoint
            } else if !(b >= 0.0 && b.is_finite()) {
                ErrorReason::InvalidDampingConstant
            } else {
                ErrorReason::NonFiniteSpeed
            };
            self.trip(reason);
        }
        // Only finite values from here on.
        let speed_act = self.speed_filtered;
        let diff_speed = speed_act - self.speed_continuous;

        // Ramp of the force set point (MC_TorqueControl TorqueRamp); held at the output (0)
        // in the error state so that acknowledge ramps up from there.
        if !self.error {
            let max_change = p.force_ramp * p.sample_time;
            let change = input.force_set - self.force_set_ramped;
            if libm::fabs(change) <= max_change {
                self.force_set_ramped = input.force_set;
            } else {
                self.force_set_ramped += libm::copysign(max_change, change);
            }
        }

        // Speed controller, set point 0: F_d = B_L·diff_speed (+ I part). Moving away from the
        // mill roll (diff_speed > 0) adds pressing force: the damper opposes the motion.
        let limit = self.limiter.limit(&p, speed_act);
        let mut damping_force = 0.0;
        if input.damping_enabled != 0 && !self.error {
            let proportional = b * diff_speed;
            if self.gains.integral > 0.0 {
                self.integral_force =
                    self.integrate(proportional, self.gains.integral * proportional, limit);
            }
            damping_force = proportional + self.integral_force;
        } else {
            self.integral_force = 0.0;
        }

        let mut demanded = if self.error {
            0.0
        } else {
            self.force_set_ramped + damping_force
        };
        if !demanded.is_finite() {
            self.trip(ErrorReason::NonFiniteForce);
            demanded = 0.0;
            damping_force = 0.0;
        }
        let command = within(demanded, limit);
        let limited = libm::fabs(demanded) > limit;
        self.limiter.update(self.gains.thermal, command);

        let applied = if self.error {
            0.0
        } else if p.computation_delay != 0 {
            self.delayed_command
        } else {
            command
        };
        self.delayed_command = command;
        let in_force = !limited && !self.error && self.force_set_ramped == input.force_set;
        DriveOutputs {
            force_command: applied,
            speed_act,
            diff_speed,
            damping_force,
            force_set_ramped: self.force_set_ramped,
            limited: limited as u8,
            in_force: in_force as u8,
            error: self.error as u8,
            error_code: self.error_reason as u8,
        }
    }

    /// Anti-windup by clamping (conditional integration): the I part does not integrate
    /// further in the direction that drives the demand deeper into the force limit, and on
    /// its own it never exceeds the limit, so it cannot hold the output there.
    #[inline]
    fn integrate(&self, proportional: f64, increment: f64, limit: f64) -> f64 {
        let candidate = self.integral_force + increment;
        let demanded = self.force_set_ramped + proportional + candidate;
        let deeper =
            (demanded > limit && increment > 0.0) || (demanded < -limit && increment < 0.0);
        within(
            if deeper {
                self.integral_force
            } else {
                candidate
            },
            limit,
        )
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod state_machine_tests;

#[cfg(test)]
mod straight_path_tests;
