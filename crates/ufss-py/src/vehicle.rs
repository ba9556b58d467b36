//! Bindings of the vehicle simulator: `ufss._core.VehicleModel`, wrapped by
//! `ufss.vehicle.Vehicle` and `ufss.vehicle.simulate`. Converts arguments, delegates to
//! `ufss_sim::vehicle`, and releases the GIL around whole runs.

use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLike1, PyArrayLike2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ufss_flight::autopilot::FinMixer;
use ufss_sim::vehicle::perturb::{TermKind, TERMS};
use ufss_sim::vehicle::sensors::{FixSpec, SensorConfig};
use ufss_sim::vehicle::sim::NSIG;
use ufss_sim::vehicle::trim::{INPUT_NAMES, NU};
use ufss_sim::vehicle::{
    linearize, load_vehicle, maneuvers, reduced, simulate_open_loop_sensed, trim_level, Dynamics,
    Initial, Linear, Ocean, Perturbation, Trim, VehicleParams, NX, SIGNALS, STATE_NAMES,
};

create_exception!(
    _core,
    VehicleFileError,
    PyValueError,
    "A vehicle file was refused: the message names the file, the key and the allowed range."
);

const OCEAN_KEYS: [&str; 10] = [
    "density",
    "current_ned",
    "current_profile_depth_m",
    "current_profile_ne",
    "tidal_amplitude_ne",
    "tidal_period_s",
    "profile_depth_m",
    "profile_temperature_c",
    "profile_salinity_psu",
    "still",
];

fn ocean_from(d: Option<&Bound<'_, PyDict>>, reference_density: f64) -> PyResult<Ocean> {
    let Some(d) = d else {
        return Ok(Ocean::default_for(reference_density));
    };
    for k in d.keys() {
        let k: String = k.extract()?;
        if !OCEAN_KEYS.contains(&k.as_str()) {
            return Err(PyValueError::new_err(format!(
                "ocean: unknown key {k:?}; allowed: {}",
                OCEAN_KEYS.join(", ")
            )));
        }
    }
    let mut o = match d.get_item("density")? {
        // The density range and the profile lengths are checked by `Dynamics::new`.
        Some(v) => Ocean::uniform(v.extract()?),
        None => Ocean::default_for(reference_density),
    };
    if let Some(v) = d.get_item("current_ned")? {
        o.current_uniform = v.extract()?;
    }
    if let Some(v) = d.get_item("current_profile_depth_m")? {
        o.current_profile_depth_m = v.extract()?;
    }
    if let Some(v) = d.get_item("current_profile_ne")? {
        o.current_profile_ne = v.extract()?;
    }
    if let Some(v) = d.get_item("tidal_amplitude_ne")? {
        o.tidal_amplitude_ne = v.extract()?;
    }
    if let Some(v) = d.get_item("tidal_period_s")? {
        o.tidal_period_s = v.extract()?;
    }
    let prof = [
        "profile_depth_m",
        "profile_temperature_c",
        "profile_salinity_psu",
    ];
    for k in prof {
        if let Some(v) = d.get_item(k)? {
            let vals: Vec<f64> = v.extract()?;
            match k {
                "profile_depth_m" => o.profile_depth_m = vals,
                "profile_temperature_c" => o.profile_temperature_c = vals,
                _ => o.profile_salinity_psu = vals,
            }
        }
    }
    Ok(o)
}

const SENSOR_FIELDS: [&str; 8] = [
    "rate_hz",
    "noise_sd",
    "bias",
    "range",
    "bits",
    "dropout_prob",
    "wild_prob",
    "wild_size",
];

