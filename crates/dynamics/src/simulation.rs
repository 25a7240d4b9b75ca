//! One stepping kernel: the plant integrated between controller samples, the drive
//! controllers sampled with a zero-order hold, schedules applied at sample instants, bounce
//! events located, the recorder fed. Batch runs, the twin and an FMU all call `step_sample`.

use contactroll_control::{
    CommandRefused, DriveCommand, DriveController, DriveInputs, DriveOutputs, DriveParams,
    DriveState, DriveStateMachine, Fault, JoinScales, Reaction, StateMachineInputs,
    StateMachineParamError,
};

use crate::config::{Config, ScheduleEntry, Target};
use crate::contact::nip_force;
use crate::denormals::FlushToZero;
use crate::error::CoreError;
use crate::exact::{BlockParameters, ExactStepper, BLOCK, ONE_OSCILLATOR};
use crate::excitation::SAMPLE_SNAP;
use crate::lumped::{
    ExcitationValues, LinearMotorPlant, Lumped, State, F1, N_LINEAR, N_STATE, XCW, XP, XS,
};
use crate::operation::{state_machine_params, InitialState};
use crate::recorder::{Recorder, COLUMNS};
use crate::stepper::{step_located, substep_spans, Crossings, System};

/// Samples of single steps after a block that could not be taken (`steady_loop`), doubled
/// for each further one in a row up to `BLOCK_BACKOFF_DOUBLINGS` times: near a crossing the
/// bound fails for a few blocks, and where blocks never pass (e.g. at 4 kHz, whose blocks
/// span 2 ms) a failed try every eight samples cost 10–17 % of the run.
const BLOCK_BACKOFF: u64 = 8;
const BLOCK_BACKOFF_DOUBLINGS: u32 = 3;

/// Relative distance (of |t| + T) before and after an excitation's jump at which RK4's
/// pieces around it end and start (`Simulation::rk4_sample`): many ulps of t, so that the
/// values taken there are those before and after the jump whatever the round-off of its
/// instant (~1e-11 s at 7200 s), and little enough that the piece across it, taken with the
/// value after, leaves ~1e-15 of the jump's effect over a sample.
const JUMP_MARGIN: f64 = 1e-14;

/// The distance (s) before and after a jump at `jump` (s) at which RK4's pieces around it end
/// and start, for a sample time `sample_time` (s): `JUMP_MARGIN` of |jump| + T.
pub(crate) fn jump_margin(jump: f64, sample_time: f64) -> f64 {
    JUMP_MARGIN * (jump.abs() + sample_time)
}

/// Round-off band of the penetration (m, 1 pm, far below encoder resolution and film
/// roughness). Three states: pressing (delta > tol), touching (|delta| ≤ tol), open
/// (delta < −tol). Bouncing is open after the first touch; the stepper locates the passages
/// through −tol, so a lift-off from exact touching (delta = 0 → negative) is an event too.
pub const BOUNCE_TOLERANCE: f64 = 1e-12;

/// Sample at which a schedule entry at `time` acts: the first sample instant at or after it,
/// an entry within `SAMPLE_SNAP` of a sample acting at that sample. Integer, computed once per
/// entry (a float time compared per sample drifts past ulp(t) after ~1000 s). Python's
/// `contactroll.scenario.set_point_at` applies the same rule.
pub fn schedule_sample(time: f64, start: f64, sample_time: f64) -> i64 {
    ((time - start) / sample_time - SAMPLE_SNAP).ceil() as i64
}

/// The last sample at or before `t` (within `SAMPLE_SNAP`): its set points are those in force
/// at t.
pub fn sample_in_force(t: f64, start: f64, sample_time: f64) -> i64 {
    ((t - start) / sample_time + SAMPLE_SNAP).floor() as i64
}

/// Magnitudes past which a state counts as diverged: displacements and speeds of 1 km and
/// 1 km/s, drive forces of 1 GN (no winder gets near; NaN fails the comparison too).
pub(crate) const DIVERGENCE_MOTION: f64 = 1e3;
pub(crate) const DIVERGENCE_FORCE: f64 = 1e9;

/// RK4 is stable on the imaginary axis up to |λ|h = 2√2; keep a margin.
const RK4_STABILITY: f64 = 2.5;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BounceEvent {
    pub t_start: f64,
    pub t_end: f64,
    pub min_delta: f64,
    /// Contact not regained before the end of the run.
    pub open: bool,
}

impl BounceEvent {
    /// An event opening at `t`: the nip opened after the first touch.
    pub(crate) fn opening(t: f64) -> Self {
        BounceEvent {
            t_start: t,
            t_end: f64::NAN,
            min_delta: 0.0,
            open: true,
        }
    }

    /// This event ended at `t` (`open`: the nip still open, the end of a run); kept only if
    /// the gap went deeper than `BOUNCE_TOLERANCE` (a touch within round-off is no bounce).
    pub(crate) fn ended(self, t: f64, open: bool) -> Option<Self> {
        (self.min_delta < -BOUNCE_TOLERANCE).then_some(BounceEvent {
            t_end: t,
            open,
            ..self
        })
    }
}

/// A simulation stepped sample by sample to the end of its span (lumped and distributed).
pub(crate) trait SampleStepped {
    fn sample(&self) -> u64;
    fn n_samples(&self) -> u64;
    /// Step `n` controller samples.
    fn step_samples(&mut self, n: u64) -> Result<(), CoreError>;
    /// Close what is open at the end of the run.
    fn finish(&mut self);
}

/// Run `sim` to the end. `progress(fraction)` is called about 100 times (in chunks: a
/// countdown, not a 64-bit division per sample); returning false aborts.
pub(crate) fn run_to_end(
    sim: &mut impl SampleStepped,
    mut progress: impl FnMut(f64) -> bool,
) -> Result<(), CoreError> {
    let n_samples = sim.n_samples();
    // Whole blocks of samples: the same bits as one step to the end (`exact::BLOCK`).
    let chunk = crate::exact::whole_blocks((n_samples / 100).max(1));
    while sim.sample() < n_samples {
        let until = (sim.sample() + chunk).min(n_samples);
        sim.step_samples(until - sim.sample())?;
        if !progress(sim.sample() as f64 / n_samples as f64) {
            return Err(CoreError::Config("interrupted".into()));
        }
    }
    sim.finish();
    Ok(())
}

#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Extremes of the penetration (m) once the rolls touch and the pressing force is applied
    /// (the ramped set point has reached the set point): the gap before the first touch and
    /// the load ramp from touching are not the margin against bouncing. Over the whole run if
    /// that never happens; within `BOUNCE_TOLERANCE` of 0 they read 0 after `finish`.
    pub delta_min: f64,
    pub delta_max: f64,
    pub first_touch: Option<f64>,
    pub n_samples: u64,
    pub force_limited_time: f64,
    /// First sample instant (s) at which a drive was in its error state (a trip).
    pub drive_trip_time: Option<f64>,
    /// Time (s, counted per sample) the play of a conventional drive was open.
    pub play_open_time: f64,
    /// Scripted commands the drives' state did not accept (nothing changed).
    pub commands_refused: u64,
}

impl Stats {
    /// Extremes of delta within round-off of touching read 0 (not −9e-23 m).
    pub(crate) fn round_touching_extremes(&mut self) {
        for x in [&mut self.delta_min, &mut self.delta_max] {
            if x.abs() <= BOUNCE_TOLERANCE {
                *x = 0.0;
            }
        }
    }
}

/// Set points an operator (or the schedule) may change while running.
#[derive(Clone, Copy, Debug)]
pub struct SetPoints {
    pub force_set: f64,
    pub damping_constant: f64,
    pub damping_enabled: bool,
}

impl SetPoints {
    pub(crate) fn apply(&mut self, e: &ScheduleEntry) {
        if let Some(f) = e.force_set {
            self.force_set = f;
        }
        if let Some(b) = e.damping_constant {
            self.damping_constant = b;
        }
        if let Some(on) = e.damping_enabled {
            self.damping_enabled = on;
        }
    }

    /// The set points in force at time `t`: the drive's, then every schedule entry acting at
    /// or before the sample of t, in time order (the rule of `schedule_sample`).
    pub fn at(c: &Config, t: f64) -> SetPoints {
        let mut sp = SetPoints {
            force_set: c.drive.force_set,
            damping_constant: c.drive.damping_constant,
            damping_enabled: c.drive.damping_enabled,
        };
        let (start, ts) = (c.time.start, c.time.sample_time);
        let k = sample_in_force(t, start, ts);
        let mut schedule: Vec<&ScheduleEntry> = c.schedule.iter().collect();
        schedule.sort_by(|a, b| a.time.total_cmp(&b.time));
        for e in schedule {
            if schedule_sample(e.time, start, ts).max(0) <= k {
                sp.apply(e);
            }
        }
        sp
    }

    /// The total damping constant B_L (N·s/m) acting: 0 while the damping is disabled.
    pub fn damping_in_force(&self) -> f64 {
        if self.damping_enabled {
            self.damping_constant
        } else {
            0.0
        }
    }
}

/// Clonable: an FMU saves and restores its state (`fmi2GetFMUstate`) as a copy.
#[derive(Clone)]
pub struct Simulation {
    pub plant: Lumped,
    /// The drives' state machines (each around its force controller); read them through
    /// `machine(i)` / `drive(i)` (while `drives_identical` only the first is stepped).
    drives: Vec<DriveStateMachine>,
    /// The drives have equal parameters, were reset alike and get the same inputs every
    /// sample (one `DriveInputs` for all: the lumped model's one x_act and shared set
    /// points), so their states and outputs stay equal bit for bit: drive 0 is stepped and
    /// stands for the others (copying it each sample stalls on its fresh stores, ~10 ns).
    /// Computed at construction; a model giving each drive its own inputs must clear it
    /// (mid-run: after copying drive 0 to the others).
    pub(crate) drives_identical: bool,
    /// 1/drive.count (1 or 0.5): each drive's share of the set points.
    drive_share: f64,
    pub set_points: SetPoints,
    /// Who keeps the set-point watchdog alive (`set_point_alive`): `None` the scenario, whose
    /// set points are always fresh; `Some(fresh)` a live writer (the twin), `fresh` set by its
    /// write or heartbeat and consumed by the next sample.
    pub set_point_refresh: Option<bool>,
    pub state: State,
    pub equilibrium_state: State,
    pub t: f64,
    pub sample: u64,
    pub n_samples: u64,
    sample_time: f64,
    substeps: usize,
    /// Schedule entries in time order with the sample at which each acts.
    schedule: Vec<(u64, ScheduleEntry)>,
    next_schedule: usize,
    /// Scripted commands in time order with the sample at which each acts.
    commands: Vec<(u64, DriveCommand)>,
    next_command: usize,
    pub last_outputs: Vec<DriveOutputs>,
    pub stats: Stats,
    pub events: Vec<BounceEvent>,
    open_event: Option<BounceEvent>,
    delta: f64,
    /// Whether the pressing force is applied (the ramped set point has reached the set
    /// point once): from then on `Stats.delta_min` is the margin against bouncing.
    loaded: bool,
    /// Whether the drives are meant to hold the nip closed (force control: Pressing, or a
    /// fault reaction that keeps or just drops the force): only then is an open nip a bounce
    /// and delta part of the extremes (an approach, retract or roll change opens it on
    /// purpose).
    pressing: bool,
    /// Excitation at the end of the last sample, i.e. at the next sample instant (written by
    /// RK4 and by an exact sample with a surface excitation; see `sample_of_span`).
    input_at_sample: Option<ExcitationValues>,
    /// The last sample was stepped by RK4 (it left `input_at_sample`).
    input_after_rk4: bool,
    /// Samples with a drive's force limited, with a conventional drive's play open
    /// (`Stats.force_limited_time`, `Stats.play_open_time` are these times T).
    limited_samples: u64,
    play_open_samples: u64,
    /// The largest thermal estimate of any drive after a sample, since the start or
    /// `restart_accounts` (N²): a split run's join needs it to know whether the estimate
    /// can reach the continuous limit after the join (`DriveController::join_difference`).
    pub(crate) thermal_ceiling: f64,
    /// The first sample the steady loop tries a block of samples at again after one that
    /// could not be taken (`BLOCK_BACKOFF`); part of the state, so that a run continued from
    /// any sample steps as the whole one.
    blocks_from: u64,
    /// Blocks in a row that could not be taken (`BLOCK_BACKOFF`); part of the state too.
    blocks_failed: u32,
    /// The sample whose refresh of the plant a block of samples ending there made already
    /// (`Lumped::on_block_end`; u64::MAX: none).
    refreshed_at: u64,
    /// The per-sample refresh can change the excitation at the sample instant (noise slope,
    /// roll angle): `input_at_sample` is then re-evaluated after the refresh.
    refresh_changes_input: bool,
    /// Some excitation moves the surface (delta depends on the excitation).
    surface_excited: bool,
    /// The stepper's buffer of located crossings, through −BOUNCE_TOLERANCE.
    crossings: Crossings,
    pub recorder: Recorder,
    /// The exact in-contact stepper (`time.stepper = "auto"`); RK4 takes every other sample.
    pub exact: ExactStepper,
    /// The scenario, kept for `run` to split over threads (`time.threads` ≠ 1); None: `run`
    /// is sequential.
    split_config: Option<std::sync::Arc<Config>>,
    /// How `run` split the run (`crate::parallel::Split`; one thread unless it did).
    pub split: crate::parallel::Split,
}

