//! The distributed plant linearised in contact (docs/distributed.md, "Analyses"): the reduced
//! model of the exact closed-line step (`closed_step::ClosedStep::system`, every node
//! pressing) as a state-space system for the sampled-loop analyses, as the lumped model's
//! `state_matrix` is for the lumped one.
//!
//! ẋ = A·x + B·f + E·(d, ḋ), x = [q, q̇] (2r), f = [f_tending, f_drive] the motor forces (N,
//! positive pushes the slider toward the mill roll and the frame away; the current loop's
//! lag is left to the analysis, as for the lumped plant), d the excitations' values (a
//! force in N at its place on a roll, slider or frame; a displacement in m of the wound-roll
//! surface, whole or on its band, entering through the film's stiffness and damping).
//! Outputs are rows on x: each drive's encoder (slider − frame), the rocking coordinate, the
//! penetration δ_i of every node and its force k_i·δ_i + b_i·δ̇_i, the lumped columns' centre
//! values; a surface excitation adds its weight to the node's δ directly (`gap_input`), the
//! only feedthrough. The operating point's offsets (growth, profile, preload) are constants
//! and drop out of the small-signal model.

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use super::closed_step::ClosedStep;
use super::linalg::Square;
use super::plant::{dot, Plant};

/// The linearised plant of one operating point (the plant's last `on_sample`).
#[derive(Clone, Debug)]
pub struct Linearised {
    /// State matrix (2r × 2r) over [q, q̇].
    pub a: Square,
    /// Columns of the two motor forces, row-major 2r × 2.
    pub b: Vec<f64>,
    /// Columns of each excitation's value and of its rate, row-major 2r × 2·ne (value j at
    /// column j, its rate at ne + j).
    pub e: Vec<f64>,
    /// Output rows over x (2r each): encoders [tending, drive], rocking, node penetrations
    /// (nodes × 2r), node forces (nodes × 2r), centre [x_w, x_cw, x_s, x_p].
    pub encoder: [Vec<f64>; 2],
    pub rocking: Vec<f64>,
    pub gap: Vec<f64>,
    pub line_force: Vec<f64>,
    pub centre: [Vec<f64>; 4],
    /// Weight of excitation j in node i's penetration (nodes × ne): 1 for a surface
    /// excitation over the whole width, the covered fraction for a banded one, 0 for a force.
    pub gap_input: Vec<f64>,
    pub node_stiffness: Vec<f64>,
    pub node_damping: Vec<f64>,
}

/// A row over q widened to x = [q, q̇] (the q̇ part zero).
fn widen(row: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; 2 * row.len()];
    out[..row.len()].copy_from_slice(row);
    out
}

