//! The exact transition of the reduced plant over one controller sample while the whole
//! contact line is closed and linear (every node pressing, its damping inside the ElastoGap
//! clamp): then ẋ = A·x + B·u(t) with x = [q, q̇, f_tending, f_drive] and the inputs
//! u = [c_tending, c_drive (held), excitation values, gap offset, its rate, 1, depth, depth
//! rate, band values and rates].
//!
//! Sines are carried exactly, as the lumped exact stepper does (`crate::exact`): each sine or
//! multisine term is a harmonic oscillator (s, c) = A·(sin φ, cos φ), s' = ω·c, c' = −ω·s,
//! appended to the state (z = [x, s₁, c₁, …]); its value s drives the excitation's load
//! column (or the gap offsets of the surface, with its rate ω·c), and its phase is taken at
//! each sample instant from the excitation (`Excitation::sines_over_sample`, the phase RK4
//! uses there). While a sine fades in, and for the other shapes, the excitation's value is an
//! input taken linear over the sample (first-order hold: exact for the held commands, the
//! growth and the constant terms; for a 10 Hz signal an error of order (ωT)²/12 ≈ 6e-6 of
//! its change over a sample). A sample in which a value jumps (`Plant::jump_within`: a start
//! or stop, a pulse's end, a rectangle's switching) goes to RK4, which splits at the jump.
//!
//! Van Loan: e^{[[A_z, B, 0], [0, 0, I], [0, 0, 0]]·T} = [[Φ, Γ₀, Γ₁], …],
//! x(T) = Φ·z + Γ₀·u(0) + Γ₁·(u(T) − u(0))/T (only the rows of x are kept: the oscillators
//! are re-read from the excitation at the next sample). Rebuilt when the film stiffness or
//! the mass refresh moves.

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use super::linalg::{expm, Square};
use super::plant::{dot, Plant};

/// Relative change of the film stiffness past which Φ, Γ are rebuilt.
pub const STIFFNESS_TOLERANCE: f64 = 1e-3;
/// A node counts as surely closed while its gap exceeds this (m) and its damping force stays
/// within this fraction of its spring force (the clamp).
pub const MARGINS: (f64, f64) = (1e-9, 0.9);

/// A sine component carried as an oscillator: ω (rad/s), the input columns its value s and
/// its rate ω·c drive (the rate for the surface only).
#[derive(Clone, Copy, Debug)]
struct Oscillator {
    omega: f64,
    value: usize,
    rate: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct ClosedStep {
    /// Dimension of x and of u.
    n: usize,
    m: usize,
    oscillators: Vec<Oscillator>,
    /// Per excitation, its oscillators (first index, count).
    components: Vec<(usize, usize)>,
    /// Per excitation, whether this sample carries it by its oscillators (its inputs 0).
    carried: Vec<bool>,
    /// Φ: the n rows of x over z = [x, oscillators], row-major n × (n + 2·oscillators).
    phi: Vec<f64>,
    /// Γ₀ and Γ₁/T, row-major n × m.
    gamma0: Vec<f64>,
    gamma1: Vec<f64>,
    built_stiffness: f64,
    built_mass: f64,
    built: bool,
    pub exact_samples: u64,
    x: Vec<f64>,
    z: Vec<f64>,
    sines: Vec<(f64, f64)>,
    u0: Vec<f64>,
    u1: Vec<f64>,
    scratch: Vec<f64>,
}

impl ClosedStep {
    pub fn new(plant: &Plant) -> Self {
        let n = plant.state_len();
        let m = Self::inputs_len(plant);
        let ne = plant.excitations.len();
        let (mut oscillators, mut components) = (Vec::new(), Vec::new());
        for (j, e) in plant.excitations.iter().enumerate() {
            // Input columns of the value (and rate) of excitation j (`system`'s order).
            let band = plant.banded.iter().position(|(b, _)| *b == j);
            let (value, rate) = match (&plant.excitation_columns[j], band) {
                (Some(_), _) => (2 + j, None),
                (None, Some(k)) => (7 + ne + 2 * k, Some(8 + ne + 2 * k)),
                (None, None) => (2 + ne, Some(3 + ne)),
            };
            let omegas = e.sine_frequencies();
            components.push((oscillators.len(), omegas.len()));
            for omega in omegas {
                oscillators.push(Oscillator { omega, value, rate });
            }
        }
        let nz = n + 2 * oscillators.len();
        ClosedStep {
            n,
            m,
            carried: vec![false; ne],
            sines: vec![(0.0, 0.0); oscillators.len()],
            oscillators,
            components,
            z: vec![0.0; nz],
            phi: Vec::new(),
            gamma0: Vec::new(),
            gamma1: Vec::new(),
            built_stiffness: f64::NAN,
            built_mass: f64::NAN,
            built: false,
            exact_samples: 0,
            x: vec![0.0; n],
            u0: vec![0.0; m],
            u1: vec![0.0; m],
            scratch: vec![0.0; plant.excitation_buffer()],
        }
    }