/// `*to = *from` as one copy of its 48 bytes: assigned, a struct of f64 and u8 fields is
/// copied field by field (~25 instructions per drive and sample).
#[inline(always)]
fn copy_outputs(from: &DriveOutputs, to: &mut DriveOutputs) {
    // SAFETY: both are valid, aligned and distinct (a shared and a unique reference); the
    // type is Copy, so a bytewise copy (padding included) is a valid value.
    unsafe { core::ptr::copy_nonoverlapping(from, to, 1) }
}

/// Per state element, the magnitude past which it counts as diverged (`DIVERGENCE_*`).
const STATE_BOUNDS: State = {
    let mut b = [DIVERGENCE_FORCE; N_STATE];
    let mut i = 0;
    while i < F1 {
        b[i] = DIVERGENCE_MOTION;
        i += 1;
    }
    b
};

/// Whether the first `N` (even) elements of `y` are within `STATE_BOUNDS` (NaN is not),
/// the last element as well if `N` is odd. Every element compared (`&`, no early exit): a
/// compare per pair, one well-predicted branch.
#[inline(always)]
pub(crate) fn within_bounds<const N: usize>(y: &State) -> bool {
    within_bounds_of::<N>(y.first_chunk::<N>().expect("N ≤ N_STATE"))
}

/// `within_bounds` of the first `N` state elements on their own.
#[inline(always)]
pub(crate) fn within_bounds_of<const N: usize>(y: &[f64; N]) -> bool {
    const { assert!(N <= N_STATE) };
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::*;
        // SAFETY: SSE2 (every x86-64); unaligned loads of pairs i, i + 1 < N ≤ N_STATE.
        unsafe {
            let abs = _mm_castsi128_pd(_mm_set1_epi64x(i64::MAX));
            let mut ok = _mm_castsi128_pd(_mm_set1_epi64x(-1));
            let mut i = 0;
            while i + 1 < N {
                let v = _mm_and_pd(_mm_loadu_pd(y.as_ptr().add(i)), abs);
                let bound = _mm_loadu_pd(STATE_BOUNDS.as_ptr().add(i));
                ok = _mm_and_pd(ok, _mm_cmplt_pd(v, bound));
                i += 2;
            }
            let mut bits = _mm_movemask_pd(ok) == 3;
            if N % 2 == 1 {
                bits &= y[N - 1].abs() < STATE_BOUNDS[N - 1];
            }
            bits
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut ok = true;
        for i in 0..N {
            ok &= y[i].abs() < STATE_BOUNDS[i];
        }
        ok
    }
}

/// What stays fixed over a span of samples between two scheduled events (`step_span`).
struct Span {
    /// The drives' inputs: the set points as they stand at the span's first sample; the
    /// position and the watchdog's heartbeat are filled in per sample.
    inputs: StateMachineInputs,
    ideal_current_loop: bool,
    /// The linear motor's plant (`LinearMotorPlant`: the drive states stay 0).
    linear_motor: bool,
    /// `input_at_sample` holds at the sample instant after every sample (a surface
    /// excitation the refresh leaves alone), after an RK4 sample (an excitation it leaves
    /// alone).
    reuse_always: bool,
    reuse_after_rk4: bool,
    /// The samples on the drives' straight path may go to `steady_samples`: one drive or two
    /// identical ones, the linear motor, the exact stepper on, no surface excitation (delta
    /// from the state alone), no live set-point writer.
    steady: bool,
}

/// The parameters of each drive controller (the force ramp shared among the drives).
pub fn drive_params(c: &Config) -> DriveParams {
    let d = &c.drive;
    DriveParams {
        sample_time: c.time.sample_time,
        encoder_resolution: d.encoder_resolution,
        speed_filter_time_constant: d.speed_filter_time_constant,
        suppression_time_constant: d.suppression_time_constant,
        integral_time: d.integral_time,
        // The state machine rate-limits the set points (drive.force_ramp its rise rate).
        force_ramp: f64::INFINITY,
        peak_force: d.peak_force,
        continuous_force: d.continuous_force,
        thermal_time_constant: d.thermal_time_constant,
        standstill_derating: d.standstill_derating,
        standstill_speed: d.standstill_speed,
        velocity_limit: d.velocity_limit,
        computation_delay: d.computation_delay as u8,
    }
}

/// Whether a drive holds the nip closed by force control (Pressing, or a fault while pressing
/// that holds the force or turned it off), not opening it on purpose (position modes,
/// Disabled, a retract).
fn force_controlled(m: &DriveStateMachine) -> bool {
    match m.state() {
        DriveState::Pressing => true,
        DriveState::Fault => {
            m.reaction() != Reaction::Retract && m.fault_origin() == DriveState::Pressing
        }
        _ => false,
    }
}

/// A state-machine parameter outside its range, named as the scenario names it.
fn operation_error(e: StateMachineParamError, value: f64) -> CoreError {
    // `value` is what the caller gave (a total for the runtime ramps, per drive otherwise).
    let name = match e {
        StateMachineParamError::ForceRampUp => "drive.force_ramp".to_string(),
        _ => format!("operation.{}", e.name()),
    };
    CoreError::Config(format!(
        "{name}: {value} is outside the allowed range {}",
        e.allowed()
    ))
}

/// The last finite state, named, for the error message of a diverging run.
pub(crate) fn describe_state(y: &State, outputs: &[DriveOutputs]) -> String {
    const NAMES: [&str; N_STATE] = [
        "x_w", "x_cw", "x_s", "x_p", "v_w", "v_cw", "v_s", "v_p", "f_1", "f_2", "x_d", "v_d",
        "d_a", "d_b", "d_s",
    ];
    let mut text = NAMES
        .iter()
        .zip(y)
        .map(|(n, v)| format!("{n} = {v:.4e}"))
        .collect::<Vec<_>>()
        .join(", ");
    if let Some(o) = outputs.first() {
        text += &format!(", force command = {:.4e} N", o.force_command);
    }
    text += " (a growing oscillation: is the damping constant above the stability limit?)";
    text
}

impl Simulation {
    pub fn new(c: &Config) -> Result<Self, CoreError> {
        let plant = Lumped::new(c);
        let t0 = c.time.start;
        let h = c.time.sample_time / c.time.substeps as f64;
        let k_max = c.nip.stiffness.iter().cloned().fold(0.0, f64::max);
        let b_max = c.nip.damping.iter().cloned().fold(0.0, f64::max);
        let lambda = plant.max_eigenvalue_bound(k_max, b_max);
        if lambda * h > RK4_STABILITY {
            let needed = (lambda * c.time.sample_time / RK4_STABILITY).ceil();
            return Err(CoreError::Unstable(format!(
                "time.substeps: {} gives a plant step of {:.3e} s, beyond the RK4 stability \
                 limit for the stiffest element (|λ| ≤ {:.3e} rad/s); allowed range [{}, 1000]",
                c.time.substeps, h, lambda, needed
            )));
        }
        let mut schedule: Vec<(u64, ScheduleEntry)> = c
            .schedule
            .iter()
            .map(|e| {
                let k = schedule_sample(e.time, t0, c.time.sample_time).max(0) as u64;
                (k, e.clone())
            })
            .collect();
        // Stable: entries of equal time keep their file order.
        schedule.sort_by(|a, b| a.1.time.total_cmp(&b.1.time));
        let set_points = SetPoints {
            force_set: c.drive.force_set,
            damping_constant: c.drive.damping_constant,
            damping_enabled: c.drive.damping_enabled,
        };
        let equilibrium = if c.initial.equilibrium {
            plant.equilibrium(set_points.force_set)
        } else {
            plant.at_rest()
        };
        let initial_state = c.operation.initial_state;
        let park = c.operation.park_position;
        let state = match initial_state {
            InitialState::Pressing => equilibrium,
            // At rest at the park position, the nip open (displacements from the unloaded
            // configuration, where the rolls just touch).
            InitialState::Standstill | InitialState::Disabled => {
                let mut y = [0.0; N_STATE];
                y[XS] = park;
                y[XCW] = park;
                y
            }
        };
        if plant.drive.conventional.is_some()
            && (initial_state != InitialState::Pressing || !c.command.is_empty())
        {
            // Position modes and scripted commands are the linear motor's state machine; a
            // conventional drive presses through its own physics from the start.
            return Err(CoreError::Config(
                "operation.initial_state / command: the drive state machine is the linear \
                 motor's; a conventional drive.type presses from the start (initial_state = \
                 \"pressing\", no commands)"
                    .into(),
            ));
        }
        let params = drive_params(c);
        let drive = DriveController::new(params).map_err(|e| {
            CoreError::Config(format!(
                "drive controller {}: {} is outside the allowed range {}",
                e.name(),
                e.value(&params),
                e.allowed()
            ))
        })?;
        let machine_params = state_machine_params(c);
        machine_params
            .validate()
            .map_err(|e| operation_error(e, e.value(&machine_params)))?;
        let machine = DriveStateMachine::new(*drive.params(), machine_params)
            .map_err(|_| CoreError::Config("drive state machine: invalid parameters".into()))?;
        let count = c.drive.count;
        let share = 1.0 / count as f64;
        let x_act = state[XS] - state[XP];
        let retreat = plant.winding.radius_rate(t0);
        let drives = (0..count)
            .map(|_| {
                let mut d = machine;
                match initial_state {
                    InitialState::Pressing => d.start_pressing(
                        x_act,
                        retreat,
                        set_points.force_set * share,
                        set_points.damping_constant * share,
                    ),
                    InitialState::Standstill => d.start_standstill(x_act),
                    InitialState::Disabled => {}
                }
                d
            })
            .collect::<Vec<_>>();
        let mut commands: Vec<(u64, f64, DriveCommand)> = c
            .command
            .iter()
            .map(|e| {
                let k = schedule_sample(e.time, t0, c.time.sample_time).max(0) as u64;
                (k, e.time, e.command.command())
            })
            .collect();
        // Stable: commands of equal time keep their file order.
        commands.sort_by(|a, b| a.1.total_cmp(&b.1));
        let commands = commands.into_iter().map(|(k, _, cmd)| (k, cmd)).collect();
        let drives_identical = drives.len() > 1 && drives.iter().all(|d| *d == drives[0]);
        let span = c.time.end - t0;
        let n_samples = (span / c.time.sample_time).round() as u64;
        let mut plant = plant;
        plant.hold_initial_commands(&state, set_points.force_set / count as f64);
        let delta = plant.event(t0, &state, &plant.input(t0));
        let recorder = Recorder::new(&c.record, t0, c.time.sample_time, n_samples);
        let exact = ExactStepper::new(c, &plant);
        let first_touch = if delta >= -BOUNCE_TOLERANCE {
            Some(t0)
        } else {
            None
        };
        let refresh_changes_input = plant.refresh_changes_input();
        let surface_excited = plant
            .excitations
            .iter()
            .any(|e| e.target == Target::Surface);
        Ok(Simulation {
            plant,
            drives,
            drives_identical,
            drive_share: 1.0 / count as f64,
            set_points,
            set_point_refresh: None,
            state,
            equilibrium_state: equilibrium,
            t: t0,
            sample: 0,
            n_samples,
            sample_time: c.time.sample_time,
            substeps: c.time.substeps,
            schedule,
            next_schedule: 0,
            commands,
            next_command: 0,
            last_outputs: vec![DriveOutputs::default(); count],
            stats: Stats {
                delta_min: delta,
                delta_max: delta,
                first_touch,
                ..Stats::default()
            },
            events: Vec::new(),
            open_event: None,
            delta,
            loaded: false,
            pressing: initial_state == InitialState::Pressing,
            input_at_sample: None,
            input_after_rk4: false,
            limited_samples: 0,
            play_open_samples: 0,
            thermal_ceiling: 0.0,
            blocks_from: 0,
            blocks_failed: 0,
            refreshed_at: u64::MAX,
            refresh_changes_input,
            surface_excited,
            crossings: Crossings::through(-BOUNCE_TOLERANCE),
            recorder,
            exact,
            split_config: (c.time.threads != 1).then(|| std::sync::Arc::new(c.clone())),
            split: crate::parallel::Split::default(),
        })
    }