impl Plant {
    /// The plant linearised with the whole line closed at its last sample's radius, film
    /// stiffness and wound mass.
    pub fn linearise(&self) -> Linearised {
        let r = self.r;
        let n = 2 * r;
        let ne = self.excitations.len();
        let (full, _) = ClosedStep::system(self);
        let nf = full.n; // [q, q̇, f_tending, f_drive]
        let mut a = Square::zeros(n);
        let mut b = vec![0.0; n * 2];
        for i in 0..n {
            a.a[i * n..(i + 1) * n].copy_from_slice(&full.a[i * nf..i * nf + n]);
            for s in 0..2 {
                b[i * 2 + s] = full.at(i, n + s);
            }
        }
        // Node weights of each excitation in the gap: surface ones only.
        let mut gap_input = vec![0.0; self.nodes * ne];
        for j in 0..ne {
            if self.excitation_columns[j].is_some() {
                continue;
            }
            let band = self.banded.iter().find(|(k, _)| *k == j);
            for i in 0..self.nodes {
                gap_input[i * ne + j] = band.map_or(1.0, |(_, w)| w[i]);
            }
        }
        // q̈ = M⁻¹·(Σ_j d_j·p_j − Σ_i (k_i·w_ij·d_j + b_i·w_ij·ḋ_j)·g_i).
        let mut e = vec![0.0; n * 2 * ne];
        for j in 0..ne {
            let mut load = self.excitation_columns[j]
                .clone()
                .unwrap_or_else(|| vec![0.0; r]);
            let mut load_rate = vec![0.0; r];
            for i in 0..self.nodes {
                let w = gap_input[i * ne + j];
                if w == 0.0 {
                    continue;
                }
                let g = &self.gap[i * r..(i + 1) * r];
                for c in 0..r {
                    load[c] -= self.node_stiffness[i] * w * g[c];
                    load_rate[c] -= self.node_damping[i] * w * g[c];
                }
            }
            for c in 0..r {
                let minv = &self.inverse_mass.a[c * r..(c + 1) * r];
                e[(r + c) * 2 * ne + j] = dot(minv, &load);
                e[(r + c) * 2 * ne + ne + j] = dot(minv, &load_rate);
            }
        }
        let mut gap = Vec::with_capacity(self.nodes * n);
        let mut line_force = Vec::with_capacity(self.nodes * n);
        for i in 0..self.nodes {
            let g = &self.gap[i * r..(i + 1) * r];
            gap.extend(widen(g));
            let (k, c) = (self.node_stiffness[i], self.node_damping[i]);
            line_force.extend(g.iter().map(|x| k * x).chain(g.iter().map(|x| c * x)));
        }
        Linearised {
            a,
            b,
            e,
            encoder: [widen(&self.encoder[0]), widen(&self.encoder[1])],
            rocking: widen(&self.rocking),
            gap,
            line_force,
            centre: core::array::from_fn(|k| widen(&self.centre[k])),
            gap_input,
            node_stiffness: self.node_stiffness.clone(),
            node_damping: self.node_damping.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::dynamics_tests::rolls;
    use super::super::linalg::{generalized_eigen, solve_general, symmetric_eigen, Square};
    use super::super::plant::{dot, Plant};
    use super::super::statics::static_equilibrium;
    use super::super::tests::config;
    use super::Linearised;
    use crate::simulation::Simulation;

    const FORCE: f64 = 3000.0;

    /// Complex response (re, im) of ẋ = A·x + b·e^{iωt}: [[−A, −ωI], [ωI, −A]]·[re; im] = [b; 0].
    fn harmonic(a: &Square, b: &[f64], omega: f64) -> (Vec<f64>, Vec<f64>) {
        let n = a.n;
        let mut m = Square::zeros(2 * n);
        for i in 0..n {
            for j in 0..n {
                m.a[i * 2 * n + j] = -a.at(i, j);
                m.a[(n + i) * 2 * n + n + j] = -a.at(i, j);
            }
            m.a[i * 2 * n + n + i] = -omega;
            m.a[(n + i) * 2 * n + i] = omega;
        }
        let mut rhs = b.to_vec();
        rhs.extend(vec![0.0; n]);
        let x = solve_general(&m, &rhs).unwrap();
        (x[..n].to_vec(), x[n..].to_vec())
    }

    fn magnitude(row: &[f64], x: &(Vec<f64>, Vec<f64>)) -> (f64, f64) {
        (dot(row, &x.0), dot(row, &x.1))
    }

    /// Both drives pushing with half of a unit force: the common mode, as one lumped drive.
    fn common_mode(lin: &Linearised) -> Vec<f64> {
        (0..lin.a.n)
            .map(|i| 0.5 * (lin.b[2 * i] + lin.b[2 * i + 1]))
            .collect()
    }

    #[test]
    fn with_very_stiff_rolls_the_linearised_plant_responds_as_the_lumped_one() {
        // Motor force → encoder and → nip force, common mode against the lumped plant's
        // state matrix (B_L = 0: the plant the sampled loop closes around), through its modes
        // (8.5 Hz wound roll, 13.5 Hz contact roll, 30 Hz frame) and above the slider's; at
        // the lightly damped slider resonance itself a shift of its frequency by a fraction of
        // a percent moves the response by more (the eigenvalues: tests/python).
        let c = config(&rolls(1e4, ""));
        let mut lumped_config = c.clone();
        lumped_config.model = "lumped".into();
        let lumped = Simulation::new(&lumped_config).unwrap();
        let t = c.time.start;
        let a8 = lumped.plant.state_matrix(t, 0.0);
        let mut a_l = Square::zeros(8);
        for i in 0..8 {
            a_l.a[i * 8..(i + 1) * 8].copy_from_slice(&a8[i]);
        }
        let mut b_l = vec![0.0; 8];
        b_l[6] = -1.0 / c.plant.slider_mass;
        b_l[7] = 1.0 / c.plant.frame_mass;
        let (kn, bn) = (8e6, 5e3);
        let lin = Plant::new(&c, FORCE).unwrap().linearise();
        let b = common_mode(&lin);
        let n = lin.a.n;
        let nip: Vec<f64> = (0..n)
            .map(|j| {
                (0..lin.node_stiffness.len())
                    .map(|i| lin.line_force[i * n + j])
                    .sum()
            })
            .collect();
        let mean_encoder: Vec<f64> = (0..n)
            .map(|j| 0.5 * (lin.encoder[0][j] + lin.encoder[1][j]))
            .collect();
        for hz in [0.5, 5.0, 8.5, 10.0, 13.5, 30.0, 100.0, 250.0, 400.0] {
            let omega = 2.0 * core::f64::consts::PI * hz;
            let (xl, xd) = (harmonic(&a_l, &b_l, omega), harmonic(&lin.a, &b, omega));
            // Lumped: x_act = x_s − x_p, f_nip = (k + iωb)·(x_w − x_cw).
            let enc_l = (xl.0[2] - xl.0[3], xl.1[2] - xl.1[3]);
            let (dr, di) = (xl.0[0] - xl.0[1], xl.1[0] - xl.1[1]);
            let nip_l = (kn * dr - omega * bn * di, kn * di + omega * bn * dr);
            for (name, l, d) in [
                ("encoder", enc_l, magnitude(&mean_encoder, &xd)),
                ("nip force", nip_l, magnitude(&nip, &xd)),
            ] {
                let err = ((l.0 - d.0).powi(2) + (l.1 - d.1).powi(2)).sqrt();
                let size = (l.0 * l.0 + l.1 * l.1).sqrt();
                assert!(
                    err <= 0.01 * size,
                    "{name} at {hz} Hz: {d:?} vs lumped {l:?}"
                );
            }
        }
    }

    #[test]
    fn the_linearised_static_gain_is_the_static_equilibrium() {
        // −A⁻¹·B·[F/2, F/2]: the penetration at every node and the encoders of the static
        // analysis (`analyse static`) under F, on rolls that bend (line load 4 % uneven).
        let c = config(&rolls(1.0, ""));
        let plant = Plant::new(&c, FORCE).unwrap();
        let lin = plant.linearise();
        let n = lin.a.n;
        let b: Vec<f64> = common_mode(&lin).iter().map(|x| -FORCE * x).collect();
        let x = solve_general(&lin.a, &b).unwrap();
        let s = static_equilibrium(&plant.winder, FORCE).unwrap();
        let scale = s.penetration.iter().fold(0.0f64, |m, p| m.max(p.abs()));
        let spread = s
            .penetration
            .iter()
            .fold(0.0f64, |m, p| m.max((p - s.penetration[0]).abs()));
        assert!(
            spread > 1e-3 * scale,
            "the rolls bend: spread {spread:e} of {scale:e}"
        );
        for (i, p) in s.penetration.iter().enumerate() {
            let d = dot(&lin.gap[i * n..(i + 1) * n], &x);
            assert!(
                (d - p).abs() <= 1e-6 * scale,
                "node {i}: {d:e} vs static {p:e}"
            );
        }
        for side in 0..2 {
            let w = &plant.winder;
            let e = s.u[w.slider[side]] - s.u[w.frame[side]];
            let d = dot(&lin.encoder[side], &x);
            assert!(
                (d - e).abs() <= 1e-6 * e.abs(),
                "encoder {side}: {d:e} vs {e:e}"
            );
        }
    }

    #[test]
    fn with_very_stiff_rolls_the_undamped_eigenfrequencies_are_the_lumped_ones_within_1_percent() {
        // Undamped modes: the lumped K·φ = ω²·M·φ (K = −M·A₂₁, the masses from the state
        // matrix) against the reduced plant's −A₂₁ = K_r (M_r = I on a frozen winding).
        let c = config(&rolls(1e4, ""));
        let mut lumped_config = c.clone();
        lumped_config.model = "lumped".into();
        let a8 = Simulation::new(&lumped_config)
            .unwrap()
            .plant
            .state_matrix(c.time.start, 0.0);
        let m_cw = c.plant.contact_roll_mass;
        // A[5][0] = k/M_CW, A[4][1] = k/M_W.
        let m = [
            m_cw * a8[5][0] / a8[4][1],
            m_cw,
            c.plant.slider_mass,
            c.plant.frame_mass,
        ];
        let (mut k4, mut m4) = (Square::zeros(4), Square::zeros(4));
        for i in 0..4 {
            m4.a[i * 4 + i] = m[i];
            for j in 0..4 {
                k4.a[i * 4 + j] = -m[i] * a8[4 + i][j];
            }
        }
        let (lumped, _) = generalized_eigen(&k4, &m4).unwrap();
        let lin = Plant::new(&c, FORCE).unwrap().linearise();
        let r = lin.a.n / 2;
        let mut k = Square::zeros(r);
        for i in 0..r {
            for j in 0..r {
                k.a[i * r + j] = -lin.a.at(r + i, j);
            }
        }
        let (distributed, _) = symmetric_eigen(&k);
        for w2 in lumped {
            let nearest = distributed.iter().fold(f64::INFINITY, |m, d| {
                if (d - w2).abs() < (m - w2).abs() {
                    *d
                } else {
                    m
                }
            });
            let (f, g) = (w2.sqrt(), nearest.sqrt());
            assert!((f - g).abs() <= 0.01 * f, "ω {f} rad/s vs distributed {g}");
        }
    }
}
