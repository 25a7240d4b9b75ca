//! Parameters of one drive controller and their validation: every value is checked once, at
//! `DriveController::new` and `set_params`, so the 8 kHz step needs no range checks.

use core::fmt;

/// Parameters of one drive controller. SI units. An "ideal" value switches each element off.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Controller sample time T (s), in (0, inf) with 1/T finite.
    pub sample_time: f64,
    /// Encoder resolution (m), [0, inf); 0 = ideal (no quantisation).
    pub encoder_resolution: f64,
    /// Time constant of the first-order speed filter (s), [0, inf); 0 = ideal (raw difference).
    pub speed_filter_time_constant: f64,
    /// Time constant of the low-pass estimate of the continuous (retreat) speed (s), [0, inf);
    /// 0 = no suppression (diff_speed = speed_act).
    pub suppression_time_constant: f64,
    /// Integral time of the speed controller (s), [0, inf) with T/T_i finite; 0 = P only.
    pub integral_time: f64,
    /// Ramp rate of the force set point (N/s), (0, inf]; infinite = step.
    pub force_ramp: f64,
    /// Peak force limit of this drive (N), (0, inf]; infinite = ideal.
    pub peak_force: f64,
    /// Continuous (thermal) force limit of this drive (N), (0, inf]; infinite = ideal.
    pub continuous_force: f64,
    /// Time constant of the mean-square force estimate for the continuous limit (s), (0, inf].
    pub thermal_time_constant: f64,
    /// Fraction of the continuous force available near standstill (PM linear motors held
    /// energised at standstill), (0, 1]; 1 = ideal.
    pub standstill_derating: f64,
    /// Below this |speed_act| (m/s) the standstill derating applies, [0, inf).
    pub standstill_speed: f64,
    /// Speed magnitude (m/s) above which the drive trips into its error state, (0, inf];
    /// infinite = off.
    pub velocity_limit: f64,
    /// 1 = the command computed at sample k is applied at sample k+1 (computation delay); {0, 1}.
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

    /// Check every parameter against its range (NaN is outside every range); the first one
    /// outside is named in the error.
    pub fn validate(&self) -> Result<(), ParamError> {
        use ParamError::*;
        let finite_non_negative = |v: f64| v >= 0.0 && v.is_finite();
        let positive_or_inf = |v: f64| v > 0.0; // false for NaN
        let t = self.sample_time;
        let checks = [
            (
                t > 0.0 && t.is_finite() && (1.0 / t).is_finite(),
                SampleTime,
            ),
            (
                finite_non_negative(self.encoder_resolution),
                EncoderResolution,
            ),
            (
                finite_non_negative(self.speed_filter_time_constant),
                SpeedFilterTimeConstant,
            ),
            (
                finite_non_negative(self.suppression_time_constant),
                SuppressionTimeConstant,
            ),
            (
                // T/T_i is the integration gain: it must not overflow.
                finite_non_negative(self.integral_time)
                    && (self.integral_time == 0.0 || (t / self.integral_time).is_finite()),
                IntegralTime,
            ),
            (positive_or_inf(self.force_ramp), ForceRamp),
            (positive_or_inf(self.peak_force), PeakForce),
            (positive_or_inf(self.continuous_force), ContinuousForce),
            (
                positive_or_inf(self.thermal_time_constant),
                ThermalTimeConstant,
            ),
            (
                self.standstill_derating > 0.0 && self.standstill_derating <= 1.0,
                StandstillDerating,
            ),
            (finite_non_negative(self.standstill_speed), StandstillSpeed),
            (positive_or_inf(self.velocity_limit), VelocityLimit),
            (self.computation_delay <= 1, ComputationDelay),
        ];
        match checks.iter().find(|(ok, _)| !ok) {
            Some(&(_, error)) => Err(error),
            None => Ok(()),
        }
    }
}

/// The parameter outside its allowed range. The discriminant is the C ABI's error code
/// (`CR_ERR_*` in `contactroll_control.h`).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamError {
    SampleTime = -10,
    EncoderResolution = -11,
    SpeedFilterTimeConstant = -12,
    SuppressionTimeConstant = -13,
    IntegralTime = -14,
    ForceRamp = -15,
    PeakForce = -16,
    ContinuousForce = -17,
    ThermalTimeConstant = -18,
    StandstillDerating = -19,
    StandstillSpeed = -20,
    VelocityLimit = -21,
    ComputationDelay = -22,
}

impl ParamError {
    /// Error code of the C ABI.
    pub const fn code(self) -> i32 {
        self as i32
    }

    /// Name of the parameter (the field of `DriveParams`).
    pub const fn name(self) -> &'static str {
        use ParamError::*;
        match self {
            SampleTime => "sample_time",
            EncoderResolution => "encoder_resolution",
            SpeedFilterTimeConstant => "speed_filter_time_constant",
            SuppressionTimeConstant => "suppression_time_constant",
            IntegralTime => "integral_time",
            ForceRamp => "force_ramp",
            PeakForce => "peak_force",
            ContinuousForce => "continuous_force",
            ThermalTimeConstant => "thermal_time_constant",
            StandstillDerating => "standstill_derating",
            StandstillSpeed => "standstill_speed",
            VelocityLimit => "velocity_limit",
            ComputationDelay => "computation_delay",
        }
    }

    /// The value of this parameter in `p`.
    pub fn value(self, p: &DriveParams) -> f64 {
        use ParamError::*;
        match self {
            SampleTime => p.sample_time,
            EncoderResolution => p.encoder_resolution,
            SpeedFilterTimeConstant => p.speed_filter_time_constant,
            SuppressionTimeConstant => p.suppression_time_constant,
            IntegralTime => p.integral_time,
            ForceRamp => p.force_ramp,
            PeakForce => p.peak_force,
            ContinuousForce => p.continuous_force,
            ThermalTimeConstant => p.thermal_time_constant,
            StandstillDerating => p.standstill_derating,
            StandstillSpeed => p.standstill_speed,
            VelocityLimit => p.velocity_limit,
            ComputationDelay => p.computation_delay as f64,
        }
    }

    /// The allowed range, with its unit.
    pub const fn allowed(self) -> &'static str {
        use ParamError::*;
        match self {
            SampleTime => "(0, inf) s with 1/T finite",
            EncoderResolution => "[0, inf) m",
            SpeedFilterTimeConstant | SuppressionTimeConstant => "[0, inf) s",
            IntegralTime => "[0, inf) s with sample_time/integral_time finite",
            ForceRamp => "(0, inf] N/s",
            PeakForce | ContinuousForce => "(0, inf] N",
            ThermalTimeConstant => "(0, inf] s",
            StandstillDerating => "(0, 1]",
            StandstillSpeed => "[0, inf) m/s",
            VelocityLimit => "(0, inf] m/s",
            ComputationDelay => "{0, 1}",
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "drive controller parameter {} is outside the allowed range {}",
            self.name(),
            self.allowed()
        )
    }
}
