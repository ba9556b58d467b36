//! The mission control table (seed paper, "Navigation and Guidance": "The waypoints are a set
//! of predetermined geodetic coordinates which are contained in a mission control table ...
//! the guidance routine can be instructed to obtain time scheduled heading and depth commands
//! from the mission control table"; "Speed, Ballast and Trim Control": speed as propeller rpm,
//! trim and ballast commands "also stored in the mission control table").
//!
//! Fixed capacity, no heap: up to [`MAX_WAYPOINTS`] waypoints, [`MAX_TIMED`] timed guidance
//! segments, [`MAX_TIMED`] timed speed/trim/ballast commands and [`MAX_REGION_VERTICES`]
//! vertices of the operating region. All values SI (m, s, rad); the ground side
//! (`ufss_sim::mission`) reads the paper's units from `missions/*.toml` and converts.
//! [`MissionTable::validate`] is the flight code's own check of a table, whoever built it.

use crate::nav::LatLon;
use crate::probe::{Probe, ProbeError};
use crate::units::FT;

/// Maximum number of waypoints.
pub const MAX_WAYPOINTS: usize = 64;
/// Maximum number of timed guidance segments, and of timed speed/trim/ballast commands.
pub const MAX_TIMED: usize = 64;
/// Maximum number of vertices of the operating-region polygon.
pub const MAX_REGION_VERTICES: usize = 32;
/// The UFSS's deepest operating depth, 1500 ft (paper, "Research Vehicle Overview").
pub const UFSS_MAX_DEPTH_M: f64 = 1500.0 * FT;

/// A list of at most `N` items in an array (no heap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedList<T: Copy + Default, const N: usize> {
    items: [T; N],
    len: usize,
}

impl<T: Copy + Default, const N: usize> Default for FixedList<T, N> {
    fn default() -> Self {
        Self {
            items: [T::default(); N],
            len: 0,
        }
    }
}

/// The list is full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Full {
    /// Its capacity.
    pub capacity: usize,
}

impl<T: Copy + Default, const N: usize> FixedList<T, N> {
    /// An empty list.
    pub fn new() -> Self {
        Self::default()
    }
    /// Appends an item; refuses when full.
    pub fn push(&mut self, item: T) -> Result<(), Full> {
        if self.len == N {
            return Err(Full { capacity: N });
        }
        self.items[self.len] = item;
        self.len += 1;
        Ok(())
    }
    /// The items.
    pub fn as_slice(&self) -> &[T] {
        &self.items[..self.len]
    }
    /// Number of items.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Item `i`, if present.
    pub fn get(&self, i: usize) -> Option<&T> {
        self.as_slice().get(i)
    }
}

/// A speed command: propeller rpm (the paper's form) or a speed through the water in knots,
/// converted to rpm by the CCS's open-loop map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpeedCommand {
    /// Propeller shaft speed (rpm).
    Rpm(f64),
    /// Speed through the water (kn).
    Knots(f64),
}

impl Default for SpeedCommand {
    fn default() -> Self {
        SpeedCommand::Rpm(0.0)
    }
}

impl SpeedCommand {
    fn value(&self) -> f64 {
        match *self {
            SpeedCommand::Rpm(v) | SpeedCommand::Knots(v) => v,
        }
    }
}

/// One waypoint: the end of a leg.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Waypoint {
    /// Geodetic position.
    pub position: LatLon,
    /// Depth commanded on the leg toward this waypoint (m).
    pub depth_m: f64,
    /// Speed commanded from the start of the leg (None: keep the present command).
    pub speed: Option<SpeedCommand>,
    /// The waypoint is reached within this distance (m).
    pub capture_radius_m: f64,
    /// Pop up for a fix on reaching this waypoint.
    pub popup: bool,
    /// A probing signal on the leg toward this waypoint (time from the leg's start: the
    /// previous waypoint's capture or pass, or the initial dive for the first leg).
    pub probe: Option<Probe>,
}