    /// Inputs: the two commands, each excitation's value, the five offsets, and the value and
    /// rate of each banded surface excitation.
    fn inputs_len(plant: &Plant) -> usize {
        2 + plant.excitations.len() + 5 + 2 * plant.banded.len()
    }

    /// The continuous system (A, B) of the closed line.
    pub fn system(plant: &Plant) -> (Square, Vec<f64>) {
        let r = plant.r;
        let n = plant.state_len();
        let ne = plant.excitations.len();
        let m = Self::inputs_len(plant);
        // Reduced stiffness and damping with every node closed: K_r + Σ k_i g_i g_iᵀ, and the
        // load columns of the offsets.
        let mut k = plant.red.k.clone();
        let mut c = plant.red.c.clone();
        // offset, rate, 1 (profile), depth, depth rate, then per band its value and rate
        let mut cols = vec![vec![0.0; r]; 5 + 2 * plant.banded.len()];
        for i in 0..plant.nodes {
            let g = &plant.gap[i * r..(i + 1) * r];
            let (ki, bi) = (plant.node_stiffness[i], plant.node_damping[i]);
            let v = plant.thickness_variation[i];
            for a in 0..r {
                for b in 0..r {
                    k.a[a * r + b] += ki * g[a] * g[b];
                    c.a[a * r + b] += bi * g[a] * g[b];
                }
                cols[0][a] -= ki * g[a];
                cols[1][a] -= bi * g[a];
                cols[2][a] -= ki * plant.profile_base[i] * g[a];
                cols[3][a] -= ki * v * g[a];
                cols[4][a] -= bi * v * g[a];
                for (k, (_, w)) in plant.banded.iter().enumerate() {
                    cols[5 + 2 * k][a] -= ki * w[i] * g[a];
                    cols[6 + 2 * k][a] -= bi * w[i] * g[a];
                }
            }
        }
        let minv = &plant.inverse_mass;
        let mut a_mat = Square::zeros(n);
        let mut b_mat = vec![0.0; n * m];
        for i in 0..r {
            a_mat.a[i * n + r + i] = 1.0;
        }
        // Rows of q̈ = M⁻¹·(−K q − C q̇ − Σ f_s e_s + B_u u).
        for a in 0..r {
            for b in 0..r {
                let (mut ka, mut ca) = (0.0, 0.0);
                for j in 0..r {
                    ka += minv.at(a, j) * k.at(j, b);
                    ca += minv.at(a, j) * c.at(j, b);
                }
                a_mat.a[(r + a) * n + b] = -ka;
                a_mat.a[(r + a) * n + r + b] = -ca;
            }
            for s in 0..2 {
                let e = dot(&minv.a[a * r..(a + 1) * r], &plant.encoder[s]);
                a_mat.a[(r + a) * n + 2 * r + s] = -e;
            }
            for (j, col) in plant.excitation_columns.iter().enumerate() {
                if let Some(p) = col {
                    b_mat[(r + a) * m + 2 + j] = dot(&minv.a[a * r..(a + 1) * r], p);
                }
            }
            for (k_col, col) in cols.iter().enumerate() {
                b_mat[(r + a) * m + 2 + ne + k_col] = dot(&minv.a[a * r..(a + 1) * r], col);
            }
        }
        let w = plant.current_loop_rate;
        for s in 0..2 {
            a_mat.a[(2 * r + s) * n + 2 * r + s] = -w;
            b_mat[(2 * r + s) * m + s] = w;
        }
        (a_mat, b_mat)
    }

