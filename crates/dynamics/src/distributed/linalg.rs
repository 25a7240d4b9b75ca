//! Small dense linear algebra for the beam models (a few hundred degrees of freedom, built once
//! per scenario): row-major square matrices, Cholesky solves, and the generalized symmetric
//! eigenproblem K·φ = ω²·M·φ by Householder tridiagonalisation and the implicit QL method
//! (EISPACK tred2/tql2, as in JAMA).

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

/// A dense n×n matrix, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Square {
    pub n: usize,
    pub a: Vec<f64>,
}

impl Square {
    pub fn zeros(n: usize) -> Self {
        Square {
            n,
            a: vec![0.0; n * n],
        }
    }

    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }

    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        self.a[i * self.n + j] += v;
    }

    /// y = A·x.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| {
                let row = &self.a[i * self.n..(i + 1) * self.n];
                row.iter().zip(x).map(|(a, b)| a * b).sum()
            })
            .collect()
    }

    /// A spring of stiffness `k` on the generalized displacement `s·u` (s a sparse list of
    /// (dof, weight)): adds k·s·sᵀ. A spring between two points is s = [(a, 1), (b, −1)].
    pub fn add_spring(&mut self, s: &[(usize, f64)], k: f64) {
        for &(i, wi) in s {
            for &(j, wj) in s {
                self.add(i, j, k * wi * wj);
            }
        }
    }
}

/// Lower Cholesky factor L of a symmetric positive definite A (A = L·Lᵀ), or None if A is
/// not positive definite (a free body: a floating roll, a line fully open).
pub fn cholesky(a: &Square) -> Option<Square> {
    let n = a.n;
    let mut l = Square::zeros(n);
    for j in 0..n {
        let mut d = a.at(j, j);
        for k in 0..j {
            d -= l.at(j, k) * l.at(j, k);
        }
        // Relative pivot guard: a pivot lost in the round-off of its diagonal is singular.
        if d.is_nan() || d <= 1e-13 * a.at(j, j).abs() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        l.a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a.at(i, j);
            for k in 0..j {
                s -= l.at(i, k) * l.at(j, k);
            }
            l.a[i * n + j] = s / d;
        }
    }
    Some(l)
}

/// Solve L·x = b in place (forward substitution).
pub fn solve_lower(l: &Square, b: &mut [f64]) {
    for i in 0..l.n {
        let mut s = b[i];
        for k in 0..i {
            s -= l.at(i, k) * b[k];
        }
        b[i] = s / l.at(i, i);
    }
}

/// Solve Lᵀ·x = b in place (back substitution).
pub fn solve_upper_transposed(l: &Square, b: &mut [f64]) {
    for i in (0..l.n).rev() {
        let mut s = b[i];
        for k in i + 1..l.n {
            s -= l.at(k, i) * b[k];
        }
        b[i] = s / l.at(i, i);
    }
}

/// x with A·x = b for a symmetric positive definite A, or None if A is not.
pub fn solve_spd(a: &Square, b: &[f64]) -> Option<Vec<f64>> {
    let l = cholesky(a)?;
    let mut x = b.to_vec();
    solve_lower(&l, &mut x);
    solve_upper_transposed(&l, &mut x);
    Some(x)
}

/// x with A·x = b for a general square A, by Gaussian elimination with partial pivoting, or
/// None if A is singular.
pub fn solve_general(a: &Square, b: &[f64]) -> Option<Vec<f64>> {
    let n = a.n;
    let mut m = a.a.clone();
    let mut x = b.to_vec();
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&i, &j| m[i * n + col].abs().total_cmp(&m[j * n + col].abs()))?;
        if m[pivot * n + col] == 0.0 {
            return None;
        }
        if pivot != col {
            for j in 0..n {
                m.swap(col * n + j, pivot * n + j);
            }
            x.swap(col, pivot);
        }
        for i in col + 1..n {
            let factor = m[i * n + col] / m[col * n + col];
            if factor != 0.0 {
                for j in col..n {
                    m[i * n + j] -= factor * m[col * n + j];
                }
                x[i] -= factor * x[col];
            }
        }
    }
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| m[i * n + j] * x[j]).sum();
        x[i] = (x[i] - s) / m[i * n + i];
    }
    Some(x)
}

