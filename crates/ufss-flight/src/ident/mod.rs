//! Phase II parameter identification: the seed paper's batch-sequential U-D extended Kalman
//! filter (section "Kalman Filter Development", eqs. (1)-(11), Figs. 8-9).
//!
//! - [`LinearModel`], [`Entry`]: the model structure x' = A(p) x + B(p) u + Gamma w,
//!   z = H x + v (eqs. (1)-(3)) with p a chosen set of entries of A and B named 1-based
//!   (`A12`, `B11`, ...).
//! - [`Identifier`]: the validated configuration of the batch-sequential filter
//!   ([`Scheme::BatchSequential`]) and of the per-measurement EKF baseline
//!   ([`Scheme::PerMeasurement`]); its `step(&self, &mut state, u)` and
//!   `measure(&self, &mut state, z)` advance an [`IdentifierState`], which is generic over the
//!   covariance filter: [`UdIdentifierState`] (U-D, the paper's design) and
//!   [`DenseIdentifierState`] (conventional covariance, baseline (b)).
//!
//! How the terse steps of the paper are read is written down in `docs/identifier.md`.

mod identifier;
mod model;

pub use identifier::{
    delayed_input, DenseIdentifierState, FoldableFilter, IdentError, Identifier, IdentifierState,
    MeasurementReport, ParameterProblem, ParameterSpec, Scheme, Settings, UdIdentifierState,
    MAX_INPUT_DELAY_STEPS,
};
pub use model::{Entry, EntryNameError, LinearModel, Matrix};

#[cfg(test)]
mod tests;
