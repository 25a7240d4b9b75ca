//! The distributed model's stepping kernel (`model = "distributed"`): the reduced plant
//! (`plant`) integrated between controller samples, two drive controllers of the unchanged
//! `contactroll-control` code sampled with a zero-order hold, schedules at sample instants,
//! bounce events of the contact line located, the lumped columns (roll-centre values, `delta`
//! the smallest gap along the line), the open fraction and the decimated node data recorded.
//!
//! Drives (tending side y = 0, drive side y = width):
//! - independent: one controller per drive on its own encoder, each with half the force set
//!   point and half the damping constant (the paper's arrangement);
//! - coupled: a common-mode controller on the mean encoder position with the whole set point
//!   and damping constant, and a differential one on the half difference r (rocking) with
//!   `rocking_damping`, plus the parallel-keeping force `rocking_stiffness`·r; drive s gets
//!   common/2 ± differential/2.
//!
//! Per sample: the exact transition while the whole line is surely closed
//! (`closed_step`; with `time.stepper = "auto"`), else RK4 substeps with the crossings of the smallest gap through
//! −BOUNCE_TOLERANCE located between the substep ends (linear interpolation); a substep in
//! which an excitation's value jumps is split there (`rk4_sample`).

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use contactroll_control::{DriveController, DriveInputs, DriveOutputs, DriveParams};

use super::closed_step::{ClosedStep, MARGINS};
use super::config::Coupling;
use super::linalg::{symmetric_eigen, Square};
use super::plant::{dot, retreat_shape, Plant};
use crate::config::{Config, ScheduleEntry};
use crate::denormals::FlushToZero;
use crate::error::CoreError;
use crate::recorder::{Recorder, COLUMNS};
use crate::simulation::{
    drive_params, jump_margin, run_to_end, schedule_sample, BounceEvent, SampleStepped, SetPoints,
    Stats, BOUNCE_TOLERANCE,
};
use crate::stepper::substep_spans;

/// RK4 is stable on the imaginary axis up to |λ|h = 2√2; keep a margin (as the lumped one).
const RK4_STABILITY: f64 = 2.5;
/// Node data (nodes.parquet) every this many recorded rows at least, and at most this many
/// node values in all (rows × nodes).
const NODE_DECIMATION: usize = 8;
const MAX_NODE_VALUES: f64 = 4e6;
const DIVERGENCE_MOTION: f64 = 1e3;
const DIVERGENCE_FORCE: f64 = 1e9;

/// Decimated data per node: time, contact-roll and mill-roll displacement (from the initial
/// equilibrium, m) and line load (N/m), row-major rows × nodes.
#[derive(Clone, Debug, Default)]
pub struct NodeRecord {
    pub every: u64,
    pub t: Vec<f64>,
    pub contact_roll: Vec<f64>,
    pub mill_roll: Vec<f64>,
    pub line_load: Vec<f64>,
}

/// A rebuild of the reduced basis during the run: when, and the relative error (mass norm)
/// of the physical displacement and velocity projected onto the new basis.
#[derive(Clone, Copy, Debug)]
pub struct Rebuild {
    pub time: f64,
    pub displacement_error: f64,
    pub velocity_error: f64,
}

