//! The reduced distributed plant (docs/distributed.md): the winder's motion u = Ψ·q in the
//! reduced coordinates of `reduction`, the wound film's ElastoGap law at every node of the
//! contact line (a node can lose contact alone), the two drives' forces after their current
//! loops, the excitations at their positions along the width.
//!
//! State: `[q (r), q̇ (r), f_tending, f_drive]`. Reduced equations:
//! M_r(t)·q̈ = −K_r·q − C_r·q̇ − Σ_i F_i·g_i − Σ_s f_s·e_s + Σ_j x_j(t)·p_j, with g_i the
//! gap row of node i (δ_i = offset_i(t) + g_i·q), e_s the encoder row of drive s (the motor
//! force pushes the slider toward the mill roll and the frame away), p_j the excitation's
//! load column. M_r(t) = I + (μ(t) − μ_0)·Ψᵀ·M_mill,1·Ψ follows the wound film's mass.

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use super::beam::Beam;
use super::linalg::{solve_spd, Square};
use super::model::Winder;
use super::reduction::{load_patterns, reduce, Reduction};
use super::rotating::RotatingBump;
use super::statics::static_equilibrium;
use crate::config::{Config, Target};
use crate::contact::nip_force;
use crate::error::CoreError;
use crate::excitation::Excitation;
use crate::lut::Table;
use crate::winding::Winding;

/// Relative change of the wound film's mass per length (of the mill roll's total) past
/// which the reduced mass matrix is refreshed.
pub const MASS_TOLERANCE: f64 = 1e-3;

/// Dot product of a row with a vector.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Weights of a point at y on a beam (offset `at`) of the winder.
fn beam_point(beam: &Beam, at: usize, y: f64) -> Vec<(usize, f64)> {
    beam.point(at, y).to_vec()
}

/// Where excitation `e` at position `y` loads the winder: DOF weights, or None for the
/// wound-roll surface (a displacement added to every node's gap).
pub fn excitation_weights(w: &Winder, target: Target, y: f64) -> Option<Vec<(usize, f64)>> {
    // Slider and frame forces by the lever rule between the two ends.
    let lever = |dofs: [usize; 2]| vec![(dofs[0], 1.0 - y / w.width), (dofs[1], y / w.width)];
    match target {
        Target::ContactRoll => Some(beam_point(&w.contact_roll, w.contact_at, y)),
        Target::MillRoll => Some(beam_point(&w.mill_roll, w.mill_at, y)),
        Target::Slider => Some(lever(w.slider)),
        Target::Frame => Some(lever(w.frame)),
        Target::Surface => None,
    }
}

#[derive(Clone, Debug)]
pub struct Plant {
    pub winder: Winder,
    pub red: Reduction,
    pub r: usize,
    pub nodes: usize,
    /// Gap rows g_i (nodes × r, row-major), encoder rows, the rocking row.
    pub gap: Vec<f64>,
    pub encoder: [Vec<f64>; 2],
    pub rocking: Vec<f64>,
    /// Rows of the contact roll's and the mill roll's node displacements (nodes × r).
    pub contact_rows: Vec<f64>,
    pub mill_rows: Vec<f64>,
    /// Rows of the recorded lumped columns: mill roll and contact roll at the middle, mean of
    /// the sliders, mean of the frames.
    pub centre: [Vec<f64>; 4],
    pub excitations: Vec<Excitation>,
    /// Load column p_j of each excitation (None: the surface).
    pub excitation_columns: Vec<Option<Vec<f64>>>,
    /// Surface excitations on a band of the width: (excitation, weight per node); the others
    /// move the whole surface.
    pub banded: Vec<(usize, Vec<f64>)>,
    /// The profile's bump turning with the roll (`profile.rotating`); its φ, φ' follow the
    /// excitations in the excitation buffer.
    pub rotating: Option<RotatingBump>,
    /// The static equilibrium (DOF displacements) the reduction was built with, under the
    /// initial force.
    pub equilibrium: Vec<f64>,
    // Slowly varying parameters, refreshed once per controller sample.
    pub winding: Winding,
    pub t0: f64,
    pub radius0: f64,
    pub t_sample: f64,
    pub radius_sample: f64,
    pub radius_rate_sample: f64,
    /// Film stiffness and damping per node (N/m, N·s/m) at the sample's radius.
    pub node_stiffness: Vec<f64>,
    pub node_damping: Vec<f64>,
    stiffness_table: Table,
    damping_table: Table,
    /// Surface profile at the nodes: fixed part and relative thickness variation (× depth).
    pub profile_base: Vec<f64>,
    pub thickness_variation: Vec<f64>,
    pub core_radius: f64,
    /// M_r⁻¹ at the film mass `mass_at` (kg/m), and Ψᵀ·M_mill,1·Ψ.
    pub inverse_mass: Square,
    mill_unit_mass: Square,
    film_mass_built: f64,
    pub film_mass_at: f64,
    pub width: f64,
    pub current_loop_rate: f64,
    pub force_command: [f64; 2],
    /// The instant (s) whose winder the reduced basis was built for.
    pub basis_time: f64,
}

