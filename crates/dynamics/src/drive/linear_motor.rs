//! The linear motor (the paper's drive): an ideal force source behind a first-order current
//! loop, with optional cogging/ripple force. Its force states are `f_1, f_2` (state 8, 9); it
//! has no moving mass of its own (the primary is part of the slider mass M_S).

use crate::config::DriveConfig;
use crate::lumped::{F1, XP, XS};

#[derive(Clone, Debug)]
pub struct LinearMotor {
    /// Current-loop corner (rad/s); 0 = ideal: the force state is the command itself
    /// (set at each sample) and has zero rate.
    pub current_loop_rate: f64,
    pub force_ripple: f64,
    pub ripple_period: f64,
}

impl LinearMotor {
    pub fn new(d: &DriveConfig) -> Self {
        let bandwidth = d.current_loop_bandwidth;
        LinearMotor {
            current_loop_rate: if bandwidth.is_finite() {
                2.0 * core::f64::consts::PI * bandwidth
            } else {
                0.0
            },
            force_ripple: d.force_ripple,
            ripple_period: d.ripple_period,
        }
    }

    pub fn ideal_current_loop(&self) -> bool {
        self.current_loop_rate == 0.0
    }

    /// Total motor force (N) acting on the slider toward the mill roll, ripple included.
    #[inline]
    pub fn force(&self, y: &[f64]) -> f64 {
        // The force states hold the commands themselves with an ideal current loop (set at
        // each sample, zero rate), and stay 0 for a missing second drive.
        let total = y[F1] + y[F1 + 1];
        if self.force_ripple > 0.0 {
            let x_act = y[XS] - y[XP];
            let phase = 2.0 * core::f64::consts::PI * x_act / self.ripple_period;
            total * (1.0 + self.force_ripple * phase.sin())
        } else {
            total
        }
    }

    /// Rates of the force states: the first-order current loop toward the held commands;
    /// rate 0 when ideal (the state is the command).
    #[inline]
    pub fn force_rates(&self, command: &[f64; 2], y: &[f64]) -> [f64; 2] {
        let w = self.current_loop_rate;
        [w * (command[0] - y[F1]), w * (command[1] - y[F1 + 1])]
    }
}