/// A time-scheduled guidance segment: heading and/or depth commands over `[start_s, end_s)`
/// of mission time, in place of waypoint guidance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimedSegment {
    /// Start (s of mission time).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// Heading command (rad from true north); None: waypoint guidance keeps steering.
    pub heading_rad: Option<f64>,
    /// Depth command (m); None: the leg's depth.
    pub depth_m: Option<f64>,
    /// A probing signal over the segment (time from `start_s`), in place of the leg's.
    pub probe: Option<Probe>,
}

/// A timed open-loop command (paper, "Speed, Ballast and Trim Control"); each field present
/// replaces the command in effect from `t_s` on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimedSetpoint {
    /// Time (s of mission time).
    pub t_s: f64,
    /// Speed.
    pub speed: Option<SpeedCommand>,
    /// Trim-mass position (m, forward positive).
    pub trim_m: Option<f64>,
    /// Ballast water in the tank (kg).
    pub ballast_kg: Option<f64>,
}

/// How the heading command is formed on a leg.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum TrackMode {
    /// The paper's guidance: steer at the waypoint from the estimated position.
    #[default]
    SteerToWaypoint,
    /// Line-of-sight track following on the leg (Fossen 2021, ch. 12, LOS guidance) with
    /// lookahead distance (m).
    Los {
        /// Lookahead distance Delta (m).
        lookahead_m: f64,
    },
    /// Integral LOS (Borhaug, Pavlov & Pettersen 2008): compensates a constant current.
    IntegralLos {
        /// Lookahead distance Delta (m).
        lookahead_m: f64,
        /// Integral gain sigma (dimensionless, 0 < sigma).
        sigma: f64,
    },
}

/// The launch point and what happens before the initial dive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Launch {
    /// Launch position (also the start of the first leg).
    pub position: LatLon,
    /// Mission time of the initial dive command (s); before it the elevators are 15 deg up.
    pub dive_at_s: f64,
    /// Speed at launch (before any other command).
    pub speed: SpeedCommand,
    /// Trim-mass position at launch (m).
    pub trim_m: f64,
    /// Ballast water at launch (kg).
    pub ballast_kg: f64,
}

/// When to pop up to near the surface for a position fix.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PopupSchedule {
    /// Pop up every this many seconds after the end of the last pop-up (None: not on a
    /// schedule; waypoints with `popup` still trigger one).
    pub interval_s: Option<f64>,
    /// Depth commanded for the fix (m): the antenna must be near the surface.
    pub depth_m: f64,
    /// Give up and dive back after this long without an accepted fix (s).
    pub timeout_s: f64,
    /// Stop the propeller once inside the surface band (the deeper of `depth_m` and the
    /// paper's 10 ft) and float up on the positive buoyancy until the fix or the timeout.
    /// The depth integrator is held there (paper, "Depth/Pitch Control"), so the loop alone
    /// settles a metre or so below a near-surface command, too deep for a GPS antenna;
    /// floating puts the antenna out of the water. Mission files default to true.
    pub float: bool,
}

/// What to do on a breach of a safety limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BreachAction {
    /// Abort: surface with positive buoyancy (ballast tank emptied, depth command 0,
    /// abort rpm), latched.
    #[default]
    Abort,
}

/// Safety limits, checked every CCS cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SafetyLimits {
    /// Deepest allowed measured depth (m); at most 1500 ft.
    pub max_depth_m: f64,
    /// Mission time limit (s).
    pub time_limit_s: f64,
    /// Operating region (empty: none).
    pub region: FixedList<LatLon, MAX_REGION_VERTICES>,
    /// Minimum battery state of charge (0..1).
    pub min_battery: f64,
    /// The action on a breach.
    pub on_breach: BreachAction,
    /// Shaft speed during an abort (rpm; 0 floats up on the positive buoyancy alone).
    pub abort_rpm: f64,
}

/// Which ballast control the mission asks for (seed paper, "Speed, Ballast and Trim Control":
/// the flown system is open loop; "A closed loop ballast control system, which maintains a
/// minimal positive buoyancy for safety has been designed and simulated").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BallastMode {
    /// As the CCS is configured (`CcsConfig::ballast`; open loop in the nominal settings).
    #[default]
    FromConfig,
    /// Open loop: the table's launch and timed ballast commands set the tank.
    Open,
    /// Closed loop: the table's commands set the tank until the CCS's ballast controller
    /// (`autopilot::BallastController`) takes over in steady flight at depth.
    Closed,
}

