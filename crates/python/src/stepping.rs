//! The stepping front end for the real-time twin: `step(n)` with the GIL released, live
//! writes of the operator's set points, acknowledge, a snapshot of the latest values and a
//! bounded ring of the latest recorded rows (the batch recorder would grow without bound over
//! an open-ended run). No logic beyond moving data: the kernel is `Simulation::step`.

use std::collections::VecDeque;
use std::sync::Mutex;

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use contactroll_dynamics::contact::nip_force;
use contactroll_dynamics::lumped::{F1, VCW, XCW, XP, XS};
use contactroll_dynamics::operation::CommandKind;
use contactroll_dynamics::recorder::COLUMNS;
use contactroll_dynamics::simulation::BOUNCE_TOLERANCE;
use contactroll_dynamics::{Config, Simulation};

use crate::to_py_err;

/// The latest `capacity` recorded rows, oldest first, with the count of rows ever pushed
/// (a reader's cursor: rows it has not seen are those with an index ≥ its cursor).
struct Ring {
    capacity: usize,
    rows: VecDeque<[f64; COLUMNS.len()]>,
    pushed: u64,
}

impl Ring {
    fn push(&mut self, row: [f64; COLUMNS.len()]) {
        if self.rows.len() == self.capacity {
            self.rows.pop_front();
        }
        self.rows.push_back(row);
        self.pushed += 1;
    }

    /// Rows with an index ≥ `cursor` still held (older ones were overwritten).
    fn since(&self, cursor: u64) -> impl Iterator<Item = &[f64; COLUMNS.len()]> {
        let first = self.pushed - self.rows.len() as u64;
        let skip = cursor.saturating_sub(first).min(self.rows.len() as u64) as usize;
        self.rows.iter().skip(skip)
    }
}

struct Inner {
    sim: Simulation,
    ring: Ring,
}

impl Inner {
    /// Move the rows the recorder took during the last step into the ring: the recorder
    /// never holds more than one step's rows.
    fn drain_recorder(&mut self) {
        let n = self.sim.recorder.len();
        for i in 0..n {
            let mut row = [0.0; COLUMNS.len()];
            for (v, col) in row.iter_mut().zip(&self.sim.recorder.data) {
                *v = col[i];
            }
            self.ring.push(row);
        }
        for col in &mut self.sim.recorder.data {
            col.clear();
        }
    }
}

/// Latest values, read with the lock held and handed out as plain numbers.
struct Snapshot {
    values: Vec<(&'static str, f64)>,
    motor_forces: Vec<f64>,
    positions: Vec<f64>,
    speeds: Vec<f64>,
    errors: Vec<u8>,
    error_codes: Vec<u8>,
}

fn snapshot_of(sim: &Simulation) -> Snapshot {
    let (t, y) = (sim.t, &sim.state);
    let e = sim.plant.excitation(t);
    let (delta, rate) = sim.plant.penetration(t, y, &e);
    let f_nip = nip_force(delta, rate, sim.plant.k_cw, sim.plant.b_cw);
    let outs = &sim.last_outputs;
    let count = outs.len();
    let bouncing = sim.stats.first_touch.is_some() && delta < -BOUNCE_TOLERANCE;
    let x_act = y[XS] - y[XP];
    Snapshot {
        values: vec![
            ("t", t),
            ("sample", sim.sample as f64),
            ("delta", delta),
            ("f_nip", f_nip),
            ("f_mot", sim.plant.motor_force(y)),
            ("f_d", outs.iter().map(|o| o.damping_force).sum()),
            (
                "f_set_ramped",
                outs.iter().map(|o| o.force_set_ramped).sum(),
            ),
            ("force_set", sim.set_points.force_set),
            ("damping_constant", sim.set_points.damping_constant),
            (
                "damping_constant_ramped",
                (0..count)
                    .map(|i| sim.machine(i).damping_constant_ramped())
                    .sum(),
            ),
            (
                "damping_enabled",
                sim.set_points.damping_enabled as u8 as f64,
            ),
            ("x_cw", y[XCW] - sim.equilibrium_state[XCW]),
            ("v_cw", y[VCW]),
            ("x_act", x_act),
            ("speed_act", outs[0].speed_act),
            ("diff_speed", outs[0].diff_speed),
            ("radius", sim.plant.winding.radius(t)),
            ("bouncing", bouncing as u8 as f64),
            ("limited", outs.iter().any(|o| o.limited != 0) as u8 as f64),
            ("error", outs.iter().any(|o| o.error != 0) as u8 as f64),
            ("bounce_events", sim.events.len() as f64),
            // The state machine's state and latched fault (codes of crates/control).
            ("drive_state", sim.drive_state(0) as u8 as f64),
            ("drive_fault", sim.drive_fault(0) as u8 as f64),
            ("drive_reaction", sim.machine(0).reaction() as u8 as f64),
        ],
        // The lumped model has one slider: both drives see its position and speed; their
        // forces are the force states (the current loops' outputs).
        motor_forces: (0..count).map(|i| y[F1 + i]).collect(),
        positions: vec![x_act; count],
        speeds: outs.iter().map(|o| o.speed_act).collect(),
        errors: outs.iter().map(|o| o.error).collect(),
        error_codes: outs.iter().map(|o| o.error_code).collect(),
    }
}

/// A simulation stepped piece by piece (the twin's front end of the one stepping kernel).
///
/// Open-ended: `time.end` of the config is not a limit. Recorded rows (`record.every`,
/// `record.windows` as in a batch run) go to a ring of the latest `ring_rows` rows.
#[pyclass(name = "Simulation")]
pub struct Stepping {
    inner: Mutex<Inner>,
}

fn check_finite_range(field: &str, value: f64, lo: f64, hi: f64) -> PyResult<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{field}: {value} is outside the allowed range [{lo}, {hi}]"
        )))
    }
}