pub struct DistributedSimulation {
    pub plant: Plant,
    /// The config the plant is rebuilt from, its `basis_tolerance`, the rebuilds so far.
    config: Config,
    basis_tolerance: f64,
    pub rebuilds: Vec<Rebuild>,
    /// The recorded displacements at the start, physical (mill roll and contact roll at the
    /// middle, sliders, frames; each node of both rolls): the references of the recorded
    /// displacements, whatever basis holds the state.
    initial_centre: [f64; 4],
    initial_contact: Vec<f64>,
    initial_mill: Vec<f64>,
    pub coupling: Coupling,
    /// Independent: [tending, drive]; coupled: [common, differential].
    drives: Vec<DriveController>,
    pub last_outputs: [DriveOutputs; 2],
    rocking_stiffness: f64,
    rocking_damping: f64,
    peak_force: f64,
    pub set_points: SetPoints,
    pub state: Vec<f64>,
    pub t: f64,
    pub sample: u64,
    pub n_samples: u64,
    sample_time: f64,
    pub substeps: usize,
    schedule: Vec<(u64, ScheduleEntry)>,
    next_schedule: usize,
    pub stats: Stats,
    pub events: Vec<BounceEvent>,
    /// Per event, where along the width its deepest gap was (m).
    pub event_positions: Vec<f64>,
    open_event: Option<BounceEvent>,
    open_event_position: f64,
    delta: f64,
    loaded: bool,
    pub recorder: Recorder,
    /// The fraction of the line's width open (node widths with gap ≤ 0), per recorded row.
    pub open_fraction: Vec<f64>,
    pub nodes: NodeRecord,
    node_countdown: u64,
    /// Node data every this many recorded rows.
    node_rows: u64,
    pub exact: ClosedStep,
    /// `time.stepper = "auto"`: the exact transition while the line is surely closed.
    use_exact: bool,
    // Scratch buffers of the RK4 stages.
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    scratch: Vec<f64>,
    force: Vec<f64>,
    gaps: Vec<f64>,
    /// The line was surely closed at the last evaluation (at the state's instant).
    closed: bool,
    /// That evaluation (smallest gap, nip force, open width) while the state is unchanged.
    line_now: Option<[f64; 4]>,
}

fn controller(params: DriveParams) -> Result<DriveController, CoreError> {
    DriveController::new(params).map_err(|e| {
        CoreError::Config(format!(
            "drive controller {}: {} is outside the allowed range {}",
            e.name(),
            e.value(&params),
            e.allowed()
        ))
    })
}

/// The RK4 substeps the reduced plant needs: its largest eigenvalue with every node closed at
/// twice the film stiffness (the ElastoGap clamp closing fast), plus the damping's spread.
fn needed_substeps(plant: &Plant, sample_time: f64, asked: usize) -> usize {
    let r = plant.r;
    let mut k = plant.red.k.clone();
    let mut c_max: f64 = 0.0;
    for i in 0..plant.nodes {
        let g = &plant.gap[i * r..(i + 1) * r];
        for a in 0..r {
            for b in 0..r {
                k.a[a * r + b] += 2.0 * plant.node_stiffness[i] * g[a] * g[b];
            }
        }
    }
    for a in 0..r {
        let row: f64 = (0..r).map(|b| plant.red.c.at(a, b).abs()).sum();
        let film: f64 = (0..plant.nodes)
            .map(|i| 2.0 * plant.node_damping[i] * plant.gap[i * r + a].abs())
            .sum();
        c_max = c_max.max(row + film);
    }
    let (values, _) = symmetric_eigen(&Square { n: r, a: k.a });
    let omega = values.last().copied().unwrap_or(0.0).max(0.0).sqrt();
    let lambda = (omega + c_max).max(plant.current_loop_rate);
    asked.max((lambda * sample_time / RK4_STABILITY).ceil() as usize)
}