/// The contact-roll side's translation by 1 m (contact roll, shaft, sliders): the retreat
/// with the growing roll moves the winder so, and the basis holds it exactly.
pub fn retreat_shape(w: &Winder) -> Vec<f64> {
    let mut v = vec![0.0; w.dofs];
    for i in 0..w.nodes {
        v[w.contact_node(i)] = 1.0;
        if let Some(at) = w.shaft_at {
            v[at + 2 * i] = 1.0;
        }
    }
    for s in w.slider {
        v[s] = 1.0;
    }
    v
}

/// Weight of each node in a band [y − w/2, y + w/2] of the surface: the covered fraction of
/// the node's tributary stretch (so a band moving between nodes moves its load smoothly).
pub fn band_weights(w: &Winder, y: f64, width: f64) -> Vec<f64> {
    let (a, b) = (y - width / 2.0, y + width / 2.0);
    let h = w.width / (w.nodes - 1) as f64;
    (0..w.nodes)
        .map(|i| {
            let lo = (w.y[i] - h / 2.0).max(0.0);
            let hi = (w.y[i] + h / 2.0).min(w.width);
            ((hi.min(b) - lo.max(a)).max(0.0)) / (hi - lo)
        })
        .collect()
}

/// Inverse of a symmetric positive definite matrix (small: r×r).
fn inverse(a: &Square) -> Square {
    let n = a.n;
    let mut out = Square::zeros(n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        // M_r = I + ΔM with ΔM ≥ 0 is positive definite.
        let x = solve_spd(a, &e).unwrap_or(e);
        for i in 0..n {
            out.a[i * n + j] = x[i];
        }
    }
    out
}

impl Plant {
    /// Build at `time.start` with the static equilibrium under `force` (N) in the basis.
    pub fn new(c: &Config, force: f64) -> Result<Plant, CoreError> {
        Plant::built_at(c, c.time.start, force, None)
    }

