//! Bindings of the Riccati solvers and LQ design: `ufss._core.riccati`, wrapped by
//! `ufss.control` (`dare`, `care`, `dlqr`, `lqr`, `verify_dare`, `verify_care`). Arrays are
//! taken as 2-D float64 (shapes are checked by `ufss.control`, lengths again by
//! [`ufss_sim::control::solve`]); no numerics here. Also the Phase II design and gain
//! schedule (`controller_design`, `GainSchedule`: `ufss_sim::schedule`), wrapped by
//! `ufss.control.design` and `ufss.control.Schedule`.

use std::borrow::Cow;

use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::Path;
use ufss_flight::lqg::Clamp;
use ufss_sim::control::{
    solve, Args, ControlError, Options, Problem, RiccatiError as R, MAX_INPUTS, MAX_STATES,
};
use ufss_sim::filters::Word;
use ufss_sim::ident::model_file::ModelSpec;
use ufss_sim::schedule::controller::Controller;
use ufss_sim::schedule::{certify, compute, format, lookup, nominal, CertifyOptions, Schedule};

create_exception!(
    _core,
    RiccatiError,
    PyValueError,
    "No verified stabilizing solution: the reason (not stabilizable, not detectable, an \
     eigenvalue on the stability boundary, no convergence, a failed check) is in the message."
);

/// The entries in row-major order: borrowed when the array is C-contiguous, else copied.
fn flat<'a>(a: &'a PyReadonlyArray2<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

fn shape_err(name: &str, want: String, got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{name}: expected shape {want}, got ({}, {})",
        got[0], got[1]
    ))
}

/// The sizes (n, m), or the error naming the argument (the same messages as `ufss.control`'s
/// conversion path).
fn check_shapes(
    a: &PyReadonlyArray2<'_, f64>,
    b: &PyReadonlyArray2<'_, f64>,
    q: &PyReadonlyArray2<'_, f64>,
    r: &PyReadonlyArray2<'_, f64>,
    x: Option<&PyReadonlyArray2<'_, f64>>,
) -> PyResult<(usize, usize)> {
    let sa = a.shape();
    let n = sa[0];
    if sa[1] != n {
        return Err(PyValueError::new_err(format!(
            "A: expected a square matrix, got shape ({}, {})",
            sa[0], sa[1]
        )));
    }
    if !(1..=MAX_STATES).contains(&n) {
        return Err(PyValueError::new_err(format!(
            "A: {n} states given, allowed 1 to {MAX_STATES}"
        )));
    }
    let sb = b.shape();
    if sb[0] != n {
        return Err(shape_err("B", format!("({n}, m)"), sb));
    }
    let m = sb[1];
    if !(1..=MAX_INPUTS).contains(&m) {
        return Err(PyValueError::new_err(format!(
            "B: {m} inputs given, allowed 1 to {MAX_INPUTS}"
        )));
    }
    for (name, arr, rows) in [("Q", Some(q), n), ("R", Some(r), m), ("X", x, n)] {
        if let Some(arr) = arr {
            let sh = arr.shape();
            if sh != [rows, rows] {
                return Err(shape_err(name, format!("({rows}, {rows})"), sh));
            }
        }
    }
    Ok((n, m))
}

/// The verification values, in the order of `ufss.control.Verification`.
type Info = (f64, f64, f64, f64, f64, u32, u32);

type Out<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<Complex64>>,
    Info,
);

/// Solves (or with `x`, verifies) one Riccati problem: `problem` is "dare", "care", "dlqr"
/// or "lqr". Returns (X, K, closed-loop eigenvalues, verification tuple).
#[pyfunction]
#[pyo3(signature = (problem, a, b, q, r, x=None, dtype="f64", refine_steps=0,
    allow_indefinite_q=false, residual_tol=None, stability_margin=None, max_iterations=64))]
