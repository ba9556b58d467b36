//! Ground side of the Phase II identifier (seed paper, "Kalman Filter Development"): model
//! files, excitation signals, a simulator of the linear model, CSV logs, the run-time sized
//! runner with fit metrics, the Fig. 10 scenario and the studies.
//!
//! The flight algorithm itself is [`ufss_flight::ident`]; this module only feeds it.

// Matrix loops index rows and columns by name as the equations write them.
#![allow(clippy::needless_range_loop)]

pub mod csvlog;
pub mod dynid;
pub mod excitation;
pub mod model_file;
pub mod reduce;
pub mod runner;
pub mod scenarios;
pub mod simulate;
pub mod vehicle_id;

pub use csvlog::{from_columns, parse_csv, read_csv, write_csv, Log, LogError};
pub use dynid::{build_with_prior, Covariance, IdConfig, Prior, Scalar};
pub use excitation::Excitation;
pub use model_file::{ModelError, ModelSpec};
pub use runner::{identify, write_history_csv, Fit, History, IdentifyResult, RunOptions, Trim};
pub use scenarios::{fig10, Fig10Options, Fig10Result};
pub use simulate::{simulate, SimData, SimOptions, WildPoints};
