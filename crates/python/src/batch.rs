//! Many small cases in one call (a study's chunk): the GIL is released for all of them, and
//! a case that fails gives its exception in its place instead of losing the others.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use contactroll_dynamics::recorder::COLUMNS;
use contactroll_dynamics::{BounceEvent, CoreError, Simulation, Stats};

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
        stats(py, &sim.stats, sim.exact.exact_samples, wall)?,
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

/// The core's statistics of a run (docs/results.md `stats`).
pub(crate) fn stats<'py>(
    py: Python<'py>,
    s: &Stats,
    exact_samples: u64,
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