/// Sensor suite from `{"omega": bool, "gps": bool, "<channel>": {field: value}}` over the
/// UFSS suite.
fn sensors_from(d: &Bound<'_, PyDict>) -> PyResult<SensorConfig> {
    let mut c = SensorConfig::ufss();
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        match k.as_str() {
            "omega" => {
                if !v.extract::<bool>()? {
                    c.fixes.retain(|f| f.name != "omega");
                }
            }
            "gps" => {
                if v.extract::<bool>()? {
                    c.fixes.push(FixSpec::gps());
                }
            }
            name => {
                let names: Vec<&str> = c.analog.iter().map(|a| a.name).collect();
                let Some(a) = c.analog.iter_mut().find(|a| a.name == name) else {
                    return Err(PyValueError::new_err(format!(
                        "sensors: unknown key {name:?}; allowed: omega, gps, {}",
                        names.join(", ")
                    )));
                };
                let fields = v.cast::<PyDict>().map_err(|_| {
                    PyValueError::new_err(format!("sensors[{name:?}] must be a dict of settings"))
                })?;
                for (f, val) in fields.iter() {
                    let f: String = f.extract()?;
                    let num = |val: &Bound<'_, PyAny>| -> PyResult<f64> {
                        let x: f64 = val.extract()?;
                        if !x.is_finite() {
                            return Err(PyValueError::new_err(format!(
                                "sensors[{name:?}][{f:?}] must be finite"
                            )));
                        }
                        Ok(x)
                    };
                    match f.as_str() {
                        "rate_hz" => a.rate_hz = num(&val)?.max(0.0),
                        "noise_sd" => a.noise_sd = num(&val)?.abs(),
                        "bias" => a.bias = num(&val)?,
                        "range" => {
                            let r: (f64, f64) = val.extract()?;
                            if r.0.is_nan() || r.1.is_nan() || r.1 <= r.0 {
                                return Err(PyValueError::new_err(format!(
                                    "sensors[{name:?}][\"range\"]: need lo < hi, got {r:?}"
                                )));
                            }
                            a.range = r;
                        }
                        "bits" => {
                            let b: u32 = val.extract()?;
                            if b > 32 {
                                return Err(PyValueError::new_err(format!(
                                    "sensors[{name:?}][\"bits\"]: {b} outside 0..=32"
                                )));
                            }
                            a.bits = b;
                        }
                        "dropout_prob" | "wild_prob" => {
                            let p = num(&val)?;
                            if !(0.0..=1.0).contains(&p) {
                                return Err(PyValueError::new_err(format!(
                                    "sensors[{name:?}][{f:?}]: {p} outside [0, 1]"
                                )));
                            }
                            if f == "dropout_prob" {
                                a.dropout_prob = p;
                            } else {
                                a.wild_prob = p;
                            }
                        }
                        "wild_size" => a.wild_size = num(&val)?,
                        other => {
                            return Err(PyValueError::new_err(format!(
                                "sensors[{name:?}]: unknown setting {other:?}; allowed: {}",
                                SENSOR_FIELDS.join(", ")
                            )))
                        }
                    }
                }
            }
        }
    }
    Ok(c)
}

fn trim_dict<'py>(py: Python<'py>, t: &Trim) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("x", Array1::from(t.x.to_vec()).into_pyarray(py))?;
    d.set_item(
        "fins",
        Array1::from(t.inputs.fins.to_vec()).into_pyarray(py),
    )?;
    d.set_item("rpm", t.inputs.rpm)?;
    d.set_item("rudder", t.rudder)?;
    d.set_item("elevator", t.elevator)?;
    d.set_item("speed", t.speed)?;
    d.set_item("alpha", t.alpha)?;
    d.set_item("residual", t.residual)?;
    d.set_item("iterations", t.iterations)?;
    Ok(d)
}

/// `vehicle` with the perturbation `pairs` ((term, value) in SI; see
/// `ufss_sim::vehicle::perturb`) applied; `None` or empty: unchanged. A refusal is a
/// `VehicleFileError` naming the term or the perturbed key.
pub(crate) fn perturbed(
    vehicle: VehicleParams,
    pairs: Option<Vec<(String, f64)>>,
) -> PyResult<VehicleParams> {
    let Some(pairs) = pairs else {
        return Ok(vehicle);
    };
    Perturbation::new(&pairs)
        .and_then(|p| p.apply(&vehicle))
        .map_err(|e| VehicleFileError::new_err(e.to_string()))
}

