//! Bindings of the numerical studies (`ufss_sim::studies`): columns out as Python lists.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ufss_sim::studies::wordlength::{ill_conditioned_sweep, long_run, LongRunModel};

/// The ill-conditioned sweep (test-problems.md §1), d = 2^-1 .. 2^-k_max64 (f64) and
/// 2^-1 .. 2^-k_max32 (f32): a dict of equal-length columns.
#[pyfunction]
#[pyo3(signature = (k_max64 = 50, k_max32 = 24))]
fn wordlength_ill_conditioned(
    py: Python<'_>,
    k_max64: i32,
    k_max32: i32,
) -> PyResult<Bound<'_, PyDict>> {
    if !(1..=60).contains(&k_max64) || !(1..=60).contains(&k_max32) {
        return Err(PyValueError::new_err("k_max64, k_max32: allowed 1 to 60"));
    }
    let rows = crate::interruptible(py, || ill_conditioned_sweep(k_max64, k_max32))?;
    let d = PyDict::new(py);
    d.set_item(
        "method",
        rows.iter().map(|r| r.method.kind).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "dtype",
        rows.iter().map(|r| r.method.word).collect::<Vec<_>>(),
    )?;
    d.set_item("d", rows.iter().map(|r| r.d).collect::<Vec<_>>())?;
    d.set_item(
        "P_rel_err",
        rows.iter().map(|r| r.p_rel_err).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "thin_rel_err",
        rows.iter().map(|r| r.thin_rel_err).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "positive_definite",
        rows.iter().map(|r| r.positive_definite).collect::<Vec<_>>(),
    )?;
    d.set_item("failed", rows.iter().map(|r| r.failed).collect::<Vec<_>>())?;
    Ok(d)
}

/// The long run of the parameter-augmented depth/pitch model: (checkpoint columns, summary
/// rows, final condition number of the reference covariance).
#[pyfunction]
#[pyo3(signature = (steps = 1_000_000, check_every = 10_000, seed = 0, amplitude_deg = 2.0, half_period_s = 30, q_scale = 1.0, r_scale = 1.0, parameter_tau_s = None))]
#[allow(clippy::too_many_arguments)]
fn wordlength_long_run(
    py: Python<'_>,
    steps: usize,
    check_every: usize,
    seed: u64,
    amplitude_deg: f64,
    half_period_s: usize,
    q_scale: f64,
    r_scale: f64,
    parameter_tau_s: Option<f64>,
) -> PyResult<(Bound<'_, PyDict>, Vec<Bound<'_, PyDict>>, f64)> {
    if steps == 0 || check_every == 0 || half_period_s == 0 {
        return Err(PyValueError::new_err(
            "steps, check_every, half_period_s: must be >= 1",
        ));
    }
    if !(amplitude_deg.is_finite() && amplitude_deg > 0.0 && amplitude_deg <= 25.0) {
        return Err(PyValueError::new_err(format!(
            "amplitude_deg: {amplitude_deg} is outside (0, 25] (the elevator limit)"
        )));
    }
    if !(q_scale.is_finite() && q_scale > 0.0 && r_scale.is_finite() && r_scale > 0.0) {
        return Err(PyValueError::new_err(
            "q_scale, r_scale: must be finite and > 0",
        ));
    }
    let tau = parameter_tau_s.unwrap_or(f64::INFINITY);
    if tau.is_nan() || tau <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "parameter_tau_s: {tau} must be > 0 (None or inf for random constants)"
        )));
    }
    let model = LongRunModel::new(amplitude_deg, half_period_s)
        .with_noise_scale(q_scale, r_scale)
        .with_parameter_tau(tau);
    let run = crate::interruptible(py, || long_run(&model, steps, check_every, seed))?;
    let d = PyDict::new(py);
    let r = &run.rows;
    d.set_item(
        "method",
        r.iter().map(|x| x.method.kind).collect::<Vec<_>>(),
    )?;
    d.set_item("dtype", r.iter().map(|x| x.method.word).collect::<Vec<_>>())?;
    d.set_item("step", r.iter().map(|x| x.step).collect::<Vec<_>>())?;
    d.set_item(
        "P_diag_rel_err",
        r.iter().map(|x| x.p_diag_rel_err).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "thin_rel_err",
        r.iter().map(|x| x.thin_rel_err).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "positive_definite",
        r.iter().map(|x| x.positive_definite).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "x_dev_sigma",
        r.iter().map(|x| x.x_dev_sigma).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "x_dev_state",
        r.iter().map(|x| x.x_dev_state).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "asymmetry",
        r.iter().map(|x| x.asymmetry).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "param_nees",
        r.iter().map(|x| x.param_nees).collect::<Vec<_>>(),
    )?;
    d.set_item("failed", r.iter().map(|x| x.failed).collect::<Vec<_>>())?;
    let mut summary = Vec::new();
    for s in &run.summary {
        let e = PyDict::new(py);
        e.set_item("method", s.method.kind)?;
        e.set_item("dtype", s.method.word)?;
        e.set_item("first_not_pd_step", s.first_not_pd)?;
        e.set_item("failed_at_step", s.failed_at)?;
        e.set_item("max_P_diag_rel_err", s.max_p_diag_rel_err)?;
        e.set_item("max_thin_rel_err", s.max_thin_rel_err)?;
        e.set_item("max_x_dev_sigma", s.max_x_dev_sigma)?;
        e.set_item("max_asymmetry", s.max_asymmetry)?;
        summary.push(e);
    }
    Ok((d, summary, run.final_condition))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(wordlength_ill_conditioned, m)?)?;
    m.add_function(wrap_pyfunction!(wordlength_long_run, m)?)?;
    Ok(())
}
