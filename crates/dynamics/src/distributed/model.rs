//! The distributed winder (paper Fig. 4/5): contact roll and mill roll as beams along the
//! width, the contact line between them node by node, bearings, two sliders, two drives and
//! two C-frames (tending side at y = 0, drive side at y = width). Assembled as full FE
//! matrices M, C, K; the contact line and the drives are added by who uses them (statics,
//! reduction, simulation), because the set of closed nodes changes.
//!
//! Degrees of freedom: the contact roll's beam (w, θ per node), the mill roll's beam, the
//! inner shaft's beam if the contact roll is a shell on a shaft, then slider tending, slider
//! drive, frame tending, frame drive (z, m). Displacements from the unloaded configuration at
//! which the rolls just touch (the profile's deviations aside), as in the lumped model.

use super::beam::{tributary_widths, Beam, DOF_PER_NODE};
use super::config::{Coupling, DistributedConfig};
use super::linalg::{generalized_eigen, Square};
use super::section::beam_of;
use crate::config::Config;
use crate::error::CoreError;
use crate::lut::Table;
use crate::winding::Winding;

/// Tending side (y = 0) and drive side (y = width).
pub const SIDES: [&str; 2] = ["tending", "drive"];

#[derive(Clone, Debug)]
pub struct Winder {
    pub width: f64,
    pub nodes: usize,
    /// Node positions y (m), shared by both rolls.
    pub y: Vec<f64>,
    pub contact_roll: Beam,
    pub mill_roll: Beam,
    pub shaft: Option<Beam>,
    /// DOF offsets of the contact roll's, the mill roll's and the shaft's beams.
    pub contact_at: usize,
    pub mill_at: usize,
    pub shaft_at: Option<usize>,
    pub slider: [usize; 2],
    pub frame: [usize; 2],
    pub dofs: usize,
    /// Full FE matrices without the contact line and the drives.
    pub k: Square,
    pub m: Square,
    pub c: Square,
    /// Tributary width of each node along the contact line (m).
    pub node_width: Vec<f64>,
    /// Film stiffness and damping per unit width (N/m per m, N·s/m per m) at the radius.
    pub line_stiffness: f64,
    pub line_damping: f64,
    /// Surface deviation of the wound roll at the nodes (m).
    pub profile: Vec<f64>,
    pub coupling: Coupling,
    pub rocking_stiffness: f64,
    pub rocking_damping: f64,
    /// Masses (kg) of the rolls as modelled (the mill roll with its wound film).
    pub contact_roll_mass: f64,
    pub mill_roll_mass: f64,
}

fn missing(name: &str, y: f64) -> CoreError {
    CoreError::Config(format!(
        "distributed.{name}.segments: no segment holds y = {y} m (the segments must cover \
         the width)"
    ))
}

/// Component damping of a beam with modal damping ratio ζ on its flexible free-free modes:
/// C = M·Φ·diag(2ζω)·Φᵀ·M (Φ mass-normalised), added at DOF offset `at`.
fn add_modal_damping(beam: &Beam, zeta: f64, at: usize, c: &mut Square) {
    if zeta <= 0.0 {
        return;
    }
    let n = beam.dofs();
    let (mut k, mut m) = (Square::zeros(n), Square::zeros(n));
    beam.assemble(0, &mut k, &mut m, 0.0);
    let Some((values, phi)) = generalized_eigen(&k, &m) else {
        return;
    };
    let top = values.last().copied().unwrap_or(0.0).abs().max(1.0);
    for (j, lambda) in values.iter().enumerate() {
        // Rigid-body modes (λ ≈ 0 up to round-off) carry no structural damping.
        if *lambda <= 1e-10 * top {
            continue;
        }
        let mp: Vec<f64> = {
            let col: Vec<f64> = (0..n).map(|i| phi.at(i, j)).collect();
            m.mul_vec(&col)
        };
        let g = 2.0 * zeta * lambda.sqrt();
        for a in 0..n {
            for b in 0..n {
                c.add(at + a, at + b, g * mp[a] * mp[b]);
            }
        }
    }
}