    /// The scenario's run constructed to start at sample `start` in the global frame of the
    /// run from `time.start` (a later segment of a split run, `crate::parallel`): the same
    /// t0, sample count and sample instants t = t0 + k·T (the same bits), positions measured
    /// from the unloaded configuration at t0 (`crate::lumped`), the plant's winding and nip
    /// tables at t(start), and the scenario's initial condition there: the static
    /// equilibrium under the set points in force before `start` (`SetPoints::at` less the
    /// entries acting at `start` itself, which act at its first sample as usual), the
    /// contact-roll side retreating with the roll, the drives started pressing as `new` does.
    /// Schedule entries from `start` on act as usual. The recording reference
    /// (`equilibrium_state`, the recorded displacements) stays that of t0. Only for the
    /// linear motor pressing from the start without scripted commands (what a split run
    /// allows); `start = 0` is `new`.
    pub fn starting_at(c: &Config, start: u64) -> Result<Self, CoreError> {
        let mut sim = Simulation::new(c)?;
        if start == 0 {
            return Ok(sim);
        }
        if start >= sim.n_samples
            || sim.plant.drive.conventional.is_some()
            || c.operation.initial_state != InitialState::Pressing
            || !c.command.is_empty()
        {
            return Err(CoreError::Config(format!(
                "a run starting at sample {start} of {}: only the linear motor pressing from \
                 the start without scripted commands, inside the run",
                sim.n_samples
            )));
        }
        // t as `sample_of_span` computes it (from the count, as i64: the same bits).
        let t = sim.plant.t0 + start as i64 as f64 * sim.sample_time;
        sim.sample = start;
        sim.t = t;
        sim.stats.n_samples = start;
        sim.plant.on_sample(t, start);
        while let Some((k, e)) = sim.schedule.get(sim.next_schedule) {
            if *k >= start {
                break;
            }
            sim.set_points.apply(e);
            sim.next_schedule += 1;
        }
        let plant = &sim.plant;
        let force = sim.set_points.force_set;
        // The equilibrium at t: the nip tables at t (`on_sample`), the contact-roll side
        // moved back by the roll's growth since t0 and retreating at its rate at t.
        let growth = plant.radius_sample - plant.radius0;
        let retreat = plant.radius_rate_sample;
        let mut y = if c.initial.equilibrium {
            plant.equilibrium(force)
        } else {
            plant.at_rest()
        };
        y[XCW] += growth;
        y[XS] += growth;
        y[crate::lumped::VCW] = retreat;
        y[crate::lumped::VS] = retreat;
        let x_act = y[XS] - y[XP];
        let share = sim.drive_share;
        for d in &mut sim.drives {
            d.start_pressing(
                x_act,
                retreat,
                force * share,
                sim.set_points.damping_constant * share,
            );
        }
        sim.plant.hold_initial_commands(&y, force * share);
        sim.state = y;
        let delta = sim.plant.event(t, &y, &sim.plant.input(t));
        sim.delta = delta;
        sim.stats.delta_min = delta;
        sim.stats.delta_max = delta;
        sim.stats.first_touch = (delta >= -BOUNCE_TOLERANCE).then_some(t);
        // Capacity for the rows from `start` on (a hint: `Recorder::new`).
        sim.recorder = Recorder::new(
            &c.record,
            sim.plant.t0,
            sim.sample_time,
            sim.n_samples - start,
        );
        Ok(sim)
    }

    /// The state machine of drive `i` as it stands after the last sample.
    pub fn machine(&self, i: usize) -> &DriveStateMachine {
        &self.drives[if self.drives_identical { 0 } else { i }]
    }

    /// Drive controller `i` (the force control of the Pressing state) after the last sample.
    pub fn drive(&self, i: usize) -> &DriveController {
        self.machine(i).controller()
    }

    /// The state of drive `i` (`DriveState`, `as u8` the recorded `drive_state`).
    pub fn drive_state(&self, i: usize) -> DriveState {
        self.machine(i).state()
    }

    /// The latched fault of drive `i` (`Fault::None` when there is none).
    pub fn drive_fault(&self, i: usize) -> Fault {
        self.machine(i).fault()
    }

    /// A command to every drive (they move the one slider together), acting from the next
    /// sample; refused, with nothing changed, when a drive's state does not accept it.
    pub fn command(&mut self, command: DriveCommand) -> Result<(), CommandRefused> {
        if let Some(d) = self.drives.iter().find(|d| !d.accepts(command)) {
            return Err(CommandRefused {
                command,
                state: d.state(),
            });
        }
        for d in &mut self.drives {
            // Accepted by each (checked above).
            let _ = d.command(command);
        }
        Ok(())
    }

    /// The set-point ramps at run time (totals over the drives): force rise and fall (N/s),
    /// damping-constant rise and fall ((N·s/m)/s), each in (0, inf]; refused, the old rates
    /// kept, naming the first outside.
    pub fn set_ramps(
        &mut self,
        force_up: f64,
        force_down: f64,
        damping_up: f64,
        damping_down: f64,
    ) -> Result<(), CoreError> {
        let s = self.drive_share;
        for d in &mut self.drives {
            d.set_ramps(
                force_up * s,
                force_down * s,
                damping_up * s,
                damping_down * s,
            )
            .map_err(|e| {
                let value = match e {
                    StateMachineParamError::ForceRampUp => force_up,
                    StateMachineParamError::ForceRampDown => force_down,
                    StateMachineParamError::DampingRampUp => damping_up,
                    _ => damping_down,
                };
                operation_error(e, value)
            })?;
        }
        Ok(())
    }

    /// The set-point ramps in use (totals over the drives, as `set_ramps` takes them):
    /// `[force_up, force_down, damping_up, damping_down]`.
    pub fn ramps(&self) -> [f64; 4] {
        let p = self.machine(0).params();
        let n = self.drives.len() as f64;
        [
            p.force_ramp_up * n,
            p.force_ramp_down * n,
            p.damping_ramp_up * n,
            p.damping_ramp_down * n,
        ]
    }

    fn apply_schedule(&mut self) {
        while let Some((k, cmd)) = self.commands.get(self.next_command) {
            if *k > self.sample {
                break;
            }
            let cmd = *cmd;
            if self.command(cmd).is_err() {
                self.stats.commands_refused += 1;
            }
            self.next_command += 1;
        }
        while let Some((k, e)) = self.schedule.get(self.next_schedule) {
            if *k > self.sample {
                break;
            }
            let acknowledge = e.acknowledge == Some(true);
            self.set_points.apply(e);
            self.next_schedule += 1;
            if acknowledge {
                self.acknowledge();
            }
        }
    }

    fn on_crossing(&mut self, time: f64, rising: bool) {
        if rising {
            if self.stats.first_touch.is_none() {
                self.stats.first_touch = Some(time);
            }
            if let Some(ev) = self.open_event.take().and_then(|ev| ev.ended(time, false)) {
                self.events.push(ev);
            }
        } else if self.pressing && self.stats.first_touch.is_some() && self.open_event.is_none() {
            self.open_event = Some(BounceEvent::opening(time));
        }
    }

    /// The drive force is applied once every drive's ramped set point has reached the set
    /// point (a new start of the extremes of delta, see `Stats.delta_min`).
    fn check_loaded(&mut self, force_set: f64) {
        let reached = self
            .last_outputs
            .iter()
            .all(|o| (o.force_set_ramped - force_set).abs() <= 1e-9 * force_set.abs().max(1.0));
        if reached && self.stats.first_touch.is_some() {
            self.loaded = true;
            self.stats.delta_min = self.delta;
            self.stats.delta_max = self.delta;
        }
    }

    /// Extremes by comparison (one minsd/maxsd each; a NaN delta, which the divergence check
    /// stops at, is skipped as f64::min/max skip it).
    #[inline(always)]
    fn track_delta(&mut self, delta: f64) {
        self.track_delta_with(self.pressing, delta);
    }

    /// `track_delta` where the caller knows `pressing` (the steady loop: it stays true).
    #[inline(always)]
    fn track_delta_with(&mut self, pressing: bool, delta: f64) {
        if pressing {
            let s = &mut self.stats;
            s.delta_min = if delta < s.delta_min {
                delta
            } else {
                s.delta_min
            };
            s.delta_max = if delta > s.delta_max {
                delta
            } else {
                s.delta_max
            };
        }
        if let Some(ev) = &mut self.open_event {
            ev.min_delta = ev.min_delta.min(delta);
        }
    }

    /// Whether a schedule entry acts at a sample in [from, to] (a split run's warm-up).
    pub(crate) fn schedule_acts_within(&self, from: u64, to: u64) -> bool {
        self.schedule.iter().any(|(k, _)| (from..=to).contains(k))
    }

    /// The sample of the next schedule entry or command still to act (`u64::MAX`: none).
    fn next_scheduled(&self) -> u64 {
        let entry = self
            .schedule
            .get(self.next_schedule)
            .map_or(u64::MAX, |e| e.0);
        let command = self
            .commands
            .get(self.next_command)
            .map_or(u64::MAX, |c| c.0);
        entry.min(command)
    }

    /// One controller sample: schedule, controllers, record, then integrate the plant over
    /// the sample with the commands held.
    pub fn step_sample(&mut self) -> Result<(), CoreError> {
        self.step_span(self.sample + 1)
    }

    /// The samples from this one up to the next at which something is scheduled (a schedule
    /// entry, a command, a recorded row) or `end` (excluded): the schedule, the recorder and
    /// what stays fixed in between (`Span`) are looked at once, at the first. Whatever the
    /// caller changes between two `step` calls (set points, commands, ramps, the state) acts
    /// at the next sample as it would sample by sample: a span never outlives a `step`.
    fn step_span(&mut self, end: u64) -> Result<(), CoreError> {
        self.apply_schedule();
        let first = self.sample;
        let mut record = self.recorder.next_wanted(first) == first;
        let until = end
            .min(self.next_scheduled())
            .min(self.recorder.next_wanted(first + 1));
        // Each drive's share: × 1/count (1 or 0.5, a power of two: the quotient's bits, no
        // division per sample).
        let share = self.drive_share;
        let mut span = Span {
            inputs: StateMachineInputs {
                drive: DriveInputs {
                    position: 0.0,
                    force_set: self.set_points.force_set * share,
                    damping_constant: self.set_points.damping_constant * share,
                    damping_enabled: self.set_points.damping_enabled as u8,
                },
                set_point_alive: 1,
            },
            ideal_current_loop: self.plant.ideal_current_loop(),
            linear_motor: self.plant.drive.exact_steppable(),
            reuse_always: self.surface_excited && !self.refresh_changes_input,
            reuse_after_rk4: !self.refresh_changes_input,
            steady: (self.drives.len() == 1 || (self.drives_identical && self.drives.len() == 2))
                && self.plant.drive.exact_steppable()
                && self.exact.enabled()
                && self.exact.steady_loop
                && !self.surface_excited
                && self.set_point_refresh.is_none(),
        };
        let result = loop {
            let mut refreshed = false;
            if self.steady_entry(&span, record) {
                match self.steady_samples(&mut span, until) {
                    Ok(r) => refreshed = r,
                    Err(e) => break Err(e),
                }
                if self.sample >= until {
                    break Ok(());
                }
            }
            if let Err(e) = self.sample_of_span(&mut span, record, refreshed) {
                break Err(e);
            }
            record = false;
            if self.sample >= until {
                break Ok(());
            }
        };
        // A failing sample is not counted (the state is that before it).
        self.stats.n_samples = self.sample - result.is_err() as u64;
        // Counted, not summed per sample: n·T, not T added n times.
        self.stats.force_limited_time = self.limited_samples as f64 * self.sample_time;
        self.stats.play_open_time = self.play_open_samples as f64 * self.sample_time;
        result
    }