#[allow(clippy::too_many_arguments)]
fn riccati<'py>(
    py: Python<'py>,
    problem: &str,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
    x: Option<PyReadonlyArray2<'py, f64>>,
    dtype: &str,
    refine_steps: u32,
    allow_indefinite_q: bool,
    residual_tol: Option<f64>,
    stability_margin: Option<f64>,
    max_iterations: u32,
) -> PyResult<Out<'py>> {
    let problem = match problem {
        "dare" => Problem::Dare,
        "care" => Problem::Care,
        "dlqr" => Problem::Dlqr,
        "lqr" => Problem::Lqr,
        other => {
            return Err(PyValueError::new_err(format!(
                "problem: '{other}' is not one of 'dare', 'care', 'dlqr', 'lqr'"
            )))
        }
    };
    let word = Word::parse(dtype).ok_or_else(|| {
        PyValueError::new_err(format!("dtype: '{dtype}' is not one of 'f64', 'f32'"))
    })?;
    let (n, m) = check_shapes(&a, &b, &q, &r, x.as_ref())?;
    let (av, bv, qv, rv) = (flat(&a), flat(&b), flat(&q), flat(&r));
    let xv = x.as_ref().map(|x| flat(x));
    let opts = Options {
        max_iterations,
        refine_steps,
        allow_indefinite_q,
        residual_tol,
        stability_margin,
    };
    let args = Args {
        a: &av,
        b: &bv,
        q: &qv,
        r: &rv,
        n,
        m,
        x: xv.as_deref(),
    };
    // A few microseconds: the GIL is kept (detaching would cost a sizeable part of it).
    let d = solve(problem, word, &args, &opts).map_err(|e| match e {
        // Bad input is a plain ValueError; no (verified) stabilizing solution a RiccatiError.
        ControlError::Riccati(
            R::NonFinite { .. }
            | R::NotSymmetric { .. }
            | R::RNotPositiveDefinite
            | R::QNotPositiveSemidefinite { .. },
        )
        | ControlError::Size { .. }
        | ControlError::Length { .. } => PyValueError::new_err(e.to_string()),
        ControlError::Riccati(_) => RiccatiError::new_err(e.to_string()),
    })?;
    let internal = |e: numpy::ndarray::ShapeError| {
        PyValueError::new_err(format!("internal: solver result of the wrong size ({e})"))
    };
    let xs = Array2::from_shape_vec((n, n), d.x).map_err(internal)?;
    let ks = Array2::from_shape_vec((m, n), d.k).map_err(internal)?;
    let ev: Vec<Complex64> = d
        .eigenvalues
        .iter()
        .map(|&(re, im)| Complex64::new(re, im))
        .collect();
    let v = d.verification;
    let info = (
        v.relative_residual,
        v.asymmetry,
        v.min_eigenvalue,
        v.max_eigenvalue,
        v.closed_loop,
        v.iterations,
        v.refinement_steps,
    );
    Ok((
        xs.into_pyarray(py),
        ks.into_pyarray(py),
        ev.into_pyarray(py),
        info,
    ))
}

create_exception!(
    _core,
    ScheduleError,
    PyValueError,
    "A controller, model or schedule file (or a design on it) was refused: the message names \
     the file, the key and what is allowed."
);

fn sched_err(e: impl std::fmt::Display) -> PyErr {
    ScheduleError::new_err(e.to_string())
}

fn controller_and_model(model: &str, controller: &str) -> PyResult<(ModelSpec, Controller)> {
    let m = ModelSpec::from_file(Path::new(model)).map_err(sched_err)?;
    let c = Controller::from_file(Path::new(controller)).map_err(sched_err)?;
    Ok((m, c))
}

fn matrix<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    Array2::from_shape_vec((rows, cols), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(format!("internal: result of the wrong size ({e})")))
}

fn complex<'py>(py: Python<'py>, v: &[(f64, f64)]) -> Bound<'py, PyArray1<Complex64>> {
    v.iter()
        .map(|&(re, im)| Complex64::new(re, im))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// One lookup: K, L (row-major), the clamp per axis, the cell per axis.