    fn build(&mut self, plant: &Plant, sample_time: f64) {
        let (a, b) = Self::system(plant);
        let (n, m) = (self.n, self.m);
        let nz = n + 2 * self.oscillators.len();
        let big = nz + 2 * m;
        let mut z = Square::zeros(big);
        for i in 0..n {
            for j in 0..n {
                z.a[i * big + j] = a.at(i, j) * sample_time;
            }
            for j in 0..m {
                z.a[i * big + nz + j] = b[i * m + j] * sample_time;
            }
        }
        // Each oscillator drives its input columns: the value s, the rate ω·c.
        for (k, o) in self.oscillators.iter().enumerate() {
            let (s, c) = (n + 2 * k, n + 2 * k + 1);
            z.a[s * big + c] = o.omega * sample_time;
            z.a[c * big + s] = -o.omega * sample_time;
            for i in 0..n {
                z.a[i * big + s] += b[i * m + o.value] * sample_time;
                if let Some(rate) = o.rate {
                    z.a[i * big + c] += o.omega * b[i * m + rate] * sample_time;
                }
            }
        }
        for j in 0..m {
            z.a[(nz + j) * big + nz + m + j] = sample_time;
        }
        let e = expm(&z);
        self.phi = vec![0.0; n * nz];
        self.gamma0 = vec![0.0; n * m];
        self.gamma1 = vec![0.0; n * m];
        for i in 0..n {
            for j in 0..nz {
                self.phi[i * nz + j] = e.at(i, j);
            }
            for j in 0..m {
                self.gamma0[i * m + j] = e.at(i, nz + j);
                // Γ₁ multiplies (u(T) − u(0))/T.
                self.gamma1[i * m + j] = e.at(i, nz + m + j) / sample_time;
            }
        }
        self.built_stiffness = plant.node_stiffness.iter().sum();
        self.built_mass = plant.film_mass_at;
        self.built = true;
    }

    /// The inputs u at t (commands held from the plant); the excitations `carried` by their
    /// oscillators give none.
    fn inputs(plant: &Plant, t: f64, carried: &[bool], scratch: &mut [f64], u: &mut [f64]) {
        let ne = plant.excitations.len();
        let mut surface = plant.excitation(t, scratch);
        for (j, _) in carried.iter().enumerate().filter(|(_, c)| **c) {
            if plant.excitation_columns[j].is_none() && !plant.banded.iter().any(|(b, _)| *b == j) {
                surface.0 -= scratch[j];
                surface.1 -= scratch[ne + j];
            }
            scratch[j] = 0.0;
            scratch[ne + j] = 0.0;
        }
        let o = plant.gap_offsets(t, surface);
        u[0] = plant.force_command[0];
        u[1] = plant.force_command[1];
        u[2..2 + ne].copy_from_slice(&scratch[..ne]);
        u[2 + ne] = o[0];
        u[3 + ne] = o[1];
        u[4 + ne] = 1.0;
        u[5 + ne] = o[2];
        u[6 + ne] = o[3];
        for (k, (j, _)) in plant.banded.iter().enumerate() {
            u[7 + ne + 2 * k] = scratch[*j];
            u[8 + ne + 2 * k] = scratch[ne + j];
        }
    }

