//! A long lumped batch run split in time over the cores (`time.threads`), equal to the
//! sequential run to round-off, checked at every join (docs/design.md, "Split runs").
//!
//! The winder is dissipative: the contact-roll dynamics and the drives' filters forget
//! their initial condition within seconds to minutes, while everything slow (the roll
//! radius, the nip tables, the excitation phases, the set points) is a known function of
//! time. So the samples [0, N) are cut at joins k_1 < … < k_{P−1}: segment 0 is the ordinary
//! run to k_1; segment i ≥ 1 starts a warm-up W before its join, at s_i = k_i − W, from the
//! scenario's own initial condition there (`Simulation::starting_at`, in the global frame:
//! the same sample instants, positions from the same reference), and by k_i its state has
//! converged onto the sequential run's. That is checked, never assumed: in order i = 1 …
//! P−1 the state segment i had at k_i is compared with the accepted run's state at k_i
//! (`Simulation::join_difference`: every discrete part equal, every continuous one within
//! `JOIN_TOLERANCE` of its scale). Accepted, segment i's results from k_i on are appended;
//! refused, the accepted run goes on itself from k_i over segment i's samples, so a refused
//! join costs time, never correctness (the result is then the sequential run bit for bit).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use crate::config::{Config, ExcitationConfig};
use crate::error::CoreError;
use crate::operation::InitialState;
use crate::simulation::Simulation;

/// A continuous state at a join is accepted within this fraction of its scale (measured on
/// the two-hour paper winding: the plant converges to 1e-14 of its scale, round-off of the
/// global frame, within 20 s; docs/benchmarks.md).
pub const JOIN_TOLERANCE: f64 = 1e-12;
/// Warm-up of the plant (s): the paper winder's contact dynamics reach round-off within
/// 20 s (docs/benchmarks.md); three times that.
pub const PLANT_WARM_UP: f64 = 60.0;
/// Time constants of a drive's filter in the warm-up: e^{−28} = 7e-13 of an initial error
/// of its own size. The thermal estimate (30 s by default) sets no warm-up: it feeds
/// nothing but the comparison with the continuous limit, so a join leaves it out wherever
/// the later run's estimate stays below that limit by more than the two runs' difference
/// (`DriveController::join_difference`), and compares it (refusing the join) only where
/// the estimate can reach the limit.
const FILTER_TIME_CONSTANTS: f64 = 28.0;
/// After its warm-up a segment runs at least one warm-up more (shorter: not worth it).
const MIN_SEGMENT_WARM_UPS: f64 = 1.0;

/// How a run was split (the result's stats `threads`, `joins`, `join_difference`,
/// `joins_refused`).
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    /// Threads the run was split over (1: sequential).
    pub threads: usize,
    /// The join instants (s) of the accepted joins.
    pub joins: Vec<f64>,
    /// The largest relative state difference at the accepted joins (0 without any).
    pub join_difference: f64,
    /// Joins refused (the earlier run went on itself over those samples).
    pub joins_refused: u64,
}

impl Default for Split {
    fn default() -> Self {
        Split {
            threads: 1,
            joins: Vec::new(),
            join_difference: 0.0,
            joins_refused: 0,
        }
    }
}

/// Where a run is cut: the first sample of each segment's warm-up and each join (segment
/// i ≥ 1 starts at `starts[i − 1]` and joins at `joins[i − 1]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub starts: Vec<u64>,
    pub joins: Vec<u64>,
}

/// The warm-up (s) before a join for this config: the plant's, or as many time constants of
/// the drive's slowest filter as bring it to round-off (the thermal estimate not: see
/// `FILTER_TIME_CONSTANTS`).
pub fn warm_up(c: &Config) -> f64 {
    let d = &c.drive;
    let filters = d
        .speed_filter_time_constant
        .max(d.suppression_time_constant);
    PLANT_WARM_UP.max(FILTER_TIME_CONSTANTS * filters)
}

