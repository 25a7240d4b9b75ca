//! Modal reduction with static correction (docs/distributed.md, "Reduction"). The full FE
//! winder has element modes above 100 kHz; a time step for them would cost real time. The
//! displacement is written u = Ψ·q with Ritz vectors Ψ:
//! - the modes of the winder with the whole contact line closed, up to the cut-off frequency;
//! - static corrections: the closed winder's static response K_c⁻¹·F to the loads that act,
//!   which the kept modes represent only in part: the contact line's loads in the shapes of
//!   Legendre polynomials along the width (a line opening at the edges or in the middle is
//!   such a load change), each excitation at its position, each drive's force pair on slider
//!   and frame;
//! - the static equilibrium under the pressing force (so the run starts exactly at rest).
//!
//! Ψ is made M-orthonormal (Gram–Schmidt in the mass inner product, vectors that add nothing
//! dropped). The reduced structure is M_r = I, K_r = Ψᵀ·K·Ψ, C_r = Ψᵀ·C·Ψ; the contact law
//! stays at the physical nodes: the node gaps are rows of Ψ, the node forces come back by Ψᵀ.

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use super::linalg::{generalized_eigen, solve_spd, Square};
use super::model::Winder;
use crate::error::CoreError;

/// Legendre polynomials P_0..P_{LINE_SHAPES−1} of the contact-line load corrections.
pub const LINE_SHAPES: usize = 9;
/// A Ritz vector whose M-norm falls below this fraction after orthogonalisation adds nothing.
const DROP: f64 = 1e-6;

/// A reduced basis: `vectors[j]` is the j-th Ritz vector over the full DOFs.
#[derive(Clone, Debug)]
pub struct Reduction {
    pub vectors: Vec<Vec<f64>>,
    /// Reduced stiffness and damping of the structure without the contact line (r×r);
    /// the reduced mass is the identity.
    pub k: Square,
    pub c: Square,
    /// Kept modes of the closed winder (the rest of the basis are static corrections).
    pub modes: usize,
}

/// Legendre polynomial P_n(x), by the three-term recurrence.
fn legendre(n: usize, x: f64) -> f64 {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return p0;
    }
    for k in 1..n {
        let p2 = ((2 * k + 1) as f64 * x * p1 - k as f64 * p0) / (k + 1) as f64;
        p0 = p1;
        p1 = p2;
    }
    p1
}

/// The stiffness of the winder with the whole contact line closed (and the coupled drives'
/// rocking stiffness): the reference system of the reduction.
pub fn closed_stiffness(w: &Winder, rocking_stiffness: f64) -> Square {
    let mut k = w.k.clone();
    for i in 0..w.nodes {
        k.add_spring(&w.gap_weights(i), w.node_stiffness(i));
    }
    if rocking_stiffness > 0.0 {
        k.add_spring(&w.rocking_weights(), rocking_stiffness);
    }
    k
}

/// The load patterns of the static corrections (see the module's documentation).
/// `points` are (weights on the DOFs) of each excitation.
pub fn load_patterns(w: &Winder, points: &[Vec<(usize, f64)>]) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for n in 0..LINE_SHAPES {
        let mut f = vec![0.0; w.dofs];
        for i in 0..w.nodes {
            let xi = 2.0 * w.y[i] / w.width - 1.0;
            for (j, v) in w.gap_weights(i) {
                f[j] += legendre(n, xi) * w.node_width[i] * v;
            }
        }
        out.push(f);
    }
    for side in 0..2 {
        let mut f = vec![0.0; w.dofs];
        for (j, v) in w.encoder_weights(side) {
            f[j] += v;
        }
        out.push(f);
    }
    for p in points {
        let mut f = vec![0.0; w.dofs];
        for &(j, v) in p {
            f[j] += v;
        }
        out.push(f);
    }
    out
}

fn m_dot(m: &Square, a: &[f64], b: &[f64]) -> f64 {
    let mb = m.mul_vec(b);
    a.iter().zip(&mb).map(|(x, y)| x * y).sum()
}

