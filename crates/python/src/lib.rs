//! Thin PyO3 bindings of the contactroll core: no logic here.
// pyo3 0.22's create_exception! tests a cfg this crate does not declare.
#![allow(unexpected_cfgs)]
// pyo3 0.22's #[pymethods] expansion converts PyErr into itself.
#![allow(clippy::useless_conversion)]

mod distributed;

use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods, ToPyArray};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use contactroll_dynamics::lumped::Lumped;
use contactroll_dynamics::recorder::COLUMNS;
use contactroll_dynamics::simulation::SetPoints;
use contactroll_dynamics::{Config, CoreError, Simulation};

mod batch;
mod stepping;

create_exception!(
    contactroll._core,
    NumericalError,
    pyo3::exceptions::PyArithmeticError
);

fn to_py_err(e: CoreError) -> PyErr {
    match e {
        CoreError::Config(m) | CoreError::Unstable(m) => PyValueError::new_err(m),
        e @ CoreError::NonFinite { .. } => NumericalError::new_err(e.to_string()),
    }
}

/// A compiled scenario: build once from the core config (JSON), run, linearise.
/// Run `run` (a core run to the end taking a `progress(fraction) -> keep going` callback)
/// with the GIL released; the GIL is taken back for each progress call, which checks for
/// Ctrl-C and calls the Python `progress`. A callback's error (or KeyboardInterrupt) is
/// returned before the run's own result.
pub(crate) fn run_releasing_the_gil<R: Send>(
    py: Python<'_>,
    progress: Option<&PyObject>,
    run: impl FnOnce(&mut dyn FnMut(f64) -> bool) -> R + Send,
) -> PyResult<R> {
    let mut callback_error: Option<PyErr> = None;
    let result = py.allow_threads(|| {
        run(&mut |fraction| {
            Python::with_gil(|py| {
                let called = py.check_signals().and_then(|_| match progress {
                    Some(cb) => cb.call1(py, (fraction,)).map(|_| ()),
                    None => Ok(()),
                });
                called.map_err(|e| callback_error = Some(e)).is_ok()
            })
        })
    });
    match callback_error {
        Some(e) => Err(e),
        None => Ok(result),
    }
}

#[pyclass]
struct Simulator {
    config: Config,
    /// The plant built (and checked) at construction, for `linearised`.
    plant: Lumped,
}

#[pymethods]
impl Simulator {
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let config = Config::from_json(config_json).map_err(to_py_err)?;
        if config.model != "lumped" {
            return Err(PyValueError::new_err(format!(
                "model: '{}' is not the lumped model (it runs in DistributedSimulator)",
                config.model
            )));
        }
        // Build once to surface stability errors at construction; keep the plant.
        let plant = Simulation::new(&config).map_err(to_py_err)?.plant;
        Ok(Simulator { config, plant })
    }

    /// Run the whole span. `progress(fraction)` is called about 100 times. The GIL is
    /// released while the core steps (taken back for each progress call), so other Python
    /// threads run meanwhile.
    #[pyo3(signature = (progress=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        progress: Option<PyObject>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut sim = Simulation::new(&self.config).map_err(to_py_err)?;
        let started = std::time::Instant::now();
        run_releasing_the_gil(py, progress.as_ref(), |cb| sim.run(cb))?.map_err(to_py_err)?;
        batch::output(py, &sim, started.elapsed().as_secs_f64())
    }

    /// Continuous state matrix (8×8) at time `t`, contact closed; with `damping` the
    /// electronic damper as ideal velocity feedback with the B_L in force at t (0 while the
    /// damping is disabled there), or with `damping_constant` if given.
    #[pyo3(signature = (t, damping=true, damping_constant=None))]
    fn linearised<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        damping: bool,
        damping_constant: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !self.plant.drive.exact_steppable() {
            // The matrix is the linear motor's plant; a conventional drive has no linear model.
            return Err(PyValueError::new_err(format!(
                "drive.type: '{}' has no linearised model (only linear_motor)",
                self.config.drive.kind
            )));
        }
        let b =
            damping_constant.unwrap_or_else(|| SetPoints::at(&self.config, t).damping_in_force());
        let a = self.plant.state_matrix(t, if damping { b } else { 0.0 });
        let flat: Vec<f64> = a.iter().flatten().copied().collect();
        flat.to_pyarray_bound(py).reshape([8, 8])
    }

    /// The set points in force at time `t` (the schedule rule of the core:
    /// `contactroll.scenario.set_point_at` applies the same).
    fn set_points<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        let sp = SetPoints::at(&self.config, t);
        let d = PyDict::new_bound(py);
        d.set_item("force_set", sp.force_set)?;
        d.set_item("damping_constant", sp.damping_constant)?;
        d.set_item("damping_enabled", sp.damping_enabled)?;
        Ok(d)
    }

    /// Names of the recorded columns, in order.
    #[staticmethod]
    fn columns() -> Vec<&'static str> {
        COLUMNS.to_vec()
    }
}

/// Matrix exponential e^A of a square matrix of order 1..=12, by the core's Padé [13/13]
/// with balancing, scaling and squaring (`contactroll_dynamics::expm`, the exact stepper's):
/// the sampled damping loop's ZOH discretisation uses it, so no run imports scipy for it.
#[pyfunction]
fn expm<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (rows, cols) = (a.shape()[0], a.shape()[1]);
    let values: Vec<f64> = a.as_array().iter().copied().collect();
    if rows != cols || values.iter().any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "expm: needs a square matrix of finite numbers, got {rows}x{cols}"
        )));
    }
    fn exp_of<const N: usize>(values: &[f64]) -> Vec<f64> {
        let mut m = [[0.0; N]; N];
        for (i, row) in m.iter_mut().enumerate() {
            row.copy_from_slice(&values[i * N..(i + 1) * N]);
        }
        contactroll_dynamics::expm::expm(&m)
            .iter()
            .flatten()
            .copied()
            .collect()
    }
    let out = match rows {
        1 => exp_of::<1>(&values),
        2 => exp_of::<2>(&values),
        3 => exp_of::<3>(&values),
        4 => exp_of::<4>(&values),
        5 => exp_of::<5>(&values),
        6 => exp_of::<6>(&values),
        7 => exp_of::<7>(&values),
        8 => exp_of::<8>(&values),
        9 => exp_of::<9>(&values),
        10 => exp_of::<10>(&values),
        11 => exp_of::<11>(&values),
        12 => exp_of::<12>(&values),
        n => {
            return Err(PyValueError::new_err(format!(
                "expm: order {n} is outside the allowed range [1, 12]"
            )))
        }
    };
    out.to_pyarray_bound(py).reshape([rows, rows])
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Simulator>()?;
    m.add_class::<stepping::Stepping>()?;
    distributed::register(m)?;
    m.add_function(wrap_pyfunction!(expm, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_many, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_measured, m)?)?;
    m.add("NumericalError", m.py().get_type_bound::<NumericalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
