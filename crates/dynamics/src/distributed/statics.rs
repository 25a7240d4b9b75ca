//! Static equilibrium of the distributed winder under the pressing force (paper Fig. 8): both
//! drives push their share toward the mill roll, the frames the other way; the film is a
//! unilateral foundation, so the set of closed nodes is iterated to convergence (an active
//! set: solve with the closed nodes' springs, open the nodes that pull, close the nodes that
//! penetrate, until the set stays).

use super::config::Coupling;
use super::linalg::solve_spd;
use super::model::Winder;
use crate::error::CoreError;

/// Most active-set iterations before giving up (each opens or closes at least one node).
const MAX_ITERATIONS: usize = 500;
/// Points per element where the penetration is searched for sign changes.
const SEARCH_POINTS: usize = 32;

#[derive(Clone, Debug)]
pub struct StaticSolution {
    /// Node positions y (m).
    pub y: Vec<f64>,
    /// Bending lines at the nodes (m, z from the unloaded state): contact roll (its shell),
    /// mill roll, and the inner shaft if any.
    pub contact_roll: Vec<f64>,
    pub mill_roll: Vec<f64>,
    pub shaft: Option<Vec<f64>>,
    /// Penetration (m) and line load (N/m) at the nodes.
    pub penetration: Vec<f64>,
    pub line_load: Vec<f64>,
    /// Forces of the tending-side and the drive-side drive (N, toward the mill roll).
    pub drive_forces: [f64; 2],
    /// Sum of the node forces (N).
    pub nip_force: f64,
    /// Stretches [y_start, y_end] (m) where the line is open, located between nodes on the
    /// interpolated penetration, and their total length (m).
    pub open_stretches: Vec<[f64; 2]>,
    pub opened_length: f64,
    pub iterations: usize,
    /// The full displacement vector (m, rad).
    pub u: Vec<f64>,
}

/// The static equilibrium of `w` under the total pressing force `force` (N).
pub fn static_equilibrium(w: &Winder, force: f64) -> Result<StaticSolution, CoreError> {
    let n = w.nodes;
    let mut closed = vec![true; n];
    let rocking = w.rocking_weights();
    let k_rock = match w.coupling {
        Coupling::Independent => 0.0,
        Coupling::Coupled => w.rocking_stiffness,
    };
    for iteration in 1..=MAX_ITERATIONS {
        let mut k = w.k.clone();
        let mut f = vec![0.0; w.dofs];
        for side in 0..2 {
            f[w.slider[side]] -= force / 2.0;
            f[w.frame[side]] += force / 2.0;
        }
        if k_rock > 0.0 {
            k.add_spring(&rocking, k_rock);
        }
        for i in (0..n).filter(|&i| closed[i]) {
            // Energy ½·k·(s·u + profile)²: stiffness k·s·sᵀ, load −k·profile·s.
            let s = w.gap_weights(i);
            let ki = w.node_stiffness(i);
            k.add_spring(&s, ki);
            for (j, v) in s {
                f[j] -= ki * w.profile[i] * v;
            }
        }
        let u = solve_spd(&k, &f).ok_or_else(|| {
            CoreError::Config(format!(
                "analyse static: no equilibrium with {} of {n} nodes closed (the contact \
                 roll floats: is the pressing force drive.force_set = {force} N positive?)",
                closed.iter().filter(|c| **c).count()
            ))
        })?;
        let delta: Vec<f64> = (0..n)
            .map(|i| w.profile[i] + w.gap_weights(i).iter().map(|(j, v)| v * u[*j]).sum::<f64>())
            .collect();
        let next: Vec<bool> = delta.iter().map(|d| *d > 0.0).collect();
        if next == closed {
            return Ok(solution(w, force, k_rock, u, delta, iteration));
        }
        closed = next;
    }
    Err(CoreError::Config(format!(
        "analyse static: the contact set did not settle in {MAX_ITERATIONS} iterations"
    )))
}

fn solution(
    w: &Winder,
    force: f64,
    k_rock: f64,
    u: Vec<f64>,
    delta: Vec<f64>,
    iterations: usize,
) -> StaticSolution {
    let n = w.nodes;
    let line_load: Vec<f64> = delta
        .iter()
        .map(|d| w.line_stiffness * d.max(0.0))
        .collect();
    let nip_force = (0..n)
        .map(|i| w.node_stiffness(i) * delta[i].max(0.0))
        .sum();
    let r: f64 = w.rocking_weights().iter().map(|(j, v)| v * u[*j]).sum();
    let diff = k_rock * r / 2.0;
    let stretches = open_stretches(w, &u);
    StaticSolution {
        y: w.y.clone(),
        contact_roll: (0..n).map(|i| u[w.contact_node(i)]).collect(),
        mill_roll: (0..n).map(|i| u[w.mill_node(i)]).collect(),
        shaft: w.shaft_at.map(|at| (0..n).map(|i| u[at + 2 * i]).collect()),
        penetration: delta,
        line_load,
        drive_forces: [force / 2.0 + diff, force / 2.0 - diff],
        nip_force,
        // fold from +0: an empty f64 sum is −0.
        opened_length: stretches.iter().fold(0.0, |a, s| a + (s[1] - s[0])),
        open_stretches: stretches,
        iterations,
        u,
    }
}

/// Where the interpolated penetration is negative: sign changes on a fine grid, each located
/// by bisection.
fn open_stretches(w: &Winder, u: &[f64]) -> Vec<[f64; 2]> {
    let points = SEARCH_POINTS * (w.nodes - 1);
    let at = |k: usize| w.width * k as f64 / points as f64;
    let g = |y: f64| w.penetration_at(y, u);
    let locate = |a: f64, b: f64| {
        let (mut lo, mut hi) = (a, b);
        let open_lo = g(lo) <= 0.0;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (g(mid) <= 0.0) == open_lo {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let mut out = Vec::new();
    let mut start = if g(0.0) <= 0.0 { Some(0.0) } else { None };
    for k in 0..points {
        let (a, b) = (at(k), at(k + 1));
        let (open_a, open_b) = (g(a) <= 0.0, g(b) <= 0.0);
        if open_a != open_b {
            let y = locate(a, b);
            match start.take() {
                Some(s) => out.push([s, y]),
                None => start = Some(y),
            }
        }
    }
    if let Some(s) = start {
        out.push([s, w.width]);
    }
    out
}