    /// One sample of a span: the controllers, the recorded row if `record`, the plant over
    /// the sample.
    #[inline(always)]
    fn sample_of_span(
        &mut self,
        span: &mut Span,
        record: bool,
        refreshed: bool,
    ) -> Result<(), CoreError> {
        // (`refreshed`: `steady_samples` refreshed the plant at this sample already, or a
        // block of samples ended here: `refreshed_at`.)
        if !refreshed && self.refreshed_at != self.sample {
            self.plant.on_sample(self.t, self.sample);
        }
        let count = self.drives.len();
        span.inputs.drive.position = self.state[XS] - self.state[XP];
        // The scenario's set points are always fresh: the watchdog guards the twin's writers.
        if let Some(fresh) = self.set_point_refresh.as_mut() {
            span.inputs.set_point_alive = std::mem::take(fresh) as u8;
        }
        let machine_inputs = &span.inputs;
        let (limited, error) = if self.drives_identical {
            // Same parameters, state and inputs: the same arithmetic, the same bits.
            let stepped = self.drives[0].step(machine_inputs);
            let out = &stepped.drive;
            let command = self.plant.drive.command(out);
            if count == 2 {
                self.plant.hold_commands([command; 2]);
            } else {
                for i in 0..count {
                    self.plant.hold_command(i, command);
                }
            }
            if let [a, b] = &mut self.last_outputs[..] {
                copy_outputs(out, a);
                copy_outputs(out, b);
            } else {
                for o in &mut self.last_outputs {
                    copy_outputs(out, o);
                }
            }
            (out.limited != 0, out.error != 0)
        } else {
            let (mut limited, mut error) = (false, false);
            for i in 0..count {
                let out = self.drives[i].step(machine_inputs).drive;
                self.plant.hold_command(i, self.plant.drive.command(&out));
                self.last_outputs[i] = out;
                limited |= out.limited != 0;
                error |= out.error != 0;
            }
            (limited, error)
        };
        // A maxsd per sample, off the sample's chains (a split run's joins read it).
        self.thermal_ceiling = self.thermal_ceiling.max(self.thermal_estimates());
        let pressing = force_controlled(self.machine(0));
        if self.pressing && !pressing {
            // Leaving force control ends a bounce in progress: the nip opens on purpose.
            if let Some(ev) = self
                .open_event
                .take()
                .and_then(|ev| ev.ended(self.t, false))
            {
                self.events.push(ev);
            }
        }
        self.pressing = pressing;
        if error && self.stats.drive_trip_time.is_none() {
            self.stats.drive_trip_time = Some(self.t);
        }
        if !self.loaded {
            self.check_loaded(span.inputs.drive.force_set);
        }
        if span.ideal_current_loop {
            if count == 2 {
                self.state[F1..F1 + 2].copy_from_slice(&self.plant.force_command);
            } else {
                for i in 0..count {
                    self.state[F1 + i] = self.plant.force_command[i];
                }
            }
        }
        self.limited_samples += limited as u64;
        self.play_open_samples += self.plant.play_open(&self.state) as u64;
        // The excitation at the sample instant: the last substep of the previous sample ended
        // here (up to the round-off of t), so its input is reused, unless the refresh above
        // changed it (a stale film-stack angle or noise slope). An exact sample left it only
        // with a surface excitation (`input_at_sample` is otherwise of an earlier sample); it
        // is read in place, only if a row is recorded or RK4 takes this sample.
        let mut reuse = span.reuse_always | (span.reuse_after_rk4 & self.input_after_rk4);
        self.input_after_rk4 = false;
        if record {
            let u = match self.input_at_sample {
                Some(u) if reuse => u,
                _ => {
                    let u = self.plant.input(self.t);
                    self.input_at_sample = Some(u);
                    reuse = true;
                    u
                }
            };
            self.record(&u);
        }

        let t_start = self.t;
        let before = self.state;
        // The last substep ends exactly on the next sample instant (no drift over hours): t
        // from the sample count (as i64: one conversion instruction, the same value below
        // 2⁶³ samples).
        let t_next = self.next_sample_instant();
        if self
            .exact
            .step(&self.plant, t_start, t_next, &mut self.state)
        {
            self.after_exact_sample(t_next);
        } else {
            self.rk4_sample(span, reuse, t_start, t_next);
        }
        self.sample += 1;
        self.t = t_next;
        if !self.bounded(span) {
            return Err(self.diverged(t_start, &before));
        }
        Ok(())
    }

    /// The span's samples while nothing but the plant and the drives' straight path happens
    /// (`Span::steady` and `steady_entry`): each drive's Pressing sample in its steady case
    /// (`DriveStateMachine::step_pressing_steady`), the plant refreshed and stepped; none of
    /// `sample_of_span`'s bookkeeping that such a sample leaves as it is (the pressing, trip,
    /// loaded, limited and play checks, the outputs' copies but the last one). Returns at
    /// `until` (false) or at the first sample off the straight path (true: the plant refreshed
    /// at it, nothing else of it done), for `sample_of_span` to take. The plant is refreshed
    /// first, as there: its long latencies (a square root, divisions) start while the drive
    /// steps. The same bits as `sample_of_span` (test).
    #[inline(always)]
    fn steady_samples_with<const AVX: bool>(
        &mut self,
        span: &mut Span,
        until: u64,
    ) -> Result<bool, CoreError> {
        // One sine (the paper's plant): the exact step's columns fixed in the loop, no
        // dispatch per sample; other plants dispatch per sample (`ExactStepper::step_with`).
        if self.exact.columns() == ONE_OSCILLATOR {
            self.steady_loop::<AVX, ONE_OSCILLATOR>(span, until)
        } else {
            self.steady_loop::<AVX, 0>(span, until)
        }
    }

    /// `steady_samples_with`'s loop; `COLUMNS`: the exact step's base columns (0: any).
    #[inline(always)]
    fn steady_loop<const AVX: bool, const COLUMNS: usize>(
        &mut self,
        span: &mut Span,
        until: u64,
    ) -> Result<bool, CoreError> {
        let two = self.drives.len() == 2;
        let first = self.sample;
        // Whether a sample was stepped: its outputs are drive 0's (stored per sample, not held
        // in registers across the exact step), every drive's when the loop ends.
        let mut stepped_any = false;
        // The sample count, its instant and whether RK4 took the last sample in registers
        // (nothing the loop calls reads them from `self`), stored when the loop ends.
        let (mut sample, mut t, mut after_rk4) = (self.sample, self.t, self.input_after_rk4);
        // The drives' largest thermal estimate (`thermal_ceiling`), kept in a register too.
        let mut thermal_ceiling = self.thermal_ceiling;
        // The instants the loop refreshes the plant at lie in [t, t_last] (sample until − 1 at
        // most): the sines' checks of the exact step decided once for all of them.
        let last_sample = until.saturating_sub(1).min(i64::MAX as u64) as i64 as f64;
        let t_last = (self.plant.t0 + last_sample * self.sample_time).max(t);
        let settled = self.plant.sines_settled_over(t, t_last);
        // Blocks of samples (`ExactStepper::step_block`): the closed nip stepped `BLOCK`
        // samples at once, the drives read inside; a block ends before a command step larger
        // than its bound's slack allows.
        let blocks = COLUMNS != 0 && self.exact.blocks && !span.ideal_current_loop;
        let result = loop {
            if self.refreshed_at != sample {
                self.plant.on_sample(t, sample);
            }
            let position = self.state[XS] - self.state[XP];
            let Some(command) = self.steady_drive(span, position, two, &mut thermal_ceiling) else {
                break Ok(true);
            };
            stepped_any = true;
            if span.ideal_current_loop {
                // The force state is the command (as `sample_of_span`: each drive's).
                self.state[F1] = command;
                if two {
                    self.state[F1 + 1] = command;
                }
            }
            // Blocks start at multiples of `BLOCK` samples (so that a run split at such joins
            // steps as the whole one: `parallel::balanced_plan`).
            let aligned = sample % BLOCK as u64 == 0;
            if blocks && aligned && sample >= self.blocks_from && sample + BLOCK as u64 <= until {
                let instants: [f64; BLOCK + 1] =
                    core::array::from_fn(|j| self.sample_instant(sample + j as u64));
                // The nip's parameters of the block: the mean of its samples' (they change
                // linearly over it), at the middle of their instants.
                let middle = 0.5 * (instants[0] + instants[BLOCK - 1]);
                let [k, b, mu] = self.plant.nip_parameters_at(middle);
                let parameters = BlockParameters {
                    nip_stiffness: k,
                    nip_damping: b,
                    inverse_mill_roll_mass: mu,
                };
                let (plant, y) = (&self.plant, &self.state);
                if let Some(largest_step) =
                    self.exact
                        .step_block::<AVX, COLUMNS>(plant, &instants, y, settled, &parameters)
                {
                    self.blocks_failed = 0;
                    // The drives' commands and their sum's change at each sample (from the
                    // sample's before: the steps the superposition adds).
                    let mut commands = [self.plant.force_command; BLOCK];
                    let mut changes = [0.0; BLOCK];
                    let mut sum_before = commands[0][0] + commands[0][1];
                    // Sample n of the block is where it ends (BLOCK: all of it) and what
                    // follows: the loop goes on (None), leaves (Some(true): a drive off its
                    // straight path, the plant refreshed there) or takes sample n alone
                    // (Some(false): its command out of the bound's, its command held).
                    let (mut n, mut leave) = (BLOCK, None);
                    for j in 1..BLOCK {
                        let inside = self.exact.block_sample::<AVX, COLUMNS>(
                            &self.plant,
                            j,
                            instants[j],
                            &changes,
                        );
                        self.delta = inside.delta;
                        self.track_delta_with(true, inside.delta);
                        let position = inside.position;
                        let Some(_) = self.steady_drive(span, position, two, &mut thermal_ceiling)
                        else {
                            (n, leave) = (j, Some(true));
                            break;
                        };
                        commands[j] = self.plant.force_command;
                        let sum = commands[j][0] + commands[j][1];
                        (changes[j], sum_before) = (sum - sum_before, sum);
                        // (NaN: beyond.)
                        if changes[j].is_nan() || changes[j].abs() > largest_step {
                            (n, leave) = (j, Some(false));
                            break;
                        }
                    }
                    after_rk4 = false;
                    let committed =
                        self.exact
                            .commit_block::<AVX>(n, &mut self.state, &commands, &changes);
                    if !committed && n == BLOCK {
                        // The end out of the divergence bounds: sample BLOCK − 1 alone below.
                        (n, leave) = (BLOCK - 1, Some(false));
                    }
                    if !committed
                        && !self
                            .exact
                            .commit_block::<AVX>(n, &mut self.state, &commands, &changes)
                    {
                        self.store_outputs(stepped_any);
                        let before = self.state;
                        break Err(self.diverged(instants[0], &before));
                    }
                    (sample, t) = (sample + n as u64, instants[n]);
                    match leave {
                        None => {
                            let none = ExcitationValues::default();
                            self.delta = self.plant.event(t, &self.state, &none);
                            self.track_delta_with(true, self.delta);
                            // The next sample's refresh, the samples inside skipped; also
                            // where the loop ends here (`refreshed_at`: the same bits
                            // whether a loop ends at this sample or goes on).
                            self.plant.on_block_end(t, sample);
                            self.refreshed_at = sample;
                            if sample >= until {
                                break Ok(false);
                            }
                            continue;
                        }
                        Some(off_path) => {
                            // Single steps from here: the plant refreshed at this sample
                            // (the excitations from t: those inside were skipped).
                            self.plant.on_sample(t, sample);
                            if off_path {
                                break Ok(true);
                            }
                        }
                    }
                } else {
                    // Near a crossing the bound over a block fails sample after sample: single
                    // steps for a while, longer for each refused block in a row
                    // (`BLOCK_BACKOFF`; a refused block costs its bound's work).
                    self.exact.blocks_refused += 1;
                    let doublings = self.blocks_failed.min(BLOCK_BACKOFF_DOUBLINGS);
                    self.blocks_from = sample + (BLOCK_BACKOFF << doublings);
                    self.blocks_failed = self.blocks_failed.saturating_add(1);
                }
            }
            let reuse = span.reuse_always | (span.reuse_after_rk4 & after_rk4);
            let t_start = t;
            let t_next = self.sample_instant(sample + 1);
            let (plant, y) = (&self.plant, &mut self.state);
            let exact = if COLUMNS == 0 {
                self.exact
                    .step_with::<AVX>(plant, t_start, t_next, y, settled)
            } else {
                self.exact
                    .step_sized::<AVX, COLUMNS>(plant, t_start, t_next, y, settled)
            };
            if exact {
                // `after_exact_sample` without a surface excitation.
                let none = ExcitationValues::default();
                self.delta = self.plant.event(t_next, &self.state, &none);
                // Pressing (`steady_entry`), as it stays in the loop.
                self.track_delta_with(true, self.delta);
                after_rk4 = false;
            } else {
                // The exact step stores a state within the bounds only (`ExactStepper::step`):
                // RK4's is checked, the state before it kept for the error.
                let before = self.state;
                self.rk4_sample(span, reuse, t_start, t_next);
                after_rk4 = true;
                if !within_bounds::<N_LINEAR>(&self.state) {
                    // Taken (not counted: `step_span`), as every sample below.
                    (sample, t) = (sample + 1, t_next);
                    self.store_outputs(stepped_any);
                    break Err(self.diverged(t_start, &before));
                }
            }
            sample += 1;
            t = t_next;
            if sample >= until {
                break Ok(false);
            }
        };
        (self.sample, self.t, self.input_after_rk4) = (sample, t, after_rk4);
        self.thermal_ceiling = thermal_ceiling;
        self.store_outputs(stepped_any);
        self.exact.steady_samples += self.sample - first;
        result
    }

