//! One stepping kernel: the plant integrated between controller samples, the drive
//! controllers sampled with a zero-order hold, schedules applied at sample instants, bounce
//! events located, the recorder fed. Batch runs, the twin and an FMU all call `step_sample`.

use contactroll_control::{DriveController, DriveInputs, DriveOutputs, DriveParams};

use crate::config::{Config, ScheduleEntry};
use crate::contact::nip_force;
use crate::denormals::FlushToZero;
use crate::error::CoreError;
use crate::exact::ExactStepper;
use crate::lumped::{ExcitationValues, Lumped, State, F1, N_STATE, XP, XS};
use crate::recorder::{Recorder, COLUMNS};
use crate::stepper::{step_located, System};

/// Below this penetration (m) a lift-off counts as bouncing; above it is touching within
/// round-off (1 pm, far below encoder resolution and film roughness).
pub const BOUNCE_TOLERANCE: f64 = 1e-12;

/// Magnitudes past which a state counts as diverged: displacements and speeds of 1 km and
/// 1 km/s, drive forces of 1 GN (no winder gets near; NaN fails the comparison too).
const DIVERGENCE_MOTION: f64 = 1e3;
const DIVERGENCE_FORCE: f64 = 1e9;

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

#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub delta_min: f64,
    pub delta_max: f64,
    pub first_touch: Option<f64>,
    pub n_samples: u64,
    pub force_limited_time: f64,
}

/// Set points an operator (or the schedule) may change while running.
#[derive(Clone, Copy, Debug)]
pub struct SetPoints {
    pub force_set: f64,
    pub damping_constant: f64,
    pub damping_enabled: bool,
}

pub struct Simulation {
    pub plant: Lumped,
    pub drives: Vec<DriveController>,
    pub set_points: SetPoints,
    pub state: State,
    pub equilibrium_state: State,
    pub t: f64,
    pub sample: u64,
    pub n_samples: u64,
    sample_time: f64,
    substeps: usize,
    schedule: Vec<ScheduleEntry>,
    next_schedule: usize,
    pub last_outputs: Vec<DriveOutputs>,
    pub stats: Stats,
    pub events: Vec<BounceEvent>,
    open_event: Option<BounceEvent>,
    delta: f64,
    /// Excitation at the end of the last sample, i.e. at the next sample instant.
    input_at_sample: Option<ExcitationValues>,
    pub recorder: Recorder,
    /// The exact in-contact stepper (`time.stepper = "auto"`); RK4 takes every other sample.
    pub exact: ExactStepper,
}

fn drive_params(c: &Config) -> DriveParams {
    let d = &c.drive;
    let count = d.count as f64;
    DriveParams {
        sample_time: c.time.sample_time,
        encoder_resolution: d.encoder_resolution,
        speed_filter_time_constant: d.speed_filter_time_constant,
        suppression_time_constant: d.suppression_time_constant,
        integral_time: d.integral_time,
        force_ramp: d.force_ramp / count,
        peak_force: d.peak_force,
        continuous_force: d.continuous_force,
        thermal_time_constant: d.thermal_time_constant,
        standstill_derating: d.standstill_derating,
        standstill_speed: d.standstill_speed,
        velocity_limit: d.velocity_limit,
        computation_delay: d.computation_delay as u8,
    }
}

