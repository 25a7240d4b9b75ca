//! The matrix exponential e^A of a small dense matrix: balancing by powers of two, scaling and
//! squaring with the Padé [13/13] approximant (Higham 2005, "The scaling and squaring method
//! for the matrix exponential revisited", Alg. 2.3, θ₁₃ = 5.37). Fixed-size arrays, no
//! allocation. Used to build the exact transition matrix of the in-contact plant over one
//! controller sample (`crate::exact`); a held input u is handled by Van Loan's block trick,
//! e^{[[A, B], [0, 0]]·T} = [[Φ, Γ], [0, I]] with Φ = e^{AT}, Γ = ∫₀ᵀ e^{As} ds·B. The plant
//! needs only a few rows of such a mostly zero matrix: `exp_rows` sums those rows' Taylor
//! series over its nonzero entries (for balanced norms up to 1, `expm` above).

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

pub type Matrix<const N: usize> = [[f64; N]; N];

/// Padé [13/13] coefficients b_0..b_13 (Higham 2005, Table 2.3 / eq. 2.1).
const PADE13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
/// ‖A‖₁ up to which Padé [13/13] is accurate to the unit round-off without scaling.
const THETA13: f64 = 5.371920351148152;
/// Lower degrees m = 3, 5, 7, 9 with their θ_m and coefficients (Higham 2005, Table 2.3):
/// a matrix of small norm (the plant over one sample, balanced: ‖A·T‖₁ ≈ 0.8) needs fewer
/// products for the same accuracy.
const PADE_LOW: [(f64, &[f64]); 4] = [
    (1.495585217958292e-2, &[120.0, 60.0, 12.0, 1.0]),
    (
        2.53939833006323e-1,
        &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
    ),
    (
        9.504178996162932e-1,
        &[
            17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
        ],
    ),
    (
        2.097847961257068e0,
        &[
            17643225600.0,
            8821612800.0,
            2075673600.0,
            302702400.0,
            30270240.0,
            2162160.0,
            110880.0,
            3960.0,
            90.0,
            1.0,
        ],
    ),
];

/// a·b.
pub fn mul<const N: usize>(a: &Matrix<N>, b: &Matrix<N>) -> Matrix<N> {
    let mut c = [[0.0; N]; N];
    for i in 0..N {
        for k in 0..N {
            let aik = a[i][k];
            if aik != 0.0 {
                for j in 0..N {
                    c[i][j] += aik * b[k][j];
                }
            }
        }
    }
    c
}

/// Σ cᵢ·Mᵢ (+ c_I·I).
fn combine<const N: usize>(terms: &[(f64, &Matrix<N>)], c_identity: f64) -> Matrix<N> {
    let mut out = [[0.0; N]; N];
    for (c, m) in terms {
        for i in 0..N {
            for j in 0..N {
                out[i][j] += c * m[i][j];
            }
        }
    }
    for (i, row) in out.iter_mut().enumerate() {
        row[i] += c_identity;
    }
    out
}

