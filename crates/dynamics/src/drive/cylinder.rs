//! A double-acting cylinder with two chambers (A: the pressing side, bore area; B: the rod
//! side, annulus), the piston between the frame (cylinder body) and the drive's moving mass.
//! Chamber A is fed from a pressure source with its own first-order lag (a pneumatic pressure
//! regulator, a proportional pressure valve) through a port of linear conductance G; chamber
//! B is held at the back pressure through the same kind of port.
//!
//! Chamber law (mass balance with a compliance κ of the medium): `dp/dt = κ/V·(Q − dV/dt)`,
//! κ = n·p for air (polytropic, n = 1 isothermal … 1.4 adiabatic) and κ = β for oil (bulk
//! modulus). For small motion with the ports closed this is a spring `κ·A²/V` per chamber:
//! `n·p·A²/V` for air.
//!
//! `e` is the piston's extension toward the mill roll from the unloaded configuration, so
//! V_A = V_A0 + A_A·(s0 + e), V_B = V_B0 + A_B·(L − s0 − e), s0 the stroke position.

use crate::config::DriveConfig;

/// Ambient pressure (Pa): the rod's outer face and the gauge of the piston force.
pub const AMBIENT: f64 = 101_325.0;
/// Smallest chamber volume (m³) the law divides by: a piston driven onto its end stop would
/// otherwise make the pressure rate unbounded; no real stroke gets near (cylinders end at
/// their dead volumes, validated > 0).
const MIN_VOLUME: f64 = 1e-9;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Medium {
    /// Air: κ = n·p.
    Air { polytropic_index: f64 },
    /// Oil: κ = β.
    Oil { bulk_modulus: f64 },
}

#[derive(Clone, Copy, Debug)]
pub struct Cylinder {
    pub medium: Medium,
    pub area_a: f64,
    pub area_b: f64,
    /// Chamber volumes (m³) in the unloaded configuration (e = 0).
    pub volume_a: f64,
    pub volume_b: f64,
    /// Port conductance (m³/(s·Pa)) between the source and each chamber.
    pub conductance: f64,
    /// Time constant (s) of the source's pressure toward its command, and its inverse.
    pub time_constant: f64,
    pub rate: f64,
    /// Internal leakage A → B (m³/(s·Pa)).
    pub leakage: f64,
    /// Damping (N·s/m) against the piston's relative speed: a damper cylinder with an
    /// orifice (pneumatic) or the throttled cylinder ports (hydraulic); 0 = none.
    pub damping: f64,
    /// Pressure (Pa, absolute) chamber B is held at.
    pub back_pressure: f64,
}

/// Pressure rates of the chambers and the source (Pa/s).
#[derive(Clone, Copy, Debug)]
pub struct ChamberRates {
    pub a: f64,
    pub b: f64,
    pub source: f64,
}

impl Cylinder {
    pub fn new(d: &DriveConfig, medium: Medium, conductance: f64, time_constant: f64) -> Self {
        let area_a = 0.25 * core::f64::consts::PI * d.bore * d.bore;
        let area_b = area_a - 0.25 * core::f64::consts::PI * d.rod * d.rod;
        Cylinder {
            medium,
            area_a,
            area_b,
            volume_a: d.dead_volume_a + area_a * d.stroke_position,
            volume_b: d.dead_volume_b + area_b * (d.stroke - d.stroke_position),
            conductance,
            time_constant,
            rate: 1.0 / time_constant,
            leakage: d.leakage,
            damping: 0.0,
            back_pressure: d.back_pressure,
        }
    }

    /// κ (Pa) of the medium at pressure p.
    #[inline]
    pub fn compliance(&self, p: f64) -> f64 {
        match self.medium {
            Medium::Air { polytropic_index } => polytropic_index * p.max(0.0),
            Medium::Oil { bulk_modulus } => bulk_modulus,
        }
    }

    /// Piston force (N) toward the mill roll from the chamber pressures (gauge: the rod's face
    /// is at ambient).
    #[inline]
    pub fn piston_force(&self, p_a: f64, p_b: f64) -> f64 {
        (p_a - AMBIENT) * self.area_a - (p_b - AMBIENT) * self.area_b
    }

    /// Chamber-A pressure (Pa) that presses with `force` (N) with B at the back pressure.
    pub fn pressure_for(&self, force: f64) -> f64 {
        AMBIENT + (force + (self.back_pressure - AMBIENT) * self.area_b) / self.area_a
    }

    pub fn chamber_volumes(&self, e: f64) -> (f64, f64) {
        (
            (self.volume_a + self.area_a * e).max(MIN_VOLUME),
            (self.volume_b - self.area_b * e).max(MIN_VOLUME),
        )
    }

