//! Bindings of the distributed model (crate::distributed): the static equilibrium for
//! `contactroll analyse static`. No logic here.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use contactroll_dynamics::distributed::{static_equilibrium, Winder};
use contactroll_dynamics::{Config, CoreError};

fn value_error(e: CoreError) -> PyErr {
    PyValueError::new_err(e.to_string())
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(distributed_static, m)?)
}
