//! The winding process: radius, wound-roll mass and revolutions of the growing roll.
//! `R_W(t)^2 = R_core^2 + h·v·t/π` (one layer of thickness h per revolution), t on the
//! winding clock (t = 0 at the empty core).

use crate::config::WindingConfig;

#[derive(Clone, Debug)]
pub struct Winding {
    pub core_radius: f64,
    /// Growth rate of R² (m²/s): h·v/π.
    pub growth: f64,
    pub speed: f64,
    /// Mass per unit of R² (kg/m²): ρ·w·π.
    pub mass_per_r2: f64,
    /// If set, time is frozen at this instant (constant radius, mass and film stiffness).
    pub frozen_at: Option<f64>,
    /// Winding-clock seconds per simulated second (1: real time; the twin may accelerate the
    /// winding progress, `set_acceleration`), the simulated time it was set and the winding
    /// clock then, and the angle offset that keeps the roll angle continuous across it.
    acceleration: f64,
    accelerated_from: f64,
    clock_then: f64,
    angle_offset: f64,
}

impl Winding {
    pub fn new(c: &WindingConfig, start: f64) -> Self {
        Winding {
            core_radius: c.core_radius,
            growth: c.film_thickness * c.speed / core::f64::consts::PI,
            speed: c.speed,
            mass_per_r2: c.film_density * c.width * core::f64::consts::PI,
            frozen_at: if c.frozen { Some(start) } else { None },
            acceleration: 1.0,
            accelerated_from: 0.0,
            clock_then: 0.0,
            angle_offset: 0.0,
        }
    }

    /// The winding clock at simulated time t: t itself unless accelerated (then
    /// `clock_then + k·(t − accelerated_from)`; with k = 1 and both 0 the same bits as t).
    fn clock(&self, t: f64) -> f64 {
        self.frozen_at
            .unwrap_or(self.clock_then + self.acceleration * (t - self.accelerated_from))
            .max(0.0)
    }

    /// From simulated time `t` on, the winding progresses `k` times faster (radius, film
    /// mass and retreat speed follow the accelerated clock, continuous at t); the mill roll
    /// still turns at the web speed (angle rate v/R_W), so per-revolution excitations keep
    /// their frequency. No effect on a frozen winding.
    pub fn set_acceleration(&mut self, t: f64, k: f64) {
        let angle = self.angle(t);
        self.clock_then = self.clock(t);
        self.accelerated_from = t;
        self.acceleration = k;
        self.angle_offset = 0.0;
        self.angle_offset = angle - self.angle(t);
    }

    /// Winding-clock seconds per simulated second.
    pub fn acceleration(&self) -> f64 {
        self.acceleration
    }

    /// Wound-roll radius R_W (m).
    #[inline]
    pub fn radius(&self, t: f64) -> f64 {
        (self.core_radius * self.core_radius + self.growth * self.clock(t)).sqrt()
    }

    /// dR_W/dt (m/s): the slow retreat speed of the contact roll.
    #[inline]
    pub fn radius_rate(&self, t: f64) -> f64 {
        self.radius_rate_at(self.radius(t))
    }

    /// dR_W/dt (m/s) given the radius at t: h·v/(2π R), without a second square root.
    #[inline]
    pub fn radius_rate_at(&self, radius: f64) -> f64 {
        if self.frozen_at.is_some() {
            0.0
        } else {
            self.acceleration * self.growth / (2.0 * radius)
        }
    }

    /// Mass of the wound film (kg).
    pub fn film_mass(&self, t: f64) -> f64 {
        self.mass_per_r2 * self.growth * self.clock(t)
    }

    /// Mill-roll angle θ (rad) since the empty core: 2π per layer, θ = 2π(R − R_core)/h;
    /// frozen: θ = v·t/R.
    pub fn angle(&self, t: f64) -> f64 {
        match self.frozen_at {
            Some(_) => self.speed * t / self.radius(t),
            // One layer per revolution on the winding clock: dθ/dt = k·v/R, so θ/k turns at v/R.
            None if self.growth > 0.0 => {
                2.0 * self.speed * (self.radius(t) - self.core_radius)
                    / self.growth
                    / self.acceleration
                    + self.angle_offset
            }
            None => self.speed * t / self.core_radius,
        }
    }

