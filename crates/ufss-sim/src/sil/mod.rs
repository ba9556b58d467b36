//! Software in the loop: the flight CCS (`ufss_flight::ccs`) flying the 6-DOF vehicle
//! (seed paper, Fig. 2: sensors -> A/D -> CCS at 1 Hz -> actuators, and "UFSS Guidance and
//! Control").
//!
//! The vehicle is integrated at its own step (0.1 s, docs/vehicle-ufss.md section 9). At each
//! CCS cycle the vehicle's sensor suite (12-bit A/D channels, OMEGA or GPS receiver; one
//! seeded generator) is sampled and its readings, and only its readings, fill the CCS
//! [`SensorFrame`]; the battery reading is the battery monitor's state of charge. The
//! [`ActuatorFrame`](ufss_flight::ccs::ActuatorFrame) the cycle returns is held (zero-order hold) on the vehicle's actuators
//! until the next cycle. One telemetry row is recorded per cycle: truth and the CCS's
//! estimates, commands, modes, integrator and saturations at the same instant.
//!
//! The acoustic link ([`acoustic`]) carries the scheduled commands of [`SilOptions::acoustic`]
//! from the ship to the CCS's decoder (`SensorFrame::acoustic`) and the transponder's replies
//! (`ActuatorFrame::transponder`) back, delayed by the slant range over the speed of sound;
//! replies still in the water when the run ends are not logged.
//!
//! Position: the simulator's local NED origin is the launch point; truth latitude and
//! longitude are `offset_position(launch, north, east, 0)` (the same mapping turns the
//! receiver's fixes into geodetic fixes).

pub mod acoustic;

use crate::vehicle::sensors::{FixSpec, SensorConfig, SensorSuite};
use crate::vehicle::{Command, Dynamics, Ocean, Simulator, VehicleParams};
use acoustic::{AcousticConfig, AcousticLink, LinkEvent};
use ufss_flight::acoustic::AcousticCommand;
use ufss_flight::ccs::{
    Breach, Ccs, CcsConfig, CcsError, CcsMode, PositionFix, Reading, SensorFrame,
};
use ufss_flight::guidance::{CommandSource, LegEvent};
use ufss_flight::mission::MissionTable;
use ufss_flight::nav::{ned_offset, offset_position, LatLon};
use ufss_flight::units::FT;

/// Options of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SilOptions {
    /// Seed of the sensor noise and fix errors.
    pub seed: u64,
    /// Longest run (s of mission time); `None`: the mission's time limit plus 20 minutes (time
    /// for an abort at the limit to surface).
    pub duration_limit_s: Option<f64>,
    /// Vehicle integration step (s); 0.1 s (docs/vehicle-ufss.md section 9).
    pub step_s: f64,
    /// CCS cycle period (s); 1 s in the paper. A whole multiple of `step_s`.
    pub ccs_dt_s: f64,
    /// The vehicle's sensor suite; the paper's (A/D at 1 Hz, OMEGA) by default.
    pub sensors: SensorConfig,
    /// Uniform current north, east (m/s), added to the vehicle's default ocean.
    pub current_ne: [f64; 2],
    /// The acoustic command link (ship position, water, commands sent); none sent by
    /// default.
    pub acoustic: AcousticConfig,
}

impl Default for SilOptions {
    fn default() -> Self {
        Self {
            seed: 0,
            duration_limit_s: None,
            step_s: 0.1,
            ccs_dt_s: 1.0,
            sensors: SensorConfig::ufss(),
            current_ne: [0.0, 0.0],
            acoustic: AcousticConfig::default(),
        }
    }
}

impl SilOptions {
    /// The paper's suite with a GPS receiver instead of OMEGA.
    pub fn with_gps(mut self) -> Self {
        self.sensors.fixes = vec![FixSpec::gps()];
        self
    }
}

/// Why a run could not start.
#[derive(Debug, Clone, PartialEq)]
pub enum SilError {
    /// An option is out of range (`what` names it).
    Option(String),
    /// The vehicle model could not be built.
    Vehicle(String),
    /// The CCS refused the mission table or its settings.
    Ccs(CcsError),
    /// The progress observer asked the run to stop.
    Cancelled {
        /// Mission time reached (s).
        t_s: f64,
    },
}

