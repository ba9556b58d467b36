//! Phase II parameter identification: the seed paper's batch-sequential U-D extended Kalman
//! filter (section "Kalman Filter Development", eqs. (1)-(11), Figs. 8-9).
//!
//! - [`LinearModel`], [`Entry`]: the model structure x' = A(p) x + B(p) u + Gamma w,
//!   z = H x + v (eqs. (1)-(3)) with p a chosen set of entries of A and B named 1-based
//!   (`A12`, `B11`, ...).
//! - [`Identifier`]: the batch-sequential filter ([`Scheme::BatchSequential`]) and the
//!   per-measurement EKF baseline ([`Scheme::PerMeasurement`]), generic over the covariance
//!   filter: [`UdIdentifier`] (U-D, the paper's design) and [`DenseIdentifier`] (conventional
//!   covariance, baseline (b)).
//!
//! How the terse steps of the paper are read is written down in `docs/identifier.md`.

mod identifier;
mod model;

pub use identifier::{
    DenseIdentifier, FoldableFilter, IdentError, Identifier, MeasurementReport, ParameterProblem,
    ParameterSpec, Scheme, Settings, UdIdentifier,
};
pub use model::{Entry, EntryNameError, LinearModel, Matrix};

#[cfg(test)]
mod tests;