impl Winder {
    /// The winder of config `c` at time `t` (the wound roll's radius, mass and film stiffness
    /// then).
    pub fn new(c: &Config, t: f64) -> Result<Winder, CoreError> {
        let d: &DistributedConfig = c.distributed.as_ref().ok_or_else(|| {
            CoreError::Config("distributed: missing (model = \"distributed\" needs it)".into())
        })?;
        let width = c.winding.width;
        let n = d.nodes;
        let contact_roll =
            beam_of(&d.contact_roll.segments, width, n).map_err(|y| missing("contact_roll", y))?;
        let mill_roll =
            beam_of(&d.mill_roll.segments, width, n).map_err(|y| missing("mill_roll", y))?;
        let shaft = match &d.shaft {
            Some(s) => Some(beam_of(&s.segments, width, n).map_err(|y| missing("shaft", y))?),
            None => None,
        };
        let per_beam = DOF_PER_NODE * n;
        let contact_at = 0;
        let mill_at = per_beam;
        let shaft_at = shaft.as_ref().map(|_| 2 * per_beam);
        let lumped_at = per_beam * if shaft.is_some() { 3 } else { 2 };
        let slider = [lumped_at, lumped_at + 1];
        let frame = [lumped_at + 2, lumped_at + 3];
        let dofs = lumped_at + 4;

        let winding = Winding::new(&c.winding, c.time.start);
        let radius = winding.radius(t);
        let film_mass_per_length = winding.film_mass(t) / width;
        let mut k = Square::zeros(dofs);
        let mut m = Square::zeros(dofs);
        let mut cm = Square::zeros(dofs);
        contact_roll.assemble(contact_at, &mut k, &mut m, 0.0);
        mill_roll.assemble(mill_at, &mut k, &mut m, film_mass_per_length);
        add_modal_damping(
            &contact_roll,
            d.contact_roll.damping_ratio,
            contact_at,
            &mut cm,
        );
        add_modal_damping(&mill_roll, d.mill_roll.damping_ratio, mill_at, &mut cm);
        if let (Some(b), Some(at)) = (&shaft, shaft_at) {
            b.assemble(at, &mut k, &mut m, 0.0);
            add_modal_damping(b, d.contact_roll.damping_ratio, at, &mut cm);
        }
        let p = &c.plant;
        // Mill-roll bearings to ground at both journals.
        let kb = d
            .mill_roll
            .bearing_stiffness
            .unwrap_or(p.mill_roll_stiffness / 2.0);
        let bb = d
            .mill_roll
            .bearing_damping
            .unwrap_or(p.mill_roll_damping / 2.0);
        let last = DOF_PER_NODE * (n - 1);
        for j in [mill_at, mill_at + last] {
            k.add_spring(&[(j, 1.0)], kb);
            cm.add_spring(&[(j, 1.0)], bb);
        }
        // Contact-roll journals (the shaft's ends if there is one) on the sliders: by default
        // half of the lumped C_S/b_S each; sliders and frames of half the lumped masses.
        let journal_at = shaft_at.unwrap_or(contact_at);
        let ks = d
            .contact_roll
            .bearing_stiffness
            .unwrap_or(p.slider_stiffness / 2.0);
        let bs = d
            .contact_roll
            .bearing_damping
            .unwrap_or(p.slider_damping / 2.0);
        for (side, j) in [journal_at, journal_at + last].into_iter().enumerate() {
            let s = [(j, 1.0), (slider[side], -1.0)];
            k.add_spring(&s, ks);
            cm.add_spring(&s, bs);
            m.add(slider[side], slider[side], p.slider_mass / 2.0);
            m.add(frame[side], frame[side], p.frame_mass / 2.0);
            k.add_spring(&[(frame[side], 1.0)], p.frame_stiffness / 2.0);
            cm.add_spring(&[(frame[side], 1.0)], p.frame_damping / 2.0);
        }
        // Inner bearings between shell and shaft.
        if let (Some(s), Some(b), Some(at)) = (&d.shaft, &shaft, shaft_at) {
            for &yb in &s.bearings {
                let mut w: Vec<(usize, f64)> = contact_roll.point(contact_at, yb).to_vec();
                w.extend(b.point(at, yb).iter().map(|(i, v)| (*i, -v)));
                k.add_spring(&w, s.bearing_stiffness);
                cm.add_spring(&w, s.bearing_damping);
            }
        }
        let y: Vec<f64> = (0..n).map(|i| contact_roll.node_position(i)).collect();
        let depth = radius - c.winding.core_radius;
        let profile = y
            .iter()
            .enumerate()
            .map(|(i, &yi)| d.profile.at(yi, width, depth, Some(i)))
            .collect();
        let stiffness = Table::new(c.nip.radius.clone(), c.nip.stiffness.clone());
        let damping = Table::new(c.nip.radius.clone(), c.nip.damping.clone());
        let contact_roll_mass = contact_roll.mass() + shaft.as_ref().map_or(0.0, Beam::mass);
        let mill_roll_mass = mill_roll.mass() + film_mass_per_length * width;
        Ok(Winder {
            width,
            nodes: n,
            contact_roll,
            mill_roll,
            shaft,
            contact_at,
            mill_at,
            shaft_at,
            slider,
            frame,
            dofs,
            k,
            m,
            c: cm,
            node_width: tributary_widths(n, width),
            line_stiffness: stiffness.eval(radius) / width,
            line_damping: damping.eval(radius) / width,
            profile,
            coupling: d.drives,
            rocking_stiffness: d.rocking_stiffness,
            rocking_damping: d.rocking_damping,
            contact_roll_mass,
            mill_roll_mass,
            y,
        })
    }