impl Stepping {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A panic while stepping leaves the data as it was after the last whole sample.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl Stepping {
    #[new]
    #[pyo3(signature = (config_json, ring_rows=8192))]
    fn new(config_json: &str, ring_rows: usize) -> PyResult<Self> {
        check_finite_range("ring_rows", ring_rows as f64, 1.0, 10_000_000.0)?;
        let config = Config::from_json(config_json).map_err(to_py_err)?;
        let mut sim = Simulation::new(&config).map_err(to_py_err)?;
        // The batch recorder reserves for the whole span; the ring replaces that store.
        for col in &mut sim.recorder.data {
            *col = Vec::new();
        }
        let ring = Ring {
            capacity: ring_rows,
            rows: VecDeque::with_capacity(ring_rows.min(1 << 16)),
            pushed: 0,
        };
        Ok(Stepping {
            inner: Mutex::new(Inner { sim, ring }),
        })
    }

    /// Step `n` controller samples (flush-to-zero on, the GIL released); returns the sample
    /// count after the step. A diverging state raises `NumericalError` and leaves the state
    /// of the last finite sample.
    fn step(&self, py: Python<'_>, n: u64) -> PyResult<u64> {
        py.allow_threads(|| {
            let mut inner = self.lock();
            let result = inner.sim.step(n);
            inner.drain_recorder();
            result.map(|_| inner.sim.sample)
        })
        .map_err(to_py_err)
    }

    /// Simulated time (s) after the last step.
    #[getter]
    fn t(&self) -> f64 {
        self.lock().sim.t
    }

    /// Controller samples stepped so far.
    #[getter]
    fn sample(&self) -> u64 {
        self.lock().sim.sample
    }

    /// Total nip-force set point (N), acting from the next sample; the drives ramp to it
    /// with `drive.force_ramp`.
    fn set_force_set(&self, value: f64) -> PyResult<()> {
        check_finite_range("force_set", value, 0.0, 1e9)?;
        self.lock().sim.set_points.force_set = value;
        Ok(())
    }

    /// Total damping constant B_L (N·s/m), acting from the next sample.
    fn set_damping_constant(&self, value: f64) -> PyResult<()> {
        check_finite_range("damping_constant", value, 0.0, 1e12)?;
        self.lock().sim.set_points.damping_constant = value;
        Ok(())
    }

    /// The set-point ramps (totals over the drives, each in (0, inf]): force rise and fall
    /// (N/s), damping-constant rise and fall ((N·s/m)/s), from the next sample; refused
    /// (ValueError naming the first outside), the old rates kept.
    fn set_ramps(
        &self,
        force_up: f64,
        force_down: f64,
        damping_up: f64,
        damping_down: f64,
    ) -> PyResult<()> {
        self.lock()
            .sim
            .set_ramps(force_up, force_down, damping_up, damping_down)
            .map_err(to_py_err)
    }