fn norm1<const N: usize>(a: &Matrix<N>) -> f64 {
    (0..N)
        .map(|j| (0..N).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// X with a·X = b, by LU with partial pivoting. `a` is well conditioned here (the Padé
/// denominator of a scaled matrix of norm ≤ θ₁₃).
fn solve<const N: usize>(mut a: Matrix<N>, mut b: Matrix<N>) -> Matrix<N> {
    for k in 0..N {
        let p = (k..N)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap_or(k);
        a.swap(k, p);
        b.swap(k, p);
        let pivot = a[k][k];
        for i in k + 1..N {
            let f = a[i][k] / pivot;
            if f != 0.0 {
                for j in k..N {
                    a[i][j] -= f * a[k][j];
                }
                for j in 0..N {
                    b[i][j] -= f * b[k][j];
                }
            }
        }
    }
    for k in (0..N).rev() {
        for j in 0..N {
            let mut s = b[k][j];
            for i in k + 1..N {
                s -= a[k][i] * b[i][j];
            }
            b[k][j] = s / a[k][k];
        }
    }
    b
}

/// The power of two f by which a state's column (off-diagonal sum c) is scaled up and its row
/// (sum r) down in one balancing sweep, if that shrinks c + r by 5 % (Parlett & Reinsch);
/// None for an empty row or column or too small a gain.
fn balancing_factor(c: f64, r: f64) -> Option<f64> {
    if c == 0.0 || r == 0.0 {
        return None;
    }
    let s = c + r;
    let (mut f, mut c2) = (1.0, c);
    while c2 < r / 2.0 {
        f *= 2.0;
        c2 *= 4.0;
    }
    while c2 >= r * 2.0 {
        f /= 2.0;
        c2 /= 4.0;
    }
    ((c2 + r) / f < 0.95 * s).then_some(f)
}

/// Diagonal similarity D⁻¹·A·D with D a power of two per state (exact in floating point;
/// Parlett & Reinsch): positions, speeds and forces of a plant differ by many decades, which
/// would otherwise inflate ‖A‖ and the number of squarings.
fn balance<const N: usize>(a: &mut Matrix<N>) -> [f64; N] {
    let mut d = [1.0; N];
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..N {
            let c: f64 = (0..N).filter(|&j| j != i).map(|j| a[j][i].abs()).sum();
            let r: f64 = (0..N).filter(|&j| j != i).map(|j| a[i][j].abs()).sum();
            if let Some(f) = balancing_factor(c, r) {
                converged = false;
                d[i] *= f;
                for j in 0..N {
                    a[i][j] /= f;
                    a[j][i] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// U, V of Padé [13/13] for B scaled by 2^-s (B is scaled in place), and s.
fn pade13<const N: usize>(b: &mut Matrix<N>, norm: f64) -> (Matrix<N>, Matrix<N>, i32) {
    let squarings = if norm > THETA13 {
        (norm / THETA13).log2().ceil() as i32
    } else {
        0
    };
    let scale = 0.5f64.powi(squarings);
    for row in b.iter_mut() {
        for v in row.iter_mut() {
            *v *= scale;
        }
    }
    let p = &PADE13;
    let b2 = mul(b, b);
    let b4 = mul(&b2, &b2);
    let b6 = mul(&b4, &b2);
    let u_inner = combine(&[(p[13], &b6), (p[11], &b4), (p[9], &b2)], 0.0);
    let u_outer = combine(&[(p[7], &b6), (p[5], &b4), (p[3], &b2)], p[1]);
    let u = mul(
        b,
        &combine(&[(1.0, &mul(&b6, &u_inner)), (1.0, &u_outer)], 0.0),
    );
    let v_inner = combine(&[(p[12], &b6), (p[10], &b4), (p[8], &b2)], 0.0);
    let v_outer = combine(&[(p[6], &b6), (p[4], &b4), (p[2], &b2)], p[0]);
    let v = combine(&[(1.0, &mul(&b6, &v_inner)), (1.0, &v_outer)], 0.0);
    (u, v, squarings)
}

/// The nonzero entries of a matrix row by row, as (row, column, value): the augmented plant
/// is mostly zero (about 41 of its 529 entries with one oscillator).
pub type Entry = (usize, usize, f64);
pub type Entries = Vec<Entry>;

pub fn nonzeros<const N: usize>(a: &Matrix<N>) -> Entries {
    let mut entries = Vec::with_capacity(4 * N);
    for (i, row) in a.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if v != 0.0 {
                entries.push((i, j, v));
            }
        }
    }
    entries
}

/// r·M over M's nonzero entries (`nonzeros`): O(entries), each sum taken over the rows in
/// order, as the dense product takes it (the zero terms it adds change no sum).
pub fn row_times_sparse<const N: usize>(r: &[f64; N], m: &[Entry]) -> [f64; N] {
    let mut out = [0.0; N];
    for &(k, j, v) in m {
        out[j] += r[k] * v;
    }
    out
}

/// The balancing of a sparse matrix A (`nonzeros`): the powers of two `d` with which
/// B = D⁻¹·A·D has rows and columns of like size (the same `d` as `balance` of the dense
/// matrix: the same sweeps, each sum over the nonzero entries in the same order), and
/// ρ = ‖B‖_∞ (of |B|, the largest row sum).
pub struct Balanced<const N: usize> {
    pub d: [f64; N],
    pub norm: f64,
    /// A's entries column by column, (row, value), each column's run [start, end) in `runs`
    /// (the products of `exp_rows` one column at a time).
    by_column: Vec<(usize, f64)>,
    runs: [(usize, usize); N],
}

impl<const N: usize> Balanced<N> {
    pub fn of(entries: &[Entry]) -> Self {
        let mut magnitude: Vec<f64> = entries.iter().map(|e| e.2.abs()).collect();
        // The positions of A's entries column by column (a counting sort: each column's in
        // the order of the rows), the run of column j [start, end); the same of the
        // off-diagonal ones by row and by column (the diagonal is left as it is by the
        // balancing and out of its sums).
        let runs = |key: &dyn Fn(&Entry) -> Option<usize>| {
            let mut count = [0; N];
            for e in entries {
                if let Some(k) = key(e) {
                    count[k] += 1;
                }
            }
            let mut start = 0;
            let runs: [(usize, usize); N] = core::array::from_fn(|k| {
                start += count[k];
                (start - count[k], start)
            });
            let (mut list, mut fill) = (vec![0; start], runs.map(|r| r.0));
            for (p, e) in entries.iter().enumerate() {
                if let Some(k) = key(e) {
                    list[fill[k]] = p;
                    fill[k] += 1;
                }
            }
            (list, runs)
        };
        let (by_column, columns) = runs(&|e| Some(e.1));
        let (row_off, rows) = runs(&|e| (e.0 != e.1).then_some(e.0));
        let (column_off, off_columns) = runs(&|e| (e.0 != e.1).then_some(e.1));
        let mut d = [1.0; N];
        for _ in 0..100 {
            let mut converged = true;
            for i in 0..N {
                let column = &column_off[off_columns[i].0..off_columns[i].1];
                let row = &row_off[rows[i].0..rows[i].1];
                let c: f64 = column.iter().map(|&p| magnitude[p]).sum();
                let r: f64 = row.iter().map(|&p| magnitude[p]).sum();
                if let Some(f) = balancing_factor(c, r) {
                    converged = false;
                    d[i] *= f;
                    for &p in row {
                        magnitude[p] /= f;
                    }
                    for &p in column {
                        magnitude[p] *= f;
                    }
                }
            }
            if converged {
                break;
            }
        }
        let mut row_sums = [0.0; N];
        for (p, e) in entries.iter().enumerate() {
            row_sums[e.0] += magnitude[p];
        }
        Balanced {
            d,
            norm: row_sums.iter().fold(0.0, |m: f64, &x| m.max(x)),
            by_column: by_column
                .iter()
                .map(|&p| (entries[p].0, entries[p].2))
                .collect(),
            runs: columns,
        }
    }
}

/// The first R rows of e^A by its Taylor series over the nonzero entries `balanced` holds,
/// rows times A (O(R·entries) per term: none of the N − R other rows, no dense product), or
/// None if ρ = ‖D⁻¹·A·D‖_∞ of A's balancing exceeds `THETA_TAYLOR` (then `expm`). The series of A
/// is that of the balanced B scaled by powers of two (the same bits), so B's bounds hold:
/// the terms kept are the least K with ρ^{K+1}/(K+1)!/(1 − ρ/(K+2)) ≤ 2⁻⁵³·e^{−ρ}; each
/// row's rest Σ_{k>K} e_iᵀ·B^k/k! has a 1-norm of at most Σ_{k>K} ρ^k/k! ≤ that left side,
/// and the row of e^B at least e^{−ρ} (1 = ‖e_iᵀ·e^B·e^{−B}‖₁ ≤ ‖e_iᵀ·e^B‖₁·e^ρ): the
/// truncation below the round-off of each row in the balanced units. The sum's round-off is
/// that of its terms' magnitudes, Σ ρ^k/k! = e^ρ ≤ e² times the row's at ρ ≤ 1 (Padé's
/// backward error is the same u).
pub fn exp_rows<const N: usize, const R: usize>(balanced: &Balanced<N>) -> Option<[[f64; N]; R]> {
    let rho = balanced.norm;
    // (A NaN norm fails too.)
    if rho.is_nan() || rho > THETA_TAYLOR {
        return None;
    }
    let terms_kept = terms_kept(rho);
    let mut sum = identity_rows::<N, R>();
    for_each_term(balanced, terms_kept, |j, column: &[f64; R]| {
        for i in 0..R {
            sum[j][i] += column[i];
        }
    });
    Some(core::array::from_fn(|i| {
        core::array::from_fn(|j| sum[j][i])
    }))
}

/// The first R rows of the identity, column-major (each column the R rows).
fn identity_rows<const N: usize, const R: usize>() -> [[f64; R]; N] {
    let mut rows = [[0.0; R]; N];
    for i in 0..R {
        rows[i][i] = 1.0;
    }
    rows
}

/// The first R rows of the Taylor terms Bⁿ/n!, n = 1..=`terms_kept`, of the balanced B, handed
/// to `add(j, column)` column by column. Column-major (each column the R rows): the
/// product's inner loop over the rows. Each column of the next term is its column's entries
/// times the term (the sums in the order of the rows, as a dense product's).
fn for_each_term<const N: usize, const R: usize>(
    balanced: &Balanced<N>,
    terms_kept: usize,
    mut add: impl FnMut(usize, &[f64; R]),
) {
    let mut terms = [identity_rows::<N, R>(), [[0.0; R]; N]];
    for n in 1..=terms_kept {
        let inverse = 1.0 / n as f64;
        let [even, odd] = &mut terms;
        let (term, next) = if n % 2 == 1 { (even, odd) } else { (odd, even) };
        for j in 0..N {
            let mut column = [0.0; R];
            for &(k, v) in &balanced.by_column[balanced.runs[j].0..balanced.runs[j].1] {
                let w = v * inverse;
                for i in 0..R {
                    column[i] += term[k][i] * w;
                }
            }
            next[j] = column;
            add(j, &column);
        }
    }
}

/// The Taylor terms K that `exp_rows` keeps at balanced norm ρ: the rest from K + 1
/// on, at most ρ^{K+1}/(K+1)!/(1 − ρ/(K + 2)) (a geometric bound, which needs ρ < K + 2),
/// below half an ulp of e^{−ρ} (the smallest a row's sum can be relative to its terms).
fn terms_kept(rho: f64) -> usize {
    let bound = f64::EPSILON / 2.0 * (-rho).exp();
    let mut terms_kept = 1;
    // ρ^{K+1}/(K+1)! for K = terms_kept.
    let mut next_term = rho * rho / 2.0;
    // (The rest's geometric bound needs ρ < K + 2: more terms until it holds.)
    while {
        let q = rho / (terms_kept + 2) as f64;
        q >= 1.0 || next_term / (1.0 - q) > bound
    } {
        terms_kept += 1;
        next_term *= rho / (terms_kept + 1) as f64;
    }
    terms_kept
}

/// ‖B‖_∞ up to which `exp_rows` sums the Taylor series (17 terms at 0.8, the plant
/// over one sample at 8 kHz; 21 at 1).
const THETA_TAYLOR: f64 = 1.0;

/// e^A.
pub fn expm<const N: usize>(a: &Matrix<N>) -> Matrix<N> {
    let mut b = *a;
    let d = balance(&mut b);
    let norm = norm1(&b);
    let (u, v, squarings) = match PADE_LOW.iter().find(|(theta, _)| norm <= *theta) {
        Some((_, c)) => {
            // U = B·Σ c_{2i+1} B^{2i}, V = Σ c_{2i} B^{2i} with B⁰ = I.
            let b2 = mul(&b, &b);
            let mut powers = vec![b2];
            while 2 * (powers.len() + 1) < c.len() {
                let next = mul(&powers[powers.len() - 1], &b2);
                powers.push(next);
            }
            let odd: Vec<(f64, &Matrix<N>)> = powers
                .iter()
                .enumerate()
                .filter(|(i, _)| 2 * i + 3 < c.len())
                .map(|(i, m)| (c[2 * i + 3], m))
                .collect();
            let even: Vec<(f64, &Matrix<N>)> = powers
                .iter()
                .enumerate()
                .filter(|(i, _)| 2 * i + 2 < c.len())
                .map(|(i, m)| (c[2 * i + 2], m))
                .collect();
            (mul(&b, &combine(&odd, c[1])), combine(&even, c[0]), 0)
        }
        None => pade13(&mut b, norm),
    };
    let mut e = solve(
        combine(&[(1.0, &v), (-1.0, &u)], 0.0),
        combine(&[(1.0, &v), (1.0, &u)], 0.0),
    );
    for _ in 0..squarings {
        e = mul(&e, &e);
    }
    // Undo the balancing: e^A = D·e^B·D⁻¹.
    for i in 0..N {
        for j in 0..N {
            e[i][j] *= d[i] / d[j];
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close<const N: usize>(a: &Matrix<N>, b: &Matrix<N>, tol: f64) {
        for i in 0..N {
            for j in 0..N {
                let scale = b[i][j].abs().max(1.0);
                assert!(
                    (a[i][j] - b[i][j]).abs() <= tol * scale,
                    "[{i}][{j}]: {} vs {}",
                    a[i][j],
                    b[i][j]
                );
            }
        }
    }

    #[test]
    fn exponential_of_a_rotation_generator_is_the_rotation() {
        for theta in [1e-3, 0.7, 3.0, 40.0] {
            let e = expm(&[[0.0, theta], [-theta, 0.0]]);
            let (s, c) = f64::sin_cos(theta);
            close(&e, &[[c, s], [-s, c]], 1e-13);
        }
    }

    #[test]
    fn damped_oscillator_transition_matches_the_closed_form() {
        // x'' + 2ζω x' + ω² x = 0 over t: a stiff, lightly damped spring over a long step and
        // a soft one over a short step, badly scaled rows (ω² ≫ 1).
        for (omega, zeta, t) in [
            (900.0, 0.05, 1.25e-4),
            (3000.0, 0.02, 1e-2),
            (10.0, 0.3, 0.5),
        ] {
            let a = [[0.0, t], [-omega * omega * t, -2.0 * zeta * omega * t]];
            let e = expm(&a);
            let wd = omega * (1.0 - zeta * zeta).sqrt();
            let decay = (-zeta * omega * t).exp();
            let (s, c) = (wd * t).sin_cos();
            let exact = [
                [decay * (c + zeta * omega / wd * s), decay * s / wd],
                [
                    -decay * omega * omega / wd * s,
                    decay * (c - zeta * omega / wd * s),
                ],
            ];
            // In the natural units of the state (x ~ 1, x' ~ ω) every entry is O(1).
            let unit = [1.0, omega];
            for i in 0..2 {
                for j in 0..2 {
                    let err = (e[i][j] - exact[i][j]).abs() * unit[j] / unit[i];
                    assert!(
                        err <= 1e-12,
                        "ω {omega} t {t} [{i}][{j}]: {} vs {}",
                        e[i][j],
                        exact[i][j]
                    );
                }
            }
        }
    }

    #[test]
    fn van_loan_block_gives_the_held_input_response() {
        // x' = a x + u, u held: x(T) = e^{aT} x0 + (e^{aT} − 1)/a · u.
        for (a, t) in [(-3.0, 0.2), (50.0, 0.1), (-1e4, 1e-3)] {
            let e = expm(&[[a * t, t], [0.0, 0.0]]);
            close(
                &e,
                &[[(a * t).exp(), ((a * t).exp() - 1.0) / a], [0.0, 1.0]],
                1e-12,
            );
        }
    }

    #[test]
    fn the_sparse_balancing_is_that_of_the_dense_matrix() {
        // A badly scaled plant-like matrix (spring rows 1e8 against position rows 1) with
        // zero rows and columns: the same powers of two as `balance`.
        let mut a = [[0.0; 6]; 6];
        a[0][3] = 1.0;
        a[1][4] = 1.0;
        a[3][0] = -3e8;
        a[3][1] = 2e8;
        a[3][3] = -40.0;
        a[4][0] = 1e6;
        a[4][1] = -5e7;
        a[4][5] = 7e-3;
        a[2][2] = -6e3;
        let mut dense = a;
        let d = balance(&mut dense);
        let sparse = Balanced::<6>::of(&nonzeros(&a));
        assert_eq!(sparse.d, d);
        let norm = dense
            .iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        assert_eq!(sparse.norm, norm);
        assert!(d.iter().any(|&x| x != 1.0));
    }

    #[test]
    fn the_rows_of_the_taylor_series_are_those_of_the_exponential() {
        // The rotation and the damped oscillator within ρ ≤ 1, a larger norm refused.
        for theta in [1e-3, 0.5, 0.99] {
            let a = [[0.0, theta], [-theta, 0.0]];
            let e = nonzeros(&a);
            let rows: [[f64; 2]; 1] = exp_rows(&Balanced::of(&e)).unwrap();
            let (s, c) = f64::sin_cos(theta);
            close::<2>(&[rows[0], [0.0, 0.0]], &[[c, s], [0.0, 0.0]], 1e-15);
        }
        let a = [
            [0.0, 1.25e-4, 0.0],
            [-1e6 * 1.25e-4, -90.0 * 1.25e-4, 0.3],
            [0.0, 0.0, -0.7],
        ];
        let e = nonzeros(&a);
        let rows: [[f64; 3]; 2] = exp_rows(&Balanced::of(&e)).unwrap();
        let full = expm(&a);
        close::<3>(
            &[rows[0], rows[1], [0.0; 3]],
            &[full[0], full[1], [0.0; 3]],
            1e-15,
        );
        let e = nonzeros(&[[0.0, 2.0], [-2.0, 0.0]]);
        assert!(exp_rows::<2, 1>(&Balanced::of(&e)).is_none());
    }

    #[test]
    fn large_norms_are_scaled_and_squared() {
        // A diagonal with a wide spread: e^A is diag(e^aᵢ).
        let a = [[-30.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -0.001]];
        let e = expm(&a);
        let exact = [
            [(-30.0f64).exp(), 0.0, 0.0],
            [0.0, 2.0f64.exp(), 0.0],
            [0.0, 0.0, (-0.001f64).exp()],
        ];
        close(&e, &exact, 1e-13);
        // Nilpotent: e^N = I + N + N²/2.
        let n = [[0.0, 5.0, 1.0], [0.0, 0.0, 7.0], [0.0, 0.0, 0.0]];
        close(
            &expm(&n),
            &[[1.0, 5.0, 1.0 + 17.5], [0.0, 1.0, 7.0], [0.0, 0.0, 1.0]],
            1e-13,
        );
    }
}