impl std::fmt::Display for SilError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SilError::Option(s) => write!(f, "{s}"),
            SilError::Vehicle(s) => write!(f, "vehicle: {s}"),
            SilError::Ccs(e) => write!(f, "CCS refused the mission: {e:?}"),
            SilError::Cancelled { t_s } => write!(f, "run cancelled at mission time {t_s:.0} s"),
        }
    }
}

impl std::error::Error for SilError {}

/// Telemetry columns: name and SI unit, in row order. Flags are 0/1; codes are the flight
/// code's telemetry codes (`CcsMode::code`, `CommandSource::code`, `DepthMode::code`); `fix`
/// is 0 none, 1 accepted, 2 rejected, and `fix_lat`/`fix_lon` the receiver's fix that cycle
/// (NaN when none).
pub const COLUMNS: [(&str, &str); 57] = [
    ("t", "s"),
    // Truth.
    ("lat", "deg"),
    ("lon", "deg"),
    ("north", "m"),
    ("east", "m"),
    ("depth", "m"),
    ("heading", "rad"),
    ("pitch", "rad"),
    ("roll", "rad"),
    ("speed", "m/s"),
    ("current_north", "m/s"),
    ("current_east", "m/s"),
    ("battery_soc", "1"),
    // Actual actuator positions.
    ("upper_rudder", "rad"),
    ("lower_rudder", "rad"),
    ("port_elevator", "rad"),
    ("starboard_elevator", "rad"),
    ("rpm", "rpm"),
    ("ballast", "kg"),
    ("trim", "m"),
    // CCS estimates.
    ("est_lat", "deg"),
    ("est_lon", "deg"),
    ("est_sd_north", "m"),
    ("est_sd_east", "m"),
    ("est_current_north", "m/s"),
    ("est_current_east", "m/s"),
    ("position_error", "m"),
    // CCS modes and guidance.
    ("mode", "code"),
    ("source", "code"),
    ("leg", "index"),
    ("cross_track", "m"),
    ("distance_to_go", "m"),
    ("fix", "code"),
    ("fix_lat", "deg"),
    ("fix_lon", "deg"),
    ("sensor_faults", "bits"),
    // CCS commands.
    ("heading_cmd", "rad"),
    ("heading_error", "rad"),
    ("depth_cmd", "m"),
    ("depth_error", "m"),
    ("pitch_cmd", "rad"),
    ("depth_mode", "code"),
    ("integrator", "rad"),
    ("integrator_held", "flag"),
    ("rudder_cmd", "rad"),
    ("elevator_cmd", "rad"),
    ("roll_cmd", "rad"),
    ("rpm_cmd", "rpm"),
    ("ballast_cmd", "kg"),
    ("trim_cmd", "m"),
    ("rudder_saturated", "flag"),
    ("pitch_saturated", "flag"),
    ("elevator_saturated", "flag"),
    ("roll_saturated", "flag"),
    // Ballast: the true net buoyancy (fully submerged buoyancy at the depth minus the weight
    // with the tank's water), the CCS's steady-flight estimate of it (NaN until valid), and
    // whether the closed-loop ballast controller has the tank.
    ("net_buoyancy", "N"),
    ("net_buoyancy_est", "N"),
    ("ballast_active", "flag"),
];
/// Number of telemetry columns.
pub const NCOL: usize = COLUMNS.len();

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A waypoint was captured (within its radius, on the CCS's estimate).
    WaypointCaptured,
    /// A waypoint was passed outside its radius.
    WaypointPassed,
    /// A position fix was accepted by navigation.
    FixAccepted,
    /// A position fix was rejected by the residual gate.
    FixRejected,
    /// The CCS changed mode.
    ModeChange,
    /// A safety limit was breached: abort.
    Abort,
    /// The vehicle reached the surface at the end (mission complete or aborted).
    Surfaced,
    /// The CCS's screening replaced one or more readings by their last good values this cycle
    /// (invalid, non-finite or beyond the wild-point gate); `index` is the
    /// `CcsTelemetry::sensor_faults` bit set, the detail names the sensors.
    SensorScreened,
    /// A pop-up ended by its timeout without an accepted fix; `index` is the waypoint
    /// being steered to.
    PopupTimeout,
    /// A waypoint was given up on an acoustic skip command.
    WaypointSkipped,
    /// The ship sent an acoustic command (`index` the opcode; the detail gives the range
    /// and when it will be heard, or that it was lost).
    AcousticSent,
    /// A word (command or status reply) was lost in the water.
    AcousticLost,
    /// The vehicle's decoder received a command and the CCS carried it out.
    AcousticReceived,
    /// The decoder refused a word (damaged, unknown, out of range) or the CCS did not act on
    /// it (an abort under way).
    AcousticRejected,
    /// The ship heard the transponder's status reply (depth and position estimate, and its
    /// error against truth at that time).
    AcousticReply,
}

