//! Excitation signals (DESIGN.md §2): each has a target (a force on a mass, N, or a
//! displacement of the wound-roll surface, m), a start and a stop; several may act at once.
//! Every signal gives its value and its time derivative (the surface rate enters the nip
//! damping through d(delta)/dt).

use core::f64::consts::PI;

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

use crate::config::{ExcitationConfig, SweepLaw, Target};
use crate::exact::BLOCK;
use crate::winding::Winding;

/// Samples between exact evaluations of a sine's phase (rotation in between).
const RESYNC: u32 = 1024;

/// An instant within this fraction of a sample of a sample instant is that instant (the rule
/// of schedule entries and of the noise intervals, docs/scenario-format.md).
pub const SAMPLE_SNAP: f64 = 1e-6;

#[derive(Clone, Debug)]
enum Shape {
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
        fade_in: f64,
    },
    Sweep {
        amplitude: f64,
        f0: f64,
        f1: f64,
        duration: f64,
        law: SweepLaw,
    },
    Multisine {
        terms: Vec<(f64, f64, f64)>,
    },
    Noise(Box<Noise>),
    Rectangle {
        amplitude: f64,
        frequency: f64,
        duty: f64,
    },
    Triangle {
        amplitude: f64,
        frequency: f64,
    },
    Step {
        amplitude: f64,
    },
    Pulse {
        height: f64,
        duration: f64,
    },
    FilmStack {
        height: f64,
        arc_length: f64,
    },
    Runout {
        amplitude: f64,
        harmonic: f64,
    },
    /// m·e·ω²·sin(θ + phase) on the roll it sits on: `roll_radius` None is the wound roll
    /// (θ, ω = v/R_W(t) of the winding), Some(R) a roll of fixed radius (θ = v·t/R).
    Unbalance {
        unbalance: f64,
        phase: f64,
        roll_radius: Option<f64>,
    },
}

#[derive(Clone, Debug)]
pub struct Excitation {
    pub target: Target,
    start: f64,
    stop: f64,
    shape: Shape,
    /// Time of the last sample and `τ = t − start` reduced there: periodic shapes evaluate
    /// `f·(τ_k + (t − t_k))` with a small argument, exact to round-off over hours of winding.
    t_sample: f64,
    /// Index of the sample after the last one seen (counted by the simulation, never derived
    /// from a time); `u64::MAX` before the first.
    next_sample: u64,
    tau_sample: f64,
    period: f64,
    /// Mill-roll angle reduced to [0, 2π) at the last sample and its rate v/R there
    /// (film stack, runout): the angle is advanced linearly within a sample.
    angle_sample: f64,
    angle_rate_sample: f64,
    sample_time: f64,
    /// Sine only: sin/cos of the phase at the last sample, and cos/sin of ω·j·h/2 for the
    /// RK4 stage offsets j·h/2 within a sample: stage values by rotation, one sin_cos per
    /// sample instead of two per plant step.
    sample_sin_cos: (f64, f64),
    /// Samples since the last exact sin_cos; the rotation by ω·T is re-anchored every
    /// `RESYNC` samples, keeping round-off below 1e-13.
    since_exact: u32,
    half_step: f64,
    inverse_half_step: f64,
    stage_rotation: Vec<(f64, f64)>,
    /// cos/sin of ω·T, the rotation from one sample to the next (the last stage rotation).
    sample_rotation: (f64, f64),
    /// cos/sin of ω·`BLOCK`·T, from a block of samples' first to the next block's
    /// (`on_block_end`).
    block_rotation: (f64, f64),
    /// A sine's 2π/ω − `period` (s): the period's rounding, for `reduced`.
    period_rest: f64,
    /// What `on_sample` has to do, decided once from the shape.
    refresh: Refresh,
    /// A sine's amplitude (0 for other shapes), for `settled_sine` without a shape match.
    sine_amplitude: f64,
}

/// The per-sample refresh an excitation needs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Refresh {
    /// None: the value is a function of t alone (step, pulse, sweep, multisine, an
    /// unbalance on the contact roll).
    Nothing,
    /// A sine: its phase at the sample instant by rotation, re-anchored (`sine_refresh`).
    Sine,
    /// A periodic shape's reduced time, the roll angle, the noise.
    Other,
}