    /// Revolution frequency v / (2π R_W) (Hz).
    pub fn revolution_frequency(&self, t: f64) -> f64 {
        self.speed / (2.0 * core::f64::consts::PI * self.radius(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> WindingConfig {
        WindingConfig {
            frozen: false,
            core_radius: 0.15,
            film_thickness: 14.8e-6,
            speed: 500.0 / 60.0,
            width: 10.0,
            film_density: 1390.0,
            final_diameter: None,
        }
    }

    #[test]
    fn radius_grows_one_thickness_per_revolution() {
        let w = Winding::new(&paper(), 0.0);
        let t = 3500.0;
        let revs = w.angle(t) / (2.0 * core::f64::consts::PI);
        assert!(((w.radius(t) - 0.15) / 14.8e-6 - revs).abs() < 1e-9);
        // dθ/dt = v / R
        let dt = 1e-3;
        let rate = (w.angle(t + dt) - w.angle(t - dt)) / (2.0 * dt);
        assert!((rate / (w.speed / w.radius(t)) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn film_mass_is_density_times_annulus_volume() {
        let w = Winding::new(&paper(), 0.0);
        let r = w.radius(3500.0);
        let expected = 1390.0 * 10.0 * core::f64::consts::PI * (r * r - 0.15 * 0.15);
        assert!((w.film_mass(3500.0) / expected - 1.0).abs() < 1e-12);
    }

    #[test]
    fn radius_rate_is_derivative_of_radius() {
        let w = Winding::new(&paper(), 0.0);
        let dt = 1e-2;
        let num = (w.radius(3500.0 + dt) - w.radius(3500.0 - dt)) / (2.0 * dt);
        assert!((num / w.radius_rate(3500.0) - 1.0).abs() < 1e-8);
    }

    #[test]
    fn an_accelerated_winding_grows_k_times_faster_and_the_roll_turns_at_web_speed() {
        let mut w = Winding::new(&paper(), 0.0);
        let plain = w.clone();
        let (t0, k) = (3500.0, 50.0);
        let (r0, angle0) = (w.radius(t0), w.angle(t0));
        w.set_acceleration(t0, k);
        assert_eq!(w.radius(t0), r0, "continuous at the switch");
        assert!((w.angle(t0) - angle0).abs() < 1e-9);
        // 2 s accelerated 50 times: the radius of 100 s of real winding.
        assert!((w.radius(t0 + 2.0) / plain.radius(t0 + 100.0) - 1.0).abs() < 1e-12);
        assert!((w.film_mass(t0 + 2.0) / plain.film_mass(t0 + 100.0) - 1.0).abs() < 1e-12);
        let dt = 1e-3;
        let t = t0 + 1.0;
        let rate = (w.angle(t + dt) - w.angle(t - dt)) / (2.0 * dt);
        assert!(
            (rate / (w.speed / w.radius(t)) - 1.0).abs() < 1e-6,
            "dθ/dt = v/R"
        );
        let num = (w.radius(t + dt) - w.radius(t - dt)) / (2.0 * dt);
        assert!(
            (num / w.radius_rate(t) - 1.0).abs() < 1e-8,
            "retreat speed k times"
        );
    }

    #[test]
    fn an_unaccelerated_winding_is_the_same_bits_as_before() {
        let w = Winding::new(&paper(), 0.0);
        for t in [0.0, 1e-3, 3500.0, 7199.999] {
            let hv = 14.8e-6 * (500.0 / 60.0) / core::f64::consts::PI;
            assert_eq!(w.radius(t), (0.15f64 * 0.15 + hv * t).sqrt());
        }
    }

    #[test]
    fn frozen_winding_keeps_radius_and_mass() {
        let mut c = paper();
        c.frozen = true;
        let w = Winding::new(&c, 3500.0);
        assert_eq!(w.radius(3600.0), w.radius(3500.0));
        assert_eq!(w.film_mass(0.0), w.film_mass(3500.0));
        assert_eq!(w.radius_rate(3500.0), 0.0);
    }
}
