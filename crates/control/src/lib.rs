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
#![no_std]

pub mod ffi;
mod filter;
mod limits;

pub use filter::{first_order_gain, quantise};
pub use limits::ForceLimiter;

/// Parameters of one drive controller. SI units. An "ideal" value switches each element off.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Controller sample time T (s), > 0.
    pub sample_time: f64,
    /// Encoder resolution (m); 0 = ideal (no quantisation).
    pub encoder_resolution: f64,
    /// Time constant of the first-order speed filter (s); 0 = ideal (raw difference).
    pub speed_filter_time_constant: f64,
    /// Time constant of the low-pass estimate of the continuous (retreat) speed (s);
    /// 0 = no suppression (diff_speed = speed_act).
    pub suppression_time_constant: f64,
    /// Integral time of the speed controller (s); 0 = P only.
    pub integral_time: f64,
    /// Ramp rate of the force set point (N/s); infinite = step.
    pub force_ramp: f64,
    /// Peak force limit of this drive (N); infinite = ideal.
    pub peak_force: f64,
    /// Continuous (thermal) force limit of this drive (N); infinite = ideal.
    pub continuous_force: f64,
    /// Time constant of the mean-square force estimate for the continuous limit (s).
    pub thermal_time_constant: f64,
    /// Fraction of the continuous force available near standstill (PM linear motors held
    /// energised at standstill), 1 = ideal.
    pub standstill_derating: f64,
    /// Below this |speed_act| (m/s) the standstill derating applies.
    pub standstill_speed: f64,
    /// Speed magnitude (m/s) above which the drive trips into its error state; infinite = off.
    pub velocity_limit: f64,
    /// 1 = the command computed at sample k is applied at sample k+1 (computation delay).
    pub computation_delay: u8,
}

impl DriveParams {
    /// Parameters with every non-ideal element switched off.
    pub const fn ideal(sample_time: f64) -> Self {
        DriveParams {
            sample_time,
            encoder_resolution: 0.0,
            speed_filter_time_constant: 0.0,
            suppression_time_constant: 0.0,
            integral_time: 0.0,
            force_ramp: f64::INFINITY,
            peak_force: f64::INFINITY,
            continuous_force: f64::INFINITY,
            thermal_time_constant: 30.0,
            standstill_derating: 1.0,
            standstill_speed: 0.0,
            velocity_limit: f64::INFINITY,
            computation_delay: 0,
        }
    }
}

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
    started: bool,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
struct Gains {
    speed_filter: f64,
    suppression: f64,
    thermal: f64,
    inverse_sample_time: f64,
}

impl Gains {
    fn new(p: &DriveParams) -> Self {
        Gains {
            speed_filter: first_order_gain(p.sample_time, p.speed_filter_time_constant),
            suppression: first_order_gain(p.sample_time, p.suppression_time_constant),
            thermal: first_order_gain(p.sample_time, p.thermal_time_constant),
            inverse_sample_time: 1.0 / p.sample_time,
        }
    }
}

impl DriveController {
    pub fn new(params: DriveParams) -> Self {
        DriveController {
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
            started: false,
        }
    }

    /// Start in a steady state: at `position`, moving with the continuous speed `speed`
    /// (the retreat of the growing roll), pressing with `force` (N).
    pub fn reset(&mut self, position: f64, speed: f64, force: f64) {
        self.position_prev = quantise(position, self.params.encoder_resolution);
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
        self.error = false;
        self.started = true;
    }

    pub fn params(&self) -> &DriveParams {
        &self.params
    }

    /// Replace the parameters (e.g. a new sample time), keeping the state.
    pub fn set_params(&mut self, params: DriveParams) {
        self.gains = Gains::new(&params);
        self.params = params;
    }

    /// Leave the error state.
    pub fn acknowledge(&mut self) {
        self.error = false;
        self.integral_force = 0.0;
    }

    /// One controller sample.
    #[inline]
    pub fn step(&mut self, input: &DriveInputs) -> DriveOutputs {
        if !self.started {
            self.reset(input.position, 0.0, 0.0);
        }
        let p = self.params;
        let t = p.sample_time;
        let x = quantise(input.position, p.encoder_resolution);
        let speed_raw = (x - self.position_prev) * self.gains.inverse_sample_time;
        self.position_prev = x;
        self.speed_filtered += self.gains.speed_filter * (speed_raw - self.speed_filtered);
        let speed_act = self.speed_filtered;

        // Suppression of the continuous part: diff_speed = speed_act − LP(speed_act).
        let diff_speed = if p.suppression_time_constant > 0.0 {
            self.speed_continuous += self.gains.suppression * (speed_act - self.speed_continuous);
            speed_act - self.speed_continuous
        } else {
            speed_act
        };

        if libm::fabs(speed_act) > p.velocity_limit {
            self.error = true;
        }

        // Ramp of the force set point (MC_TorqueControl TorqueRamp).
        let max_change = p.force_ramp * t;
        let change = input.force_set - self.force_set_ramped;
        self.force_set_ramped += change.clamp(-max_change, max_change);

        // Speed controller, set point 0: F_d = B_L·diff_speed (+ I part). Moving away from the
        // mill roll (diff_speed > 0) adds pressing force: the damper opposes the motion.
        let enabled = input.damping_enabled != 0 && !self.error;
        let mut damping_force = 0.0;
        if enabled {
            damping_force = input.damping_constant * diff_speed;
            if p.integral_time > 0.0 {
                self.integral_force += input.damping_constant * diff_speed * t / p.integral_time;
                damping_force += self.integral_force;
            }
        } else {
            self.integral_force = 0.0;
        }

        let demanded = if self.error {
            0.0
        } else {
            self.force_set_ramped + damping_force
        };
        let limit = self.limiter.limit(&p, speed_act);
        let command = demanded.clamp(-limit, limit);
        let limited = command != demanded;
        if limited && p.integral_time > 0.0 {
            // Anti-windup: keep the integral where the limit leaves it.
            self.integral_force -= demanded - command;
        }
        self.limiter.update(self.gains.thermal, command);

        let applied = if p.computation_delay != 0 {
            let previous = self.delayed_command;
            self.delayed_command = command;
            previous
        } else {
            command
        };
        let in_force = !limited
            && !self.error
            && libm::fabs(self.force_set_ramped - input.force_set)
                <= 1e-9 * libm::fabs(input.force_set).max(1.0);
        DriveOutputs {
            force_command: applied,
            speed_act,
            diff_speed,
            damping_force,
            force_set_ramped: self.force_set_ramped,
            limited: limited as u8,
            in_force: in_force as u8,
            error: self.error as u8,
        }
    }
}

#[cfg(test)]
mod tests;
