//! Bindings of the Phase II identifier (`ufss-sim::ident`): identification from a CSV path or
//! named numpy columns, the Fig. 10 scenario, the simulator and the studies. Everything runs
//! with the GIL released; results come back as dicts of numpy arrays, wrapped by
//! `ufss.identify`.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLike1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use ufss_flight::ident::Scheme;
use ufss_sim::ident::scenarios::{
    consistency_study, scenario_model, wild_point_study, wordlength_study, StudyRun,
};
use ufss_sim::ident::simulate::ufss_quantization;
use ufss_sim::ident::{
    fig10, from_columns, identify, read_csv, simulate, write_csv, write_history_csv, Covariance,
    Excitation, Fig10Options, IdentifyResult, ModelSpec, RunOptions, Scalar, SimOptions, Trim,
    WildPoints,
};

create_exception!(
    _core,
    IdentInputError,
    PyException,
    "A model file, log or option the identifier cannot use (the message names file, line, \
     column or key)."
);

fn input_err(e: impl std::fmt::Display) -> PyErr {
    IdentInputError::new_err(e.to_string())
}

fn load_model(path: &str) -> PyResult<ModelSpec> {
    ModelSpec::from_file(Path::new(path)).map_err(input_err)
}

fn opt_get<'py>(o: Option<&Bound<'py, PyDict>>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    match o {
        Some(d) => d.get_item(key),
        None => Ok(None),
    }
}

fn run_options(spec: &ModelSpec, o: Option<&Bound<'_, PyDict>>) -> PyResult<RunOptions> {
    let mut ro = RunOptions::for_model(spec);
    if let Some(d) = o {
        for k in d.keys() {
            let k: String = k.extract()?;
            let allowed = [
                "scheme",
                "covariance",
                "dtype",
                "gate_sigma",
                "holdout",
                "horizon_s",
                "trim",
                "fixed",
                "parameter_values",
            ];
            if !allowed.contains(&k.as_str()) {
                return Err(input_err(format!(
                    "option `{k}` is not known; allowed: {}",
                    allowed.join(", ")
                )));
            }
        }
    }
    if let Some(v) = opt_get(o, "scheme")? {
        ro.id.scheme = match v.extract::<String>()?.as_str() {
            "batch" => Scheme::BatchSequential,
            "per_measurement" => Scheme::PerMeasurement,
            s => {
                return Err(input_err(format!(
                    "scheme `{s}`: allowed 'batch', 'per_measurement'"
                )))
            }
        };
    }
    if let Some(v) = opt_get(o, "covariance")? {
        ro.id.covariance = match v.extract::<String>()?.as_str() {
            "ud" => Covariance::Ud,
            "conventional" => Covariance::Conventional,
            "joseph" => Covariance::Joseph,
            s => {
                return Err(input_err(format!(
                    "covariance `{s}`: allowed 'ud', 'conventional', 'joseph'"
                )))
            }
        };
    }
    if let Some(v) = opt_get(o, "dtype")? {
        ro.id.scalar = match v.extract::<String>()?.as_str() {
            "f64" => Scalar::F64,
            "f32" => Scalar::F32,
            s => return Err(input_err(format!("dtype `{s}`: allowed 'f64', 'f32'"))),
        };
    }
    if let Some(v) = opt_get(o, "gate_sigma")? {
        ro.id.gate_sigma = if v.is_none() {
            None
        } else {
            let g: f64 = v.extract()?;
            if !(g.is_finite() && g > 0.0) {
                return Err(input_err("gate_sigma must be finite and > 0, or None"));
            }
            Some(g)
        };
    }
    if let Some(v) = opt_get(o, "holdout")? {
        ro.holdout_fraction = v.extract()?;
    }
    if let Some(v) = opt_get(o, "horizon_s")? {
        ro.fit_horizon_s = v.extract()?;
    }
    if let Some(v) = opt_get(o, "trim")? {
        ro.trim = match v.extract::<String>()?.as_str() {
            "none" => Trim::None,
            "mean" => Trim::Mean,
            s => return Err(input_err(format!("trim `{s}`: allowed 'none', 'mean'"))),
        };
    }
    Ok(ro)
}

