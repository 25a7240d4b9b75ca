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
use crate::simulation::{schedule_sample, Simulation};

/// A continuous state at a join is accepted within this fraction of its scale (measured on
/// the two-hour paper winding: the plant converges to 1e-14 of its scale, round-off of the
/// global frame, within 20 s; docs/benchmarks.md).
pub const JOIN_TOLERANCE: f64 = 1e-12;
/// Warm-up of the plant (s): the paper winder's contact dynamics reach round-off within
/// 20 s (docs/benchmarks.md); three times that.
pub const PLANT_WARM_UP: f64 = 60.0;
/// Time constants of a drive's filter in the warm-up: e^{−28} = 7e-13 of an initial error
/// of its own size. The thermal estimate starts at the square of the set force, within
/// 1e-3 of its steady value (the damping force's variance): 25 of its time constants.
const FILTER_TIME_CONSTANTS: f64 = 28.0;
const THERMAL_TIME_CONSTANTS: f64 = 25.0;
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
/// the drive's slowest filter as bring it to round-off (the thermal estimate only if a
/// continuous force limit reads it).
pub fn warm_up(c: &Config) -> f64 {
    let d = &c.drive;
    let filters = d
        .speed_filter_time_constant
        .max(d.suppression_time_constant);
    let thermal = if d.continuous_force.is_finite() {
        THERMAL_TIME_CONSTANTS * d.thermal_time_constant
    } else {
        0.0
    };
    PLANT_WARM_UP
        .max(FILTER_TIME_CONSTANTS * filters)
        .max(thermal)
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
/// L = (N + (P − 1)·W)/P, k_i = i·L − (i − 1)·W.
pub fn balanced_plan(n: u64, w: u64, p: usize) -> Plan {
    let p = p as u64;
    let length = (n + (p - 1) * w) / p;
    let joins: Vec<u64> = (1..p).map(|i| i * length - (i - 1) * w).collect();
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
    let chunk = (work.iter().max().unwrap_or(&n) / 100).max(1);
    let abort = AtomicBool::new(false);
    let done: Vec<AtomicU64> = (0..p).map(|_| AtomicU64::new(0)).collect();
    // A segment whose warm-up holds a schedule entry (or starts at one) is refused at once:
    // the convergence was measured under steady set points.
    let scheduled = |start: u64, join: u64| {
        c.schedule.iter().any(|e| {
            let k = schedule_sample(e.time, c.time.start, c.time.sample_time).max(0) as u64;
            k >= start && k <= join
        })
    };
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
                (!scheduled(bounds.0, bounds.1))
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
                .join_difference(&at_join)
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
