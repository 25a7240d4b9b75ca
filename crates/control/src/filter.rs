//! Small pure helpers of the sampled controller.

/// Gain `1 − exp(−T/τ)` of the exact discretisation of a first-order lag with a held input;
/// `τ = 0` (ideal) gives 1, i.e. no filtering.
pub fn first_order_gain(sample_time: f64, time_constant: f64) -> f64 {
    if time_constant <= 0.0 {
        1.0
    } else {
        -libm::expm1(-sample_time / time_constant)
    }
}

/// Encoder quantisation to `resolution` (m); `resolution = 0` is ideal.
pub fn quantise(position: f64, resolution: f64) -> f64 {
    let inverse = if resolution > 0.0 {
        1.0 / resolution
    } else {
        0.0
    };
    quantise_with(position, resolution, inverse)
}

/// `quantise` with the count taken as `position · inverse` (`inverse` = 1/`resolution`,
/// stored: a multiplication instead of a division per sample). The count may differ from
/// `position / resolution` in its last bit, which changes the rounded count only within an
/// ulp of a half count: a reading that is a tie to 1e-16 of a count.
#[inline]
pub(crate) fn quantise_with(position: f64, resolution: f64, inverse: f64) -> f64 {
    if resolution > 0.0 {
        let counts = position * inverse;
        // Round half away from zero by truncating cast (one instruction; libm::round is a
        // software routine) while the count fits; beyond 2^52 counts doubles are integers.
        if libm::fabs(counts) < 4.5e15 {
            // ±0.5 with the sign of the count (−0.5 for −0: it still rounds to 0).
            let half = 0.5f64.copysign(counts);
            // SAFETY: |counts| < 4.5e15 (so not NaN): counts ± 0.5 is finite and its
            // truncation fits an i64, where the conversion is the one of `as i64`.
            let rounded: i64 = unsafe { (counts + half).to_int_unchecked() };
            rounded as f64 * resolution
        } else {
            counts * resolution
        }
    } else {
        position
    }
}