/// The perturbable terms of a vehicle, one tuple each: (name, dimension or None for a
/// scale factor, help).
#[pyfunction]
fn perturbation_terms() -> Vec<(&'static str, Option<&'static str>, &'static str)> {
    TERMS
        .iter()
        .map(|t| {
            let dim = match t.kind {
                TermKind::Scale => None,
                TermKind::Offset(d) => Some(d),
            };
            (t.name, dim, t.help)
        })
        .collect()
}

fn grid(rows: &[Vec<f64>]) -> Array2<f64> {
    let n = rows.len();
    let m = rows.first().map_or(0, |r| r.len());
    Array2::from_shape_fn((n, m), |(i, j)| rows[i][j])
}

/// A loaded, validated vehicle model.
#[pyclass(module = "ufss._core", name = "VehicleModel", frozen)]
pub struct PyVehicle {
    p: VehicleParams,
}

impl PyVehicle {
    fn dynamics(&self, ocean: Option<&Bound<'_, PyDict>>) -> PyResult<Dynamics> {
        Dynamics::new(
            self.p.clone(),
            ocean_from(ocean, self.p.file().mass.reference_density_kg_m3)?,
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Trim for level flight and the central-difference linearization there (GIL released),
    /// for `linearize` and `reduced_depth_model`.
    fn linearized(
        &self,
        py: Python<'_>,
        speed: f64,
        depth: f64,
        heading: f64,
        ocean: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<(Trim, Linear)> {
        let d = self.dynamics(ocean)?;
        py.detach(|| {
            trim_level(&d, speed, depth, heading).map(|t| {
                let l = linearize(&d, &t.x, &t.inputs);
                (t, l)
            })
        })
        .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

#[pymethods]
impl PyVehicle {
    /// Load a shipped vehicle by name or a vehicle TOML file by path.
    #[staticmethod]
    fn load(name_or_path: &str) -> PyResult<Self> {
        load_vehicle(name_or_path)
            .map(|p| Self { p })
            .map_err(|e| VehicleFileError::new_err(e.to_string()))
    }

    /// This vehicle with the perturbation `pairs` ((term, value), SI) applied and checked
    /// again; see `ufss_sim::vehicle::perturb`.
    fn perturbed(&self, pairs: Vec<(String, f64)>) -> PyResult<Self> {
        perturbed(self.p.clone(), Some(pairs)).map(|p| Self { p })
    }

    /// Vehicle name.
    #[getter]
    fn name(&self) -> String {
        self.p.name().to_string()
    }

    /// The file the vehicle came from.
    #[getter]
    fn source(&self) -> String {
        self.p.source().display().to_string()
    }

    /// Main particulars (SI).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = self.p.file();
        let d = PyDict::new(py);
        d.set_item("name", &f.vehicle.name)?;
        d.set_item("description", &f.vehicle.description)?;
        d.set_item("provenance", &f.vehicle.provenance)?;
        d.set_item("length_m", f.hull.length_m)?;
        d.set_item("max_diameter_m", f.hull.max_diameter_m)?;
        d.set_item("volume_m3", f.hull.volume_m3)?;
        d.set_item("mass_kg", f.mass.mass_kg)?;
        d.set_item("net_buoyancy_n", f.mass.net_buoyancy_n)?;
        d.set_item("max_rpm", f.propeller.max_rpm)?;
        d.set_item("max_power_w", f.propeller.max_power_w)?;
        d.set_item("cruise_speed_m_s", f.vehicle.cruise_speed_m_s)?;
        d.set_item("cruise_depth_m", f.vehicle.cruise_depth_m)?;
        d.set_item(
            "fin_limits_rad",
            self.p
                .fins()
                .iter()
                .map(|x| x.max_deflection)
                .collect::<Vec<_>>(),
        )?;
        Ok(d)
    }

    /// Trim for level flight (see `ufss_sim::vehicle::trim_level`).
    #[pyo3(signature = (speed, depth, heading=0.0, ocean=None))]
    fn trim<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        depth: f64,
        heading: f64,
        ocean: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = self.dynamics(ocean)?;
        let t = py
            .detach(|| trim_level(&d, speed, depth, heading))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        trim_dict(py, &t)
    }

    /// Trim, then the central-difference 12-state linearization.
    #[pyo3(signature = (speed, depth, heading=0.0, ocean=None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        depth: f64,
        heading: f64,
        ocean: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (t, lin) = self.linearized(py, speed, depth, heading, ocean)?;
        let out = PyDict::new(py);
        out.set_item("A", grid(&lin.a).into_pyarray(py))?;
        out.set_item("B", grid(&lin.b).into_pyarray(py))?;
        out.set_item("states", STATE_NAMES.to_vec())?;
        out.set_item("inputs", INPUT_NAMES.to_vec())?;
        out.set_item("trim", trim_dict(py, &t)?)?;
        debug_assert_eq!(lin.b[0].len(), NU);
        Ok(out)
    }

    /// The seed paper's 5-state depth/pitch model (x1, pitch rate, pitch, depth rate, depth;
    /// elevator; deg, ft, s) as the exact reduction of the linearized depth plane at the
    /// level trim (`ufss_sim::ident::reduce::depth_plane_to_paper`, docs/identifier.md,
    /// "Vehicle-derived model"): A (5 x 5), B (5 x 1), names, units, trim.
    #[pyo3(signature = (speed, depth, heading=0.0, ocean=None))]
    fn reduced_depth_model<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        depth: f64,
        heading: f64,
        ocean: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (t, lin) = self.linearized(py, speed, depth, heading, ocean)?;
        let p = lin.depth_plane();
        let (a, b) = ufss_sim::ident::reduce::depth_plane_to_paper(&p.a, &p.b);
        let out = PyDict::new(py);
        let rows: Vec<Vec<f64>> = a.iter().map(|r| r.to_vec()).collect();
        out.set_item("A", grid(&rows).into_pyarray(py))?;
        out.set_item(
            "B",
            Array2::from_shape_fn((5, 1), |(i, _)| b[i]).into_pyarray(py),
        )?;
        out.set_item(
            "states",
            vec!["x1", "pitch_rate", "pitch", "depth_rate", "depth"],
        )?;
        out.set_item("state_units", vec!["deg/s^2", "deg/s", "deg", "ft/s", "ft"])?;
        out.set_item("inputs", vec!["elevator"])?;
        out.set_item("trim", trim_dict(py, &t)?)?;
        Ok(out)
    }

    /// Open-loop run (see `ufss_sim::vehicle::simulate_open_loop`). `rows` is (N, 7).
    #[pyo3(signature = (times, rows, duration, step, record_every, initial, speed, depth, heading, x0=None, ocean=None, sensors=None, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        times: PyArrayLike1<'py, f64, AllowTypeChange>,
        rows: PyArrayLike2<'py, f64, AllowTypeChange>,
        duration: f64,
        step: f64,
        record_every: usize,
        initial: &str,
        speed: f64,
        depth: f64,
        heading: f64,
        x0: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
        ocean: Option<&Bound<'py, PyDict>>,
        sensors: Option<&Bound<'py, PyDict>>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = self.dynamics(ocean)?;
        let sens = sensors.map(sensors_from).transpose()?.map(|c| (c, seed));
        let t: Vec<f64> = times.as_array().iter().copied().collect();
        let sh = rows.shape().to_vec();
        if sh[1] != 7 {
            return Err(PyValueError::new_err(format!(
                "controls: expected shape (N, 7), got ({}, {})",
                sh[0], sh[1]
            )));
        }
        let ra = rows.as_array();
        let r: Vec<[f64; 7]> = (0..sh[0])
            .map(|i| std::array::from_fn(|j| ra[[i, j]]))
            .collect();
        let init = match initial {
            "trim" => Initial::Trim {
                speed,
                depth,
                heading,
            },
            "surface" => Initial::Surface { heading },
            "state" => {
                let Some(x0) = x0 else {
                    return Err(PyValueError::new_err(
                        "initial='state' needs x0 (12 values)",
                    ));
                };
                let v: Vec<f64> = x0.as_array().iter().copied().collect();
                if v.len() != NX {
                    return Err(PyValueError::new_err(format!(
                        "x0: expected {NX} values, got {}",
                        v.len()
                    )));
                }
                Initial::State {
                    x: std::array::from_fn(|i| v[i]),
                    fins: [0.0; 4],
                    rpm: 0.0,
                }
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "initial: {other:?} is not one of 'trim', 'surface', 'state'"
                )))
            }
        };
        let (rec, trim, suite) = py
            .detach(|| {
                simulate_open_loop_sensed(d, &init, &t, &r, duration, step, record_every, sens)
            })
            .map_err(PyValueError::new_err)?;
        let out = PyDict::new(py);
        out.set_item("t", Array1::from(rec.t.clone()).into_pyarray(py))?;
        let data = Array2::from_shape_fn((rec.rows.len(), NSIG), |(i, j)| rec.rows[i][j]);
        out.set_item("data", data.into_pyarray(py))?;
        out.set_item("names", SIGNALS.iter().map(|s| s.0).collect::<Vec<_>>())?;
        out.set_item("units", SIGNALS.iter().map(|s| s.1).collect::<Vec<_>>())?;
        match trim {
            Some(t) => out.set_item("trim", trim_dict(py, &t)?)?,
            None => out.set_item("trim", py.None())?,
        }
        if let Some(su) = suite {
            let ch = PyDict::new(py);
            for c in su.channels {
                let e = PyDict::new(py);
                e.set_item("t", Array1::from(c.t).into_pyarray(py))?;
                e.set_item("v", Array1::from(c.v).into_pyarray(py))?;
                e.set_item("unit", c.unit)?;
                ch.set_item(c.name, e)?;
            }
            out.set_item("sensors", ch)?;
            let fx = PyDict::new(py);
            for (spec, fixes) in su.config.fixes.iter().zip(su.fixes) {
                let e = PyDict::new(py);
                e.set_item(
                    "t",
                    Array1::from_iter(fixes.iter().map(|f| f.t)).into_pyarray(py),
                )?;
                e.set_item(
                    "north",
                    Array1::from_iter(fixes.iter().map(|f| f.north)).into_pyarray(py),
                )?;
                e.set_item(
                    "east",
                    Array1::from_iter(fixes.iter().map(|f| f.east)).into_pyarray(py),
                )?;
                fx.set_item(spec.name, e)?;
            }
            out.set_item("fixes", fx)?;
        }
        Ok(out)
    }

    /// The seed paper's 5-state depth/pitch model fitted to the 6-DOF response to a
    /// square-wave elevator (see `ufss_sim::vehicle::reduced::depth_model`).
    #[pyo3(signature = (speed, depth, amplitude_deg=2.0, period_s=60.0, duration_s=600.0, step=0.1, ocean=None))]
    #[allow(clippy::too_many_arguments)]
    fn depth_model<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        depth: f64,
        amplitude_deg: f64,
        period_s: f64,
        duration_s: f64,
        step: f64,
        ocean: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = self.dynamics(ocean)?;
        if !(period_s > 2.0 * step && duration_s >= period_s && step > 0.0) {
            return Err(PyValueError::new_err(format!(
                "depth model: need step > 0, period > 2 step and duration >= period; got step {step}, period {period_s}, duration {duration_s}"
            )));
        }
        let m = py
            .detach(|| {
                reduced::depth_model(&d, speed, depth, amplitude_deg, period_s, duration_s, step)
            })
            .map_err(PyValueError::new_err)?;
        let out = PyDict::new(py);
        let a: Vec<Vec<f64>> = m.a.iter().map(|r| r.to_vec()).collect();
        out.set_item("A", grid(&a).into_pyarray(py))?;
        out.set_item(
            "B",
            Array2::from_shape_fn((5, 1), |(i, _)| m.b[i]).into_pyarray(py),
        )?;
        out.set_item(
            "states",
            vec!["x1", "pitch_rate", "pitch", "depth_rate", "depth"],
        )?;
        out.set_item("state_units", vec!["deg/s^2", "deg/s", "deg", "ft/s", "ft"])?;
        out.set_item("inputs", vec!["elevator"])?;
        out.set_item("fit_percent", m.fit_percent.to_vec())?;
        out.set_item("outputs", vec!["depth", "pitch", "pitch_rate"])?;
        out.set_item("trim", trim_dict(py, &m.trim)?)?;
        Ok(out)
    }

    /// Standard manoeuvre `kind` ("turning-circle", "zigzag", "pitch-step", "speed-run") from
    /// trim at `speed`, `depth`; returns key numbers and the record.
    #[pyo3(signature = (kind, speed, depth, amplitude, rpm=None, duration=None, step=0.1, depth_hold=true, ocean=None))]
    #[allow(clippy::too_many_arguments)]
    fn maneuver<'py>(
        &self,
        py: Python<'py>,
        kind: &str,
        speed: f64,
        depth: f64,
        amplitude: f64,
        rpm: Option<f64>,
        duration: Option<f64>,
        step: f64,
        depth_hold: bool,
        ocean: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = self.dynamics(ocean)?;
        let spec = maneuvers::Spec {
            kind: kind.parse().map_err(PyValueError::new_err)?,
            speed,
            depth,
            amplitude,
            rpm,
            duration,
            step,
            depth_hold,
        };
        let res = py
            .detach(|| maneuvers::run(d, &spec))
            .map_err(PyRuntimeError::new_err)?;
        let out = PyDict::new(py);
        let nums = PyDict::new(py);
        for (k, v, u) in &res.numbers {
            let e = PyDict::new(py);
            e.set_item("value", *v)?;
            e.set_item("unit", *u)?;
            nums.set_item(*k, e)?;
        }
        out.set_item("numbers", nums)?;
        out.set_item("t", Array1::from(res.record.t.clone()).into_pyarray(py))?;
        let data = Array2::from_shape_fn((res.record.rows.len(), NSIG), |(i, j)| {
            res.record.rows[i][j]
        });
        out.set_item("data", data.into_pyarray(py))?;
        out.set_item("names", SIGNALS.iter().map(|s| s.0).collect::<Vec<_>>())?;
        out.set_item("units", SIGNALS.iter().map(|s| s.1).collect::<Vec<_>>())?;
        Ok(out)
    }
}

