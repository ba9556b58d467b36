//! Python bindings (`ufss._core`): convert numpy arrays and delegate to `ufss-flight` and
//! `ufss-sim`. No numerics here. Each area has its own module with a `register` function.
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::marker::Ungil;
use pyo3::prelude::*;

mod control;
mod ident;
mod mission;
mod sil;
mod studies;
mod ud;
mod vehicle;

/// The cancellation hook of `ufss_sim::cancel`: runs Python's pending signal handlers; true
/// when one raised (SIGINT's default handler raises `KeyboardInterrupt`).
fn python_interrupted() -> bool {
    Python::attach(|py| py.check_signals().is_err())
}

/// Runs `f` without the GIL, like `py.detach`; when SIGINT arrived meanwhile (the long loops of
/// `ufss_sim` poll `ufss_sim::cancel::requested` and stop), the partial result is dropped and
/// `KeyboardInterrupt` raised, so that Ctrl-C stops a long computation within a fraction of a
/// second.
pub(crate) fn interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: Ungil + FnOnce() -> T,
    T: Ungil,
{
    ufss_sim::cancel::take();
    let r = py.detach(f);
    if ufss_sim::cancel::take() {
        return Err(PyKeyboardInterrupt::new_err("interrupted"));
    }
    Ok(r)
}

/// The native module behind the `ufss` Python package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    ufss_sim::cancel::set_hook(python_interrupted);
    ud::register(m)?;
    control::register(m)?;
    studies::register(m)?;
    ident::register(m)?;
    vehicle::register(m)?;
    mission::register(m)?;
    sil::register(m)?;
    Ok(())
}
