//! Binding of the mission-file check: `ufss._core.check_mission(path) -> dict`, raising
//! `MissionFileError` with every problem (file:line: key: what is wrong; what is allowed).
//! Converts and delegates to `ufss_sim::mission`.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;
use ufss_sim::mission::load_mission;

create_exception!(
    _core,
    MissionFileError,
    PyValueError,
    "A mission file was refused: one line per problem, naming the file, line, key and what is allowed."
);

/// Parse and validate a mission file; return its summary as a dict (SI units and counts).
#[pyfunction]
fn check_mission<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let m = load_mission(Path::new(path)).map_err(|e| MissionFileError::new_err(e.to_string()))?;
    let s = m.summary();
    let d = PyDict::new(py);
    d.set_item("name", s.name)?;
    d.set_item("description", m.description)?;
    d.set_item("waypoints", s.waypoints)?;
    d.set_item("waypoint_names", m.waypoint_names)?;
    d.set_item("timed_segments", s.timed_segments)?;
    d.set_item("commands", s.commands)?;
    d.set_item("track_length_m", s.track_length_m)?;
    d.set_item("deepest_command_m", s.deepest_command_m)?;
    d.set_item("popup_waypoints", s.popup_waypoints)?;
    d.set_item("popup_interval_s", s.popup_interval_s)?;
    d.set_item("time_limit_s", s.time_limit_s)?;
    d.set_item("max_depth_m", s.max_depth_m)?;
    d.set_item("region_vertices", m.table.safety.region.len())?;
    Ok(d)
}

/// Add the mission functions and exception to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_mission, m)?)?;
    m.add("MissionFileError", m.py().get_type::<MissionFileError>())?;
    Ok(())
}