/// Seeded Gaussian noise, band-limited by 2nd-order Butterworth high- and low-pass sections at
/// the controller rate, scaled to the requested RMS, linearly interpolated between samples.
///
/// The white sample k is a pure function of (seed, k), so the noise is the same function of
/// time whichever window is simulated: a run starting long after the excitation's start skips
/// ahead and only replays the filters' memory (20/f_low s, after which the skipped past has
/// decayed below e^-80), instead of drawing every sample since the start.
#[derive(Clone, Debug)]
struct Noise {
    seed: u64,
    sections: [Biquad; 2],
    scale: f64,
    sample_time: f64,
    start: f64,
    /// The current interval j: t in [start + j·T, start + (j+1)·T); u_prev = v_j and
    /// u_next = v_(j+1), with v_0 = 0 and v_k = filtered white sample k for k ≥ 1.
    interval: u64,
    /// Interval of simulation sample 0, fixed at the first sample: interval j = k + offset
    /// at sample k, in integers (a float `(t − start)/T` drifts by a sample past ~1000 s).
    offset: Option<i64>,
    memory: u64,
    u_prev: f64,
    u_next: f64,
}
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// Bilinear-transform Butterworth section with pre-warped corner `fc` (Hz).
    fn butterworth(fc: f64, fs: f64, high_pass: bool) -> Self {
        let k = (PI * fc / fs).tan();
        let q = core::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let (b0, b1, b2) = if high_pass {
            (norm, -2.0 * norm, norm)
        } else {
            (k * k * norm, 2.0 * k * k * norm, k * k * norm)
        };
        Biquad {
            b: [b0, b1, b2],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            z: [0.0; 2],
        }
    }

    fn process(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

impl Noise {
    fn new(rms: f64, band: [f64; 2], seed: u64, sample_time: f64, start: f64) -> Self {
        let fs = 1.0 / sample_time;
        let hi = band[1].min(0.45 * fs);
        let sections = [
            Biquad::butterworth(band[0], fs, true),
            Biquad::butterworth(hi, fs, false),
        ];
        // RMS of unit white noise through the filters: sqrt(Σ h[n]²) of the impulse response.
        let mut probe = sections;
        let mut energy = 0.0;
        let memory = ((20.0 / band[0]) * fs).clamp(1000.0, 4e6) as u64;
        for i in 0..memory {
            let mut y = if i == 0 { 1.0 } else { 0.0 };
            for s in probe.iter_mut() {
                y = s.process(y);
            }
            energy += y * y;
        }
        let mut noise = Noise {
            seed,
            sections,
            scale: rms / energy.sqrt().max(1e-300),
            sample_time,
            start,
            interval: 0,
            offset: None,
            memory,
            u_prev: 0.0,
            u_next: 0.0,
        };
        noise.u_next = noise.draw(1);
        noise
    }

    /// White Gaussian sample k of this seed.
    fn white(&self, k: u64) -> f64 {
        let key = self.seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        StandardNormal.sample(&mut Pcg64Mcg::seed_from_u64(key))
    }

    /// Filter the white sample k (the filter state holds samples before k).
    fn draw(&mut self, k: u64) -> f64 {
        let mut y = self.white(k);
        for s in self.sections.iter_mut() {
            y = s.process(y);
        }
        y * self.scale
    }

    /// Advance to the interval holding simulation sample `sample` (at time `t`).
    fn advance_to(&mut self, t: f64, sample: u64) {
        // The one float index, taken once at the first sample (within SAMPLE_SNAP of a
        // sample, the noise starts there); later intervals are counted.
        let offset = *self.offset.get_or_insert_with(|| {
            ((t - self.start) / self.sample_time + SAMPLE_SNAP).floor() as i64 - sample as i64
        });
        let target = sample as i64 + offset;
        if target < 1 {
            return;
        }
        let target = target as u64;
        if target > self.interval + self.memory {
            // Skip ahead: restart the filters from rest one memory before, as if never paused.
            for s in self.sections.iter_mut() {
                s.z = [0.0; 2];
            }
            for k in target - self.memory..=target {
                self.u_prev = self.draw(k);
            }
            self.interval = target;
            self.u_next = self.draw(target + 1);
        }
        while self.interval < target {
            self.interval += 1;
            self.u_prev = self.u_next;
            self.u_next = self.draw(self.interval + 1);
        }
    }

    fn eval(&self, t: f64) -> (f64, f64) {
        let rate = (self.u_next - self.u_prev) / self.sample_time;
        let t_j = self.start + self.interval as f64 * self.sample_time;
        (self.u_prev + rate * (t - t_j), rate)
    }
}

impl Excitation {
    /// `plant_step` is the RK4 step h (sample time / substeps).
    pub fn new(c: &ExcitationConfig, sample_time: f64, plant_step: f64) -> Self {
        use ExcitationConfig as E;
        let (target, start, stop, shape) = match c {
            E::Sine {
                target,
                amplitude,
                frequency,
                phase,
                start,
                stop,
                fade_in,
            } => (
                *target,
                *start,
                *stop,
                Shape::Sine {
                    amplitude: *amplitude,
                    omega: 2.0 * PI * frequency,
                    phase: *phase,
                    fade_in: *fade_in,
                },
            ),
            E::Sweep {
                target,
                amplitude,
                f_start,
                f_stop,
                law,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Sweep {
                    amplitude: *amplitude,
                    f0: *f_start,
                    f1: *f_stop,
                    duration: stop - start,
                    law: *law,
                },
            ),
            E::Multisine {
                target,
                frequencies,
                amplitudes,
                phases,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Multisine {
                    terms: frequencies
                        .iter()
                        .zip(amplitudes)
                        .enumerate()
                        .map(|(i, (f, a))| {
                            (*a, 2.0 * PI * f, phases.get(i).copied().unwrap_or(0.0))
                        })
                        .collect(),
                },
            ),
            E::Noise {
                target,
                amplitude,
                band,
                seed,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Noise(Box::new(Noise::new(
                    *amplitude,
                    *band,
                    *seed,
                    sample_time,
                    *start,
                ))),
            ),
            E::Rectangle {
                target,
                amplitude,
                frequency,
                duty,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Rectangle {
                    amplitude: *amplitude,
                    frequency: *frequency,
                    duty: *duty,
                },
            ),
            E::Triangle {
                target,
                amplitude,
                frequency,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Triangle {
                    amplitude: *amplitude,
                    frequency: *frequency,
                },
            ),
            E::Step {
                target,
                amplitude,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Step {
                    amplitude: *amplitude,
                },
            ),
            E::Impulse {
                target,
                impulse,
                duration,
                start,
            } => {
                let d = duration.unwrap_or(sample_time);
                (
                    *target,
                    *start,
                    start + d,
                    Shape::Pulse {
                        height: impulse / d,
                        duration: d,
                    },
                )
            }
            E::FilmStack {
                height,
                arc_length,
                start,
                stop,
                ..
            } => (
                Target::Surface,
                *start,
                *stop,
                Shape::FilmStack {
                    height: *height,
                    arc_length: *arc_length,
                },
            ),
            E::Runout {
                amplitude,
                harmonic,
                start,
                stop,
                ..
            } => (
                Target::Surface,
                *start,
                *stop,
                Shape::Runout {
                    amplitude: *amplitude,
                    harmonic: *harmonic,
                },
            ),
            E::Unbalance {
                target,
                unbalance,
                phase,
                start,
                stop,
            } => (
                *target,
                *start,
                *stop,
                Shape::Unbalance {
                    unbalance: *unbalance,
                    phase: *phase,
                    // The contact roll's radius comes from the plant: with_contact_roll_radius.
                    roll_radius: (*target == Target::ContactRoll).then_some(f64::NAN),
                },
            ),
        };
        let period = match &shape {
            Shape::Sine { omega, .. } => 2.0 * PI / omega,
            Shape::Rectangle { frequency, .. } | Shape::Triangle { frequency, .. } => {
                1.0 / frequency
            }
            _ => f64::INFINITY,
        };
        Excitation {
            target,
            start,
            stop,
            shape,
            t_sample: start,
            tau_sample: 0.0,
            period,
            angle_sample: f64::NAN,
            angle_rate_sample: 0.0,
            sample_time,
            next_sample: u64::MAX,
            sample_sin_cos: (0.0, 1.0),
            since_exact: 0,
            half_step: 0.5 * plant_step,
            inverse_half_step: 2.0 / plant_step,
            stage_rotation: Vec::new(),
            sample_rotation: (1.0, 0.0),
            block_rotation: (1.0, 0.0),
            period_rest: 0.0,
            refresh: Refresh::Nothing,
            sine_amplitude: 0.0,
        }
        .with_stage_rotation()
        .with_refresh()
    }

    fn with_refresh(mut self) -> Self {
        if let Shape::Sine {
            omega,
            amplitude,
            phase,
            ..
        } = self.shape
        {
            self.sine_amplitude = amplitude;
            // The phase at `t_sample` = start (τ = 0) before the first refresh: the stage
            // and off-stage values rotate it.
            self.sample_sin_cos = phase.sin_cos();
            // 2π = TWO_PI_HI + TWO_PI_LO; 2π − ω·period = (hi − ω·period, exact by fma) + lo.
            const TWO_PI_LO: f64 = 2.449_293_598_294_706_4e-16;
            let rest = (-omega).mul_add(self.period, 2.0 * PI) + TWO_PI_LO;
            self.period_rest = rest / omega;
        }
        self.refresh = match self.shape {
            Shape::Sine { .. } => Refresh::Sine,
            Shape::Noise(_) => Refresh::Other,
            _ if self.period.is_finite() || self.follows_wound_roll() => Refresh::Other,
            _ => Refresh::Nothing,
        };
        self
    }

    /// The contact roll's radius R_CW (m), for an unbalance that sits on the contact roll
    /// (its revolution frequency is v/(2π R_CW)); other excitations ignore it.
    pub fn with_contact_roll_radius(mut self, radius: f64) -> Self {
        if let Shape::Unbalance {
            roll_radius: Some(r),
            ..
        } = &mut self.shape
        {
            *r = radius;
        }
        self
    }

    /// Whether the value follows the wound roll's angle (re-synchronised once per sample).
    fn follows_wound_roll(&self) -> bool {
        matches!(
            self.shape,
            Shape::FilmStack { .. }
                | Shape::Runout { .. }
                | Shape::Unbalance {
                    roll_radius: None,
                    ..
                }
        )
    }

    fn with_stage_rotation(mut self) -> Self {
        if let Shape::Sine { omega, .. } = self.shape {
            let stages = (self.sample_time / self.half_step).round() as usize;
            self.stage_rotation = (0..=stages)
                .map(|j| {
                    let (s, c) = (omega * j as f64 * self.half_step).sin_cos();
                    (c, s)
                })
                .collect();
            self.sample_rotation = self.stage_rotation[stages];
            let (s, c) = (omega * (BLOCK as f64 * self.sample_time)).sin_cos();
            self.block_rotation = (c, s);
        }
        self
    }

    /// Whether `on_sample` can change what the plant takes at the sample instant itself: the
    /// roll angle re-synchronised (film stack, runout), the noise's interpolation slope (a
    /// rate, used only for the surface), a rectangle's phase advanced (at an edge that falls
    /// on the sample instant the phase before and after the refresh round to either side of
    /// it). An input evaluated at that instant before the refresh is then stale.
    pub fn refresh_changes_input(&self) -> bool {
        match self.shape {
            Shape::Noise(_) => self.target == Target::Surface,
            Shape::Rectangle { .. } => true,
            _ => self.follows_wound_roll(),
        }
    }

    /// Called once per controller sample `sample` (counted from the simulation start) at its
    /// instant `t`: advances the seeded noise, reduces phases. A shape that is a function of
    /// t alone does nothing; a sine between two re-anchorings only rotates (inline).
    #[inline]
    pub fn on_sample(&mut self, t: f64, sample: u64, winding: &Winding) {
        match self.refresh {
            Refresh::Sine if sample == self.next_sample && self.since_exact < RESYNC => {
                // The next sample by count (not by comparing float times: ulp(t) exceeds any
                // fixed fraction of a sample after hours): advance τ by one sample (no fmod
                // at 8 kHz) and rotate (sin, cos) by ω·T.
                self.rotate(t, sample, self.sample_time, self.sample_rotation, 1);
            }
            Refresh::Nothing => {}
            _ => self.refresh_other(t, sample, winding),
        }
    }

    /// `on_sample` at `sample`, the last of a block's (`exact::BLOCK`) samples after the one
    /// refreshed last: the samples inside were not refreshed (the exact step carries the
    /// sine over them). A sine rotates by ω·`BLOCK`·T at once (its τ by `BLOCK`·T) where the
    /// block is shorter than its period and no re-anchoring falls inside; else as
    /// `on_sample` off its fast path (τ and the phase from t).
    #[inline(always)]
    pub fn on_block_end(&mut self, t: f64, sample: u64, winding: &Winding) {
        let block = BLOCK as u64;
        let span = BLOCK as f64 * self.sample_time;
        match self.refresh {
            Refresh::Sine
                if sample == self.next_sample + (block - 1)
                    && self.since_exact + (BLOCK as u32) <= RESYNC
                    && span < self.period =>
            {
                self.rotate(t, sample, span, self.block_rotation, BLOCK as u32);
            }
            Refresh::Nothing => {}
            _ => self.refresh_other(t, sample, winding),
        }
    }

    /// A sine refreshed at `sample` (instant t) `samples` after the last: τ advanced by `span`
    /// (s, below its period) and (sin, cos) rotated by `rotation` = (cos, sin) of ω·span.
    #[inline(always)]
    fn rotate(&mut self, t: f64, sample: u64, span: f64, rotation: (f64, f64), samples: u32) {
        self.next_sample = sample + 1;
        self.t_sample = t;
        let tau = self.tau_sample + span;
        self.tau_sample = if tau >= self.period {
            tau - self.period
        } else {
            tau
        };
        let (cos_t, sin_t) = rotation;
        let (s0, c0) = self.sample_sin_cos;
        self.sample_sin_cos = (s0 * cos_t + c0 * sin_t, c0 * cos_t - s0 * sin_t);
        self.since_exact += samples;
    }

    /// `since` (s) reduced by the period in [0, period): by the period to ~2⁻¹⁰⁶ (its rounded
    /// value plus `period_rest`), so a sine's phase gains no ulp of 2π per period over hours
    /// (2π/ω rounded would: ≈ 1e-10 rad in 2 h). The rest is n·period_rest, ~1e-12 s.
    fn reduced(&self, since: f64) -> f64 {
        let n = (since / self.period).floor();
        let tau = (-n).mul_add(self.period, since) - n * self.period_rest;
        if tau < 0.0 {
            tau + self.period
        } else if tau >= self.period {
            tau - self.period
        } else {
            tau
        }
    }

    /// `on_sample` off its fast path: the first sample, a jump, a sine's re-anchoring, the
    /// shapes other than a sine.
    #[inline(never)]
    fn refresh_other(&mut self, t: f64, sample: u64, winding: &Winding) {
        let advanced = sample == self.next_sample;
        self.next_sample = sample.saturating_add(1);
        if self.follows_wound_roll() {
            self.t_sample = t;
            self.angle_sample = winding.angle(t).rem_euclid(2.0 * PI);
            self.angle_rate_sample = winding.speed / winding.radius(t);
        }
        if let Shape::Noise(n) = &mut self.shape {
            if t >= self.start {
                n.advance_to(t, sample);
            }
        }
        if self.period.is_finite() {
            // A sine past its rotations re-anchors τ as well: summing T over hours would
            // drift its phase (by up to 57.6 M half-ulps of τ over a two-hour winding).
            let anchor = matches!(self.shape, Shape::Sine { .. });
            if anchor {
                self.tau_sample = self.reduced(t - self.start);
            } else if advanced {
                // Advance by one sample (no fmod at 8 kHz); exact reduction is the fallback.
                self.tau_sample += self.sample_time;
                if self.tau_sample >= self.period {
                    self.tau_sample -= self.period;
                }
            } else {
                self.tau_sample = (t - self.start).rem_euclid(self.period);
            }
            self.t_sample = t;
            if let Shape::Sine { omega, phase, .. } = self.shape {
                self.sample_sin_cos = (omega * self.tau_sample + phase).sin_cos();
                self.since_exact = 0;
            }
        }
    }

    /// Mill-roll angle in [0, 2π): advanced linearly within a sample and wrapped, so a new
    /// revolution (the film-stack bump) starts inside the sample, not at the next one.
    #[inline]
    fn angle(&self, t: f64, winding: &Winding) -> f64 {
        if self.angle_sample.is_nan() {
            winding.angle(t).rem_euclid(2.0 * PI)
        } else {
            let a = self.angle_sample + self.angle_rate_sample * (t - self.t_sample);
            if a >= 2.0 * PI {
                a - 2.0 * PI
            } else {
                a
            }
        }
    }

    /// A sine's A·sin and A·cos of its phase at `t` if `t` is the last sample instant and the
    /// sine acts (what `eval` gives there, without its stage look-up); None otherwise or for
    /// other shapes.
    #[inline]
    pub fn sine_at_sample(&self, t: f64) -> Option<(f64, f64)> {
        (t == self.t_sample && self.sine_settled_over(t, t)).then(|| self.settled_sine())
    }

    /// Whether `sine_at_sample(t)` is Some at every sample instant t in [from, to] the
    /// excitation was refreshed at (`on_sample(t, ..)`): a sine acting over all of it, its
    /// fade-in over. Each condition is monotone in t (rounded subtraction too): the ends decide.
    pub fn sine_settled_over(&self, from: f64, to: f64) -> bool {
        let acts = |t: f64| t >= self.start && t < self.stop;
        match self.shape {
            Shape::Sine { fade_in, .. } => {
                self.period.is_finite() && acts(from) && acts(to) && from - self.start >= fade_in
            }
            _ => false,
        }
    }

    /// Whether the shape is a sine (the exact step's plain oscillators).
    pub fn is_sine(&self) -> bool {
        matches!(self.shape, Shape::Sine { .. })
    }

    /// `sine_at_sample(t)` without its checks, where `sine_settled_over` holds for t and the
    /// excitation was refreshed at t: A·sin and A·cos of the phase at the last sample.
    #[inline(always)]
    pub fn settled_sine(&self) -> (f64, f64) {
        let amplitude = self.sine_amplitude;
        let (s, c) = self.sample_sin_cos;
        (amplitude * s, amplitude * c)
    }

    /// Value (N or m) and its time derivative at time `t`.
    #[inline]
    pub fn eval(&self, t: f64, winding: &Winding) -> (f64, f64) {
        if t < self.start || t >= self.stop {
            return (0.0, 0.0);
        }
        let tau = if self.period.is_finite() {
            self.tau_sample + (t - self.t_sample)
        } else {
            t - self.start
        };
        match &self.shape {
            Shape::Sine {
                amplitude,
                omega,
                phase,
                fade_in,
            } => {
                let d = t - self.t_sample;
                // At a stage time (t = t_k + j·h/2 up to the round-off of t, ~1e-12 s at hours
                // of winding) the rotated value is the exact one.
                let j = (d * self.inverse_half_step + 0.5).floor();
                // As i64 (one conversion): a negative j indexes nothing, as j >= 0 requires.
                let (s, c) = match self.stage_rotation.get(j as i64 as usize) {
                    Some(&(cos_d, sin_d))
                        if j >= 0.0 && (d - j * self.half_step).abs() <= 1e-6 * self.half_step =>
                    {
                        self.rotated_sample(cos_d, sin_d)
                    }
                    _ => self.sine_off_stage(omega * d, omega * tau + phase),
                };
                let since = t - self.start;
                if since < *fade_in {
                    // w = (1 − cos(π·since/fade))/2 rises from 0 to 1 with zero slope at both
                    // ends; d/dt (A·w·sin) = A·(w·ω·cos + w'·sin).
                    let (ws, wc) = (PI * since / fade_in).sin_cos();
                    let (w, dw) = (0.5 * (1.0 - wc), 0.5 * PI / fade_in * ws);
                    return (amplitude * w * s, amplitude * (w * omega * c + dw * s));
                }
                (amplitude * s, amplitude * omega * c)
            }
            _ => self.eval_other(tau, t, winding),
        }
    }

    /// A sine's sin and cos of its phase `phase` at an instant `x`/ω after the last sample
    /// off the RK4 stages (a crossing's trial steps): the sample's rotated by x, its sin and
    /// cos by their Taylor series for |x| ≤ 0.1 (the first terms left out below 3e-19), else
    /// from the phase itself.
    #[inline]
    fn sine_off_stage(&self, x: f64, phase: f64) -> (f64, f64) {
        if x.abs() <= 0.1 {
            let x2 = x * x;
            let sin_x = x + x
                * x2
                * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0))));
            let cos_x = 1.0
                + x2 * (-0.5
                    + x2 * (1.0 / 24.0
                        + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
            self.rotated_sample(cos_x, sin_x)
        } else {
            phase.sin_cos()
        }
    }

    /// The sample's (sin, cos) rotated by an angle whose cos and sin are given.
    #[inline(always)]
    fn rotated_sample(&self, cos: f64, sin: f64) -> (f64, f64) {
        let (s0, c0) = self.sample_sin_cos;
        (s0 * cos + c0 * sin, c0 * cos - s0 * sin)
    }

    /// The shapes other than the sine, out of line so the hot sine path stays small
    /// (LLVM otherwise hoists their arithmetic above the match).
    #[inline(never)]
    fn eval_other(&self, tau: f64, t: f64, winding: &Winding) -> (f64, f64) {
        match &self.shape {
            Shape::Sine { .. } => unreachable!(),
            Shape::Sweep {
                amplitude,
                f0,
                f1,
                duration,
                law,
            } => {
                let (phase, freq) = match law {
                    SweepLaw::Linear => {
                        let k = (f1 - f0) / duration;
                        (2.0 * PI * (f0 * tau + 0.5 * k * tau * tau), f0 + k * tau)
                    }
                    SweepLaw::Log => {
                        let l = (f1 / f0).ln();
                        if l.abs() < 1e-12 {
                            (2.0 * PI * f0 * tau, *f0)
                        } else {
                            let g = (l * tau / duration).exp();
                            (2.0 * PI * f0 * duration / l * (g - 1.0), f0 * g)
                        }
                    }
                };
                let (s, c) = phase.sin_cos();
                (amplitude * s, amplitude * 2.0 * PI * freq * c)
            }
            Shape::Multisine { terms } => terms.iter().fold((0.0, 0.0), |(v, r), (a, w, p)| {
                let (s, c) = (w * tau + p).sin_cos();
                (v + a * s, r + a * w * c)
            }),
            Shape::Noise(n) => n.eval(t),
            Shape::Rectangle {
                amplitude,
                frequency,
                duty,
            } => {
                let frac = (frequency * tau).fract();
                (if frac < *duty { *amplitude } else { -amplitude }, 0.0)
            }
            Shape::Triangle {
                amplitude,
                frequency,
            } => {
                // Starts at 0 rising, peaks ±amplitude at quarter periods.
                let frac = (frequency * tau + 0.25).fract();
                let slope = 4.0 * amplitude * frequency;
                if frac < 0.5 {
                    (amplitude * (4.0 * frac - 1.0), slope)
                } else {
                    (amplitude * (3.0 - 4.0 * frac), -slope)
                }
            }
            Shape::Step { amplitude } => (*amplitude, 0.0),
            Shape::Pulse { height, duration } => {
                if tau < *duration {
                    (*height, 0.0)
                } else {
                    (0.0, 0.0)
                }
            }
            Shape::FilmStack { height, arc_length } => {
                // Cosine bump of the given height over the given arc, once per revolution.
                let r = winding.radius(t);
                let arc = self.angle(t, winding) * r;
                if arc < *arc_length {
                    let k = 2.0 * PI / arc_length;
                    let arc_rate = winding.speed; // surface speed
                    let (s, c) = (k * arc).sin_cos();
                    (0.5 * height * (1.0 - c), 0.5 * height * k * s * arc_rate)
                } else {
                    (0.0, 0.0)
                }
            }
            Shape::Runout {
                amplitude,
                harmonic,
            } => {
                let theta = self.angle(t, winding);
                let omega = winding.speed / winding.radius(t);
                let (s, c) = (harmonic * theta).sin_cos();
                (amplitude * s, amplitude * harmonic * omega * c)
            }
            Shape::Unbalance {
                unbalance,
                phase,
                roll_radius,
            } => {
                // Mass unbalance: F = m·e·ω²·sin(θ + φ), ω = v/R of its roll; the rate
                // dF/dt = m·e·(2ω·ω̇·sin + ω³·cos), ω̇ = −ω·Ṙ/R (the wound roll grows).
                let (theta, omega, omega_rate) = match roll_radius {
                    None => {
                        let r = winding.radius(t);
                        let w = winding.speed / r;
                        (
                            self.angle(t, winding),
                            w,
                            -w * winding.radius_rate_at(r) / r,
                        )
                    }
                    Some(r) => {
                        let w = winding.speed / r;
                        ((w * t).rem_euclid(2.0 * PI), w, 0.0)
                    }
                };
                let (s, c) = (theta + phase).sin_cos();
                let w2 = omega * omega;
                (
                    unbalance * w2 * s,
                    unbalance * (2.0 * omega * omega_rate * s + w2 * omega * c),
                )
            }
        }
    }
}

