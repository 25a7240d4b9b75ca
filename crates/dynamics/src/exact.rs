//! Exact stepping of the lumped plant over one controller sample while the nip is surely
//! closed and the ElastoGap clamp inactive, or surely open (issue 6 §1).
//!
//! Then the plant between two samples is linear and time-invariant once augmented with what
//! drives it: the held (ZOH) force command, the first-order current loop, the retreat rate of
//! the growing roll (R_W advances linearly within a sample, see `Lumped::penetration`) and a
//! harmonic oscillator per sine component of the excitation. For that augmented state z,
//! `z(T) = Φ·z(0)` with `Φ = e^{A·T}` (`crate::expm`; the held inputs as constant states are
//! Van Loan's block form), so one sample costs one small dense mat-vec. Only Φ's 8 mechanical
//! rows are used and A is mostly zero: they are the Taylor series of those rows over A·T's
//! nonzero entries (`expm::exp_rows`, a proved truncation), not an exponential of the whole.
//!
//! Augmented state z: the 8 mechanical states with x_cw, x_s measured from the roll growth at
//! the sample instant G = R_W(t_k) − R_W(t0) (the contact-roll side follows the roll by tens
//! of cm over a winding; shifted, every position is the small deflection from the nip),
//! F = f_1 + f_2 (the drives act through their sum), the held command sum, the retreat rate
//! r = dR_W/dt at t_k, ρ = r·(t − t_k) (the growth within the sample, ρ(0) = 0), and per
//! sine (s, c) = A·(sin θ, cos θ), s' = ω c, c' = −ω s.
//! A step excitation acting over the whole sample is a held 1 times its amplitude.
//!
//! Safety (when the exact step may be taken): with g± = C·δ ∓ b·δ' the nip is closed and the
//! clamp of `contact::nip_force` inactive over the whole sample iff g+ > 0 and g− > 0 on
//! [0, T]. Both are linear functionals of z, analytic in time:
//! `g(s) = g(0) + g'(0)·s + g''(0)·s²/2 + Σ_{n≥3} c·Aⁿ·z(0)·sⁿ/n!`, the first three known at
//! the sample instant (g'' = C·δ'' ∓ b·δ''', from the rows of δ'' and δ''' over z), so on
//! [0, T] `g(s) ≥ min_{[0,T]} (g(0) + g'(0)·s + g''(0)·s²/2) − Σ_{n≥3} |c·Aⁿ|·|z(0)|·Tⁿ/n!`:
//! the parabola's exact minimum (at its vertex if that lies inside the sample, else at an
//! end) less the remainder, a row vector precomputed with the matrices (taken twice, with
//! margins for round-off and the parameter correction's rest, argued in `stays_pressing`). The
//! remainder sums its terms per component in absolute value, far above the true one where
//! big terms of c·Aⁿ·z cancel; from n = 3 on that costs orders less than from n = 2 (that
//! bound, `g(0) + min(0, g'(0)·T)` less the remainder from n = 2, passes a tenth of the
//! samples that stay clear of a crossing, the parabola's nearly all; unit test). The coarse
//! one is tried first (cheaper, and enough away from a crossing); a sample it fails whose
//! parabola stays clear is taken again with the parabola's bound, out of line
//! (`step_again`). A lift-off that opens and closes within one sample makes g dip below
//! zero in between, which this lower bound cannot miss; such samples, and every sample in
//! which an excitation that is not a sine or a step acts (or one starts or stops), go to the
//! RK4 stepper with located events. Force ripple is nonlinear: never exact.
//!
//! The released nip: pressing (δ > 0) with the clamp acting and the rolls parting
//! (g− = C·δ + b·δ' ≤ 0) the nip force is 0, free flight as while open. Such a sample (about
//! four before every lift-off of the bouncing roll) is stepped with the open matrices when
//! the parabolas prove g− < 0 and δ > BOUNCE_TOLERANCE over the whole sample
//! (`stays_pressing`: no crossing is stepped over). The other clamp (b·δ' ≥ C·δ after a
//! touch-down: the nip force 2·C·δ, about four samples) is linear too: the augmented system
//! with stiffness 2·C_CW and no damping, a third Φ (on M_W and C_CW, within
//! `CLAMPED_TOLERANCE`, the correction with (k, b) = (2·C, 0)); a sample pressing with
//! g+ = C·δ − b·δ' < 0 at the instant is stepped with it when the parabolas prove g+ < 0 and
//! δ > BOUNCE_TOLERANCE over the whole sample (`stays_pressing` with g+ for g−). The samples
//! holding a crossing or a change of the clamp go to RK4.
//!
//! The open nip (free flight, the roll bouncing): for δ ≤ 0 `contact::nip_force` is 0, so the
//! plant is the same augmented system with C_CW = b_CW = 0, a second Φ that depends on M_W
//! (and the steps acting) only. A sample starting open (δ(0) ≤ 0) is stepped with it when δ
//! stays below the level −BOUNCE_TOLERANCE through which the RK4 stepper locates the
//! crossings, over the whole sample: with d the row of δ,
//! `δ(s) ≤ max_{[0,T]} (δ(0) + δ'(0)·s + δ''(0)·s²/2) + Σ_{n≥3} |d·Aⁿ|·|z(0)|·Tⁿ/n!` on
//! [0, T] (δ'' of the open Φ plus the mill roll's Δ(1/M_W)·F_W: the plant's own), the last
//! sum a row precomputed as for the closed nip. A touch-down that opens again inside the
//! sample lifts δ above the level in between, which this upper bound cannot miss; such
//! samples and those of a touch-down go to RK4 with located events, which keeps every bounce
//! event and its times. The bounce's min_delta then comes from the sample instants of the
//! flight (see `step_sized`).
//!
//! The winding: M_W, C_CW(R_W) and b_CW(R_W) change over hours. Φ is recomputed (matrix
//! exponential) when one of them has moved by more than `PARAMETER_TOLERANCE` (relative) from
//! the values Φ was computed at (the open Φ on M_W alone). In between, the plant at this
//! sample's parameters is `A + ΔA`; ΔA adds the force ΔC·δ + Δb·δ' to the nip and
//! (Δ 1/M_W)·F_W to the mill-roll acceleration (F_W the net force on it). These enter as two
//! more held inputs of the augmented system, each its value, rate and second derivative at
//! the sample instant (a parabola over the sample) from the derivatives of δ at this
//! sample's parameters (`derivatives_at_sample`), so the correction is exact for the static
//! deflection C·δ = F and leaves 1.5e-8·ε of a sample's change for a relative parameter
//! change ε ≤ 1 % (`PARAMETER_TOLERANCE` is 1e-3; the parabola's cubic rest; 1.4·ε² with Φ's derivatives of δ), 7.4e-9·ε in
//! free flight (unit tests below; docs/benchmarks.md gives the error on the two-hour winding).
//!
//! Blocks of samples (`ExactStepper::step_block`, docs/design.md "Blocks of samples"): while
//! the nip surely stays closed the steady loop steps `BLOCK` samples at once, the drive
//! reading the positions inside from Φ over 1, 2, … samples, its commands added by
//! superposition, the bound over the whole block with its slack left for the command steps,
//! the parameter correction cubic over the block (its parameters a line in time).

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::config::{Config, ExcitationConfig, Target};
use crate::expm::{exp_rows, expm, nonzeros, row_times_sparse, Balanced, Matrix};
use crate::lumped::{
    ExcitationValues, Lumped, State, F1, N_LINEAR, VCW, VP, VS, VW, XCW, XP, XS, XW,
};
use crate::simulation::{within_bounds_of, BOUNCE_TOLERANCE};

/// Sine components (a sine or one term of a multisine) the exact stepper carries.
pub const MAX_OSCILLATORS: usize = 4;
/// Relative change of M_W, C_CW or b_CW since Φ was computed that triggers its recomputation
/// (in between, the correction of the module doc applies: it leaves about 1.5e-8·ε of a
/// sample's change for a relative change ε; unit tests). 1e-3, not 1 %: at 1 % the state
/// strays ~1e-10 of its range from converged RK4, enough for the 1 µm encoder to read one
/// count differently now and then over a two-hour winding (a decaying transient of 2e-6 of
/// δ's range at 3766 s); at 1e-3 the contact phase stays within 3e-9 (docs/benchmarks.md), for
/// 3 372 recomputations (≈ 5 instructions per sample).
pub const PARAMETER_TOLERANCE: f64 = 1e-3;

/// `PARAMETER_TOLERANCE` of the clamped nip's matrices: 1e-2. They step about four samples
/// after each touch-down, between RK4 samples (the crossings) that leave ~1e-7 of the range
/// from converged RK4, so the correction's 2.3e-8·ε of a sample's change (unit test at this
/// ε) adds nothing that shows; at 1e-3 they would be recomputed as often as the open ones
/// (19 times in 30 s of bouncing, each as dear as 40 RK4 samples: what they save).
pub const CLAMPED_TOLERANCE: f64 = 1e-2;

/// Samples the steady loop steps at once while the nip surely stays closed
/// (`ExactStepper::step_block`). Blocks start at multiples of it (of the run's sample count),
/// so a run stepped in chunks of whole blocks gives the bits of one stepped at once.
pub(crate) const BLOCK: usize = 8;

/// `samples` rounded up to whole blocks (a chunk a run is stepped in: `BLOCK`).
pub(crate) fn whole_blocks(samples: u64) -> u64 {
    samples.div_ceil(BLOCK as u64) * BLOCK as u64
}

const NZ: usize = Z_PLAIN + 2 * MAX_OSCILLATORS;
const Z_F: usize = 8;
const Z_CMD: usize = 9;
const Z_RATE: usize = 10;
const Z_RHO: usize = 11;
/// Correction inputs, each a value and its first three derivatives (a parabola over a sample,
/// the third 0; a cubic over a block, `step_block`): the change of the nip force (N) and of
/// the mill-roll acceleration (m/s²) the parameter change since Φ causes.
const Z_NIP: usize = 12;
const Z_MILL: usize = 16;
const Z_OSC: usize = 20;
/// z is 21 + 2 per oscillator entries (at most `NZ`), the last a held 1 carrying the step
/// excitations active over the sample (constant forces, a constant surface offset).
const Z_PLAIN: usize = 21;

/// The compact state multiplied per sample: z without ρ (0 at a sample instant), reordered so
/// that what is known at the sample instant comes first (the base: the 8 mechanical states,
/// F, the held command, the retreat rate, the held 1, the oscillators) and the eight correction
/// inputs, which depend on δ'' and δ''' of the base, last; padded with zeros to a multiple of
/// four. Up to the retreat rate it is z itself; ρ's place takes the held 1.
const B_F: usize = Z_F;
const B_CMD: usize = Z_CMD;
const B_RATE: usize = Z_RATE;
const B_ONE: usize = Z_RHO;
const B_OSC: usize = B_ONE + 1;
/// Base columns at most (a multiple of four).
const NB: usize = B_OSC + 2 * MAX_OSCILLATORS;
/// The base columns of a plant with one oscillator (a sine, the paper's excitation).
pub(crate) const ONE_OSCILLATOR: usize = B_OSC + 2;
const C_NIP: usize = NB;
const C_MILL: usize = NB + 4;
const N_CORRECTION: usize = 8;
const NC: usize = (NB + N_CORRECTION).div_ceil(4) * 4;
const _: () = assert!(NB.is_multiple_of(4) && NB == 20);

/// z index of compact column j in a z of `n` entries (its held 1 the last; None: padding).
fn z_index(j: usize, n: usize) -> Option<usize> {
    match j {
        0..B_ONE => Some(j),
        B_ONE => Some(n - 1),
        // The oscillators z holds (before its held 1).
        B_OSC..NB => Some(Z_OSC + j - B_OSC).filter(|&k| k < n - 1),
        C_NIP..C_MILL => Some(Z_NIP + j - C_NIP),
        _ if j < C_MILL + 4 => Some(Z_MILL + j - C_MILL),
        _ => None,
    }
}

/// Φ's 8 mechanical rows over z of N entries as the step's columns (each the 8 rows' entries
/// of one column; `z_index` maps them).
fn columns_of<const N: usize>(rows: &[[f64; N]; 8]) -> [Column; NC] {
    let mut columns = [Column([0.0; 8]); NC];
    for (j, column) in columns.iter_mut().enumerate() {
        if let Some(zj) = z_index(j, N) {
            for i in 0..8 {
                column.0[i] = rows[i][zj];
            }
        }
    }
    columns
}

/// Terms of the lower bound's series kept at most (convergence checked, else no exact step).
const SERIES_TERMS: usize = 80;

#[derive(Clone, Copy, Debug)]
struct Oscillator {
    target: Target,
    omega: f64,
    /// The excitation it belongs to; `term` = (amplitude, phase) of a multisine's term.
    excitation: usize,
    term: Option<(f64, f64)>,
    start: f64,
    stop: f64,
    /// It acts over the samples `classify` last classified (its start and stop are span
    /// boundaries, so this holds until the next classification).
    acting: bool,
}

/// What the exact step can make of an excitation while it acts.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Form {
    /// Sine components: oscillator states.
    Sine,
    /// A step: a constant of this amplitude on target `Constants` index.
    Constant(usize, f64),
    /// Not representable: RK4 while it acts.
    Other,
}

/// An excitation's active span [start, stop) and its form.
#[derive(Clone, Copy, Debug)]
struct Span {
    start: f64,
    stop: f64,
    form: Form,
}

/// Sums of the active steps: forces on mill roll, contact roll, slider, frame (N) and the
/// surface offset (m).
type Constants = [f64; 5];

fn target_index(target: Target) -> usize {
    match target {
        Target::MillRoll => 0,
        Target::ContactRoll => 1,
        Target::Slider => 2,
        Target::Frame => 3,
        Target::Surface => 4,
    }
}

/// The slowly varying plant parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Parameters {
    mill_roll_mass: f64,
    nip_stiffness: f64,
    nip_damping: f64,
    /// The steps acting (matrices are recomputed when one starts or stops).
    constants: Constants,
    /// The nip open (free flight): C_CW = b_CW = 0 in the matrices, which then hold for any
    /// C_CW and b_CW of the winding (only M_W refreshes them).
    open: bool,
    /// The nip clamped after a touch-down (b·δ' ≥ C·δ: `contact::nip_force` is 2·C·δ): the
    /// matrices' stiffness is 2·C_CW, their damping 0, so they hold for any b_CW (M_W and
    /// C_CW refresh them).
    clamped: bool,
}

impl Parameters {
    fn of_sample(plant: &Lumped, constants: Constants) -> Self {
        Parameters {
            mill_roll_mass: plant.m_w,
            nip_stiffness: plant.k_cw,
            nip_damping: plant.b_cw,
            constants,
            open: false,
            clamped: false,
        }
    }

    /// The parameters of the free flight at this sample: no nip force.
    fn open_nip(plant: &Lumped, constants: Constants) -> Self {
        Parameters {
            nip_stiffness: 0.0,
            nip_damping: 0.0,
            open: true,
            ..Parameters::of_sample(plant, constants)
        }
    }

    /// The parameters of the clamped nip at this sample: stiffness 2·C_CW, no damping.
    fn clamped_nip(plant: &Lumped, constants: Constants) -> Self {
        Parameters {
            nip_stiffness: 2.0 * plant.k_cw,
            nip_damping: 0.0,
            clamped: true,
            ..Parameters::of_sample(plant, constants)
        }
    }

    /// The plant's M_W, C_CW and b_CW each within `[p·(1 − tol), p/(1 − tol)]` of the
    /// reference `range` was made from (all positive), i.e. a relative change |a − b|/max(a, b)
    /// of at most `tol`: comparisons only (`&`, no early exit), no division per sample; in one
    /// AVX register if `AVX` (ordered comparisons: NaN fails either way).
    #[inline(always)]
    fn holds<const AVX: bool>(range: &Band, plant: &Lumped) -> bool {
        let v = [plant.m_w, plant.k_cw, plant.b_cw, 0.0];
        #[cfg(target_arch = "x86_64")]
        if AVX {
            use core::arch::x86_64::*;
            // SAFETY: AVX only if the CPU has it (`ExactStepper::step`); aligned loads of
            // `Band`'s rows.
            unsafe {
                let v = _mm256_loadu_pd(v.as_ptr());
                let low = _mm256_cmp_pd::<_CMP_GE_OQ>(v, _mm256_load_pd(range.low.as_ptr()));
                let high = _mm256_cmp_pd::<_CMP_LE_OQ>(v, _mm256_load_pd(range.high.as_ptr()));
                return _mm256_movemask_pd(_mm256_and_pd(low, high)) == 0b1111;
            }
        }
        (0..4).fold(true, |ok, i| {
            ok & (v[i] >= range.low[i]) & (v[i] <= range.high[i])
        })
    }

    fn range(&self, tolerance: f64) -> Band {
        // [p·(1 − tol), p/(1 − tol)]; the open nip's Φ holds for any C_CW and b_CW, the
        // clamped nip's for any b_CW (its C_CW half its stiffness: exact in binary).
        let factor = 1.0 - tolerance;
        let stiffness = if self.clamped {
            0.5 * self.nip_stiffness
        } else {
            self.nip_stiffness
        };
        let p = [self.mill_roll_mass, stiffness, self.nip_damping];
        let any = |i: usize| i == 3 || (self.open && i > 0) || (self.clamped && i == 2);
        // (Lane 3 compares the 0 `holds` puts there.)
        Band {
            low: core::array::from_fn(|i| {
                if any(i) {
                    f64::NEG_INFINITY
                } else {
                    p[i] * factor
                }
            }),
            high: core::array::from_fn(|i| if any(i) { f64::INFINITY } else { p[i] / factor }),
        }
    }
}

/// The band of M_W, C_CW, b_CW (and a lane of padding) a `Step` is used in: lower and upper
/// limits, aligned for whole-register loads.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Band {
    low: [f64; 4],
    high: [f64; 4],
}

/// One column of Φ's 8 mechanical rows over the compact z, aligned for whole-register loads.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Column([f64; 8]);

/// One base column of the rows giving δ'' and δ''' at the sample instant, aligned for a
/// whole-register load.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Pair([f64; 2]);

/// The matrices of one parameter set: Φ's mechanical rows column-major over the compact z,
/// the rows giving δ'' and δ''' from the base (column-major too) and from the correction
/// inputs, and the row bounding the series remainder.
#[derive(Clone, Debug)]
struct Step {
    parameters: Parameters,
    /// The parameters for which these matrices are used (`PARAMETER_TOLERANCE`).
    range: Band,
    columns: [Column; NC],
    derivatives: [Pair; NB],
    /// δ'' and δ''' per correction input (their share in the bound's parabola).
    correction_derivatives: [Pair; N_CORRECTION],
    /// The remainder's row from n = 2 (the coarse bound) and from n = 3 (the parabola's).
    tail: Row,
    tail_after_parabola: Row,
    /// δ' alone from n = 3 (the open matrices': the released nip's g−).
    rate_after_parabola: Row,
    /// 1/M_W at `parameters` (no division per sample).
    inverse_mill_roll_mass: f64,
    /// δ'''' over the base columns (the cubic correction of a block, `step_block`).
    snap: Row,
}

/// Σ_j columns[j]·z[j] in four independent partial sums (column j into sum j mod 4), added
/// as (s0 + s1) + (s2 + s3): chains a quarter as long as one running sum. Each product is
/// added to its sum with one rounding (a fused multiply-add, `f64::mul_add`, as the AVX
/// path's FMA: the same bits; one rounding fewer per term than a product and a sum).
#[inline(always)]
fn state_product(columns: &[Column], z: &[f64]) -> [f64; 8] {
    first_rows_product(columns, z)
}

/// `state_product`'s first R rows (R ≤ 8), the same operations per row.
#[inline(always)]
fn first_rows_product<const R: usize>(columns: &[Column], z: &[f64]) -> [f64; R] {
    let mut s = [[0.0; R]; 4];
    for (j, (c, v)) in columns.iter().zip(z).enumerate() {
        for i in 0..R {
            // Each sum starts at its first product (no 0 + x to compute; −0 stays −0).
            s[j % 4][i] = if j < 4 {
                c.0[i] * v
            } else {
                c.0[i].mul_add(*v, s[j % 4][i])
            };
        }
    }
    core::array::from_fn(|i| (s[0][i] + s[1][i]) + (s[2][i] + s[3][i]))
}

/// (δ'', δ''') = Σ_j pairs[j]·z[j] over the base columns, in four independent partial sums
/// (column j into sum j mod 4) added as (s0 + s1) + (s2 + s3), like `state_product`. Each
/// z[j] is read on its own (a wide load of values stored one by one waits for the stores).
#[inline(always)]
fn derivative_product(pairs: &[Pair], z: &[f64]) -> (f64, f64) {
    let mut s = [[0.0; 2]; 4];
    for (j, (c, v)) in pairs.iter().zip(z).enumerate() {
        for r in 0..2 {
            // As `state_product`: each sum starts at its first product, fused after it.
            s[j % 4][r] = if j < 4 {
                c.0[r] * v
            } else {
                c.0[r].mul_add(*v, s[j % 4][r])
            };
        }
    }
    let sum = |r: usize| (s[0][r] + s[1][r]) + (s[2][r] + s[3][r]);
    (sum(0), sum(1))
}

