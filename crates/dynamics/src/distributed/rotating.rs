//! A surface profile turning with the wound roll (`distributed.profile.rotating`,
//! docs/distributed.md): the bump of the profile (its height along the width, a raised cosine
//! over `bump_width` at `bump_position`) times its shape around the circumference, a raised
//! cosine over `bump_arc_length` once per revolution: the shape of a `film_stack` excitation
//! of unit height, evaluated by that excitation (the wound roll's angle re-synchronised at
//! every sample, exact over hours of winding).
//!
//! The gap of node i gains h_i·φ(t) and its rate h_i·φ'(t). φ is not a fixed sine: a sample
//! in which the bump is in the nip goes to RK4 (`in_nip`), the others are stepped exactly
//! with φ = 0.

use core::f64::consts::PI;

use super::config::ProfileConfig;
use crate::config::{ExcitationConfig, Target};
use crate::excitation::Excitation;
use crate::winding::Winding;

#[derive(Clone, Debug)]
pub struct RotatingBump {
    /// φ(t): a film stack of height 1 (the shape around the circumference).
    shape: Excitation,
    /// h_i: the bump's height at each node (m).
    pub height: Vec<f64>,
    arc_length: f64,
    /// The wound roll's angle in [0, 2π) and its radius at the last sample.
    angle_sample: f64,
    radius_sample: f64,
}

impl RotatingBump {
    /// The turning bump of `profile` at the nodes `y` (m), or None if it does not turn.
    pub fn new(
        profile: &ProfileConfig,
        y: &[f64],
        sample_time: f64,
        plant_step: f64,
    ) -> Option<Self> {
        if !profile.rotating {
            return None;
        }
        let shape = ExcitationConfig::FilmStack {
            target: Target::Surface,
            height: 1.0,
            arc_length: profile.bump_arc_length,
            start: f64::NEG_INFINITY,
            stop: f64::INFINITY,
        };
        Some(RotatingBump {
            shape: Excitation::new(&shape, sample_time, plant_step),
            height: y.iter().map(|&y| profile.bump_at(y)).collect(),
            arc_length: profile.bump_arc_length,
            angle_sample: 0.0,
            radius_sample: 1.0,
        })
    }

    /// At every controller sample `sample`, instant t.
    pub fn on_sample(&mut self, t: f64, sample: u64, winding: &Winding) {
        self.shape.on_sample(t, sample, winding);
        self.angle_sample = winding.angle(t).rem_euclid(2.0 * PI);
        self.radius_sample = winding.radius(t);
    }

    /// φ and φ' (1/s) at t.
    #[inline]
    pub fn shape(&self, t: f64, winding: &Winding) -> (f64, f64) {
        self.shape.eval(t, winding)
    }

    /// Whether the bump is in the nip at some instant of the sample [t, t_next] from the last
    /// sample instant t: its arc from the nip at t inside the bump, or reaching the next
    /// revolution by t_next (a margin of 1e-6 of the advance for the round-off of the angle).
    pub fn in_nip(&self, t: f64, t_next: f64, winding: &Winding) -> bool {
        let arc = self.angle_sample * self.radius_sample;
        let advance = winding.speed * (t_next - t) * (1.0 + 1e-6) + 1e-9;
        arc < self.arc_length + 1e-9 || arc + advance >= 2.0 * PI * self.radius_sample
    }
}