type LookupOut = (Vec<f64>, Vec<f64>, Vec<&'static str>, Vec<usize>);

/// A gain schedule (wrapped by `ufss.control.Schedule`): computed from a model and a
/// controller file, or decoded from a schedule file; read through the flight lookup.
#[pyclass(module = "ufss._core", name = "GainSchedule", frozen)]
pub struct PySchedule {
    inner: Schedule,
}

#[pymethods]
impl PySchedule {
    /// Designs the gains at every grid point of the controller's schedule (GIL released).
    #[staticmethod]
    fn compute(py: Python<'_>, model: &str, controller: &str) -> PyResult<Self> {
        let (m, c) = controller_and_model(model, controller)?;
        let inner = py.detach(|| compute(&m, &c)).map_err(sched_err)?;
        Ok(Self { inner })
    }

    /// Decodes a schedule file's bytes; `file` names it in messages.
    #[staticmethod]
    fn decode(data: &[u8], file: &str) -> PyResult<Self> {
        Ok(Self {
            inner: format::decode(data, file).map_err(sched_err)?,
        })
    }

    /// The versioned file's bytes.
    fn encode<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &format::encode(&self.inner))
    }

    #[getter]
    fn model(&self) -> String {
        self.inner.model.clone()
    }
    #[getter]
    fn controller(&self) -> String {
        self.inner.controller.clone()
    }
    #[getter]
    fn loop_kind(&self) -> &'static str {
        self.inner.loop_kind.name()
    }
    #[getter]
    fn period_s(&self) -> f64 {
        self.inner.period_s
    }
    #[getter]
    fn n(&self) -> usize {
        self.inner.n
    }
    #[getter]
    fn z(&self) -> usize {
        self.inner.z
    }
    #[getter]
    fn integral(&self) -> Option<(usize, usize)> {
        self.inner.integral
    }
    #[getter]
    fn axes(&self) -> Vec<(String, Vec<f64>)> {
        self.inner.axes.clone()
    }
    /// K at every grid point, shape (points, n + 1).
    #[getter]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.inner;
        matrix(py, s.k.clone(), s.points(), s.n + 1)
    }
    /// L at every grid point, shape (points, n * z) (each row an n x z matrix, row-major).
    #[getter]
    fn l<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.inner;
        matrix(py, s.l.clone(), s.points(), s.n * s.z)
    }

    /// The flight lookup at `params` (one value per axis): (K, L row-major, clamps, cells).
    fn lookup(&self, params: Vec<f64>) -> PyResult<LookupOut> {
        let r = lookup(&self.inner, &params).map_err(sched_err)?;
        let clamps = r
            .clamped
            .iter()
            .map(|c| match c {
                Clamp::Inside => "inside",
                Clamp::Below => "below",
                Clamp::Above => "above",
                Clamp::NotFinite => "nan",
            })
            .collect();
        Ok((r.k, r.l, clamps, r.cell))
    }

    /// Certifies against the model file `model` (GIL released). Returns (radius_max,
    /// random_points, seed, checks, grid worst (lq, estimator), cells as (index, lq, estimator,
    /// at), worst cell).
    #[allow(clippy::type_complexity)]
    fn certify(
        &self,
        py: Python<'_>,
        model: &str,
        radius_max: f64,
        random_points: usize,
        seed: u64,
    ) -> PyResult<(
        f64,
        usize,
        u64,
        usize,
        (f64, f64),
        Vec<(Vec<usize>, f64, f64, Vec<f64>)>,
        usize,
    )> {
        let m = ModelSpec::from_file(Path::new(model)).map_err(sched_err)?;
        let opts = CertifyOptions {
            radius_max,
            random_points,
            seed,
        };
        let c = py
            .detach(|| certify(&self.inner, &m, &opts))
            .map_err(sched_err)?;
        let cells = c
            .cells
            .into_iter()
            .map(|r| (r.cell, r.lq, r.estimator, r.at))
            .collect();
        Ok((
            c.radius_max,
            c.random_points,
            c.seed,
            c.checks,
            c.grid_worst,
            cells,
            c.worst_cell,
        ))
    }
}

type NominalOut<'py> = (
    f64,
    usize,
    usize,
    Option<(usize, usize)>,
    [Bound<'py, PyArray2<f64>>; 8],
    [Bound<'py, PyArray1<Complex64>>; 3],
);

/// The nominal design of `model` with `controller`: (period_s, n, z, integral, [Phi_a, Gamma_a, H, K, L,
/// A_c, B_c, K_c], [LQ poles, estimator poles, continuous LQ poles]).
#[pyfunction]
fn controller_design<'py>(
    py: Python<'py>,
    model: &str,
    controller: &str,
) -> PyResult<NominalOut<'py>> {
    let (m, c) = controller_and_model(model, controller)?;
    let d = nominal(&m, &c).map_err(sched_err)?;
    let (n, z) = (d.n, d.z);
    let na = n + 1;
    Ok((
        d.period_s,
        n,
        z,
        d.integral,
        [
            matrix(py, d.phi_a, na, na)?,
            matrix(py, d.gamma_a, na, 1)?,
            matrix(py, d.h, z, n)?,
            matrix(py, d.k, 1, na)?,
            matrix(py, d.l, n, z)?,
            matrix(py, d.a_c, na, na)?,
            matrix(py, d.b_c, na, 1)?,
            matrix(py, d.k_c, 1, na)?,
        ],
        [
            complex(py, &d.regulator_poles),
            complex(py, &d.estimator_poles),
            complex(py, &d.poles_c),
        ],
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(riccati, m)?)?;
    m.add_function(wrap_pyfunction!(controller_design, m)?)?;
    m.add_class::<PySchedule>()?;
    m.add("ScheduleError", m.py().get_type::<ScheduleError>())?;
    m.add("RiccatiError", m.py().get_type::<RiccatiError>())?;
    m.add("RICCATI_MAX_STATES", MAX_STATES)?;
    m.add("RICCATI_MAX_INPUTS", MAX_INPUTS)?;
    Ok(())
}