    /// The drives' sample in `steady_loop` at the reading `position` (m): drive 0's straight
    /// path (`DriveStateMachine::step_pressing_steady`; it stands for both, identical), its
    /// command held for the linear motors and its outputs stored; None off the straight path
    /// (nothing changed).
    #[inline(always)]
    fn steady_drive(
        &mut self,
        span: &mut Span,
        position: f64,
        two: bool,
        thermal_ceiling: &mut f64,
    ) -> Option<f64> {
        span.inputs.drive.position = position;
        // Drive 0 stands for both (identical drives); indexed once per sample.
        let drive = &mut self.drives[0];
        let out = drive.step_pressing_steady(&span.inputs)?.drive;
        *thermal_ceiling = thermal_ceiling.max(drive.controller().thermal_estimate());
        // The linear motor's command (`DriveModel::command`); not limited, no error, still
        // Pressing (the straight path). Nothing follows it (`Lumped::follow_command`).
        let command = out.force_command;
        if two {
            self.plant.hold_motor_commands([command; 2]);
        } else {
            self.plant.force_command[0] = command;
        }
        copy_outputs(&out, &mut self.last_outputs[0]);
        Some(command)
    }

    /// `steady_samples_with` compiled for AVX, AVX2 and FMA (the exact step's products inlined).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,fma")]
    unsafe fn steady_samples_avx(
        &mut self,
        span: &mut Span,
        until: u64,
    ) -> Result<bool, CoreError> {
        self.steady_samples_with::<true>(span, until)
    }

    /// `steady_samples_with`, in AVX if the CPU has it (as the exact step).
    #[inline(never)]
    fn steady_samples(&mut self, span: &mut Span, until: u64) -> Result<bool, CoreError> {
        #[cfg(target_arch = "x86_64")]
        if self.exact.avx() {
            // SAFETY: the CPU has AVX, AVX2 and FMA (checked by the exact stepper).
            return unsafe { self.steady_samples_avx(span, until) };
        }
        self.steady_samples_with::<false>(span, until)
    }

    /// Whether the next sample may go to `steady_samples`: the drives pressing and loaded
    /// (what the straight path keeps as it is), nothing recorded.
    #[inline(always)]
    fn steady_entry(&self, span: &Span, record: bool) -> bool {
        span.steady & !record & self.pressing & self.loaded
    }

    /// Drive 0's outputs of the last steady sample, if one was stepped, as every drive's.
    #[inline(always)]
    fn store_outputs(&mut self, stepped: bool) {
        if let (true, [first, rest @ ..]) = (stepped, &mut self.last_outputs[..]) {
            for o in rest {
                copy_outputs(first, o);
            }
        }
    }

    /// Within the divergence bounds (the linear motor's plant leaves the drive states alone,
    /// 0: its ten states are checked).
    #[inline(always)]
    fn bounded(&self, span: &Span) -> bool {
        if span.linear_motor {
            within_bounds::<N_LINEAR>(&self.state)
        } else {
            within_bounds::<N_STATE>(&self.state)
        }
    }

    /// NaN/inf, or a state no winder reaches (a diverging loop) in the sample from `t_start`:
    /// the run stops with the last finite state (`before`) instead of integrating to 1e300.
    #[cold]
    fn diverged(&self, t_start: f64, before: &State) -> CoreError {
        CoreError::NonFinite {
            time: t_start,
            state: describe_state(before, &self.last_outputs),
        }
    }

    /// The instant of the next sample (`sample_instant`).
    #[inline(always)]
    fn next_sample_instant(&self) -> f64 {
        self.sample_instant(self.sample + 1)
    }

    /// The instant of sample n: from the sample count (as i64: one conversion instruction,
    /// the same value below 2⁶³ samples), so hours of winding carry no drift.
    #[inline(always)]
    fn sample_instant(&self, n: u64) -> f64 {
        self.plant.t0 + n as i64 as f64 * self.sample_time
    }

    /// After an exact sample: the nip stayed closed (or open) over the whole sample, no
    /// crossing to locate. delta needs only the surface excitation; without one it is 0 and
    /// nothing is evaluated.
    #[inline(always)]
    fn after_exact_sample(&mut self, t_next: f64) {
        if self.surface_excited {
            let u = self.plant.input(t_next);
            self.delta = self.plant.event(t_next, &self.state, &u);
            self.input_at_sample = Some(u);
        } else {
            let none = ExcitationValues::default();
            self.delta = self.plant.event(t_next, &self.state, &none);
        }
        self.track_delta(self.delta);
    }

    /// The plant over the sample by RK4 with located crossings (`reuse`: the excitation at
    /// the sample instant is `input_at_sample`). A jump of an excitation's value inside a
    /// substep (`Lumped::jump_within`: a step's or a rectangle's switching, a pulse, a sine
    /// starting at a non-zero value) splits it there: RK4 goes up to `JUMP_MARGIN` before it
    /// with the value before, and on from there with the value after, so that no stage
    /// straddles the jump (integrated across, the step would be first order in it); a jump
    /// of the surface offset that carries δ across the contact level is a crossing at the
    /// jump.
    #[inline]
    fn rk4_sample(&mut self, span: &Span, reuse: bool, t_start: f64, t_next: f64) {
        let h = self.sample_time / self.substeps as f64;
        let mut u = match self.input_at_sample {
            Some(u) if reuse => u,
            _ => self.plant.input(t_start),
        };
        for (t, t_end) in substep_spans(t_start, t_next, h, self.substeps) {
            // Jumps are searched in (from, t_end], the step goes on from t.
            let (mut t, mut from) = (t, t);
            while let Some(jump) = self.plant.jump_within(from, t_end) {
                let margin = jump_margin(jump, self.sample_time);
                let before = jump - margin;
                if before > t {
                    self.rk4_piece(span, t, before, &u);
                    t = before;
                }
                u = self.plant.input(jump + margin);
                let g = self.plant.event(t, &self.state, &u);
                let level = self.crossings.level;
                if (self.delta > level) != (g > level) {
                    self.track_delta(-BOUNCE_TOLERANCE);
                    self.on_crossing(jump, g > level);
                }
                self.delta = g;
                self.track_delta(g);
                from = jump;
            }
            u = self.rk4_piece(span, t, t_end, &u);
        }
        self.input_at_sample = Some(u);
        self.input_after_rk4 = true;
    }

    /// One RK4 step of the plant from t to `t_end` (`u` the excitation at t) with its
    /// crossings located and δ tracked; the excitation at `t_end`.
    #[inline]
    fn rk4_piece(
        &mut self,
        span: &Span,
        t: f64,
        t_end: f64,
        u: &ExcitationValues,
    ) -> ExcitationValues {
        // The new state is stored at once (the crossings' bookkeeping below does not read
        // it): no whole-state copies per substep.
        let (g, u1) = if span.linear_motor {
            // The linear motor on its ten states (LinearMotorPlant); the drive states stay 0.
            let y: &[f64; N_LINEAR] = self.state[..N_LINEAR].try_into().unwrap();
            let plant = LinearMotorPlant(&self.plant);
            let (y10, g, u1) =
                step_located(&plant, t, y, self.delta, u, t_end, &mut self.crossings);
            self.state[..N_LINEAR].copy_from_slice(&y10);
            (g, u1)
        } else {
            let (y, g, u1) = step_located(
                &self.plant,
                t,
                &self.state,
                self.delta,
                u,
                t_end,
                &mut self.crossings,
            );
            self.state = y;
            (g, u1)
        };
        if !self.crossings.is_empty() {
            let crossings = self.crossings;
            for c in crossings.iter() {
                self.track_delta(-BOUNCE_TOLERANCE);
                self.on_crossing(c.time, c.rising);
            }
        }
        self.delta = g;
        self.track_delta(g);
        u1
    }

    fn record(&mut self, e: &ExcitationValues) {
        let y = &self.state;
        let y0 = &self.equilibrium_state;
        let (delta, rate) = self.plant.penetration(self.t, y, e);
        let f_nip = nip_force(delta, rate, self.plant.k_cw, self.plant.b_cw);
        let outs = &self.last_outputs;
        let f_d: f64 = outs.iter().map(|o| o.damping_force).sum();
        let f_set: f64 = outs.iter().map(|o| o.force_set_ramped).sum();
        let limited = outs.iter().any(|o| o.limited != 0) as u8 as f64;
        let drive_error = outs.iter().any(|o| o.error != 0) as u8 as f64;
        let (p_a, p_b) = match &self.plant.drive.conventional {
            Some(d) => d.pressures(y),
            None => (0.0, 0.0),
        };
        let machine = self.machine(0);
        let (drive_state, drive_fault) = (machine.state() as u8, machine.fault() as u8);
        let row: [f64; COLUMNS.len()] = [
            self.t,
            y[0] - y0[0],
            y[1] - y0[1],
            y[2] - y0[2],
            y[3] - y0[3],
            y[4],
            y[5],
            y[6],
            y[7],
            delta,
            f_nip,
            self.plant.motor_force(y),
            f_d,
            e.force.iter().sum(),
            f_set,
            e.surface,
            self.plant.winding.radius(self.t),
            outs[0].speed_act,
            outs[0].diff_speed,
            limited,
            drive_error,
            self.plant.play_open(y) as u8 as f64,
            p_a,
            p_b,
            self.plant.link_force(self.t, y),
            drive_state as f64,
            drive_fault as f64,
        ];
        self.recorder.push(&row);
    }

    /// Step `n` controller samples with subnormals flushed to zero: the one entry of batch
    /// runs (`run`), the twin and an FMU. Open-ended: the span of the config is not checked.
    pub fn step(&mut self, n: u64) -> Result<(), CoreError> {
        let _ftz = FlushToZero::enable();
        let end = self.sample.saturating_add(n);
        while self.sample < end {
            self.step_span(end)?;
        }
        Ok(())
    }

    /// Acknowledge every drive's fault (an operator's Acknowledge, taken in every state; the
    /// drives resume at their next sample as docs/controller.md's fault table says).
    pub fn acknowledge(&mut self) {
        // Acknowledge is accepted in every state: it cannot be refused.
        let _ = self.command(DriveCommand::Acknowledge);
    }

    /// Run to the end. `progress(fraction)` is called about 100 times; returning false aborts.
    /// With `time.threads` ≠ 1 a run not yet stepped is split over threads in time where
    /// the config allows it (`crate::parallel`, `self.split` says how); else sequential.
    pub fn run(&mut self, progress: impl FnMut(f64) -> bool) -> Result<(), CoreError> {
        if let Some(c) = self.split_config.take() {
            let available = std::thread::available_parallelism().map_or(1, |n| n.get());
            let p = crate::parallel::threads(&c, available);
            if p > 1 && self.sample == 0 {
                self.split = crate::parallel::run(self, &c, p, progress)?;
                self.finish();
                return Ok(());
            }
        }
        run_to_end(self, progress)
    }

    /// Close an open bounce event at the end of the run; extremes of delta within round-off
    /// of touching read 0 (not −9e-23 m).
    pub fn finish(&mut self) {
        if let Some(ev) = self.open_event.take().and_then(|ev| ev.ended(self.t, true)) {
            self.events.push(ev);
        }
        self.stats.round_touching_extremes();
    }
}

/// A run split in time (`crate::parallel`): the join of two runs of one scenario.
impl Simulation {
    /// Drop what was counted before this sample (rows, events, statistics, the exact
    /// stepper's counts): a later segment of a split run at its join, from where its
    /// results count. The first touch is kept (the earlier run's is taken).
    pub(crate) fn restart_accounts(&mut self) {
        for column in &mut self.recorder.data {
            column.clear();
        }
        self.events.clear();
        self.stats.delta_min = self.delta;
        self.stats.delta_max = self.delta;
        self.stats.drive_trip_time = None;
        self.stats.commands_refused = 0;
        self.limited_samples = 0;
        self.play_open_samples = 0;
        // The estimates the next sample reads (those of this state).
        self.thermal_ceiling = self.thermal_estimates();
        self.stats.force_limited_time = 0.0;
        self.stats.play_open_time = 0.0;
        let e = &mut self.exact;
        (
            e.exact_samples,
            e.open_samples,
            e.refreshes,
            e.open_refreshes,
            e.steady_samples,
            e.clamped_samples,
            e.block_samples,
            e.blocks_refused,
        ) = (0, 0, 0, 0, 0, 0, 0, 0);
    }