/// The mission's ballast-control settings; `None` values take the CCS's settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BallastPlan {
    /// Open or closed loop.
    pub control: BallastMode,
    /// Net positive buoyancy the closed loop holds (N).
    pub net_buoyancy_n: Option<f64>,
    /// The floor it never goes below (N): pumped out at the full rate below it.
    pub min_net_buoyancy_n: Option<f64>,
}

/// The whole table.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MissionTable {
    /// Launch point and initial settings.
    pub launch: Launch,
    /// Heading-command form on waypoint legs.
    pub track: TrackMode,
    /// Steer the estimated current's crab angle into the heading command.
    pub current_feedforward: bool,
    /// Waypoints in order (the last one is the recovery point).
    pub waypoints: FixedList<Waypoint, MAX_WAYPOINTS>,
    /// Timed guidance segments in time order, not overlapping.
    pub segments: FixedList<TimedSegment, MAX_TIMED>,
    /// Timed speed/trim/ballast commands in time order.
    pub setpoints: FixedList<TimedSetpoint, MAX_TIMED>,
    /// Pop-up schedule.
    pub popup: PopupSchedule,
    /// Safety limits.
    pub safety: SafetyLimits,
    /// Ballast control (open loop unless the table or the CCS asks for closed loop).
    pub ballast: BallastPlan,
}