    /// The plant with its reduced basis built for the winder at `t` (the wound roll's mass
    /// and film stiffness there) and the static equilibrium under `force` (N) in it; `from`:
    /// the plant it replaces during a run (its excitations, their phases, and the sample's
    /// parameters carried on), None at `time.start`.
    pub fn built_at(
        c: &Config,
        t: f64,
        force: f64,
        from: Option<&Plant>,
    ) -> Result<Plant, CoreError> {
        let t0 = c.time.start;
        let d = c.distributed.as_ref().ok_or_else(|| {
            CoreError::Config("distributed: missing (model = \"distributed\" needs it)".into())
        })?;
        let w = Winder::new(c, t)?;
        let positions: Vec<f64> = (0..c.excitation.len())
            .map(|j| {
                d.excitation_positions
                    .get(j)
                    .copied()
                    .unwrap_or(w.width / 2.0)
            })
            .collect();
        let h = c.time.sample_time / c.time.substeps as f64;
        let excitations: Vec<Excitation> = match from {
            Some(p) => p.excitations.clone(),
            None => c
                .excitation
                .iter()
                .map(|e| {
                    Excitation::new(e, c.time.sample_time, h)
                        .with_contact_roll_radius(c.plant.contact_roll_radius)
                })
                .collect(),
        };
        let weights: Vec<Option<Vec<(usize, f64)>>> = excitations
            .iter()
            .zip(&positions)
            .map(|(e, &y)| excitation_weights(&w, e.target, y))
            .collect();
        let points: Vec<Vec<(usize, f64)>> = weights.iter().flatten().cloned().collect();
        let k_rock = match w.coupling {
            super::config::Coupling::Coupled => w.rocking_stiffness,
            super::config::Coupling::Independent => 0.0,
        };
        // Unloaded (no pressing force), the rolls just touch and nothing deflects.
        let equilibrium = if force > 0.0 {
            static_equilibrium(&w, force)?.u
        } else {
            vec![0.0; w.dofs]
        };
        let patterns = load_patterns(&w, &points);
        let red = reduce(
            &w,
            d.cutoff_frequency,
            k_rock,
            &patterns,
            &[equilibrium.clone(), retreat_shape(&w)],
        )?;
        let r = red.size();
        let n = w.nodes;
        let mut gap = Vec::with_capacity(n * r);
        let mut contact_rows = Vec::with_capacity(n * r);
        let mut mill_rows = Vec::with_capacity(n * r);
        for i in 0..n {
            gap.extend(red.combination(&w.gap_weights(i)));
            contact_rows.extend(red.row(w.contact_node(i)));
            mill_rows.extend(red.row(w.mill_node(i)));
        }
        let mid = w.width / 2.0;
        let centre = [
            red.combination(&beam_point(&w.mill_roll, w.mill_at, mid)),
            red.combination(&beam_point(&w.contact_roll, w.contact_at, mid)),
            red.combination(&[(w.slider[0], 0.5), (w.slider[1], 0.5)]),
            red.combination(&[(w.frame[0], 0.5), (w.frame[1], 0.5)]),
        ];
        let banded = (0..excitations.len())
            .filter(|&j| weights[j].is_none())
            .filter_map(|j| {
                let width = d.excitation_widths.get(j).copied().unwrap_or(0.0);
                (width > 0.0).then(|| (j, band_weights(&w, positions[j], width)))
            })
            .collect();
        let excitation_columns = weights
            .iter()
            .map(|p| p.as_ref().map(|p| red.combination(p)))
            .collect();
        // Ψᵀ·M_mill,1·Ψ: the mill roll's consistent mass per unit mass per length.
        let mut unit = w.mill_roll.clone();
        unit.mass_per_length.iter_mut().for_each(|m| *m = 1.0);
        let (mut k_dummy, mut m_unit) = (Square::zeros(w.dofs), Square::zeros(w.dofs));
        unit.assemble(w.mill_at, &mut k_dummy, &mut m_unit, 0.0);
        let mill_unit_mass = {
            let mv: Vec<Vec<f64>> = red.vectors.iter().map(|v| m_unit.mul_vec(v)).collect();
            let mut out = Square::zeros(r);
            for a in 0..r {
                for b in 0..r {
                    out.a[a * r + b] = dot(&red.vectors[a], &mv[b]);
                }
            }
            out
        };
        let winding = Winding::new(&c.winding, t0);
        let film_mass_built = winding.film_mass(t) / w.width;
        let mut identity = Square::zeros(r);
        for i in 0..r {
            identity.a[i * r + i] = 1.0;
        }
        let depth0 = winding.radius(t) - c.winding.core_radius;
        let thickness_variation = if d.profile.thickness_variation.is_empty() {
            vec![0.0; n]
        } else {
            d.profile.thickness_variation.clone()
        };
        let profile_base = (0..n)
            .map(|i| w.profile[i] - thickness_variation[i] * depth0)
            .collect();
        let bandwidth = c.drive.current_loop_bandwidth;
        let rotating = match from {
            Some(p) => p.rotating.clone(),
            None => RotatingBump::new(&d.profile, &w.y, c.time.sample_time, h),
        };
        let mut plant = Plant {
            rotating,
            encoder: [
                red.combination(&w.encoder_weights(0)),
                red.combination(&w.encoder_weights(1)),
            ],
            rocking: red.combination(&w.rocking_weights()),
            gap,
            contact_rows,
            mill_rows,
            centre,
            excitations,
            excitation_columns,
            banded,
            equilibrium,
            radius0: winding.radius(t0),
            winding,
            t0,
            t_sample: t0,
            radius_sample: 0.0,
            radius_rate_sample: 0.0,
            node_stiffness: vec![0.0; n],
            node_damping: vec![0.0; n],
            stiffness_table: Table::new(c.nip.radius.clone(), c.nip.stiffness.clone()),
            damping_table: Table::new(c.nip.radius.clone(), c.nip.damping.clone()),
            profile_base,
            thickness_variation,
            core_radius: c.winding.core_radius,
            inverse_mass: identity,
            mill_unit_mass,
            film_mass_built,
            film_mass_at: film_mass_built,
            width: w.width,
            current_loop_rate: if bandwidth.is_finite() {
                2.0 * core::f64::consts::PI * bandwidth
            } else {
                0.0
            },
            force_command: [0.0; 2],
            nodes: n,
            r,
            red,
            winder: w,
            basis_time: t,
        };
        match from {
            // The sample's parameters as they were (the excitations already refreshed).
            Some(p) => {
                plant.t_sample = p.t_sample;
                plant.radius_sample = p.radius_sample;
                plant.radius_rate_sample = p.radius_rate_sample;
                plant.node_stiffness.clone_from(&p.node_stiffness);
                plant.node_damping.clone_from(&p.node_damping);
                plant.force_command = p.force_command;
            }
            None => plant.on_sample(t0, 0),
        }
        Ok(plant)
    }

