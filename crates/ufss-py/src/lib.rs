//! Python bindings (`ufss._core`): convert numpy arrays and delegate to `ufss-flight` and
//! `ufss-sim`. No numerics here. Each area has its own module with a `register` function.
use pyo3::prelude::*;

mod control;
mod ident;
mod mission;
mod sil;
mod studies;
mod ud;
mod vehicle;

/// The native module behind the `ufss` Python package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    ud::register(m)?;
    control::register(m)?;
    studies::register(m)?;
    ident::register(m)?;
    vehicle::register(m)?;
    mission::register(m)?;
    sil::register(m)?;
    Ok(())
}
