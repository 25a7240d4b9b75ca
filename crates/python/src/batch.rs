//! Many small cases in one call (a study's chunk): the GIL is released for all of them, and
//! a case that fails gives its exception in its place instead of losing the others.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use contactroll_dynamics::distributed::simulation::DistributedSimulation;
use contactroll_dynamics::parallel::Split;
use contactroll_dynamics::recorder::COLUMNS;
use contactroll_dynamics::{BounceEvent, Config, CoreError, Simulation, Stats};

use crate::{to_py_err, Simulator};

/// What a finished run gives Python: columns, bounce events and statistics.
pub(crate) fn output<'py>(
    py: Python<'py>,
    sim: &Simulation,
    wall: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new_bound(py);
    out.set_item("columns", columns(py, &sim.recorder.data)?)?;
    out.set_item("events", events(py, &sim.events, None)?)?;
    out.set_item(
        "stats",
        stats(py, &sim.stats, sim.exact.exact_samples, &sim.split, wall)?,
    )?;
    Ok(out)
}

/// The recorded columns by name (`recorder::COLUMNS`), as numpy arrays.
pub(crate) fn columns<'py>(py: Python<'py>, data: &[Vec<f64>]) -> PyResult<Bound<'py, PyDict>> {
    let columns = PyDict::new_bound(py);
    for (name, data) in COLUMNS.iter().zip(data) {
        columns.set_item(*name, PyArray1::from_slice_bound(py, data))?;
    }
    Ok(columns)
}

/// The bounce events as dicts; with `positions`, each event's `y_min` (m, where along the
/// width the deepest gap was: the distributed model).
pub(crate) fn events<'py>(
    py: Python<'py>,
    events: &[BounceEvent],
    positions: Option<&[f64]>,
) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty_bound(py);
    for (i, ev) in events.iter().enumerate() {
        let d = PyDict::new_bound(py);
        d.set_item("t_start", ev.t_start)?;
        d.set_item("t_end", ev.t_end)?;
        d.set_item("min_delta", ev.min_delta)?;
        d.set_item("open", ev.open)?;
        if let Some(y) = positions {
            d.set_item("y_min", y[i])?;
        }
        list.append(d)?;
    }
    Ok(list)
}

/// The core's statistics of a run (docs/results.md `stats`), with how it was split in time
/// (`threads`, `joins`, `join_difference`, `joins_refused`; one thread, no joins, for a
/// sequential run).
pub(crate) fn stats<'py>(
    py: Python<'py>,
    s: &Stats,
    exact_samples: u64,
    split: &Split,
    wall: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let stats = PyDict::new_bound(py);
    stats.set_item("delta_min", s.delta_min)?;
    stats.set_item("delta_max", s.delta_max)?;
    stats.set_item("first_touch", s.first_touch)?;
    stats.set_item("n_samples", s.n_samples)?;
    stats.set_item("force_limited_time", s.force_limited_time)?;
    stats.set_item("drive_trip_time", s.drive_trip_time)?;
    stats.set_item("play_open_time", s.play_open_time)?;
    stats.set_item("commands_refused", s.commands_refused)?;
    stats.set_item("exact_samples", exact_samples)?;
    stats.set_item("threads", split.threads)?;
    stats.set_item("joins", split.joins.clone())?;
    stats.set_item("join_difference", split.join_difference)?;
    stats.set_item("joins_refused", split.joins_refused)?;
    stats.set_item("wall_time_s", wall)?;
    Ok(stats)
}