    /// The largest relative change of the wound roll's parameters the reduced basis was
    /// built for, at the last sample: its mass per length (roll and film) and its film
    /// stiffness per width.
    pub fn basis_drift(&self) -> f64 {
        let w = &self.winder;
        let built_mass = w.mill_roll_mass / w.width;
        let mass =
            built_mass + self.winding.film_mass(self.t_sample) / w.width - self.film_mass_built;
        let stiffness = self.node_stiffness.iter().sum::<f64>() / w.width;
        ((mass - built_mass) / built_mass)
            .abs()
            .max(((stiffness - w.line_stiffness) / w.line_stiffness).abs())
    }

    /// The reduced mass matrix M_r at the film mass of the last refresh.
    pub fn reduced_mass(&self) -> Square {
        let r = self.r;
        let mut m = self.mill_unit_mass.clone();
        m.a.iter_mut()
            .for_each(|x| *x *= self.film_mass_at - self.film_mass_built);
        for i in 0..r {
            m.a[i * r + i] += 1.0;
        }
        m
    }

    pub fn state_len(&self) -> usize {
        2 * self.r + 2
    }

    /// Refresh the slowly varying parameters at sample `sample`, instant `t`.
    pub fn on_sample(&mut self, t: f64, sample: u64) {
        let radius = self.winding.radius(t);
        self.t_sample = t;
        self.radius_sample = radius;
        self.radius_rate_sample = self.winding.radius_rate_at(radius);
        let (k, b) = (
            self.stiffness_table.eval(radius) / self.width,
            self.damping_table.eval(radius) / self.width,
        );
        for i in 0..self.nodes {
            self.node_stiffness[i] = k * self.winder.node_width[i];
            self.node_damping[i] = b * self.winder.node_width[i];
        }
        let mu = self.winding.film_mass(t) / self.width;
        let total = self.winder.mill_roll_mass / self.width;
        if (mu - self.film_mass_at).abs() > MASS_TOLERANCE * total {
            self.film_mass_at = mu;
            self.inverse_mass = inverse(&self.reduced_mass());
        }
        for e in &mut self.excitations {
            e.on_sample(t, sample, &self.winding);
        }
        if let Some(b) = &mut self.rotating {
            b.on_sample(t, sample, &self.winding);
        }
    }

    /// Wound depth R_W − R_core (m) and its rate at t.
    fn depth(&self, t: f64) -> (f64, f64) {
        let r = self.radius_sample + self.radius_rate_sample * (t - self.t_sample);
        (r - self.core_radius, self.radius_rate_sample)
    }

    /// Length of the excitation buffer: each excitation's value, then each one's rate, then
    /// the turning bump's φ and φ'.
    pub fn excitation_buffer(&self) -> usize {
        2 * self.excitations.len() + 2
    }

    /// Excitation values at t into `values` (value j at j, its rate at n + j), and the
    /// displacement and rate of the whole surface summed (the banded ones apart).
    pub fn excitation(&self, t: f64, values: &mut [f64]) -> (f64, f64) {
        let n = self.excitations.len();
        let (mut s, mut s_rate) = (0.0, 0.0);
        for (j, e) in self.excitations.iter().enumerate() {
            let (v, rate) = e.eval(t, &self.winding);
            values[j] = v;
            values[n + j] = rate;
            if self.excitation_columns[j].is_none() && !self.banded.iter().any(|(b, _)| *b == j) {
                s += v;
                s_rate += rate;
            }
        }
        let (phi, phi_rate) = match &self.rotating {
            Some(b) => b.shape(t, &self.winding),
            None => (0.0, 0.0),
        };
        values[2 * n] = phi;
        values[2 * n + 1] = phi_rate;
        (s, s_rate)
    }

    /// The uniform part of every node's gap at t (growth + surface) and its rate, and the
    /// depth terms: (offset, rate, depth, depth rate).
    pub fn gap_offsets(&self, t: f64, surface: (f64, f64)) -> [f64; 4] {
        let growth =
            self.radius_sample - self.radius0 + self.radius_rate_sample * (t - self.t_sample);
        let (depth, depth_rate) = self.depth(t);
        [
            growth + surface.0,
            self.radius_rate_sample + surface.1,
            depth,
            depth_rate,
        ]
    }

