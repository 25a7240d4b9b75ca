//! Euler–Bernoulli beam finite elements along the width y, bending in z: Hermite cubic
//! elements with the degrees of freedom (w, θ = dw/dy) at each node, consistent mass.
//! Element matrices (Przemieniecki; Cook et al., "Concepts and Applications of FEA", §2.5):
//! K_e = EI/L³·[12, 6L, −12, 6L; 6L, 4L², −6L, 2L²; −12, −6L, 12, −6L; 6L, 2L², −6L, 4L²],
//! M_e = ρA·L/420·[156, 22L, 54, −13L; 22L, 4L², 13L, −3L²; 54, 13L, 156, −22L;
//!                 −13L, −3L², −22L, 4L²].

use super::linalg::Square;

/// Degrees of freedom per node: displacement w (m) and rotation θ (rad).
pub const DOF_PER_NODE: usize = 2;

/// Stiffness matrix (4×4) of one element of length `l` (m) and bending stiffness `ei` (N·m²).
pub fn element_stiffness(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ei / (l * l * l);
    let (l1, l2) = (l, l * l);
    [
        [12.0 * c, 6.0 * l1 * c, -12.0 * c, 6.0 * l1 * c],
        [6.0 * l1 * c, 4.0 * l2 * c, -6.0 * l1 * c, 2.0 * l2 * c],
        [-12.0 * c, -6.0 * l1 * c, 12.0 * c, -6.0 * l1 * c],
        [6.0 * l1 * c, 2.0 * l2 * c, -6.0 * l1 * c, 4.0 * l2 * c],
    ]
}

/// Consistent mass matrix (4×4) of one element of length `l` (m), mass per length `mu` (kg/m).
pub fn element_mass(mu: f64, l: f64) -> [[f64; 4]; 4] {
    let c = mu * l / 420.0;
    let (l1, l2) = (l, l * l);
    [
        [156.0 * c, 22.0 * l1 * c, 54.0 * c, -13.0 * l1 * c],
        [22.0 * l1 * c, 4.0 * l2 * c, 13.0 * l1 * c, -3.0 * l2 * c],
        [54.0 * c, 13.0 * l1 * c, 156.0 * c, -22.0 * l1 * c],
        [-13.0 * l1 * c, -3.0 * l2 * c, -22.0 * l1 * c, 4.0 * l2 * c],
    ]
}

/// Hermite shape functions of an element of length `l` at ξ = s/l ∈ [0, 1]:
/// w(s) = N·[w1, θ1, w2, θ2].
pub fn shape(xi: f64, l: f64) -> [f64; 4] {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (-x2 + x3),
    ]
}

/// A beam on nodes equally spaced over [0, length], `elements` = nodes − 1, with bending
/// stiffness and mass per length per element.
#[derive(Clone, Debug)]
pub struct Beam {
    pub length: f64,
    pub nodes: usize,
    /// Per element: EI (N·m²) and mass per length (kg/m).
    pub bending_stiffness: Vec<f64>,
    pub mass_per_length: Vec<f64>,
}

impl Beam {
    pub fn element_length(&self) -> f64 {
        self.length / (self.nodes - 1) as f64
    }

    /// Position y (m) of node i.
    pub fn node_position(&self, i: usize) -> f64 {
        i as f64 * self.element_length()
    }