impl EventKind {
    /// Name used in event tables.
    pub const fn name(self) -> &'static str {
        match self {
            EventKind::WaypointCaptured => "waypoint_captured",
            EventKind::WaypointPassed => "waypoint_passed",
            EventKind::FixAccepted => "fix_accepted",
            EventKind::FixRejected => "fix_rejected",
            EventKind::ModeChange => "mode_change",
            EventKind::Abort => "abort",
            EventKind::Surfaced => "surfaced",
            EventKind::SensorScreened => "sensor_screened",
            EventKind::PopupTimeout => "popup_timeout",
            EventKind::WaypointSkipped => "waypoint_skipped",
            EventKind::AcousticSent => "acoustic_sent",
            EventKind::AcousticLost => "acoustic_lost",
            EventKind::AcousticReceived => "acoustic_received",
            EventKind::AcousticRejected => "acoustic_rejected",
            EventKind::AcousticReply => "acoustic_reply",
        }
    }
}

/// One event.
#[derive(Debug, Clone, PartialEq)]
pub struct SilEvent {
    /// Mission time (s).
    pub t_s: f64,
    /// Kind.
    pub kind: EventKind,
    /// Waypoint index, breach code or new mode code (-1 when none).
    pub index: i64,
    /// Human-readable detail.
    pub detail: String,
}

/// The numbers of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SilSummary {
    /// Waypoints in the table.
    pub waypoints_total: usize,
    /// Distinct waypoints captured.
    pub waypoints_captured: usize,
    /// Waypoints passed outside their radius.
    pub waypoints_passed: usize,
    /// Waypoints given up on acoustic skip commands.
    pub waypoints_skipped: usize,
    /// Acoustic commands sent by the ship.
    pub acoustic_sent: usize,
    /// Acoustic commands the CCS carried out.
    pub acoustic_acted: usize,
    /// Status replies heard (and decoded) at the ship.
    pub acoustic_replies: usize,
    /// The CCS reached `Complete`.
    pub completed: bool,
    /// The breach that aborted the mission, if any.
    pub abort: Option<Breach>,
    /// The vehicle was at the surface when the run ended.
    pub surfaced: bool,
    /// Mission time at the end of the run (s).
    pub mission_time_s: f64,
    /// Deepest true depth (m).
    pub max_depth_m: f64,
    /// Final estimated position minus truth (m).
    pub final_position_error_m: f64,
    /// Final true distance from the last waypoint (the recovery point) (m).
    pub final_distance_to_recovery_m: f64,
    /// True distance from the recovery point when the CCS declared the mission complete (m).
    pub completion_distance_to_recovery_m: Option<f64>,
    /// Fixes accepted and rejected.
    pub fixes_accepted: usize,
    /// Fixes rejected.
    pub fixes_rejected: usize,
    /// Dead-reckoning drift between accepted fixes: the change of the position error
    /// (estimate - truth) from just after one accepted fix (or launch) to just before the
    /// next, as a percentage of the distance run over the ground (intervals over 100 m): the
    /// largest.
    pub dr_error_percent_max: Option<f64>,
    /// ... and the mean over the fix intervals.
    pub dr_error_percent_mean: Option<f64>,
    /// Final estimated current north, east (m/s).
    pub current_estimate_ne: [f64; 2],
    /// True current north, east at the final depth (m/s).
    pub current_truth_ne: [f64; 2],
    /// Distance run over the ground (m).
    pub distance_run_m: f64,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct SilRun {
    /// One row of [`COLUMNS`] per CCS cycle.
    pub rows: Vec<[f64; NCOL]>,
    /// Events in time order.
    pub events: Vec<SilEvent>,
    /// Summary.
    pub summary: SilSummary,
}