/// Eigenvalues (ascending) and eigenvectors (columns of the returned matrix, orthonormal) of a
/// symmetric matrix.
pub fn symmetric_eigen(a: &Square) -> (Vec<f64>, Square) {
    let n = a.n;
    let mut v: Vec<Vec<f64>> = (0..n).map(|i| a.a[i * n..(i + 1) * n].to_vec()).collect();
    let mut d = vec![0.0; n];
    let mut e = vec![0.0; n];
    if n == 0 {
        return (d, Square::zeros(0));
    }
    tred2(&mut v, &mut d, &mut e);
    tql2(&mut v, &mut d, &mut e);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| d[i].total_cmp(&d[j]));
    let mut vectors = Square::zeros(n);
    for (col, &k) in order.iter().enumerate() {
        for row in 0..n {
            vectors.a[row * n + col] = v[row][k];
        }
    }
    (order.iter().map(|&k| d[k]).collect(), vectors)
}

/// Householder reduction to tridiagonal form (EISPACK tred2).
fn tred2(v: &mut [Vec<f64>], d: &mut [f64], e: &mut [f64]) {
    let n = d.len();
    d[..n].copy_from_slice(&v[n - 1][..n]);
    for i in (1..n).rev() {
        let mut scale = 0.0;
        let mut h = 0.0;
        for k in 0..i {
            scale += d[k].abs();
        }
        if scale == 0.0 {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = v[i - 1][j];
                v[i][j] = 0.0;
                v[j][i] = 0.0;
            }
        } else {
            for k in 0..i {
                d[k] /= scale;
                h += d[k] * d[k];
            }
            let mut f = d[i - 1];
            let mut g = h.sqrt();
            if f > 0.0 {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for j in 0..i {
                e[j] = 0.0;
            }
            for j in 0..i {
                f = d[j];
                v[j][i] = f;
                g = e[j] + v[j][j] * f;
                for k in j + 1..i {
                    g += v[k][j] * d[k];
                    e[k] += v[k][j] * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for j in 0..i {
                e[j] /= h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                for k in j..i {
                    v[k][j] -= f * e[k] + g * d[k];
                }
                d[j] = v[i - 1][j];
                v[i][j] = 0.0;
            }
        }
        d[i] = h;
    }
    for i in 0..n - 1 {
        v[n - 1][i] = v[i][i];
        v[i][i] = 1.0;
        let h = d[i + 1];
        if h != 0.0 {
            for k in 0..=i {
                d[k] = v[k][i + 1] / h;
            }
            for j in 0..=i {
                let mut g = 0.0;
                for k in 0..=i {
                    g += v[k][i + 1] * v[k][j];
                }
                for k in 0..=i {
                    v[k][j] -= g * d[k];
                }
            }
        }
        for k in 0..=i {
            v[k][i + 1] = 0.0;
        }
    }
    for j in 0..n {
        d[j] = v[n - 1][j];
        v[n - 1][j] = 0.0;
    }
    v[n - 1][n - 1] = 1.0;
    e[0] = 0.0;
}

/// Implicit QL on the tridiagonal form, accumulating the eigenvectors (EISPACK tql2).
fn tql2(v: &mut [Vec<f64>], d: &mut [f64], e: &mut [f64]) {
    let n = d.len();
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    let mut f = 0.0;
    let mut tst1: f64 = 0.0;
    let eps = f64::EPSILON;
    for l in 0..n {
        tst1 = tst1.max(d[l].abs() + e[l].abs());
        let mut m = l;
        while m < n - 1 && e[m].abs() > eps * tst1 {
            m += 1;
        }
        if m > l {
            for _ in 0..100 {
                let mut g = d[l];
                let mut p = (d[l + 1] - g) / (2.0 * e[l]);
                let mut r = p.hypot(1.0);
                if p < 0.0 {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for i in l + 2..n {
                    d[i] -= h;
                }
                f += h;
                p = d[m];
                let mut c = 1.0;
                let mut c2 = c;
                let mut c3 = c;
                let el1 = e[l + 1];
                let mut s = 0.0;
                let mut s2 = 0.0;
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = p.hypot(e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    for row in v.iter_mut() {
                        h = row[i + 1];
                        row[i + 1] = s * row[i] + c * h;
                        row[i] = c * row[i] - s * h;
                    }
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                if e[l].abs() <= eps * tst1 {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = 0.0;
    }
}

/// Generalized eigenproblem K·φ = λ·M·φ (K symmetric, M symmetric positive definite):
/// λ ascending and φ as columns, M-orthonormal (φᵀ·M·φ = I), or None if M is not positive
/// definite. By M = L·Lᵀ: (L⁻¹·K·L⁻ᵀ)·y = λ·y, φ = L⁻ᵀ·y.
pub fn generalized_eigen(k: &Square, m: &Square) -> Option<(Vec<f64>, Square)> {
    let n = k.n;
    let l = cholesky(m)?;
    // C = L⁻¹·K·L⁻ᵀ: columns of L⁻¹·K, then rows.
    let mut c = Square::zeros(n);
    let mut col = vec![0.0; n];
    for j in 0..n {
        for i in 0..n {
            col[i] = k.at(i, j);
        }
        solve_lower(&l, &mut col);
        for i in 0..n {
            c.a[i * n + j] = col[i];
        }
    }
    for i in 0..n {
        let row = &mut c.a[i * n..(i + 1) * n];
        solve_lower(&l, row);
    }
    // Symmetrise away the round-off.
    for i in 0..n {
        for j in 0..i {
            let s = 0.5 * (c.at(i, j) + c.at(j, i));
            c.a[i * n + j] = s;
            c.a[j * n + i] = s;
        }
    }
    let (values, y) = symmetric_eigen(&c);
    let mut phi = Square::zeros(n);
    for j in 0..n {
        for i in 0..n {
            col[i] = y.at(i, j);
        }
        solve_upper_transposed(&l, &mut col);
        for i in 0..n {
            phi.a[i * n + j] = col[i];
        }
    }
    Some((values, phi))
}

/// C = A·B.
pub fn mul(a: &Square, b: &Square) -> Square {
    let n = a.n;
    let mut c = Square::zeros(n);
    for i in 0..n {
        for k in 0..n {
            let aik = a.a[i * n + k];
            if aik == 0.0 {
                continue;
            }
            let (row_b, row_c) = (&b.a[k * n..(k + 1) * n], &mut c.a[i * n..(i + 1) * n]);
            for (x, y) in row_c.iter_mut().zip(row_b) {
                *x += aik * y;
            }
        }
    }
    c
}

/// Diagonal D (powers of two, so exact) with D⁻¹·A·D's off-diagonal row and column norms
/// balanced (Parlett–Reinsch, as LAPACK's gebal). The closed line's system mixes positions,
/// velocities (K/M ~ 1e10 s⁻²) and inputs in metres against newtons: balanced, its norm falls
/// from ~ω²T to ~ωT and scaling and squaring needs about 15 squarings fewer, each of which
/// doubles the round-off.
fn balance(a: &mut Square) -> Vec<f64> {
    let n = a.n;
    let mut d = vec![1.0; n];
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                c += a.at(j, i).abs();
                r += a.at(i, j).abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (total, mut f) = (c + r, 1.0);
            while c < r / 2.0 {
                (c, r, f) = (c * 2.0, r / 2.0, f * 2.0);
            }
            while c >= r * 2.0 {
                (c, r, f) = (c / 2.0, r * 2.0, f / 2.0);
            }
            if c + r < 0.95 * total {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    a.a[i * n + j] /= f;
                    a.a[j * n + i] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// Matrix exponential e^A of a dense matrix of any order: balanced (e^A = D·e^{D⁻¹AD}·D⁻¹),
/// then scaling and squaring with a Taylor polynomial: A/2^s has ‖·‖₁ ≤ 1/2, where 18 terms
/// leave a remainder below 0.5¹⁹/19! ≈ 2e-23 (relative). Built once per parameter refresh of
/// the exact stepper.
pub fn expm(a: &Square) -> Square {
    let mut b = a.clone();
    let d = balance(&mut b);
    let mut e = expm_unbalanced(&b);
    let n = a.n;
    for i in 0..n {
        for j in 0..n {
            e.a[i * n + j] *= d[i] / d[j];
        }
    }
    e
}

fn expm_unbalanced(a: &Square) -> Square {
    let n = a.n;
    let norm = (0..n)
        .map(|j| (0..n).map(|i| a.at(i, j).abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scale = 0.5f64.powi(s);
    let x = Square {
        n,
        a: a.a.iter().map(|v| v * scale).collect(),
    };
    // Horner: I + X(I + X/2(I + X/3(...))).
    let mut e = Square::zeros(n);
    for i in 0..n {
        e.a[i * n + i] = 1.0;
    }
    for k in (1..=18).rev() {
        let mut t = mul(&x, &e);
        t.a.iter_mut().for_each(|v| *v /= k as f64);
        for i in 0..n {
            t.a[i * n + i] += 1.0;
        }
        e = t;
    }
    for _ in 0..s {
        e = mul(&e, &e);
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_rows(rows: &[&[f64]]) -> Square {
        let n = rows.len();
        Square {
            n,
            a: rows.iter().flat_map(|r| r.iter().copied()).collect(),
        }
    }

    #[test]
    fn eigenpairs_of_a_symmetric_matrix_satisfy_their_equation() {
        // The second-difference matrix: λ_k = 2 − 2·cos(kπ/(n+1)).
        let n = 12;
        let mut a = Square::zeros(n);
        for i in 0..n {
            a.add(i, i, 2.0);
            if i + 1 < n {
                a.add(i, i + 1, -1.0);
                a.add(i + 1, i, -1.0);
            }
        }
        let (values, vectors) = symmetric_eigen(&a);
        for (k, lambda) in values.iter().enumerate() {
            let exact = 2.0 - 2.0 * ((k + 1) as f64 * core::f64::consts::PI / 13.0).cos();
            assert!((lambda - exact).abs() < 1e-12, "{k}: {lambda} vs {exact}");
            let v: Vec<f64> = (0..n).map(|i| vectors.at(i, k)).collect();
            let av = a.mul_vec(&v);
            for i in 0..n {
                assert!((av[i] - lambda * v[i]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn generalized_modes_are_mass_orthonormal() {
        let k = from_rows(&[&[4.0, -2.0, 0.0], &[-2.0, 4.0, -2.0], &[0.0, -2.0, 2.0]]);
        let m = from_rows(&[&[2.0, 0.5, 0.0], &[0.5, 2.0, 0.0], &[0.0, 0.0, 1.0]]);
        let (values, phi) = generalized_eigen(&k, &m).unwrap();
        for a in 0..3 {
            let pa: Vec<f64> = (0..3).map(|i| phi.at(i, a)).collect();
            let (kp, mp) = (k.mul_vec(&pa), m.mul_vec(&pa));
            for i in 0..3 {
                assert!((kp[i] - values[a] * mp[i]).abs() < 1e-12);
            }
            for b in 0..3 {
                let pb: Vec<f64> = (0..3).map(|i| phi.at(i, b)).collect();
                let dot: f64 = pb.iter().zip(&mp).map(|(x, y)| x * y).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_exponential_of_a_rotation_generator_is_the_rotation() {
        // e^{[[0, w], [-w, 0]]·t} = [[cos, sin], [-sin, cos]], here over many turns.
        let (w, t) = (2.0 * core::f64::consts::PI * 13.5, 0.37);
        let a = from_rows(&[&[0.0, w * t], &[-w * t, 0.0]]);
        let e = expm(&a);
        let (c, s) = ((w * t).cos(), (w * t).sin());
        for (got, want) in e.a.iter().zip([c, s, -s, c]) {
            assert!((got - want).abs() < 1e-11, "{got} vs {want}");
        }
    }

    #[test]
    fn a_singular_matrix_has_no_cholesky_factor() {
        let k = from_rows(&[&[1.0, -1.0], &[-1.0, 1.0]]);
        assert!(cholesky(&k).is_none());
        assert!(solve_spd(&k, &[1.0, 0.0]).is_none());
    }
}
