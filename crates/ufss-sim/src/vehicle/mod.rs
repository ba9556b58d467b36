//! Vehicle simulation: the full nonlinear 6-DOF vehicle (Fossen's form), the ocean around
//! it, its actuators and sensors, trim and linearization, manoeuvres and reduced models.
//!
//! Frames and units: NED earth frame, body x forward / y starboard / z down (Fossen 2021,
//! Ch. 2); SI inside. Vehicle files use SI keys with unit suffixes.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
pub mod actuators;
pub mod dynamics;
pub mod maneuvers;
pub mod math;
pub mod ocean;
pub mod params;
pub mod perturb;
pub mod reduced;
pub mod sensors;
pub mod sim;
pub mod trim;

pub use actuators::{ActuatorState, Command, Saturation};
pub use dynamics::{Dynamics, Inputs, State, NX, STATE_NAMES};
pub use ocean::Ocean;
pub use params::{VehicleFileError, VehicleParams};
pub use perturb::{PerturbError, Perturbation};
pub use sim::{
    simulate_open_loop, simulate_open_loop_sensed, Initial, Record, Schedule, Simulator, SIGNALS,
};
pub use trim::{linearize, trim_level, Linear, Trim};

use std::path::Path;

/// Vehicle files shipped with the project, by name (`vehicles/<name>.toml`).
pub const SHIPPED: [(&str, &str); 3] = [
    (
        "npsauv",
        include_str!("../../../../python/ufss/data/vehicles/npsauv.toml"),
    ),
    (
        "remus100",
        include_str!("../../../../python/ufss/data/vehicles/remus100.toml"),
    ),
    (
        "ufss",
        include_str!("../../../../python/ufss/data/vehicles/ufss.toml"),
    ),
];

/// Load a vehicle from a TOML file, or by shipped name (`"ufss"`, `"remus100"`, `"npsauv"`,
/// with or without `.toml`) when no such file exists: the same rule as the Python package's
/// `ufss.data.resolve` for every shipped kind of file.
pub fn load_vehicle(name_or_path: &str) -> Result<VehicleParams, VehicleFileError> {
    let p = Path::new(name_or_path);
    if p.is_file() {
        return VehicleParams::load(p);
    }
    let key = name_or_path.trim_end_matches(".toml");
    if let Some((name, text)) = SHIPPED.iter().find(|(n, _)| *n == key) {
        return VehicleParams::from_toml_str(text, Path::new(&format!("vehicles/{name}.toml")));
    }
    let shipped = SHIPPED
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ");
    let message = if p.is_dir() {
        format!(
            "is a folder; a vehicle file (.toml) or a shipped vehicle name is required \
             (shipped: {shipped})"
        )
    } else {
        format!("no such vehicle file, and not a shipped vehicle name (shipped: {shipped})")
    };
    Err(VehicleFileError::one(p, None, "", message))
}