/// The product `state_product(columns, z)` and, given `pairs`, (δ'', δ''') =
/// `derivative_product(pairs, z)` in one pass over `N` columns, a length fixed at compile time
/// (unrolled, no index checks), each z[j] broadcast once into an AVX register whose low half
/// serves the pair: the same operations per element in the same order (products after the
/// first fused into their sums, FMA), the same bits.
/// Inlined always (a call would pass the sums through memory): the caller must run on a CPU
/// with AVX, AVX2 and FMA, and is compiled for them if it wants the intrinsics inlined too.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fused_product_avx<const N: usize>(
    columns: &[Column; N],
    pairs: Option<&[Pair; N]>,
    z: &[f64; N],
) -> ([f64; 8], (f64, f64)) {
    use core::arch::x86_64::*;
    let mut s = [[_mm256_setzero_pd(); 2]; 4];
    let mut d = [_mm_setzero_pd(); 4];
    // Column j into sum q = j mod 4, by quads: constant indices, so the sums stay in registers
    // (a macro: a closure would not be compiled for AVX, its intrinsics not inlined).
    macro_rules! column {
        ($j:expr, $q:expr) => {{
            let (j, q) = ($j, $q);
            // z[j] read on its own, volatile: merged into a wide load (and permutes) it would
            // wait for the narrower stores z was written with (a failed store forwarding,
            // ~15 cycles on the sample's critical chain).
            let zj = core::ptr::read_volatile(&z[j]);
            let (c, v) = (columns[j].0.as_ptr(), _mm256_set1_pd(zj));
            // Each sum starts at its first product (as the plain ones).
            for r in 0..2 {
                let c = _mm256_load_pd(c.add(4 * r));
                s[q][r] = if j < 4 {
                    _mm256_mul_pd(c, v)
                } else {
                    _mm256_fmadd_pd(c, v, s[q][r])
                };
            }
            if let Some(pairs) = pairs {
                let (c, v) = (_mm_load_pd(pairs[j].0.as_ptr()), _mm256_castpd256_pd128(v));
                d[q] = if j < 4 {
                    _mm_mul_pd(c, v)
                } else {
                    _mm_fmadd_pd(c, v, d[q])
                };
            }
        }};
    }
    for k in 0..N / 4 {
        for q in 0..4 {
            column!(4 * k + q, q);
        }
    }
    for q in 0..N % 4 {
        column!(N / 4 * 4 + q, q);
    }
    let mut out = [0.0; 8];
    for r in 0..2 {
        let sum = _mm256_add_pd(
            _mm256_add_pd(s[0][r], s[1][r]),
            _mm256_add_pd(s[2][r], s[3][r]),
        );
        _mm256_storeu_pd(out.as_mut_ptr().add(4 * r), sum);
    }
    let mut pair = [0.0; 2];
    if pairs.is_some() {
        let sum = _mm_add_pd(_mm_add_pd(d[0], d[1]), _mm_add_pd(d[2], d[3]));
        _mm_storeu_pd(pair.as_mut_ptr(), sum);
    }
    (out, (pair[0], pair[1]))
}

/// `fused_product_avx` or its plain twin (`state_product`, `derivative_product`).
#[inline(always)]
fn fused_product<const AVX: bool, const N: usize>(
    columns: &[Column; N],
    pairs: Option<&[Pair; N]>,
    z: &[f64; N],
) -> ([f64; 8], (f64, f64)) {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        // SAFETY: AVX only if the CPU has AVX, AVX2 and FMA (`ExactStepper::step`).
        return unsafe { fused_product_avx(columns, pairs, z) };
    }
    let pair = pairs.map_or((0.0, 0.0), |p| derivative_product(p, z));
    (state_product(columns, z), pair)
}

/// The correction inputs' columns of a step's Φ.
#[inline(always)]
fn correction_columns(m: &Step) -> &[Column; N_CORRECTION] {
    m.columns[C_NIP..]
        .first_chunk()
        .expect("the correction columns")
}

/// The correction inputs of a compact z.
#[inline(always)]
fn correction_inputs(z: &Row) -> &[f64; N_CORRECTION] {
    z[C_NIP..].first_chunk().expect("the correction inputs")
}

/// Rows 0..4 (x_w, x_cw, x_s, x_p) of `state_product(columns, z)`: the same operations per
/// element in the same order as `fused_product`'s, the same bits (the positions inside a
/// block, `ExactStepper::block_sample`).
#[inline(always)]
fn position_rows<const AVX: bool, const N: usize>(columns: &[Column; N], z: &[f64; N]) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        use core::arch::x86_64::*;
        // SAFETY: AVX only if the CPU has AVX, AVX2 and FMA (`ExactStepper::step`); aligned
        // loads of a column's first four rows.
        unsafe {
            let mut s = [_mm256_setzero_pd(); 4];
            for j in 0..N {
                let zj = core::ptr::read_volatile(&z[j]);
                let (c, v) = (_mm256_load_pd(columns[j].0.as_ptr()), _mm256_set1_pd(zj));
                s[j % 4] = if j < 4 {
                    _mm256_mul_pd(c, v)
                } else {
                    _mm256_fmadd_pd(c, v, s[j % 4])
                };
            }
            let sum = _mm256_add_pd(_mm256_add_pd(s[0], s[1]), _mm256_add_pd(s[2], s[3]));
            let mut out = [0.0; 4];
            _mm256_storeu_pd(out.as_mut_ptr(), sum);
            return out;
        }
    }
    first_rows_product(columns, z)
}

/// v = a (+ b) ∓ the roll growth on x_cw and x_s: `z` from the state (`ADD` false: a − shift,
/// shift = growth on XCW and XS, else 0) and the state back from z's products (`ADD` true:
/// (a + b) + shift). In AVX, loads and stores go by aligned pairs, the pairs the state is
/// stored in: a wide load straddling two narrower stores waits for them to reach the cache
/// (~15 cycles on the sample's critical chain). The same operations, the same bits.
#[inline(always)]
fn shifted<const AVX: bool, const ADD: bool>(
    a: &[f64],
    b: Option<&[f64; 8]>,
    growth: f64,
    v: &mut [f64],
) {
    const _: () = assert!(XCW == 1 && XS == 2);
    assert!(a.len() >= 8 && v.len() >= 8);
    #[cfg(target_arch = "x86_64")]
    if AVX {
        use core::arch::x86_64::*;
        // SAFETY: SSE2 loads and stores within the first 8 elements of a, b and v (checked).
        unsafe {
            // _mm_set_pd(high, low): the growth on element 1 of the first pair, 0 of the second.
            // The last two pairs are not shifted.
            let shifts = [_mm_set_pd(growth, 0.0), _mm_set_pd(0.0, growth)];
            for p in 0..4 {
                let mut x = _mm_loadu_pd(a.as_ptr().add(2 * p));
                if let Some(b) = b {
                    x = _mm_add_pd(x, _mm_loadu_pd(b.as_ptr().add(2 * p)));
                }
                let x = match shifts.get(p) {
                    Some(s) if ADD => _mm_add_pd(x, *s),
                    Some(s) => _mm_sub_pd(x, *s),
                    None => x,
                };
                _mm_storeu_pd(v.as_mut_ptr().add(2 * p), x);
            }
        }
        return;
    }
    for i in 0..8 {
        let s = if i == XCW || i == XS { growth } else { 0.0 };
        let x = match b {
            Some(b) => a[i] + b[i],
            None => a[i],
        };
        // As the AVX pairs: the last two (i ≥ 4) unshifted.
        v[i] = match i {
            4.. => x,
            _ if ADD => x + s,
            _ => x - s,
        };
    }
}

/// A row over the compact z (z itself, the remainder's row), aligned for whole-register loads
/// (an unaligned one is split in two on this target).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Row([f64; NC]);

/// What `ExactStepper::at_sample` makes of the state at a sample instant.
struct AtSample {
    z: Row,
    growth: f64,
    delta: f64,
    rate: f64,
    mill_force: [f64; 4],
}

impl core::ops::Deref for Row {
    type Target = [f64; NC];
    fn deref(&self) -> &[f64; NC] {
        &self.0
    }
}

impl core::ops::DerefMut for Row {
    fn deref_mut(&mut self) -> &mut [f64; NC] {
        &mut self.0
    }
}

/// Σ_j tail[j]·|z[j]| in four independent sums (no chain of 28 dependent additions).
#[inline(always)]
fn remainder(tail: &Row, z: &Row) -> f64 {
    let mut lanes = [0.0; 4];
    for (tail, values) in tail.chunks_exact(4).zip(z.chunks_exact(4)) {
        for l in 0..4 {
            lanes[l] += tail[l] * values[l].abs();
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// `remainder` in one AVX register of four lanes: the same operations per lane, the same bits.
/// The quads of padding between the `COLUMNS` base columns in use and the corrections are
/// skipped: their tail and z are 0 and each would add +0 to sums ≥ 0 (the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn remainder_avx<const COLUMNS: usize>(tail: &Row, z: &Row) -> f64 {
    use core::arch::x86_64::*;
    const _: () = assert!(NC.is_multiple_of(4) && C_NIP.is_multiple_of(4));
    let magnitude = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let mut lanes = _mm256_setzero_pd();
    let padding = COLUMNS.div_ceil(4) * 4..C_NIP;
    for quad in 0..NC / 4 {
        let k = 4 * quad;
        if padding.contains(&k) {
            continue;
        }
        let v = _mm256_and_pd(_mm256_load_pd(z.as_ptr().add(k)), magnitude);
        lanes = _mm256_add_pd(
            lanes,
            _mm256_mul_pd(_mm256_load_pd(tail.as_ptr().add(k)), v),
        );
    }
    let mut l = [0.0; 4];
    _mm256_storeu_pd(l.as_mut_ptr(), lanes);
    (l[0] + l[1]) + (l[2] + l[3])
}

#[derive(Clone)]
pub struct ExactStepper {
    enabled: bool,
    /// Some excitation is a step (the held-1 column is multiplied).
    steps: bool,
    /// Some oscillator is a multisine's term (its phase computed per sample).
    multisine: bool,
    oscillators: Vec<Oscillator>,
    spans: Vec<Span>,
    /// What `spans` make of the samples [t, t_next] with `form_from ≤ t` and
    /// `t_next ≤ form_until` (no span starts or stops inside): exact or not, and the steps
    /// acting (classified again only when a span boundary is passed).
    form_from: f64,
    form_until: f64,
    form_exact: bool,
    constants: Constants,
    /// Base columns in use: 12 + 2 per oscillator.
    columns: usize,
    sample_time: f64,
    /// a = e^{−ω_cl·T} of the current loop (1 when ideal: the force state is the command)
    /// and 1 − a: F(T) = a·F(0) + (1 − a)·command.
    decay: (f64, f64),
    /// The matrices of the closed nip and of the open one (free flight).
    closed: Option<Box<Step>>,
    open: Option<Box<Step>>,
    /// And of the nip clamped after a touch-down (stiffness 2·C_CW, no damping).
    clamped: Option<Box<Step>>,
    /// The CPU has AVX, AVX2 and FMA (checked once; AVX2 for the broadcast of a register, FMA
    /// for the products' fused sums).
    pub(crate) avx: bool,
    /// `PARAMETER_TOLERANCE` (tests widen it).
    tolerance: f64,
    /// The simulation may take the samples on the drives' straight path in its dedicated loop
    /// (`Simulation::steady_samples`; tests turn it off to compare with the general path).
    pub(crate) steady_loop: bool,
    /// Samples the simulation took in that loop (statistics, tests).
    pub steady_samples: u64,
    /// Samples stepped exactly (closed, open or clamped), those of them with the nip open, and times
    /// a Φ was computed, those of them the open nip's (statistics, tests).
    pub exact_samples: u64,
    pub open_samples: u64,
    pub refreshes: u64,
    /// Samples stepped exactly with the clamped nip's matrices (of `exact_samples`;
    /// statistics, tests).
    pub clamped_samples: u64,
    pub open_refreshes: u64,
    /// The steady loop may step the closed nip `BLOCK` samples at once (`step_block`; tests
    /// turn it off to compare with single samples).
    pub blocks: bool,
    /// The closed nip's matrices over 2, 3, … `BLOCK` samples at `closed`'s parameters (made
    /// by the first block after each refresh of `closed`, `step_block`).
    closed_spans: Option<Box<[Step; BLOCK - 1]>>,
    /// The block in progress (`step_block` to `commit_block` or `block_state`). Boxed: its
    /// z is a 32-byte aligned `Row`, which a stepper held where the allocator aligns less (a
    /// Python object: 16 bytes) must not hold inline.
    block: Box<Pending>,
    /// Blocks taken (each `BLOCK` of `exact_samples`; statistics, tests).
    pub block_samples: u64,
    /// Blocks tried and not taken (`step_block` gave None; statistics, tests).
    pub blocks_refused: u64,
}

/// `ExactStepper::block`: its z at the block's first sample (the corrections made) and the
/// roll growth z is shifted by.
#[derive(Clone, Copy, Debug)]
struct Pending {
    z: Row,
    growth: f64,
}

/// What a sample inside a block reads (`ExactStepper::block_sample`): the drive's position
/// reading x_s − x_p (m) and δ (m) at its instant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BlockSample {
    pub position: f64,
    pub delta: f64,
}

/// The nip's parameters a block is corrected to (`ExactStepper::step_block`): C_CW (N/m),
/// b_CW (N·s/m) and 1/M_W (1/kg), the mean of the block's samples' (`Lumped::nip_parameters_at`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BlockParameters {
    pub nip_stiffness: f64,
    pub nip_damping: f64,
    pub inverse_mill_roll_mass: f64,
}

fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl ExactStepper {
    pub fn new(c: &Config, plant: &Lumped) -> Self {
        let mut oscillators = Vec::new();
        let mut spans = Vec::new();
        // Linear between samples only with the linear motor and without ripple: conventional
        // drives (friction, play) always go to RK4 with located events.
        let mut enabled = c.time.stepper == "auto"
            && plant.drive.exact_steppable()
            && plant.drive.motor.force_ripple == 0.0;
        for (i, e) in c.excitation.iter().enumerate() {
            use ExcitationConfig as E;
            let span = |start: f64, stop: f64, sine: bool| Span {
                start,
                stop,
                form: if sine { Form::Sine } else { Form::Other },
            };
            match e {
                E::Sine {
                    target,
                    frequency,
                    start,
                    stop,
                    fade_in,
                    ..
                } => {
                    oscillators.push(Oscillator {
                        target: *target,
                        omega: 2.0 * core::f64::consts::PI * frequency,
                        excitation: i,
                        term: None,
                        start: *start,
                        stop: *stop,
                        acting: false,
                    });
                    // RK4 while the amplitude fades in; exact once it is constant.
                    let faded = (*start + *fade_in).min(*stop);
                    if *fade_in > 0.0 {
                        spans.push(span(*start, faded, false));
                    }
                    spans.push(span(faded, *stop, true));
                }
                E::Multisine {
                    target,
                    frequencies,
                    amplitudes,
                    phases,
                    start,
                    stop,
                } => {
                    for (k, (f, a)) in frequencies.iter().zip(amplitudes).enumerate() {
                        oscillators.push(Oscillator {
                            target: *target,
                            omega: 2.0 * core::f64::consts::PI * f,
                            excitation: i,
                            term: Some((*a, phases.get(k).copied().unwrap_or(0.0))),
                            start: *start,
                            stop: *stop,
                            acting: false,
                        });
                    }
                    spans.push(span(*start, *stop, true));
                }
                E::Impulse {
                    start, duration, ..
                } => spans.push(span(
                    *start,
                    start + duration.unwrap_or(c.time.sample_time),
                    false,
                )),
                E::Sweep { start, stop, .. }
                | E::Noise { start, stop, .. }
                | E::Rectangle { start, stop, .. }
                | E::Triangle { start, stop, .. }
                | E::FilmStack { start, stop, .. }
                | E::Runout { start, stop, .. }
                // Unbalance: amplitude and frequency follow the growing radius (m·e·(v/R)²),
                // not a fixed-frequency oscillator: RK4 while it acts.
                | E::Unbalance { start, stop, .. } => spans.push(span(*start, *stop, false)),
                E::Step {
                    target,
                    amplitude,
                    start,
                    stop,
                } => spans.push(Span {
                    start: *start,
                    stop: *stop,
                    form: Form::Constant(target_index(*target), *amplitude),
                }),
            }
        }
        if oscillators.len() > MAX_OSCILLATORS {
            enabled = false;
            oscillators.clear();
        }
        let steps = spans.iter().any(|s| matches!(s.form, Form::Constant(..)));
        ExactStepper {
            enabled,
            steps,
            multisine: oscillators.iter().any(|o| o.term.is_some()),
            form_from: f64::INFINITY,
            form_until: f64::NEG_INFINITY,
            form_exact: false,
            constants: [0.0; 5],
            columns: B_OSC + 2 * oscillators.len(),
            oscillators,
            spans,
            sample_time: c.time.sample_time,
            decay: {
                let a = (-plant.drive.motor.current_loop_rate * c.time.sample_time).exp();
                (a, 1.0 - a)
            },
            closed: None,
            open: None,
            clamped: None,
            avx: has_avx(),
            tolerance: PARAMETER_TOLERANCE,
            steady_loop: true,
            steady_samples: 0,
            exact_samples: 0,
            open_samples: 0,
            refreshes: 0,
            open_refreshes: 0,
            clamped_samples: 0,
            blocks: true,
            closed_spans: None,
            block: Box::new(Pending {
                z: Row([0.0; NC]),
                growth: 0.0,
            }),
            block_samples: 0,
            blocks_refused: 0,
        }
    }

    /// The row of δ over z, with the surface offset `constants[4]` of the steps acting.
    fn delta_row<const N: usize>(&self, constants: &Constants) -> [f64; N] {
        let mut r = [0.0; N];
        r[XW] = 1.0;
        r[XCW] = -1.0;
        r[Z_RHO] = 1.0;
        r[N - 1] = constants[4];
        for (i, o) in self.oscillators.iter().enumerate() {
            if o.target == Target::Surface {
                r[Z_OSC + 2 * i] = 1.0;
            }
        }
        r
    }

    /// The continuous augmented system matrix A (z' = A·z) at parameters p.
    fn system_matrix<const N: usize>(&self, plant: &Lumped, p: &Parameters) -> Matrix<N> {
        let mut a = [[0.0; N]; N];
        let delta = self.delta_row::<N>(&p.constants);
        // δ' as a row over z.
        let mut rate = [0.0; N];
        rate[VW] = 1.0;
        rate[VCW] = -1.0;
        rate[Z_RATE] = 1.0;
        // Forces on the four masses as rows over z.
        let mut force = [[0.0; N]; 4];
        for (i, o) in self.oscillators.iter().enumerate() {
            let (s, c) = (Z_OSC + 2 * i, Z_OSC + 2 * i + 1);
            a[s][c] = o.omega;
            a[c][s] = -o.omega;
            match o.target {
                Target::MillRoll => force[0][s] += 1.0,
                Target::ContactRoll => force[1][s] += 1.0,
                Target::Slider => force[2][s] += 1.0,
                Target::Frame => force[3][s] += 1.0,
                Target::Surface => rate[c] += o.omega,
            }
        }
        let (k, b) = (p.nip_stiffness, p.nip_damping);
        for j in 0..N {
            let nip = k * delta[j] + b * rate[j];
            force[0][j] -= nip;
            force[1][j] += nip;
        }
        force[0][Z_NIP] -= 1.0;
        force[1][Z_NIP] += 1.0;
        for (m, f) in force.iter_mut().zip(&p.constants[..4]) {
            m[N - 1] += f;
        }
        force[0][XW] -= plant.c_w;
        force[0][VW] -= plant.b_w;
        for (m, sign) in [(1, -1.0), (2, 1.0)] {
            force[m][XCW] += sign * plant.c_s;
            force[m][XS] -= sign * plant.c_s;
            force[m][VCW] += sign * plant.b_s;
            force[m][VS] -= sign * plant.b_s;
        }
        force[2][Z_F] -= 1.0;
        force[3][Z_F] += 1.0;
        force[3][XP] -= plant.c_p;
        force[3][VP] -= plant.b_p;
        let mass = [p.mill_roll_mass, plant.m_cw, plant.m_s, plant.m_p];
        for i in 0..4 {
            a[i][i + 4] = 1.0;
            for j in 0..N {
                a[i + 4][j] = force[i][j] / mass[i];
            }
        }
        a[VW][Z_MILL] += 1.0;
        let w = plant.drive.motor.current_loop_rate;
        a[Z_F][Z_F] = -w;
        a[Z_F][Z_CMD] = w;
        a[Z_RHO][Z_RATE] = 1.0;
        for chain in [Z_NIP, Z_MILL] {
            a[chain][chain + 1] = 1.0;
            a[chain + 1][chain + 2] = 1.0;
            a[chain + 2][chain + 3] = 1.0;
        }
        a
    }

    /// Φ and the bound rows at parameters p (rare: out of line, off the per-sample path).
    #[cold]
    #[inline(never)]
    fn build(&self, plant: &Lumped, p: &Parameters) -> Step {
        // z as long as the oscillators need: the unused oscillator rows and columns are zero,
        // so a longer z gives the same bits (test).
        match self.oscillators.len() {
            0 => self.build_sized::<Z_PLAIN>(plant, p),
            1 => self.build_sized::<{ Z_PLAIN + 2 }>(plant, p),
            2 => self.build_sized::<{ Z_PLAIN + 4 }>(plant, p),
            3 => self.build_sized::<{ Z_PLAIN + 6 }>(plant, p),
            _ => self.build_sized::<NZ>(plant, p),
        }
    }

    /// `build` with z of N entries (21 + 2 per oscillator at least).
    fn build_sized<const N: usize>(&self, plant: &Lumped, p: &Parameters) -> Step {
        self.build_sized_from::<N>(plant, p, self.sample_time, None)
    }

    /// Φ over 2, 3, … `BLOCK` samples (`step_block`) from Φ over one sample, the bound rows
    /// over the whole block only.
    #[cold]
    #[inline(never)]
    fn build_spans(&self, plant: &Lumped, p: &Parameters) -> [Step; BLOCK - 1] {
        match self.oscillators.len() {
            0 => self.build_spans_sized::<Z_PLAIN>(plant, p),
            1 => self.build_spans_sized::<{ Z_PLAIN + 2 }>(plant, p),
            2 => self.build_spans_sized::<{ Z_PLAIN + 4 }>(plant, p),
            3 => self.build_spans_sized::<{ Z_PLAIN + 6 }>(plant, p),
            _ => self.build_spans_sized::<NZ>(plant, p),
        }
    }

    /// `build_spans` with z of N entries: all N rows of Φ over one sample (the Taylor series
    /// of `expm::exp_rows`, else Padé), then Φ's 8 rows over n + 1 samples as those over n
    /// times it (Φ_{n+1} = Φ_n·Φ_1: n rounding steps, not the e^ρ of one long series). The
    /// whole block is built with its bound rows; the spans inside share its other rows (δ's
    /// derivative rows are A's, the same for every span) and have no bound rows (the samples
    /// inside are bounded by the whole block's).
    fn build_spans_sized<const N: usize>(
        &self,
        plant: &Lumped,
        p: &Parameters,
    ) -> [Step; BLOCK - 1] {
        let t = self.sample_time;
        let a = self.system_matrix::<N>(plant, p);
        let at = a.map(|row| row.map(|v| v * t));
        let balanced = Balanced::<N>::of(&nonzeros(&at));
        let one: Matrix<N> = exp_rows::<N, N>(&balanced).unwrap_or_else(|| expm(&at));
        let mut spans = [[[0.0; N]; 8]; BLOCK];
        spans[0].copy_from_slice(&one[..8]);
        // (Plain products, not `mul_add`: this cold code is built without FMA, where
        // `mul_add` is a library call.)
        for n in 1..BLOCK {
            for i in 0..8 {
                let row = &spans[n - 1][i];
                let mut next = [0.0; N];
                for (k, phi_k) in one.iter().enumerate() {
                    if row[k] != 0.0 {
                        for j in 0..N {
                            next[j] += row[k] * phi_k[j];
                        }
                    }
                }
                spans[n][i] = next;
            }
        }
        let whole = self.build_sized_from::<N>(plant, p, BLOCK as f64 * t, Some(spans[BLOCK - 1]));
        core::array::from_fn(|n| {
            if n + 2 == BLOCK {
                return whole.clone();
            }
            let mut step = whole.clone();
            step.columns = columns_of::<N>(&spans[n + 1]);
            for row in [
                &mut step.tail,
                &mut step.tail_after_parabola,
                &mut step.rate_after_parabola,
            ] {
                row.0 = [f64::INFINITY; NC];
            }
            step
        })
    }

    /// `build_sized` over `span` seconds (one sample, or `BLOCK` for `build_spans`) with Φ's 8
    /// rows given (`build_spans`) or computed here (None).
    fn build_sized_from<const N: usize>(
        &self,
        plant: &Lumped,
        p: &Parameters,
        span: f64,
        rows: Option<[[f64; N]; 8]>,
    ) -> Step {
        let t = span;
        let a = self.system_matrix::<N>(plant, p);
        // A and A·T over their nonzero entries (A is mostly zero: the held inputs).
        let a_entries = nonzeros(&a);
        let at_entries: Vec<_> = a_entries.iter().map(|&(i, j, v)| (i, j, v * t)).collect();
        // Φ's 8 mechanical rows only (the inputs' rows are never used): the Taylor series of
        // A·T over its entries, or Padé on the whole matrix if A·T's balanced norm is too
        // large for the series (`expm::exp_rows`).
        let balanced = Balanced::<N>::of(&at_entries);
        let phi = rows.unwrap_or_else(|| {
            exp_rows(&balanced).unwrap_or_else(|| {
                let full = expm(&a.map(|row| row.map(|v| v * t)));
                core::array::from_fn(|i| full[i])
            })
        });
        let mut step = Step {
            parameters: *p,
            range: p.range(self.tolerance),
            columns: columns_of::<N>(&phi),
            derivatives: [Pair([0.0; 2]); NB],
            correction_derivatives: [Pair([0.0; 2]); N_CORRECTION],
            tail: Row([0.0; NC]),
            tail_after_parabola: Row([0.0; NC]),
            rate_after_parabola: Row([0.0; NC]),
            inverse_mill_roll_mass: 1.0 / p.mill_roll_mass,
            snap: Row([0.0; NC]),
        };
        let delta_row = self.delta_row::<N>(&p.constants);
        let accel = row_times_sparse(&row_times_sparse(&delta_row, &a_entries), &a_entries);
        let jerk = row_times_sparse(&accel, &a_entries);
        let snap = row_times_sparse(&jerk, &a_entries);
        // Over the base only: the correction inputs are left out of δ'', δ''' (module doc).
        for j in 0..NB {
            if let Some(zj) = z_index(j, N) {
                step.derivatives[j].0 = [accel[zj], jerk[zj]];
                step.snap[j] = snap[zj];
            }
        }
        for (i, pair) in step.correction_derivatives.iter_mut().enumerate() {
            let zj = z_index(C_NIP + i, N).expect("a correction input");
            pair.0 = [accel[zj], jerk[zj]];
        }
        // Σ_{n≥2} Tⁿ/n!·(C·|d Aⁿ| + b·|d Aⁿ⁺¹|) with w_n = d·(A·T)ⁿ/n!, so that
        // d·Aⁿ⁺¹·Tⁿ/n! = w_{n+1}·(n+1)/T, and the same from n = 3 (the rest after the
        // parabola). Open: the bound of δ itself, Σ |d·Aⁿ|·Tⁿ/n! (weights 1 and 0).
        // Clamped: as open, δ's rows (its g+ bound as the released nip's g−, `stays_pressing`).
        let (k, b) = if p.open || p.clamped {
            (1.0, 0.0)
        } else {
            (p.nip_stiffness, p.nip_damping)
        };
        let next = |w: &[f64; N], n: usize| {
            let (mut out, inverse) = (row_times_sparse(w, &at_entries), 1.0 / n as f64);
            for v in out.iter_mut() {
                *v *= inverse;
            }
            out
        };
        // The rest after the last term kept, bounded in A·T's balanced units (D, ρ = ‖B‖_∞ of
        // `balanced`): with w̃ = w·D, ‖w̃_{i+1}‖₁ ≤ ‖w̃_i‖₁·ρ/(i+1), and an entry of
        // w̃_{i+1} at most ‖w̃_i‖₁·max_k |B_kj|/(i+1) over the rows k the series reaches
        // from δ (`reached`: the others' entries of w are 0), so for m ≥ 1
        // |w_{n+1+m}[j]| ≤ W·g_j·ρ^{m−1}·(n+1)!/(n+1+m)!, W = ‖w̃_{n+1}‖₁,
        // g_j = max_{k reached} |(A·T)_kj|/d_k. Summed: the C-part's rest
        // C·|w_{n+1}[j]| + C·W·g_j/(n+2)/(1 − q) and the rate's rest W·g_j/T/(1 − q),
        // q = ρ/(n+2) (Σ_{m≥1} ρ^{m−1}(n+1)!/(n+m)! ≤ 1/(1 − q)). The series stops once each
        // rest is below 2⁻⁵³ of its sum (a proved bound, added: the rows stay upper bounds).
        let (rho, d) = (balanced.norm, &balanced.d);
        let mut reached = [false; N];
        loop {
            let mut grew = false;
            for &(k, j, _) in &at_entries {
                if (reached[k] || delta_row[k] != 0.0) && !reached[j] {
                    (reached[j], grew) = (true, true);
                }
            }
            if !grew {
                break;
            }
        }
        let mut g = [0.0f64; N];
        for &(k, j, v) in &at_entries {
            if reached[k] {
                g[j] = g[j].max(v.abs() / d[k]);
            }
        }
        let mut w_n = next(&next(&delta_row, 1), 2);
        let (mut tail, mut after_parabola) = ([0.0; N], [0.0; N]);
        // And δ' alone from n = 3, Σ_{n≥3} |d·Aⁿ⁺¹|·Tⁿ/n! (the released nip's g−, with the
        // open matrices).
        let mut rate_after_parabola = [0.0; N];
        let mut converged = false;
        for n in 2..=SERIES_TERMS {
            let w_next = next(&w_n, n + 1);
            let rate_weight = (n + 1) as f64 / t;
            for j in 0..N {
                let rate_term = w_next[j].abs() * rate_weight;
                let term = k * w_n[j].abs() + b * rate_term;
                tail[j] += term;
                if n > 2 {
                    after_parabola[j] += term;
                    rate_after_parabola[j] += rate_term;
                }
            }
            w_n = w_next;
            if n < 4 {
                continue;
            }
            let big_w: f64 = (0..N).map(|j| w_n[j].abs() * d[j]).sum();
            let q = rho / (n + 2) as f64;
            if q >= 1.0 {
                continue;
            }
            let (to_rest, to_rate_rest) = (
                big_w * (k / (n + 2) as f64 + b / t) / (1.0 - q),
                big_w / t / (1.0 - q),
            );
            let rest = |j: usize| (k * w_n[j].abs() + to_rest * g[j], to_rate_rest * g[j]);
            let small = |rest: f64, sum: f64| sum == 0.0 || rest <= f64::EPSILON / 2.0 * sum;
            if (0..N).all(|j| {
                let (r, r_rate) = rest(j);
                small(r, after_parabola[j]) && small(r_rate, rate_after_parabola[j])
            }) {
                for j in 0..N {
                    let (r, r_rate) = rest(j);
                    tail[j] += r;
                    after_parabola[j] += r;
                    rate_after_parabola[j] += r_rate;
                }
                converged = true;
                break;
            }
        }
        for j in 0..NC {
            if let Some(zj) = z_index(j, N) {
                let row = |r: &[f64; N]| if converged { r[zj] } else { f64::INFINITY };
                (step.tail[j], step.tail_after_parabola[j]) = (row(&tail), row(&after_parabola));
                step.rate_after_parabola[j] = row(&rate_after_parabola);
            }
        }
        step
    }

    /// What the spans make of the sample [t, t_next]: exact (with the steps acting summed in
    /// `constants`) or RK4, and the span of samples over which that holds (until the next
    /// span boundary). Matrices made for other steps are dropped.
    #[cold]
    #[inline(never)]
    fn classify(&mut self, t: f64, t_next: f64) {
        let mut constants = [0.0; 5];
        let (mut exact, mut until) = (true, f64::INFINITY);
        for s in &self.spans {
            if t_next <= s.start {
                until = until.min(s.start);
                continue;
            }
            if t >= s.stop {
                continue;
            }
            let active = t >= s.start && t_next <= s.stop;
            // Active: so until it stops; starting or stopping inside: this sample only.
            until = until.min(if active { s.stop } else { t_next });
            match s.form {
                Form::Sine if active => {}
                Form::Constant(target, amplitude) if active => constants[target] += amplitude,
                _ => exact = false,
            }
        }
        self.form_from = t;
        self.form_until = until;
        self.form_exact = exact;
        for o in &mut self.oscillators {
            o.acting = t >= o.start && t < o.stop;
        }
        for step in [&mut self.closed, &mut self.open, &mut self.clamped] {
            if step
                .as_ref()
                .is_some_and(|m| m.parameters.constants != constants)
            {
                *step = None;
            }
        }
        self.constants = constants;
    }

    /// Step the plant from sample `t` to `t_next` exactly if the nip surely stays closed and
    /// linear over it, or surely open (free flight, module doc); returns false (state
    /// untouched) when the RK4 stepper must take it, a state past the divergence bounds
    /// (`simulation::within_bounds`) too.
    #[inline]
    pub fn step(&mut self, plant: &Lumped, t: f64, t_next: f64, y: &mut State) -> bool {
        if !self.enabled {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: the CPU has AVX, AVX2 and FMA (checked at construction).
            return unsafe { self.step_avx(plant, t, t_next, y) };
        }
        self.step_with::<false>(plant, t, t_next, y, false)
    }

    /// Whether the exact step is on (`time.stepper = "auto"` and a plant it can step).
    pub(crate) fn enabled(&self) -> bool {
        self.enabled
    }

    /// Whether `step` runs in AVX, AVX2 and FMA (the CPU has them): `step_with::<true>` may run.
    pub(crate) fn avx(&self) -> bool {
        self.avx
    }

    /// `step` compiled for AVX, the products inlined into it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,fma")]
    unsafe fn step_avx(&mut self, plant: &Lumped, t: f64, t_next: f64, y: &mut State) -> bool {
        self.step_with::<true>(plant, t, t_next, y, false)
    }

    /// The body of `step`, its products in AVX registers if `AVX` (the same bits either way),
    /// specialised to the number of base columns in use (products of a fixed length, unrolled).
    /// `settled`: the plant's sines are settled at t (`Lumped::sines_settled_over`) and it
    /// was refreshed at t, so their values need no checks.
    #[inline(always)]
    pub(crate) fn step_with<const AVX: bool>(
        &mut self,
        plant: &Lumped,
        t: f64,
        t_next: f64,
        y: &mut State,
        settled: bool,
    ) -> bool {
        match self.columns {
            B_OSC => self.step_sized::<AVX, B_OSC>(plant, t, t_next, y, settled),
            14 => self.step_sized::<AVX, 14>(plant, t, t_next, y, settled),
            16 => self.step_sized::<AVX, 16>(plant, t, t_next, y, settled),
            18 => self.step_sized::<AVX, 18>(plant, t, t_next, y, settled),
            _ => self.step_sized::<AVX, NB>(plant, t, t_next, y, settled),
        }
    }

    /// The base columns in use (`ONE_OSCILLATOR` for one sine).
    pub(crate) fn columns(&self) -> usize {
        self.columns
    }

    /// Φ of the open (`open`), the clamped (`clamped`) or the closed nip at this sample's
    /// parameters, recomputed when the plant's have left the range of the last one (rare: out
    /// of line). The clamped nip's range is `CLAMPED_TOLERANCE` wide.
    #[cold]
    #[inline(never)]
    fn refresh(&mut self, plant: &Lumped, open: bool, clamped: bool) {
        let now = if open {
            Parameters::open_nip(plant, self.constants)
        } else if clamped {
            Parameters::clamped_nip(plant, self.constants)
        } else {
            Parameters::of_sample(plant, self.constants)
        };
        let mut step = self.build(plant, &now);
        if clamped {
            step.range = now.range(self.tolerance.max(CLAMPED_TOLERANCE));
        }
        *self.matrices_mut(open, clamped) = Some(Box::new(step));
        self.refreshes += 1;
        self.open_refreshes += open as u64;
    }

    /// `step_with` with `COLUMNS` base columns (`self.columns`; a caller that knows them
    /// calls this directly: no dispatch per sample).
    #[inline(always)]
    pub(crate) fn step_sized<const AVX: bool, const COLUMNS: usize>(
        &mut self,
        plant: &Lumped,
        t: f64,
        t_next: f64,
        y: &mut State,
        settled: bool,
    ) -> bool {
        self.step_bounded::<AVX, COLUMNS, HOT>(plant, t, t_next, y, settled)
    }

    /// A sample the coarse bound did not pass though the nip is on its side at the instant
    /// (next to a crossing, `NEAR_CROSSING`: taken again with the parabola's bound), or
    /// pressing with the clamp of the nip law acting (`RELEASED`: g− = C·δ + b·δ' < 0, the nip
    /// force 0, the rolls parting; stepped with the open matrices if g− stays negative and δ
    /// positive over the sample, `stays_pressing`; `CLAMPED`: g+ = C·δ − b·δ' < 0 after a
    /// touch-down, the nip force 2·C·δ; stepped with the clamped matrices if g+ stays negative
    /// and δ positive): out of line, so that the sample's values
    /// need not be kept across a call on the common path; in AVX if `AVX` (the same bits).
    #[cold]
    #[inline(never)]
    fn step_again<const AVX: bool, const COLUMNS: usize, const MODE: u8>(
        &mut self,
        plant: &Lumped,
        t: f64,
        t_next: f64,
        y: &mut State,
        settled: bool,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: AVX only if the CPU has AVX, AVX2 and FMA (`step`).
            return unsafe { self.step_again_avx::<COLUMNS, MODE>(plant, t, t_next, y, settled) };
        }
        self.step_bounded::<false, COLUMNS, MODE>(plant, t, t_next, y, settled)
    }

    /// `step_again` compiled for AVX, AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,fma")]
    unsafe fn step_again_avx<const COLUMNS: usize, const MODE: u8>(
        &mut self,
        plant: &Lumped,
        t: f64,
        t_next: f64,
        y: &mut State,
        settled: bool,
    ) -> bool {
        self.step_bounded::<true, COLUMNS, MODE>(plant, t, t_next, y, settled)
    }

    /// z at sample instant t from the state `y` (the base columns; the corrections 0), the
    /// roll growth G it is shifted by, δ and δ' there and the mill roll's excitation force
    /// with its first two derivatives; None if a sine is not refreshed at t (RK4 takes it).
    #[inline(always)]
    fn at_sample<const AVX: bool, const COLUMNS: usize>(
        &self,
        plant: &Lumped,
        t: f64,
        y: &State,
        settled: bool,
    ) -> Option<AtSample> {
        let constants = &self.constants;
        let growth = plant.radius_sample - plant.radius0;
        let mut z = Row([0.0; NC]);
        shifted::<AVX, false>(&y[..8], None, growth, &mut z[..]);
        z[B_F] = y[F1] + y[F1 + 1];
        z[B_CMD] = plant.force_command[0] + plant.force_command[1];
        z[B_RATE] = plant.radius_rate_sample;
        let (mut surface, mut surface_rate) = (constants[4], 0.0);
        let mut mill_force = [constants[0], 0.0, 0.0, 0.0];
        if self.steps {
            z[B_ONE] = 1.0;
        }
        // As many oscillators as the base columns hold (`new`): a loop of a fixed length.
        let oscillators = &self.oscillators[..(COLUMNS - B_OSC) / 2];
        if self.multisine {
            multisine_terms(oscillators, t, &mut z);
        }
        for i in 0..oscillators.len() {
            let o = &oscillators[i];
            if !o.acting {
                continue;
            }
            let (s, c) = match o.term {
                // The sine's phase at the sample instant, refreshed by `Lumped::on_sample`
                // (a plant not refreshed at t: RK4 takes the sample).
                None if settled => plant.excitations[o.excitation].settled_sine(),
                None => plant.excitations[o.excitation].sine_at_sample(t)?,
                Some(_) => (z[B_OSC + 2 * i], z[B_OSC + 2 * i + 1]),
            };
            z[B_OSC + 2 * i] = s;
            z[B_OSC + 2 * i + 1] = c;
            match o.target {
                Target::Surface => {
                    surface += s;
                    surface_rate += o.omega * c;
                }
                Target::MillRoll => {
                    mill_force[0] += s;
                    mill_force[1] += o.omega * c;
                    mill_force[2] -= o.omega * o.omega * s;
                    mill_force[3] -= o.omega * o.omega * o.omega * c;
                }
                _ => {}
            }
        }
        let delta = surface + z[XW] - z[XCW];
        let rate = z[B_RATE] + surface_rate + z[VW] - z[VCW];
        Some(AtSample {
            z,
            growth,
            delta,
            rate,
            mill_force,
        })
    }

    /// `step_sized` in `MODE` (`HOT`: the coarse bound, samples it fails near a crossing or
    /// with the nip released handed to `step_again`).
    #[inline(always)]
    fn step_bounded<const AVX: bool, const COLUMNS: usize, const MODE: u8>(
        &mut self,
        plant: &Lumped,
        t: f64,
        t_next: f64,
        y: &mut State,
        settled: bool,
    ) -> bool {
        debug_assert_eq!(self.columns, COLUMNS);
        if !(t >= self.form_from && t_next <= self.form_until) {
            self.classify(t, t_next);
        }
        if !self.form_exact {
            return false;
        }
        let Some(AtSample {
            mut z,
            growth,
            delta,
            rate,
            mill_force,
        }) = self.at_sample::<AVX, COLUMNS>(plant, t, y, settled)
        else {
            return false;
        };
        // The side of the nip at the sample instant picks the matrices; each bounds its own
        // side over the whole sample below. Not pressing (δ ≤ 0, NaN too): free flight.
        let pressing = delta > 0.0;
        // Released: pressing, yet no nip force (the clamp), free flight as while open.
        let open = !pressing || MODE == RELEASED;
        // Clamped: pressing with the nip force 2·C·δ (b·δ' ≥ C·δ, after a touch-down).
        let clamped = pressing && MODE == CLAMPED;
        let fresh = match self.matrices(open, clamped) {
            Some(m) => Parameters::holds::<AVX>(&m.range, plant),
            None => false,
        };
        if !fresh {
            self.refresh(plant, open, clamped);
        }
        let Some(m) = self.matrices(open, clamped).as_deref() else {
            return false;
        };
        let tail_sum = |z: &Row| {
            #[cfg(target_arch = "x86_64")]
            if AVX {
                // SAFETY: AVX only if the CPU has it (`step`).
                return unsafe { remainder_avx::<COLUMNS>(&m.tail, z) };
            }
            remainder(&m.tail, z)
        };
        let h = self.sample_time;
        // Products of lengths fixed at compile time (unrolled, no index checks).
        let columns = m.columns.first_chunk::<COLUMNS>().expect("COLUMNS ≤ NB");
        // The bound over the sample decides; the base product is taken with δ'', δ''' before
        // it (one pass over the base columns), the correction's columns after it. The bound
        // in two stages: the coarse one of the first order (cheap, passed by nearly every
        // sample away from a crossing), and if it fails the parabola's (out of line).
        let (base, correction) = if open {
            // Free flight: the nip force is 0 (`contact::nip_force` for δ ≤ 0) and the
            // plant linear without C_CW and b_CW; its correction is M_W's alone.
            let forces = mill_roll_forces(plant, &z, &mill_force);
            mill_correction(plant, m, &mut z, forces, [0.0; 3], &mill_force);
            // δ(s) ≤ δ(0) + max(0, δ'(0)·s) + Σ_{n≥2} |d·Aⁿ|·|z|·Tⁿ/n! on [0, T] (module doc),
            // or else the parabola's bound (`stays_open`): below the level −BOUNCE_TOLERANCE
            // the RK4 stepper locates crossings through, with the closed bound's margin for the
            // round-off of δ and the correction's rest, no touch-down (nor one that re-opens
            // inside the sample) can hide in the sample.
            // The simulation then tracks δ at the sample instants (a bounce's min_delta): the
            // lowest δ of a flight, where δ' = 0 inside a sample, is missed by at most
            // |δ''|·T²/8 (2 nm per m/s² at 8 kHz; RK4's substep ends by a sixteenth of that).
            let upper = delta + (rate * h).max(0.0) + 2.0 * tail_sum(&z) + 1e-5 * delta.abs();
            let stays_open_coarsely = upper < -BOUNCE_TOLERANCE;
            if MODE == RELEASED {
                let (k, b) = (plant.k_cw, plant.b_cw);
                let pairs = &m.derivatives[..COLUMNS];
                if !stays_pressing::<AVX>(m, &z, pairs, [delta, rate], (k, b), h, Some(-1.0)) {
                    return false;
                }
            } else if !stays_open_coarsely {
                if MODE == HOT {
                    // Worth the parabola's bound only if the parabola itself stays below the
                    // level (a filter, not the bound: NaN fails it).
                    let pairs = &m.derivatives[..COLUMNS];
                    let (accel, _) = model_derivatives::<AVX>(m, &z, pairs);
                    let level = BOUNCE_TOLERANCE;
                    return parabola_stays_above(-delta, -rate, -accel, h, level)
                        && self.step_again::<AVX, COLUMNS, NEAR_CROSSING>(
                            plant, t, t_next, y, settled,
                        );
                }
                if !stays_open::<AVX>(m, &z, &m.derivatives[..COLUMNS], delta, rate, h) {
                    return false;
                }
            }
            let base_z = z.first_chunk::<COLUMNS>().expect("COLUMNS ≤ NB");
            let base = fused_product::<AVX, COLUMNS>(columns, None, base_z).0;
            let mill = m.columns[C_MILL..].first_chunk::<3>().expect("3 columns");
            let values = z[C_MILL..].first_chunk::<3>().expect("3 values");
            (base, fused_product::<AVX, 3>(mill, None, values).0)
        } else {
            // δ'', δ''' first: the correction inputs and the bound wait on them.
            let pairs = m
                .derivatives
                .first_chunk::<COLUMNS>()
                .expect("COLUMNS ≤ NB");
            let base_z = z.first_chunk::<COLUMNS>().expect("COLUMNS ≤ NB");
            let (base, (accel, jerk)) = fused_product::<AVX, COLUMNS>(columns, Some(pairs), base_z);
            // Summed now (the compiler would sink the sums past the bound, holding the
            // partial ones across it, spilled): a pass through memory it keeps in place.
            let base = core::hint::black_box(base);
            // The parameter change since Φ as held inputs (module doc): derivatives 0..2 of
            // ΔC·δ + Δb·δ' and of Δ(1/M_W)·F_W at the sample instant, from the derivatives
            // of δ at this sample's parameters: δ'' and δ''' of Φ's A plus their change to
            // first order (below), so that the correction leaves the third order.
            let (k, b) = (plant.k_cw, plant.b_cw);
            // The nip law the matrices step: C·δ + b·δ' closed, 2·C·δ clamped.
            let law = if clamped { (2.0 * k, 0.0) } else { (k, b) };
            let d = [delta, rate, accel, jerk];
            let [accel, jerk] = nip_correction(plant, m, &mut z, &mill_force, law, d);
            // The lower bound of g± = C·δ ∓ b·δ' over the sample (module doc), coarse: the
            // first order less twice the remainder from n = 2; the margin covers the round-off
            // of δ and the rest of the parameter correction (see `stays_pressing`).
            let margin = k * (BOUNCE_TOLERANCE + 1e-5 * delta.abs()) + 2.0 * tail_sum(&z);
            // Both signs compared (`&`, no early exit): one well-predicted branch. Written so
            // that NaN (a diverging state) also falls back to RK4.
            let d = [delta, rate, accel, jerk];
            let mut closed = true;
            for sign in [1.0, -1.0] {
                let [g, g_rate, _] = nip_gap_terms((k, b), sign, d);
                closed &= g + (g_rate * h).min(0.0) > margin;
            }
            // Clamped: g+ < 0 at the instant, never closed; its own bound below.
            if !closed || clamped {
                if MODE == HOT {
                    // Worth the parabola's bound only if the parabolas of g± themselves stay
                    // above the margin's floor (a filter, not the bound: NaN fails it).
                    let floor = k * BOUNCE_TOLERANCE;
                    let mut worth = true;
                    for sign in [1.0, -1.0] {
                        let [g, g_rate, g_accel] = nip_gap_terms((k, b), sign, d);
                        worth &= parabola_stays_above(g, g_rate, g_accel, h, floor);
                    }
                    if worth {
                        return self.step_again::<AVX, COLUMNS, NEAR_CROSSING>(
                            plant, t, t_next, y, settled,
                        );
                    }
                    // Released at the instant (g− < 0, NaN: not): maybe over the sample; or
                    // clamped (g+ < 0, just after a touch-down): maybe over the sample.
                    if k * delta + b * rate < -floor {
                        return self
                            .step_again::<AVX, COLUMNS, RELEASED>(plant, t, t_next, y, settled);
                    }
                    let clamped = k * delta - b * rate < -floor;
                    return clamped
                        && self.step_again::<AVX, COLUMNS, CLAMPED>(plant, t, t_next, y, settled);
                }
                let pairs = &m.derivatives[..COLUMNS];
                let clamp = if clamped { Some(1.0) } else { None };
                if !stays_pressing::<AVX>(m, &z, pairs, [delta, rate], (k, b), h, clamp) {
                    return false;
                }
            }
            let (range, values) = (correction_columns(m), correction_inputs(&z));
            (
                base,
                fused_product::<AVX, N_CORRECTION>(range, None, values).0,
            )
        };
        // The next ten states, stored only within the divergence bounds (else RK4 takes the
        // sample and reports it: a caller keeps no copy of the state before an exact step).
        let mut next = [0.0; N_LINEAR];
        shifted::<AVX, true>(&base, Some(&correction), growth, &mut next);
        let (a, rest) = self.decay;
        #[cfg(target_arch = "x86_64")]
        if AVX {
            use core::arch::x86_64::*;
            // As a pair (read as one next sample: `shifted`); the same operations per lane.
            // SAFETY: SSE2 loads of elements F1, F1 + 1 < N_STATE and of the two held
            // commands, a store of elements F1, F1 + 1 < N_LINEAR of `next`.
            unsafe {
                let f = _mm_loadu_pd(y.as_ptr().add(F1));
                let command = _mm_loadu_pd(plant.force_command.as_ptr());
                let f = _mm_add_pd(
                    _mm_mul_pd(_mm_set1_pd(a), f),
                    _mm_mul_pd(_mm_set1_pd(rest), command),
                );
                _mm_storeu_pd(next.as_mut_ptr().add(F1), f);
            }
        }
        if !AVX || cfg!(not(target_arch = "x86_64")) {
            for i in 0..2 {
                next[F1 + i] = a * y[F1 + i] + rest * plant.force_command[i];
            }
        }
        if !within_bounds_of::<N_LINEAR>(&next) {
            return false;
        }
        y[..N_LINEAR].copy_from_slice(&next);
        self.exact_samples += 1;
        self.open_samples += open as u64;
        self.clamped_samples += clamped as u64;
        true
    }

    /// Φ of the closed nip over `n` samples (1 ≤ n ≤ `BLOCK`) while `blocks`.
    #[inline(always)]
    fn closed_over(&self, n: usize) -> Option<&Step> {
        match n {
            1 => self.closed.as_deref(),
            _ => self.closed_spans.as_deref().map(|s| &s[n - 2]),
        }
    }

    /// `BLOCK` samples at once from t = `instants[0]` while the nip surely stays closed over
    /// all of them (the steady loop, `Simulation::steady_loop`; issue 6): one product with
    /// the closed nip's Φ over the block from z at t, the first sample's command held
    /// throughout, and x_w, x_cw, x_s, x_p at the samples inside from Φ over 1, 2, …
    /// samples (the first inside the same bits as a single step's). The commands of the
    /// samples inside, known once the drive has read each (`block_sample`), enter by
    /// superposition: the augmented system is linear and time-invariant over the block, so
    /// the step Δ_j of the command sum at sample j (from sample j − 1's) adds Φ over the
    /// samples after it times the command's unit column (`commit_block`).
    ///
    /// The bound is the single step's parabola over the block (g, g', g'' at its start, the
    /// remainder row from the third order over the block; the coarse bound, its remainder
    /// from the second order, fails over eight samples: there the big terms of δ'' summed
    /// in absolute value outgrow the nip force), its slack (the parabola's least value over the
    /// block less the margin) left for the command steps inside: g and g' do not depend on
    /// the command directly, so |g(s)| of a unit command held from the zero state is at most
    /// the coarse remainder row's command entry over s, and the BLOCK − 1 steps Δ_j together
    /// at most (BLOCK − 1) times that entry over the block times the largest |Δ_j|. Returns that
    /// largest step the slack allows (N; the caller checks each step against it and ends the
    /// block before one beyond it). The parameter correction is cubic over the block, its
    /// parameters a line in time (`block_correction`, at `parameters`: the mean of the
    /// samples' own; a single step holds each sample's).
    /// None (nothing stepped; the classification and the matrices may have been refreshed):
    /// single steps take the samples.
    #[inline(always)]
    pub(crate) fn step_block<const AVX: bool, const COLUMNS: usize>(
        &mut self,
        plant: &Lumped,
        instants: &[f64; BLOCK + 1],
        y: &State,
        settled: bool,
        parameters: &BlockParameters,
    ) -> Option<f64> {
        debug_assert_eq!(self.columns, COLUMNS);
        let (t, t_end) = (instants[0], instants[BLOCK]);
        // A span boundary inside the block: single steps classify it.
        if !(t >= self.form_from && t_end <= self.form_until && self.form_exact) {
            return None;
        }
        let AtSample {
            mut z,
            growth,
            delta,
            rate,
            mill_force,
        } = self.at_sample::<AVX, COLUMNS>(plant, t, y, settled)?;
        // Pressing at the instant (NaN: not).
        if delta.is_nan() || delta <= 0.0 {
            return None;
        }
        let fresh = match &self.closed {
            Some(m) => Parameters::holds::<AVX>(&m.range, plant),
            None => false,
        };
        if !fresh {
            self.refresh(plant, false, false);
        }
        // Φ over 2, 3, … samples at the closed nip's parameters, made when a block first needs
        // them after each refresh of its matrices (a run that takes no block never makes them).
        if let Some(p) = self.closed.as_ref().map(|m| m.parameters) {
            if self
                .closed_spans
                .as_ref()
                .is_none_or(|spans| spans[0].parameters != p)
            {
                self.closed_spans = Some(Box::new(self.build_spans(plant, &p)));
            }
        }
        let (Some(m), Some(whole)) = (self.closed.as_deref(), self.closed_over(BLOCK)) else {
            return None;
        };
        let derivatives = m.derivatives.first_chunk::<COLUMNS>();
        let derivatives = derivatives.expect("COLUMNS ≤ NB");
        let base_z = z.first_chunk::<COLUMNS>().expect("COLUMNS ≤ NB");
        // δ'', δ''' only (the same bits as `fused_product`'s): the products of the samples
        // inside and of the end follow the drives (below).
        let (accel, jerk) = derivative_product(derivatives, base_z);
        let (k, b) = (parameters.nip_stiffness, parameters.nip_damping);
        let d = [delta, rate, accel, jerk];
        let mu_w = parameters.inverse_mill_roll_mass;
        // δ'''' over the base (the correction inputs 0 here): the correction's cubic terms, so
        // that its rest over the block is of the fourth order.
        let snap = {
            // Four partial sums (no chain of COLUMNS dependent products).
            let mut part = [0.0; 4];
            for j in 0..COLUMNS {
                part[j % 4] = m.snap[j].mul_add(z[j], part[j % 4]);
            }
            (part[0] + part[1]) + (part[2] + part[3])
        };
        // The samples' parameters step from the first's (the plant's now) to the last's; the
        // correction takes the line through their middles: at 0 the first's less half a
        // step, its rate a step per sample.
        let first = [plant.k_cw, plant.b_cw, plant.inverse_mass[0]];
        let mean = [k, b, mu_w];
        let half_steps = (BLOCK - 1) as f64;
        let step: [f64; 3] = core::array::from_fn(|i| (mean[i] - first[i]) * 2.0 / half_steps);
        let at_start: [f64; 3] = core::array::from_fn(|i| first[i] - 0.5 * step[i]);
        let rates: [f64; 3] = core::array::from_fn(|i| step[i] / self.sample_time);
        let [accel, jerk] =
            block_correction(plant, m, &mut z, &mill_force, at_start, rates, d, snap);
        let tail = {
            #[cfg(target_arch = "x86_64")]
            if AVX {
                // SAFETY: AVX only if the CPU has it (`step`).
                unsafe { remainder_avx::<COLUMNS>(&whole.tail_after_parabola, &z) }
            } else {
                remainder(&whole.tail_after_parabola, &z)
            }
            #[cfg(not(target_arch = "x86_64"))]
            remainder(&whole.tail_after_parabola, &z)
        };
        let margin = k * (BOUNCE_TOLERANCE + 1e-5 * delta.abs()) + 2.0 * tail;
        let (d, h) = ([delta, rate, accel, jerk], t_end - t);
        // Both signs compared (NaN fails: not above 0).
        let (mut closed, mut slack) = (true, f64::INFINITY);
        for sign in [1.0, -1.0] {
            let [g, g_rate, g_accel] = nip_gap_terms((k, b), sign, d);
            closed &= parabola_stays_above(g, g_rate, g_accel, h, margin);
            slack = slack.min(parabola_minimum(g, g_rate, g_accel, h) - margin);
        }
        if !closed {
            return None;
        }
        // Twice the steps' share, as the remainder's: Σ_{n<BLOCK} of the remainder row's command
        // entry over n samples, each at most the entry over the whole block (its terms grow
        // with the span). No entry (the command cannot move g within a block): any step.
        let largest_step = slack / (2.0 * (BLOCK - 1) as f64 * whole.tail[B_CMD]);
        // The products for the samples inside and the end wait for `block_sample` and
        // `commit_block`: next to the drives, which do not depend on them (their commands act
        // a sample later), they run beside them.
        *self.block = Pending { z, growth };
        Some(largest_step)
    }

    /// Sample j (1 ≤ j < `BLOCK`) inside the block `step_block` made, at its instant t: the
    /// positions with the first sample's command held plus the command changes `changes[i]`
    /// of the samples 1 ≤ i < j before it (Φ over j − i samples times the command's unit
    /// column). The plant is refreshed at the block's first sample (δ's growth from there).
    #[inline(always)]
    pub(crate) fn block_sample<const AVX: bool, const COLUMNS: usize>(
        &self,
        plant: &Lumped,
        j: usize,
        t: f64,
        changes: &[f64; BLOCK],
    ) -> BlockSample {
        // x_w, x_cw, x_s, x_p as a single step's rows (`position_rows`), computed here, next
        // to the drive before (it runs beside them).
        let mut x = [0.0; 8];
        {
            let Pending { z, growth } = &*self.block;
            let base_z = z.first_chunk::<COLUMNS>().expect("COLUMNS ≤ NB");
            let values = correction_inputs(z);
            let step = self.closed_over(j).expect("made with the block");
            let one = step.columns.first_chunk::<COLUMNS>().expect("COLUMNS ≤ NB");
            let mut rows = [0.0; 8];
            rows[..4].copy_from_slice(&position_rows::<AVX, COLUMNS>(one, base_z));
            let mut rows_correction = [0.0; 8];
            let correction = position_rows::<AVX, N_CORRECTION>(correction_columns(step), values);
            rows_correction[..4].copy_from_slice(&correction);
            let mut positions = [0.0; 8];
            shifted::<AVX, true>(&rows, Some(&rows_correction), *growth, &mut positions);
            x[..4].copy_from_slice(&positions[..4]);
        }
        for i in 1..j {
            if let Some(step) = self.closed_over(j - i) {
                let column = &step.columns[B_CMD].0;
                for r in 0..4 {
                    x[r] = column[r].mul_add(changes[i], x[r]);
                }
            }
        }
        let none = ExcitationValues::default();
        BlockSample {
            position: x[XS] - x[XP],
            delta: plant.penetration(t, &x, &none).0,
        }
    }

    /// The state at sample n (1 ≤ n ≤ `BLOCK`) of the block `step_block` made into y: Φ over
    /// n samples from its z (the end's product made already for n = `BLOCK`) plus the
    /// command changes `changes[i]` of the samples i < n (Φ over n − i samples times the
    /// command's unit column), the current loop's force states sample by sample with the
    /// drives' commands `commands[i]` (as single steps). False (y untouched): the state
    /// would leave the divergence bounds. Counts the samples stepped.
    #[inline(always)]
    pub(crate) fn commit_block<const AVX: bool>(
        &mut self,
        n: usize,
        y: &mut State,
        commands: &[[f64; 2]; BLOCK],
        changes: &[f64; BLOCK],
    ) -> bool {
        let mut next = [0.0; N_LINEAR];
        if n == BLOCK {
            if !self.block_state_at_with::<AVX>(BLOCK, &mut next) {
                return false;
            }
        } else if !self.block_state_at(n, &mut next) {
            return false;
        }
        for i in 1..n {
            let Some(step) = self.closed_over(n - i) else {
                return false;
            };
            let column = &step.columns[B_CMD].0;
            for r in 0..8 {
                next[r] = column[r].mul_add(changes[i], next[r]);
            }
        }
        let (a, rest) = self.decay;
        for f in 0..2 {
            let mut force = y[F1 + f];
            for command in &commands[..n] {
                force = a * force + rest * command[f];
            }
            next[F1 + f] = force;
        }
        if !within_bounds_of::<N_LINEAR>(&next) {
            return false;
        }
        y[..N_LINEAR].copy_from_slice(&next);
        self.exact_samples += n as u64;
        self.block_samples += (n == BLOCK) as u64;
        true
    }

    /// The mechanical states at sample n < `BLOCK` of the block with its first command held
    /// (rare: a block left early), out of line; for n = 1 the bits of a single step of it.
    #[cold]
    #[inline(never)]
    fn block_state_at(&self, n: usize, next: &mut [f64; N_LINEAR]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: the CPU has AVX, AVX2 and FMA (checked at construction).
            return unsafe { self.block_state_at_avx(n, next) };
        }
        self.block_state_at_with::<false>(n, next)
    }

    /// `block_state_at` compiled for AVX, AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,fma")]
    unsafe fn block_state_at_avx(&self, n: usize, next: &mut [f64; N_LINEAR]) -> bool {
        self.block_state_at_with::<true>(n, next)
    }

    #[inline(always)]
    fn block_state_at_with<const AVX: bool>(&self, n: usize, next: &mut [f64; N_LINEAR]) -> bool {
        let Some(m) = self.closed_over(n) else {
            return false;
        };
        let Pending { z, growth } = &*self.block;
        // The base columns in use (the rest are 0 in z: they add nothing).
        let columns = m.columns.first_chunk::<NB>().expect("NB ≤ NC");
        let base_z = z.first_chunk::<NB>().expect("NB ≤ NC");
        let base = match self.columns {
            ONE_OSCILLATOR => {
                let columns = columns.first_chunk::<ONE_OSCILLATOR>().expect("≤ NB");
                let base_z = base_z.first_chunk::<ONE_OSCILLATOR>().expect("≤ NB");
                fused_product::<AVX, ONE_OSCILLATOR>(columns, None, base_z).0
            }
            _ => fused_product::<AVX, NB>(columns, None, base_z).0,
        };
        let values = correction_inputs(z);
        let correction = fused_product::<AVX, N_CORRECTION>(correction_columns(m), None, values).0;
        shifted::<AVX, true>(&base, Some(&correction), *growth, &mut next[..]);
        true
    }

    /// The matrices of the open, the clamped or the closed nip.
    #[inline(always)]
    fn matrices(&self, open: bool, clamped: bool) -> &Option<Box<Step>> {
        if open {
            &self.open
        } else if clamped {
            &self.clamped
        } else {
            &self.closed
        }
    }

    /// `matrices`, to replace them.
    fn matrices_mut(&mut self, open: bool, clamped: bool) -> &mut Option<Box<Step>> {
        if open {
            &mut self.open
        } else if clamped {
            &mut self.clamped
        } else {
            &mut self.closed
        }
    }
}