/// Reduce `w` keeping the closed winder's modes up to `cutoff_hz`, the static corrections of
/// `patterns` and the vectors `extra` (the static equilibrium).
pub fn reduce(
    w: &Winder,
    cutoff_hz: f64,
    rocking_stiffness: f64,
    patterns: &[Vec<f64>],
    extra: &[Vec<f64>],
) -> Result<Reduction, CoreError> {
    let kc = closed_stiffness(w, rocking_stiffness);
    let singular = || {
        CoreError::Config(
            "distributed: the winder with the whole line closed is not held (check the \
             bearing and film stiffnesses)"
                .into(),
        )
    };
    let (values, phi) = generalized_eigen(&kc, &w.m).ok_or_else(singular)?;
    let omega_cut = 2.0 * core::f64::consts::PI * cutoff_hz;
    let n = w.dofs;
    let mut vectors: Vec<Vec<f64>> = Vec::new();
    for (j, lambda) in values.iter().enumerate() {
        if *lambda > omega_cut * omega_cut {
            break;
        }
        vectors.push((0..n).map(|i| phi.at(i, j)).collect());
    }
    let modes = vectors.len();
    let mut candidates: Vec<Vec<f64>> = Vec::new();
    for f in patterns {
        candidates.push(solve_spd(&kc, f).ok_or_else(singular)?);
    }
    candidates.extend(extra.iter().cloned());
    for mut v in candidates {
        let norm0 = m_dot(&w.m, &v, &v).sqrt();
        if norm0.is_nan() || norm0 <= 0.0 {
            continue;
        }
        // Twice: Gram–Schmidt loses orthogonality in one pass.
        for _ in 0..2 {
            for b in &vectors {
                let c = m_dot(&w.m, b, &v);
                for (x, y) in v.iter_mut().zip(b) {
                    *x -= c * y;
                }
            }
        }
        let norm = m_dot(&w.m, &v, &v).sqrt();
        if norm > DROP * norm0 {
            v.iter_mut().for_each(|x| *x /= norm);
            vectors.push(v);
        }
    }
    let r = vectors.len();
    let project = |a: &Square| {
        let av: Vec<Vec<f64>> = vectors.iter().map(|v| a.mul_vec(v)).collect();
        let mut out = Square::zeros(r);
        for i in 0..r {
            for j in 0..r {
                out.a[i * r + j] = vectors[i].iter().zip(&av[j]).map(|(x, y)| x * y).sum();
            }
        }
        // Symmetrise away the round-off.
        for i in 0..r {
            for j in 0..i {
                let s = 0.5 * (out.at(i, j) + out.at(j, i));
                out.a[i * r + j] = s;
                out.a[j * r + i] = s;
            }
        }
        out
    };
    Ok(Reduction {
        k: project(&w.k),
        c: project(&w.c),
        vectors,
        modes,
    })
}

impl Reduction {
    pub fn size(&self) -> usize {
        self.vectors.len()
    }

    /// The row of DOF `dof` over the reduced coordinates: u[dof] = row·q.
    pub fn row(&self, dof: usize) -> Vec<f64> {
        self.vectors.iter().map(|v| v[dof]).collect()
    }

    /// Weights on the DOFs (a sparse combination) as a row over the reduced coordinates.
    pub fn combination(&self, weights: &[(usize, f64)]) -> Vec<f64> {
        self.vectors
            .iter()
            .map(|v| weights.iter().map(|(j, c)| c * v[*j]).sum())
            .collect()
    }

    /// Reduced coordinates of a full displacement u: q = Ψᵀ·M·u (exact for u in the span).
    pub fn coordinates(&self, m: &Square, u: &[f64]) -> Vec<f64> {
        let mu = m.mul_vec(u);
        self.vectors
            .iter()
            .map(|v| v.iter().zip(&mu).map(|(a, b)| a * b).sum())
            .collect()
    }

    /// Full displacement u = Ψ·q.
    pub fn expand(&self, q: &[f64]) -> Vec<f64> {
        let n = self.vectors.first().map_or(0, Vec::len);
        let mut u = vec![0.0; n];
        for (v, qj) in self.vectors.iter().zip(q) {
            for (x, y) in u.iter_mut().zip(v) {
                *x += qj * y;
            }
        }
        u
    }
}