fn opt_list(py: Python<'_>, v: &[Option<f64>]) -> PyResult<Py<PyList>> {
    Ok(PyList::new(py, v.iter().copied())?.unbind())
}

fn result_dict<'py>(py: Python<'py>, r: IdentifyResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let np = r.names.len();
    let n = r.history.t.len();
    d.set_item("names", &r.names)?;
    d.set_item("outputs", &r.outputs)?;
    d.set_item("estimate", r.estimate.into_pyarray(py))?;
    d.set_item("sigma", r.sigma.into_pyarray(py))?;
    let bad = |_| PyValueError::new_err("shape mismatch");
    d.set_item(
        "covariance",
        Array2::from_shape_vec((np, np), r.covariance)
            .map_err(bad)?
            .into_pyarray(py),
    )?;
    d.set_item("history_t", r.history.t.into_pyarray(py))?;
    let flat = |v: Vec<Vec<f64>>| v.into_iter().flatten().collect::<Vec<f64>>();
    d.set_item(
        "history_estimate",
        Array2::from_shape_vec((np, n), flat(r.history.estimate))
            .map_err(bad)?
            .into_pyarray(py),
    )?;
    d.set_item(
        "history_sigma",
        Array2::from_shape_vec((np, n), flat(r.history.sigma))
            .map_err(bad)?
            .into_pyarray(py),
    )?;
    d.set_item("rejected", r.rejected)?;
    d.set_item("rejected_by_output", &r.rejected_by_output)?;
    let rt = PyList::empty(py);
    for v in r.rejected_times {
        rt.append(v.into_pyarray(py))?;
    }
    d.set_item("rejected_times", rt)?;
    let lists = |v: Vec<Vec<f64>>| -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for c in v {
            l.append(c.into_pyarray(py))?;
        }
        Ok(l)
    };
    d.set_item("reinit_times", lists(r.reinit_times)?)?;
    d.set_item("innovations", lists(r.innovations)?)?;
    d.set_item("t", r.t.into_pyarray(py))?;
    d.set_item("measured", lists(r.measured)?)?;
    d.set_item("inputs", lists(r.inputs)?)?;
    d.set_item("rows_used", r.rows_used)?;
    d.set_item("rows_holdout", r.rows_holdout)?;
    let fit = PyDict::new(py);
    fit.set_item("horizon_s", r.fit.horizon_s)?;
    fit.set_item("prediction_used", opt_list(py, &r.fit.prediction_used)?)?;
    fit.set_item(
        "prediction_holdout",
        opt_list(py, &r.fit.prediction_holdout)?,
    )?;
    fit.set_item("simulation_used", opt_list(py, &r.fit.simulation_used)?)?;
    fit.set_item(
        "simulation_holdout",
        opt_list(py, &r.fit.simulation_holdout)?,
    )?;
    fit.set_item("prediction", lists(r.fit.prediction)?)?;
    fit.set_item("simulation", lists(r.fit.simulation)?)?;
    d.set_item("fit", fit)?;
    d.set_item("failure", r.failure)?;
    Ok(d)
}

/// The model with the named free parameters' initial values replaced (option
/// `parameter_values = {name: value}`; with `fixed` the model is evaluated at these values).
fn with_parameter_values(mut spec: ModelSpec, v: &Bound<'_, PyAny>) -> PyResult<ModelSpec> {
    let d = v
        .cast::<PyDict>()
        .map_err(|_| input_err("parameter_values: a dict {parameter name: value} is required"))?;
    for (k, val) in d.iter() {
        let name: String = k.extract()?;
        let x: f64 = val
            .extract()
            .map_err(|_| input_err(format!("parameter_values: {name}: a number is required")))?;
        if !x.is_finite() {
            return Err(input_err(format!(
                "parameter_values: {name}: {x} is not finite"
            )));
        }
        let names: Vec<&str> = spec.parameters.iter().map(|p| p.name.as_str()).collect();
        let allowed = names.join(", ");
        match spec.parameters.iter_mut().find(|p| p.name == name) {
            Some(p) => p.initial = x,
            None => {
                return Err(input_err(format!(
                    "parameter_values: `{name}` is not a free parameter of the model; allowed: {allowed}"
                )))
            }
        }
    }
    Ok(spec)
}