impl SilRun {
    /// Column `name` of the telemetry.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = COLUMNS.iter().position(|(n, _)| *n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

fn mode_name(m: CcsMode) -> String {
    match m {
        CcsMode::PreDive => "pre-dive".into(),
        CcsMode::Mission => "mission".into(),
        CcsMode::Popup => "pop-up".into(),
        CcsMode::Complete => "complete".into(),
        CcsMode::Abort(b) => format!("abort ({b:?})"),
    }
}

/// The events-log entry of something the acoustic link did; `sent_truth` is the vehicle's
/// true position when a reply was transmitted (its estimate is compared with it).
fn link_event(e: &LinkEvent, sent_truth: &LatLon) -> SilEvent {
    let reply_op = i64::from(ufss_flight::acoustic::OP_STATUS_REPLY);
    match *e {
        LinkEvent::Sent {
            t_s,
            command,
            range_m,
            arrives_s,
            damaged,
        } => {
            let what = describe(&command);
            let (kind, detail) = match arrives_s {
                Some(a) => (
                    EventKind::AcousticSent,
                    format!(
                        "{what}: range {range_m:.0} m, heard at {a:.1} s{}",
                        if damaged { " (damaged on the way)" } else { "" }
                    ),
                ),
                None => (
                    EventKind::AcousticLost,
                    format!("{what}: lost on the way down (range {range_m:.0} m)"),
                ),
            };
            SilEvent {
                t_s,
                kind,
                index: i64::from(command.opcode()),
                detail,
            }
        }
        LinkEvent::Reply {
            t_s,
            reply: Some(r),
        } => {
            let (dn, de) = ned_offset(sent_truth, &r.position, 0.0);
            SilEvent {
                t_s,
                kind: EventKind::AcousticReply,
                index: reply_op,
                detail: format!(
                    "status: depth {:.1} ft, position {:.5}, {:.5} deg ({:.0} m from truth), \
                     mode {}, waypoint {}",
                    r.depth_m / FT,
                    r.position.lat_deg(),
                    r.position.lon_deg(),
                    dn.hypot(de),
                    r.mode,
                    r.leg
                ),
            }
        }
        LinkEvent::Reply { t_s, reply: None } => SilEvent {
            t_s,
            kind: EventKind::AcousticRejected,
            index: reply_op,
            detail: "status reply damaged: refused by its CRC".into(),
        },
        LinkEvent::ReplyLost { t_s } => SilEvent {
            t_s,
            kind: EventKind::AcousticLost,
            index: reply_op,
            detail: "status reply lost on the way up".into(),
        },
    }
}

fn describe(c: &AcousticCommand) -> String {
    match *c {
        AcousticCommand::NewDepth { depth_m } => format!("new depth {:.1} ft", depth_m / FT),
        AcousticCommand::NewHeading { heading_rad } => {
            format!("new heading {:.2} deg", heading_rad.to_degrees())
        }
        AcousticCommand::AbortSurface => "abort and surface".into(),
        AcousticCommand::SkipWaypoint => "skip to the next waypoint".into(),
        AcousticCommand::StatusPing => "status ping".into(),
    }
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// Depth (m) below which the vehicle counts as at the surface at the end of a run.
const SURFACED_M: f64 = 1.0;

/// Flies `table` on the vehicle `vehicle` with the flight CCS (f64, the paper's Phase I
/// autopilots and navigation, `CcsConfig::nominal`). The vehicle starts at rest floating at
/// the launch point, heading toward the first waypoint. The run ends when the CCS has
/// completed the mission (or aborted) and the vehicle is at the surface, or at the duration
/// limit.
pub fn run_mission(
    table: &MissionTable,
    vehicle: &VehicleParams,
    options: &SilOptions,
) -> Result<SilRun, SilError> {
    run_mission_observed(table, vehicle, options, &mut |_, _| true)
}

/// CCS cycles between calls of a progress observer (10 minutes of mission time at 1 Hz).
pub const PROGRESS_EVERY: usize = 600;

/// [`run_mission`] with a progress observer: `observer(t_s, limit_s)` is called at the first
/// cycle and every [`PROGRESS_EVERY`] cycles with the mission time reached and the run's
/// duration limit; returning false stops the run with [`SilError::Cancelled`].
pub fn run_mission_observed(
    table: &MissionTable,
    vehicle: &VehicleParams,
    options: &SilOptions,
    observer: &mut dyn FnMut(f64, f64) -> bool,
) -> Result<SilRun, SilError> {
    let o = options;
    if !(o.step_s.is_finite() && o.step_s > 0.0) {
        return Err(SilError::Option(format!(
            "integration step must be positive; got {} s",
            o.step_s
        )));
    }
    if !(o.ccs_dt_s.is_finite() && o.ccs_dt_s >= o.step_s) {
        return Err(SilError::Option(format!(
            "CCS period must be at least the integration step; got {} s",
            o.ccs_dt_s
        )));
    }
    let ratio = o.ccs_dt_s / o.step_s;
    let substeps = ratio.round() as usize;
    if (ratio - substeps as f64).abs() > 1e-9 * ratio {
        return Err(SilError::Option(format!(
            "CCS period {} s is not a whole number of integration steps of {} s",
            o.ccs_dt_s, o.step_s
        )));
    }
    if o.current_ne.iter().any(|c| !c.is_finite()) {
        return Err(SilError::Option("current must be finite".into()));
    }
    let limit = o
        .duration_limit_s
        .unwrap_or(table.safety.time_limit_s + 1200.0);
    if !(limit.is_finite() && limit >= 0.0) {
        return Err(SilError::Option(format!(
            "duration limit must be non-negative and finite; got {limit} s"
        )));
    }
    o.acoustic.validate().map_err(SilError::Option)?;
    let ccs = Ccs::new(CcsConfig::<f64>::nominal(o.ccs_dt_s), *table).map_err(SilError::Ccs)?;
    let mut st = ccs.init().map_err(SilError::Ccs)?;
    let mut ocean = Ocean::default_for(vehicle.file.mass.reference_density_kg_m3);
    ocean.current_uniform[0] += o.current_ne[0];
    ocean.current_uniform[1] += o.current_ne[1];
    let dynamics = Dynamics::new(vehicle.clone(), ocean).map_err(|e| SilError::Vehicle(e.0))?;
    let origin = table.launch.position;
    let psi0 = table.waypoints.as_slice().first().map_or(0.0, |w| {
        let (dn, de) = ned_offset(&origin, &w.position, 0.0);
        de.atan2(dn)
    });
    let mut sim = Simulator::at_surface(dynamics, psi0, o.step_s);
    let mut suite = SensorSuite::new(o.sensors.clone(), o.seed);

    let cycles = (limit / o.ccs_dt_s).floor() as usize;
    let mut rows = Vec::with_capacity(cycles + 1);
    let mut events = Vec::new();
    let mut captured = vec![false; table.waypoints.len()];
    let mut passed = 0usize;
    let mut prev_mode: Option<CcsMode> = None;
    let (mut fixes_ok, mut fixes_bad) = (0usize, 0usize);
    let mut max_depth = 0.0f64;
    let mut distance = 0.0f64;
    let mut dist_at_fix = 0.0f64;
    let mut err_after_fix = (0.0f64, 0.0f64);
    let mut dr_pct = Vec::new();
    let mut completed = false;
    let mut at_completion = None;
    let mut abort = None;
    let mut surfaced = false;
    let mut last_ne = (sim.x[0], sim.x[1]);

    let mut link = AcousticLink::new(o.acoustic.clone(), o.seed);
    let ship_ne = ned_offset(&origin, &link.ship(&origin), 0.0);
    let mut link_events = Vec::new();
    let mut replies_truth = std::collections::VecDeque::new();
    let (mut skipped, mut acoustic_sent, mut acoustic_acted, mut acoustic_replies) =
        (0usize, 0usize, 0usize, 0usize);

    let mut seen_fixes = vec![0usize; o.sensors.fixes.len()];
    let mut final_est = (origin, [0.0; 2]);

    for k in 0..=cycles {
        if k % PROGRESS_EVERY == 0 && !observer(sim.t, limit) {
            return Err(SilError::Cancelled { t_s: sim.t });
        }
        // Sensors at the cycle time.
        suite.sample(&sim);
        let t = sim.t;
        let read = |i: usize| -> Reading<f64> {
            match suite.channels.get(i) {
                Some(c) if c.t.last().is_some_and(|&ts| (ts - t).abs() < 1e-6) => {
                    let v = *c.v.last().unwrap_or(&f64::NAN);
                    if v.is_finite() {
                        Reading::ok(v)
                    } else {
                        Reading::missing()
                    }
                }
                _ => Reading::missing(),
            }
        };
        let mut frame = SensorFrame {
            battery: Reading::ok(sim.soc()),
            ..SensorFrame::default()
        };
        for (i, a) in o.sensors.analog.iter().enumerate() {
            use crate::vehicle::sensors::Quantity as Q;
            let slot = match a.quantity {
                Q::Speed => &mut frame.speed,
                Q::Heading => &mut frame.heading,
                Q::Depth => &mut frame.depth,
                Q::Pitch => &mut frame.pitch,
                Q::Roll => &mut frame.roll,
                Q::RollRate => &mut frame.p,
                Q::PitchRate => &mut frame.q,
                Q::YawRate => &mut frame.r,
            };
            *slot = read(i);
        }
        for (k, spec) in o.sensors.fixes.iter().enumerate() {
            let list = &suite.fixes[k];
            if list.len() > seen_fixes[k] {
                seen_fixes[k] = list.len();
                if let Some(f) = list.last() {
                    frame.fix = Some(PositionFix {
                        position: offset_position(&origin, f.north, f.east, 0.0),
                        sigma_m: spec.sigma_m,
                    });
                }
            }
        }
        // Truth at the cycle time.
        let x = sim.x;
        let truth = offset_position(&origin, x[0], x[1], 0.0);
        distance += (x[0] - last_ne.0).hypot(x[1] - last_ne.1);
        last_ne = (x[0], x[1]);
        max_depth = max_depth.max(x[2]);
        let dr_before = st.nav.position;

        // The acoustic link: the slant range from the ship at the surface.
        let range = (x[0] - ship_ne.0).hypot(x[1] - ship_ne.1).hypot(x[2]);
        frame.acoustic = link.downlink(t, range, &mut link_events);

        let timeouts_before = st.guidance.popup_timeouts;
        let (a, tel) = ccs.step(&mut st, &frame);
        let act = a;
        if let Some(r) = tel.acoustic {
            let (kind, detail) = match r.decoded {
                Ok(c) if r.acted => {
                    acoustic_acted += 1;
                    (EventKind::AcousticReceived, describe(&c))
                }
                Ok(c) => (
                    EventKind::AcousticRejected,
                    format!("{} not carried out: {}", describe(&c), mode_name(tel.mode)),
                ),
                Err(e) => (
                    EventKind::AcousticRejected,
                    format!("word {:#010x} refused by the decoder: {e:?}", r.word),
                ),
            };
            events.push(SilEvent {
                t_s: t,
                kind,
                index: i64::from(r.word >> 28),
                detail,
            });
        }
        if act.transponder.is_some() {
            replies_truth.push_back(truth);
        }
        link.uplink(t, range, act.transponder, &mut link_events);
        for e in link_events.drain(..) {
            acoustic_sent += usize::from(matches!(e, LinkEvent::Sent { .. }));
            acoustic_replies += usize::from(matches!(e, LinkEvent::Reply { reply: Some(_), .. }));
            let sent_truth = match e {
                LinkEvent::Sent { .. } => None,
                _ => replies_truth.pop_front(),
            };
            events.push(link_event(&e, &sent_truth.unwrap_or(truth)));
        }
        if tel.sensor_faults != 0 {
            const NAMES: [&str; 9] = [
                "speed", "heading", "depth", "pitch", "roll", "p", "q", "r", "battery",
            ];
            let names: Vec<&str> = (0..9)
                .filter(|i| tel.sensor_faults & (1 << i) != 0)
                .map(|i| NAMES[i])
                .collect();
            events.push(SilEvent {
                t_s: t,
                kind: EventKind::SensorScreened,
                index: i64::from(tel.sensor_faults),
                detail: format!("held last good {}", names.join(", ")),
            });
        }
        if st.guidance.popup_timeouts > timeouts_before {
            events.push(SilEvent {
                t_s: t,
                kind: EventKind::PopupTimeout,
                index: tel.leg as i64,
                detail: format!("pop-up timed out at depth {:.1} m without a fix", x[2]),
            });
        }

        // Events.
        if prev_mode != Some(tel.mode) {
            if let CcsMode::Abort(b) = tel.mode {
                abort = Some(b);
                events.push(SilEvent {
                    t_s: t,
                    kind: EventKind::Abort,
                    index: i64::from(b.code()),
                    detail: format!("{b:?} breach at depth {:.1} m", x[2]),
                });
            }
            events.push(SilEvent {
                t_s: t,
                kind: EventKind::ModeChange,
                index: i64::from(tel.mode.code()),
                detail: mode_name(tel.mode),
            });
            prev_mode = Some(tel.mode);
        }
        if tel.mode == CcsMode::Complete && !completed {
            completed = true;
            at_completion = table.waypoints.as_slice().last().map(|w| {
                let (dn, de) = ned_offset(&w.position, &truth, 0.0);
                dn.hypot(de)
            });
        }
        let leg_event = match tel.event {
            LegEvent::Captured(i) => {
                if let Some(c) = captured.get_mut(i) {
                    *c = true;
                }
                Some((i, EventKind::WaypointCaptured, "captured"))
            }
            LegEvent::Passed(i) => {
                passed += 1;
                Some((i, EventKind::WaypointPassed, "passed outside its radius"))
            }
            LegEvent::Skipped(i) => {
                skipped += 1;
                Some((i, EventKind::WaypointSkipped, "skipped on acoustic command"))
            }
            LegEvent::None => None,
        };
        if let Some((i, kind, what)) = leg_event {
            events.push(SilEvent {
                t_s: t,
                kind,
                index: i as i64,
                detail: format!("waypoint {i} {what}"),
            });
        }
        let mut fix_code = 0.0;
        if let Some(r) = tel.fix {
            let mag = r.y[0].hypot(r.y[1]);
            if r.accepted {
                fix_code = 1.0;
                fixes_ok += 1;
                // Dead-reckoning drift since the previous accepted fix: the change of the
                // error vector (estimate - truth) from just after that fix to just before
                // this one, per metre run over the ground.
                let before = ned_offset(&truth, &dr_before, 0.0);
                let after = ned_offset(&truth, &tel.position, 0.0);
                let run = distance - dist_at_fix;
                if run > 100.0 {
                    let g = (before.0 - err_after_fix.0).hypot(before.1 - err_after_fix.1);
                    dr_pct.push(100.0 * g / run);
                }
                err_after_fix = after;
                dist_at_fix = distance;
            } else {
                fix_code = 2.0;
                fixes_bad += 1;
            }
            events.push(SilEvent {
                t_s: t,
                kind: if r.accepted {
                    EventKind::FixAccepted
                } else {
                    EventKind::FixRejected
                },
                index: -1,
                detail: format!("innovation {mag:.0} m, chi2 {:.2}", r.chi2),
            });
        }

        // The row.
        let (en, ee) = ned_offset(&truth, &tel.position, 0.0);
        let cur = sim.dynamics.ocean().current_ned(x[2], t);
        let rad = |v: f64| v.to_degrees();
        let row: [f64; NCOL] = [
            t,
            rad(truth.lat),
            rad(truth.lon),
            x[0],
            x[1],
            x[2],
            x[5].rem_euclid(std::f64::consts::TAU),
            x[4],
            x[3],
            sim.speed(),
            cur[0],
            cur[1],
            sim.soc(),
            sim.act.fins[0],
            sim.act.fins[1],
            sim.act.fins[2],
            sim.act.fins[3],
            sim.act.rpm,
            sim.act.ballast_kg,
            sim.act.trim_m,
            rad(tel.position.lat),
            rad(tel.position.lon),
            tel.position_sd[0],
            tel.position_sd[1],
            tel.current[0],
            tel.current[1],
            en.hypot(ee),
            f64::from(tel.mode.code()),
            f64::from(tel.source.code()),
            tel.leg as f64,
            tel.cross_track_m,
            tel.distance_m,
            fix_code,
            frame.fix.map_or(f64::NAN, |f| f.position.lat_deg()),
            frame.fix.map_or(f64::NAN, |f| f.position.lon_deg()),
            f64::from(tel.sensor_faults),
            tel.heading_c,
            tel.heading_error,
            tel.depth_c,
            tel.depth_error,
            tel.pitch_c,
            f64::from(tel.depth_mode.code()),
            tel.integrator,
            flag(tel.integrator_held),
            tel.rudder,
            tel.elevator,
            tel.roll_deflection,
            act.rpm,
            act.ballast_kg,
            act.trim_m,
            flag(tel.rudder_saturated),
            flag(tel.pitch_saturated),
            flag(tel.elevator_saturated),
            flag(tel.roll_saturated),
            sim.dynamics.buoyancy_at(x[2]) - sim.mass().m * crate::vehicle::params::G,
            tel.net_buoyancy_est,
            flag(tel.ballast_active),
        ];
        rows.push(row);
        final_est = (tel.position, tel.current);

        // End of the run: the mission is over and the vehicle is at the surface.
        let over = tel.source == CommandSource::Complete || matches!(tel.mode, CcsMode::Abort(_));
        if over && x[2] < SURFACED_M {
            surfaced = true;
            events.push(SilEvent {
                t_s: t,
                kind: EventKind::Surfaced,
                index: -1,
                detail: format!("at the surface, depth {:.2} m", x[2]),
            });
            break;
        }
        // Actuators: the frame held until the next cycle.
        let cmd = Command {
            fins: act.fins,
            rpm: act.rpm,
            ballast_kg: Some(act.ballast_kg),
            trim_m: Some(act.trim_m),
        };
        for _ in 0..substeps {
            sim.step(&cmd);
        }
        // Cycle times exact (k * ccs_dt), so that the 1 Hz A/D samples fall due on them
        // instead of nanoseconds early after thousands of 0.1 s steps.
        sim.t = (k + 1) as f64 * o.ccs_dt_s;
    }

    // Link events carry their own times (a command is sent, a reply heard, between cycles):
    // the log in time order, same-time events in the order they happened.
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let x = sim.x;
    let truth = offset_position(&origin, x[0], x[1], 0.0);
    let (en, ee) = ned_offset(&truth, &final_est.0, 0.0);
    let recovery = table.waypoints.as_slice().last().map_or(f64::NAN, |w| {
        let (dn, de) = ned_offset(&w.position, &truth, 0.0);
        dn.hypot(de)
    });
    let cur = sim.dynamics.ocean().current_ned(x[2], sim.t);
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let summary = SilSummary {
        waypoints_total: table.waypoints.len(),
        waypoints_captured: captured.iter().filter(|c| **c).count(),
        waypoints_passed: passed,
        waypoints_skipped: skipped,
        acoustic_sent,
        acoustic_acted,
        acoustic_replies,
        completed,
        abort,
        surfaced,
        mission_time_s: rows.last().map_or(0.0, |r| r[0]),
        max_depth_m: max_depth,
        final_position_error_m: en.hypot(ee),
        final_distance_to_recovery_m: recovery,
        completion_distance_to_recovery_m: at_completion,
        fixes_accepted: fixes_ok,
        fixes_rejected: fixes_bad,
        dr_error_percent_max: dr_pct.iter().cloned().reduce(f64::max),
        dr_error_percent_mean: mean(&dr_pct),
        current_estimate_ne: final_est.1,
        current_truth_ne: [cur[0], cur[1]],
        distance_run_m: distance,
    };
    Ok(SilRun {
        rows,
        events,
        summary,
    })
}