/// The excitation as a sum of fixed sines, for the exact steppers that carry each sine as a
/// harmonic oscillator (s, c) = A·(sin φ, cos φ), s' = ω·c, c' = −ω·s (`exact.rs`,
/// `distributed/closed_step.rs`).
impl Excitation {
    /// Angular frequencies (rad/s) of the sines it is made of: a sine's one, a multisine's
    /// terms; empty for the other shapes.
    pub fn sine_frequencies(&self) -> Vec<f64> {
        match &self.shape {
            Shape::Sine { omega, .. } => vec![*omega],
            Shape::Multisine { terms } => terms.iter().map(|(_, w, _)| *w).collect(),
            _ => Vec::new(),
        }
    }

    /// The first instant in (t, t_end] at which its value may jump: its start or stop, a
    /// pulse's end, a rectangle's switching; None if none. t and t_end lie within the sample
    /// it was refreshed at last (`on_sample`): a rectangle's switching instants come from τ
    /// there, as `eval` computes them (to a few ulps of t).
    pub fn jump_within(&self, t: f64, t_end: f64) -> Option<f64> {
        let within = |tj: f64| t < tj && tj <= t_end;
        let mut first = [self.start, self.stop]
            .into_iter()
            .filter(|&tj| within(tj))
            .fold(f64::INFINITY, f64::min);
        match self.shape {
            Shape::Pulse { duration, .. } if within(self.start + duration) => {
                first = first.min(self.start + duration);
            }
            Shape::Rectangle {
                frequency, duty, ..
            } if self.period.is_finite() && t_end > self.start && t < self.stop => {
                // τ of t and t_end as `eval` takes it, the switching at τ = (k + duty)/f and
                // (k + 1)/f (k whole periods).
                let tau_at = |x: f64| self.tau_sample + (x - self.t_sample);
                let from = t.max(self.start);
                let (low, high) = (tau_at(from), tau_at(t_end));
                let k = (frequency * low).floor();
                for cycle in [k - 1.0, k, k + 1.0] {
                    for edge in [duty, 1.0] {
                        let tau = (cycle + edge) / frequency;
                        if tau > low && tau <= high {
                            // An edge past `from` by less than its ulp (an edge on a sample
                            // instant: τ(from) rounds below it) lands on `from` in time: it
                            // is at the next double, so the value after it is taken from
                            // `from` on (as `eval` gives it past the edge).
                            let at = self.t_sample + (tau - self.tau_sample);
                            first = first.min(at.max(from.next_up()));
                        }
                    }
                }
            }
            _ => {}
        }
        first.is_finite().then_some(first).filter(|&tj| within(tj))
    }