impl DistributedSimulation {
    pub fn new(c: &Config) -> Result<Self, CoreError> {
        if c.drive.count != 2 {
            return Err(CoreError::Config(format!(
                "drive.count: {} is outside the allowed range {{2}} for model = \
                 \"distributed\" (one drive at each end)",
                c.drive.count
            )));
        }
        if c.drive.kind != "linear_motor"
            || c.operation.initial_state != crate::operation::InitialState::Pressing
            || !c.command.is_empty()
        {
            // The beams carry two linear motors pressing from the start (their controllers);
            // conventional drives and the state machine are the lumped model's.
            return Err(CoreError::Config(
                "model: \"distributed\" runs two linear motors pressing from the start \
                 (drive.type = \"linear_motor\", operation.initial_state = \"pressing\", no \
                 commands)"
                    .into(),
            ));
        }
        let d = c.distributed.as_ref().ok_or_else(|| {
            CoreError::Config("distributed: missing (model = \"distributed\" needs it)".into())
        })?;
        let t0 = c.time.start;
        let set_points = SetPoints {
            force_set: c.drive.force_set,
            damping_constant: c.drive.damping_constant,
            damping_enabled: c.drive.damping_enabled,
        };
        let force0 = if c.initial.equilibrium {
            set_points.force_set.max(0.0)
        } else {
            0.0
        };
        let plant = Plant::new(c, force0)?;
        let r = plant.r;
        let n = plant.state_len();
        let mut state = vec![0.0; n];
        let q0 = plant.red.coordinates(&plant.winder.m, &plant.equilibrium);
        state[..r].copy_from_slice(&q0);
        // The contact-roll side retreats with the growing roll: the free assembly of contact
        // roll, shaft and sliders translates at dR/dt.
        let retreat = plant.winding.radius_rate(t0);
        let v: Vec<f64> = retreat_shape(&plant.winder)
            .iter()
            .map(|x| x * retreat)
            .collect();
        let v0 = plant.red.coordinates(&plant.winder.m, &v);
        state[r..2 * r].copy_from_slice(&v0);
        state[2 * r] = force0 / 2.0;
        state[2 * r + 1] = force0 / 2.0;

        let params = drive_params(c);
        let x_act = [dot(&plant.encoder[0], &q0), dot(&plant.encoder[1], &q0)];
        let drives = match d.drives {
            Coupling::Independent => {
                let mut out = Vec::new();
                for s in 0..2 {
                    let mut dc = controller(params)?;
                    dc.reset(x_act[s], retreat, force0 / 2.0);
                    out.push(dc);
                }
                out
            }
            Coupling::Coupled => {
                let common_params = DriveParams {
                    force_ramp: c.drive.force_ramp,
                    peak_force: 2.0 * c.drive.peak_force,
                    continuous_force: 2.0 * c.drive.continuous_force,
                    ..params
                };
                let mut common = controller(common_params)?;
                common.reset(0.5 * (x_act[0] + x_act[1]), retreat, force0);
                let mut differential = controller(params)?;
                differential.reset(0.5 * (x_act[0] - x_act[1]), 0.0, 0.0);
                vec![common, differential]
            }
        };
        let mut schedule: Vec<(u64, ScheduleEntry)> = c
            .schedule
            .iter()
            .map(|e| {
                let k = schedule_sample(e.time, t0, c.time.sample_time).max(0) as u64;
                (k, e.clone())
            })
            .collect();
        schedule.sort_by(|a, b| a.1.time.total_cmp(&b.1.time));
        let span = c.time.end - t0;
        let n_samples = (span / c.time.sample_time).round() as u64;
        let recorder = Recorder::new(&c.record, t0, c.time.sample_time, n_samples);
        let rows = (n_samples / c.record.every.max(1) as u64 + 1) as f64;
        let by_size = (rows * plant.nodes as f64 / MAX_NODE_VALUES).ceil() as u64;
        let node_rows = (NODE_DECIMATION as u64).max(by_size);
        let substeps = needed_substeps(&plant, c.time.sample_time, c.time.substeps);
        let exact = ClosedStep::new(&plant);
        let ne = plant.excitation_buffer();
        let initial_centre = core::array::from_fn(|k| dot(&plant.centre[k], &q0));
        let rows = |m: &[f64]| -> Vec<f64> { m.chunks(r).map(|row| dot(row, &q0)).collect() };
        let (initial_contact, initial_mill) = (rows(&plant.contact_rows), rows(&plant.mill_rows));
        let mut sim = DistributedSimulation {
            config: c.clone(),
            basis_tolerance: d.basis_tolerance,
            rebuilds: Vec::new(),
            initial_centre,
            initial_contact,
            initial_mill,
            coupling: d.drives,
            drives,
            last_outputs: [DriveOutputs::default(); 2],
            rocking_stiffness: d.rocking_stiffness,
            rocking_damping: d.rocking_damping,
            peak_force: c.drive.peak_force,
            set_points,
            state,
            t: t0,
            sample: 0,
            n_samples,
            sample_time: c.time.sample_time,
            substeps,
            schedule,
            next_schedule: 0,
            stats: Stats::default(),
            events: Vec::new(),
            event_positions: Vec::new(),
            open_event: None,
            open_event_position: f64::NAN,
            delta: 0.0,
            loaded: false,
            recorder,
            open_fraction: Vec::new(),
            nodes: NodeRecord {
                every: c.record.every.max(1) as u64 * node_rows,
                ..NodeRecord::default()
            },
            node_countdown: 0,
            node_rows,
            exact,
            use_exact: c.time.stepper == "auto",
            k: core::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            scratch: vec![0.0; ne],
            force: vec![0.0; r],
            gaps: vec![0.0; plant.nodes],
            closed: false,
            line_now: None,
            plant,
        };
        let line = sim.line(t0);
        sim.delta = line[0];
        sim.stats.delta_min = line[0];
        sim.stats.delta_max = line[0];
        // The line touches once every node presses: a start at exact touching (no preload)
        // closes the line over the load ramp, and a node that lags behind then is not a
        // bounce yet.
        if line[0] > BOUNCE_TOLERANCE {
            sim.stats.first_touch = Some(t0);
        }
        Ok(sim)
    }

