//! Bindings of the distributed model (crate::distributed): the static equilibrium for
//! `contactroll analyse static` and `DistributedSimulator` for `model = "distributed"`.
//! No logic here.

use numpy::{PyArray1, PyArray2, PyArrayMethods, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use contactroll_dynamics::distributed::closed_step::linearised;
use contactroll_dynamics::distributed::config::Coupling;
use contactroll_dynamics::distributed::plant::Plant;
use contactroll_dynamics::distributed::simulation::DistributedSimulation;
use contactroll_dynamics::distributed::{static_equilibrium, Winder};
use contactroll_dynamics::simulation::SetPoints;
use contactroll_dynamics::{Config, CoreError};

use crate::{batch, NumericalError};

fn value_error(e: CoreError) -> PyErr {
    match e {
        e @ CoreError::NonFinite { .. } => NumericalError::new_err(e.to_string()),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// The distributed winder of `config_json` at winding time `t` (default `time.start`)
/// pressed by the total force `force` (N): bending lines, line load, drive forces, opened
/// stretches.
#[pyfunction]
#[pyo3(signature = (config_json, force, t=None))]
fn distributed_static<'py>(
    py: Python<'py>,
    config_json: &str,
    force: f64,
    t: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = Config::from_json(config_json).map_err(value_error)?;
    let t = t.unwrap_or(config.time.start);
    let winder = Winder::new(&config, t).map_err(value_error)?;
    let s = static_equilibrium(&winder, force).map_err(value_error)?;
    let d = PyDict::new_bound(py);
    d.set_item("y", s.y)?;
    d.set_item("contact_roll", s.contact_roll)?;
    d.set_item("mill_roll", s.mill_roll)?;
    d.set_item("shaft", s.shaft)?;
    d.set_item("penetration", s.penetration)?;
    d.set_item("line_load", s.line_load)?;
    d.set_item("drive_forces", s.drive_forces.to_vec())?;
    d.set_item("nip_force", s.nip_force)?;
    d.set_item("open_stretches", s.open_stretches.to_vec())?;
    d.set_item("opened_length", s.opened_length)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("contact_roll_mass", winder.contact_roll_mass)?;
    d.set_item("mill_roll_mass", winder.mill_roll_mass)?;
    d.set_item("line_stiffness", winder.line_stiffness)?;
    Ok(d)
}

/// A compiled distributed scenario: build once from the core config (JSON), run, linearise.
#[pyclass]
struct DistributedSimulator {
    config: Config,
    plant: Plant,
    coupling: Coupling,
}

/// `data` (row-major, `cols` per row) as a 2-D array.
fn matrix<'py>(py: Python<'py>, cols: usize, data: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = data.len().checked_div(cols).unwrap_or(0);
    data.to_pyarray_bound(py).reshape([rows, cols])
}

/// What a distributed run gives beyond the lumped run's output: the line's open fraction as a
/// column, the node recording (`nodes`: t, y, both rolls' displacements and the line load per
/// node) and the reduction's statistics.
pub(crate) fn add_outputs<'py>(
    py: Python<'py>,
    sim: &DistributedSimulation,
    out: &Bound<'py, PyDict>,
    columns: &Bound<'py, PyDict>,
    stats: &Bound<'py, PyDict>,
) -> PyResult<()> {
    columns.set_item(
        "open_fraction",
        PyArray1::from_slice_bound(py, &sim.open_fraction),
    )?;
    let nodes = PyDict::new_bound(py);
    let rec = &sim.nodes;
    nodes.set_item("t", PyArray1::from_slice_bound(py, &rec.t))?;
    nodes.set_item("y", PyArray1::from_slice_bound(py, &sim.plant.winder.y))?;
    let n = sim.plant.nodes;
    nodes.set_item("contact_roll", matrix(py, n, &rec.contact_roll)?)?;
    nodes.set_item("mill_roll", matrix(py, n, &rec.mill_roll)?)?;
    nodes.set_item("line_load", matrix(py, n, &rec.line_load)?)?;
    out.set_item("nodes", nodes)?;
    stats.set_item("substeps", sim.substeps)?;
    stats.set_item("reduced_coordinates", sim.plant.r)?;
    Ok(())
}