    /// Each sine's A·sin and A·cos at the sample instant `t` into `out` (one per
    /// `sine_frequencies`) if over the whole sample [t, t_next] the excitation is exactly that
    /// sum: acting throughout and a sine past its fade-in. The sine's phase is the one `eval`
    /// takes there (`sine_at_sample`, re-synchronised); false otherwise, `out` unchanged.
    pub fn sines_over_sample(&self, t: f64, t_next: f64, out: &mut [(f64, f64)]) -> bool {
        if t < self.start || t_next > self.stop {
            return false;
        }
        match &self.shape {
            Shape::Sine { .. } => match self.sine_at_sample(t) {
                Some(sc) => {
                    out[0] = sc;
                    true
                }
                None => false,
            },
            Shape::Multisine { terms } => {
                for (o, (a, w, p)) in out.iter_mut().zip(terms) {
                    let (s, c) = (w * (t - self.start) + p).sin_cos();
                    *o = (a * s, a * c);
                }
                true
            }
            _ => false,
        }
    }
}

/// The first instant in (t, t_end] at which one of `excitations` may jump
/// (`Excitation::jump_within`): a plant's RK4 splits its step there (the lumped and the
/// distributed model's).
pub fn first_jump_within(excitations: &[Excitation], t: f64, t_end: f64) -> Option<f64> {
    excitations
        .iter()
        .filter_map(|e| e.jump_within(t, t_end))
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WindingConfig;

    fn winding() -> Winding {
        Winding::new(
            &WindingConfig {
                frozen: false,
                core_radius: 0.15,
                film_thickness: 14.8e-6,
                speed: 500.0 / 60.0,
                width: 10.0,
                film_density: 1390.0,
                final_diameter: None,
            },
            0.0,
        )
    }

    fn parse(json: &str) -> ExcitationConfig {
        serde_json::from_str(json).unwrap()
    }

    /// The derivative each signal reports matches a central difference of its value.
    fn check_rate(e: &Excitation, times: &[f64]) {
        let w = winding();
        let h = 1e-7;
        for &t in times {
            let (_, rate) = e.eval(t, &w);
            let num = (e.eval(t + h, &w).0 - e.eval(t - h, &w).0) / (2.0 * h);
            let scale = rate.abs().max(num.abs()).max(1e-6);
            assert!((rate - num).abs() / scale < 1e-4, "t={t}: {rate} vs {num}");
        }
    }

    #[test]
    fn a_sine_before_its_first_refresh_has_its_phase() {
        // At its start (a stage instant) and just after it (off the stages), unrefreshed.
        let e = Excitation::new(
            &parse(r#"{"kind":"sine","amplitude":2.0,"frequency":10.0,"phase":1.0,"start":1.0}"#),
            1e-4,
            2.5e-5,
        );
        let w = winding();
        for d in [0.0, 3.7e-6, 2e-3] {
            let (value, rate) = e.eval(1.0 + d, &w);
            let (s, c) = (20.0 * PI * d + 1.0).sin_cos();
            assert!(
                (value - 2.0 * s).abs() < 1e-12,
                "{d}: {value} vs {}",
                2.0 * s
            );
            assert!((rate - 40.0 * PI * c).abs() < 1e-9, "{d}: {rate}");
        }
    }

    #[test]
    fn a_sine_off_the_stages_is_its_value_within_round_off() {
        // The rotation of the sample's phase by ω·d (a crossing's trial instants) against
        // sin_cos of the phase, over a sample an hour into the run.
        let mut e = Excitation::new(
            &parse(r#"{"kind":"sine","amplitude":1.0,"frequency":150.0,"phase":0.3}"#),
            1.25e-4,
            3.125e-5,
        );
        let w = winding();
        let (t0, k) = (3600.0, 28_800_000u64);
        e.on_sample(t0, k, &w);
        let omega = 300.0 * PI;
        for i in 1..50 {
            let t = t0 + 1.25e-4 * i as f64 / 49.3;
            let (value, rate) = e.eval(t, &w);
            // The phase as the excitation reduces it (τ at the sample plus the time since).
            let tau = e.tau_sample + (t - e.t_sample);
            let (s, c) = (omega * tau + 0.3).sin_cos();
            assert!((value - s).abs() < 1e-13, "{t}: {value} vs {s}");
            assert!((rate - omega * c).abs() < 1e-10, "{t}: {rate}");
        }
    }

    #[test]
    fn sine_starts_at_start_and_stops() {
        let e = Excitation::new(
            &parse(r#"{"kind":"sine","amplitude":2.0,"frequency":10.0,"start":1.0,"stop":2.0}"#),
            1e-4,
            1e-4,
        );
        let w = winding();
        assert_eq!(e.eval(0.99, &w).0, 0.0);
        assert!((e.eval(1.025, &w).0 - 2.0).abs() < 1e-9);
        assert_eq!(e.eval(2.0, &w).0, 0.0);
        check_rate(&e, &[1.01, 1.3, 1.77]);
    }

    #[test]
    fn a_sine_settled_over_a_span_is_its_value_at_every_sample_instant_of_it() {
        // Acting from 1 s, faded in over 0.5 s, stopping at 2 s: settled over a span only
        // where the fade-in is over and the sine acts at both ends; there `settled_sine` is
        // `sine_at_sample` bit for bit at every refreshed instant.
        let c = r#"{"kind":"sine","amplitude":2.0,"frequency":10.0,"start":1.0,"stop":2.0,"fade_in":0.5}"#;
        let mut e = Excitation::new(&parse(c), 1e-3, 2.5e-4);
        let w = winding();
        assert!(!e.sine_settled_over(0.9, 1.6), "before its start");
        assert!(!e.sine_settled_over(1.2, 1.6), "in its fade-in");
        assert!(!e.sine_settled_over(1.6, 2.0), "at its stop");
        assert!(e.sine_settled_over(1.5, 1.999));
        let (mut settled, mut checked) = (0, 0);
        for k in 0..2500u64 {
            let t = k as f64 * 1e-3;
            e.on_sample(t, k, &w);
            let expected = e.sine_at_sample(t);
            if e.sine_settled_over(t, t) {
                settled += 1;
                assert_eq!(Some(e.settled_sine()), expected, "t = {t}");
            }
            checked += expected.is_some() as u32;
        }
        assert_eq!(
            settled, checked,
            "settled exactly where sine_at_sample is Some"
        );
        assert!(settled >= 499, "{settled}");
        let step = parse(r#"{"kind":"step","amplitude":1.0,"start":0.0}"#);
        assert!(!Excitation::new(&step, 1e-3, 2.5e-4).sine_settled_over(1.0, 2.0));
    }

    #[test]
    fn sine_by_stage_rotation_stays_exact_over_long_runs() {
        let ts = 125e-6;
        let h = ts / 4.0;
        let mut e = Excitation::new(
            &parse(r#"{"kind":"sine","amplitude":1.0,"frequency":13.7,"phase":0.3,"start":0.5}"#),
            ts,
            h,
        );
        let w = winding();
        let omega = 2.0 * PI * 13.7;
        let mut worst: f64 = 0.0;
        for k in 0..2_000_000u64 {
            let t_k = k as f64 * ts;
            e.on_sample(t_k, k, &w);
            if k % 997 == 0 && t_k > 0.5 {
                for j in 0..=8 {
                    let t = t_k + j as f64 * 0.5 * h;
                    let exact = (omega * (t - 0.5) + 0.3).sin();
                    worst = worst.max((e.eval(t, &w).0 - exact).abs());
                }
            }
        }
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn a_sine_keeps_its_phase_at_the_sample_instants_of_a_two_hour_winding() {
        // 57.6 M samples at 8 kHz from 0 s (t = k·T as the simulation counts it): the sine at
        // each sample instant (what the exact stepper takes) stays sin_cos of its phase ω·t
        // there (reduced in double-double: ω·t ≈ 6e5 rad carries 1e-10 rad of round-off), up
        // to the round-off of t itself, twice ω·ulp(7200 s)/2 ≈ 8e-11 rad at 13.7 Hz (the
        // rotation advances by the exact ω·T from an anchor's rounded t). Summing T per sample
        // drifted 3.5e-10 rad at 10 Hz; reducing by the rounded period 1e-10 rad.
        let phase_of = |omega: f64, t: f64| {
            let (hi, lo) = (2.0 * PI, 2.449_293_598_294_706_4e-16); // 2π = hi + lo
            let p = omega * t;
            let p_err = omega.mul_add(t, -p);
            let n = (p / hi).round();
            (-n).mul_add(hi, p) - n * lo + p_err
        };
        let ts = 125e-6;
        for (f, phase) in [(10.0, 0.0), (13.7, 0.3)] {
            let mut e = Excitation::new(
                &parse(&format!(
                    r#"{{"kind":"sine","amplitude":1.0,"frequency":{f},"phase":{phase}}}"#
                )),
                ts,
                ts / 4.0,
            );
            let w = winding();
            let omega = 2.0 * PI * f;
            let (mut worst, mut worst_late) = (0.0f64, 0.0f64);
            for k in 0..57_600_000u64 {
                let t = k as f64 * ts;
                e.on_sample(t, k, &w);
                if k % 4099 == 0 || k >= 57_590_000 {
                    let (s, c) = e.sine_at_sample(t).unwrap();
                    let (s_x, c_x) = (phase_of(omega, t) + phase).sin_cos();
                    let off = (s - s_x).abs().max((c - c_x).abs());
                    worst = worst.max(off);
                    if t > 7198.0 {
                        worst_late = worst_late.max(off);
                    }
                }
            }
            assert!(worst < 1e-10, "{f} Hz: off by {worst}");
            assert!(
                worst_late < 1e-10,
                "{f} Hz near 7200 s: off by {worst_late}"
            );
        }
    }

    #[test]
    fn sweeps_reach_their_end_frequency() {
        for law in ["linear", "log"] {
            let e = Excitation::new(
                &parse(&format!(
                    r#"{{"kind":"sweep","amplitude":1.0,"f_start":5.0,"f_stop":50.0,"law":"{law}","start":0.0,"stop":10.0}}"#
                )),
                1e-4,
                1e-4,
            );
            check_rate(&e, &[0.5, 3.0, 9.9]);
            // Instantaneous frequency from the rate at a zero crossing of the phase.
            let w = winding();
            let (v, r) = e.eval(9.999, &w);
            let f_inst = (r * r + 0.0).sqrt(); // |rate| ≤ 2π f A
            assert!(f_inst <= 2.0 * PI * 50.0 * 1.0001 + 1e-9, "{law} {v} {r}");
        }
    }

    #[test]
    fn triangle_and_rectangle_have_the_amplitude() {
        let w = winding();
        let tri = Excitation::new(
            &parse(r#"{"kind":"triangle","amplitude":3.0,"frequency":2.0}"#),
            1e-4,
            1e-4,
        );
        assert!(tri.eval(0.0, &w).0.abs() < 1e-12);
        assert!((tri.eval(0.125, &w).0 - 3.0).abs() < 1e-9);
        assert!((tri.eval(0.375, &w).0 + 3.0).abs() < 1e-9);
        check_rate(&tri, &[0.05, 0.2, 0.3]);
        let rect = Excitation::new(
            &parse(r#"{"kind":"rectangle","amplitude":3.0,"frequency":2.0,"duty":0.25}"#),
            1e-4,
            1e-4,
        );
        assert_eq!(rect.eval(0.1, &w).0, 3.0);
        assert_eq!(rect.eval(0.2, &w).0, -3.0);
    }

    #[test]
    fn impulse_has_the_given_area() {
        let w = winding();
        let e = Excitation::new(
            &parse(r#"{"kind":"impulse","impulse":5.0,"duration":0.01,"start":1.0}"#),
            1e-4,
            1e-4,
        );
        let dt = 1e-5;
        let area: f64 = (0..300_000).map(|i| e.eval(i as f64 * dt, &w).0 * dt).sum();
        assert!((area - 5.0).abs() < 1e-6 * 5.0 + 1e-9, "{area}");
    }

    #[test]
    fn film_stack_bumps_once_per_revolution() {
        let w = winding();
        let e = Excitation::new(
            &parse(r#"{"kind":"film_stack","height":5e-4,"arc_length":0.05}"#),
            1e-4,
            1e-4,
        );
        let (t0, t1) = (3500.0, 3502.0);
        let dt = 1e-5;
        let mut bumps = 0;
        let mut inside = false;
        let mut peak: f64 = 0.0;
        let n = ((t1 - t0) / dt) as usize;
        for i in 0..n {
            let (u, _) = e.eval(t0 + i as f64 * dt, &w);
            peak = peak.max(u);
            if u > 0.0 && !inside {
                bumps += 1;
            }
            inside = u > 0.0;
        }
        let revs = (w.angle(t1) - w.angle(t0)) / (2.0 * PI);
        assert!((bumps as f64 - revs).abs() <= 1.0, "{bumps} vs {revs}");
        assert!((peak - 5e-4).abs() < 1e-6);
        check_rate(&e, &[3500.0 + 0.3 * 0.05 / w.speed]);
    }

    #[test]
    fn noise_is_the_same_function_of_time_whatever_window_is_simulated() {
        let cfg = parse(r#"{"kind":"noise","amplitude":1.0,"band":[5.0,50.0],"seed":11}"#);
        let ts = 1e-3;
        let w = winding();
        let values = |from: u64, to: u64| {
            let mut e = Excitation::new(&cfg, ts, ts);
            (from..to)
                .map(|k| {
                    let t = k as f64 * ts;
                    e.on_sample(t, k, &w);
                    e.eval(t + 0.3 * ts, &w).0
                })
                .collect::<Vec<_>>()
        };
        let whole = values(0, 30_000);
        let late = values(25_000, 30_000); // starts 25 s after the noise: skips ahead
        for (a, b) in whole[25_000..].iter().zip(&late) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn noise_is_reproducible_band_limited_and_has_the_rms() {
        let cfg = parse(r#"{"kind":"noise","amplitude":2.0,"band":[5.0,50.0],"seed":7}"#);
        let ts = 1e-3;
        let run = || {
            let mut e = Excitation::new(&cfg, ts, ts);
            let w = winding();
            (0..200_000)
                .map(|k| {
                    let t = k as f64 * ts;
                    e.on_sample(t, k, &w);
                    e.eval(t, &w).0
                })
                .collect::<Vec<_>>()
        };
        let a = run();
        assert_eq!(a, run());
        let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        assert!((rms / 2.0 - 1.0).abs() < 0.05, "{rms}");
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        assert!(mean.abs() < 0.05);
    }

    #[test]
    fn noise_late_in_a_winding_is_the_noise_of_its_samples() {
        // The same noise started at 0 s and at 3500 s, sampled the way the simulation does
        // (t = start + k·T as a float): the values at sample k agree, whatever the round-off
        // of t (past ~1000 s it exceeds 1e-9 of a sample).
        let ts = 125e-6;
        let w = winding();
        let values = |start: f64| {
            let cfg = parse(&format!(
                r#"{{"kind":"noise","amplitude":1.0,"band":[5.0,500.0],"seed":3,"start":{start}}}"#
            ));
            let mut e = Excitation::new(&cfg, ts, ts / 4.0);
            (0..200_000u64)
                .map(|k| {
                    let t = start + k as f64 * ts;
                    e.on_sample(t, k, &w);
                    e.eval(t, &w).0
                })
                .collect::<Vec<_>>()
        };
        let (early, late) = (values(0.0), values(3500.0));
        let wrong = early
            .iter()
            .zip(&late)
            .filter(|(a, b)| (*a - *b).abs() > 1e-9)
            .count();
        assert_eq!(wrong, 0, "{wrong} of {} samples differ", early.len());
    }

    #[test]
    fn film_stack_bump_starts_inside_the_sample_where_the_revolution_starts() {
        // At every RK4 stage time the film-stack surface and its rate are the bump of the
        // exact roll angle (the angle advanced within a sample wraps at 2π).
        let ts = 125e-6;
        let h = ts / 4.0;
        let w = winding();
        let (height, arc_length) = (5e-4, 0.05);
        let mut e = Excitation::new(
            &parse(r#"{"kind":"film_stack","height":5e-4,"arc_length":0.05}"#),
            ts,
            h,
        );
        let exact = |t: f64| {
            let r = w.radius(t);
            let arc = w.angle(t).rem_euclid(2.0 * PI) * r;
            if arc < arc_length {
                let k = 2.0 * PI / arc_length;
                let (s, c) = (k * arc).sin_cos();
                (0.5 * height * (1.0 - c), 0.5 * height * k * s * w.speed)
            } else {
                (0.0, 0.0)
            }
        };
        let peak_rate = 0.5 * height * 2.0 * PI / arc_length * w.speed;
        let (t0, mut worst, mut worst_rate) = (3500.0, 0.0f64, 0.0f64);
        for k in 0..40_000u64 {
            let t_k = t0 + k as f64 * ts;
            e.on_sample(t_k, k, &w);
            for j in 0..=8 {
                let t = t_k + j as f64 * 0.5 * h;
                let (u, r) = e.eval(t, &w);
                let (u_x, r_x) = exact(t);
                worst = worst.max((u - u_x).abs());
                worst_rate = worst_rate.max((r - r_x).abs());
            }
        }
        assert!(worst < 1e-8 * height, "surface off by {worst} m");
        assert!(
            worst_rate < 1e-6 * peak_rate,
            "rate off by {worst_rate} m/s"
        );
    }

    /// Peak |value| and frequency (upward zero crossings) over `revs` revolutions of an
    /// excitation sampled at 10 kHz from `t0`, refreshed every sample as in a run.
    fn peak_and_frequency(e: &mut Excitation, w: &Winding, t0: f64, period: f64) -> (f64, f64) {
        let ts = 1e-4;
        let n = (3.0 * period / ts) as u64;
        let (mut peak, mut prev, mut crossings) = (0.0_f64, 0.0, Vec::new());
        for k in 0..=n {
            let t = t0 + k as f64 * ts;
            e.on_sample(t, k, w);
            let (u, _) = e.eval(t, w);
            peak = peak.max(u.abs());
            if k > 0 && prev < 0.0 && u >= 0.0 {
                crossings.push(t - ts * u / (u - prev));
            }
            prev = u;
        }
        let span = crossings.last().unwrap() - crossings[0];
        (peak, (crossings.len() - 1) as f64 / span)
    }

    #[test]
    fn unbalance_force_is_m_e_omega_squared_at_the_revolution_frequency_of_its_roll() {
        let w = winding();
        let me = 0.02; // kg·m
        let r_cw = 0.125;
        // Two diameters of the wound roll: the empty core (R 0.15 m) and R = 0.45 m.
        let t_big = (0.45f64.powi(2) - 0.15f64.powi(2)) / w.growth;
        for target in ["mill_roll", "contact_roll"] {
            for t0 in [0.0, t_big] {
                let cfg = parse(&format!(
                    r#"{{"kind":"unbalance","target":"{target}","unbalance":{me},"phase":0.3}}"#
                ));
                let mut e = Excitation::new(&cfg, 1e-4, 2.5e-5).with_contact_roll_radius(r_cw);
                let r = if target == "mill_roll" {
                    w.radius(t0)
                } else {
                    r_cw
                };
                let omega = w.speed / r;
                let (peak, f) = peak_and_frequency(&mut e, &w, t0, 2.0 * PI / omega);
                let want = me * omega * omega;
                assert!(
                    (peak - want).abs() < 1e-3 * want,
                    "{target} R {r}: {peak} vs {want}"
                );
                let f_rev = omega / (2.0 * PI);
                assert!(
                    (f - f_rev).abs() < 1e-3 * f_rev,
                    "{target} R {r}: {f} vs {f_rev} Hz"
                );
                // The rate, on an excitation not yet refreshed (the exact angle everywhere).
                let fresh = Excitation::new(&cfg, 1e-4, 2.5e-5).with_contact_roll_radius(r_cw);
                check_rate(&fresh, &[t0 + 0.01, t0 + 0.37]);
            }
        }
    }

    #[test]
    fn unbalance_on_the_wound_roll_follows_its_angle() {
        // The analytic value m·e·ω(t)²·sin(θ(t) + φ) with θ the wound roll's angle.
        let w = winding();
        let cfg = parse(r#"{"kind":"unbalance","unbalance":0.01,"phase":1.0,"start":100.0}"#);
        let mut e = Excitation::new(&cfg, 1e-4, 1e-4);
        assert_eq!(e.target, Target::MillRoll); // the default: the wound roll
        assert_eq!(e.eval(99.9, &w), (0.0, 0.0));
        for k in 0..2000u64 {
            let t = 1000.0 + k as f64 * 1e-4;
            e.on_sample(t, k, &w);
            let omega = w.speed / w.radius(t);
            let want = 0.01 * omega * omega * (w.angle(t) + 1.0).sin();
            let (u, _) = e.eval(t + 0.5e-4, &w);
            let omega_mid = w.speed / w.radius(t + 0.5e-4);
            let want_mid = 0.01 * omega_mid.powi(2) * (w.angle(t + 0.5e-4) + 1.0).sin();
            assert!((e.eval(t, &w).0 - want).abs() < 1e-9, "t = {t}");
            assert!((u - want_mid).abs() < 1e-9, "t = {t} + T/2");
        }
    }
}