/// identify(model_path, data, options=None, history_csv=None) -> dict
///
/// `data` is a CSV path or a dict of named 1-D columns. When `history_csv` is given, the
/// parameter history is also written there (by Rust, for speed).
#[pyfunction]
#[pyo3(signature = (model_path, data, options=None, history_csv=None))]
fn ident_identify<'py>(
    py: Python<'py>,
    model_path: &str,
    data: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
    history_csv: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut spec = load_model(model_path)?;
    if let Some(v) = opt_get(options, "parameter_values")? {
        spec = with_parameter_values(spec, &v)?;
    }
    if let Some(v) = opt_get(options, "fixed")? {
        if v.extract::<bool>()? {
            spec = spec.fixed();
        }
    }
    let ro = run_options(&spec, options)?;
    let log = if let Ok(path) = data.extract::<PathBuf>() {
        crate::interruptible(py, || read_csv(&path, &spec))?.map_err(input_err)?
    } else {
        let d = data.cast::<PyDict>().map_err(|_| {
            input_err("data: a CSV path or a dict of named columns (e.g. a DataFrame) is required")
        })?;
        let mut names = Vec::new();
        let mut cols = Vec::new();
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let arr: PyArrayLike1<'_, f64, AllowTypeChange> = v.extract().map_err(|_| {
                input_err(format!(
                    "column `{name}`: must be numeric (convertible to float)"
                ))
            })?;
            cols.push(arr.as_array().iter().copied().collect::<Vec<f64>>());
            names.push(name);
        }
        from_columns(&names, &cols, &spec, "<data>").map_err(input_err)?
    };
    let r = crate::interruptible(py, || identify(&spec, &log, &ro))?.map_err(input_err)?;
    if let Some(p) = history_csv {
        crate::interruptible(py, || write_history_csv(&p, &r))?
            .map_err(|e| input_err(format!("{}: {e}", p.display())))?;
    }
    result_dict(py, r)
}

/// ident_model_info(model_path) -> dict: what the diagnostics need of a model file: `states`,
/// `inputs`, `outputs`, `dt_s` (the fine step), `a` (A with every parameter at its initial
/// value), `a_file` (A as the file writes it: the nominal model), and per free parameter `names`, `initial`, `sigma` (the prior).
#[pyfunction]
fn ident_model_info<'py>(py: Python<'py>, model_path: &str) -> PyResult<Bound<'py, PyDict>> {
    let spec = load_model(model_path)?;
    let d = PyDict::new(py);
    d.set_item("states", &spec.states)?;
    d.set_item("inputs", &spec.inputs)?;
    d.set_item("outputs", &spec.outputs)?;
    d.set_item("dt_s", spec.dt())?;
    d.set_item("a", spec.fixed().a)?;
    d.set_item("a_file", spec.a.clone())?;
    let names: Vec<&str> = spec.parameters.iter().map(|p| p.name.as_str()).collect();
    d.set_item("names", names)?;
    let initial: Vec<f64> = spec.parameters.iter().map(|p| p.initial).collect();
    d.set_item("initial", initial)?;
    let sigma: Vec<f64> = spec.parameters.iter().map(|p| p.sigma).collect();
    d.set_item("sigma", sigma)?;
    Ok(d)
}

/// fig10(model_path, parameters, duration_s, seed, amplitude, period_s, quantize) -> dict
#[pyfunction]
#[pyo3(signature = (model_path, parameters, duration_s=600.0, seed=10, amplitude=2.0, period_s=60.0, quantize=true))]
#[allow(clippy::too_many_arguments)]
fn ident_fig10<'py>(
    py: Python<'py>,
    model_path: &str,
    parameters: Vec<String>,
    duration_s: f64,
    seed: u64,
    amplitude: f64,
    period_s: f64,
    quantize: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = load_model(model_path)?;
    let opt = Fig10Options {
        parameters,
        duration_s,
        seed,
        amplitude,
        period_s,
        quantize,
    };
    let r = crate::interruptible(py, || fig10(&spec, &opt))?.map_err(input_err)?;
    let d = result_dict(py, r.run)?;
    d.set_item("truth", r.truth.into_pyarray(py))?;
    d.set_item("convergence_s", r.convergence_s)?;
    d.set_item(
        "final_relative_error",
        r.final_relative_error.into_pyarray(py),
    )?;
    d.set_item("final_error_sigmas", r.final_error_sigmas.into_pyarray(py))?;
    Ok(d)
}