#[pymethods]
impl DistributedSimulator {
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let config = Config::from_json(config_json).map_err(value_error)?;
        let sim = DistributedSimulation::new(&config).map_err(value_error)?;
        Ok(DistributedSimulator {
            coupling: sim.coupling,
            plant: sim.plant,
            config,
        })
    }

    /// Run the whole span. `progress(fraction)` is called about 100 times.
    #[pyo3(signature = (progress=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        progress: Option<PyObject>,
    ) -> PyResult<Bound<'py, PyDict>> {
        // The GIL released while the model is built (FE assembly, modal reduction) and while
        // the core steps, as the lumped run.
        let config = &self.config;
        let mut sim = py
            .allow_threads(|| DistributedSimulation::new(config))
            .map_err(value_error)?;
        let started = std::time::Instant::now();
        crate::run_releasing_the_gil(py, progress.as_ref(), |cb| sim.run(cb))?
            .map_err(value_error)?;
        let wall = started.elapsed().as_secs_f64();
        let out = PyDict::new_bound(py);
        let columns = batch::columns(py, &sim.recorder.data)?;
        out.set_item("columns", &columns)?;
        let events = batch::events(py, &sim.events, Some(&sim.event_positions))?;
        out.set_item("events", events)?;
        let split = contactroll_dynamics::parallel::Split::default();
        let stats = batch::stats(py, &sim.stats, sim.exact.exact_samples, &split, wall)?;
        add_outputs(py, &sim, &out, &columns, &stats)?;
        out.set_item("stats", stats)?;
        Ok(out)
    }

    /// Continuous state matrix (2r × 2r, [q, q̇]) with the whole line closed and the drives'
    /// damping as ideal velocity feedback with the B_L in force at t (or `damping_constant`).
    #[pyo3(signature = (t, damping=true, damping_constant=None))]
    fn linearised<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        damping: bool,
        damping_constant: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b =
            damping_constant.unwrap_or_else(|| SetPoints::at(&self.config, t).damping_in_force());
        let d = self.config.distributed.as_ref();
        let (b_r, k_r) = d.map_or((0.0, 0.0), |d| (d.rocking_damping, d.rocking_stiffness));
        let mut plant = self.plant.clone();
        plant.on_sample(t, 0);
        let (b, b_r) = if damping { (b, b_r) } else { (0.0, 0.0) };
        let a = linearised(&plant, self.coupling, b, b_r, k_r);
        matrix(py, a.n, &a.a)
    }

    /// The plant linearised with the whole line closed at winding time `t`
    /// (`Plant::linearise`): ẋ = a·x + b·[f_tending, f_drive] + e·[d, ḋ] over x = [q, q̇],
    /// the motor forces without the current loop (N, pressing), each excitation's value d and
    /// rate; output rows over x: `encoder` (2), `rocking`, `gap` and `line_force` per node,
    /// `centre` (x_w, x_cw, x_s, x_p); `gap_input` (nodes × excitations) the surface
    /// excitations' direct share of each node's penetration.
    fn linearised_plant<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        let mut plant = self.plant.clone();
        plant.on_sample(t, 0);
        let lin = plant.linearise();
        let n = lin.a.n;
        let ne = plant.excitations.len();
        let d = PyDict::new_bound(py);
        d.set_item("a", matrix(py, n, &lin.a.a)?)?;
        d.set_item("b", matrix(py, 2, &lin.b)?)?;
        d.set_item("e", matrix(py, 2 * ne, &lin.e)?.reshape([n, 2 * ne])?)?;
        d.set_item("encoder", matrix(py, n, &lin.encoder.concat())?)?;
        d.set_item("rocking", PyArray1::from_slice_bound(py, &lin.rocking))?;
        d.set_item("gap", matrix(py, n, &lin.gap)?)?;
        d.set_item("line_force", matrix(py, n, &lin.line_force)?)?;
        d.set_item("centre", matrix(py, n, &lin.centre.concat())?)?;
        let nodes = plant.nodes;
        d.set_item(
            "gap_input",
            matrix(py, ne.max(1), &lin.gap_input)?.reshape([nodes, ne])?,
        )?;
        d.set_item(
            "node_stiffness",
            PyArray1::from_slice_bound(py, &lin.node_stiffness),
        )?;
        d.set_item(
            "node_damping",
            PyArray1::from_slice_bound(py, &lin.node_damping),
        )?;
        d.set_item("y", PyArray1::from_slice_bound(py, &plant.winder.y))?;
        Ok(d)
    }

    /// Rows (nodes × r) mapping the reduced coordinates q onto the contact roll's and the
    /// mill roll's node displacements, and the node positions y (m).
    fn node_rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new_bound(py);
        d.set_item("y", self.plant.winder.y.clone())?;
        let r = self.plant.r;
        d.set_item("contact_roll", matrix(py, r, &self.plant.contact_rows)?)?;
        d.set_item("mill_roll", matrix(py, r, &self.plant.mill_rows)?)?;
        Ok(d)
    }

    /// The set points in force at time `t`.
    fn set_points<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        let sp = SetPoints::at(&self.config, t);
        let d = PyDict::new_bound(py);
        d.set_item("force_set", sp.force_set)?;
        d.set_item("damping_constant", sp.damping_constant)?;
        d.set_item("damping_enabled", sp.damping_enabled)?;
        Ok(d)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<DistributedSimulator>()?;
    m.add_function(wrap_pyfunction!(distributed_static, m)?)
}