    /// Step `y` from t to t_next exactly if the line is surely closed at t (`closed_at_start`,
    /// from the last line evaluation) and at t_next: then the line at t_next (its gaps in
    /// `gaps`, as `Plant::line`), else None with y unchanged.
    pub fn step(
        &mut self,
        plant: &Plant,
        t: f64,
        t_next: f64,
        y: &mut [f64],
        closed_at_start: bool,
        gaps: &mut [f64],
    ) -> Option<[f64; 4]> {
        // An excitation's value jumping inside the sample or at its end (a start or stop, a
        // pulse's end, a rectangle's switching: held linear over the sample, a jump would be
        // smeared over it), or the turning bump in the nip: RK4 takes that sample.
        let bump = plant.rotating.as_ref();
        if !closed_at_start
            || plant.jump_within(t, t_next).is_some()
            || bump.is_some_and(|b| b.in_nip(t, t_next, &plant.winding))
        {
            return None;
        }
        let stiffness: f64 = plant.node_stiffness.iter().sum();
        if !self.built
            || (stiffness - self.built_stiffness).abs() > STIFFNESS_TOLERANCE * stiffness
            || plant.film_mass_at != self.built_mass
        {
            self.build(plant, t_next - t);
        }
        let (n, m) = (self.n, self.m);
        // The sines acting over the whole sample as oscillator states, the rest as inputs.
        self.z[..n].copy_from_slice(y);
        for (j, &(first, count)) in self.components.iter().enumerate() {
            let sines = &mut self.sines[first..first + count];
            let carried = count > 0 && plant.excitations[j].sines_over_sample(t, t_next, sines);
            self.carried[j] = carried;
            for (k, &(s, c)) in sines.iter().enumerate() {
                let at = n + 2 * (first + k);
                (self.z[at], self.z[at + 1]) = if carried { (s, c) } else { (0.0, 0.0) };
            }
        }
        Self::inputs(plant, t, &self.carried, &mut self.scratch, &mut self.u0);
        Self::inputs(
            plant,
            t_next,
            &self.carried,
            &mut self.scratch,
            &mut self.u1,
        );
        for (a, b) in self.u1.iter_mut().zip(&self.u0) {
            *a -= b;
        }
        let nz = self.z.len();
        for i in 0..n {
            self.x[i] = dot(&self.phi[i * nz..(i + 1) * nz], &self.z)
                + dot(&self.gamma0[i * m..(i + 1) * m], &self.u0)
                + dot(&self.gamma1[i * m..(i + 1) * m], &self.u1);
        }
        let (line, closed) = plant.line(t_next, &self.x, &mut self.scratch, gaps, MARGINS);
        if !closed {
            return None;
        }
        y.copy_from_slice(&self.x);
        self.exact_samples += 1;
        Some(line)
    }
}

/// The continuous state matrix (2r × 2r, states [q, q̇]) of the closed line with the drives'
/// damping as ideal velocity feedback and the coupled drives' rocking stiffness: drive forces
/// f = D_x·x_act + D_v·ẋ_act on the encoders. Independent: D_v = diag(B/2); coupled:
/// D_v = ¼·[[B + B_r, B − B_r], [B − B_r, B + B_r]], D_x = ¼·K_r·[[1, −1], [−1, 1]].
pub fn linearised(
    plant: &Plant,
    coupling: super::config::Coupling,
    b: f64,
    b_r: f64,
    k_r: f64,
) -> Square {
    let (a_full, _) = ClosedStep::system(plant);
    let r = plant.r;
    let (dx, dv) = match coupling {
        super::config::Coupling::Independent => ([[0.0; 2]; 2], [[0.5 * b, 0.0], [0.0, 0.5 * b]]),
        super::config::Coupling::Coupled => (
            [[0.25 * k_r, -0.25 * k_r], [-0.25 * k_r, 0.25 * k_r]],
            [
                [0.25 * (b + b_r), 0.25 * (b - b_r)],
                [0.25 * (b - b_r), 0.25 * (b + b_r)],
            ],
        ),
    };
    let n = 2 * r;
    let mut a = Square::zeros(n);
    for i in 0..n {
        for j in 0..n {
            a.a[i * n + j] = a_full.at(i, j);
        }
    }
    // q̈ gains −M⁻¹·e_s·f_s, f_s = Σ_t (D_x[s][t]·e_t·q + D_v[s][t]·e_t·q̇).
    for i in 0..r {
        for s in 0..2 {
            let col = a_full.at(r + i, 2 * r + s); // −(M⁻¹·e_s)_i
            if col == 0.0 {
                continue;
            }
            for t in 0..2 {
                for j in 0..r {
                    let e = plant.encoder[t][j];
                    a.a[(r + i) * n + j] += col * dx[s][t] * e;
                    a.a[(r + i) * n + r + j] += col * dv[s][t] * e;
                }
            }
        }
    }
    a
}
