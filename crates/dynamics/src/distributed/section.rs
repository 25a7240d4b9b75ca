//! Cross-sections of a roll along its width: per segment a hollow circular section
//! (outer/inner radius, Young's modulus, density), EI = E·π/4·(r_o⁴ − r_i⁴),
//! μ = ρ·π·(r_o² − r_i²) plus any added mass per length (covers, journals, inner parts).

use serde::Deserialize;

use super::beam::Beam;

fn steel_modulus() -> f64 {
    2.1e11
}
fn steel_density() -> f64 {
    7850.0
}

/// One segment [start, end] (m from the tending side, y = 0) of a roll's section.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub start: f64,
    pub end: f64,
    pub outer_radius: f64,
    #[serde(default)]
    pub inner_radius: f64,
    #[serde(default = "steel_modulus")]
    pub youngs_modulus: f64,
    #[serde(default = "steel_density")]
    pub density: f64,
    /// Mass per length (kg/m) beyond the tube's own.
    #[serde(default)]
    pub added_mass_per_length: f64,
}

impl Segment {
    /// Bending stiffness EI (N·m²).
    pub fn bending_stiffness(&self) -> f64 {
        let (ro, ri) = (self.outer_radius, self.inner_radius);
        self.youngs_modulus * core::f64::consts::PI / 4.0 * (ro.powi(4) - ri.powi(4))
    }

    /// Mass per length μ (kg/m).
    pub fn mass_per_length(&self) -> f64 {
        let (ro, ri) = (self.outer_radius, self.inner_radius);
        self.density * core::f64::consts::PI * (ro * ro - ri * ri) + self.added_mass_per_length
    }

    fn holds(&self, y: f64) -> bool {
        y >= self.start && y <= self.end
    }
}

/// A beam over [0, length] on `nodes` nodes, each element with the section of the first
/// segment holding its middle, or the middle (m) of the first element no segment holds.
pub fn beam_of(segments: &[Segment], length: f64, nodes: usize) -> Result<Beam, f64> {
    let l = length / (nodes - 1) as f64;
    let mut ei = Vec::with_capacity(nodes - 1);
    let mut mu = Vec::with_capacity(nodes - 1);
    for e in 0..nodes - 1 {
        let middle = (e as f64 + 0.5) * l;
        let s = segments.iter().find(|s| s.holds(middle)).ok_or(middle)?;
        ei.push(s.bending_stiffness());
        mu.push(s.mass_per_length());
    }
    Ok(Beam {
        length,
        nodes,
        bending_stiffness: ei,
        mass_per_length: mu,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hollow_section_has_the_tube_formulas() {
        let s = Segment {
            start: 0.0,
            end: 1.0,
            outer_radius: 0.2,
            inner_radius: 0.18,
            youngs_modulus: 2.1e11,
            density: 7850.0,
            added_mass_per_length: 5.0,
        };
        let pi = core::f64::consts::PI;
        let i = pi / 4.0 * (0.2f64.powi(4) - 0.18f64.powi(4));
        assert!((s.bending_stiffness() - 2.1e11 * i).abs() < 1e-3);
        let mu = 7850.0 * pi * (0.04 - 0.0324) + 5.0;
        assert!((s.mass_per_length() - mu).abs() < 1e-9);
    }

    #[test]
    fn elements_take_the_section_of_their_segment_and_gaps_are_found() {
        let seg = |a: f64, b: f64, ro: f64| Segment {
            start: a,
            end: b,
            outer_radius: ro,
            inner_radius: 0.0,
            youngs_modulus: 2.1e11,
            density: 7850.0,
            added_mass_per_length: 0.0,
        };
        let beam = beam_of(&[seg(0.0, 5.0, 0.1), seg(5.0, 10.0, 0.2)], 10.0, 11).unwrap();
        assert!(beam.bending_stiffness[4] < beam.bending_stiffness[5]);
        assert_eq!(
            beam_of(&[seg(0.0, 4.0, 0.1), seg(5.0, 10.0, 0.2)], 10.0, 11).unwrap_err(),
            4.5
        );
    }
}