/// Four fin deflections (rad; columns upper rudder, lower rudder, port and starboard
/// elevator) from rudder, elevator and roll commands (rad, equal-length 1-D arrays), by the
/// flight code's one mixing law, `FinMixer::unlimited` (no limit, roll on all four surfaces):
/// `[r - a, r + a, e - a, e + a]`; a NaN command gives zero deflection.
#[pyfunction]
fn mix_fins<'py>(
    py: Python<'py>,
    rudder: PyArrayLike1<'py, f64, AllowTypeChange>,
    elevator: PyArrayLike1<'py, f64, AllowTypeChange>,
    roll: PyArrayLike1<'py, f64, AllowTypeChange>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let (r, e, a) = (rudder.as_array(), elevator.as_array(), roll.as_array());
    if r.len() != e.len() || r.len() != a.len() {
        return Err(PyValueError::new_err(format!(
            "mix_fins: rudder, elevator and roll need the same length; got {}, {} and {}",
            r.len(),
            e.len(),
            a.len()
        )));
    }
    let mixer = FinMixer::<f64>::unlimited();
    let mut out = Array2::<f64>::zeros((r.len(), 4));
    for (k, mut row) in out.rows_mut().into_iter().enumerate() {
        for (j, v) in mixer.mix(r[k], e[k], a[k]).fins.into_iter().enumerate() {
            row[j] = v;
        }
    }
    Ok(out.into_pyarray(py))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVehicle>()?;
    m.add_function(wrap_pyfunction!(mix_fins, m)?)?;
    m.add_function(wrap_pyfunction!(perturbation_terms, m)?)?;
    m.add("VehicleFileError", m.py().get_type::<VehicleFileError>())?;
    Ok(())
}
