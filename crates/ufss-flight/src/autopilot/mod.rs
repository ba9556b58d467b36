//! The Phase I classical autopilots (seed paper, section "UFSS Guidance and Control":
//! "Heading Control", Fig. 4; "Depth/Pitch Control", Figs. 5-6), a roll loop on differential
//! fin deflection, the mixing onto the four independent tail surfaces, and the closed-loop
//! ballast control the paper describes as "designed and simulated, but ... not yet implemented
//! in the software" ("Speed, Ballast and Trim Control"; [`BallastController`]).
//!
//! Each autopilot is configured once (`&self`: gains and limits in SI, built from the paper's
//! units by a `from_paper` constructor) and steps a separate state value (`&mut`). The laws are
//! the analog designs sampled at the CCS rate (the paper: "straight-forward discretization of the
//! original analog design", 1 Hz); the one dynamic element, the depth integrator, is advanced by
//! rectangular integration as the paper says.
//!
//! Sign conventions (Fossen; [`FinMixer`] is the one mixing law, also behind the vehicle
//! simulator's `Inputs::mix` and Python's `ufss.vehicle`): positive rudder turns the
//! vehicle to starboard (positive yaw moment), positive elevator (trailing edge up) pitches the
//! nose up, a positive roll deflection rolls starboard down. Pitch is positive nose up. The
//! paper's depth loop works on height `h = -depth`, so its negative gains are stabilising; see
//! `docs/ccs.md` for how Figs. 4-6 are read.

mod ballast;
mod depth;
mod heading;
mod roll;

pub use ballast::{
    BallastConfigError, BallastControl, BallastController, BallastInput, BallastOutput,
    BallastState, LBF,
};
pub use depth::{DepthAutopilot, DepthInput, DepthMode, DepthOutput, DepthState};
pub use heading::{wrap_pi, HeadingAutopilot, HeadingOutput};
pub use roll::{RollAutopilot, RollOutput};

use crate::Real;

/// Degrees to radians.
pub(crate) fn deg<T: Real>(x: f64) -> T {
    T::lit(x.to_radians())
}

/// Feet to metres (international foot; defined in [`crate::units`]).
pub use crate::units::FT;

/// Limits `x` to `[-limit, limit]`; returns the limited value and whether it was limited.
/// A NaN input gives zero and reports saturation (no NaN ever reaches an actuator).
pub fn clamp_sym<T: Real>(x: T, limit: T) -> (T, bool) {
    if x.is_nan() {
        (T::zero(), true)
    } else if x > limit {
        (limit, true)
    } else if x < -limit {
        (-limit, true)
    } else {
        (x, false)
    }
}

/// Index of each tail surface in a fin-deflection array (the vehicle simulator's order).
pub mod fin {
    /// Upper rudder.
    pub const UPPER_RUDDER: usize = 0;
    /// Lower rudder.
    pub const LOWER_RUDDER: usize = 1;
    /// Port elevator.
    pub const PORT_ELEVATOR: usize = 2;
    /// Starboard elevator.
    pub const STARBOARD_ELEVATOR: usize = 3;
}

/// Mixing of rudder, elevator and roll (differential) commands onto the four independent
/// surfaces (paper, "Research Vehicle Overview": rudders upper and lower, elevators port and
/// starboard, "independently controlled for three-axis attitude control capability").
///
/// upper = rudder - a_r, lower = rudder + a_r, port = elevator - a, starboard = elevator + a,
/// where `a` is the roll deflection and `a_r = a` only when `roll_on_rudders` is set (by default
/// roll is taken on the elevators alone, the differential elevator of the issue). The roll
/// deflection is limited to the margin each pair has left under `fin_limit`, so the rudder and
/// elevator commands of the heading and depth loops are never distorted by the roll loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinMixer<T> {
    /// Mechanical limit of every surface (rad).
    pub fin_limit: T,
    /// Also deflect the rudders differentially for roll.
    pub roll_on_rudders: bool,
}

/// The four fin deflections and whether the roll deflection had to be cut to fit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MixedFins<T> {
    /// Deflections (rad) in [`fin`] order.
    pub fins: [T; 4],
    /// The roll deflection actually applied (rad).
    pub roll_applied: T,
    /// True when the roll deflection was cut by the remaining fin margin.
    pub roll_limited: bool,
}

impl<T: Real> FinMixer<T> {
    /// No limit and roll on all four surfaces: the mixing of an open-loop command
    /// (`rudder`, `elevator`, `roll`) given straight to the fins, as the vehicle simulator
    /// takes it. Finite inputs pass through unchanged: `[r - a, r + a, e - a, e + a]`.
    pub fn unlimited() -> Self {
        Self {
            fin_limit: T::lit(f64::INFINITY),
            roll_on_rudders: true,
        }
    }

    /// Mixes `rudder`, `elevator` and `roll` (rad; rudder and elevator already limited).
    /// A NaN command gives zero deflection (as [`clamp_sym`]).
    pub fn mix(&self, rudder: T, elevator: T, roll: T) -> MixedFins<T> {
        let (rudder, _) = clamp_sym(rudder, self.fin_limit);
        let (elevator, _) = clamp_sym(elevator, self.fin_limit);
        let mut margin = self.fin_limit - elevator.abs();
        if self.roll_on_rudders {
            margin = margin.min(self.fin_limit - rudder.abs());
        }
        let (a, limited) = clamp_sym(roll, margin.max(T::zero()));
        let ar = if self.roll_on_rudders { a } else { T::zero() };
        MixedFins {
            fins: [rudder - ar, rudder + ar, elevator - a, elevator + a],
            roll_applied: a,
            roll_limited: limited,
        }
    }
}