/// `ExactStepper::step_bounded`'s modes: the common path, a sample near a crossing, one with
/// the nip released, one with the nip clamped after a touch-down.
const HOT: u8 = 0;
const NEAR_CROSSING: u8 = 1;
const RELEASED: u8 = 2;
const CLAMPED: u8 = 3;

/// δ'' and δ''' at the sample instant of the model the exact step integrates (Φ's A with the
/// correction inputs z holds): those of the base (its columns `pairs`) plus the correction
/// inputs' share. Out of line; with `AVX` compiled for FMA (`model_derivatives_fma`).
#[inline(always)]
fn model_derivatives<const AVX: bool>(m: &Step, z: &Row, pairs: &[Pair]) -> (f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        // SAFETY: AVX only if the CPU has AVX, AVX2 and FMA (`ExactStepper::step`).
        return unsafe { model_derivatives_fma(m, z, pairs) };
    }
    model_derivatives_plain(m, z, pairs)
}

/// `model_derivatives_plain` compiled for FMA: each fused product one instruction. Outside
/// FMA code `f64::mul_add` is a library call (~630 instructions per call of this function
/// before); the same bits (both round once).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma")]
#[inline(never)]
unsafe fn model_derivatives_fma(m: &Step, z: &Row, pairs: &[Pair]) -> (f64, f64) {
    model_derivatives_plain(m, z, pairs)
}

#[inline(always)]
fn model_derivatives_plain(m: &Step, z: &Row, pairs: &[Pair]) -> (f64, f64) {
    let base = derivative_product(pairs, &z[..pairs.len()]);
    let inputs = z[C_NIP..].first_chunk::<N_CORRECTION>().expect("6 inputs");
    let (accel, jerk) = derivative_product(&m.correction_derivatives, inputs);
    (base.0 + accel, base.1 + jerk)
}