/// Run every simulator's whole span, one after the other, each with the GIL released (its
/// output is handed to Python before the next starts, so one run's recording is held at a
/// time). Returns a list in the same order: the dict `Simulator.run()` gives, or the
/// exception the run raised (`NumericalError`, `ValueError`) as a value.
#[pyfunction]
pub(crate) fn run_many(
    py: Python<'_>,
    simulators: Vec<PyRef<'_, Simulator>>,
) -> PyResult<PyObject> {
    let out = PyList::empty_bound(py);
    for simulator in simulators {
        let config = &simulator.config;
        let run = py.allow_threads(|| {
            let started = std::time::Instant::now();
            let mut sim = Simulation::new(config)?;
            sim.run(|_| true)?;
            Ok::<_, CoreError>((sim, started.elapsed().as_secs_f64()))
        });
        match run {
            Ok((sim, wall)) => out.append(output(py, &sim, wall)?)?,
            Err(e) => out.append(to_py_err(e).value_bound(py))?,
        }
    }
    Ok(out.into_any().unbind())
}

/// numpy's pairwise sum of a contiguous float64 slice (`np.add.reduce`: blocks of 128 summed
/// in 8 lanes, halves above), so a mean here is bit for bit `np.mean` of the same samples
/// and a study's metric is the number `summary.json` holds.
fn pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        return a.iter().fold(-0.0, |s, &x| s + x);
    }
    if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let whole = n - n % 8;
        for block in a[8..whole].chunks_exact(8) {
            for (acc, &x) in r.iter_mut().zip(block) {
                *acc += x;
            }
        }
        let res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        return a[whole..].iter().fold(res, |s, &x| s + x);
    }
    let half = n / 2 - (n / 2) % 8;
    pairwise_sum(&a[..half]) + pairwise_sum(&a[half..])
}

/// Largest deviation of `x` from its mean, max |x − mean| (summary `peak_dynamic`); NaN for
/// no samples.
fn dynamic_peak(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mean = pairwise_sum(x) / x.len() as f64;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    (hi - mean).max(mean - lo)
}

/// The index of each named recorded column (`recorder::COLUMNS`).
fn column_indices(names: &[String]) -> PyResult<Vec<usize>> {
    names
        .iter()
        .map(|name| {
            COLUMNS.iter().position(|c| c == name).ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err(format!(
                    "column: '{name}' is not one of {COLUMNS:?}"
                ))
            })
        })
        .collect()
}

/// Keep freed heap memory in the process instead of handing it back to the system after
/// every case (glibc, Linux). By default glibc trims the heap's free top as soon as it
/// exceeds a threshold it adapts to the blocks freed; a 4 s case's recording (27 columns of
/// 32 001 samples, 7 MB) was freed and then faulted in afresh by the next case: 1 660 page
/// faults, a quarter of the case's CPU time (6.6 against 4.9–5.4 ms). Now up to 256 MiB of
/// free heap stay (blocks up to 32 MiB from the heap), set once by the first study chunk.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        use std::os::raw::c_int;
        extern "C" {
            fn mallopt(param: c_int, value: c_int) -> c_int;
        }
        const M_TRIM_THRESHOLD: c_int = -1;
        const M_MMAP_THRESHOLD: c_int = -3;
        static ONCE: std::sync::Once = std::sync::Once::new();
        // SAFETY: glibc's mallopt only sets two tuning parameters of its allocator (it
        // takes its own lock); it returns 0 for a value it refuses, which keeps the default.
        ONCE.call_once(|| unsafe {
            mallopt(M_TRIM_THRESHOLD, 256 << 20);
            mallopt(M_MMAP_THRESHOLD, 32 << 20);
        });
    }
}

/// A finished run of either model.
enum Finished {
    Lumped(Box<Simulation>),
    Distributed(Box<DistributedSimulation>),
}

impl Finished {
    /// Run one core config to its end: the lumped `Simulation`, or the distributed one for
    /// `model = "distributed"`.
    fn run(config: &Config) -> Result<Finished, CoreError> {
        if config.model == "distributed" {
            let mut sim = DistributedSimulation::new(config)?;
            sim.run(|_| true)?;
            return Ok(Finished::Distributed(Box::new(sim)));
        }
        let mut sim = Simulation::new(config)?;
        sim.run(|_| true)?;
        Ok(Finished::Lumped(Box::new(sim)))
    }