/// Why this config runs sequentially whatever `time.threads` says (None: it may be split):
/// a split needs every state outside the compared one to be a function of time.
pub fn sequential_reason(c: &Config) -> Option<String> {
    if c.model != "lumped" {
        return Some("the distributed model runs sequentially".into());
    }
    if c.drive.kind != "linear_motor" {
        return Some("a conventional drive runs sequentially".into());
    }
    if c.operation.initial_state != InitialState::Pressing || !c.command.is_empty() {
        return Some("scripted commands and position modes run sequentially".into());
    }
    for e in &c.excitation {
        // A noise's filters, and the phase a rectangle, triangle or multisine sums sample by
        // sample, are sequential states of their own.
        let kind = match e {
            ExcitationConfig::Noise { .. } => "noise",
            ExcitationConfig::Rectangle { .. } => "rectangle",
            ExcitationConfig::Triangle { .. } => "triangle",
            ExcitationConfig::Multisine { .. } => "multisine",
            _ => continue,
        };
        return Some(format!("a {kind} excitation runs sequentially"));
    }
    None
}

/// The threads for this config on a machine with `available` cores: `time.threads` (0:
/// `available`), fewer while a segment would run less than `MIN_SEGMENT_WARM_UPS` warm-ups
/// after its own, 1 for a config that runs sequentially.
pub fn threads(c: &Config, available: usize) -> usize {
    let asked = match c.time.threads {
        0 => available.max(1),
        p => p,
    };
    if asked <= 1 || sequential_reason(c).is_some() {
        return 1;
    }
    let span = c.time.end - c.time.start;
    let w = warm_up(c);
    // Every segment does (N + (P − 1)·W)/P; past its warm-up, (N − W)/P.
    let most = ((span - w) / (w * MIN_SEGMENT_WARM_UPS)).floor().max(1.0) as usize;
    asked.min(most)
}

/// The plan for `p` segments of a run of `n` samples with a warm-up of `w` samples,
/// balanced so that every thread does the same number of samples, its warm-up included:
/// L = (N + (P − 1)·W)/P, k_i = i·L − (i − 1)·W, each join down to a multiple of
/// `exact::BLOCK` (the steady loop's blocks start there: a join refused leaves the
/// sequential run's bits).
pub fn balanced_plan(n: u64, w: u64, p: usize) -> Plan {
    let p = p as u64;
    let length = (n + (p - 1) * w) / p;
    let block = crate::exact::BLOCK as u64;
    let joins: Vec<u64> = (1..p)
        .map(|i| (i * length - (i - 1) * w) / block * block)
        .collect();
    Plan {
        starts: joins.iter().map(|k| k - w).collect(),
        joins,
    }
}

/// Step `sim` to sample `end` in chunks of `chunk`, counting the samples done in `done`;
/// false if `abort` was raised (stopped between two chunks).
fn step_watching(
    sim: &mut Simulation,
    end: u64,
    chunk: u64,
    abort: &AtomicBool,
    done: &AtomicU64,
) -> Result<bool, CoreError> {
    while sim.sample < end {
        if abort.load(Ordering::Relaxed) {
            return Ok(false);
        }
        let n = chunk.min(end - sim.sample);
        sim.step(n)?;
        done.fetch_add(n, Ordering::Relaxed);
    }
    Ok(true)
}

/// A later segment as it stood at its join and at its end.
type Joined = (Box<Simulation>, Box<Simulation>);

/// A later segment: from `start` to `join`, its state there, then on to `end` with what it
/// counted before the join dropped. None if aborted; an error of its own (a warm-up that
/// diverged) refuses its join.
fn segment(
    c: &Config,
    (start, join, end): (u64, u64, u64),
    chunk: u64,
    abort: &AtomicBool,
    done: &AtomicU64,
) -> Result<Option<Joined>, CoreError> {
    let mut sim = Simulation::starting_at(c, start)?;
    if !step_watching(&mut sim, join, chunk, abort, done)? {
        return Ok(None);
    }
    sim.restart_accounts();
    let at_join = Box::new(sim.clone());
    if !step_watching(&mut sim, end, chunk, abort, done)? {
        return Ok(None);
    }
    Ok(Some((at_join, Box::new(sim))))
}