    /// The line now (t, the state): smallest gap, nip force, open width, where the smallest
    /// gap is; remembers whether it
    /// is surely closed (the exact stepper's condition at the next sample's start).
    fn line(&mut self, t: f64) -> [f64; 4] {
        let (line, closed) =
            self.plant
                .line(t, &self.state, &mut self.scratch, &mut self.gaps, MARGINS);
        self.closed = closed;
        line
    }

    /// Drive controller `i` (independent: tending, drive; coupled: common, differential).
    pub fn drive(&self, i: usize) -> &DriveController {
        &self.drives[i]
    }

    fn apply_schedule(&mut self) {
        while let Some((k, e)) = self.schedule.get(self.next_schedule) {
            if *k > self.sample {
                break;
            }
            self.set_points.apply(e);
            if e.acknowledge == Some(true) {
                for d in &mut self.drives {
                    d.acknowledge();
                }
            }
            self.next_schedule += 1;
        }
    }

    /// The controllers of one sample: the force commands of the two drives.
    fn control(&mut self) -> [f64; 2] {
        let r = self.plant.r;
        let q = &self.state[..r];
        let x = [
            dot(&self.plant.encoder[0], q),
            dot(&self.plant.encoder[1], q),
        ];
        let sp = self.set_points;
        let enabled = sp.damping_enabled as u8;
        match self.coupling {
            Coupling::Independent => {
                let mut c = [0.0; 2];
                for s in 0..2 {
                    let out = self.drives[s].step(&DriveInputs {
                        position: x[s],
                        force_set: 0.5 * sp.force_set,
                        damping_constant: 0.5 * sp.damping_constant,
                        damping_enabled: enabled,
                    });
                    c[s] = out.force_command;
                    self.last_outputs[s] = out;
                }
                c
            }
            Coupling::Coupled => {
                let common = self.drives[0].step(&DriveInputs {
                    position: 0.5 * (x[0] + x[1]),
                    force_set: sp.force_set,
                    damping_constant: sp.damping_constant,
                    damping_enabled: enabled,
                });
                let rocking = 0.5 * (x[0] - x[1]);
                let differential = self.drives[1].step(&DriveInputs {
                    position: rocking,
                    force_set: 0.0,
                    damping_constant: self.rocking_damping,
                    damping_enabled: enabled,
                });
                self.last_outputs = [common, differential];
                let f_r = differential.force_command + self.rocking_stiffness * rocking;
                let limit = self.peak_force;
                [
                    (0.5 * common.force_command + 0.5 * f_r).clamp(-limit, limit),
                    (0.5 * common.force_command - 0.5 * f_r).clamp(-limit, limit),
                ]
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
                self.event_positions.push(self.open_event_position);
            }
        } else if self.stats.first_touch.is_some() && self.open_event.is_none() {
            self.open_event = Some(BounceEvent::opening(time));
            // Not the last bounce's: `piece_end` sets it from the deepest gap on.
            self.open_event_position = f64::NAN;
        }
    }