    fn data(&self) -> &[Vec<f64>] {
        match self {
            Finished::Lumped(sim) => &sim.recorder.data,
            Finished::Distributed(sim) => &sim.recorder.data,
        }
    }

    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        match self {
            Finished::Lumped(sim) => events(py, &sim.events, None),
            Finished::Distributed(sim) => events(py, &sim.events, Some(&sim.event_positions)),
        }
    }

    fn stats<'py>(&self, py: Python<'py>, wall: f64) -> PyResult<Bound<'py, PyDict>> {
        match self {
            Finished::Lumped(sim) => {
                stats(py, &sim.stats, sim.exact.exact_samples, &sim.split, wall)
            }
            Finished::Distributed(sim) => stats(
                py,
                &sim.stats,
                sim.exact.exact_samples,
                &Split::default(),
                wall,
            ),
        }
    }
}

/// Run many core configs (JSON, each checked in full by the core; lumped or distributed)
/// with the GIL released per case, and hand back only what a study measures: per case a dict
/// with `events`, `stats`, `peaks` (for each name in `peaks`, the largest deviation of that
/// column from its mean over the config's analysis window, samples with t0 ≤ t ≤ t1, as
/// `summary.json`'s `peak_dynamic`) and `columns` (only those named in `columns`); or the
/// exception of a config the core refuses or a run that fails, as a value. With `nodes`, a
/// distributed case also gives what its `DistributedSimulator.run` gives beyond the lumped
/// output (`nodes`, the `open_fraction` column, the reduction's stats): a result folder's worth.
#[pyfunction]
#[pyo3(signature = (configs, peaks, columns, nodes=false))]
pub(crate) fn run_measured(
    py: Python<'_>,
    configs: Vec<String>,
    peaks: Vec<String>,
    columns: Vec<String>,
    nodes: bool,
) -> PyResult<PyObject> {
    let peak_at = column_indices(&peaks)?;
    let kept_at = column_indices(&columns)?;
    keep_freed_memory();
    let out = PyList::empty_bound(py);
    for json in &configs {
        let run = py.allow_threads(|| {
            let started = std::time::Instant::now();
            let config = Config::from_json(json)?;
            let sim = Finished::run(&config)?;
            let wall = started.elapsed().as_secs_f64();
            let data = sim.data();
            let [t0, t1] = config
                .time
                .analysis_window
                .unwrap_or([config.time.start, config.time.end]);
            let t = &data[0]; // COLUMNS[0] = "t", sorted
            let window = t.partition_point(|&x| x < t0)..t.partition_point(|&x| x <= t1);
            let found: Vec<f64> = peak_at
                .iter()
                .map(|&i| dynamic_peak(&data[i][window.clone()]))
                .collect();
            Ok::<_, CoreError>((sim, wall, found))
        });
        match run {
            Ok((sim, wall, found)) => {
                let case = PyDict::new_bound(py);
                case.set_item("events", sim.events(py)?)?;
                let stats = sim.stats(py, wall)?;
                let p = PyDict::new_bound(py);
                for (name, v) in peaks.iter().zip(found) {
                    p.set_item(name, v)?;
                }
                case.set_item("peaks", p)?;
                let c = PyDict::new_bound(py);
                for (name, &i) in columns.iter().zip(&kept_at) {
                    c.set_item(name, PyArray1::from_slice_bound(py, &sim.data()[i]))?;
                }
                if let (true, Finished::Distributed(d)) = (nodes, &sim) {
                    crate::distributed::add_outputs(py, d, &case, &c, &stats)?;
                }
                case.set_item("columns", c)?;
                case.set_item("stats", stats)?;
                out.append(case)?;
            }
            Err(e) => out.append(to_py_err(e).value_bound(py))?,
        }
    }
    Ok(out.into_any().unbind())
}