/// The bound from the parabola (module doc) of a sample pressing at the instant, where the
/// coarse one failed. Closed (`released` false, Φ the closed one): g± of the model stepped
/// (Φ's A and the correction inputs in z) at its exact minimum over the sample less the
/// margin. With ε ≤ the tolerance the parameters' relative change since Φ, on [0, T]
///   |g − parabola| ≤ |g̃ − parabola| + |g − g̃| ≤ tail/(1 − ε) + |g − g̃|,
/// g the plant's, g̃ the model's: the first as the remainder of g̃'s series from n = 3, the
/// tail row made with Φ's C, b (≥ (1 − ε)·this sample's); the second the correction's rest:
/// the model equals the plant at the instant in δ, δ', δ'' (its inputs carry ΔC·δ + Δb·δ'
/// and Δ(1/M_W)·F_W there), so the rest is of order s³ and ≤ 1.5e-8·ε of the sample's change
/// of g (unit tests), ≤ 1.5e-11·(|g'|·T + |g''|·T²/2 + tail). Hence
///   |g − parabola| ≤ 2·tail + C·BOUNCE_TOLERANCE
/// while (1 − 2ε)/(1 − ε)·tail + C·BOUNCE_TOLERANCE ≥ 1.5e-11·(|g'|·T + |g''|·T²/2 + tail),
/// i.e. for a nip force changing by less than C·BOUNCE_TOLERANCE/1.5e-11 in a sample (5e5 N
/// on the paper's nip, which carries 3 kN). The remainder is orders below the coarse bound's
/// from n = 2, and so is what the factor 2 leaves over it; the rest it must cover is smaller
/// by as many orders. 1e-5·|δ|: the round-off of δ (its states measured from the roll
/// growth). The plain remainder: the same bits as the AVX one.
///
/// Released (`clamp` Some(−1), Φ the open one; the clamp acting: `contact::nip_force` is 0
/// while g− = C·δ + b·δ' ≤ 0): with the open matrices (free flight, the model stepped, the
/// plant's own to the order above), g− stays below −margin and δ above BOUNCE_TOLERANCE +
/// margin over the sample (so that no crossing the RK4 stepper would locate is stepped over:
/// the bounce events are as they were), each by its parabola at the instant and its remainder
/// from n = 3 (g−'s: C·that of δ + b·that of δ', the open matrices' rows), the margins as
/// closed.
///
/// Clamped (`clamp` Some(+1), Φ the clamped one: stiffness 2·C, no damping; the clamp acting
/// the other way: `contact::nip_force` is 2·C·δ while g+ = C·δ − b·δ' ≤ 0, just after a
/// touch-down): the same with g+ for g−, the clamped matrices' rows of δ and δ' from n = 3
/// (made with 2·C_Φ, the correction carrying 2·ΔC·δ and Δ(1/M_W)·F_W: the argument above with
/// (k, b) = (2·C, 0)), so that neither the clamp's end nor a lift-off hides in the sample
/// (δ cannot reach 0 while the clamp acts, δ' > C·δ/b > 0 there; bounded all the same). Its
/// matrices' tolerance is `CLAMPED_TOLERANCE` (1e-2): the correction's rest ≤ 2.3e-8·ε of the
/// sample's change of g+ (unit test), ≤ 2.3e-10 of it, so the margins hold for a nip force
/// changing by less than C·BOUNCE_TOLERANCE/2.3e-10 in a sample (3.6e4 N on the paper's nip;
/// after the bouncing roll's touch-downs it changes by about 15 N per sample).
#[inline(always)]
fn stays_pressing<const AVX: bool>(
    m: &Step,
    z: &Row,
    pairs: &[Pair],
    [delta, rate]: [f64; 2],
    (k, b): (f64, f64),
    h: f64,
    clamp: Option<f64>,
) -> bool {
    let (accel, jerk) = model_derivatives::<AVX>(m, z, pairs);
    let tail = remainder(&m.tail_after_parabola, z);
    let round_off = 1e-5 * delta.abs();
    let d = [delta, rate, accel, jerk];
    if let Some(sign) = clamp {
        let rate_tail = remainder(&m.rate_after_parabola, z);
        let margin = k * (BOUNCE_TOLERANCE + round_off) + 2.0 * (k * tail + b * rate_tail);
        // g− = C·δ + b·δ' (released) or g+ = C·δ − b·δ' (clamped).
        let g = nip_gap_terms((k, b), sign, d);
        let level = BOUNCE_TOLERANCE + round_off + 2.0 * tail;
        return parabola_stays_above(-g[0], -g[1], -g[2], h, margin)
            & parabola_stays_above(delta, rate, accel, h, level);
    }
    let margin = k * (BOUNCE_TOLERANCE + round_off) + 2.0 * tail;
    [1.0, -1.0].iter().fold(true, |closed, &sign| {
        let [g, g_rate, g_accel] = nip_gap_terms((k, b), sign, d);
        closed & parabola_stays_above(g, g_rate, g_accel, h, margin)
    })
}

/// g± = C·δ ∓ b·δ' (`sign` ±1) and its first two derivatives at the sample instant from
/// `d` = (δ, δ', δ'', δ'''): the Taylor terms every bound of the pressing nip takes.
#[inline(always)]
fn nip_gap_terms((k, b): (f64, f64), sign: f64, d: [f64; 4]) -> [f64; 3] {
    core::array::from_fn(|i| k * d[i] - sign * b * d[i + 1])
}

/// The open nip's bound from the parabola (module doc), where the coarse one failed: δ of
/// the model stepped below −BOUNCE_TOLERANCE over the sample with the margins of
/// `stays_pressing` (its argument with C = 1, b = 0). δ'' from the base columns `pairs` plus the
/// mill roll's Δ(1/M_W)·F_W (`mill_correction` in z): the plant's own (free flight has no
/// other parameter).
#[inline(always)]
fn stays_open<const AVX: bool>(
    m: &Step,
    z: &Row,
    pairs: &[Pair],
    delta: f64,
    rate: f64,
    h: f64,
) -> bool {
    let (accel, _) = model_derivatives::<AVX>(m, z, pairs);
    let tail = remainder(&m.tail_after_parabola, z);
    let level = -BOUNCE_TOLERANCE - 2.0 * tail - 1e-5 * delta.abs();
    // −δ stays above −level (NaN: not).
    parabola_stays_above(-delta, -rate, -accel, h, -level)
}

/// Whether g0 + g1·s + g2·s²/2 > `level` for every s in [0, h]: at both ends and, where g
/// falls at 0 and rises at h (g2 > 0, the vertex −g1/g2 inside), at the vertex, whose value
/// g0 − g1²/(2·g2) exceeds the level iff 2·g2·(g0 − level) > g1² (no division). Comparisons
/// joined by `&` (no early exit); NaN anywhere makes it false.
#[inline(always)]
fn parabola_stays_above(g0: f64, g1: f64, g2: f64, h: f64, level: f64) -> bool {
    let above = g0 - level;
    let end = above + h * (g1 + 0.5 * h * g2);
    let vertex_inside = (g1 < 0.0) & (g1 + g2 * h > 0.0);
    (above > 0.0) & (end > 0.0) & (!vertex_inside | (2.0 * g2 * above > g1 * g1))
}

/// The least of g0 + g1·s + g2·s²/2 over s in [0, h] (its ends, and its vertex where
/// `parabola_stays_above` finds it inside); for the slack of a block's bound, taken only
/// where that bound holds (no NaN).
#[inline(always)]
fn parabola_minimum(g0: f64, g1: f64, g2: f64, h: f64) -> f64 {
    let end = g0 + h * (g1 + 0.5 * h * g2);
    let vertex_inside = (g1 < 0.0) & (g1 + g2 * h > 0.0);
    let ends = g0.min(end);
    if vertex_inside {
        ends.min(g0 - g1 * g1 / (2.0 * g2))
    } else {
        ends
    }
}

/// The acting multisine terms' A·(sin, cos) of their phases ω·(t − start) + φ at t into their
/// oscillator lanes of z: out of line and first, so that no value of the sample is held across
/// the calls of `sin_cos` (the plain sines' path keeps its values in registers).
#[inline(never)]
fn multisine_terms(oscillators: &[Oscillator], t: f64, z: &mut Row) {
    for (i, o) in oscillators.iter().enumerate() {
        if let (true, Some((amplitude, phase))) = (o.acting, o.term) {
            let (s, c) = (o.omega * (t - o.start) + phase).sin_cos();
            z[B_OSC + 2 * i] = amplitude * s;
            z[B_OSC + 2 * i + 1] = amplitude * c;
        }
    }
}

/// The parts of F_W = −C_W·x_w − b_W·v_w − F_nip + F_exc, the net force on the mill roll, and
/// of its rate that do not depend on the nip: (F_exc − C_W·x_w − b_W·v_w, F_exc' − C_W·v_w),
/// products fused into their sums (one rounding each).
#[inline(always)]
fn mill_roll_forces(plant: &Lumped, z: &[f64; NC], mill_force: &[f64; 4]) -> (f64, f64) {
    let (x, v) = (z[XW], z[VW]);
    (
        (-plant.b_w).mul_add(v, (-plant.c_w).mul_add(x, mill_force[0])),
        (-plant.c_w).mul_add(v, mill_force[1]),
    )
}

/// δ'' and δ''' at the sample instant at this sample's parameters from `d` = (δ, δ', δ'', δ''')
/// of Φ's A, to first order in the change ΔA since Φ. ΔA changes only the accelerations
/// (d·ΔA = 0): Δa_W = −ΔF/M_W + Δ(1/M_W)·F_W and Δa_CW = ΔF/M_CW for the nip force change
/// ΔF = ΔC·δ + Δb·δ', so Δδ'' = d·A·ΔA·z = Δa_W − Δa_CW and
/// Δδ''' = d·A²·ΔA·z + d·A·ΔA·A·z = δ''_{v_W}·Δa_W + δ''_{v_CW}·Δa_CW + (the same change of
/// the rates: ΔF' = ΔC·δ' + Δb·δ'', F_W'), δ''_{v} the coefficients of v_W and v_CW in
/// Φ's δ'' row. Left out, the correction leaves 1.4·ε² of a sample's change instead of
/// 1.5e-8·ε (unit test). `(k, b)`: the nip law at this sample, (C_CW, b_CW) or clamped
/// (2·C_CW, 0), as Φ's at its parameters. `forces`: `mill_roll_forces`. Products fused into
/// their sums.
#[inline(always)]
fn derivatives_at_sample(
    plant: &Lumped,
    m: &Step,
    (k, b): (f64, f64),
    mu_w: f64,
    forces: (f64, f64),
    d: [f64; 4],
) -> [f64; 2] {
    let p = &m.parameters;
    let (dk, db) = (k - p.nip_stiffness, b - p.nip_damping);
    let mu_cw = plant.inverse_mass[1];
    let mu_change = mu_w - m.inverse_mill_roll_mass;
    // F_W and its rate (F_W' = F_exc' − C_W·v_w − b_W·a_w − F_nip', a_w = F_W/M_W).
    let f_w = (-b).mul_add(d[1], (-k).mul_add(d[0], forces.0));
    let f_w_rate = (-b).mul_add(
        d[2],
        (-k).mul_add(d[1], (-plant.b_w * mu_w).mul_add(f_w, forces.1)),
    );
    let change = |force: f64, f_w: f64| (mu_change.mul_add(f_w, -mu_w * force), mu_cw * force);
    let (a_w, a_cw) = change(db.mul_add(d[1], dk * d[0]), f_w);
    let (rate_w, rate_cw) = change(db.mul_add(d[2], dk * d[1]), f_w_rate);
    let row = |j: usize| m.derivatives[j].0[0];
    [
        d[2] + (a_w - a_cw),
        d[3] + row(VCW).mul_add(a_cw, row(VW).mul_add(a_w, rate_w - rate_cw)),
    ]
}

/// The held inputs correcting the closed (or clamped) nip's parameters since Φ (module doc)
/// into z: the nip force's change ΔC·δ + Δb·δ' and M_W's, each with its first two
/// derivatives, from `d` = (δ, δ', δ'', δ''') of Φ's A at the sample instant; `law` the nip
/// law at this sample ((C_CW, b_CW), or (2·C_CW, 0) clamped). Returns δ'' and δ''' at this
/// sample's parameters (`derivatives_at_sample`). A single sample's: the parabola (the
/// inputs' third derivatives, `block_correction`'s cubic terms, stay 0).
#[inline(always)]
fn nip_correction(
    plant: &Lumped,
    m: &Step,
    z: &mut Row,
    mill_force: &[f64; 4],
    (k_law, b_law): (f64, f64),
    d: [f64; 4],
) -> [f64; 2] {
    let p = &m.parameters;
    let (dk, db) = (k_law - p.nip_stiffness, b_law - p.nip_damping);
    let forces = mill_roll_forces(plant, z, mill_force);
    let mu_w = plant.inverse_mass[0];
    let [accel, jerk] = derivatives_at_sample(plant, m, (k_law, b_law), mu_w, forces, d);
    let d = [d[0], d[1], accel, jerk];
    for i in 0..3 {
        z[C_NIP + i] = db.mul_add(d[i + 1], dk * d[i]);
    }
    let nip = [0, 1, 2].map(|i| b_law.mul_add(d[i + 1], k_law * d[i]));
    mill_correction(plant, m, z, forces, nip, mill_force);
    [accel, jerk]
}

/// `nip_correction` over a block of samples (`ExactStepper::step_block`): the parameters a
/// line in time, `at_start` (C_CW, b_CW, 1/M_W) at the block's start and `rate` per second
/// (the samples' steps), and the cubic terms (δ'''' = `snap`): the inputs' derivatives 0..3
/// of ΔC(s)·δ(s) + Δb(s)·δ'(s) and of Δ(1/M_W)(s)·F_W(s).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block_correction(
    plant: &Lumped,
    m: &Step,
    z: &mut Row,
    mill_force: &[f64; 4],
    [k0, b0, mu0]: [f64; 3],
    [k_rate, b_rate, mu_rate]: [f64; 3],
    d: [f64; 4],
    snap: f64,
) -> [f64; 2] {
    let p = &m.parameters;
    let (dk, db) = (k0 - p.nip_stiffness, b0 - p.nip_damping);
    let forces = mill_roll_forces(plant, z, mill_force);
    let [accel, jerk] = derivatives_at_sample(plant, m, (k0, b0), mu0, forces, d);
    let d = [d[0], d[1], accel, jerk, snap];
    // (k(s)·δ + b(s)·δ')⁽ⁿ⁾ at 0 with k(s) = k + k'·s: k·δ⁽ⁿ⁾ + n·k'·δ⁽ⁿ⁻¹⁾ + b·δ⁽ⁿ⁺¹⁾ + n·b'·δ⁽ⁿ⁾.
    let law = |k: f64, b: f64, n: usize| {
        let mut v = k * d[n] + b * d[n + 1];
        if n > 0 {
            v += n as f64 * (k_rate * d[n - 1] + b_rate * d[n]);
        }
        v
    };
    for n in 0..4 {
        z[C_NIP + n] = law(dk, db, n);
    }
    let nip = [0, 1, 2, 3].map(|n| law(k0, b0, n));
    let change = mu0 - m.inverse_mill_roll_mass;
    if change != 0.0 || mu_rate != 0.0 {
        let f = net_mill_force(plant, mu0, forces, nip, mill_force);
        for n in 0..4 {
            let mut v = change * f[n];
            if n > 0 {
                v += n as f64 * mu_rate * f[n - 1];
            }
            z[C_MILL + n] = v;
        }
    }
    [accel, jerk]
}

/// The held inputs correcting M_W since Φ (module doc): derivatives 0..2 of Δ(1/M_W)·F_W at
/// the sample instant, `forces` from `mill_roll_forces`, `nip` the nip force's derivatives
/// 0..2 (0 while open), a_w = F_W/M_W.
#[inline(always)]
fn mill_correction(
    plant: &Lumped,
    m: &Step,
    z: &mut [f64; NC],
    forces: (f64, f64),
    nip: [f64; 3],
    mill_force: &[f64; 4],
) {
    let mu = plant.inverse_mass[0];
    let inverse_mass_change = mu - m.inverse_mill_roll_mass;
    if inverse_mass_change != 0.0 {
        let f = net_mill_force(plant, mu, forces, nip, mill_force);
        for (i, f) in f.into_iter().enumerate() {
            z[C_MILL + i] = inverse_mass_change * f;
        }
    }
}

