//! The spindle drive with spring package: a motor-driven screw spindle, position-controlled
//! (its extension follows the commanded one with a first-order lag), moves the nut; the nut
//! (the drive's moving mass, with guide friction) compresses a pre-stressed spring package
//! that presses the slider. The nip force is made by the spring travel:
//! `F = F_0 + c_F·s` for a compression s ≥ 0 beyond the pre-stress F_0; below it the package
//! rests on its cage (stiff, the contact stiffness) and it never pulls. The nut's play
//! (between spindle thread and nut) is preloaded by the spring package alone.

use crate::config::DriveConfig;

#[derive(Clone, Copy, Debug)]
pub struct SpindleSpring {
    pub spring_rate: f64,
    pub prestress: f64,
    /// Stiffness (N/m) of the package's cage below the pre-stress.
    pub cage_stiffness: f64,
    /// Time constant (s) of the spindle's position loop, and its inverse.
    pub time_constant: f64,
    pub rate: f64,
}

impl SpindleSpring {
    pub fn new(d: &DriveConfig) -> Self {
        SpindleSpring {
            spring_rate: d.spring_rate,
            prestress: d.spring_prestress,
            cage_stiffness: d.contact_stiffness,
            time_constant: d.spindle_time_constant,
            rate: 1.0 / d.spindle_time_constant,
        }
    }

    /// Force (N) of the package at compression `s` (m, 0 where the pre-stress is reached).
    #[inline]
    pub fn package_force(&self, s: f64) -> f64 {
        if s >= 0.0 {
            self.prestress + self.spring_rate * s
        } else {
            (self.prestress + self.cage_stiffness * s).max(0.0)
        }
    }

    /// Compression (m) at which the package presses with `force` (N, ≥ 0).
    pub fn compression_for(&self, force: f64) -> f64 {
        if force >= self.prestress {
            (force - self.prestress) / self.spring_rate
        } else {
            (force - self.prestress) / self.cage_stiffness
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_force_is_rate_times_compression_plus_prestress_and_never_pulls() {
        let s = SpindleSpring {
            spring_rate: 2e5,
            prestress: 1000.0,
            cage_stiffness: 1e8,
            time_constant: 0.02,
            rate: 50.0,
        };
        assert_eq!(s.package_force(2.5e-3), 1000.0 + 2e5 * 2.5e-3);
        assert_eq!(s.package_force(-1.0), 0.0);
        for f in [0.0, 500.0, 1000.0, 1500.0] {
            assert!((s.package_force(s.compression_for(f)) - f).abs() < 1e-9);
        }
    }
}