/// What is wrong with a table (the flight code's own check).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MissionError {
    /// Neither waypoints nor timed segments: nothing to do.
    Empty,
    /// The launch point is not a valid latitude/longitude.
    LaunchPosition,
    /// A time is negative or not finite (`what` names it).
    Time(&'static str),
    /// Waypoint `index`'s position is invalid.
    WaypointPosition(usize),
    /// A depth is outside 0..=max (`what` names the place, `index` the item).
    Depth {
        /// Which depth.
        what: &'static str,
        /// Item index.
        index: usize,
        /// The value (m).
        value: f64,
        /// The largest allowed (m).
        max: f64,
    },
    /// A speed is negative or not finite (`index`: item, or 0 for the launch).
    Speed {
        /// Which speed.
        what: &'static str,
        /// Item index.
        index: usize,
    },
    /// A capture radius is not > 0 (waypoint `index`).
    CaptureRadius(usize),
    /// A timed segment ends before it starts or overlaps the previous one, or a timed
    /// command is earlier than the previous one (`what`, `index`).
    Order {
        /// Which list.
        what: &'static str,
        /// Item index.
        index: usize,
    },
    /// A heading is not finite.
    Heading(usize),
    /// A safety limit is out of range (`what`).
    Safety(&'static str),
    /// Pop-up settings out of range (`what`).
    Popup(&'static str),
    /// Track-following settings out of range.
    Track,
    /// A trim or ballast value is not finite, or ballast negative (`what`, `index`).
    Setpoint {
        /// Which value.
        what: &'static str,
        /// Item index.
        index: usize,
    },
    /// A ballast-control setting is out of range (`what`).
    Ballast(&'static str),
    /// A probe is invalid (`what`: "waypoint" or "timed", `index` the item).
    Probe {
        /// Which list.
        what: &'static str,
        /// Item index.
        index: usize,
        /// What is wrong.
        error: ProbeError,
    },
}

fn check_probe(what: &'static str, index: usize, p: &Option<Probe>) -> Result<(), MissionError> {
    match p.map(|p| p.validate()) {
        Some(Err(error)) => Err(MissionError::Probe { what, index, error }),
        _ => Ok(()),
    }
}

fn finite_nonneg(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl MissionTable {
    /// Checks the table: every value in range and every list in order. Depths are checked
    /// against the mission's own maximum depth, itself at most 1500 ft.
    pub fn validate(&self) -> Result<(), MissionError> {
        let s = &self.safety;
        if !(s.max_depth_m.is_finite() && s.max_depth_m > 0.0 && s.max_depth_m <= UFSS_MAX_DEPTH_M)
        {
            return Err(MissionError::Safety("max_depth"));
        }
        if !(s.time_limit_s.is_finite() && s.time_limit_s > 0.0) {
            return Err(MissionError::Safety("time_limit"));
        }
        if !(s.min_battery.is_finite() && (0.0..=1.0).contains(&s.min_battery)) {
            return Err(MissionError::Safety("min_battery"));
        }
        if !finite_nonneg(s.abort_rpm) {
            return Err(MissionError::Safety("abort_rpm"));
        }
        if !s.region.is_empty()
            && (s.region.len() < 3 || !s.region.as_slice().iter().all(|p| p.is_valid()))
        {
            return Err(MissionError::Safety("region"));
        }
        let max = s.max_depth_m;
        let depth = |what, index, value: f64| {
            if value.is_finite() && (0.0..=max).contains(&value) {
                Ok(())
            } else {
                Err(MissionError::Depth {
                    what,
                    index,
                    value,
                    max,
                })
            }
        };
        let speed = |what, index, v: &SpeedCommand| {
            if finite_nonneg(v.value()) {
                Ok(())
            } else {
                Err(MissionError::Speed { what, index })
            }
        };
        let l = &self.launch;
        if !l.position.is_valid() {
            return Err(MissionError::LaunchPosition);
        }
        if !finite_nonneg(l.dive_at_s) {
            return Err(MissionError::Time("launch.dive_at"));
        }
        speed("launch", 0, &l.speed)?;
        if !l.trim_m.is_finite() {
            return Err(MissionError::Setpoint {
                what: "launch.trim",
                index: 0,
            });
        }
        if !finite_nonneg(l.ballast_kg) {
            return Err(MissionError::Setpoint {
                what: "launch.ballast",
                index: 0,
            });
        }
        if self.waypoints.is_empty() && self.segments.is_empty() {
            return Err(MissionError::Empty);
        }
        for (i, w) in self.waypoints.as_slice().iter().enumerate() {
            if !w.position.is_valid() {
                return Err(MissionError::WaypointPosition(i));
            }
            depth("waypoint", i, w.depth_m)?;
            if let Some(v) = &w.speed {
                speed("waypoint", i, v)?;
            }
            if !(w.capture_radius_m.is_finite() && w.capture_radius_m > 0.0) {
                return Err(MissionError::CaptureRadius(i));
            }
            check_probe("waypoint", i, &w.probe)?;
        }
        let mut prev_end = 0.0;
        for (i, g) in self.segments.as_slice().iter().enumerate() {
            if !finite_nonneg(g.start_s) || !g.end_s.is_finite() {
                return Err(MissionError::Time("timed segment"));
            }
            if g.end_s <= g.start_s || g.start_s < prev_end {
                return Err(MissionError::Order {
                    what: "timed segment",
                    index: i,
                });
            }
            prev_end = g.end_s;
            if let Some(h) = g.heading_rad {
                if !h.is_finite() {
                    return Err(MissionError::Heading(i));
                }
            }
            if let Some(d) = g.depth_m {
                depth("timed segment", i, d)?;
            }
            check_probe("timed segment", i, &g.probe)?;
        }
        let mut prev_t = 0.0;
        for (i, c) in self.setpoints.as_slice().iter().enumerate() {
            if !finite_nonneg(c.t_s) {
                return Err(MissionError::Time("timed command"));
            }
            if c.t_s < prev_t {
                return Err(MissionError::Order {
                    what: "timed command",
                    index: i,
                });
            }
            prev_t = c.t_s;
            if let Some(v) = &c.speed {
                speed("timed command", i, v)?;
            }
            if c.trim_m.is_some_and(|t| !t.is_finite()) {
                return Err(MissionError::Setpoint {
                    what: "trim",
                    index: i,
                });
            }
            if c.ballast_kg.is_some_and(|b| !finite_nonneg(b)) {
                return Err(MissionError::Setpoint {
                    what: "ballast",
                    index: i,
                });
            }
        }
        let p = &self.popup;
        if let Some(iv) = p.interval_s {
            if !(iv.is_finite() && iv > 0.0) {
                return Err(MissionError::Popup("interval"));
            }
        }
        if !(p.depth_m.is_finite() && p.depth_m >= 0.0 && p.depth_m <= max) {
            return Err(MissionError::Popup("depth"));
        }
        if !(p.timeout_s.is_finite() && p.timeout_s > 0.0) {
            return Err(MissionError::Popup("timeout"));
        }
        let b = &self.ballast;
        if b.net_buoyancy_n.is_some_and(|v| !finite_nonneg(v)) {
            return Err(MissionError::Ballast("net_buoyancy"));
        }
        if b.min_net_buoyancy_n.is_some_and(|v| !finite_nonneg(v)) {
            return Err(MissionError::Ballast("min_net_buoyancy"));
        }
        if let (Some(t), Some(m)) = (b.net_buoyancy_n, b.min_net_buoyancy_n) {
            if m > t {
                return Err(MissionError::Ballast("min_net_buoyancy above net_buoyancy"));
            }
        }
        match self.track {
            TrackMode::SteerToWaypoint => {}
            TrackMode::Los { lookahead_m } => {
                if !(lookahead_m.is_finite() && lookahead_m > 0.0) {
                    return Err(MissionError::Track);
                }
            }
            TrackMode::IntegralLos { lookahead_m, sigma } => {
                if !(lookahead_m.is_finite()
                    && lookahead_m > 0.0
                    && sigma.is_finite()
                    && sigma > 0.0)
                {
                    return Err(MissionError::Track);
                }
            }
        }
        Ok(())
    }
}

impl core::fmt::Display for MissionError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            MissionError::Empty => write!(f, "the mission has no waypoints and no timed segments"),
            MissionError::LaunchPosition => write!(f, "launch: latitude/longitude out of range"),
            MissionError::Time(w) => write!(f, "{w}: time must be finite and >= 0"),
            MissionError::WaypointPosition(i) => {
                write!(f, "waypoint {}: latitude/longitude out of range", i + 1)
            }
            MissionError::Depth {
                what,
                index,
                value,
                max,
            } => write!(
                f,
                "{what} {}: depth {:.1} ft is outside 0..{:.1} ft",
                index + 1,
                value / FT,
                max / FT
            ),
            MissionError::Speed { what, index } => {
                write!(f, "{what} {}: speed must be finite and >= 0", index + 1)
            }
            MissionError::CaptureRadius(i) => {
                write!(f, "waypoint {}: capture radius must be > 0", i + 1)
            }
            MissionError::Order { what, index } => {
                write!(f, "{what} {}: out of time order or overlapping", index + 1)
            }
            MissionError::Heading(i) => write!(f, "timed segment {}: heading not finite", i + 1),
            MissionError::Safety(w) => write!(f, "safety.{w}: out of range"),
            MissionError::Popup(w) => write!(f, "popup.{w}: out of range"),
            MissionError::Track => write!(f, "guidance: lookahead and sigma must be > 0"),
            MissionError::Setpoint { what, index } => {
                write!(f, "{what} {}: must be finite (ballast >= 0)", index + 1)
            }
            MissionError::Ballast(w) => {
                write!(
                    f,
                    "ballast.{w}: out of range (finite, >= 0, minimum <= target)"
                )
            }
            MissionError::Probe { what, index, error } => {
                write!(f, "{what} {index}: probe: {error}")
            }
        }
    }
}

/// True when `p` is inside the polygon `region` (ray casting in the longitude-latitude plane,
/// longitudes taken relative to the first vertex so a region may straddle 180 deg; fine for
/// regions of a few hundred km away from the poles).
pub fn inside_region(region: &[LatLon], p: &LatLon) -> bool {
    if region.len() < 3 {
        return true;
    }
    let lon0 = region[0].lon;
    let x = crate::nav::wrap_lon(p.lon - lon0);
    let y = p.lat;
    let mut inside = false;
    let mut j = region.len() - 1;
    for i in 0..region.len() {
        let (xi, yi) = (crate::nav::wrap_lon(region[i].lon - lon0), region[i].lat);
        let (xj, yj) = (crate::nav::wrap_lon(region[j].lon - lon0), region[j].lat);
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
        j = i;
    }
    inside
}
