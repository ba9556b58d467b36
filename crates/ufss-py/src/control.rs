//! Bindings of the Riccati solvers and LQ design: `ufss._core.riccati`, wrapped by
//! `ufss.control` (`dare`, `care`, `dlqr`, `lqr`, `verify_dare`, `verify_care`). Arrays are
//! taken as 2-D float64 (shapes are checked by `ufss.control`, lengths again by
//! [`ufss_sim::control::solve`]); no numerics here.

use std::borrow::Cow;

use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use ufss_sim::control::{
    solve, Args, ControlError, Options, Problem, RiccatiError as R, MAX_INPUTS, MAX_STATES,
};
use ufss_sim::filters::Word;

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

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(riccati, m)?)?;
    m.add("RiccatiError", m.py().get_type::<RiccatiError>())?;
    m.add("RICCATI_MAX_STATES", MAX_STATES)?;
    m.add("RICCATI_MAX_INPUTS", MAX_INPUTS)?;
    Ok(())
}