/// Run `first` (constructed by `Simulation::new(c)`, not stepped) to the end split as
/// `plan` says, each later segment on its own thread; `first` becomes the merged run
/// (`finish` not called). `progress(fraction)` is called about 100 times on this thread
/// (the slowest segment's fraction); returning false aborts every segment.
pub fn run_planned(
    first: &mut Simulation,
    c: &Config,
    plan: &Plan,
    mut progress: impl FnMut(f64) -> bool,
) -> Result<Split, CoreError> {
    let n = first.n_samples;
    let p = plan.joins.len() + 1;
    let ends: Vec<u64> = plan.joins.iter().copied().chain([n]).collect();
    // Segment i's samples: [0, k_1) for the first, [s_i, k_{i+1}) for the others.
    let work: Vec<u64> = (0..p)
        .map(|i| ends[i] - if i == 0 { 0 } else { plan.starts[i - 1] })
        .collect();
    // Whole blocks of samples, as `run_to_end`'s.
    let chunk = crate::exact::whole_blocks((work.iter().max().unwrap_or(&n) / 100).max(1));
    let abort = AtomicBool::new(false);
    let done: Vec<AtomicU64> = (0..p).map(|_| AtomicU64::new(0)).collect();
    // A segment whose warm-up holds a schedule entry (or starts at one) is refused at once:
    // the convergence was measured under steady set points.
    let scheduled: Vec<bool> = (0..p - 1)
        .map(|i| first.schedule_acts_within(plan.starts[i], plan.joins[i]))
        .collect();
    let slowest = |done: &[AtomicU64]| {
        done.iter()
            .zip(&work)
            .map(|(d, &w)| d.load(Ordering::Relaxed) as f64 / w.max(1) as f64)
            .fold(1.0, f64::min)
    };
    let mut last_fraction = 0.0;
    let (first_result, segments) = std::thread::scope(|scope| {
        let handles: Vec<_> = (1..p)
            .map(|i| {
                let bounds = (plan.starts[i - 1], plan.joins[i - 1], ends[i]);
                let (abort, done) = (&abort, &done[i]);
                (!scheduled[i - 1])
                    .then(|| scope.spawn(move || segment(c, bounds, chunk, abort, done)))
            })
            .collect();
        let mut report = |fraction: f64| {
            if fraction >= last_fraction + 0.01 || fraction >= 1.0 {
                last_fraction = fraction;
                if !progress(fraction) {
                    abort.store(true, Ordering::Relaxed);
                }
            }
        };
        let mut first_result = Ok(true);
        while first.sample < ends[0] && matches!(first_result, Ok(true)) {
            let end = (first.sample + chunk).min(ends[0]);
            first_result = step_watching(first, end, chunk, &abort, &done[0]);
            report(slowest(&done));
        }
        if first_result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        while handles.iter().flatten().any(|h| !h.is_finished()) {
            std::thread::sleep(Duration::from_millis(5));
            report(slowest(&done));
        }
        let segments: Vec<_> = handles
            .into_iter()
            .map(|h| h.map(|h| h.join().expect("a segment thread panicked")))
            .collect();
        (first_result, segments)
    });
    let interrupted = || CoreError::Config("interrupted".into());
    if !first_result? {
        return Err(interrupted());
    }
    let mut split = Split {
        threads: p,
        ..Split::default()
    };
    for (i, segment) in segments.into_iter().enumerate() {
        let (join, end) = (ends[i], ends[i + 1]);
        let joined = match segment {
            Some(Ok(Some((at_join, after)))) => first
                .join_difference(&at_join, after.thermal_ceiling)
                .filter(|d| *d <= JOIN_TOLERANCE)
                .map(|d| (d, after)),
            Some(Ok(None)) => return Err(interrupted()),
            // Not started (a schedule entry in its warm-up) or failed on its own.
            None | Some(Err(_)) => None,
        };
        match joined {
            Some((d, after)) => {
                first.append(*after);
                split
                    .joins
                    .push(c.time.start + join as f64 * c.time.sample_time);
                split.join_difference = split.join_difference.max(d);
            }
            None => {
                split.joins_refused += 1;
                while first.sample < end {
                    let n = chunk.min(end - first.sample);
                    first.step(n)?;
                    if !progress(last_fraction) {
                        return Err(interrupted());
                    }
                }
            }
        }
    }
    Ok(split)
}