    /// The largest thermal estimate of the drives as they stand (N²; drive 0 stands for
    /// all while they are identical).
    #[inline(always)]
    pub(crate) fn thermal_estimates(&self) -> f64 {
        let n = if self.drives_identical {
            1
        } else {
            self.drives.len()
        };
        self.drives[..n]
            .iter()
            .map(|d| d.controller().thermal_estimate())
            .fold(0.0, f64::max)
    }

    /// How far `other` (a later segment at its join) is from this run at the same sample:
    /// `None` when a discrete part differs or either side is not in a state a join may
    /// take (both pressing and loaded after the first touch, the nip closed, no bounce in
    /// progress, every drive in Pressing without a fault, the same set points and schedule
    /// position, no live writer), else the largest relative difference of the continuous
    /// state, each over the larger of its magnitude and the size of its kind where its
    /// round-off lives: positions over L, the wound-roll radius or the largest position (the
    /// penetration R_W(t) − R_W(t0) + x_w − x_cw is a difference of positions that size),
    /// velocities over L times the contact roll's frequency on the nip √(C_CW/M_CW), the
    /// drives' (`DriveStateMachine::join_difference`) speeds over the encoder's speed
    /// quantum (an ideal encoder: L/T, its speed the position differenced over a sample)
    /// and forces over the damping constant times that (at least 1 N). The linear motor's
    /// ten states: its drive states are 0. `thermal_ceiling`: the largest thermal estimate
    /// `other`'s run has from the join on (its `thermal_ceiling` at its end; inf: unknown).
    pub fn join_difference(&self, other: &Simulation, thermal_ceiling: f64) -> Option<f64> {
        let (a, b) = (self, other);
        let bits = |x: f64, y: f64| x.to_bits() == y.to_bits();
        let set_points_equal = bits(a.set_points.force_set, b.set_points.force_set)
            && bits(a.set_points.damping_constant, b.set_points.damping_constant)
            && a.set_points.damping_enabled == b.set_points.damping_enabled;
        let joinable = |s: &Simulation| {
            s.open_event.is_none()
                && s.pressing
                && s.loaded
                && s.stats.first_touch.is_some()
                && s.delta > BOUNCE_TOLERANCE
                && s.set_point_refresh.is_none()
                && s.plant.drive.conventional.is_none()
                && (0..s.drives.len()).all(|i| {
                    s.drive_state(i) == DriveState::Pressing && s.drive_fault(i) == Fault::None
                })
        };
        if a.sample != b.sample
            || !joinable(a)
            || !joinable(b)
            || !set_points_equal
            || a.next_schedule != b.next_schedule
            || a.next_command != b.next_command
            || a.drives.len() != b.drives.len()
            || a.drives_identical != b.drives_identical
        {
            return None;
        }
        // The state: the four positions, their velocities, the drives' forces (lumped.rs).
        let (ya, yb) = (&a.state, &b.state);
        let size = (0..=XP)
            .map(|i| ya[i].abs().max(yb[i].abs()))
            .fold(a.plant.radius_sample, f64::max);
        let drive = a.machine(0).controller().params();
        let resolution = drive.encoder_resolution;
        let speed = if resolution > 0.0 { resolution } else { size } / a.sample_time;
        let damping = a.set_points.damping_in_force() * a.drive_share;
        let scales = JoinScales {
            position: size,
            speed,
            force: (damping * speed).max(1.0),
        };
        let mut d = 0.0f64;
        for i in 0..a.drives.len() {
            d = d.max(
                a.machine(i)
                    .join_difference(b.machine(i), &scales, thermal_ceiling)?,
            );
        }
        let plant_speed = size * (a.plant.k_cw / a.plant.m_cw).sqrt();
        for i in 0..N_LINEAR {
            let scale = match i {
                0..=XP => size,
                F1.. => scales.force,
                _ => plant_speed,
            };
            d = d.max(contactroll_control::relative_difference(
                ya[i], yb[i], scale,
            ));
        }
        Some(d)
    }

    /// Take over `later`, a later segment of this run's scenario accepted at its join (this
    /// sample; `restart_accounts` called there): its state and everything it did from the
    /// join, after this run's rows, events and counts before it.
    pub(crate) fn append(&mut self, later: Simulation) {
        let earlier = std::mem::replace(self, later);
        let mut data = earlier.recorder.data;
        for (column, after) in data.iter_mut().zip(&self.recorder.data) {
            column.extend_from_slice(after);
        }
        self.recorder.data = data;
        let mut events = earlier.events;
        events.append(&mut self.events);
        self.events = events;
        self.limited_samples += earlier.limited_samples;
        self.play_open_samples += earlier.play_open_samples;
        let (s, e) = (&mut self.stats, &earlier.stats);
        s.delta_min = s.delta_min.min(e.delta_min);
        s.delta_max = s.delta_max.max(e.delta_max);
        s.first_touch = e.first_touch;
        s.drive_trip_time = e.drive_trip_time.or(s.drive_trip_time);
        s.commands_refused += e.commands_refused;
        s.force_limited_time = self.limited_samples as f64 * self.sample_time;
        s.play_open_time = self.play_open_samples as f64 * self.sample_time;
        let (x, y) = (&mut self.exact, &earlier.exact);
        x.exact_samples += y.exact_samples;
        x.open_samples += y.open_samples;
        x.refreshes += y.refreshes;
        x.open_refreshes += y.open_refreshes;
        x.steady_samples += y.steady_samples;
        x.clamped_samples += y.clamped_samples;
        x.block_samples += y.block_samples;
        x.blocks_refused += y.blocks_refused;
    }
}