    /// The set-point ramps in use (totals): `{force_up, force_down, damping_up, damping_down}`.
    fn ramps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.lock().sim.ramps();
        let d = PyDict::new_bound(py);
        for (k, v) in ["force_up", "force_down", "damping_up", "damping_down"]
            .iter()
            .zip(r)
        {
            d.set_item(*k, v)?;
        }
        Ok(d)
    }

    /// From now on the set-point watchdog (`operation.watchdog_time`) is fed by
    /// `set_point_heartbeat()` alone: a live writer that goes silent trips it (a scenario's
    /// set points are always fresh).
    fn watch_set_point_writer(&self) {
        self.lock().sim.set_point_refresh = Some(true);
    }

    /// The writer wrote or confirmed the set points: the watchdog's heartbeat, taken by the
    /// next sample.
    fn set_point_heartbeat(&self) {
        let mut inner = self.lock();
        if let Some(fresh) = inner.sim.set_point_refresh.as_mut() {
            *fresh = true;
        }
    }

    /// Electronic damping on or off, from the next sample.
    fn set_damping_enabled(&self, value: bool) {
        self.lock().sim.set_points.damping_enabled = value;
    }

    /// From now on the winding progresses `factor` times faster than the simulated time
    /// (radius, film mass, retreat speed; the roll still turns at the web speed).
    fn set_winding_acceleration(&self, factor: f64) -> PyResult<()> {
        check_finite_range("winding_acceleration", factor, 0.01, 1000.0)?;
        let mut inner = self.lock();
        let t = inner.sim.t;
        inner.sim.plant.winding.set_acceleration(t, factor);
        Ok(())
    }

    /// Acknowledge the drives' error state.
    fn acknowledge(&self) {
        self.lock().sim.acknowledge();
    }

    /// Give every drive a state-machine command: `enable`, `disable`, `approach`, `retract`,
    /// `roll_change` or `acknowledge`; a command a drive's state does not take is refused
    /// (ValueError naming the state), nothing changed.
    fn command(&self, name: &str) -> PyResult<()> {
        let command = CommandKind::parse(name)
            .map_err(PyValueError::new_err)?
            .command();
        self.lock().sim.command(command).map_err(|r| {
            PyValueError::new_err(format!("{name}: refused in the state {:?}", r.state))
        })
    }

    /// The latest values after the last step: scalars (SI) and per-drive lists
    /// (`motor_forces`, `positions`, `speeds`, `errors`, `error_codes`).
    fn snapshot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = py.allow_threads(|| snapshot_of(&self.lock().sim));
        let d = PyDict::new_bound(py);
        for (k, v) in s.values {
            d.set_item(k, v)?;
        }
        d.set_item("motor_forces", s.motor_forces)?;
        d.set_item("positions", s.positions)?;
        d.set_item("speeds", s.speeds)?;
        d.set_item("errors", s.errors)?;
        d.set_item("error_codes", s.error_codes)?;
        Ok(d)
    }

    /// Recorded rows with an index ≥ `cursor` still in the ring, as columns, and the new
    /// cursor: `(columns, cursor)`. Rows overwritten before they were read are lost (the
    /// ring's bound), never an error.
    #[pyo3(signature = (cursor=0))]
    fn rows_since<'py>(&self, py: Python<'py>, cursor: u64) -> PyResult<(Bound<'py, PyDict>, u64)> {
        let (cols, pushed) = py.allow_threads(|| {
            let inner = self.lock();
            let mut cols: Vec<Vec<f64>> = vec![Vec::new(); COLUMNS.len()];
            for row in inner.ring.since(cursor) {
                for (c, v) in cols.iter_mut().zip(row) {
                    c.push(*v);
                }
            }
            (cols, inner.ring.pushed)
        });
        let d = PyDict::new_bound(py);
        for (name, c) in COLUMNS.iter().zip(cols) {
            d.set_item(*name, PyArray1::from_vec_bound(py, c))?;
        }
        Ok((d, pushed))
    }

    /// Bounce events located so far (closed ones), as dicts.
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let events = self.lock().sim.events.clone();
        events
            .iter()
            .map(|ev| {
                let d = PyDict::new_bound(py);
                d.set_item("t_start", ev.t_start)?;
                d.set_item("t_end", ev.t_end)?;
                d.set_item("min_delta", ev.min_delta)?;
                Ok(d)
            })
            .collect()
    }
}