fn excitation(
    kind: &str,
    amplitude: f64,
    period_s: f64,
    f_min: f64,
    f_max: f64,
    seed: u64,
) -> PyResult<Excitation> {
    Ok(match kind {
        "square" => Excitation::Square {
            amplitude,
            period_s,
        },
        "prbs" => Excitation::Prbs {
            amplitude,
            bit_s: 0.44 / f_max,
            order: 10,
            seed: seed | 1,
        },
        "multisine" => Excitation::Multisine {
            amplitude,
            f_min_hz: f_min,
            f_max_hz: f_max,
            tones: 12,
        },
        "zero" => Excitation::Zero,
        s => {
            return Err(input_err(format!(
                "excitation `{s}`: allowed 'square', 'prbs', 'multisine', 'zero'"
            )))
        }
    })
}

/// simulate(model_path, duration_s, seed, excitation, amplitude, period_s, f_min_hz, f_max_hz,
/// quantize, wild_output, wild_fraction, wild_sigma, csv_path) -> dict
#[pyfunction]
#[pyo3(signature = (model_path, duration_s=600.0, seed=0, excitation="square", amplitude=2.0,
    period_s=60.0, f_min_hz=0.005, f_max_hz=0.1, quantize=true, wild_output=None,
    wild_fraction=0.02, wild_sigma=20.0, csv_path=None))]
#[allow(clippy::too_many_arguments)]
fn ident_simulate<'py>(
    py: Python<'py>,
    model_path: &str,
    duration_s: f64,
    seed: u64,
    excitation: &str,
    amplitude: f64,
    period_s: f64,
    f_min_hz: f64,
    f_max_hz: f64,
    quantize: bool,
    wild_output: Option<String>,
    wild_fraction: f64,
    wild_sigma: f64,
    csv_path: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = load_model(model_path)?;
    let ex = self::excitation(excitation, amplitude, period_s, f_min_hz, f_max_hz, seed)?;
    let wild = match wild_output {
        None => None,
        Some(o) => Some(WildPoints {
            output: spec.outputs.iter().position(|x| *x == o).ok_or_else(|| {
                input_err(format!(
                    "wild_output `{o}` is not an output; allowed: {}",
                    spec.outputs.join(", ")
                ))
            })?,
            fraction: wild_fraction,
            sigma_multiple: wild_sigma,
        }),
    };
    let opt = SimOptions {
        duration_s,
        excitation: vec![ex],
        seed,
        quantization: if quantize {
            ufss_quantization(&spec)
        } else {
            Vec::new()
        },
        wild,
        ..Default::default()
    };
    let data = crate::interruptible(py, || simulate(&spec, &opt))?.map_err(input_err)?;
    if let Some(p) = &csv_path {
        crate::interruptible(py, || write_csv(p, &spec, &data.t, &data.u, &data.z))?
            .map_err(|e| input_err(format!("{}: {e}", p.display())))?;
    }
    let d = PyDict::new(py);
    d.set_item("t", data.t.into_pyarray(py))?;
    let u = PyDict::new(py);
    for (n, v) in spec.inputs.iter().zip(data.u) {
        u.set_item(n, v.into_pyarray(py))?;
    }
    let z = PyDict::new(py);
    for (n, v) in spec.outputs.iter().zip(data.z) {
        z.set_item(n, v.into_pyarray(py))?;
    }
    let x = PyDict::new(py);
    for (n, v) in spec.states.iter().zip(data.x) {
        x.set_item(n, v.into_pyarray(py))?;
    }
    d.set_item("u", u)?;
    d.set_item("z", z)?;
    d.set_item("x", x)?;
    d.set_item("wild", data.wild)?;
    d.set_item("input_units", &spec.input_units)?;
    d.set_item("output_units", &spec.output_units)?;
    Ok(d)
}