/// Run `first` (constructed by `Simulation::new(c)`, not stepped) to the end over `p`
/// threads, balanced (`balanced_plan`); `first` becomes the merged run.
pub fn run(
    first: &mut Simulation,
    c: &Config,
    p: usize,
    progress: impl FnMut(f64) -> bool,
) -> Result<Split, CoreError> {
    let w = (warm_up(c) / c.time.sample_time).ceil() as u64;
    let plan = balanced_plan(first.n_samples, w, p);
    run_planned(first, c, &plan, progress)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::tests::column;

    /// A fast-growing winding (the radius 0.15 → 0.2 m in a minute, nip tables over it) with
    /// a 200 N 10 Hz sine on the contact roll (unless `extra` has excitations), `end` (s) long
    /// from 0; `extra` spliced into the top level, `drive` into the drive. The mill roll
    /// damped well (its mode is the slowest: within 12 s the state reaches round-off).
    fn winding(end: f64, extra: &str, drive: &str) -> Config {
        let sine = if extra.contains("excitation") {
            ""
        } else {
            r#", "excitation": [{"kind": "sine", "target": "contact_roll", "amplitude": 200.0,
                                 "frequency": 10.0}]"#
        };
        let json = format!(
            r#"{{
            "time": {{"start": 0.0, "end": {end}, "sample_time": 125e-6, "substeps": 2}},
            "record": {{"every": 40}},
            "winding": {{"core_radius": 0.15, "film_thickness": 1e-4,
                         "speed": 8.33, "width": 10.0, "film_density": 1390.0}},
            "nip": {{"radius": [0.15, 0.3], "stiffness": [8e6, 8.5e6], "damping": [5e3, 5.4e3]}},
            "plant": {{"mill_roll_mass": 2500.0, "contact_roll_mass": 1200.0,
                       "slider_mass": 600.0, "frame_mass": 4000.0,
                       "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 1e5,
                       "slider_stiffness": 5e8, "slider_damping": 4e4,
                       "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                       "contact_roll_radius": 0.15}},
            "drive": {{"force_set": 3000.0, "damping_constant": 5000.0,
                       "encoder_resolution": 1e-6, "suppression_time_constant": 0.2 {drive}}}
            {sine} {extra}
        }}"#
        );
        Config::from_json(&json).unwrap()
    }

    fn sequential(c: &Config) -> Simulation {
        let mut sim = Simulation::new(c).unwrap();
        sim.run(|_| true).unwrap();
        sim
    }

    /// `c` split at the joins `at` (s) with a warm-up of `w` s.
    fn split(c: &Config, at: &[f64], w: f64) -> Simulation {
        let per_s = 1.0 / c.time.sample_time;
        let joins: Vec<u64> = at.iter().map(|t| (t * per_s).round() as u64).collect();
        let plan = Plan {
            starts: joins.iter().map(|k| k - (w * per_s) as u64).collect(),
            joins,
        };
        let mut sim = Simulation::new(c).unwrap();
        sim.split = run_planned(&mut sim, c, &plan, |_| true).unwrap();
        sim.finish();
        sim
    }

    /// Everything a run gives, bit for bit.
    fn assert_same_bits(a: &Simulation, b: &Simulation) {
        assert_eq!(a.recorder.data, b.recorder.data);
        assert_eq!(a.events, b.events);
        assert_eq!(format!("{:?}", a.stats), format!("{:?}", b.stats));
        assert_eq!(a.state, b.state);
    }

    /// The split run equals the sequential one: the same rows (bit for bit before the first
    /// join, within `tolerance` of each column's peak-to-peak after), bounce events within
    /// one sample, the same verdict and extremes to round-off.
    fn assert_equal_to_round_off(seq: &Simulation, split: &Simulation, tolerance: f64) {
        let t = column(seq, "t");
        assert_eq!(t, column(split, "t"));
        let from = t.partition_point(|&x| x < split.split.joins[0]);
        for (a, b) in seq.recorder.data.iter().zip(&split.recorder.data) {
            assert_eq!(a[..from], b[..from], "before the first join");
            let (lo, hi) = a
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                    (l.min(x), h.max(x))
                });
            for (x, y) in a[from..].iter().zip(&b[from..]) {
                assert!((x - y).abs() <= tolerance * (hi - lo), "{x} {y}");
            }
        }
        assert_eq!(seq.events.len(), split.events.len());
        let sample = 125e-6;
        for (a, b) in seq.events.iter().zip(&split.events) {
            assert!((a.t_start - b.t_start).abs() <= sample, "{a:?} {b:?}");
            assert!((a.t_end - b.t_end).abs() <= sample, "{a:?} {b:?}");
        }
        let (s, p) = (&seq.stats, &split.stats);
        assert_eq!(s.n_samples, p.n_samples);
        assert_eq!(s.first_touch, p.first_touch);
        assert_eq!(s.drive_trip_time, p.drive_trip_time);
        assert_eq!(s.force_limited_time, p.force_limited_time);
        let range = s.delta_max - s.delta_min;
        assert!((s.delta_min - p.delta_min).abs() <= tolerance * range);
        assert!((s.delta_max - p.delta_max).abs() <= tolerance * range);
        assert_eq!(seq.exact.exact_samples, split.exact.exact_samples);
        assert_eq!(seq.exact.steady_samples, split.exact.steady_samples);
        assert_eq!(seq.exact.clamped_samples, split.exact.clamped_samples);
    }

    #[test]
    fn a_split_growing_winding_equals_the_sequential_run_to_round_off() {
        let c = winding(36.0, "", "");
        let seq = sequential(&c);
        let split = split(&c, &[14.0, 26.0], 12.0);
        assert_eq!(split.split.joins, vec![14.0, 26.0], "{:?}", split.split);
        assert_eq!((split.split.threads, split.split.joins_refused), (3, 0));
        assert!(split.split.join_difference <= JOIN_TOLERANCE);
        assert_equal_to_round_off(&seq, &split, 1e-9);
        let r = column(&seq, "radius");
        assert!(r.last().unwrap() / r[0] > 1.1, "the roll grows");
    }

    /// A 6 kN sine at 10 Hz on the contact roll, on until 8 s: the roll bounces, then
    /// presses.
    const BOUNCING: &str = r#", "excitation": [{"kind": "sine", "target": "contact_roll",
        "amplitude": 6000.0, "frequency": 10.0, "stop": 8.0}]"#;

    #[test]
    fn a_bouncing_then_pressing_run_split_after_the_bouncing_equals_the_sequential_run() {
        // The segment's warm-up starts while the roll bounces (its events there dropped).
        let c = winding(30.0, BOUNCING, "");
        let seq = sequential(&c);
        assert!(seq.events.len() > 5, "{}", seq.events.len());
        assert!(seq.events.iter().all(|e| e.t_end < 9.0));
        let split = split(&c, &[20.0], 14.0);
        assert_eq!(split.split.joins, vec![20.0], "{:?}", split.split);
        assert_equal_to_round_off(&seq, &split, 1e-9);
        assert_eq!(
            seq.events, split.events,
            "all before the join: the same bits"
        );
    }

    #[test]
    fn joins_that_must_be_refused_are_and_leave_the_sequential_run_bit_for_bit() {
        // A set-point change inside the warm-up.
        let change = r#", "schedule": [{"time": 6.0, "force_set": 3500.0}]"#;
        // A bounce in progress at the join: the 6 kN sine on all the time, the join inside
        // one of the sequential run's bounce events.
        let bouncing = r#", "excitation": [{"kind": "sine", "target": "contact_roll",
            "amplitude": 6000.0, "frequency": 10.0}]"#;
        // A trip: an 80 kN pull flings the roll past the 1 m/s velocity limit at 3 s, the
        // drives stay in their fault.
        let trip = r#", "excitation": [{"kind": "step", "target": "contact_roll",
            "amplitude": 80000.0, "start": 3.0, "stop": 3.05}]"#;
        let cases = [
            ("set-point change", winding(16.0, change, ""), 12.0),
            ("bounce at the join", winding(16.0, bouncing, ""), 12.0),
            (
                "trip",
                winding(16.0, trip, r#", "velocity_limit": 1.0"#),
                12.0,
            ),
            ("warm-up too short", winding(16.0, "", ""), 1.0f64),
        ];
        for (name, c, w) in cases {
            let seq = sequential(&c);
            let at = match name {
                "bounce at the join" => {
                    let e = seq
                        .events
                        .iter()
                        .find(|e| e.t_start > 12.0)
                        .expect("bounces");
                    // A sample instant inside the event, at a block's start (as the plan's
                    // joins: `balanced_plan`).
                    let block = (crate::exact::BLOCK as f64) * 125e-6;
                    ((e.t_start + e.t_end) / 2.0 / block).round() * block
                }
                _ => 12.5,
            };
            if name == "trip" {
                assert!(seq.stats.drive_trip_time.is_some_and(|t| t < 4.0));
            }
            let split = split(&c, &[at], w.min(at));
            assert!(split.split.joins.is_empty(), "{name}: {:?}", split.split);
            assert_eq!(split.split.joins_refused, 1, "{name}");
            assert_same_bits(&seq, &split);
        }
    }

    #[test]
    fn a_thermal_estimate_below_its_limit_does_not_hold_a_join_back_one_that_can_reach_it_does() {
        // The paper winder's drive: a 30 s thermal estimate against a 6 kN continuous limit
        // (derated at standstill) below a 12 kN peak. After a 12 s warm-up the estimate is
        // still far from the sequential run's (it started at F²), but it stays far below
        // the limit: the join is taken, the result the sequential one to round-off.
        let drive = r#", "continuous_force": 6000.0, "thermal_time_constant": 30.0,
                        "peak_force": 12000.0"#;
        let mut c = winding(26.0, "", drive);
        let seq = sequential(&c);
        let joined = split(&c, &[14.0], 12.0);
        assert_eq!(joined.split.joins, vec![14.0], "{:?}", joined.split);
        assert_equal_to_round_off(&seq, &joined, 1e-9);
        // A continuous limit just above the largest estimate of the run (it never binds:
        // the sequential run is the same) leaves less room than the estimates' difference:
        // the estimate is compared, the join refused, the result the sequential run's bits.
        let derated = c.drive.standstill_derating.min(1.0);
        c.drive.continuous_force = (seq.thermal_ceiling * (1.0 + 1e-9)).sqrt() / derated;
        let seq_near = sequential(&c);
        assert_same_bits(&seq, &seq_near);
        let refused = split(&c, &[14.0], 12.0);
        assert_eq!(refused.split.joins_refused, 1, "{:?}", refused.split);
        assert_same_bits(&seq_near, &refused);
    }

    #[test]
    fn two_split_runs_of_one_config_are_the_same_bits() {
        let c = winding(20.0, "", "");
        let (a, b) = (split(&c, &[13.0], 12.0), split(&c, &[13.0], 12.0));
        assert_eq!(a.split.joins, vec![13.0]);
        assert_same_bits(&a, &b);
        assert_eq!(a.split, b.split);
    }

    #[test]
    fn a_config_with_sequential_state_outside_the_compared_one_runs_sequentially() {
        let noise = r#", "excitation": [{"kind": "noise", "amplitude": 100.0,
            "band": [5.0, 50.0]}]"#;
        let mut c = winding(20.0, noise, "");
        assert!(sequential_reason(&c).unwrap().contains("noise"));
        c.time.threads = 2;
        assert_eq!(threads(&c, 2), 1);
        let mut sim = Simulation::new(&c).unwrap();
        sim.run(|_| true).unwrap();
        assert_eq!(sim.split, Split::default());
        c.time.threads = 1;
        assert_same_bits(&sequential(&c), &sim);
    }

    #[test]
    fn the_threads_follow_time_threads_and_a_short_run_stays_sequential() {
        // The test winding's warm-up is the plant's 60 s (no finite continuous limit).
        let mut c = winding(3600.0, "", "");
        assert_eq!(warm_up(&c), PLANT_WARM_UP);
        for (asked, available, p) in [(1, 8, 1), (2, 1, 2), (0, 2, 2), (0, 1, 1), (4, 8, 4)] {
            c.time.threads = asked;
            assert_eq!(threads(&c, available), p, "{asked} on {available}");
        }
        // 170 s: less than a warm-up after the warm-up for two segments.
        c.time.end = 170.0;
        c.time.threads = 2;
        assert_eq!(threads(&c, 2), 1);
        c.time.end = 190.0;
        assert_eq!(threads(&c, 2), 2);
        // The thermal estimate sets none (a join leaves it out while it stays below the
        // continuous limit): the paper winder's 30 s one with a 6 kN limit.
        c.drive.continuous_force = 6000.0;
        c.drive.thermal_time_constant = 30.0;
        assert_eq!(warm_up(&c), PLANT_WARM_UP);
        // A drive filter of 5 s: 28 of its time constants.
        c.drive.suppression_time_constant = 5.0;
        assert_eq!(warm_up(&c), 140.0);
    }

    #[test]
    fn a_balanced_plan_gives_every_thread_the_same_samples() {
        let (n, w) = (57_600_000, 6_000_000);
        for p in 2..5 {
            let plan = balanced_plan(n, w, p);
            let ends: Vec<u64> = plan.joins.iter().copied().chain([n]).collect();
            let mut work = vec![ends[0]];
            work.extend((1..p).map(|i| ends[i] - plan.starts[i - 1]));
            let (lo, hi) = (work.iter().min().unwrap(), work.iter().max().unwrap());
            assert!(hi - lo <= p as u64, "{p}: {work:?}");
            assert!(plan.starts.iter().zip(&plan.joins).all(|(s, k)| k - s == w));
        }
    }

    #[test]
    fn time_threads_out_of_range_is_refused_naming_the_field() {
        let mut c = winding(10.0, "", "");
        c.time.threads = 65;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("time.threads") && e.contains("65"), "{e}");
    }

    #[test]
    fn a_split_run_reports_progress_and_can_be_interrupted() {
        let c = winding(20.0, "", "");
        let plan = Plan {
            starts: vec![8000],
            joins: vec![13 * 8000],
        };
        let mut calls = Vec::new();
        let mut sim = Simulation::new(&c).unwrap();
        run_planned(&mut sim, &c, &plan, |f| {
            calls.push(f);
            true
        })
        .unwrap();
        // At most about 100 calls; how many depends on how the threads' speeds compare (the
        // later segment's fraction is polled while the first waits for it: a few in a fast
        // release build, ~100 in a debug one).
        assert!(calls.len() >= 2 && calls.len() <= 110, "{}", calls.len());
        assert!(calls.windows(2).all(|w| w[1] >= w[0]));
        assert!(*calls.last().unwrap() >= 0.99);
        let mut sim = Simulation::new(&c).unwrap();
        let e = run_planned(&mut sim, &c, &plan, |f| f < 0.3).unwrap_err();
        assert!(e.to_string().contains("interrupted"), "{e}");
    }
}
