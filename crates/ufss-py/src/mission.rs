//! Binding of the mission- and scenario-file checks: `ufss._core.check_mission(path) -> dict`
//! and `check_scenario(path, mission=None) -> dict`, raising
//! `MissionFileError` with every problem (file:line: key: what is wrong; what is allowed).
//! Converts and delegates to `ufss_sim::mission`.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;
use ufss_flight::probe::{Channel, Signal};
use ufss_sim::mission::scenario::load_scenario;
use ufss_sim::mission::{load_mission, Mission, CONTROLLER_FILE_KEYS};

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
    d.set_item("description", &m.description)?;
    d.set_item("waypoints", s.waypoints)?;
    d.set_item("waypoint_names", &m.waypoint_names)?;
    d.set_item("timed_segments", s.timed_segments)?;
    d.set_item("commands", s.commands)?;
    d.set_item("track_length_m", s.track_length_m)?;
    d.set_item("deepest_command_m", s.deepest_command_m)?;
    d.set_item("popup_waypoints", s.popup_waypoints)?;
    d.set_item("popup_interval_s", s.popup_interval_s)?;
    d.set_item("time_limit_s", s.time_limit_s)?;
    d.set_item("max_depth_m", s.max_depth_m)?;
    d.set_item("region_vertices", m.table.safety.region.len())?;
    d.set_item("probes", probes(py, &m)?)?;
    d.set_item("controller", controller(py, &m)?)?;
    Ok(d)
}

/// The probing legs of a mission: one dict per waypoint leg or timed segment with a probe
/// (`where`: `waypoint[2]` / `timed[1]`, `name`, `channel`, `signal`, `amplitude_deg`, and
/// `period_s` or `bit_s`, `register`, `seed`).
fn probes<'py>(py: Python<'py>, m: &Mission) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let legs = m
        .table
        .waypoints
        .as_slice()
        .iter()
        .zip(&m.waypoint_names)
        .enumerate()
        .map(|(i, (w, n))| (format!("waypoint[{}]", i + 1), n.clone(), w.probe))
        .chain(
            m.table
                .segments
                .as_slice()
                .iter()
                .enumerate()
                .map(|(i, g)| (format!("timed[{}]", i + 1), String::new(), g.probe)),
        );
    let mut out = vec![];
    for (at, name, p) in legs {
        let Some(p) = p else { continue };
        let d = PyDict::new(py);
        d.set_item("where", at)?;
        d.set_item("name", name)?;
        d.set_item(
            "channel",
            match p.channel {
                Channel::Elevator => "elevator",
                Channel::Rudder => "rudder",
            },
        )?;
        d.set_item("amplitude_deg", p.amplitude_rad.to_degrees())?;
        match p.signal {
            Signal::Square { period_s } => {
                d.set_item("signal", "square")?;
                d.set_item("period_s", period_s)?;
            }
            Signal::Prbs {
                bit_s,
                register,
                seed,
            } => {
                d.set_item("signal", "prbs")?;
                d.set_item("bit_s", bit_s)?;
                d.set_item("register", register)?;
                d.set_item("seed", seed)?;
            }
        }
        out.push(d);
    }
    Ok(out)
}

/// The mission's `[controller]` table (`None` without one): `law`, `line` and `files`, a
/// dict key -> `{"kind", "value", "line"}` of the files as written (not resolved).
fn controller<'py>(py: Python<'py>, m: &Mission) -> PyResult<Option<Bound<'py, PyDict>>> {
    let Some(c) = &m.controller else {
        return Ok(None);
    };
    let d = PyDict::new(py);
    d.set_item("law", c.law())?;
    d.set_item("line", c.line())?;
    let files = PyDict::new(py);
    for f in c.files() {
        let e = PyDict::new(py);
        e.set_item("kind", f.kind())?;
        e.set_item("value", f.value())?;
        e.set_item("line", f.line())?;
        files.set_item(f.key(), e)?;
    }
    d.set_item("files", files)?;
    Ok(Some(d))
}

/// Parse and validate a scenario file, against the mission file `mission` when given (a
/// new-depth command beyond its maximum depth is refused); return its summary as a dict.
#[pyfunction]
#[pyo3(signature = (path, mission=None))]
fn check_scenario<'py>(
    py: Python<'py>,
    path: &str,
    mission: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = match mission {
        Some(p) => {
            Some(load_mission(Path::new(p)).map_err(|e| MissionFileError::new_err(e.to_string()))?)
        }
        None => None,
    };
    let s = load_scenario(Path::new(path), m.as_ref())
        .map_err(|e| MissionFileError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("name", &s.name)?;
    d.set_item("description", &s.description)?;
    d.set_item("current_ne_m_s", s.current_ne.to_vec())?;
    d.set_item(
        "receiver",
        s.receiver.map(|r| format!("{r:?}").to_lowercase()),
    )?;
    d.set_item("faults", s.faults.len())?;
    d.set_item(
        "fault_kinds",
        s.faults.iter().map(|f| f.kind.name()).collect::<Vec<_>>(),
    )?;
    d.set_item("fin_faults", s.fin_faults.len())?;
    d.set_item("changes", s.changes.len())?;
    d.set_item(
        "change_terms",
        s.changes
            .iter()
            .map(|c| c.perturbation.describe())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("acoustic_commands", s.acoustic.commands.len())?;
    d.set_item(
        "acoustic_vocabulary",
        s.acoustic
            .commands
            .iter()
            .map(|c| c.command.name())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("loss_probability", s.acoustic.loss_probability)?;
    d.set_item("bit_error_probability", s.acoustic.bit_error_probability)?;
    d.set_item("sound_speed_m_s", s.acoustic.sound_speed_m_s)?;
    d.set_item("warnings", &s.warnings)?;
    Ok(d)
}

/// Add the mission functions and exception to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_mission, m)?)?;
    m.add_function(wrap_pyfunction!(check_scenario, m)?)?;
    // (key, kind, laws) of the files a mission's [controller] table and `ufss run` take.
    m.add(
        "CONTROLLER_FILE_KEYS",
        CONTROLLER_FILE_KEYS
            .iter()
            .map(|&(k, kind, laws)| (k, kind, laws.to_vec()))
            .collect::<Vec<_>>(),
    )?;
    m.add("MissionFileError", m.py().get_type::<MissionFileError>())?;
    Ok(())
}