fn study_runs<'py>(py: Python<'py>, runs: &[StudyRun]) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for r in runs {
        let d = PyDict::new(py);
        d.set_item("label", &r.label)?;
        d.set_item("estimate", &r.estimate)?;
        d.set_item("sigma", &r.sigma)?;
        d.set_item("relative_error", &r.relative_error)?;
        d.set_item("rejected", r.rejected)?;
        d.set_item("failure", r.failure.clone())?;
        l.append(d)?;
    }
    Ok(l)
}

/// study(model_path, kind, parameters, seeds, duration_s, ...) -> dict
///
/// `kind`: 'wild' (wild points: batch U-D vs per-measurement EKF), 'wordlength' (U-D f32/f64,
/// conventional f64/f32, Joseph f32 on one log), 'consistency' (final parameter NEES).
#[pyfunction]
#[pyo3(signature = (model_path, kind, parameters, seeds=1, duration_s=600.0, seed0=0,
    fraction=0.02, sigma_multiple=20.0, quantize=false, tau_s=None, output="depth".to_string(), fine_steps=None))]
#[allow(clippy::too_many_arguments)]
fn ident_study<'py>(
    py: Python<'py>,
    model_path: &str,
    kind: &str,
    parameters: Vec<String>,
    seeds: u64,
    duration_s: f64,
    seed0: u64,
    fraction: f64,
    sigma_multiple: f64,
    quantize: bool,
    tau_s: Option<f64>,
    output: String,
    fine_steps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = load_model(model_path)?;
    if seeds == 0 && kind != "wordlength" {
        return Err(input_err("seeds: 0; a study needs at least 1 seed"));
    }
    if seed0.checked_add(seeds).is_none() {
        return Err(input_err(format!(
            "seed0 {seed0} + seeds {seeds} overflows the 64-bit seed"
        )));
    }
    let (_, truth) = scenario_model(&spec, &parameters).map_err(input_err)?;
    let d = PyDict::new(py);
    d.set_item("truth", &truth)?;
    d.set_item("names", &parameters)?;
    match kind {
        "wild" => {
            let r = crate::interruptible(py, || {
                wild_point_study(
                    &spec,
                    &parameters,
                    seed0..seed0 + seeds,
                    duration_s,
                    fraction,
                    sigma_multiple,
                    &output,
                )
            })?
            .map_err(input_err)?;
            let l = PyList::empty(py);
            for (seed, n_wild, runs) in r {
                let e = PyDict::new(py);
                e.set_item("seed", seed)?;
                e.set_item("wild_points", n_wild)?;
                e.set_item("runs", study_runs(py, &runs)?)?;
                l.append(e)?;
            }
            d.set_item("seeds", l)?;
        }
        "wordlength" => {
            let r = crate::interruptible(py, || {
                wordlength_study(&spec, &parameters, duration_s, seed0, tau_s)
            })?
            .map_err(input_err)?;
            d.set_item("runs", study_runs(py, &r)?)?;
        }
        "consistency" => {
            let r = crate::interruptible(py, || {
                consistency_study(
                    &spec,
                    &parameters,
                    seed0..seed0 + seeds,
                    duration_s,
                    quantize,
                    tau_s,
                    fine_steps,
                )
            })?
            .map_err(input_err)?;
            d.set_item("nees", r.nees)?;
            d.set_item("inside_2sigma", r.inside_2sigma)?;
            d.set_item("relative_error", r.relative_error)?;
        }
        s => {
            return Err(input_err(format!(
                "study `{s}`: allowed 'wild', 'wordlength', 'consistency'"
            )))
        }
    }
    Ok(d)
}

/// ident_vehicle(model_path, vehicle, speed_m_s, depth_m, parameters, perturb=None,
/// start="zero", prior="truth", duration_s=1200, amplitude_deg=2, period_s=60, seed=0,
/// scheme="batch", gate=True, gate_sigma=None, step_s=0.05) -> dict
///
/// One identification from the 6-DOF vehicle `vehicle` perturbed by `perturb` ((term, SI
/// value) pairs), against the reduced linearization of the vehicle flown
/// (`ufss_sim::ident::vehicle_id`); `gate_sigma` None: the model file's gate; `gate` False:
/// no gate. GIL released.
#[pyfunction]
#[pyo3(signature = (model_path, vehicle, speed_m_s, depth_m, parameters, perturb=None,
    start="zero", prior="truth", duration_s=1200.0, amplitude_deg=2.0, period_s=60.0, seed=0,
    scheme="batch", gate=true, gate_sigma=None, step_s=0.05))]
