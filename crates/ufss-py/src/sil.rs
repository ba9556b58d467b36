//! Binding of the software-in-the-loop run (seed paper, Fig. 2; `ufss_sim::sil`):
//! `ufss._core.run_mission(mission, vehicle, seed, fix, current_ne, duration_limit_s, step_s,
//! ccs_dt_s, scenario, progress, overrides, perturb) -> dict`. Converts and delegates; the run
//! itself is released
//! from the GIL, which is taken back only to call the progress callback.

use crate::mission::MissionFileError;
use crate::vehicle::VehicleFileError;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::Path;
use ufss_sim::ident::ModelSpec;
use ufss_sim::mission::load_mission;
use ufss_sim::mission::scenario::{load_scenario_with, Receiver};
use ufss_sim::schedule::controller::Controller;
use ufss_sim::sil::controller::{ControllerChoice, Loops, StcFiles, CONTROLLERS, LOOPS};
use ufss_sim::sil::{run_mission_observed, SilError, SilOptions, Word, COLUMNS, NCOL, WORDS};
use ufss_sim::vehicle::load_vehicle;

/// Fly the mission file `mission` on the vehicle `vehicle` (shipped name or TOML path) with
/// the flight CCS, in the world of the scenario file `scenario` (current, receiver, faults,
/// acoustic commands; none: calm water, OMEGA). `fix` ("omega", the paper's receiver, or
/// "gps") and `current_ne` (m/s) override the scenario's when given. `progress(t_s, limit_s)`
/// is called every 600 cycles; an exception it raises (KeyboardInterrupt) stops the run and
/// is raised again. `overrides` (`[(key, value)]`, TOML values) set dotted scenario keys on top
/// of the scenario file (`ufss run --set`). `perturb` ((term, value) pairs in SI,
/// `ufss_sim::vehicle::perturb`) perturbs the vehicle; none: the vehicle as its file says.
/// Returns a dict with
/// "names", "units", "data" (rows by CCS cycle), "events" (list of dicts), "summary" (dict),
/// "mission" (name) and "waypoints" (list of dicts: name, lat_deg, lon_deg, depth_m).
/// `controller` (`SIL_CONTROLLERS`): "classical" (Phase I), or "lqg", "adaptive",
/// "adaptive-online" with `model` and `controller_file` (paths; `design_model`: design the
/// fixed LQG on this model file instead, the oracle; `schedule`: the `schedule.ufss` file or
/// its folder for "adaptive", else computed from the controller file) for the depth loop and
/// `heading_model`, `heading_controller_file` for the heading loop; `loops`
/// (`SIL_LOOPS`, default both): the loops the Phase II controller flies, the others stay on
/// Phase I. The Phase II telemetry columns are returned only for those controllers. `word`
/// (`SIL_WORDS`): the word the CCS flies in, "f64" or "f32" (the configuration validated in
/// f64, then cast and validated again; the dict's "word" says which flew).
#[pyfunction]
#[pyo3(signature = (mission, vehicle, seed=0, fix=None, current_ne=None,
    duration_limit_s=None, step_s=0.1, ccs_dt_s=1.0, scenario=None, progress=None,
    overrides=None, perturb=None, controller="classical", model=None, controller_file=None,
    design_model=None, schedule=None, heading_model=None, heading_controller_file=None,
    loops=None, word="f64"))]