/// The last finite state, named, for the error message of a diverging run.
fn describe_state(y: &State, outputs: &[DriveOutputs]) -> String {
    const NAMES: [&str; N_STATE] = [
        "x_w", "x_cw", "x_s", "x_p", "v_w", "v_cw", "v_s", "v_p", "f_1", "f_2",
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
        let mut schedule = c.schedule.clone();
        schedule.sort_by(|a, b| a.time.total_cmp(&b.time));
        let set_points = SetPoints {
            force_set: c.drive.force_set,
            damping_constant: c.drive.damping_constant,
            damping_enabled: c.drive.damping_enabled,
        };
        let state = if c.initial.equilibrium {
            plant.equilibrium(set_points.force_set)
        } else {
            [0.0; N_STATE]
        };
        let params = drive_params(c);
        let count = c.drive.count;
        let x_act = state[XS] - state[XP];
        let retreat = plant.winding.radius_rate(t0);
        let drives = (0..count)
            .map(|_| {
                let mut d = DriveController::new(params);
                d.reset(x_act, retreat, set_points.force_set / count as f64);
                d
            })
            .collect::<Vec<_>>();
        let span = c.time.end - t0;
        let n_samples = (span / c.time.sample_time).round() as u64;
        let mut plant = plant;
        plant.force_command = [state[F1], state[F1 + 1]];
        let delta = plant.event(t0, &state, &plant.input(t0));
        let recorder = Recorder::new(&c.record, t0, c.time.sample_time, n_samples);
        let exact = ExactStepper::new(c, &plant);
        let first_touch = if delta >= -BOUNCE_TOLERANCE {
            Some(t0)
        } else {
            None
        };
        Ok(Simulation {
            plant,
            drives,
            set_points,
            state,
            equilibrium_state: state,
            t: t0,
            sample: 0,
            n_samples,
            sample_time: c.time.sample_time,
            substeps: c.time.substeps,
            schedule,
            next_schedule: 0,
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
            input_at_sample: None,
            recorder,
            exact,
        })
    }

    fn apply_schedule(&mut self) {
        while let Some(e) = self.schedule.get(self.next_schedule) {
            if e.time > self.t + 1e-9 * self.sample_time {
                break;
            }
            if let Some(f) = e.force_set {
                self.set_points.force_set = f;
            }
            if let Some(b) = e.damping_constant {
                self.set_points.damping_constant = b;
            }
            if let Some(on) = e.damping_enabled {
                self.set_points.damping_enabled = on;
            }
            self.next_schedule += 1;
        }
    }

    fn on_crossing(&mut self, time: f64, rising: bool) {
        if rising {
            if self.stats.first_touch.is_none() {
                self.stats.first_touch = Some(time);
            }
            if let Some(mut ev) = self.open_event.take() {
                ev.t_end = time;
                ev.open = false;
                if ev.min_delta < -BOUNCE_TOLERANCE {
                    self.events.push(ev);
                }
            }
        } else if self.stats.first_touch.is_some() && self.open_event.is_none() {
            self.open_event = Some(BounceEvent {
                t_start: time,
                t_end: f64::NAN,
                min_delta: 0.0,
                open: true,
            });
        }
    }

    fn track_delta(&mut self, delta: f64) {
        self.stats.delta_min = self.stats.delta_min.min(delta);
        self.stats.delta_max = self.stats.delta_max.max(delta);
        if let Some(ev) = &mut self.open_event {
            ev.min_delta = ev.min_delta.min(delta);
        }
    }

    /// One controller sample: schedule, controllers, record, then integrate the plant over
    /// the sample with the commands held.
    pub fn step_sample(&mut self) -> Result<(), CoreError> {
        self.apply_schedule();
        self.plant.on_sample(self.t);
        let count = self.drives.len();
        let x_act = self.state[XS] - self.state[XP];
        let inputs = DriveInputs {
            position: x_act,
            force_set: self.set_points.force_set / count as f64,
            damping_constant: self.set_points.damping_constant / count as f64,
            damping_enabled: self.set_points.damping_enabled as u8,
        };
        for i in 0..count {
            let out = self.drives[i].step(&inputs);
            self.plant.force_command[i] = out.force_command;
            self.last_outputs[i] = out;
        }
        if self.plant.ideal_current_loop() {
            for i in 0..count {
                self.state[F1 + i] = self.plant.force_command[i];
            }
        }
        if self.last_outputs.iter().any(|o| o.limited != 0) {
            self.stats.force_limited_time += self.sample_time;
        }
        // The excitation at the sample instant: the last substep of the previous sample ended
        // here (up to the round-off of t), so its input is reused.
        let u_start = match self.input_at_sample.take() {
            Some(u) => u,
            None => self.plant.input(self.t),
        };
        if self.recorder.wants(self.sample) {
            self.record(&u_start);
        }

        let h = self.sample_time / self.substeps as f64;
        let t_start = self.t;
        let before = self.state;
        let mut u = u_start;
        // The last substep ends exactly on the next sample instant (no drift over hours).
        let t_next = self.plant.t0 + (self.sample + 1) as f64 * self.sample_time;
        if self
            .exact
            .step(&self.plant, t_start, t_next, &mut self.state)
        {
            // The nip stayed closed over the whole sample: no crossing to locate.
            u = self.plant.input(t_next);
            self.delta = self.plant.event(t_next, &self.state, &u);
            self.track_delta(self.delta);
        } else {
            for s in 0..self.substeps {
                let t = t_start + s as f64 * h;
                let t_end = if s + 1 == self.substeps {
                    t_next
                } else {
                    t_start + (s + 1) as f64 * h
                };
                let (y, g, u1, crossing) =
                    step_located(&self.plant, t, &self.state, self.delta, &u, t_end);
                u = u1;
                if let Some(c) = crossing {
                    self.track_delta(0.0);
                    self.on_crossing(c.time, c.rising);
                }
                self.state = y;
                self.delta = g;
                self.track_delta(g);
            }
        }
        self.input_at_sample = Some(u);
        self.sample += 1;
        // Recompute t from the sample count so hours of winding carry no drift.
        self.t = self.plant.t0 + self.sample as f64 * self.sample_time;
        // NaN/inf, or a state no winder reaches (a diverging loop): stop with the last finite
        // state instead of integrating to 1e300.
        let motion_ok = self.state[..F1].iter().all(|v| v.abs() < DIVERGENCE_MOTION);
        let force_ok = self.state[F1..].iter().all(|v| v.abs() < DIVERGENCE_FORCE);
        if !(motion_ok && force_ok) {
            return Err(CoreError::NonFinite {
                time: t_start,
                state: describe_state(&before, &self.last_outputs),
            });
        }
        self.stats.n_samples = self.sample;
        Ok(())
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
        ];
        self.recorder.push(&row);
    }

    /// Run to the end. `progress(fraction)` is called about 100 times; returning false aborts.
    pub fn run(&mut self, mut progress: impl FnMut(f64) -> bool) -> Result<(), CoreError> {
        let chunk = (self.n_samples / 100).max(1);
        // Report in chunks: a countdown, not a 64-bit division per sample.
        while self.sample < self.n_samples {
            let until = (self.sample + chunk).min(self.n_samples);
            {
                let _ftz = FlushToZero::enable();
                while self.sample < until {
                    self.step_sample()?;
                }
            }
            if !progress(self.sample as f64 / self.n_samples as f64) {
                return Err(CoreError::Config("interrupted".into()));
            }
        }
        self.finish();
        Ok(())
    }

    /// Close an open bounce event at the end of the run.
    pub fn finish(&mut self) {
        if let Some(mut ev) = self.open_event.take() {
            if ev.min_delta < -BOUNCE_TOLERANCE {
                ev.t_end = self.t;
                self.events.push(ev);
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::recorder::COLUMNS;

    /// A small winder (frozen unless `growing`), pressing 3 kN from the start; `extra` is
    /// spliced into the top level of the JSON (excitation, schedule, record).
    fn config(extra: &str, drive: &str) -> Config {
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

    pub(crate) fn column<'a>(sim: &'a Simulation, name: &str) -> &'a [f64] {
        let i = COLUMNS.iter().position(|c| *c == name).unwrap();
        &sim.recorder.data[i]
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
}
