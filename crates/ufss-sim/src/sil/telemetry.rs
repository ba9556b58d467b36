//! The telemetry row: one table of channels, each its name, SI unit and how its value is read
//! from the cycle's snapshot (truth, the CCS's telemetry and actuator frame). [`COLUMNS`] and
//! every row are derived from it, so a column's name and value cannot drift apart.
//!
//! Flags are 0/1; codes are the flight code's telemetry codes (`CcsMode::code`,
//! `CommandSource::code`, `DepthMode::code`); `fix` is 0 none, 1 accepted, 2 rejected, and
//! `fix_lat`/`fix_lon` the receiver's fix that cycle (NaN when none).

use super::acoustic::LinkEvent;
use super::world::Truth;
use crate::vehicle::dynamics::idx;
use ufss_flight::ccs::{ActuatorFrame, CcsTelemetry, PositionFix};
use ufss_flight::nav::ned_offset;
use ufss_flight::stc::AdaptTelemetry;

/// What one cycle produced: what its row and the observers (event log, metrics) are made
/// from.
pub struct Snapshot<'a> {
    /// Mission time (s).
    pub t_s: f64,
    /// The vehicle's truth at the cycle.
    pub truth: &'a Truth,
    /// What the CCS decided.
    pub tel: &'a CcsTelemetry<f64>,
    /// What the CCS commanded.
    pub act: &'a ActuatorFrame<f64>,
    /// The receiver's fix handed to the CCS this cycle.
    pub fix: Option<PositionFix>,
    /// What the acoustic link did since the last cycle.
    pub link: &'a [LinkEvent],
}

/// Which runs carry a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Every run.
    Base,
    /// Runs flown by a Phase II controller (`--controller lqg|adaptive|adaptive-online`):
    /// the regulator's mode, reason and gains (the Phase I runs' files keep their columns).
    Stc,
}

/// One telemetry channel.
#[derive(Clone, Copy)]
pub struct Column {
    /// Name.
    pub name: &'static str,
    /// SI unit (or `code`, `flag`, `bits`, `index`; `model`: the design model file's unit
    /// of that quantity).
    pub unit: &'static str,
    /// Its value in a snapshot.
    pub value: fn(&Snapshot) -> f64,
    /// Which runs carry it.
    pub group: Group,
}

const fn col(name: &'static str, unit: &'static str, value: fn(&Snapshot) -> f64) -> Column {
    Column {
        name,
        unit,
        value,
        group: Group::Base,
    }
}