    /// Penetration and its rate at node i (`values`: the excitation buffer at the instant).
    #[inline]
    pub fn node_gap(
        &self,
        i: usize,
        q: &[f64],
        v: &[f64],
        o: &[f64; 4],
        values: &[f64],
    ) -> (f64, f64) {
        let g = &self.gap[i * self.r..(i + 1) * self.r];
        let profile = self.profile_base[i] + self.thickness_variation[i] * o[2];
        let n = self.excitations.len();
        let (mut band, mut band_rate) = (0.0, 0.0);
        for (j, w) in &self.banded {
            band += w[i] * values[*j];
            band_rate += w[i] * values[n + j];
        }
        if let Some(b) = &self.rotating {
            band += b.height[i] * values[2 * n];
            band_rate += b.height[i] * values[2 * n + 1];
        }
        (
            o[0] + profile + band + dot(g, q),
            o[1] + self.thickness_variation[i] * o[3] + band_rate + dot(g, v),
        )
    }

    /// Right-hand side: `dy` from `y` at t, with the excitation values in `scratch`
    /// (length ≥ excitations) and the generalized force in `force` (length r).
    pub fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64], scratch: &mut [f64], force: &mut [f64]) {
        let r = self.r;
        let (q, v) = (&y[..r], &y[r..2 * r]);
        let surface = self.excitation(t, scratch);
        let o = self.gap_offsets(t, surface);
        for a in 0..r {
            force[a] = -dot(&self.red.k.a[a * r..(a + 1) * r], q)
                - dot(&self.red.c.a[a * r..(a + 1) * r], v);
        }
        for i in 0..self.nodes {
            let (d, rate) = self.node_gap(i, q, v, &o, scratch);
            let f = nip_force(d, rate, self.node_stiffness[i], self.node_damping[i]);
            if f != 0.0 {
                let g = &self.gap[i * r..(i + 1) * r];
                for a in 0..r {
                    force[a] -= f * g[a];
                }
            }
        }
        for s in 0..2 {
            let f = y[2 * r + s];
            for a in 0..r {
                force[a] -= f * self.encoder[s][a];
            }
        }
        for (j, col) in self.excitation_columns.iter().enumerate() {
            if let Some(p) = col {
                for a in 0..r {
                    force[a] += scratch[j] * p[a];
                }
            }
        }
        dy[..r].copy_from_slice(v);
        for a in 0..r {
            dy[r + a] = dot(&self.inverse_mass.a[a * r..(a + 1) * r], force);
        }
        let w = self.current_loop_rate;
        for s in 0..2 {
            dy[2 * r + s] = w * (self.force_command[s] - y[2 * r + s]);
        }
    }

    /// The first instant in (t, t_end] at which an excitation's value may jump
    /// (`Excitation::jump_within`, as `Lumped::jump_within`): RK4 splits its substep there.
    /// The turning bump's shape is smooth (a film stack from −∞ to ∞): it never jumps.
    pub fn jump_within(&self, t: f64, t_end: f64) -> Option<f64> {
        crate::excitation::first_jump_within(&self.excitations, t, t_end)
    }

    /// Gaps at every node into `out` (m); returns (smallest, sum of node forces N, open
    /// width m, position y of the smallest m) and whether every node presses with its damping inside the ElastoGap clamp,
    /// with the margins of the exact stepper (`closed`: gap above it, damping force below
    /// `clamp` times the spring force).
    pub fn line(
        &self,
        t: f64,
        y: &[f64],
        scratch: &mut [f64],
        out: &mut [f64],
        margins: (f64, f64),
    ) -> ([f64; 4], bool) {
        let r = self.r;
        let (q, v) = (&y[..r], &y[r..2 * r]);
        let o = self.gap_offsets(t, self.excitation(t, scratch));
        let (mut smallest, mut total, mut open) = (f64::INFINITY, 0.0, 0.0);
        let mut deepest = 0;
        let mut closed = true;
        for i in 0..self.nodes {
            let (d, rate) = self.node_gap(i, q, v, &o, scratch);
            out[i] = d;
            if d < smallest {
                smallest = d;
                deepest = i;
            }
            let (k, b) = (self.node_stiffness[i], self.node_damping[i]);
            total += nip_force(d, rate, k, b);
            if d <= 0.0 {
                open += self.winder.node_width[i];
            }
            closed &= d > margins.0 && (b * rate).abs() <= margins.1 * k * d;
        }
        ([smallest, total, open, self.winder.y[deepest]], closed)
    }
}