#[allow(clippy::too_many_arguments)]
fn ident_vehicle<'py>(
    py: Python<'py>,
    model_path: &str,
    vehicle: &str,
    speed_m_s: f64,
    depth_m: f64,
    parameters: Vec<String>,
    perturb: Option<Vec<(String, f64)>>,
    start: &str,
    prior: &str,
    duration_s: f64,
    amplitude_deg: f64,
    period_s: f64,
    seed: u64,
    scheme: &str,
    gate: bool,
    gate_sigma: Option<f64>,
    step_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use ufss_sim::ident::vehicle_id::{identify_vehicle, Prior, Start, VehicleIdOptions};
    let spec = load_model(model_path)?;
    let nominal = ufss_sim::vehicle::load_vehicle(vehicle)
        .map_err(|e| crate::vehicle::VehicleFileError::new_err(e.to_string()))?;
    let flown = crate::vehicle::perturbed(nominal.clone(), perturb)?;
    let choice = |what: &str, v: &str, allowed: &[&str]| {
        if allowed.contains(&v) {
            Ok(())
        } else {
            Err(input_err(format!(
                "{what} `{v}`: allowed {}",
                allowed.join(", ")
            )))
        }
    };
    choice("start", start, &["zero", "nominal"])?;
    choice("prior", prior, &["truth", "nominal"])?;
    choice("scheme", scheme, &["batch", "per_measurement"])?;
    if let Some(g) = gate_sigma {
        if !(g.is_finite() && g > 0.0) {
            return Err(input_err("gate_sigma must be finite and > 0, or None"));
        }
    }
    let positive = [
        ("speed_m_s", speed_m_s),
        ("duration_s", duration_s),
        ("amplitude_deg", amplitude_deg),
        ("period_s", period_s),
        ("step_s", step_s),
    ];
    if let Some((k, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(input_err(format!("{k} {v}: must be finite and > 0")));
    }
    if !(depth_m.is_finite() && depth_m >= 0.0) {
        return Err(input_err(format!(
            "depth_m {depth_m}: must be finite and >= 0"
        )));
    }
    let opt = VehicleIdOptions {
        speed_m_s,
        depth_m,
        parameters,
        start: if start == "zero" {
            Start::Zero
        } else {
            Start::Nominal
        },
        prior: if prior == "truth" {
            Prior::Truth
        } else {
            Prior::Nominal
        },
        duration_s,
        amplitude_deg,
        period_s,
        seed,
        scheme: if scheme == "batch" {
            Scheme::BatchSequential
        } else {
            Scheme::PerMeasurement
        },
        gate_sigma: if gate {
            gate_sigma.or(spec.gate_sigma)
        } else {
            None
        },
        step_s,
    };
    let r = crate::interruptible(py, || identify_vehicle(&spec, &nominal, &flown, &opt))?
        .map_err(input_err)?;
    let d = PyDict::new(py);
    d.set_item("parameters", &r.parameters)?;
    d.set_item("estimate", r.estimate)?;
    d.set_item("sigma", r.sigma)?;
    d.set_item("truth", r.truth)?;
    d.set_item("nominal", r.nominal)?;
    d.set_item("relative_error", r.relative_error)?;
    d.set_item("error_sigmas", r.error_sigmas)?;
    d.set_item("nees", r.nees)?;
    d.set_item("converged_10pct", r.converged_10pct)?;
    d.set_item("truth_inside_3sigma", r.truth_inside_3sigma)?;
    d.set_item("convergence_s", r.convergence_s)?;
    d.set_item("rejected_fraction", r.rejected_fraction)?;
    d.set_item("outputs", &r.outputs)?;
    d.set_item("fit_percent", r.fit_percent)?;
    d.set_item("failure", r.failure)?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(ident_identify, m)?)?;
    m.add_function(wrap_pyfunction!(ident_vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(ident_model_info, m)?)?;
    m.add_function(wrap_pyfunction!(ident_fig10, m)?)?;
    m.add_function(wrap_pyfunction!(ident_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(ident_study, m)?)?;
    m.add("IdentInputError", m.py().get_type::<IdentInputError>())?;
    Ok(())
}