    /// Small-motion stiffness (N/m) of the closed chambers at extension e: Σ κ·A²/V.
    pub fn stiffness(&self, e: f64, p_a: f64, p_b: f64) -> f64 {
        let (va, vb) = self.chamber_volumes(e);
        self.compliance(p_a) * self.area_a * self.area_a / va
            + self.compliance(p_b) * self.area_b * self.area_b / vb
    }

    /// Rates at extension `e` (m) and its rate (m/s), pressures p_a, p_b and source pressure
    /// p_s (Pa), the source commanded to `p_command` (Pa).
    #[inline]
    pub fn rates(
        &self,
        e: f64,
        e_rate: f64,
        [p_a, p_b, p_s]: [f64; 3],
        p_command: f64,
    ) -> ChamberRates {
        let (va, vb) = self.chamber_volumes(e);
        // One division for both chambers: 1/V_A = V_B/(V_A·V_B) (a division costs as much as
        // the rest of the chamber law).
        let inv = 1.0 / (va * vb);
        let leak = self.leakage * (p_a - p_b);
        let q_a = self.conductance * (p_s - p_a) - leak;
        let q_b = self.conductance * (self.back_pressure - p_b) + leak;
        ChamberRates {
            a: self.compliance(p_a) * (vb * inv) * (q_a - self.area_a * e_rate),
            b: self.compliance(p_b) * (va * inv) * (q_b + self.area_b * e_rate),
            source: (p_command - p_s) * self.rate,
        }
    }

    /// Fastest rate (rad/s) of the chamber and source dynamics up to pressure `p_max`.
    pub fn rate_bound(&self, p_max: f64) -> f64 {
        let (va, vb) = self.chamber_volumes(0.0);
        let k = self.compliance(p_max);
        let fill = k * (self.conductance + self.leakage) / va.min(vb);
        fill.max(1.0 / self.time_constant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn air(n: f64) -> Cylinder {
        Cylinder {
            medium: Medium::Air {
                polytropic_index: n,
            },
            area_a: 7.85e-3,
            area_b: 7.36e-3,
            volume_a: 4.4e-4,
            volume_b: 4.2e-4,
            conductance: 0.0,
            time_constant: 0.05,
            rate: 20.0,
            leakage: 0.0,
            damping: 0.0,
            back_pressure: AMBIENT,
        }
    }

    /// Pressure of a closed chamber after moving the piston by `de` from the unloaded
    /// configuration: the chamber law integrated in small steps (RK4 in e).
    fn closed_chamber_force_change(c: &Cylinder, p0: [f64; 2], de: f64) -> f64 {
        let n = 2000;
        let h = de / n as f64;
        let (mut e, mut p) = (0.0, p0);
        let f = |e: f64, p: [f64; 2]| {
            // dp/de = (dp/dt)/(de/dt) at unit speed.
            let r = c.rates(e, 1.0, [p[0], p[1], p[0]], p[0]);
            [r.a, r.b]
        };
        for _ in 0..n {
            let k1 = f(e, p);
            let k2 = f(
                e + h / 2.0,
                [p[0] + h / 2.0 * k1[0], p[1] + h / 2.0 * k1[1]],
            );
            let k3 = f(
                e + h / 2.0,
                [p[0] + h / 2.0 * k2[0], p[1] + h / 2.0 * k2[1]],
            );
            let k4 = f(e + h, [p[0] + h * k3[0], p[1] + h * k3[1]]);
            for i in 0..2 {
                p[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            e += h;
        }
        c.piston_force(p[0], p[1]) - c.piston_force(p0[0], p0[1])
    }

    #[test]
    fn air_stiffness_for_small_motion_is_n_p_a2_over_v_within_one_percent() {
        for (n, p_a) in [(1.0, 3e5), (1.4, 6e5), (1.2, 1.5e5)] {
            let c = air(n);
            let p = [p_a, AMBIENT];
            let de = 1e-5; // 10 µm, 2e-4 of the chamber length
            let measured = -closed_chamber_force_change(&c, p, de) / de;
            let closed_form = n * p_a * c.area_a * c.area_a / c.volume_a
                + n * AMBIENT * c.area_b * c.area_b / c.volume_b;
            let err = (measured - closed_form).abs() / closed_form;
            assert!(
                err < 0.01,
                "n {n}, p {p_a}: {measured} vs {closed_form} N/m"
            );
            assert!((c.stiffness(0.0, p_a, AMBIENT) - closed_form).abs() < 1e-9 * closed_form);
        }
    }

    #[test]
    fn oil_stiffness_for_small_motion_is_beta_a2_over_v() {
        let mut c = air(1.0);
        c.medium = Medium::Oil {
            bulk_modulus: 1.2e9,
        };
        let de = 1e-7;
        let measured = -closed_chamber_force_change(&c, [2e6, AMBIENT], de) / de;
        let closed_form = 1.2e9 * (c.area_a.powi(2) / c.volume_a + c.area_b.powi(2) / c.volume_b);
        assert!((measured - closed_form).abs() < 0.01 * closed_form);
    }
}