/// Derivatives 0..N of F_W, the net force on the mill roll, at the sample instant, from the
/// parts without the nip (`forces`), the nip force's derivatives `nip` and the mill roll's
/// excitation (`mill_force`, derivatives 0..4) with a_w = F_W·`mu` (1/M_W): F_W' = F_exc' −
/// C_W·v_w − b_W·a_w − F_nip', and so on. Products fused into their sums. N ≤ 4.
#[inline(always)]
fn net_mill_force<const N: usize>(
    plant: &Lumped,
    mu: f64,
    forces: (f64, f64),
    nip: [f64; N],
    mill_force: &[f64; 4],
) -> [f64; N] {
    let (c, b) = (-plant.c_w * mu, -plant.b_w * mu);
    let mut f = [0.0; N];
    f[0] = forces.0 - nip[0];
    if N > 1 {
        f[1] = b.mul_add(f[0], forces.1) - nip[1];
    }
    for n in 2..N {
        f[n] = b.mul_add(f[n - 1], c.mul_add(f[n - 2], mill_force[n])) - nip[n];
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::simulation::tests::{column, deviation_of_range, run};
    use crate::simulation::Simulation;

    /// The paper winder at half diameter pressing 3 kN, a 10 Hz sine of `amplitude` on the
    /// contact roll; `extra` is spliced into the top level of the JSON.
    /// The paper plant at `start` and `sample_time` (`paper_plant_at`), its exact stepper and
    /// the parameters of its closed and its open nip there with the held `constants`.
    fn paper_nips_at(
        start: f64,
        sample_time: f64,
        constants: Constants,
    ) -> (Simulation, ExactStepper, [Parameters; 2]) {
        let c = paper_plant_at(start, sample_time);
        let sim = Simulation::new(&c).unwrap();
        let stepper = ExactStepper::new(&c, &sim.plant);
        let nips = [
            Parameters::of_sample(&sim.plant, constants),
            Parameters::open_nip(&sim.plant, constants),
        ];
        (sim, stepper, nips)
    }

    /// The paper plant (`config`, auto) over 1 s from `start` at `sample_time`, its sine
    /// starting there (so that it acts).
    fn paper_plant_at(start: f64, sample_time: f64) -> Config {
        let mut c = config("auto", 4, false, 1000.0, "");
        (c.time.start, c.time.end) = (start, start + 1.0);
        c.time.sample_time = sample_time;
        if let Some(ExcitationConfig::Sine { start: s, .. }) = c.excitation.first_mut() {
            *s = start;
        }
        c
    }

    fn config(stepper: &str, substeps: usize, frozen: bool, amplitude: f64, extra: &str) -> Config {
        let json = format!(
            r#"{{
            "time": {{"start": 3500.0, "end": 3501.0, "sample_time": 125e-6,
                      "substeps": {substeps}, "stepper": "{stepper}"}},
            "winding": {{"frozen": {frozen}, "core_radius": 0.15, "film_thickness": 1.48104e-5,
                         "speed": 8.333333333, "width": 10.0, "film_density": 1390.0}},
            "nip": {{"radius": [0.15, 0.5, 0.8], "stiffness": [8.2e6, 8.4e6, 8.5e6],
                     "damping": [5.2e3, 5.35e3, 5.4e3]}},
            "plant": {{"mill_roll_mass": 2500.0, "contact_roll_mass": 1200.0,
                       "slider_mass": 600.0, "frame_mass": 4000.0,
                       "mill_roll_stiffness": 3.74753e7, "mill_roll_damping": 22581.5,
                       "slider_stiffness": 5e8, "slider_damping": 44721.4,
                       "frame_stiffness": 1.42122e8, "frame_damping": 30159.3,
                       "contact_roll_radius": 0.15}},
            "drive": {{"force_set": 3000.0, "damping_constant": 5000.0,
                       "current_loop_bandwidth": 1000.0, "computation_delay": true}},
            "excitation": [{{"kind": "sine", "target": "contact_roll", "amplitude": {amplitude},
                             "frequency": 10.0, "start": 3500.2}}]
            {extra}
        }}"#
        );
        Config::from_json(&json).unwrap()
    }

    /// Largest deviation of `name` relative to the peak-to-peak of the reference.
    fn deviation(sim: &Simulation, reference: &Simulation, name: &str) -> f64 {
        deviation_of_range(column(sim, name), column(reference, name))
    }

    /// The recorded delta at the sample instants after `t0`.
    /// The config of `config_for(stepper)` with `wave` as its only excitation, run to
    /// 3500.52 s with the automatic stepper and with RK4: `[auto, rk4]`.
    fn with_wave_under_both_steppers(
        wave: &str,
        config_for: impl Fn(&str) -> Config,
    ) -> [Simulation; 2] {
        ["auto", "rk4"].map(|stepper| {
            let mut c = config_for(stepper);
            c.excitation = vec![serde_json::from_str(wave).unwrap()];
            c.time.end = 3500.52;
            run(&c)
        })
    }

    fn delta_after(sim: &Simulation, t0: f64) -> Vec<f64> {
        let (t, delta) = (column(sim, "t"), column(sim, "delta"));
        t.iter()
            .zip(delta)
            .filter(|(t, _)| **t > t0)
            .map(|(_, d)| *d)
            .collect()
    }

    /// Each of the `names` columns of `sim` within 1e-9 of the peak-to-peak of `reference`.
    fn within_1e9_of(sim: &Simulation, reference: &Simulation, names: &[&str]) {
        for name in names {
            let d = deviation(sim, reference, name);
            eprintln!("{name}: {d:e}");
            assert!(d <= 1e-9, "{name} deviates by {d:e} of its range");
        }
    }

    #[test]
    fn a_multisine_is_stepped_exactly_and_its_avx_build_steps_as_the_plain_one_bit_for_bit() {
        // Two terms on the contact roll (their phases computed per sample) besides the sine.
        let terms = r#"{"kind": "multisine", "target": "contact_roll", "frequencies": [7.0, 23.0],
                        "amplitudes": [300.0, 200.0], "phases": [0.3, 1.1], "start": 3500.3}"#;
        let mut c = config("auto", 4, false, 1000.0, "");
        c.excitation.push(serde_json::from_str(terms).unwrap());
        let mut runs = Vec::new();
        for avx in [false, has_avx()] {
            let mut sim = Simulation::new(&c).unwrap();
            sim.exact.avx = avx;
            sim.run(|_| true).unwrap();
            assert_eq!(sim.exact.oscillators.len(), 3);
            assert!(sim.exact.exact_samples >= sim.n_samples - 3);
            runs.push((sim.recorder.data.clone(), sim.state));
        }
        assert_eq!(runs[0], runs[1]);
    }

    #[test]
    fn a_multisine_is_stepped_exactly_and_equals_a_converged_rk4_run() {
        // Starting from zero at a sample instant (a nonzero phase would switch a force on
        // there, which the RK4 runs resolve differently from each other: 5e-7 between 64
        // and 256 substeps).
        let terms = r#"{"kind": "multisine", "target": "contact_roll", "frequencies": [7.0, 23.0],
                        "amplitudes": [300.0, 200.0], "start": 3500.3}"#;
        let mut runs = Vec::new();
        for (stepper, substeps) in [("auto", 4), ("rk4", 64)] {
            let mut c = config(stepper, substeps, false, 1000.0, "");
            c.excitation.push(serde_json::from_str(terms).unwrap());
            runs.push(run(&c));
        }
        assert!(runs[0].exact.exact_samples >= runs[0].n_samples - 3);
        within_1e9_of(
            &runs[0],
            &runs[1],
            &["x_cw", "delta", "f_nip", "x_s", "f_mot"],
        );
    }

    #[test]
    fn exact_stepping_equals_a_converged_rk4_run_while_the_nip_stays_closed() {
        for frozen in [true, false] {
            let exact = run(&config("auto", 4, frozen, 1000.0, ""));
            let reference = run(&config("rk4", 64, frozen, 1000.0, ""));
            // Every sample but those where the sine starts was stepped exactly.
            assert!(
                exact.exact.exact_samples >= exact.n_samples - 2,
                "{}",
                exact.exact.exact_samples
            );
            assert!(exact.events.is_empty() && reference.events.is_empty());
            for name in ["x_cw", "delta", "f_nip", "x_s", "f_mot"] {
                let d = deviation(&exact, &reference, name);
                eprintln!("frozen {frozen} {name}: {d:e}");
                assert!(
                    d <= 1e-9,
                    "frozen {frozen}: {name} deviates by {d:e} of its range"
                );
            }
        }
    }

    #[test]
    fn a_fast_growing_roll_is_stepped_exactly_across_several_refreshes() {
        // Thick film early in the winding: M_W grows by 3.2 %/s (C_CW and b_CW along the
        // tables), past `PARAMETER_TOLERANCE` every 0.3 s; the correction in between keeps
        // the run within 1e-9 of the peak-to-peak of converged RK4 (measured 7.9e-11; with
        // a tolerance of 1e-4, 307 refreshes instead of 4, 7.4e-13).
        let fast = |stepper: &str, substeps: usize| {
            let mut c = config(stepper, substeps, false, 200.0, "");
            c.winding.film_thickness = 1e-3;
            (c.time.start, c.time.end) = (10.0, 11.0);
            if let Some(ExcitationConfig::Sine { start, .. }) = c.excitation.first_mut() {
                *start = 10.2;
            }
            run(&c)
        };
        let (exact, reference) = (fast("auto", 4), fast("rk4", 64));
        assert!(exact.exact.refreshes >= 4, "{}", exact.exact.refreshes);
        assert!(exact.exact.exact_samples >= exact.n_samples - 2);
        assert!(exact.events.is_empty() && reference.events.is_empty());
        within_1e9_of(
            &exact,
            &reference,
            &["x_cw", "delta", "f_nip", "x_s", "f_mot"],
        );
    }

    #[test]
    fn a_step_excitation_is_stepped_exactly_as_a_held_constant() {
        // A 500 N push on the contact roll and a 20 µm surface offset switching on and off
        // while the nip stays closed: exact to 1e-12 of the RK4 limit, where RK4 with 128
        // substeps is 7e-7 off (it sees each switch in the last stage of the sample before).
        // Sample time 2⁻¹³ s and switching times on sample instants, exact in binary: the
        // steps switch between samples, where RK4 sees them too (not inside an RK4 step).
        let dt = 2f64.powi(-13);
        let on = |k: f64| 3500.0 + k * dt;
        let steps = format!(
            r#"[{{"kind": "step", "target": "contact_roll", "amplitude": 500.0,
                  "start": {}, "stop": {}}},
                 {{"kind": "step", "target": "surface", "amplitude": 2e-5, "start": {}}}]"#,
            on(2400.0),
            on(5600.0),
            on(3600.0)
        );
        let mut runs = Vec::new();
        for (stepper, substeps) in [("auto", 4), ("rk4", 64), ("rk4", 128)] {
            let mut c = config(stepper, substeps, false, 1000.0, "");
            c.time.sample_time = dt;
            // An ideal encoder: quantisation flips would amplify RK4's switching error.
            c.drive.encoder_resolution = 0.0;
            if let Some(ExcitationConfig::Sine { start, .. }) = c.excitation.first_mut() {
                *start = on(1600.0); // the sine too starts on a sample instant
            }
            c.excitation
                .extend(serde_json::from_str::<Vec<_>>(&steps).unwrap());
            runs.push(run(&c));
        }
        let exact = &runs[0];
        assert!(runs.iter().all(|r| r.events.is_empty()));
        assert!(exact.exact.exact_samples >= exact.n_samples - 1);
        // RK4 sees a switch in the last stage of the sample before it: an error of first order
        // in its step, which Richardson extrapolation 2·x(h/2) − x(h) removes.
        for name in ["x_cw", "delta", "f_nip"] {
            let (a, c64, c128) = (
                column(exact, name),
                column(&runs[1], name),
                column(&runs[2], name),
            );
            let limit: Vec<f64> = c64.iter().zip(c128).map(|(x, y)| 2.0 * y - x).collect();
            let (lo, hi) = limit
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            let worst = a
                .iter()
                .zip(&limit)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                worst <= 1e-9 * (hi - lo),
                "{name}: {:e} of its range",
                worst / (hi - lo)
            );
        }
    }

    /// One sample from the state of `c` after 3000 samples, the plant refreshed at its
    /// instant (as `Simulation::step_sample` steps it) and then changed by `change`: with
    /// matrices made before the change plus the correction (`stale`, never recomputed) and
    /// with matrices made after. Returns the start state, both end states and `stale`.
    fn stale_and_fresh(
        c: &Config,
        change: impl Fn(&mut Lumped),
    ) -> (State, State, State, ExactStepper, Lumped) {
        let mut sim = Simulation::new(c).unwrap();
        for _ in 0..3000 {
            sim.step_sample().unwrap();
        }
        let mut plant = sim.plant.clone();
        plant.on_sample(sim.t, sim.sample);
        stale_and_fresh_from(c, sim.state, plant, change)
    }

    /// `stale_and_fresh` from state `y0` and `plant` (refreshed at the sample's instant).
    fn stale_and_fresh_from(
        c: &Config,
        y0: State,
        mut plant: Lumped,
        change: impl Fn(&mut Lumped),
    ) -> (State, State, State, ExactStepper, Lumped) {
        let (t, t_next) = (plant.t_sample, plant.t_sample + c.time.sample_time);
        let mut stale = ExactStepper::new(c, &plant);
        stale.tolerance = 1.0;
        assert!(stale.step(&plant, t, t_next, &mut y0.clone()));
        change(&mut plant);
        let (mut y_stale, mut y_fresh) = (y0, y0);
        let refreshes = stale.refreshes;
        assert!(stale.step(&plant, t, t_next, &mut y_stale));
        assert_eq!(
            stale.refreshes, refreshes,
            "within the tolerance: no recomputation"
        );
        let mut fresh = ExactStepper::new(c, &plant);
        assert!(fresh.step(&plant, t, t_next, &mut y_fresh));
        (y0, y_stale, y_fresh, stale, plant)
    }

    /// The largest error of the stale end state relative to the sample's change, per state
    /// (infinite for an error in a state that does not change).
    fn worst_relative_error(y0: &State, y_stale: &State, y_fresh: &State) -> f64 {
        (0..8)
            .map(|i| {
                let (err, change) = ((y_stale[i] - y_fresh[i]).abs(), (y_fresh[i] - y0[i]).abs());
                if err == 0.0 {
                    0.0
                } else {
                    err / change
                }
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_parameter_change_since_the_matrices_is_corrected_within_the_tolerance() {
        // From a state in contact, M_W, C_CW and b_CW changed by ε.
        let c = config("auto", 4, true, 1000.0, "");
        for eps in [1e-4, 1e-3, PARAMETER_TOLERANCE] {
            let (y0, y_stale, y_fresh, ..) = stale_and_fresh(&c, |plant| {
                plant.m_w *= 1.0 + eps;
                plant.inverse_mass[0] = 1.0 / plant.m_w;
                plant.k_cw *= 1.0 - eps;
                plant.b_cw *= 1.0 + eps;
            });
            // 1.5e-8·ε of the sample's change measured (2.3e-10 at 1 %); with the second and
            // third derivatives of δ of Φ's A 1.4·ε², uncorrected 3.9·ε.
            let err = worst_relative_error(&y0, &y_stale, &y_fresh);
            assert!(err <= 5e-8 * eps, "ε {eps}: {err:e} of the change");
        }
    }

    #[test]
    fn a_parameter_change_since_the_clamped_matrices_is_corrected_within_their_tolerance() {
        // The first sample the clamped nip's matrices step in a bouncing run (just after a
        // touch-down), M_W, C_CW and b_CW changed by ε up to `CLAMPED_TOLERANCE`: the
        // correction with (k, b) = (2·C, 0) leaves as little of g+ = C·δ − b·δ' (what the
        // bound takes) as the closed nip's of g± (measured 2.3e-8·ε of the sample's change;
        // 2.5e-7·ε of δ''s change, δ's 8e-10·ε, against RK4 with 256 substeps 1e-12 of the
        // peak-to-peak at ε = 1e-2: `a_clamped_sample_stepped_exactly_equals...`).
        let c = bouncing("auto", 4, 1.0, false);
        let mut sim = Simulation::new(&c).unwrap();
        let (y0, plant) = loop {
            let y0 = sim.state;
            sim.step_sample().unwrap();
            if sim.exact.clamped_samples > 0 {
                break (y0, sim.plant.clone());
            }
        };
        for eps in [1e-4, 1e-3, CLAMPED_TOLERANCE] {
            let (y0, y_stale, y_fresh, stale, p) =
                stale_and_fresh_from(&c, y0, plant.clone(), |p| {
                    p.m_w *= 1.0 + eps;
                    p.inverse_mass[0] = 1.0 / p.m_w;
                    p.k_cw *= 1.0 - eps;
                    p.b_cw *= 1.0 + eps;
                });
            assert_eq!(
                stale.clamped_samples, 2,
                "clamped before and after the change"
            );
            // g+ of the states' part of δ and δ' (the rest is the same in all three).
            let g = |y: &State| p.k_cw * (y[XW] - y[XCW]) - p.b_cw * (y[VW] - y[VCW]);
            let err = (g(&y_stale) - g(&y_fresh)).abs() / (g(&y_fresh) - g(&y0)).abs();
            eprintln!("ε {eps}: {err:e} of g+'s change");
            assert!(err <= 5e-8 * eps, "ε {eps}: {err:e} of g+'s change");
        }
    }

    #[test]
    fn a_mill_roll_mass_change_in_free_flight_is_corrected_within_the_tolerance() {
        // Free flight with the mill roll swinging under its 19 Hz sine, M_W changed by ε:
        // 7.4e-9·ε of the sample's change measured (the parabola's cubic rest; the mill
        // roll is slow against the sample rate). C_CW and b_CW do not act while open: their
        // change leaves the open matrices and the step as they are.
        let c = parked("auto", 4, 0.01, "");
        for eps in [1e-4, 1e-3, PARAMETER_TOLERANCE] {
            let (y0, y_stale, y_fresh, mut stale, mut plant) = stale_and_fresh(&c, |plant| {
                plant.m_w *= 1.0 + eps;
                plant.inverse_mass[0] = 1.0 / plant.m_w;
            });
            let err = worst_relative_error(&y0, &y_stale, &y_fresh);
            assert!(err <= 2e-8 * eps, "ε {eps}: {err:e} of the change");
            let mut y_nip = y0;
            plant.k_cw *= 2.0;
            plant.b_cw *= 2.0;
            let (t, t_next) = (plant.t_sample, plant.t_sample + 125e-6);
            assert!(stale.step(&plant, t, t_next, &mut y_nip));
            assert_eq!(y_nip, y_stale);
            assert_eq!((stale.refreshes, stale.open_samples), (1, 3));
        }
    }

    #[test]
    fn a_lift_off_and_touch_down_inside_one_sample_is_not_stepped_exactly() {
        // A surface wave of one period per sample, 3× the static penetration: the rolls part
        // and touch again inside every sample while delta at the sample instants (the wave's
        // zeros) stays near its static value, so only a bound over the sample can tell.
        let wave = r#"{"kind": "sine", "target": "surface", "amplitude": 1.2e-3,
                       "frequency": 8000.0, "start": 3500.5}"#;
        let [auto, rk4] = &with_wave_under_both_steppers(wave, |s| config(s, 32, true, 0.0, ""));
        let after = delta_after(auto, 3500.5);
        assert!(
            after.iter().all(|&d| d > 0.0),
            "closed at every sample instant"
        );
        assert!(
            !rk4.events.is_empty(),
            "yet the nip opens within the samples"
        );
        // Exact until the wave starts (4000 samples), RK4 from then on: the same events.
        let before_wave = 4000;
        assert!(auto.exact.exact_samples > before_wave - 10);
        assert!(auto.exact.exact_samples <= before_wave);
        assert_eq!(auto.events.len(), rk4.events.len());
        for (a, b) in auto.events.iter().zip(&rk4.events) {
            assert!((a.t_start - b.t_start).abs() < 1e-9 && (a.t_end - b.t_end).abs() < 1e-9);
        }
    }

    #[test]
    fn an_exact_step_that_would_leave_the_divergence_bounds_leaves_the_sample_to_rk4() {
        // Pressing, the nip closed: exact. The C-frame (which the nip does not see: the
        // motor's force is its state) displaced by 999 m, just within the bounds: its spring
        // takes its speed past the bound within the sample while the nip stays as it was. The
        // state is left as it was, for RK4 to take the sample (and report the divergence with
        // the state before it).
        let (_, mut sim, plant) = run_with_plant_refreshed(4000);
        let (t, t_next) = (sim.t, sim.t + 125e-6);
        let mut y = sim.state;
        assert!(sim.exact.step(&plant, t, t_next, &mut y), "closed: exact");
        let mut start = sim.state;
        start[XP] = -999.0;
        let mut y = start;
        assert!(!sim.exact.step(&plant, t, t_next, &mut y));
        assert_eq!(y, start, "untouched");
    }

    #[test]
    fn the_sine_taken_at_a_sample_instant_is_its_value_there() {
        // The oscillator states start from the sine's rotated phase at the sample instant:
        // A·sin is eval's value bit for bit, A·cos its rate / ω to round-off; anywhere else
        // eval is asked.
        let c = config("auto", 4, false, 1000.0, "");
        let mut sim = Simulation::new(&c).unwrap();
        let omega = 2.0 * core::f64::consts::PI * 10.0;
        let mut acting = 0;
        for _ in 0..4000 {
            sim.step_sample().unwrap();
            let (e, t) = (&sim.plant.excitations[0], sim.plant.t_sample);
            assert!(e.sine_at_sample(t + 125e-6).is_none());
            let Some((s, co)) = e.sine_at_sample(t) else {
                assert!(t < 3500.2 + 1e-9, "t = {t}");
                continue;
            };
            acting += 1;
            let (v, r) = e.eval(t, &sim.plant.winding);
            assert_eq!(s, v, "t = {t}");
            assert!((co * omega - r).abs() <= 1e-12 * 1000.0 * omega, "t = {t}");
        }
        assert!(acting >= 2399, "{acting}");
    }

    #[test]
    fn a_sine_not_refreshed_at_the_sample_instant_is_left_to_rk4() {
        // The oscillator starts from the phase `Lumped::on_sample` took at t: a plant last
        // refreshed at another instant is not stepped exactly (and the state is untouched).
        let (c, sim, plant) = run_with_plant_refreshed(3000);
        let (t, t_next) = (sim.t, sim.t + 125e-6);
        let mut stepper = ExactStepper::new(&c, &sim.plant);
        let mut y = sim.state;
        assert!(!stepper.step(&sim.plant, t, t_next, &mut y));
        assert_eq!(y, sim.state);
        assert!(stepper.step(&plant, t, t_next, &mut y));
    }

    /// The 10 Hz sine's run after `samples` samples, and a copy of its plant refreshed at the
    /// next sample's instant (as the simulation refreshes it before the exact step).
    fn run_with_plant_refreshed(samples: usize) -> (Config, Simulation, Lumped) {
        let c = config("auto", 4, false, 1000.0, "");
        let mut sim = Simulation::new(&c).unwrap();
        for _ in 0..samples {
            sim.step_sample().unwrap();
        }
        let mut plant = sim.plant.clone();
        plant.on_sample(sim.t, sim.sample);
        (c, sim, plant)
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx_products_equal_the_plain_ones_bit_for_bit() {
        if !has_avx() {
            return;
        }
        // Values of every magnitude and sign, from a fixed-seed generator.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut draw = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let unit = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            unit * 10f64.powi((seed % 31) as i32 - 15)
        };
        for _ in 0..200 {
            let mut columns = [Column([0.0; 8]); NC];
            for c in columns.iter_mut() {
                c.0.iter_mut().for_each(|v| *v = draw());
            }
            let mut pairs = [Pair([0.0; 2]); NB];
            for r in pairs.iter_mut() {
                r.0.iter_mut().for_each(|v| *v = draw());
            }
            let z = Row(core::array::from_fn(|_| draw()));
            let tail = Row(core::array::from_fn(|_| draw().abs()));
            // The lengths the stepper multiplies (base columns, corrections) and a few more.
            fn same<const N: usize>(columns: &[Column], pairs: &[Pair], z: &[f64]) {
                let columns = columns.first_chunk::<N>().unwrap();
                let (pairs, z) = (pairs.first_chunk::<N>(), z.first_chunk::<N>().unwrap());
                for pairs in [None, pairs] {
                    let plain = fused_product::<false, N>(columns, pairs, z);
                    // SAFETY: the CPU has AVX, AVX2 and FMA (checked above).
                    let avx = unsafe { fused_product_avx::<N>(columns, pairs, z) };
                    let bits = |(s, (a, b)): ([f64; 8], (f64, f64))| {
                        (s.map(f64::to_bits), a.to_bits(), b.to_bits())
                    };
                    assert_eq!(bits(plain), bits(avx));
                }
            }
            same::<1>(&columns, &pairs, &z[..]);
            same::<3>(&columns[3..], &pairs[3..], &z[3..]);
            same::<N_CORRECTION>(&columns[C_NIP..], &[], &z[C_NIP..]);
            same::<B_OSC>(&columns, &pairs, &z[..]);
            same::<{ B_OSC + 2 }>(&columns, &pairs, &z[..]);
            same::<NB>(&columns, &pairs, &z[..]);
            // SAFETY: as above.
            let avx = unsafe { remainder_avx::<NB>(&tail, &z) };
            assert_eq!(remainder(&tail, &z).to_bits(), avx.to_bits());
        }
    }

    #[test]
    fn the_avx_build_steps_as_the_plain_one_bit_for_bit() {
        // The whole exact sample compiled with and without AVX: the same run, the same bits.
        let c = config("auto", 4, false, 1000.0, "");
        let mut runs = Vec::new();
        for avx in [false, has_avx()] {
            let mut sim = Simulation::new(&c).unwrap();
            sim.exact.avx = avx;
            sim.run(|_| true).unwrap();
            assert!(sim.exact.exact_samples > 7000);
            runs.push((sim.recorder.data.clone(), sim.state));
        }
        assert_eq!(runs[0], runs[1]);
    }

    #[test]
    fn the_matrices_of_a_z_sized_to_the_oscillators_are_those_of_the_longest_bit_for_bit() {
        // One sine on the contact roll, steps on the contact roll and the surface acting.
        let c = config("auto", 4, false, 1000.0, "");
        let sim = Simulation::new(&c).unwrap();
        let stepper = ExactStepper::new(&c, &sim.plant);
        assert_eq!(stepper.oscillators.len(), 1);
        for constants in [[0.0; 5], [0.0, 500.0, 0.0, 0.0, 2e-5]] {
            let p = Parameters::of_sample(&sim.plant, constants);
            let short = stepper.build(&sim.plant, &p);
            let long = stepper.build_sized::<NZ>(&sim.plant, &p);
            let bits = |m: &Step| {
                let mut v: Vec<u64> = m
                    .columns
                    .iter()
                    .flat_map(|c| c.0)
                    .map(f64::to_bits)
                    .collect();
                v.extend(m.derivatives.iter().flat_map(|r| r.0).map(f64::to_bits));
                v.extend(m.tail.iter().map(|x| x.to_bits()));
                v
            };
            assert_eq!(bits(&short), bits(&long));
        }
    }

    /// Φ's mechanical rows and the rows of δ'' and δ''' as computed before the sparse series:
    /// Padé on the whole augmented matrix, δ·(A·A) with a dense product.
    fn full_size_rows<const N: usize>(
        stepper: &ExactStepper,
        plant: &Lumped,
        p: &Parameters,
    ) -> (Matrix<N>, [f64; N], [f64; N]) {
        let a = stepper.system_matrix::<N>(plant, p);
        let at = a.map(|row| row.map(|v| v * stepper.sample_time));
        let dense = |r: &[f64; N], m: &Matrix<N>| -> [f64; N] {
            core::array::from_fn(|j| (0..N).map(|k| r[k] * m[k][j]).sum())
        };
        let accel = dense(
            &stepper.delta_row::<N>(&p.constants),
            &crate::expm::mul(&a, &a),
        );
        let jerk = dense(&accel, &a);
        (expm(&at), accel, jerk)
    }

    /// The largest error of `step`'s Φ columns against the full exponential `phi`: relative,
    /// or of its row's scale in the balanced units `d` where the entry is far smaller (a
    /// position's column in a speed's row is 1e4 smaller than the speed's own).
    fn worst_column_error<const N: usize>(step: &Step, phi: &Matrix<N>, d: &[f64; N]) -> f64 {
        let mut worst: f64 = 0.0;
        for j in 0..NC {
            let Some(zj) = z_index(j, N) else { continue };
            for i in 0..8 {
                let row_scale = (0..N)
                    .map(|k| phi[i][k].abs() * d[k] / d[i])
                    .fold(0.0, f64::max);
                let scale = phi[i][zj].abs().max(row_scale * d[i] / d[zj]);
                worst = worst.max((step.columns[j].0[i] - phi[i][zj]).abs() / scale);
            }
        }
        worst
    }

    #[test]
    fn the_block_transition_rows_equal_the_full_size_exponential_over_their_spans() {
        // Φ over 2 to 8 samples of the closed nip (`build_spans`: products of all rows of Φ
        // over one sample) against the Padé exponential of the whole augmented matrix over
        // n·T: each entry within 1e-13 of it (relative, or of its row's scale in the balanced
        // units, as the single sample's test; n products round n times more).
        for start in [10.0, 1800.0, 3500.0, 7100.0] {
            let (sim, stepper, nips) =
                paper_nips_at(start, 125e-6, [300.0, 500.0, -200.0, 100.0, 2e-5]);
            for p in nips.into_iter().filter(|p| !p.open) {
                const N: usize = Z_PLAIN + 2;
                let spans = stepper.build_spans_sized::<N>(&sim.plant, &p);
                let a = stepper.system_matrix::<N>(&sim.plant, &p);
                for (n, step) in spans.iter().enumerate() {
                    let samples = (n + 2) as f64;
                    let at = a.map(|row| row.map(|v| v * stepper.sample_time * samples));
                    let phi = expm(&at);
                    let d = Balanced::<N>::of(&nonzeros(&at)).d;
                    let worst = worst_column_error::<N>(step, &phi, &d);
                    assert!(worst <= 1e-13, "t {start}, {samples} samples: {worst:e}");
                }
            }
        }
    }

    #[test]
    fn the_transition_rows_equal_the_full_size_exponential_to_round_off() {
        // The paper plant from the empty core to the full roll, closed and open, with and
        // without steps acting: each entry of Φ's 8 rows within 1e-14 of the Padé [7/7]
        // exponential of the whole 23-state augmented matrix (relative, or of its row's
        // scale in the balanced units where the entry is far smaller: a position's column
        // in a speed's row is 1e4 smaller than the speed's own), δ'' and δ''' likewise.
        // At 4 kHz (ρ = 1.57, the current loop over 250 µs) Φ is Padé's on the whole matrix.
        for (start, sample_time) in [
            (10.0, 125e-6),
            (1800.0, 125e-6),
            (3500.0, 125e-6),
            (7100.0, 125e-6),
            (3500.0, 250e-6),
        ] {
            for constants in [[0.0; 5], [300.0, 500.0, -200.0, 100.0, 2e-5]] {
                let (sim, stepper, nips) = paper_nips_at(start, sample_time, constants);
                for p in nips {
                    const N: usize = Z_PLAIN + 2;
                    let step = stepper.build_sized::<N>(&sim.plant, &p);
                    let (phi, accel, jerk) = full_size_rows::<N>(&stepper, &sim.plant, &p);
                    let at = stepper
                        .system_matrix::<N>(&sim.plant, &p)
                        .map(|row| row.map(|v| v * stepper.sample_time));
                    let balanced = Balanced::<N>::of(&nonzeros(&at));
                    let d = balanced.d;
                    let mut worst = worst_column_error::<N>(&step, &phi, &d);
                    for (k, row) in [accel, jerk].iter().enumerate() {
                        let row_scale = (0..N).map(|j| row[j].abs() * d[j]).fold(0.0, f64::max);
                        for j in 0..NB {
                            let Some(zj) = z_index(j, N) else { continue };
                            let scale = row[zj].abs().max(row_scale / d[zj]);
                            if scale > 0.0 {
                                let err = (step.derivatives[j].0[k] - row[zj]).abs() / scale;
                                worst = worst.max(err);
                            }
                        }
                    }
                    eprintln!(
                        "t {start} open {} steps {}: norm {} worst {worst:e}",
                        p.open, constants[0], balanced.norm
                    );
                    assert!(worst <= 1e-14, "t {start} open {}: {worst:e}", p.open);
                }
            }
        }
    }

    /// A xorshift draw in [−1, 1) (the random states of the remainder tests).
    fn uniform_draws() -> impl FnMut() -> f64 {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Checks that `step`'s remainder rows over `span` seconds bound the rest of their
    /// series on random augmented states (each entry of its state's size in the balanced
    /// units, random signs, ρ(0) = 0) and on states aligned with the signs of the first term
    /// left out: the rest of the bounded quantity's series after its first two (three)
    /// terms, summed to n = 80 with its signs at s = span/4 … span, is at most the remainder
    /// row times |z|; and that the aligned states come within `tight` of the bound (its rest
    /// is no loose guess). `label` names the case in a failure.
    #[allow(clippy::too_many_arguments)]
    fn check_remainder_rows<const N: usize>(
        stepper: &ExactStepper,
        sim: &Simulation,
        p: &Parameters,
        step: &Step,
        span: f64,
        draw: &mut impl FnMut() -> f64,
        tight: f64,
        label: &str,
    ) {
        let a = stepper.system_matrix::<N>(&sim.plant, p);
        let t = span;
        let d = Balanced::<N>::of(&nonzeros(&a.map(|r| r.map(|v| v * t)))).d;
        let delta = stepper.delta_row::<N>(&p.constants);
        let rate = row_times_sparse(&delta, &nonzeros(&a));
        let (k, b) = (p.nip_stiffness, p.nip_damping);
        // The bounded rows: g = C·δ ± b·δ' closed, δ open, and δ' (rate row).
        let mut bounded: Vec<([f64; N], &Row, &Row)> = vec![(
            core::array::from_fn(|j| rate[j]),
            &step.rate_after_parabola,
            &step.rate_after_parabola,
        )];
        for sign in [1.0, -1.0] {
            let g = if p.open {
                delta
            } else {
                core::array::from_fn(|j| k * delta[j] + sign * b * rate[j])
            };
            bounded.push((g, &step.tail, &step.tail_after_parabola));
        }
        // u_n = u_{n−1}·A·s/n: the series' terms g·(A·s)ⁿ/n! as rows.
        let next_term = |u: [f64; N], s: f64, n: usize| -> [f64; N] {
            core::array::from_fn(|j| (0..N).map(|m| u[m] * a[m][j]).sum::<f64>() * s / n as f64)
        };
        for (g, coarse, after) in bounded {
            // The rest at s from n = first.
            let rest = |z: &[f64; N], s: f64, first: usize| {
                let mut u = g;
                let mut sum = 0.0;
                for n in 1..=80 {
                    u = next_term(u, s, n);
                    if n >= first {
                        sum += (0..N).map(|j| u[j] * z[j]).sum::<f64>();
                    }
                }
                sum
            };
            let mut states: Vec<[f64; N]> = (0..20)
                .map(|_| core::array::from_fn(|j| draw() / d[j]))
                .collect();
            // Aligned with the signs of the first term left out (n = 2 and n = 3).
            for first in [2, 3] {
                let mut u = g;
                for n in 1..=first {
                    u = next_term(u, t, n);
                }
                states.push(core::array::from_fn(|j| u[j].signum() / d[j]));
            }
            let mut tightest: f64 = 0.0;
            for mut z in states {
                z[Z_RHO] = 0.0;
                let compact = Row(core::array::from_fn(|j| {
                    z_index(j, N).map_or(0.0, |zj| z[zj])
                }));
                let (bound_2, bound_3) = (remainder(coarse, &compact), remainder(after, &compact));
                for s in [0.25, 0.5, 0.75, 1.0].map(|f| f * t) {
                    let (r2, r3) = (rest(&z, s, 2).abs(), rest(&z, s, 3).abs());
                    let rate_row = std::ptr::eq(coarse, &step.rate_after_parabola);
                    if !rate_row {
                        assert!(r2 <= bound_2, "{label}: {r2:e} > {bound_2:e}");
                    }
                    tightest = tightest.max(r3 / bound_3);
                    assert!(r3 <= bound_3, "{label}: {r3:e} > {bound_3:e}");
                }
            }
            eprintln!("{label}: rest up to {tightest} of the bound");
            assert!(tightest > tight, "{label}: {tightest}");
        }
    }

    #[test]
    fn the_remainder_rows_bound_the_rest_of_the_series_on_random_states() {
        // The paper plant at three diameters (and at 4 kHz), closed and open, over a sample.
        let mut draw = uniform_draws();
        const N: usize = Z_PLAIN + 2;
        for (start, sample_time) in [
            (10.0, 125e-6),
            (3500.0, 125e-6),
            (7100.0, 125e-6),
            (3500.0, 250e-6),
        ] {
            let constants = [300.0, 500.0, -200.0, 100.0, 2e-5];
            let (sim, stepper, nips) = paper_nips_at(start, sample_time, constants);
            for p in nips {
                let step = stepper.build_sized::<N>(&sim.plant, &p);
                let label = format!("t {start} T {sample_time} open {}", p.open);
                let t = stepper.sample_time;
                check_remainder_rows::<N>(&stepper, &sim, &p, &step, t, &mut draw, 0.5, &label);
            }
        }
    }

    #[test]
    fn the_block_remainder_rows_bound_the_rest_over_the_whole_block() {
        // The rows `step_block` bounds a block with (the closed nip's Φ over `BLOCK` samples,
        // `build_spans`): the same check over s = BLOCK·T/4 … BLOCK·T, at three diameters.
        // Over a block (ρ ≈ 6.4) the rest spreads over many terms of either sign: the states
        // aligned with its first term reach a fifth of g−'s bound (two thirds over a sample;
        // four fifths of the other rows' over both).
        let mut draw = uniform_draws();
        const N: usize = Z_PLAIN + 2;
        for start in [10.0, 3500.0, 7100.0] {
            let constants = [300.0, 500.0, -200.0, 100.0, 2e-5];
            let (sim, stepper, nips) = paper_nips_at(start, 125e-6, constants);
            for p in nips.into_iter().filter(|p| !p.open && !p.clamped) {
                let spans = stepper.build_spans_sized::<N>(&sim.plant, &p);
                let whole = &spans[BLOCK - 2];
                let span = BLOCK as f64 * stepper.sample_time;
                let label = format!("t {start}, a block of {BLOCK}");
                check_remainder_rows::<N>(&stepper, &sim, &p, whole, span, &mut draw, 0.15, &label);
            }
        }
    }

    #[test]
    fn rk4_is_forced_by_the_config_and_by_force_ripple() {
        let rk4 = run(&config("rk4", 4, true, 1000.0, ""));
        assert_eq!(rk4.exact.exact_samples, 0);
        let mut c = config("auto", 4, true, 1000.0, "");
        c.drive.force_ripple = 0.01;
        assert_eq!(run(&c).exact.exact_samples, 0);
    }

    #[test]
    fn an_unknown_stepper_is_refused_naming_the_field() {
        let text = String::from(
            r#"{"time": {"end": 1.0, "stepper": "euler"},
                "winding": {"core_radius": 0.15, "film_thickness": 1e-5, "speed": 1.0,
                             "width": 1.0, "film_density": 1000.0},
                "nip": {"radius": [0.15], "stiffness": [1e7], "damping": [0.0]},
                "plant": {"mill_roll_mass": 1.0, "contact_roll_mass": 1.0, "slider_mass": 1.0,
                           "frame_mass": 1.0, "mill_roll_stiffness": 1.0,
                           "mill_roll_damping": 0.0, "slider_stiffness": 1.0,
                           "slider_damping": 0.0, "frame_stiffness": 1.0, "frame_damping": 0.0,
                           "contact_roll_radius": 0.1},
                "drive": {}}"#,
        );
        let err = Config::from_json(&text).unwrap_err().to_string();
        assert!(
            err.contains("time.stepper") && err.contains("euler"),
            "{err}"
        );
    }

    #[test]
    fn exact_stepping_is_deterministic_bit_for_bit() {
        let a = run(&config("auto", 4, false, 1000.0, ""));
        let b = run(&config("auto", 4, false, 1000.0, ""));
        assert_eq!(a.recorder.data, b.recorder.data);
        assert_eq!(a.state, b.state);
    }

    /// `c` run with the steady loop's blocks of samples (`step_block`) and with every sample
    /// stepped on its own, in AVX or plain: `[blocks, single]`.
    fn with_and_without_blocks(c: &Config, avx: bool) -> [Simulation; 2] {
        [true, false].map(|blocks| {
            let mut sim = Simulation::new(c).unwrap();
            sim.exact.blocks = blocks;
            sim.exact.avx &= avx;
            sim.run(|_| true).unwrap();
            sim
        })
    }

    #[test]
    fn blocks_of_samples_step_as_single_samples_within_round_off() {
        // The growing roll pressed under the 10 Hz sine, every 40th sample recorded, an ideal
        // encoder (with a real one a state differing at round-off can read one count
        // differently: a transient, not the step's error). Most samples go in blocks; the
        // recorded states stay within 1e-10 of their ranges of the single steps', in AVX and
        // plain (the cubic correction over the block, module doc of `step_block`).
        let mut c = config("auto", 4, false, 1000.0, r#", "record": {"every": 40}"#);
        c.drive.encoder_resolution = 0.0;
        for avx in [true, false] {
            let [blocks, single] = with_and_without_blocks(&c, avx);
            assert!(
                blocks.exact.block_samples * BLOCK as u64 > blocks.n_samples / 2,
                "{} blocks in {} samples",
                blocks.exact.block_samples,
                blocks.n_samples
            );
            assert_eq!(single.exact.block_samples, 0);
            assert_eq!(blocks.exact.exact_samples, single.exact.exact_samples);
            for name in [
                "x_w", "x_cw", "x_s", "x_p", "v_cw", "delta", "f_nip", "f_mot",
            ] {
                let d = deviation(&blocks, &single, name);
                assert!(d < 1e-10, "{name}: {d:e} of its range (AVX {avx})");
            }
        }
    }

    #[test]
    fn where_blocks_never_pass_they_are_tried_rarely() {
        // At 4 kHz a block spans 2 ms, over which the bound never holds on the paper's nip:
        // after the first refused blocks the loop tries one every 64 samples at most
        // (`BLOCK_BACKOFF` doubled), so the run is about its single steps'. At 8 kHz the
        // same run takes its samples after the sine's start in blocks, refusing a few.
        let every = r#", "record": {"every": 40}"#;
        let mut c = config("auto", 4, false, 1000.0, every);
        c.time.sample_time = 250e-6;
        let slow = run(&c);
        assert_eq!(slow.exact.block_samples, 0);
        let tries = slow.exact.blocks_refused;
        assert!(
            tries > 0 && tries <= slow.n_samples / 64 + 4,
            "{tries} blocks refused in {} samples",
            slow.n_samples
        );
        let fast = run(&config("auto", 4, false, 1000.0, every));
        let (taken, refused) = (fast.exact.block_samples, fast.exact.blocks_refused);
        // (Before the sine starts at 3500.2 s the loop steps without an oscillator, one
        // sample at a time.)
        assert!(
            taken * BLOCK as u64 > fast.n_samples * 3 / 4,
            "{taken} blocks"
        );
        assert!(refused < 20, "{refused} blocks refused");
        eprintln!("4 kHz: {tries} refused; 8 kHz: {taken} taken, {refused} refused");
    }

    #[test]
    fn blocks_step_in_avx_as_in_plain_bit_for_bit() {
        let c = config("auto", 4, false, 1000.0, r#", "record": {"every": 40}"#);
        let [avx, _] = with_and_without_blocks(&c, true);
        let [plain, _] = with_and_without_blocks(&c, false);
        assert!(avx.exact.block_samples > 0);
        assert_eq!(avx.exact.block_samples, plain.exact.block_samples);
        assert_eq!(avx.state, plain.state);
        assert_eq!(avx.recorder.data, plain.recorder.data);
    }

    #[test]
    fn a_block_left_early_by_the_drive_steps_on_as_single_samples() {
        // Set-point changes in the middle of the run: the drives leave their straight path
        // (the ramp) inside blocks, which end there (the state at that sample), and single
        // steps take the ramp; the run stays within 1e-10 of the single steps' throughout,
        // with the same bounces (none) and the force set reached.
        let mut c = config(
            "auto",
            4,
            false,
            1000.0,
            r#", "record": {"every": 40},
                 "schedule": [{"time": 3500.3001, "force_set": 3400.0},
                              {"time": 3500.6137, "force_set": 2800.0}]"#,
        );
        c.drive.encoder_resolution = 0.0;
        let [blocks, single] = with_and_without_blocks(&c, true);
        assert!(blocks.exact.block_samples > 0);
        for name in ["x_cw", "delta", "f_nip", "f_mot"] {
            let d = deviation(&blocks, &single, name);
            assert!(d < 1e-10, "{name}: {d:e} of its range");
        }
        assert_eq!(blocks.events, single.events);
        let f_mot = column(&blocks, "f_mot");
        assert!((f_mot.last().unwrap() - 2800.0).abs() < 100.0);
    }

    #[test]
    fn a_bouncing_roll_stepped_in_blocks_keeps_the_bounces_of_single_samples() {
        // The light roll bouncing ten times a second with the 1 µm encoder: blocks between
        // the landings and the lift-offs (near a crossing the bound over a block fails and
        // single steps take over), the same bounce events with times within one sample.
        let mut c = bouncing("auto", 4, 2.0, true);
        c.record.every = 40;
        let [blocks, single] = with_and_without_blocks(&c, true);
        assert!(blocks.exact.block_samples > 0);
        assert!(single.events.len() >= 15, "{} bounces", single.events.len());
        assert_eq!(blocks.events.len(), single.events.len());
        let t = c.time.sample_time;
        for (a, b) in blocks.events.iter().zip(&single.events) {
            assert!((a.t_start - b.t_start).abs() < t && (a.t_end - b.t_end).abs() < t);
        }
    }

    /// The light roll early in the winding (100 s) pressing 3 kN under the 10 Hz sine of
    /// 1000 N: the contact roll lifts off and lands again every period (the bouncing phase of
    /// the two-hour winding), for `span` s; an ideal encoder unless `encoder`.
    fn bouncing(stepper: &str, substeps: usize, span: f64, encoder: bool) -> Config {
        let mut c = config(stepper, substeps, false, 1000.0, "");
        c.time.start = 100.0;
        c.time.end = 100.0 + span;
        if let Some(ExcitationConfig::Sine { start, .. }) = c.excitation.first_mut() {
            *start = 100.0;
        }
        if !encoder {
            c.drive.encoder_resolution = 0.0;
        }
        c
    }

    /// Free flight: the drive parked `park` m off the roll (standstill, position control),
    /// the 10 Hz sine of 1000 N on the contact roll and 2 kN at 19 Hz on the mill roll, the
    /// roll growing; `extra` spliced into the top level.
    fn parked(stepper: &str, substeps: usize, park: f64, extra: &str) -> Config {
        let operation = format!(
            r#", "operation": {{"initial_state": "standstill", "park_position": {park},
                 "roll_change_position": {park}, "approach_position": -0.005}}{extra}"#
        );
        let mut c = config(stepper, substeps, false, 1000.0, &operation);
        c.excitation.push(
            serde_json::from_str(
                r#"{"kind": "sine", "target": "mill_roll", "amplitude": 2000.0,
                    "frequency": 19.0, "start": 3500.1}"#,
            )
            .unwrap(),
        );
        c
    }

    #[test]
    fn free_flight_is_stepped_exactly_and_equals_a_converged_rk4_run() {
        let exact = run(&parked("auto", 4, 0.01, ""));
        let reference = run(&parked("rk4", 64, 0.01, ""));
        // Every sample but those where a sine starts, all of them with the nip open.
        assert!(exact.exact.exact_samples >= exact.n_samples - 2);
        assert_eq!(exact.exact.open_samples, exact.exact.exact_samples);
        assert!(column(&exact, "delta").iter().all(|&d| d < -1e-3));
        within_1e9_of(
            &exact,
            &reference,
            &["x_w", "x_cw", "delta", "x_s", "f_mot"],
        );
    }

    #[test]
    fn a_bouncing_roll_is_stepped_exactly_in_flight_with_the_events_of_a_converged_rk4_run() {
        let auto = run(&bouncing("auto", 4, 1.0, false));
        let reference = run(&bouncing("rk4", 32, 1.0, false));
        let open = column(&reference, "delta").iter().filter(|&&d| d < 0.0);
        eprintln!(
            "exact {} of {}, open {}, open in the reference {}",
            auto.exact.exact_samples,
            auto.n_samples,
            auto.exact.open_samples,
            open.count()
        );
        assert!(
            auto.exact.open_samples > auto.n_samples / 10,
            "flights stepped exactly"
        );
        // And the clamps after the touch-downs (about four samples each).
        let clamped = auto.exact.clamped_samples as usize;
        assert!(
            clamped >= 3 * auto.events.len(),
            "{clamped} clamped samples"
        );
        assert!(reference.events.len() >= 8, "{}", reference.events.len());
        assert_eq!(auto.events.len(), reference.events.len());
        for (a, r) in auto.events.iter().zip(&reference.events) {
            eprintln!(
                "{:e} {:e} {:e}",
                a.t_start - r.t_start,
                a.t_end - r.t_end,
                a.min_delta / r.min_delta - 1.0
            );
            assert!((a.t_start - r.t_start).abs() < 125e-6, "{a:?} vs {r:?}");
            assert!((a.t_end - r.t_end).abs() < 125e-6, "{a:?} vs {r:?}");
            // δ at the sample instants of a flight (`step_sized`): measured 4e-5 shallower.
            assert!((a.min_delta - r.min_delta).abs() < 1e-4 * r.min_delta.abs());
        }
        // The states no worse than today's RK4 default against the reference (measured
        // 1.4e-7 of the peak-to-peak both, from the RK4 samples around the events): the
        // exact flights add nothing to it.
        let rk4 = run(&bouncing("rk4", 4, 1.0, false));
        for name in ["x_w", "x_cw", "delta", "f_nip", "x_s", "f_mot"] {
            let (d, d_rk4) = (
                deviation(&auto, &reference, name),
                deviation(&rk4, &reference, name),
            );
            eprintln!("{name}: {d:e}, RK4 with 4 substeps {d_rk4:e}");
            assert!(
                d <= 1e-6 && d <= 1.05 * d_rk4 + 1e-9,
                "{name}: {d:e} vs {d_rk4:e}"
            );
        }
    }

    #[test]
    fn a_bouncing_roll_is_stepped_exactly_in_at_least_95_percent_of_the_samples() {
        // As the winding's bouncing phase (the encoder quantising): 72 % before the open nip was
        // stepped exactly (the flights went to RK4), 98.3 % over its 30 s.
        let sim = run(&bouncing("auto", 4, 2.0, true));
        assert!(sim.events.len() >= 18, "{}", sim.events.len());
        let share = sim.exact.exact_samples as f64 / sim.n_samples as f64;
        eprintln!("{share}");
        assert!(share >= 0.95, "{share}");
    }

    #[test]
    fn the_matrices_are_refreshed_once_per_tolerance_of_the_parameters() {
        // 2 s of the light roll bouncing: M_W grows by 0.13 %, past the tolerance of 1e-3
        // once: the open nip (M_W only) computes its matrices at the start and once more, and
        // so does the closed nip (M_W, C_CW, b_CW) (a dozen times each at 1e-4); the clamped
        // one (M_W, C_CW within `CLAMPED_TOLERANCE`) once.
        assert_eq!(PARAMETER_TOLERANCE, 1e-3);
        let sim = run(&bouncing("auto", 4, 2.0, true));
        assert!(sim.exact.open_samples > 3000 && sim.events.len() >= 18);
        assert!(sim.exact.clamped_samples > 3 * sim.events.len() as u64);
        assert_eq!((sim.exact.refreshes, sim.exact.open_refreshes), (5, 2));
    }

    #[test]
    fn a_bouncing_run_is_deterministic_and_its_avx_build_steps_as_the_plain_one_bit_for_bit() {
        let c = bouncing("auto", 4, 0.5, true);
        let mut runs = Vec::new();
        for avx in [false, has_avx(), has_avx()] {
            let mut sim = Simulation::new(&c).unwrap();
            sim.exact.avx = avx;
            sim.run(|_| true).unwrap();
            assert!(sim.exact.open_samples > 500 && !sim.events.is_empty());
            assert!(sim.exact.clamped_samples >= 3 * sim.events.len() as u64);
            runs.push((sim.recorder.data.clone(), sim.state, sim.events.clone()));
        }
        assert_eq!(runs[0], runs[1]);
        assert_eq!(runs[1], runs[2]);
    }

    #[test]
    fn a_touch_down_that_opens_again_inside_one_sample_is_not_stepped_exactly() {
        // Parked 0.1 mm off, a surface wave of one period per sample and 0.12 mm, falling
        // first (phase π): at the sample instants (its zeros) the nip is open and opening
        // (δ' < 0), yet the rolls touch three quarters into every sample. Only the remainder
        // of the bound over the sample can tell.
        let wave = r#"{"kind": "sine", "target": "surface", "amplitude": 1.2e-4,
                       "frequency": 8000.0, "phase": 3.141592653589793, "start": 3500.5}"#;
        let [auto, rk4] = &with_wave_under_both_steppers(wave, |s| parked(s, 32, 1e-4, ""));
        let during = delta_after(auto, 3500.5);
        assert!(
            !during.is_empty() && during.iter().all(|&d| d < 0.0),
            "open at the instants"
        );
        let touched = rk4
            .stats
            .first_touch
            .expect("yet the rolls touch within the samples");
        assert!(touched > 3500.5);
        // Exact in flight until the wave starts (4000 samples), RK4 from then on.
        assert!(auto.exact.open_samples > 4000 - 10);
        assert!(auto.exact.exact_samples <= 4000);
        assert_eq!(auto.stats.first_touch, rk4.stats.first_touch);
        for name in ["x_cw", "delta", "x_w"] {
            let d = deviation(auto, rk4, name);
            assert!(d <= 1e-9, "{name} deviates by {d:e} of its range");
        }
    }

    #[test]
    fn the_parabola_bound_sees_a_minimum_inside_the_sample() {
        // (1 − 2s)² on [0, 1]: 1 at both ends, 0 at s = ½.
        let (g0, g1, g2) = (1.0, -4.0, 8.0);
        assert!(parabola_stays_above(g0, g1, g2, 1.0, -0.01));
        assert!(
            !parabola_stays_above(g0, g1, g2, 1.0, 0.01),
            "the vertex dips below"
        );
        // The vertex past the end (the same start, falling over [0, ¼]): the end decides.
        assert!(parabola_stays_above(g0, g1, g2, 0.25, 0.2));
        assert!(!parabola_stays_above(g0, g1, g2, 0.25, 0.3));
        // Concave: the ends decide.
        assert!(parabola_stays_above(1.0, 1.0, -8.0, 0.5, -0.01));
        assert!(!parabola_stays_above(1.0, 1.0, -8.0, 0.75, -0.01));
        for nan in [
            [f64::NAN, 0.0, 0.0],
            [1.0, f64::NAN, 0.0],
            [1.0, 0.0, f64::NAN],
        ] {
            assert!(!parabola_stays_above(nan[0], nan[1], nan[2], 1.0, 0.0));
        }
    }

    /// The stepper of `c` with the matrices of the closed, the open and the clamped nip made
    /// at `plant`'s parameters (for the sample from t) before any sample asks for them.
    fn with_matrices_made(c: &Config, plant: &Lumped, t: f64) -> ExactStepper {
        let mut stepper = ExactStepper::new(c, plant);
        stepper.classify(t, t + c.time.sample_time);
        stepper.refresh(plant, false, false);
        stepper.refresh(plant, true, false);
        stepper.refresh(plant, false, true);
        stepper
    }

    /// `sim` (of config `c`) 100 samples on: its plant refreshed at the next sample's instant
    /// t, the excitation there and a stepper with the matrices made at the plant's parameters
    /// (`with_matrices_made`).
    fn hundred_samples_on(
        sim: &mut Simulation,
        c: &Config,
    ) -> (Lumped, f64, crate::lumped::ExcitationValues, ExactStepper) {
        for _ in 0..100 {
            sim.step_sample().unwrap();
        }
        let mut plant = sim.plant.clone();
        plant.on_sample(sim.t, sim.sample);
        let (t, e) = (sim.t, plant.excitation(sim.t));
        let stepper = with_matrices_made(c, &plant, t);
        (plant, t, e, stepper)
    }

    /// `y` with δ and δ' at t set to `delta`, `rate` by moving the contact roll and the slider
    /// together (their spring and damper as they were).
    fn set_penetration(
        p: &Lumped,
        t: f64,
        e: &crate::lumped::ExcitationValues,
        y: &mut State,
        delta: f64,
        rate: f64,
    ) {
        let (d, r) = p.penetration(t, y, e);
        for (x, v) in [(XCW, VCW), (XS, VS)] {
            y[x] += d - delta;
            y[v] += r - rate;
        }
    }

    /// The side of the nip law at `g` (a point of `rk4_over_the_sample`): 0 closed (g± > 0),
    /// 1 open (δ ≤ 0), 2 released (g− < 0), 3 clamped (g+ < 0).
    fn nip_side(g: &[f64; 3]) -> usize {
        match g {
            _ if g[2] <= 0.0 => 1,
            _ if g[1] < 0.0 => 2,
            _ if g[0] < 0.0 => 3,
            _ => 0,
        }
    }

    /// How far `g` lies inside side `i` (`nip_side`) of the exact step's bound: g± (closed),
    /// −δ − BOUNCE_TOLERANCE (open), the least of −g− (released) or −g+ (clamped) and
    /// C·(δ − BOUNCE_TOLERANCE).
    fn side_margin(p: &Lumped, i: usize, g: &[f64; 3]) -> f64 {
        let pressing = p.k_cw * (g[2] - BOUNCE_TOLERANCE);
        match i {
            0 => g[0].min(g[1]),
            1 => -g[2] - BOUNCE_TOLERANCE,
            2 => (-g[1]).min(pressing),
            _ => (-g[0]).min(pressing),
        }
    }

    /// g+ and g− (`contact::nip_force`'s spring part ∓ its damping part) or δ at the 64
    /// substep ends of a 64-substep RK4 run of one sample of `plant` from `y` at `t`.
    fn rk4_over_the_sample(plant: &Lumped, t: f64, y: &State) -> Vec<[f64; 3]> {
        let h = 125e-6 / 64.0;
        let system = crate::lumped::LinearMotorPlant(plant);
        let mut y: [f64; N_LINEAR] = y[..N_LINEAR].try_into().unwrap();
        let at = |s: f64, y: &[f64; N_LINEAR]| {
            let (d, r) = plant.penetration(s, y, &plant.excitation(s));
            [
                plant.k_cw * d - plant.b_cw * r,
                plant.k_cw * d + plant.b_cw * r,
                d,
            ]
        };
        let mut out = vec![at(t, &y)];
        for i in 0..64 {
            y = crate::stepper::rk4(&system, t + i as f64 * h, &y, h);
            out.push(at(t + (i + 1) as f64 * h, &y));
        }
        out
    }

    #[test]
    fn a_sample_the_bound_steps_exactly_never_touches_the_other_side_in_a_converged_rk4_run() {
        // States of the bouncing light roll (80 instants over 1 s) moved next to a crossing,
        // M_W, C_CW and b_CW anywhere within the tolerance of the matrices' (a fixed seed):
        // whenever the exact step takes one, a converged RK4 run over it keeps g± > 0
        // (closed), δ < −BOUNCE_TOLERANCE (open) or, pressing with the clamp acting
        // (released), g− < 0 and δ > BOUNCE_TOLERANCE (clamped: g+ < 0, the same; a test of
        // its own below) at all of its 64 substep ends. Half the
        // trials at random (δ within ±0.2 µm of 0 and δ' within ±0.3 mm/s, both scaled by
        // 0.01 to 10, log-uniform), half placed so that g+ (closed) or δ (open) turns inside
        // the sample (its parabola's vertex there, g+ or −δ − BOUNCE_TOLERANCE there within
        // ± a quarter of its curvature's reach of 0): many end on the right side at both
        // ends, yet cross in between, which only the vertex case of the bound can tell. And
        // the bound is tight: it takes nearly all the samples RK4 keeps clear of a crossing
        // by 1 N of g± or 10 nm of δ (the bound before the parabola: a tenth of them).
        use crate::stepper::System;
        use rand::{Rng, SeedableRng};
        let c = bouncing("auto", 4, 1.0, false);
        let mut sim = Simulation::new(&c).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(6);
        let h = 125e-6;
        let mut taken = [0usize; 4];
        let (mut clear, mut clear_taken, mut dips_inside) = ([0usize; 4], [0usize; 4], [0usize; 4]);
        for _ in 0..80 {
            let (plant, t, e, mut stepper) = hundred_samples_on(&mut sim, &c);
            for trial in 0..100 {
                let (open, placed) = (trial % 2 == 1, trial % 4 >= 2);
                let mut p = plant.clone();
                if trial >= 2 {
                    // The first two at `plant`'s parameters (the matrices').
                    let mut within = || 1.0 + PARAMETER_TOLERANCE * rng.gen_range(-0.99..0.99);
                    p.m_w *= within();
                    p.inverse_mass[0] = 1.0 / p.m_w;
                    p.k_cw *= within();
                    p.b_cw *= within();
                }
                let (k, b) = (p.k_cw, p.b_cw);
                let mut y = sim.state;
                // The mill roll displaced (its spring: δ'' of either sign while open).
                y[XW] += rng.gen_range(-4e-4..4e-4);
                let set = |y: &mut State, delta: f64, rate: f64| {
                    set_penetration(&p, t, &e, y, delta, rate);
                };
                if placed {
                    // The slider's spring stretched (δ'' to ±125 m/s²: a curvature beyond the
                    // remainder), pushing the rolls together while closed, apart while open.
                    y[XS] += rng.gen_range(0.0..3e-4) * if open { 1.0 } else { -1.0 };
                    set(&mut y, 0.0, 0.0);
                    let y10: [f64; N_LINEAR] = y[..N_LINEAR].try_into().unwrap();
                    let a = crate::lumped::LinearMotorPlant(&p).rhs(t, &y10, &e);
                    let accel = a[VW] - a[VCW];
                    let (vertex, u) = (h * rng.gen_range(0.1..0.9), rng.gen_range(-1.0..1.0));
                    if open {
                        // δ0 + δ1·s + δ2·s²/2 peaking at the vertex (δ2 < 0 wanted).
                        let rate = -accel * vertex;
                        let peak = -BOUNCE_TOLERANCE + u * accel.abs() * h * h / 8.0;
                        set(&mut y, peak + 0.5 * accel * vertex * vertex, rate);
                    } else {
                        // g+ = C·δ − b·δ' with g+'' ≈ C·δ'' (> 0 wanted) at its lowest there.
                        let curvature = k * accel;
                        let rate = accel * (b / k - vertex);
                        let least = u * curvature.abs() * h * h / 8.0;
                        set(
                            &mut y,
                            (b * rate + 0.5 * curvature * vertex * vertex + least) / k,
                            rate,
                        );
                    }
                } else {
                    let scale = 10f64.powf(rng.gen_range(-2.0..1.0));
                    let side = if open { -1.0 } else { 1.0 };
                    let delta = side * scale * rng.gen_range(0.0..2e-7);
                    set(&mut y, delta, scale * rng.gen_range(-3e-4..3e-4));
                }
                let refreshes = stepper.refreshes;
                let exact = stepper.step(&p, t, t + h, &mut y.clone());
                assert!(
                    trial < 2 || stepper.refreshes == refreshes,
                    "within the tolerance"
                );
                // The smallest g± (closed), −δ − BOUNCE_TOLERANCE (open) or of −g− and
                // C·(δ − BOUNCE_TOLERANCE) (released: pressing with no nip force; clamped: −g+
                // for −g−) over the sample, on the side the sample starts on (that which the
                // exact step bounds).
                let path = rk4_over_the_sample(&p, t, &y);
                let i = nip_side(&path[0]);
                let least = path
                    .iter()
                    .map(|g| side_margin(&p, i, g))
                    .fold(f64::INFINITY, f64::min);
                let ends = side_margin(&p, i, &path[0]).min(side_margin(&p, i, &path[64]));
                if exact {
                    taken[i] += 1;
                    assert!(least > 0.0, "side {i}: {least:e} inside an exact sample");
                }
                dips_inside[i] += (ends > 0.0 && least <= 0.0) as usize;
                if !placed && least > [1.0, 1e-8, 1.0, 1.0][i] {
                    clear[i] += 1;
                    clear_taken[i] += exact as usize;
                }
            }
        }
        eprintln!("taken {taken:?}; clear {clear:?}, taken {clear_taken:?}; dips {dips_inside:?}");
        // Released (pressing, the clamp acting): stepped exactly as free flight where it
        // stays so.
        assert!(taken[2] >= 20 && clear[2] >= 20, "{taken:?} {clear:?}");
        assert!(clear_taken[2] as f64 >= 0.85 * clear[2] as f64);
        // Measured (closed, open, released): taken [357, 1446, 33]; clear [115, 900, 21],
        // taken [108, 799, 20] (main's bound: [4, 47, 0]); dips [468, 390, 0] (taken, were
        // the vertex not checked).
        for i in 0..2 {
            assert!(
                dips_inside[i] >= 100,
                "{dips_inside:?}: the vertex case is tried"
            );
            assert!(clear[i] >= 30, "{clear:?}");
            let share = clear_taken[i] as f64 / clear[i] as f64;
            assert!(share >= 0.85, "{clear_taken:?} of {clear:?}");
        }
    }

    /// Not a test: `cargo test --release -p contactroll-dynamics time_the_matrix_refresh --
    /// --ignored --nocapture` prints the time of one `build` (closed and open nip, the paper
    /// plant at half diameter; best of 200 rounds of 100).
    #[test]
    #[ignore]
    fn time_the_matrix_refresh() {
        let c = config("auto", 4, false, 1000.0, "");
        let sim = Simulation::new(&c).unwrap();
        let stepper = ExactStepper::new(&c, &sim.plant);
        for p in [
            Parameters::of_sample(&sim.plant, [0.0; 5]),
            Parameters::open_nip(&sim.plant, [0.0; 5]),
        ] {
            let mut best = f64::INFINITY;
            for _ in 0..200 {
                let started = std::time::Instant::now();
                for _ in 0..100 {
                    std::hint::black_box(stepper.build(&sim.plant, std::hint::black_box(&p)));
                }
                best = best.min(started.elapsed().as_secs_f64() / 100.0);
            }
            eprintln!("open {}: {:.2} µs per refresh", p.open, best * 1e6);
        }
    }

    #[test]
    fn a_clamped_sample_stepped_exactly_equals_a_converged_rk4_run() {
        // The light roll bouncing (1 s, ten touch-downs): every sample the exact step takes with
        // the clamped nip's matrices (just after a touch-down, the nip force 2·C·δ; the
        // parameters moving within the tolerance of the matrices': the correction acting),
        // taken again from the same state by RK4 with 256 substeps: each mechanical state
        // within 1e-9 of its peak-to-peak over the run.
        let c = bouncing("auto", 4, 1.0, false);
        let mut sim = Simulation::new(&c).unwrap();
        let h = c.time.sample_time / 256.0;
        let (mut low, mut high, mut worst) = ([f64::MAX; 8], [f64::MIN; 8], [0.0f64; 8]);
        let mut clamped = 0;
        for _ in 0..8000 {
            let (y0, t0, before) = (sim.state, sim.t, sim.exact.clamped_samples);
            sim.step_sample().unwrap();
            for i in 0..8 {
                (low[i], high[i]) = (low[i].min(sim.state[i]), high[i].max(sim.state[i]));
            }
            if sim.exact.clamped_samples == before {
                continue;
            }
            clamped += 1;
            // The plant of that sample (refreshed at t0, the commands held).
            let system = crate::lumped::LinearMotorPlant(&sim.plant);
            let mut y: [f64; N_LINEAR] = y0[..N_LINEAR].try_into().unwrap();
            for k in 0..256 {
                y = crate::stepper::rk4(&system, t0 + k as f64 * h, &y, h);
            }
            for i in 0..8 {
                worst[i] = worst[i].max((y[i] - sim.state[i]).abs());
            }
        }
        let relative: Vec<f64> = (0..8).map(|i| worst[i] / (high[i] - low[i])).collect();
        eprintln!(
            "{clamped} clamped samples, {} events: {relative:?}",
            sim.events.len()
        );
        assert!(sim.events.len() >= 8 && clamped >= 3 * sim.events.len() / 2);
        for (i, r) in relative.iter().enumerate() {
            assert!(*r <= 1e-9, "state {i}: {r:e} of its peak-to-peak");
        }
    }

    #[test]
    fn a_sample_the_clamped_bound_steps_exactly_stays_clamped_and_pressing_in_a_converged_rk4_run()
    {
        // States of the bouncing light roll (80 instants over 1 s) moved into the clamp of a
        // touch-down (b·δ' > C·δ: the nip force 2·C·δ), M_W, C_CW and b_CW anywhere within the
        // tolerance of the matrices' (a fixed seed): whenever the exact step takes one (with
        // the clamped matrices), a converged RK4 run over it keeps g+ = C·δ − b·δ' < 0 (the
        // clamp acting) and δ > BOUNCE_TOLERANCE (no lift-off) at all of its 64 substep ends.
        // Half the trials next to the clamp's end (δ from 10 nm to 5 µm, g+ = −r·C·δ with r
        // from 1e-3 to 3, log-uniform: the clamp ends from a hundredth of a sample to a few
        // samples on), half with the slider's spring pulling the rolls apart at up to 12.5 m/s²
        // (δ from 1 nm to 1 µm: the clamp ends within far less than a sample where δ is small,
        // next to a lift-off; δ itself cannot reach 0 while the clamp acts, δ' > C·δ/b > 0
        // there, which the bound checks all the same): many cross inside the sample (measured
        // 28 % and 67 %). And the bound is tight: it takes nearly all those RK4 keeps clear by
        // 1 N (measured 92 %).
        use rand::{Rng, SeedableRng};
        let c = bouncing("auto", 4, 1.0, false);
        let mut sim = Simulation::new(&c).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let h = 125e-6;
        let (mut taken, mut crossing, mut clear, mut clear_taken) = (0, [0; 2], 0, 0);
        for instant in 0..80 {
            let (plant, t, e, mut stepper) = hundred_samples_on(&mut sim, &c);
            // The clamped matrices 0.8 % off in M_W and C_CW (alternately up and down): the
            // trials' parameters 0.7 % to 0.9 % from theirs, within `CLAMPED_TOLERANCE`.
            let mut away = plant.clone();
            let offset = if instant % 2 == 0 { 1.008 } else { 1.0 / 1.008 };
            away.m_w *= offset;
            away.inverse_mass[0] = 1.0 / away.m_w;
            away.k_cw *= offset;
            stepper.refresh(&away, false, true);
            for trial in 0..100 {
                let lift = trial % 2 == 1;
                let mut p = plant.clone();
                let mut within = || 1.0 + PARAMETER_TOLERANCE * rng.gen_range(-0.99..0.99);
                p.m_w *= within();
                p.inverse_mass[0] = 1.0 / p.m_w;
                p.k_cw *= within();
                p.b_cw *= within();
                let mut y = sim.state;
                y[XW] += rng.gen_range(-4e-4..4e-4);
                let delta = if lift {
                    y[XS] += rng.gen_range(0.0..3e-5);
                    10f64.powf(rng.gen_range(-9.0..-6.0))
                } else {
                    10f64.powf(rng.gen_range(-8.0..-5.3))
                };
                let r = 10f64.powf(rng.gen_range(-3.0..0.5));
                let rate = p.k_cw * delta * (1.0 + r) / p.b_cw;
                set_penetration(&p, t, &e, &mut y, delta, rate);
                let path = rk4_over_the_sample(&p, t, &y);
                assert_eq!(nip_side(&path[0]), 3, "clamped at the instant");
                let least = path
                    .iter()
                    .map(|g| side_margin(&p, 3, g))
                    .fold(f64::INFINITY, f64::min);
                let (refreshes, before) = (stepper.refreshes, stepper.clamped_samples);
                let exact = stepper.step(&p, t, t + h, &mut y.clone());
                assert_eq!(stepper.refreshes, refreshes, "within the tolerance");
                if exact {
                    assert_eq!(stepper.clamped_samples, before + 1, "the clamped matrices");
                    taken += 1;
                    assert!(least > 0.0, "{least:e} inside an exact sample");
                }
                crossing[lift as usize] += (least <= 0.0) as usize;
                if least > 1.0 {
                    clear += 1;
                    clear_taken += exact as usize;
                }
            }
        }
        eprintln!("taken {taken}; crossing {crossing:?}; clear {clear}, taken {clear_taken}");
        assert!(crossing[0] >= 500 && crossing[1] >= 500, "{crossing:?}");
        assert!(clear >= 500, "{clear}");
        assert!(
            clear_taken as f64 >= 0.85 * clear as f64,
            "{clear_taken} of {clear}"
        );
    }

    /// Not a test: `cargo test --release -p contactroll-dynamics profile_ -- --ignored` runs
    /// 10 s of the growing winder in contact (for a profiler).
    #[test]
    #[ignore]
    fn profile_growing_winder_in_contact() {
        let stepper = std::env::var("STEPPER").unwrap_or("auto".into());
        let mut c = config(&stepper, 1, false, 1000.0, r#", "record": {"every": 800}"#);
        c.time.end = std::env::var("END").map_or(3510.0, |e| e.parse().unwrap());
        let started = std::time::Instant::now();
        let sim = run(&c);
        let ns = started.elapsed().as_secs_f64() * 1e9 / sim.n_samples as f64;
        eprintln!(
            "{stepper}: {ns:.1} ns/sample, {} exact of {}, {} refreshes",
            sim.exact.exact_samples, sim.n_samples, sim.exact.refreshes
        );
    }
}