impl SampleStepped for Simulation {
    fn sample(&self) -> u64 {
        self.sample
    }
    fn n_samples(&self) -> u64 {
        self.n_samples
    }
    fn step_samples(&mut self, n: u64) -> Result<(), CoreError> {
        self.step(n)
    }
    fn finish(&mut self) {
        Simulation::finish(self)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::recorder::COLUMNS;

    /// A small winder (frozen unless `growing`), pressing 3 kN from the start; `extra` is
    /// spliced into the top level of the JSON (excitation, schedule, record).
    pub(crate) fn config(extra: &str, drive: &str) -> Config {
        let json = format!(
            r#"{{
            "time": {{"start": 10.0, "end": 11.0, "sample_time": 125e-6, "substeps": 2}},
            "winding": {{"frozen": true, "core_radius": 0.15, "film_thickness": 14.8e-6,
                         "speed": 8.33, "width": 10.0, "film_density": 1390.0}},
            "nip": {{"radius": [0.15], "stiffness": [8e6], "damping": [5e3]}},
            "plant": {{"mill_roll_mass": 8000.0, "contact_roll_mass": 1200.0,
                       "slider_mass": 600.0, "frame_mass": 4000.0,
                       "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 2e4,
                       "slider_stiffness": 5e8, "slider_damping": 4e4,
                       "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                       "contact_roll_radius": 0.15}},
            "drive": {{"force_set": 3000.0, "damping_constant": 5000.0 {drive}}}
            {extra}
        }}"#
        );
        Config::from_json(&json).unwrap()
    }

    pub(crate) fn run(c: &Config) -> Simulation {
        let mut sim = Simulation::new(c).unwrap();
        sim.run(|_| true).unwrap();
        sim
    }

    /// max |a − r| over the peak-to-peak of the reference `r`.
    pub(crate) fn deviation_of_range(a: &[f64], r: &[f64]) -> f64 {
        let range = r.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v))
            - r.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        a.iter()
            .zip(r)
            .fold(0.0f64, |m, (a, r)| m.max((a - r).abs()))
            / range
    }

    pub(crate) fn column<'a>(sim: &'a Simulation, name: &str) -> &'a [f64] {
        let i = COLUMNS.iter().position(|c| *c == name).unwrap();
        &sim.recorder.data[i]
    }

    /// An excitation whose value jumps inside a sample: a 500 N step on the contact roll
    /// switching 60 µs into one, a 300 N rectangle at 150 Hz (duty 0.37) switching every few
    /// samples anywhere in them, and a 20 µm surface step (δ jumps, the contact-roll side
    /// follows it). Against a converged run (RK4, 256 substeps, split at the same jumps),
    /// RK4 with 4 substeps leaves its own error: integrated across the jumps it was first
    /// order in them (2.1e-5 of x_cw's range for the step, 4 substeps).
    #[test]
    fn an_excitation_jump_inside_a_sample_is_stepped_to_rk4_accuracy() {
        let cases = [
            r#"{"kind": "step", "target": "contact_roll", "amplitude": 500.0, "start": 10.20006}"#,
            r#"{"kind": "rectangle", "target": "contact_roll", "amplitude": 300.0,
                "frequency": 150.0, "duty": 0.37, "start": 10.10004}"#,
            r#"{"kind": "step", "target": "surface", "amplitude": 2e-5, "start": 10.50003}"#,
        ];
        for excitation in cases {
            let run_with = |substeps: usize| {
                let mut c = config(&format!(r#", "excitation": [{excitation}]"#), "");
                (c.time.substeps, c.time.stepper) = (substeps, "rk4".into());
                run(&c)
            };
            let (sim, reference) = (run_with(4), run_with(256));
            for name in ["x_cw", "delta"] {
                let error = deviation_of_range(column(&sim, name), column(&reference, name));
                assert!(
                    error <= 1e-8,
                    "{excitation}: {name} deviates by {error:.1e} of its range"
                );
            }
        }
    }

    /// A rectangle whose start and edges fall on sample instants (500 Hz, 1 kHz and 2 kHz at
    /// 8 kHz): RK4 with 4 substeps within 1e-8 of x_cw's range of a 128-substep run. Before,
    /// 3e-2: the input at the sample instant was reused from the sample before, whose phase
    /// put the edge on the other side (fails without `refresh_changes_input` for rectangles),
    /// and an edge that the phase put an ulp past the instant rounded onto it in time and was
    /// not split (fails without the edge at the next double: the start at 10.3 s).
    #[test]
    fn a_rectangle_whose_edges_fall_on_sample_instants_is_stepped_to_rk4_accuracy() {
        for (frequency, start) in [(500.0, 10.1), (1000.0, 10.3), (2000.0, 10.3)] {
            let excitation = format!(
                r#", "excitation": [{{"kind": "rectangle", "target": "contact_roll",
                "amplitude": 300.0, "frequency": {frequency}, "duty": 0.5, "start": {start}}}]"#
            );
            let run_with = |substeps: usize| {
                let mut c = config(&excitation, "");
                c.time.end = 10.5;
                (c.time.substeps, c.time.stepper) = (substeps, "rk4".into());
                run(&c)
            };
            let (sim, reference) = (run_with(4), run_with(128));
            let error = deviation_of_range(column(&sim, "x_cw"), column(&reference, "x_cw"));
            assert!(
                error <= 1e-8,
                "{frequency} Hz from {start} s: x_cw deviates by {error:.1e} of its range"
            );
        }
    }

    /// A surface step deeper than the penetration opens the nip at the jump itself: the
    /// bounce starts there (not somewhere in the substep's stages across it).
    #[test]
    fn a_surface_jump_that_opens_the_nip_starts_the_bounce_at_the_jump() {
        let excitation = r#", "excitation": [{"kind": "step", "target": "surface",
            "amplitude": -2e-3, "start": 10.50003, "stop": 10.50103}]"#;
        let mut c = config(excitation, "");
        c.time.stepper = "rk4".into();
        let sim = run(&c);
        let first = sim.events.first().expect("the nip opened");
        assert!(
            (first.t_start - 10.50003).abs() < 1e-12,
            "{}",
            first.t_start
        );
        assert!(
            first.t_end > 10.501 && first.t_end < 10.5012,
            "{}",
            first.t_end
        );
    }

    #[test]
    fn recording_is_decimated_and_windowed_on_sample_times() {
        let c = config(
            r#", "record": {"every": 10, "windows": [[10.2, 10.3], [10.8, 11.0]]}"#,
            "",
        );
        let sim = run(&c);
        let t = column(&sim, "t");
        assert!(!t.is_empty());
        for &x in t {
            let k = ((x - 10.0) / 125e-6).round();
            assert!(
                (x - (10.0 + k * 125e-6)).abs() < 1e-9,
                "{x} is a sample time"
            );
            assert_eq!(k as u64 % 10, 0, "every 10th sample");
            assert!(
                (10.2 - 1e-9..=10.3 + 1e-9).contains(&x) || x >= 10.8 - 1e-9,
                "{x}"
            );
        }
        // 0.1 s and 0.2 s of windows at 8 kHz / 10: 81 + 160 rows (the last sample, 11.0 s, is
        // the end state, not a recorded start of a sample).
        assert_eq!(t.len(), 81 + 160);
    }

    #[test]
    fn schedule_acts_at_the_first_sample_at_or_after_its_time() {
        let c = config(
            r#", "schedule": [{"time": 10.5, "force_set": 4000.0},
                              {"time": 10.70001, "damping_enabled": false}]"#,
            "",
        );
        let sim = run(&c);
        let (t, f_set, f_d) = (
            column(&sim, "t"),
            column(&sim, "f_set"),
            column(&sim, "f_d"),
        );
        let k = t.iter().position(|&x| x >= 10.5 - 1e-9).unwrap();
        assert_eq!(f_set[k - 1], 3000.0);
        assert_eq!(f_set[k], 4000.0); // ideal ramp: a step
        let off = t.iter().position(|&x| x > 10.70001).unwrap();
        assert!(
            f_d[off - 1] != 0.0,
            "damping acts before it is switched off"
        );
        assert!(f_d[off..].iter().all(|&x| x == 0.0), "and not after");
    }

    #[test]
    fn two_drives_sharing_the_load_act_like_one_drive_with_the_total() {
        // Each drive gets half of force and damping; with identical controllers the total
        // force, and so the motion, is the one drive's up to round-off.
        let exc = r#", "excitation": [{"kind": "sine", "target": "contact_roll",
                       "amplitude": 2000.0, "frequency": 10.0}]"#;
        let one = run(&config(exc, r#", "count": 1"#));
        let two = run(&config(exc, r#", "count": 2"#));
        for name in ["x_cw", "f_mot", "delta"] {
            let (a, b) = (column(&one, name), column(&two, name));
            let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = a
                .iter()
                .zip(b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(worst <= 1e-9 * scale, "{name}: {worst} of {scale}");
        }
    }

    #[test]
    fn contact_lost_until_the_end_is_an_open_event() {
        // A step pulls the contact roll away for good (far more than the pressing force).
        let c = config(
            r#", "excitation": [{"kind": "step", "target": "contact_roll",
                               "amplitude": 20000.0, "start": 10.5}]"#,
            "",
        );
        let sim = run(&c);
        let last = sim.events.last().expect("a bounce event");
        assert!(last.open, "contact not regained");
        assert_eq!(last.t_end, 11.0);
        assert!(last.t_start > 10.5 && last.t_start < 10.6);
        assert!(last.min_delta < -1e-4);
    }

    #[test]
    fn frozen_winding_keeps_the_radius_and_a_growing_one_retreats() {
        let frozen = run(&config("", ""));
        let r = column(&frozen, "radius");
        assert!(r.iter().all(|&x| x == r[0]));
        let mut c = config("", "");
        c.winding.frozen = false;
        let growing = run(&c);
        let (r, x_cw) = (column(&growing, "radius"), column(&growing, "x_cw"));
        let grown = r[r.len() - 1] - r[0];
        assert!(grown > 0.0);
        // The contact roll follows the growing radius (delta stays near its static value).
        let moved = x_cw[x_cw.len() - 1] - x_cw[0];
        assert!((moved - grown).abs() < 0.05 * grown, "{moved} vs {grown}");
    }

    #[test]
    fn a_lift_off_from_exact_touching_is_a_bounce_event() {
        // No pressing force: the run starts at delta = 0 exactly; a pull on the contact roll
        // from 10.2 s opens the nip without a sign change of delta (0 → negative).
        let mut c = config(
            r#", "excitation": [{"kind": "step", "target": "contact_roll",
                               "amplitude": 500.0, "start": 10.2, "stop": 10.4}]"#,
            "",
        );
        c.drive.force_set = 0.0;
        let mut sim = Simulation::new(&c).unwrap();
        assert_eq!(sim.delta, 0.0, "the run starts exactly touching");
        sim.run(|_| true).unwrap();
        let ev = sim.events.first().expect("the lift-off is a bounce event");
        assert!((ev.t_start - 10.2).abs() <= 125e-6, "{ev:?}");
        assert!(ev.min_delta < -1e-6, "{ev:?}");
        assert!(sim.stats.delta_min <= ev.min_delta);
    }

    #[test]
    fn touching_without_a_lift_off_is_no_bounce_and_reads_zero() {
        // Touching within round-off all along: no event, and the extremes read exactly 0.
        let mut c = config("", "");
        c.drive.force_set = 0.0;
        let sim = run(&c);
        assert!(sim.events.is_empty(), "{:?}", sim.events);
        assert_eq!(sim.stats.delta_min, 0.0);
    }

    #[test]
    fn delta_min_is_the_margin_once_pressed_not_the_gap_before_first_touch() {
        // The rolls start 1 mm apart (no equilibrium), the drive closes the gap and presses
        // 3 kN: the minimum reported is that under load, not the initial −1 mm gap.
        let mut c = config("", "");
        c.initial.equilibrium = false;
        let mut sim = Simulation::new(&c).unwrap();
        sim.state[1] = 1e-3; // x_cw: the contact roll 1 mm away
        sim.delta = -1e-3;
        sim.stats.first_touch = None;
        sim.stats.delta_min = -1e-3;
        sim.run(|_| true).unwrap();
        assert!(sim.stats.first_touch.is_some());
        // The roll strikes and bounces a little: the deepest of those bounces is the minimum.
        let deepest = sim.events.iter().map(|e| e.min_delta).fold(0.0, f64::min);
        assert!(sim.stats.delta_min > -0.5e-3, "{}", sim.stats.delta_min);
        assert!(sim.stats.delta_min <= deepest);
    }

    #[test]
    fn a_schedule_entry_acts_at_its_sample_late_in_a_winding() {
        // 5128.008875 s is sample 13 024 071 after 3500 s; as a float t = 3500 + k·T is
        // 5128.0088749999995, below the entry by more than 1e-9 of a sample.
        let c = config(
            r#", "schedule": [{"time": 5128.008875, "force_set": 4000.0}],
                 "record": {"windows": [[3500.0, 3500.001]]}"#,
            "",
        );
        let mut c = c;
        c.time.start = 3500.0;
        c.time.end = 5200.0;
        let mut sim = Simulation::new(&c).unwrap();
        let k = 13_024_071u64;
        sim.sample = k - 1;
        sim.t = sim.plant.t0 + sim.sample as f64 * 125e-6;
        sim.step_sample().unwrap();
        assert_eq!(sim.set_points.force_set, 3000.0, "not before its sample");
        sim.step_sample().unwrap();
        assert_eq!(sim.set_points.force_set, 4000.0, "at sample {k}");
        let sp = SetPoints::at(&c, sim.plant.t0 + k as f64 * 125e-6);
        assert_eq!(sp.force_set, 4000.0, "the set points in force agree");
    }

    #[test]
    fn the_recorded_film_stack_input_is_the_bump_at_the_sample_instant() {
        // The input recorded (and taken by the first RK4 stage) at each sample instant is the
        // bump of the roll angle there, also in the sample where a revolution starts.
        let (height, arc_length) = (5e-4, 0.05);
        let c = config(
            r#", "excitation": [{"kind": "film_stack", "height": 5e-4, "arc_length": 0.05}]"#,
            "",
        );
        let sim = run(&c);
        let w = &sim.plant.winding;
        let (t, u_s) = (column(&sim, "t"), column(&sim, "u_surface"));
        let mut worst = 0.0f64;
        for (&t, &u) in t.iter().zip(u_s) {
            let arc = w.angle(t).rem_euclid(2.0 * core::f64::consts::PI) * w.radius(t);
            let exact = if arc < arc_length {
                0.5 * height * (1.0 - (2.0 * core::f64::consts::PI * arc / arc_length).cos())
            } else {
                0.0
            };
            worst = worst.max((u - exact).abs());
        }
        assert!(u_s.iter().any(|&x| x > 0.0));
        assert!(worst < 1e-8 * height, "surface off by {worst} m");
    }

    /// An 80 kN pull on the contact roll for 50 ms, then an equal push (excitations).
    const FLING: &str = r#"{"kind": "step", "target": "contact_roll",
                               "amplitude": 80000.0, "start": 10.2, "stop": 10.25},
                              {"kind": "step", "target": "contact_roll",
                               "amplitude": -80000.0, "start": 10.25, "stop": 10.3}"#;

    #[test]
    fn a_drive_trip_is_recorded_and_a_schedule_entry_acknowledges_it() {
        // An 80 kN pull for 50 ms flings the contact roll away at ~2 m/s, past the velocity
        // limit of 1 m/s: the drives trip (force 0). An equal push stops it; the entry at
        // 10.6 s acknowledges, and the drives press again.
        let c = config(
            &format!(
                r#", "excitation": [{FLING}],
                     "schedule": [{{"time": 10.6, "acknowledge": true}}]"#
            ),
            r#", "velocity_limit": 1.0"#,
        );
        let sim = run(&c);
        let trip = sim.stats.drive_trip_time.expect("the drive tripped");
        assert!(trip > 10.2 && trip < 10.3, "{trip}");
        let (t, err) = (column(&sim, "t"), column(&sim, "drive_error"));
        let k = t.iter().position(|&x| x >= trip).unwrap();
        assert_eq!((err[k - 1], err[k]), (0.0, 1.0));
        let ack = t.iter().position(|&x| x >= 10.6 - 1e-9).unwrap();
        assert_eq!(
            (err[ack - 1], err[ack]),
            (1.0, 0.0),
            "acknowledged at 10.6 s"
        );
        assert!(err[ack..].iter().all(|&e| e == 0.0));
        let f_mot = column(&sim, "f_mot");
        assert!(f_mot[ack - 1].abs() < 1e-6, "no force while tripped");
        assert!(f_mot.last().unwrap().abs() > 1000.0, "pressing again");
    }

    #[test]
    fn the_steady_loop_gives_the_bits_of_the_general_sample() {
        // A growing roll pressed exactly, a sine on the contact roll, a set-point change
        // ramped, the fling (a bounce, a velocity trip, the force limited), its
        // acknowledgement and rows recorded in windows: the samples the dedicated loop takes
        // (in and out of it at every one of these) equal those of the general path bit for
        // bit, in AVX and plain; two identical drives with a current loop, one drive with an
        // ideal one.
        let drives = [
            r#", "count": 2, "peak_force": 2500.0, "continuous_force": 2400.0,
                "current_loop_bandwidth": 1000.0"#,
            r#", "count": 1, "peak_force": 5000.0, "continuous_force": 4800.0,
                "current_loop_bandwidth": 1e300"#,
        ];
        for (drive, avx) in drives.iter().flat_map(|d| [(d, false), (d, true)]) {
            let mut c = config(
                &format!(
                    r#", "excitation": [{FLING},
                        {{"kind": "sine", "target": "contact_roll", "amplitude": 1000.0,
                          "frequency": 10.0, "start": 10.0}}],
                     "schedule": [{{"time": 10.1, "force_set": 3300.0}},
                                  {{"time": 10.6, "acknowledge": true}}],
                     "record": {{"every": 7, "windows": [[10.0, 10.15], [10.5, 10.7]]}}"#
                ),
                &format!(
                    r#", "velocity_limit": 1.0, "force_ramp": 20000.0, "integral_time": 0.0
                        {drive}"#
                ),
            );
            c.winding.frozen = false;
            c.nip.radius = vec![0.15, 0.8];
            c.nip.stiffness = vec![8e6, 8.5e6];
            c.nip.damping = vec![5e3, 5.4e3];
            let [steady, general] = [true, false].map(|on| {
                let mut sim = Simulation::new(&c).unwrap();
                sim.exact.steady_loop = on;
                // Sample by sample (blocks of samples are another exact step: their own tests).
                sim.exact.blocks = false;
                sim.exact.avx &= avx;
                sim.run(|_| true).unwrap();
                sim
            });
            assert!(steady.exact.steady_samples > steady.n_samples / 4);
            assert_eq!(general.exact.steady_samples, 0);
            assert_eq!(steady.state, general.state);
            assert_eq!(steady.recorder.data, general.recorder.data);
            assert_eq!(steady.events, general.events);
            assert_eq!(
                format!("{:?}", steady.stats),
                format!("{:?}", general.stats)
            );
            assert_eq!(steady.last_outputs, general.last_outputs);
            assert_eq!(steady.machine(0), general.machine(0));
            assert_eq!(steady.exact.exact_samples, general.exact.exact_samples);
            // The largest thermal estimate (a split run's joins read it), tracked in both,
            // is the largest the drives had after any sample (stepped one at a time).
            assert_eq!(
                steady.thermal_ceiling.to_bits(),
                general.thermal_ceiling.to_bits()
            );
            let mut one_by_one = Simulation::new(&c).unwrap();
            let mut largest = 0.0f64;
            while one_by_one.sample < one_by_one.n_samples {
                one_by_one.step(1).unwrap();
                largest = largest.max(one_by_one.thermal_estimates());
            }
            assert_eq!(largest.to_bits(), general.thermal_ceiling.to_bits());
            // What the run went through.
            assert!(!steady.events.is_empty());
            assert!(steady.stats.drive_trip_time.is_some());
            assert!(steady.stats.force_limited_time > 0.0);
            assert!(steady.exact.exact_samples > steady.n_samples / 2);
        }
    }

    #[test]
    fn the_thermal_ceiling_is_the_largest_estimate_after_any_sample_in_and_out_of_the_steady_loop()
    {
        // Pressed with a sine from 1 s: the estimate (30 s) climbs above F² while the samples
        // go through the steady loop; a split run's joins read the ceiling.
        let c = config(
            r#", "excitation": [{"kind": "sine", "target": "contact_roll", "amplitude": 2000.0,
                                 "frequency": 10.0, "start": 1.0}],
                "record": {"every": 80}"#,
            r#", "continuous_force": 6000.0"#,
        );
        let [steady, general] = [true, false].map(|on| {
            let mut sim = Simulation::new(&c).unwrap();
            sim.exact.steady_loop = on;
            sim.run(|_| true).unwrap();
            sim
        });
        assert!(steady.exact.steady_samples > steady.n_samples / 2);
        let mut one_by_one = Simulation::new(&c).unwrap();
        one_by_one.exact.steady_loop = false;
        let mut largest = 0.0f64;
        while one_by_one.sample < one_by_one.n_samples {
            one_by_one.step(1).unwrap();
            largest = largest.max(one_by_one.thermal_estimates());
        }
        let start = Simulation::new(&c).unwrap().thermal_estimates();
        assert!(largest > start, "{largest} {start}");
        for sim in [&steady, &general] {
            assert_eq!(sim.thermal_ceiling.to_bits(), largest.to_bits());
        }
    }

    /// What a live caller does between two `step` calls, the `i`-th time (the twin, an FMU).
    fn change_from_outside(sim: &mut Simulation, i: usize) {
        match i {
            3 => sim.set_points.force_set = 3500.0,
            5 => sim.set_ramps(8000.0, 4000.0, 1e5, 1e5).unwrap(),
            8 => sim.set_points.damping_enabled = false,
            // Refused or not, alike in both.
            10 => _ = sim.command(DriveCommand::Retract),
            12 => _ = sim.command(DriveCommand::Approach),
            14 => sim.set_point_refresh = Some(true),
            15 | 16 | 18 => {
                if let Some(fresh) = sim.set_point_refresh.as_mut() {
                    *fresh = true;
                }
            }
            20 => sim.state[XCW] += 1e-4,
            22 => sim.set_points.damping_enabled = true,
            _ => {}
        }
    }

    #[test]
    fn stepping_in_spans_equals_stepping_sample_by_sample_with_changes_in_between() {
        // Spans run from one scheduled event to the next (schedule entries, commands,
        // recorded rows) within a `step`; stepped one sample per call instead, with set
        // points, ramps, commands, the watchdog's heartbeat and the state changed from
        // outside in between, everything is the same bits: state, rows, events, stats.
        let mut c = config(
            &format!(
                r#", "excitation": [{FLING},
                        {{"kind": "sine", "target": "contact_roll", "amplitude": 4000.0,
                          "frequency": 30.0, "start": 10.05, "stop": 10.15}}],
                     "schedule": [{{"time": 10.1, "force_set": 4000.0}},
                                  {{"time": 10.6, "acknowledge": true}},
                                  {{"time": 10.61, "damping_constant": 3000.0}}],
                     "command": [{{"time": 10.45, "command": "retract"}},
                                 {{"time": 10.52, "command": "approach"}}],
                     "record": {{"every": 7, "windows": [[10.0, 10.3], [10.4, 10.9]]}}"#
            ),
            r#", "velocity_limit": 1.0, "peak_force": 2500.0, "continuous_force": 2000.0,
                "force_ramp": 20000.0, "current_loop_bandwidth": 1000.0"#,
        );
        c.operation.watchdog_time = 0.02;
        let mut spans = Simulation::new(&c).unwrap();
        let mut samples = Simulation::new(&c).unwrap();
        let chunks = [1u64, 2, 37, 250, 5, 1000, 64, 333];
        let mut i = 0;
        while spans.sample < spans.n_samples {
            change_from_outside(&mut spans, i);
            change_from_outside(&mut samples, i);
            let n = chunks[i % chunks.len()].min(spans.n_samples - spans.sample);
            spans.step(n).unwrap();
            for _ in 0..n {
                samples.step(1).unwrap();
            }
            assert_eq!(spans.state, samples.state, "sample {}", spans.sample);
            i += 1;
        }
        assert!(i > 22, "every change made");
        spans.finish();
        samples.finish();
        assert_eq!(spans.recorder.data, samples.recorder.data);
        assert_eq!(spans.events, samples.events);
        assert_eq!(format!("{:?}", spans.stats), format!("{:?}", samples.stats));
        assert_eq!(spans.last_outputs, samples.last_outputs);
        assert_eq!(spans.machine(0), samples.machine(0));
        // What the run went through: a bounce, a trip, the force limited, a refused command
        // or none, the watchdog's fault, rows in both windows.
        assert!(!spans.events.is_empty());
        assert!(spans.stats.drive_trip_time.is_some());
        assert!(spans.stats.force_limited_time > 0.0);
        assert!(column(&spans, "t").iter().any(|&t| t > 10.4));
    }

    #[test]
    fn the_force_limited_time_is_the_count_of_limited_samples_times_the_sample_time() {
        let c = config(
            &format!(r#", "excitation": [{FLING}]"#),
            r#", "peak_force": 2500.0, "continuous_force": 2000.0"#,
        );
        let sim = run(&c);
        let limited = column(&sim, "limited")
            .iter()
            .filter(|&&x| x != 0.0)
            .count();
        assert!(limited > 100, "{limited}");
        assert_eq!(sim.stats.force_limited_time, limited as f64 * 125e-6);
        assert_eq!(sim.stats.n_samples, sim.n_samples);
    }

    #[test]
    fn a_diverging_run_stops_at_the_sample_it_diverged_with_the_state_before_it() {
        // Far above the stability limit of the sampled damping loop: the state grows until
        // an element leaves its range; the error names that sample's instant and the last
        // finite state, stepped in spans as sample by sample.
        let mut c = config(
            r#", "excitation": [{"kind": "impulse", "target": "slider", "impulse": 1.0,
                                 "start": 10.01, "duration": 1e-3}]"#,
            r#", "peak_force": 1e9, "continuous_force": 1e9"#,
        );
        c.drive.damping_constant = 5e7;
        let mut spans = Simulation::new(&c).unwrap();
        let err = spans.step(spans.n_samples).unwrap_err();
        let mut samples = Simulation::new(&c).unwrap();
        let (mut before, mut t);
        let failed = loop {
            (before, t) = (samples.state, samples.t);
            if let Err(e) = samples.step(1) {
                break e;
            }
        };
        let CoreError::NonFinite { time, state } = err else {
            panic!("{err}")
        };
        assert_eq!(time, t);
        assert_eq!(state, describe_state(&before, &samples.last_outputs));
        assert_eq!(
            format!("{failed}"),
            format!("{}", CoreError::NonFinite { time, state })
        );
        assert!(time > 10.0 && time < 11.0, "{time}");
        assert_eq!(
            spans.stats.n_samples,
            spans.sample - 1,
            "the failing one not counted"
        );
        assert_eq!(spans.stats.n_samples, samples.stats.n_samples);
    }

    #[test]
    fn a_run_diverging_in_the_steady_loop_stops_as_the_general_path_does() {
        // As above, the drives on their straight path (no I part, two of them): the error
        // names the same sample and last finite state with the dedicated loop as without it.
        let mut c = config(
            r#", "excitation": [{"kind": "impulse", "target": "slider", "impulse": 1.0,
                                 "start": 10.01, "duration": 1e-3}],
                 "record": {"every": 1000}"#,
            r#", "peak_force": 1e15, "continuous_force": 1e15, "integral_time": 0.0,
                "count": 2"#,
        );
        c.drive.damping_constant = 5e7;
        // No fault from the growing motion before the state leaves its bounds.
        c.operation.bounce_speed = f64::INFINITY;
        c.operation.encoder_jump_limit = f64::INFINITY;
        let [steady, general] = [true, false].map(|on| {
            let mut sim = Simulation::new(&c).unwrap();
            sim.exact.steady_loop = on;
            let err = sim.step(sim.n_samples).unwrap_err();
            (
                format!("{err}"),
                sim.exact.steady_samples,
                sim.stats.n_samples,
            )
        });
        assert!(steady.1 > 0, "the steady loop ran");
        assert_eq!((&steady.0, steady.2), (&general.0, general.2));
        assert!(steady.0.contains("x_cw"), "{}", steady.0);
    }

    #[test]
    fn the_divergence_bounds_catch_nan_inf_and_magnitudes_past_the_bounds_in_every_element() {
        let ok = [0.0; N_STATE];
        assert!(within_bounds::<N_STATE>(&ok) && within_bounds::<N_LINEAR>(&ok));
        for i in 0..N_STATE {
            let bound = if i < F1 {
                DIVERGENCE_MOTION
            } else {
                DIVERGENCE_FORCE
            };
            for (v, inside) in [
                (f64::NAN, false),
                (f64::INFINITY, false),
                (-f64::INFINITY, false),
                (bound, false),
                (-bound, false),
                (0.999 * bound, true),
                (-0.999 * bound, true),
            ] {
                let mut y = ok;
                y[i] = v;
                assert_eq!(within_bounds::<N_STATE>(&y), inside, "element {i} = {v}");
                // The linear motor's ten states: its drive states (0 there) are not looked at.
                assert_eq!(
                    within_bounds::<N_LINEAR>(&y),
                    inside || i >= N_LINEAR,
                    "element {i} = {v}"
                );
            }
        }
    }

    #[test]
    fn identical_drives_stepped_once_equal_drives_stepped_apart_bit_for_bit() {
        // Every controller element on: encoder quantisation, speed filter, suppression, I
        // part, force ramp (a set-point change), force limits (a 2.5 kN peak per drive under a
        // 40 kN push), computation delay and a velocity trip acknowledged later.
        let c = config(
            &format!(
                r#", "excitation": [{FLING},
                        {{"kind": "sine", "target": "contact_roll", "amplitude": 40000.0,
                          "frequency": 30.0, "start": 10.7, "stop": 10.8}}],
                     "schedule": [{{"time": 10.1, "force_set": 4000.0}},
                                  {{"time": 10.6, "acknowledge": true}}]"#
            ),
            r#", "velocity_limit": 1.0, "integral_time": 0.05, "peak_force": 2500.0,
                "continuous_force": 2000.0, "computation_delay": true,
                "encoder_resolution": 1e-6, "suppression_time_constant": 0.5,
                "force_ramp": 20000.0, "current_loop_bandwidth": 1000.0"#,
        );
        let mut shared = Simulation::new(&c).unwrap();
        assert!(shared.drives_identical);
        let mut apart = Simulation::new(&c).unwrap();
        apart.drives_identical = false;
        let (mut tripped, mut limited) = (false, false);
        while shared.sample < shared.n_samples {
            shared.step_sample().unwrap();
            apart.step_sample().unwrap();
            for i in 0..2 {
                // The whole state machine (its controller included).
                assert_eq!(
                    shared.machine(i),
                    &apart.drives[i],
                    "sample {}",
                    shared.sample
                );
                assert_eq!(apart.machine(i), &apart.drives[i]);
            }
            assert_eq!(shared.last_outputs, apart.last_outputs);
            assert_eq!(apart.drives[0], apart.drives[1]);
            assert_eq!(shared.state, apart.state);
            tripped |= apart.last_outputs[0].error != 0;
            limited |= apart.last_outputs[0].limited != 0;
        }
        assert!(tripped && limited, "trip {tripped}, limit {limited}");
        assert!(shared.stats.drive_trip_time.is_some());
        assert_eq!(shared.recorder.data, apart.recorder.data);
    }
}