    /// DOF of the displacement w of node i of the contact roll (shell) and of the mill roll.
    pub fn contact_node(&self, i: usize) -> usize {
        self.contact_at + DOF_PER_NODE * i
    }
    pub fn mill_node(&self, i: usize) -> usize {
        self.mill_at + DOF_PER_NODE * i
    }

    /// Penetration at node i as weights on the DOFs: delta_i = profile_i + w_mill − w_contact.
    pub fn gap_weights(&self, i: usize) -> [(usize, f64); 2] {
        [(self.mill_node(i), 1.0), (self.contact_node(i), -1.0)]
    }

    /// Node i's film stiffness and damping (N/m, N·s/m): the line values times its width.
    pub fn node_stiffness(&self, i: usize) -> f64 {
        self.line_stiffness * self.node_width[i]
    }
    pub fn node_damping(&self, i: usize) -> f64 {
        self.line_damping * self.node_width[i]
    }

    /// Encoder position of drive `side` (slider relative to its frame, m) as DOF weights.
    pub fn encoder_weights(&self, side: usize) -> [(usize, f64); 2] {
        [(self.slider[side], 1.0), (self.frame[side], -1.0)]
    }

    /// The rocking coordinate r = (x_act,tending − x_act,drive)/2 as DOF weights: the
    /// differential mode the coupled drives act on (its force f_r puts ±f_r/2 on the drives).
    pub fn rocking_weights(&self) -> [(usize, f64); 4] {
        [
            (self.slider[0], 0.5),
            (self.frame[0], -0.5),
            (self.slider[1], -0.5),
            (self.frame[1], 0.5),
        ]
    }

    /// Displacement (m) of a beam at y from the global displacement vector u.
    pub fn deflection(&self, beam: &Beam, at: usize, y: f64, u: &[f64]) -> f64 {
        beam.point(at, y).iter().map(|(i, w)| w * u[*i]).sum()
    }

    /// Penetration (m) at y between nodes: both beams by their shape functions, the profile
    /// linear between the nodes.
    pub fn penetration_at(&self, y: f64, u: &[f64]) -> f64 {
        let h = self.width / (self.nodes - 1) as f64;
        let e = ((y / h).floor() as usize).min(self.nodes - 2);
        let s = (y - e as f64 * h) / h;
        let profile = self.profile[e] * (1.0 - s) + self.profile[e + 1] * s;
        profile + self.deflection(&self.mill_roll, self.mill_at, y, u)
            - self.deflection(&self.contact_roll, self.contact_at, y, u)
    }
}