#[allow(clippy::too_many_arguments)]
fn run_mission<'py>(
    py: Python<'py>,
    mission: &str,
    vehicle: &str,
    seed: u64,
    fix: Option<&str>,
    current_ne: Option<(f64, f64)>,
    duration_limit_s: Option<f64>,
    step_s: f64,
    ccs_dt_s: f64,
    scenario: Option<&str>,
    progress: Option<Py<PyAny>>,
    overrides: Option<Vec<(String, String)>>,
    perturb: Option<Vec<(String, f64)>>,
    controller: &str,
    model: Option<&str>,
    controller_file: Option<&str>,
    design_model: Option<&str>,
    schedule: Option<&str>,
    heading_model: Option<&str>,
    heading_controller_file: Option<&str>,
    loops: Option<Vec<String>>,
    word: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let word = Word::parse(word).map_err(PyValueError::new_err)?;
    let m =
        load_mission(Path::new(mission)).map_err(|e| MissionFileError::new_err(e.to_string()))?;
    let v = load_vehicle(vehicle).map_err(|e| VehicleFileError::new_err(e.to_string()))?;
    let v = crate::vehicle::perturbed(v, perturb)?;
    let mut o = SilOptions {
        seed,
        duration_limit_s,
        step_s,
        ccs_dt_s,
        word,
        ..SilOptions::default()
    };
    let sc = load_scenario_with(
        scenario.map(Path::new),
        &overrides.unwrap_or_default(),
        Some(&m),
    )
    .map_err(|e| MissionFileError::new_err(e.to_string()))?;
    sc.apply(&mut o);
    ufss_sim::sil::world::check_on_vehicle(&v, &o).map_err(MissionFileError::new_err)?;
    if let Some(f) = fix {
        let r = match f {
            "omega" => Receiver::Omega,
            "gps" => Receiver::Gps,
            other => {
                return Err(PyValueError::new_err(format!(
                    "fix: {other:?} is not one of 'omega', 'gps'"
                )))
            }
        };
        o.sensors.fixes = vec![r.spec()];
    }
    if let Some((n, e)) = current_ne {
        o.current_ne = [n, e];
    }
    let depth = LoopPaths {
        model,
        controller_file,
        design_model,
        schedule,
    };
    let heading = LoopPaths {
        model: heading_model,
        controller_file: heading_controller_file,
        design_model: None,
        schedule: None,
    };
    o.controller = controller_choice(controller, &depth, &heading, loops.as_deref())?;
    // The Phase II files are checked before the run: their errors name the file.
    o.controller
        .prepare(&ufss_flight::ccs::CcsConfig::<f64>::nominal(ccs_dt_s))
        .map_err(MissionFileError::new_err)?;
    let table = m.table;
    let mut raised: Option<PyErr> = None;
    let result = py.detach(|| {
        run_mission_observed(&table, &v, &o, &mut |t, limit| match &progress {
            Some(cb) => Python::attach(|py| match cb.call1(py, (t, limit)) {
                Ok(_) => true,
                Err(e) => {
                    raised = Some(e);
                    false
                }
            }),
            None => true,
        })
    });
    let r = match result {
        Ok(r) => r,
        Err(SilError::Cancelled { .. }) if raised.is_some() => {
            return Err(raised.take().expect("checked"))
        }
        Err(e) => return Err(PyValueError::new_err(e.to_string())),
    };
    let out = PyDict::new(py);
    // The Phase II columns only for runs a Phase II controller flew.
    let columns: Vec<usize> = (0..NCOL).filter(|&i| r.includes(i)).collect();
    out.set_item(
        "names",
        columns.iter().map(|&i| COLUMNS[i].0).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "units",
        columns.iter().map(|&i| COLUMNS[i].1).collect::<Vec<_>>(),
    )?;
    let data = Array2::from_shape_fn((r.rows.len(), columns.len()), |(i, j)| {
        r.rows[i][columns[j]]
    });
    out.set_item("data", data.into_pyarray(py))?;
    let events = PyList::empty(py);
    for e in &r.events {
        let d = PyDict::new(py);
        d.set_item("t_s", e.t_s)?;
        d.set_item("kind", e.kind.name())?;
        d.set_item("index", e.index)?;
        d.set_item("detail", &e.detail)?;
        events.append(d)?;
    }
    out.set_item("events", events)?;
    let s = &r.summary;
    let d = PyDict::new(py);
    d.set_item("waypoints_total", s.waypoints_total)?;
    d.set_item("waypoints_captured", s.waypoints_captured)?;
    d.set_item("waypoints_passed", s.waypoints_passed)?;
    d.set_item("waypoints_skipped", s.waypoints_skipped)?;
    d.set_item("acoustic_sent", s.acoustic_sent)?;
    d.set_item("acoustic_acted", s.acoustic_acted)?;
    d.set_item("acoustic_replies", s.acoustic_replies)?;
    d.set_item("completed", s.completed)?;
    d.set_item("abort", s.abort.map(|b| format!("{b:?}")))?;
    d.set_item("surfaced", s.surfaced)?;
    d.set_item("mission_time_s", s.mission_time_s)?;
    d.set_item("max_depth_m", s.max_depth_m)?;
    d.set_item("final_position_error_m", s.final_position_error_m)?;
    d.set_item(
        "final_distance_to_recovery_m",
        // None without waypoints (no recovery point), not NaN: summary.json stays JSON.
        (!s.final_distance_to_recovery_m.is_nan()).then_some(s.final_distance_to_recovery_m),
    )?;
    d.set_item(
        "completion_distance_to_recovery_m",
        s.completion_distance_to_recovery_m,
    )?;
    d.set_item("fixes_accepted", s.fixes_accepted)?;
    d.set_item("fixes_rejected", s.fixes_rejected)?;
    d.set_item("dr_error_percent_max", s.dr_error_percent_max)?;
    d.set_item("dr_error_percent_mean", s.dr_error_percent_mean)?;
    d.set_item("current_estimate_ne_m_s", s.current_estimate_ne.to_vec())?;
    d.set_item("current_truth_ne_m_s", s.current_truth_ne.to_vec())?;
    d.set_item("distance_run_m", s.distance_run_m)?;
    // The receiver's one-sigma error per axis (m), for the fix covariance in run.mcap.
    d.set_item("fix_sigma_m", o.sensors.fixes.first().map(|f| f.sigma_m))?;
    out.set_item("summary", d)?;
    out.set_item("mission", &m.name)?;
    out.set_item("scenario", &sc.name)?;
    out.set_item("word", r.word.name())?;
    // The receiver's kind (a scenario may change its CEP, not what it is).
    let fix_name = o.sensors.fixes.first().map_or("none", |f| f.name);
    out.set_item("fix", fix_name)?;
    out.set_item("current_ne_m_s", o.current_ne.to_vec())?;
    let wps = PyList::empty(py);
    for (i, w) in m.table.waypoints.as_slice().iter().enumerate() {
        let d = PyDict::new(py);
        d.set_item("name", m.waypoint_names.get(i).cloned().unwrap_or_default())?;
        d.set_item("lat_deg", w.position.lat_deg())?;
        d.set_item("lon_deg", w.position.lon_deg())?;
        d.set_item("depth_m", w.depth_m)?;
        d.set_item("capture_radius_m", w.capture_radius_m)?;
        wps.append(d)?;
    }
    out.set_item("waypoints", wps)?;
    Ok(out)
}