    fn track_delta(&mut self, delta: f64) {
        self.stats.delta_min = self.stats.delta_min.min(delta);
        self.stats.delta_max = self.stats.delta_max.max(delta);
        if let Some(ev) = &mut self.open_event {
            ev.min_delta = ev.min_delta.min(delta);
        }
    }

    fn check_loaded(&mut self) {
        let target = match self.coupling {
            Coupling::Independent => 0.5 * self.set_points.force_set,
            Coupling::Coupled => self.set_points.force_set,
        };
        let o = &self.last_outputs[0];
        let reached = (o.force_set_ramped - target).abs() <= 1e-9 * target.abs().max(1.0);
        if reached && self.stats.first_touch.is_some() {
            self.loaded = true;
            self.stats.delta_min = self.delta;
            self.stats.delta_max = self.delta;
        }
    }

    /// One RK4 step of the plant from t over h, its first stage evaluated at `t_first`: t,
    /// or just past a jump that t lies just before (`simulation::jump_margin`), so that every stage sees
    /// the value after it.
    fn rk4(&mut self, t: f64, h: f64, t_first: f64) {
        let n = self.state.len();
        let [k1, k2, k3, k4] = &mut self.k;
        let p = &self.plant;
        p.rhs(t_first, &self.state, k1, &mut self.scratch, &mut self.force);
        for i in 0..n {
            self.tmp[i] = self.state[i] + 0.5 * h * k1[i];
        }
        p.rhs(
            t + 0.5 * h,
            &self.tmp,
            k2,
            &mut self.scratch,
            &mut self.force,
        );
        for i in 0..n {
            self.tmp[i] = self.state[i] + 0.5 * h * k2[i];
        }
        p.rhs(
            t + 0.5 * h,
            &self.tmp,
            k3,
            &mut self.scratch,
            &mut self.force,
        );
        for i in 0..n {
            self.tmp[i] = self.state[i] + h * k3[i];
        }
        p.rhs(t + h, &self.tmp, k4, &mut self.scratch, &mut self.force);
        for i in 0..n {
            self.state[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }

    /// The plant over the sample by RK4 substeps. A jump of an excitation's value inside a
    /// substep (`Plant::jump_within`: a step's start or stop, a pulse's end, a rectangle's
    /// switching, a sine starting at a non-zero value) splits it there, as the lumped
    /// `Simulation::rk4_sample` does: RK4 goes up to `jump_margin` before the jump with the
    /// value before, and on from there with its first stage evaluated `jump_margin` past the
    /// jump, so that no stage straddles it (integrated across, a substep is first order in
    /// the jump) and the pieces cover the substep exactly. The line is taken at each piece's
    /// end and just past each jump: a jump of the surface that carries the smallest gap
    /// across the contact level is a crossing at the jump.
    fn rk4_sample(&mut self, t_start: f64, t_next: f64) {
        let h = self.sample_time / self.substeps as f64;
        for (t, t_end) in substep_spans(t_start, t_next, h, self.substeps) {
            // Jumps are searched in (from, t_end], the step goes on from t (its first stage
            // at t_first).
            let (mut t, mut from, mut t_first) = (t, t, t);
            while let Some(jump) = self.plant.jump_within(from, t_end) {
                let margin = jump_margin(jump, self.sample_time);
                let before = jump - margin;
                if before > t {
                    self.rk4(t, before - t, t_first);
                    let line = self.line(before);
                    self.piece_end(t, before, line);
                    t = before;
                }
                t_first = jump + margin;
                let line = self.line(t_first);
                self.piece_end(jump, jump, line);
                from = jump;
            }
            self.rk4(t, t_end - t, t_first);
            let line = self.line(t_end);
            self.piece_end(t, t_end, line);
        }
    }

    /// The line at the end `t_end` of a piece of RK4 from t (t = t_end: just past a jump
    /// there): a crossing of the smallest gap through −BOUNCE_TOLERANCE since the last one
    /// located linearly in between, the smallest gap tracked.
    fn piece_end(&mut self, t: f64, t_end: f64, line: [f64; 4]) {
        let g = line[0];
        let level = -BOUNCE_TOLERANCE;
        let (a, b) = (self.delta - level, g - level);
        if (a >= 0.0) != (b >= 0.0) {
            // Linear between the piece's ends: where the smallest gap crosses.
            let time = t + (t_end - t) * (a / (a - b)).clamp(0.0, 1.0);
            self.track_delta(level);
            self.on_crossing(time, b >= 0.0);
        }
        // The open bounce's deepest gap so far and where it is (the piece it opened in
        // too: a bounce deepest there has that position).
        if self.open_event.is_some_and(|ev| g < ev.min_delta) {
            self.open_event_position = line[3];
        }
        self.delta = g;
        self.track_delta(g);
        if self.stats.first_touch.is_none() && g > BOUNCE_TOLERANCE {
            self.stats.first_touch = Some(t_end);
        }
    }

    /// Rebuild the reduced model for the winder now (modes and static corrections of the
    /// wound roll's present mass and film stiffness, the static equilibrium under the
    /// pressing force), carrying the physical state across: the DOF displacements u = Ψ·q and
    /// velocities projected onto the new, M-orthonormal basis, q' = Ψ'ᵀ·M·u.
    fn rebuild(&mut self) -> Result<(), CoreError> {
        let old = &self.plant;
        let r = old.r;
        let (u, v) = (
            old.red.expand(&self.state[..r]),
            old.red.expand(&self.state[r..2 * r]),
        );
        let force = self.set_points.force_set.max(0.0);
        let plant = Plant::built_at(&self.config, self.t, force, Some(old))?;
        let m = &plant.winder.m;
        let q = plant.red.coordinates(m, &u);
        let qv = plant.red.coordinates(m, &v);
        // Relative M-norm of what the new basis misses.
        let missed = |x: &[f64], q: &[f64]| {
            let e: Vec<f64> = x
                .iter()
                .zip(plant.red.expand(q))
                .map(|(a, b)| a - b)
                .collect();
            let norm = |y: &[f64]| dot(y, &m.mul_vec(y)).max(0.0).sqrt();
            norm(&e) / norm(x).max(f64::MIN_POSITIVE)
        };
        self.rebuilds.push(Rebuild {
            time: self.t,
            displacement_error: missed(&u, &q),
            velocity_error: missed(&v, &qv),
        });
        let forces = [self.state[2 * r], self.state[2 * r + 1]];
        let r = plant.r;
        let n = plant.state_len();
        self.state = [q, qv, forces.to_vec()].concat();
        self.k = core::array::from_fn(|_| vec![0.0; n]);
        self.tmp = vec![0.0; n];
        self.force = vec![0.0; r];
        self.substeps = needed_substeps(&plant, self.sample_time, self.config.time.substeps);
        let exact_samples = self.exact.exact_samples;
        self.exact = ClosedStep::new(&plant);
        self.exact.exact_samples = exact_samples;
        self.plant = plant;
        // The line in the new basis (the exact step's condition at this sample's start).
        self.line(self.t);
        Ok(())
    }

    /// One controller sample: schedule, controllers, record, then the plant over the sample.
    pub fn step_sample(&mut self) -> Result<(), CoreError> {
        self.apply_schedule();
        self.plant.on_sample(self.t, self.sample);
        if self.basis_tolerance > 0.0 && self.plant.basis_drift() > self.basis_tolerance {
            self.rebuild()?;
        }
        let commands = self.control();
        self.plant.force_command = commands;
        let r = self.plant.r;
        if self.plant.current_loop_rate == 0.0 {
            self.state[2 * r] = commands[0];
            self.state[2 * r + 1] = commands[1];
        }
        if self.last_outputs.iter().any(|o| o.error != 0) && self.stats.drive_trip_time.is_none() {
            self.stats.drive_trip_time = Some(self.t);
        }
        if !self.loaded {
            self.check_loaded();
        }
        if self.last_outputs.iter().any(|o| o.limited != 0) {
            self.stats.force_limited_time += self.sample_time;
        }
        if self.recorder.wants(self.sample) {
            self.record();
        }
        let t_start = self.t;
        let before_q = self.state[..r].iter().map(|x| x * x).sum::<f64>().sqrt();
        let before_f = [self.state[2 * r], self.state[2 * r + 1]];
        let t_next = self.plant.t0 + (self.sample + 1) as f64 * self.sample_time;
        let exact = self.exact.step(
            &self.plant,
            t_start,
            t_next,
            &mut self.state,
            self.closed && self.use_exact,
            &mut self.gaps,
        );
        self.line_now = None;
        if let Some(line) = exact {
            // Closed at both ends: no crossing to locate.
            self.delta = line[0];
            self.line_now = Some(line);
            self.track_delta(self.delta);
        } else {
            self.rk4_sample(t_start, t_next);
            self.line_now = None;
        }
        self.sample += 1;
        self.t = self.plant.t0 + self.sample as f64 * self.sample_time;
        let motion_ok = self.state[..2 * r]
            .iter()
            .fold(true, |ok, v| ok & (v.abs() < DIVERGENCE_MOTION));
        let force_ok = self.state[2 * r..]
            .iter()
            .fold(true, |ok, v| ok & (v.abs() < DIVERGENCE_FORCE));
        if !(motion_ok & force_ok) {
            return Err(CoreError::NonFinite {
                time: t_start,
                state: format!(
                    "|q| = {before_q:.4e}, drive forces = [{:.4e}, {:.4e}] N (a growing \
                     oscillation: is a damping constant above the stability limit?)",
                    before_f[0], before_f[1]
                ),
            });
        }
        self.stats.n_samples = self.sample;
        Ok(())
    }

    fn record(&mut self) {
        let t = self.t;
        let ne = self.plant.excitations.len();
        // The line at the end of the last sample holds (the gaps do not depend on the
        // refresh); the nip force takes the refreshed film stiffness only from the next one.
        let line = match self.line_now {
            Some(line) => line,
            None => self.line(t),
        };
        let (surface, _) = self.plant.excitation(t, &mut self.scratch);
        let f_exc: f64 = (0..ne)
            .filter(|&j| self.plant.excitation_columns[j].is_some())
            .map(|j| self.scratch[j])
            .sum();
        let p = &self.plant;
        let r = p.r;
        let y = &self.state;
        let at = |row: &[f64], from: usize| dot(row, &y[from..from + r]);
        let x: [f64; 4] = core::array::from_fn(|k| at(&p.centre[k], 0) - self.initial_centre[k]);
        let v: [f64; 4] = core::array::from_fn(|k| at(&p.centre[k], r));
        let outs = &self.last_outputs;
        let (f_d, f_set) = match self.coupling {
            Coupling::Independent => (
                outs[0].damping_force + outs[1].damping_force,
                outs[0].force_set_ramped + outs[1].force_set_ramped,
            ),
            Coupling::Coupled => (outs[0].damping_force, outs[0].force_set_ramped),
        };
        let error = outs.iter().any(|o| o.error != 0) as u8 as f64;
        let row: [f64; COLUMNS.len()] = [
            t,
            x[0],
            x[1],
            x[2],
            x[3],
            v[0],
            v[1],
            v[2],
            v[3],
            line[0],
            line[1],
            y[2 * r] + y[2 * r + 1],
            f_d,
            f_exc,
            f_set,
            surface,
            p.winding.radius(t),
            outs[0].speed_act,
            outs[0].diff_speed,
            outs.iter().any(|o| o.limited != 0) as u8 as f64,
            error,
            // No play, no cylinder: the linear motors' force is the link force.
            0.0,
            0.0,
            0.0,
            y[2 * r] + y[2 * r + 1],
            // The controllers press from the start; their error state is the state
            // machine's controller fault (crates/control DriveState / Fault codes).
            if error != 0.0 { 6.0 } else { 3.0 },
            if error != 0.0 { 7.0 } else { 0.0 },
        ];
        self.recorder.push(&row);
        self.open_fraction.push(line[2] / p.width);
        let due = self.node_countdown == 0;
        self.node_countdown = if due {
            self.node_rows - 1
        } else {
            self.node_countdown - 1
        };
        if due {
            self.nodes.t.push(t);
            for i in 0..p.nodes {
                let (c, m) = (
                    &p.contact_rows[i * r..(i + 1) * r],
                    &p.mill_rows[i * r..(i + 1) * r],
                );
                self.nodes
                    .contact_roll
                    .push(dot(c, &y[..r]) - self.initial_contact[i]);
                self.nodes
                    .mill_roll
                    .push(dot(m, &y[..r]) - self.initial_mill[i]);
                let (k, w) = (p.node_stiffness[i], p.winder.node_width[i]);
                self.nodes.line_load.push(k * self.gaps[i].max(0.0) / w);
            }
        }
    }

    /// Run to the end; `progress(fraction)` about 100 times, false aborts.
    pub fn run(&mut self, progress: impl FnMut(f64) -> bool) -> Result<(), CoreError> {
        run_to_end(self, progress)
    }

    /// Step `n` controller samples with subnormals flushed to zero.
    pub fn step(&mut self, n: u64) -> Result<(), CoreError> {
        let _ftz = FlushToZero::enable();
        for _ in 0..n {
            self.step_sample()?;
        }
        Ok(())
    }

    /// Close an open bounce event at the end of the run; extremes of delta within round-off
    /// of touching read 0.
    pub fn finish(&mut self) {
        if let Some(ev) = self.open_event.take().and_then(|ev| ev.ended(self.t, true)) {
            self.events.push(ev);
            self.event_positions.push(self.open_event_position);
        }
        self.stats.round_touching_extremes();
    }
}

impl SampleStepped for DistributedSimulation {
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
        DistributedSimulation::finish(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributed::dynamics_tests::rolls;
    use crate::distributed::tests::config;

    /// A bounce's position is where along the width its gap was deepest, also when that is at
    /// the end of the piece of RK4 it opened in (the line then read only deeper gaps after
    /// the opening: none, NaN, or the last bounce's position). The line's ends as
    /// `piece_end` reads them: (smallest gap m, …, its position m).
    #[test]
    fn a_bounce_deepest_where_it_opens_has_the_position_of_that_gap() {
        let c = config(&rolls(1.0, r#", "nodes": 11"#));
        let mut sim = DistributedSimulation::new(&c).unwrap();
        // Touching; a bounce deepest after it opened (at 3 m); one deepest where it opened
        // (at 7 m); one deepest where it opened (at 1 m) after a bounce elsewhere.
        let pieces = [
            (1e-4, 5.0),
            (-1e-3, 2.0),
            (-2e-3, 3.0),
            (1e-4, 5.0),
            (-2e-3, 7.0),
            (-1e-3, 8.0),
            (1e-4, 5.0),
            (-3e-3, 1.0),
            (1e-4, 5.0),
        ];
        for (i, (gap, position)) in pieces.into_iter().enumerate() {
            let t = 100.0 + i as f64 * 1e-5;
            sim.piece_end(t, t + 1e-5, [gap, 0.0, 0.0, position]);
        }
        assert_eq!(sim.events.len(), 3, "{:?}", sim.events);
        assert_eq!(sim.event_positions, vec![3.0, 7.0, 1.0]);
        let depths: Vec<f64> = sim.events.iter().map(|e| e.min_delta).collect();
        assert_eq!(depths, vec![-2e-3, -2e-3, -3e-3]);
    }
}