const fn stc(name: &'static str, unit: &'static str, value: fn(&Snapshot) -> f64) -> Column {
    Column {
        name,
        unit,
        value,
        group: Group::Stc,
    }
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// Fix code: 0 none, 1 accepted, 2 rejected.
fn fix_code(s: &Snapshot) -> f64 {
    match s.tel.fix {
        None => 0.0,
        Some(r) if r.accepted => 1.0,
        Some(_) => 2.0,
    }
}

/// Distance from the estimated position to truth (m).
fn position_error(s: &Snapshot) -> f64 {
    let (en, ee) = ned_offset(&s.truth.position, &s.tel.position, 0.0);
    en.hypot(ee)
}

/// Every run's channels, in row order.
const BASE: &[Column] = &[
    col("t", "s", |s| s.t_s),
    // Truth.
    col("lat", "deg", |s| s.truth.position.lat.to_degrees()),
    col("lon", "deg", |s| s.truth.position.lon.to_degrees()),
    col("north", "m", |s| s.truth.x[idx::NORTH]),
    col("east", "m", |s| s.truth.x[idx::EAST]),
    col("depth", "m", |s| s.truth.x[idx::DEPTH]),
    col("heading", "rad", |s| {
        s.truth.x[idx::YAW].rem_euclid(std::f64::consts::TAU)
    }),
    col("pitch", "rad", |s| s.truth.x[idx::PITCH]),
    col("roll", "rad", |s| s.truth.x[idx::ROLL]),
    col("speed", "m/s", |s| s.truth.speed),
    col("current_north", "m/s", |s| s.truth.current_ned[0]),
    col("current_east", "m/s", |s| s.truth.current_ned[1]),
    col("battery_soc", "1", |s| s.truth.soc),
    // Actual actuator positions.
    col("upper_rudder", "rad", |s| s.truth.act.fins[0]),
    col("lower_rudder", "rad", |s| s.truth.act.fins[1]),
    col("port_elevator", "rad", |s| s.truth.act.fins[2]),
    col("starboard_elevator", "rad", |s| s.truth.act.fins[3]),
    col("rpm", "rpm", |s| s.truth.act.rpm),
    col("ballast", "kg", |s| s.truth.act.ballast_kg),
    col("trim", "m", |s| s.truth.act.trim_m),
    // CCS estimates.
    col("est_lat", "deg", |s| s.tel.position.lat.to_degrees()),
    col("est_lon", "deg", |s| s.tel.position.lon.to_degrees()),
    col("est_sd_north", "m", |s| s.tel.position_sd[0]),
    col("est_sd_east", "m", |s| s.tel.position_sd[1]),
    col("est_current_north", "m/s", |s| s.tel.current[0]),
    col("est_current_east", "m/s", |s| s.tel.current[1]),
    col("position_error", "m", position_error),
    // CCS modes and guidance.
    col("mode", "code", |s| f64::from(s.tel.mode.code())),
    col("source", "code", |s| f64::from(s.tel.source.code())),
    col("leg", "index", |s| s.tel.leg as f64),
    col("cross_track", "m", |s| s.tel.cross_track_m),
    col("distance_to_go", "m", |s| s.tel.distance_m),
    col("fix", "code", fix_code),
    col("fix_lat", "deg", |s| {
        s.fix.map_or(f64::NAN, |f| f.position.lat_deg())
    }),
    col("fix_lon", "deg", |s| {
        s.fix.map_or(f64::NAN, |f| f.position.lon_deg())
    }),
    col("sensor_faults", "bits", |s| f64::from(s.tel.sensor_faults)),
    // CCS commands.
    col("heading_cmd", "rad", |s| s.tel.heading_c),
    col("heading_error", "rad", |s| s.tel.heading_error),
    col("depth_cmd", "m", |s| s.tel.depth_c),
    col("depth_error", "m", |s| s.tel.depth_error),
    col("pitch_cmd", "rad", |s| s.tel.pitch_c),
    col("depth_mode", "code", |s| f64::from(s.tel.depth_mode.code())),
    col("integrator", "rad", |s| s.tel.integrator),
    col("integrator_held", "flag", |s| flag(s.tel.integrator_held)),
    col("rudder_cmd", "rad", |s| s.tel.rudder),
    col("elevator_cmd", "rad", |s| s.tel.elevator),
    col("roll_cmd", "rad", |s| s.tel.roll_deflection),
    // What a mission's probing signal added to the rudder and elevator commands (0 without).
    col("probe_rudder", "rad", |s| s.tel.probe_rudder),
    col("probe_elevator", "rad", |s| s.tel.probe_elevator),
    col("rpm_cmd", "rpm", |s| s.act.rpm),
    col("ballast_cmd", "kg", |s| s.act.ballast_kg),
    col("trim_cmd", "m", |s| s.act.trim_m),
    col("rudder_saturated", "flag", |s| flag(s.tel.rudder_saturated)),
    col("pitch_saturated", "flag", |s| flag(s.tel.pitch_saturated)),
    col("elevator_saturated", "flag", |s| {
        flag(s.tel.elevator_saturated)
    }),
    col("roll_saturated", "flag", |s| flag(s.tel.roll_saturated)),
    // Ballast: the true net buoyancy, the CCS's steady-flight estimate of it (NaN until
    // valid), and whether the closed-loop ballast controller has the tank.
    col("net_buoyancy", "N", |s| s.truth.net_buoyancy_n),
    col("net_buoyancy_est", "N", |s| s.tel.net_buoyancy_est),
    col("ballast_active", "flag", |s| flag(s.tel.ballast_active)),
];

/// The Phase II columns of one loop, made by the same code for every loop: `$prefix`
/// (`stc` for the depth loop, `stc_heading` for the heading loop) names them, `$field` is
/// the loop's regulator telemetry in [`CcsTelemetry`], `k` the LQ gains' names (the model's
/// states, then the integral) with their index, `params` the identified parameters'
/// indices.
///
/// Per loop (docs/phase2.md, "In the CCS"): which law had the fin and why
/// (`StcMode::code`, `Reason::code`), the LQ gains in use in the model's units (0 while
/// Phase I flies), the integral state and its anti-windup hold; for the adaptive regulator
/// the estimates of the identified parameters (the controller file's schedule axes, in
/// order: A12, A13, B11 for ufss_depth_vehicle; A22, B21 for ufss_heading) and their sigmas
/// in the model's units, the schedule cell per axis and the clamp bits (bit a: axis a off the
/// grid), the identifier's health over the supervisor's window (mean NIS per scalar,
/// rejected fraction), the excitation indicator (information gained over the window: sum of
/// ln(sigma(k - W) / sigma(k))), the unsafe gain applications so far. NaN while the
/// identifier does not run. The reference the LQG regulated to (`reference`, in `$unit`, SI:
/// the command, or where a moving reference has got to on a depth change) is NaN while the
/// LQG does not fly.
macro_rules! stc_channels {
    ($prefix:literal, $field:ident, $unit:literal, k: [$($kn:literal = $ki:literal),*], params: [$($pi:literal),*]) => {
        &[
            stc(concat!($prefix, "_mode"), "code", |s| f64::from(s.tel.$field.mode.code())),
            stc(concat!($prefix, "_reason"), "code", |s| {
                f64::from(s.tel.$field.reason.code())
            }),
            $(stc(concat!($prefix, "_k_", $kn), "model", |s| s.tel.$field.k[$ki]),)*
            stc(concat!($prefix, "_integral"), "model", |s| s.tel.$field.integral),
            stc(concat!($prefix, "_integral_held"), "flag", |s| {
                flag(s.tel.$field.integral_held)
            }),
            stc(concat!($prefix, "_reference"), $unit, |s| {
                if s.tel.$field.mode.is_lqg() {
                    s.tel.$field.reference
                } else {
                    f64::NAN
                }
            }),
            $(stc(concat!($prefix, "_est_", $pi), "model", |s| {
                adapt(&s.tel.$field.adapt, |a| a.estimate[$pi])
            }),)*
            $(stc(concat!($prefix, "_sigma_", $pi), "model", |s| {
                adapt(&s.tel.$field.adapt, |a| a.sigma[$pi])
            }),)*
            $(stc(concat!($prefix, "_cell_", $pi), "index", |s| {
                adapt(&s.tel.$field.adapt, |a| f64::from(a.cell[$pi]))
            }),)*
            stc(concat!($prefix, "_clamped"), "bits", |s| {
                adapt(&s.tel.$field.adapt, |a| f64::from(a.clamped))
            }),
            stc(concat!($prefix, "_nis"), "1", |s| adapt(&s.tel.$field.adapt, |a| a.nis)),
            stc(concat!($prefix, "_rejected"), "1", |s| {
                adapt(&s.tel.$field.adapt, |a| a.rejected)
            }),
            stc(concat!($prefix, "_excitation"), "1", |s| {
                adapt(&s.tel.$field.adapt, |a| a.excitation)
            }),
            stc(concat!($prefix, "_unsafe"), "index", |s| {
                f64::from(s.tel.$field.adapt.unsafe_count)
            }),
        ]
    };
}

/// The depth loop's Phase II columns (x1, pitch rate, pitch, depth rate, depth, integral).
const STC_DEPTH: &[Column] = stc_channels!(
    "stc",
    stc,
    "m",
    k: ["x1" = 0, "pitch_rate" = 1, "pitch" = 2, "depth_rate" = 3, "depth" = 4, "integral" = 5],
    params: [0, 1, 2]
);

/// The heading loop's Phase II columns (sway, yaw rate, heading, integral).
const STC_HEADING: &[Column] = stc_channels!(
    "stc_heading",
    stc_heading,
    "rad",
    k: ["sway" = 0, "yaw_rate" = 1, "heading" = 2, "integral" = 3],
    params: [0, 1]
);

/// A field of the adaptive telemetry, NaN while the identifier does not run.
fn adapt<const P: usize>(a: &AdaptTelemetry<f64, P>, f: fn(&AdaptTelemetry<f64, P>) -> f64) -> f64 {
    if a.running {
        f(a)
    } else {
        f64::NAN
    }
}

/// The channels in row order: the base, the depth loop's, the heading loop's.
const ALL: [Column; BASE.len() + STC_DEPTH.len() + STC_HEADING.len()] =
    join(&[BASE, STC_DEPTH, STC_HEADING]);

/// `parts` one after the other (`N` their total length).
const fn join<const N: usize>(parts: &[&[Column]]) -> [Column; N] {
    let mut out = [BASE[0]; N];
    let (mut k, mut p) = (0, 0);
    while p < parts.len() {
        let mut i = 0;
        while i < parts[p].len() {
            out[k] = parts[p][i];
            k += 1;
            i += 1;
        }
        p += 1;
    }
    out
}

/// The telemetry channels, in row order.
pub const CHANNELS: &[Column] = &ALL;

/// Number of telemetry columns.
pub const NCOL: usize = CHANNELS.len();

/// Telemetry columns: name and unit, in row order ([`CHANNELS`]).
pub const COLUMNS: [(&str, &str); NCOL] = {
    let mut out = [("", ""); NCOL];
    let mut i = 0;
    while i < NCOL {
        out[i] = (CHANNELS[i].name, CHANNELS[i].unit);
        i += 1;
    }
    out
};

/// The row of a snapshot.
pub fn row(s: &Snapshot) -> [f64; NCOL] {
    std::array::from_fn(|i| (CHANNELS[i].value)(s))
}