/// One loop's Phase II file paths.
struct LoopPaths<'a> {
    model: Option<&'a str>,
    controller_file: Option<&'a str>,
    design_model: Option<&'a str>,
    schedule: Option<&'a str>,
}

/// The depth and heading laws of a run from the controller name, the loops it flies
/// (default both) and each loop's Phase II files (paths; the Python side resolves shipped
/// names and supplies the defaults).
fn controller_choice(
    name: &str,
    depth: &LoopPaths,
    heading: &LoopPaths,
    loops: Option<&[String]>,
) -> PyResult<ControllerChoice> {
    let load_model = |p: &str| {
        ModelSpec::from_file(Path::new(p)).map_err(|e| MissionFileError::new_err(e.to_string()))
    };
    let flies = |l: &str| loops.is_none_or(|ls| ls.iter().any(|x| x == l));
    if let Some(ls) = loops {
        if let Some(bad) = ls.iter().find(|l| !LOOPS.contains(&l.as_str())) {
            return Err(PyValueError::new_err(format!(
                "loops: {bad:?} is not a loop; allowed: {}",
                LOOPS.join(", ")
            )));
        }
        if ls.is_empty() {
            return Err(PyValueError::new_err(format!(
                "loops: give at least one of {}",
                LOOPS.join(", ")
            )));
        }
    }
    let files = |which: &str, p: &LoopPaths| -> PyResult<Option<StcFiles>> {
        if !flies(which) {
            return Ok(None);
        }
        let (Some(m), Some(c)) = (p.model, p.controller_file) else {
            return Err(PyValueError::new_err(format!(
                "controller {name:?}: give the {which} loop's model and controller file"
            )));
        };
        Ok(Some(StcFiles {
            model: load_model(m)?,
            controller: Controller::from_file(Path::new(c))
                .map_err(|e| MissionFileError::new_err(e.to_string()))?,
            design_model: p.design_model.map(load_model).transpose()?,
            schedule: p.schedule.map(load_schedule).transpose()?,
        }))
    };
    let both = || -> PyResult<Loops> {
        Ok(Loops {
            depth: files("depth", depth)?,
            heading: files("heading", heading)?,
        })
    };
    match name {
        "classical" => Ok(ControllerChoice::Classical),
        "lqg" => Ok(ControllerChoice::Lqg(both()?)),
        "adaptive" => Ok(ControllerChoice::Adaptive(both()?)),
        "adaptive-online" => Ok(ControllerChoice::AdaptiveOnline(both()?)),
        other => Err(PyValueError::new_err(format!(
            "controller {other:?}: allowed: {}",
            CONTROLLERS.join(", ")
        ))),
    }
}

/// A schedule file (`schedule.ufss`) or the folder `ufss schedule` wrote it into.
fn load_schedule(p: &str) -> PyResult<ufss_sim::schedule::Schedule> {
    let mut path = std::path::PathBuf::from(p);
    if path.is_dir() {
        path.push("schedule.ufss");
    }
    let file = path.display().to_string();
    let bytes = std::fs::read(&path)
        .map_err(|e| MissionFileError::new_err(format!("{file}: cannot read: {e}")))?;
    ufss_sim::schedule::format::decode(&bytes, &file)
        .map_err(|e| MissionFileError::new_err(e.to_string()))
}

/// Add the software-in-the-loop function to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_mission, m)?)?;
    m.add("SIL_CONTROLLERS", CONTROLLERS.to_vec())?;
    m.add("SIL_LOOPS", LOOPS.to_vec())?;
    m.add("SIL_WORDS", WORDS.to_vec())?;
    Ok(())
}
