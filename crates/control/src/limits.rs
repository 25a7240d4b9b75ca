//! Force limits of one linear drive: peak limit, and the continuous (thermal) limit with the
//! near-standstill derating of permanent-magnet linear motors held energised (DESIGN.md §2).

use crate::DriveParams;

/// Mean-square force estimate compared with the continuous limit.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceLimiter {
    mean_square_force: f64,
}

impl Default for ForceLimiter {
    fn default() -> Self {
        Self::new()
    }
}

impl ForceLimiter {
    pub const fn new() -> Self {
        ForceLimiter {
            mean_square_force: 0.0,
        }
    }

    /// Steady state at a constant force.
    pub fn reset(&mut self, force: f64) {
        self.mean_square_force = square(force);
    }

    /// The continuous force available at this speed (N).
    pub fn continuous_limit(p: &DriveParams, speed: f64) -> f64 {
        if libm::fabs(speed) < p.standstill_speed {
            p.continuous_force * p.standstill_derating
        } else {
            p.continuous_force
        }
    }

    /// The mean-square force below which `limit` is the peak force at any speed: the
    /// smaller finite `continuous²` of `continuous_limit`'s two values (the same products),
    /// inf when neither is finite.
    pub(crate) fn unlimited_mean_square(p: &DriveParams) -> f64 {
        let square_if_finite = |c: f64| if c.is_finite() { c * c } else { f64::INFINITY };
        let moving = p.continuous_force;
        let standstill = p.continuous_force * p.standstill_derating;
        square_if_finite(moving).min(square_if_finite(standstill))
    }

    /// The mean-square force estimate (N²).
    pub(crate) fn mean_square(&self) -> f64 {
        self.mean_square_force
    }

    /// Force magnitude allowed this sample (N): the peak force, unless the RMS force has
    /// reached the continuous limit, then the continuous limit.
    pub fn limit(&self, p: &DriveParams, speed: f64) -> f64 {
        let continuous = Self::continuous_limit(p, speed);
        if continuous.is_finite() && self.mean_square_force >= continuous * continuous {
            p.peak_force.min(continuous)
        } else {
            p.peak_force
        }
    }

    /// Update the mean-square estimate with the force commanded this sample.
    /// `gain` = `first_order_gain(T, thermal_time_constant)`.
    pub fn update(&mut self, gain: f64, force: f64) {
        let g = gain;
        self.mean_square_force += g * (square(force) - self.mean_square_force);
    }
}

/// F², saturating at `f64::MAX` so that the estimate stays finite for any finite force
/// (an infinite square would turn the next update into inf − inf = NaN).
fn square(force: f64) -> f64 {
    (force * force).min(f64::MAX)
}
