//! UFSS ground side (std): studies, simulation and scenario running around the flight code.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
pub mod cancel;
pub mod control;
pub mod files;
pub mod filters;
pub mod ident;
pub mod mission;
pub mod schedule;
pub mod sil;
pub mod studies;
pub mod vehicle;