    pub fn dofs(&self) -> usize {
        DOF_PER_NODE * self.nodes
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f64 {
        self.mass_per_length.iter().sum::<f64>() * self.element_length()
    }

    /// Add this beam's stiffness and mass into global matrices at DOF offset `at`, with
    /// `extra_mass_per_length` (kg/m) on every element (the wound film on a mill roll).
    pub fn assemble(&self, at: usize, k: &mut Square, m: &mut Square, extra_mass_per_length: f64) {
        let l = self.element_length();
        for e in 0..self.nodes - 1 {
            let ke = element_stiffness(self.bending_stiffness[e], l);
            let me = element_mass(self.mass_per_length[e] + extra_mass_per_length, l);
            let base = at + DOF_PER_NODE * e;
            for i in 0..4 {
                for j in 0..4 {
                    k.add(base + i, base + j, ke[i][j]);
                    m.add(base + i, base + j, me[i][j]);
                }
            }
        }
    }

    /// Displacement w at position `y` as weights on the global DOFs (offset `at`): the
    /// interpolation by the Hermite shape functions, also the consistent load vector of a
    /// point force at y.
    pub fn point(&self, at: usize, y: f64) -> [(usize, f64); 4] {
        let l = self.element_length();
        let e = ((y / l).floor() as isize).clamp(0, self.nodes as isize - 2) as usize;
        let xi = (y - e as f64 * l) / l;
        let n = shape(xi, l);
        let base = at + DOF_PER_NODE * e;
        [
            (base, n[0]),
            (base + 1, n[1]),
            (base + 2, n[2]),
            (base + 3, n[3]),
        ]
    }

    /// Consistent load vector (added at DOF offset `at`) of a uniform line load `q` (N/m):
    /// q·L·[1/2, L/12, 1/2, −L/12] per element.
    pub fn add_uniform_load(&self, at: usize, q: f64, f: &mut [f64]) {
        let l = self.element_length();
        for e in 0..self.nodes - 1 {
            let base = at + DOF_PER_NODE * e;
            f[base] += q * l / 2.0;
            f[base + 1] += q * l * l / 12.0;
            f[base + 2] += q * l / 2.0;
            f[base + 3] -= q * l * l / 12.0;
        }
    }
}

/// Tributary width (m) of each of `nodes` equally spaced nodes over `length`: half an
/// element at the ends, a whole one inside (the line foundation lumped to the nodes).
pub fn tributary_widths(nodes: usize, length: f64) -> Vec<f64> {
    let l = length / (nodes - 1) as f64;
    (0..nodes)
        .map(|i| if i == 0 || i + 1 == nodes { l / 2.0 } else { l })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::linalg::{generalized_eigen, solve_spd};
    use super::*;

    /// Default node count of the distributed model.
    const NODES: usize = super::super::config::DEFAULT_NODES;
    const LENGTH: f64 = 10.0;
    const EI: f64 = 2.1e11 * 0.0125;
    const MU: f64 = 7850.0 * 0.12;

    fn uniform() -> Beam {
        Beam {
            length: LENGTH,
            nodes: NODES,
            bending_stiffness: vec![EI; NODES - 1],
            mass_per_length: vec![MU; NODES - 1],
        }
    }

    fn matrices(b: &Beam) -> (Square, Square) {
        let mut k = Square::zeros(b.dofs());
        let mut m = Square::zeros(b.dofs());
        b.assemble(0, &mut k, &mut m, 0.0);
        (k, m)
    }

    /// Remove the rows and columns of `fixed` DOFs (supports).
    fn constrain(a: &Square, fixed: &[usize]) -> Square {
        let keep: Vec<usize> = (0..a.n).filter(|i| !fixed.contains(i)).collect();
        let mut out = Square::zeros(keep.len());
        for (r, &i) in keep.iter().enumerate() {
            for (c, &j) in keep.iter().enumerate() {
                out.a[r * keep.len() + c] = a.at(i, j);
            }
        }
        out
    }

    fn frequencies(k: &Square, m: &Square) -> Vec<f64> {
        let (values, _) = generalized_eigen(k, m).unwrap();
        values
            .iter()
            .map(|v| v.max(0.0).sqrt() / (2.0 * core::f64::consts::PI))
            .collect()
    }

    /// f = (βL)²/(2π·L²)·√(EI/μ).
    fn euler_bernoulli(beta_l: f64) -> f64 {
        beta_l * beta_l / (2.0 * core::f64::consts::PI * LENGTH * LENGTH) * (EI / MU).sqrt()
    }

    #[test]
    fn free_free_eigenfrequencies_match_euler_bernoulli_within_half_a_percent() {
        let (k, m) = matrices(&uniform());
        let f = frequencies(&k, &m);
        // Two rigid-body modes (translation, rotation), then βL of cos βL·cosh βL = 1.
        assert!(f[1] < 1e-3 * f[2], "rigid modes {:?}", &f[..3]);
        let roots = [4.730041, 7.853205, 10.995608, 14.137165, 17.278760];
        for (i, beta_l) in roots.iter().enumerate() {
            let exact = euler_bernoulli(*beta_l);
            let err = (f[i + 2] - exact).abs() / exact;
            assert!(err < 0.005, "mode {}: {} Hz vs {exact} Hz", i + 1, f[i + 2]);
        }
    }

    #[test]
    fn simply_supported_eigenfrequencies_match_euler_bernoulli_within_half_a_percent() {
        let b = uniform();
        let (k, m) = matrices(&b);
        let fixed = [0, b.dofs() - 2];
        let f = frequencies(&constrain(&k, &fixed), &constrain(&m, &fixed));
        for n in 1..=5 {
            let exact = euler_bernoulli(n as f64 * core::f64::consts::PI);
            let err = (f[n - 1] - exact).abs() / exact;
            assert!(err < 0.005, "mode {n}: {} Hz vs {exact} Hz", f[n - 1]);
        }
    }

    /// Deflection at the middle of a simply supported beam under the load vector `f`.
    fn middle_deflection(b: &Beam, f: &[f64]) -> f64 {
        let (k, _) = matrices(b);
        let fixed = [0, b.dofs() - 2];
        let keep: Vec<usize> = (0..b.dofs()).filter(|i| !fixed.contains(i)).collect();
        let fr: Vec<f64> = keep.iter().map(|&i| f[i]).collect();
        let ur = solve_spd(&constrain(&k, &fixed), &fr).unwrap();
        let mut u = vec![0.0; b.dofs()];
        for (r, &i) in keep.iter().enumerate() {
            u[i] = ur[r];
        }
        b.point(0, LENGTH / 2.0)
            .iter()
            .map(|(i, w)| w * u[*i])
            .sum()
    }

    #[test]
    fn static_deflection_under_a_uniform_load_matches_beam_theory() {
        let b = uniform();
        let q = 3000.0;
        let mut f = vec![0.0; b.dofs()];
        b.add_uniform_load(0, q, &mut f);
        let exact = 5.0 * q * LENGTH.powi(4) / (384.0 * EI);
        let w = middle_deflection(&b, &f);
        assert!((w - exact).abs() / exact < 0.005, "{w} vs {exact}");
    }

    #[test]
    fn static_deflection_under_a_central_point_load_matches_beam_theory() {
        // An even node count puts the middle inside an element: the load is placed by the
        // shape functions, the deflection read by them.
        for nodes in [NODES, NODES + 1] {
            let mut b = uniform();
            b.nodes = nodes;
            b.bending_stiffness = vec![EI; nodes - 1];
            b.mass_per_length = vec![MU; nodes - 1];
            let p = 3000.0;
            let mut f = vec![0.0; b.dofs()];
            for (i, w) in b.point(0, LENGTH / 2.0) {
                f[i] += p * w;
            }
            let exact = p * LENGTH.powi(3) / (48.0 * EI);
            let w = middle_deflection(&b, &f);
            assert!((w - exact).abs() / exact < 0.005, "{nodes}: {w} vs {exact}");
        }
    }

    #[test]
    fn tributary_widths_add_up_to_the_length() {
        let t = tributary_widths(NODES, LENGTH);
        assert!((t.iter().sum::<f64>() - LENGTH).abs() < 1e-12);
    }
}
