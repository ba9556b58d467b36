//! U-D factorized Kalman filtering (Bierman 1977), with conventional and Joseph references.
//!
//! The covariance is carried as C = U D U', U unit upper triangular and D diagonal with
//! non-negative entries (seed paper, section "Filter design time and measurement aspects").
//!
//! - [`UdFactors`]: factorization of a symmetric positive-definite matrix and back, variance
//!   along a direction computed from the factors.
//! - [`UdFilter`]: state and factors with Bierman's scalar measurement update, Thornton's MWGS
//!   time update and Bierman's colored-noise (first-order Markov) update.
//! - [`DenseFilter`] in its [`CovarianceForm::Conventional`] (P - K H P) and
//!   [`CovarianceForm::Joseph`] forms: the covariance filters the paper contrasts with.
//!
//! All three implement [`CovarianceFilter`], so a study or an estimator can swap one for another.

mod dense;
mod factors;
mod filter;
mod interface;

pub use dense::{CovarianceForm, DenseFilter};
pub use factors::UdFactors;
pub use filter::UdFilter;
pub use interface::{
    markov_coefficients, CovarianceFilter, FilterError, Operand, ScalarUpdate, MAX_MEASUREMENTS,
};

#[cfg(test)]
mod tests;
