//! Mission control table files (`missions/*.toml`): parsing, validation with clear messages,
//! and conversion into the flight code's fixed-capacity [`MissionTable`].
//!
//! The file uses the paper's units with explicit suffixes (deg, ft, kn or rpm, lb, in, s); see
//! `missions/survey.toml` and `docs/ccs.md` for the format. Every problem found is reported
//! with the file, the line, the key, what is wrong and what is allowed; nothing panics.

pub mod scenario;

use serde::Deserialize;
use std::path::Path;
use toml::Spanned;
use ufss_flight::mission::{
    BallastMode, BreachAction, MissionTable, SpeedCommand, TimedSegment, TimedSetpoint, TrackMode,
    Waypoint, MAX_REGION_VERTICES, MAX_TIMED, MAX_WAYPOINTS,
};
use ufss_flight::nav::{ned_offset, LatLon};
use ufss_flight::probe::{
    Channel, Probe, Signal, MAX_AMPLITUDE_DEG, MAX_TIME_S as PROBE_MAX_TIME_S, PRBS_MAX_BITS,
    PRBS_MIN_BITS,
};

use crate::sil::controller::CONTROLLERS;
use ufss_flight::units::{FT, INCH, LB, LBF};
/// Deepest operating depth of the UFSS (paper, "Research Vehicle Overview": 25 to 1500 ft).
pub const UFSS_MAX_DEPTH_FT: f64 = 1500.0;
/// Largest shaft speed (paper: 0 to 200 rpm).
pub const MAX_RPM: f64 = 200.0;
/// Largest speed command in knots (the paper's theoretical maximum is "over 9 knots").
pub const MAX_KNOTS: f64 = 10.0;

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    name: Option<String>,
    description: Option<String>,
    launch: LaunchDoc,
    guidance: Option<GuidanceDoc>,
    popup: Option<PopupDoc>,
    safety: SafetyDoc,
    ballast: Option<BallastDoc>,
    #[serde(default)]
    waypoint: Vec<WaypointDoc>,
    #[serde(default)]
    timed: Vec<TimedDoc>,
    #[serde(default)]
    command: Vec<CommandDoc>,
    controller: Option<ControllerDoc>,
}

/// `[controller]`: the flight controller the mission asks for and its files (names or paths,
/// resolved by the caller: `ufss.run` looks a path up relative to the mission file, else a
/// shipped name).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerDoc {
    law: S<String>,
    model: Option<S<String>>,
    controller_file: Option<S<String>>,
    design_model: Option<S<String>>,
    schedule: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LaunchDoc {
    lat_deg: S<f64>,
    lon_deg: S<f64>,
    dive_at_s: S<f64>,
    speed_rpm: Option<S<f64>>,
    speed_kn: Option<S<f64>>,
    trim_in: Option<S<f64>>,
    ballast_lb: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GuidanceDoc {
    track: Option<S<String>>,
    lookahead_ft: Option<S<f64>>,
    ilos_sigma: Option<S<f64>>,
    current_feedforward: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PopupDoc {
    interval_s: Option<S<f64>>,
    depth_ft: S<f64>,
    timeout_s: S<f64>,
    float: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SafetyDoc {
    max_depth_ft: S<f64>,
    time_limit_s: S<f64>,
    min_battery_percent: S<f64>,
    on_breach: S<String>,
    abort_rpm: Option<S<f64>>,
    region: Option<Vec<S<[f64; 2]>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BallastDoc {
    control: S<String>,
    net_buoyancy_lb: Option<S<f64>>,
    min_net_buoyancy_lb: Option<S<f64>>,
}

/// Largest net buoyancy a `[ballast]` table may ask for (lb): the UFSS's 40 kg tank spans
/// about 88 lb; its launch trim is 25 lb positive.
pub const MAX_NET_BUOYANCY_LB: f64 = 50.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointDoc {
    name: Option<String>,
    lat_deg: S<f64>,
    lon_deg: S<f64>,
    depth_ft: S<f64>,
    speed_rpm: Option<S<f64>>,
    speed_kn: Option<S<f64>>,
    capture_radius_ft: S<f64>,
    popup: Option<bool>,
    probe: Option<ProbeDoc>,
}

/// `probe = { channel = "elevator" | "rudder", signal = "square" | "prbs", amplitude_deg,
/// period_s (square) | bit_s, register, seed (prbs) }` on a waypoint (the leg toward it) or
/// a timed segment.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProbeDoc {
    channel: S<String>,
    signal: S<String>,
    amplitude_deg: S<f64>,
    period_s: Option<S<f64>>,
    bit_s: Option<S<f64>>,
    register: Option<S<i64>>,
    seed: Option<S<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TimedDoc {
    start_s: S<f64>,
    end_s: Option<S<f64>>,
    duration_s: Option<S<f64>>,
    heading_deg: Option<S<f64>>,
    depth_ft: Option<S<f64>>,
    probe: Option<ProbeDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandDoc {
    t_s: S<f64>,
    speed_rpm: Option<S<f64>>,
    speed_kn: Option<S<f64>>,
    trim_in: Option<S<f64>>,
    ballast_lb: Option<S<f64>>,
}

pub use crate::files::Problem;
use crate::files::{toml_problem, FileError};

/// A refused mission or scenario file: every problem found, one line each
/// ([`crate::files::FileError`]).
pub type MissionFileError = FileError;

/// A parsed, validated mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// Name (the file stem when the file gives none).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Waypoint names (`waypoint N` when not given), one per waypoint.
    pub waypoint_names: Vec<String>,
    /// The flight-side table.
    pub table: MissionTable,
    /// The `[controller]` table, when the file has one.
    pub controller: Option<MissionController>,
}

/// The files a `[controller]` table may name: the key, the kind of file (`ufss.data.KINDS`,
/// or `"schedule"` for a folder written by `ufss schedule` or its `schedule.ufss`) and the
/// laws ([`CONTROLLERS`]) that take it. `ufss run`'s options of the same names
/// (`--model`, `--controller-file`, ...) follow the same table.
pub const CONTROLLER_FILE_KEYS: &[(&str, &str, &[&str])] = &[
    ("model", "models", &["lqg", "adaptive", "adaptive-online"]),
    (
        "controller_file",
        "controllers",
        &["lqg", "adaptive", "adaptive-online"],
    ),
    ("design_model", "models", &["lqg"]),
    ("schedule", "schedule", &["adaptive"]),
    (
        "heading_model",
        "models",
        &["lqg", "adaptive", "adaptive-online"],
    ),
    (
        "heading_controller_file",
        "controllers",
        &["lqg", "adaptive", "adaptive-online"],
    ),
];

/// One file named by a mission's `[controller]` table, as written (not resolved).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerFile {
    key: &'static str,
    kind: &'static str,
    value: String,
    line: usize,
}

impl ControllerFile {
    /// The key ([`CONTROLLER_FILE_KEYS`]: `model`, `controller_file`, `design_model`,
    /// `schedule`, `heading_model`, `heading_controller_file`).
    pub fn key(&self) -> &'static str {
        self.key
    }
    /// The kind of file ([`CONTROLLER_FILE_KEYS`]).
    pub fn kind(&self) -> &'static str {
        self.kind
    }
    /// The name or path as written in the mission file.
    pub fn value(&self) -> &str {
        &self.value
    }
    /// Its 1-based line in the mission file.
    pub fn line(&self) -> usize {
        self.line
    }
}

/// A validated `[controller]` table: a law of [`CONTROLLERS`] and the files it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionController {
    law: &'static str,
    line: usize,
    files: Vec<ControllerFile>,
}

impl MissionController {
    /// The law (`classical`, `lqg`, `adaptive`, `adaptive-online`).
    pub fn law(&self) -> &'static str {
        self.law
    }
    /// The 1-based line of `law` in the mission file.
    pub fn line(&self) -> usize {
        self.line
    }
    /// The files named, in [`CONTROLLER_FILE_KEYS`] order.
    pub fn files(&self) -> &[ControllerFile] {
        &self.files
    }
}

/// Headline numbers of a mission, for `ufss check`.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionSummary {
    /// Name.
    pub name: String,
    /// Number of waypoints.
    pub waypoints: usize,
    /// Number of timed heading/depth segments.
    pub timed_segments: usize,
    /// Number of timed speed/trim/ballast commands.
    pub commands: usize,
    /// Length of the waypoint track from the launch point (m).
    pub track_length_m: f64,
    /// Deepest commanded depth (m).
    pub deepest_command_m: f64,
    /// Waypoints that ask for a pop-up.
    pub popup_waypoints: usize,
    /// Pop-up interval (s), if scheduled.
    pub popup_interval_s: Option<f64>,
    /// Mission time limit (s).
    pub time_limit_s: f64,
    /// Maximum depth (m).
    pub max_depth_m: f64,
}

impl Mission {
    /// Headline numbers.
    pub fn summary(&self) -> MissionSummary {
        let t = &self.table;
        let mut prev = t.launch.position;
        let mut length = 0.0;
        let mut deepest: f64 = 0.0;
        for w in t.waypoints.as_slice() {
            let (n, e) = ned_offset(&prev, &w.position, 0.0);
            length += n.hypot(e);
            prev = w.position;
            deepest = deepest.max(w.depth_m);
        }
        for g in t.segments.as_slice() {
            if let Some(d) = g.depth_m {
                deepest = deepest.max(d);
            }
        }
        MissionSummary {
            name: self.name.clone(),
            waypoints: t.waypoints.len(),
            timed_segments: t.segments.len(),
            commands: t.setpoints.len(),
            track_length_m: length,
            deepest_command_m: deepest,
            popup_waypoints: t.waypoints.as_slice().iter().filter(|w| w.popup).count(),
            popup_interval_s: t.popup.interval_s,
            time_limit_s: t.safety.time_limit_s,
            max_depth_m: t.safety.max_depth_m,
        }
    }
}

struct Checker<'a> {
    text: &'a str,
    problems: Vec<Problem>,
}

impl Checker<'_> {
    fn line_of(&self, offset: usize) -> usize {
        crate::files::line_of(self.text, offset)
    }
    fn add(&mut self, line: Option<usize>, key: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            line,
            key: key.into(),
            message: message.into(),
        });
    }
    fn at<T>(&mut self, v: &S<T>, key: &str, message: impl Into<String>) {
        let l = self.line_of(v.span().start);
        self.add(Some(l), key, message);
    }
    /// `lo <= v <= hi` (finite); returns v.
    fn range(&mut self, v: &S<f64>, key: &str, lo: f64, hi: f64, unit: &str, what: &str) -> f64 {
        let x = *v.get_ref();
        if !(x.is_finite() && x >= lo && x <= hi) {
            self.at(v, key, format!("{x} is {what}; allowed {lo}..{hi} {unit}"));
        }
        x
    }
    fn positive(&mut self, v: &S<f64>, key: &str, hi: f64, unit: &str) -> f64 {
        let x = *v.get_ref();
        if !(x.is_finite() && x > 0.0 && x <= hi) {
            self.at(
                v,
                key,
                format!("{x} is out of range; allowed > 0 and <= {hi} {unit}"),
            );
        }
        x
    }
    fn speed(
        &mut self,
        rpm: &Option<S<f64>>,
        kn: &Option<S<f64>>,
        key: &str,
        line: Option<usize>,
        required: bool,
    ) -> Option<SpeedCommand> {
        match (rpm, kn) {
            (Some(r), None) => Some(SpeedCommand::Rpm(self.range(
                r,
                &format!("{key}speed_rpm"),
                0.0,
                MAX_RPM,
                "rpm",
                "not a valid shaft speed",
            ))),
            (None, Some(k)) => Some(SpeedCommand::Knots(self.range(
                k,
                &format!("{key}speed_kn"),
                0.0,
                MAX_KNOTS,
                "kn",
                "not a valid speed",
            ))),
            (Some(r), Some(_)) => {
                self.at(
                    r,
                    &format!("{key}speed_rpm"),
                    "both speed_rpm and speed_kn given; give one",
                );
                None
            }
            (None, None) => {
                if required {
                    self.add(
                        line,
                        format!("{key}speed_rpm"),
                        "missing speed: give speed_rpm (0..200) or speed_kn (0..10)",
                    );
                }
                None
            }
        }
    }
}

fn lat_lon(c: &mut Checker<'_>, lat: &S<f64>, lon: &S<f64>, key: &str) -> LatLon {
    let la = c.range(
        lat,
        &format!("{key}lat_deg"),
        -90.0,
        90.0,
        "deg",
        "not a latitude",
    );
    let lo = c.range(
        lon,
        &format!("{key}lon_deg"),
        -180.0,
        180.0,
        "deg",
        "not a longitude",
    );
    LatLon::from_deg(la, lo)
}

/// A depth in feet (`v` at `key`) checked against the UFSS's operating range and the
/// mission's `max_depth_ft`; returns it in metres.
fn depth_ft(c: &mut Checker<'_>, max_depth_ft: f64, v: &S<f64>, key: &str) -> f64 {
    let x = *v.get_ref();
    if !(x.is_finite() && (0.0..=UFSS_MAX_DEPTH_FT).contains(&x)) {
        c.at(
            v,
            key,
            format!("{x} ft is not an operating depth; allowed 0..{UFSS_MAX_DEPTH_FT} ft"),
        );
    } else if x > max_depth_ft {
        c.at(
            v,
            key,
            format!("{x} ft is deeper than this mission's safety.max_depth_ft = {max_depth_ft}; allowed 0..{max_depth_ft} ft"),
        );
    }
    x * FT
}

/// Checks the safety limits: maximum depth (it bounds every other depth), time, battery, abort speed and the operating region; returns the maximum depth (ft).
fn check_safety(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc) -> f64 {
    // Safety first: the maximum depth bounds every other depth.
    let s = &doc.safety;
    let max_depth_ft = c.positive(
        &s.max_depth_ft,
        "safety.max_depth_ft",
        UFSS_MAX_DEPTH_FT,
        "ft",
    );
    let max_depth_ft = if max_depth_ft.is_finite() && max_depth_ft > 0.0 {
        max_depth_ft.min(UFSS_MAX_DEPTH_FT)
    } else {
        UFSS_MAX_DEPTH_FT
    };
    table.safety.max_depth_m = max_depth_ft * FT;
    table.safety.time_limit_s =
        c.positive(&s.time_limit_s, "safety.time_limit_s", 7.0 * 86_400.0, "s");
    table.safety.min_battery = c.range(
        &s.min_battery_percent,
        "safety.min_battery_percent",
        0.0,
        100.0,
        "%",
        "not a battery level",
    ) / 100.0;
    match s.on_breach.get_ref().as_str() {
        "abort" => table.safety.on_breach = BreachAction::Abort,
        other => c.at(
            &s.on_breach,
            "safety.on_breach",
            format!(
                "\"{other}\" is not an action; allowed: \"abort\" (surface with positive buoyancy)"
            ),
        ),
    }
    table.safety.abort_rpm = match &s.abort_rpm {
        Some(v) => c.range(
            v,
            "safety.abort_rpm",
            0.0,
            MAX_RPM,
            "rpm",
            "not a valid shaft speed",
        ),
        None => 0.0,
    };
    if let Some(region) = &s.region {
        if region.len() < 3 {
            c.add(
                None,
                "safety.region",
                format!(
                    "{} vertices; a region needs at least 3 [lat_deg, lon_deg] pairs",
                    region.len()
                ),
            );
        }
        if region.len() > MAX_REGION_VERTICES {
            c.add(
                None,
                "safety.region",
                format!(
                    "{} vertices; at most {MAX_REGION_VERTICES} allowed",
                    region.len()
                ),
            );
        }
        for (i, v) in region.iter().enumerate().take(MAX_REGION_VERTICES) {
            let [la, lo] = *v.get_ref();
            if !(la.is_finite()
                && (-90.0..=90.0).contains(&la)
                && lo.is_finite()
                && (-180.0..=180.0).contains(&lo))
            {
                c.at(
                    v,
                    &format!("safety.region[{}]", i + 1),
                    format!("[{la}, {lo}] is not a position; allowed [-90..90, -180..180] deg"),
                );
            }
            let _ = table.safety.region.push(LatLon::from_deg(la, lo));
        }
    }
    max_depth_ft
}

/// Checks the launch point, dive time and launch speed, trim and ballast.
fn check_launch(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc) {
    // Launch.
    let l = &doc.launch;
    table.launch.position = lat_lon(c, &l.lat_deg, &l.lon_deg, "launch.");
    table.launch.dive_at_s = c.range(
        &l.dive_at_s,
        "launch.dive_at_s",
        0.0,
        86_400.0,
        "s",
        "not a time",
    );
    let launch_line = Some(c.line_of(l.lat_deg.span().start));
    table.launch.speed = c
        .speed(&l.speed_rpm, &l.speed_kn, "launch.", launch_line, true)
        .unwrap_or_default();
    table.launch.trim_m = match &l.trim_in {
        Some(v) => {
            c.range(
                v,
                "launch.trim_in",
                -24.0,
                24.0,
                "in",
                "not a trim position",
            ) * INCH
        }
        None => 0.0,
    };
    table.launch.ballast_kg = match &l.ballast_lb {
        Some(v) => {
            c.range(
                v,
                "launch.ballast_lb",
                0.0,
                500.0,
                "lb",
                "not a ballast load",
            ) * LB
        }
        None => 0.0,
    };
}

/// Checks the guidance settings (track mode, look-ahead).
fn check_guidance(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc) {
    // Guidance.
    if let Some(g) = &doc.guidance {
        let look = g
            .lookahead_ft
            .as_ref()
            .map(|v| c.positive(v, "guidance.lookahead_ft", 100_000.0, "ft") * FT);
        let sigma = g
            .ilos_sigma
            .as_ref()
            .map(|v| c.positive(v, "guidance.ilos_sigma", 10.0, ""));
        table.current_feedforward = g.current_feedforward.unwrap_or(false);
        table.track = match g.track.as_ref().map(|t| (t, t.get_ref().as_str())) {
            None | Some((_, "waypoint")) => TrackMode::SteerToWaypoint,
            Some((_, "los")) => TrackMode::Los {
                lookahead_m: look.unwrap_or(300.0 * FT),
            },
            Some((_, "ilos")) => TrackMode::IntegralLos {
                lookahead_m: look.unwrap_or(300.0 * FT),
                sigma: sigma.unwrap_or(0.5),
            },
            Some((t, other)) => {
                c.at(
                    t,
                    "guidance.track",
                    format!("\"{other}\" is not a track mode; allowed: \"waypoint\" (steer to the waypoint, the paper's), \"los\", \"ilos\""),
                );
                TrackMode::SteerToWaypoint
            }
        };
    }
}

/// Checks the pop-up settings (the defaults when the table is absent).
fn check_popup(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc, max_depth_ft: f64) {
    // Pop-up.
    match &doc.popup {
        Some(p) => {
            table.popup.interval_s = p
                .interval_s
                .as_ref()
                .map(|v| c.positive(v, "popup.interval_s", 7.0 * 86_400.0, "s"));
            table.popup.depth_m = depth_ft(c, max_depth_ft, &p.depth_ft, "popup.depth_ft");
            table.popup.timeout_s = c.positive(&p.timeout_s, "popup.timeout_s", 86_400.0, "s");
            table.popup.float = p.float.unwrap_or(true);
        }
        None => {
            table.popup.depth_m = 3.0 * FT;
            table.popup.timeout_s = 600.0;
            table.popup.float = true;
        }
    }
}

/// Checks the waypoints and the region they must stay in; returns their names.
fn check_waypoints(
    c: &mut Checker<'_>,
    table: &mut MissionTable,
    doc: &Doc,
    max_depth_ft: f64,
) -> Vec<String> {
    let l = &doc.launch;
    // Waypoints.
    let mut names = vec![];
    if doc.waypoint.len() > MAX_WAYPOINTS {
        c.add(
            None,
            "waypoint",
            format!(
                "{} waypoints; at most {MAX_WAYPOINTS} allowed",
                doc.waypoint.len()
            ),
        );
    }
    let region: Vec<LatLon> = table.safety.region.as_slice().to_vec();
    let check_region = region.len() >= 3
        && c.problems
            .iter()
            .all(|p| !p.key.starts_with("safety.region"));
    if check_region && !ufss_flight::mission::inside_region(&region, &table.launch.position) {
        c.at(
            &l.lat_deg,
            "launch",
            "the launch point is outside safety.region",
        );
    }
    for (i, w) in doc.waypoint.iter().enumerate() {
        let key = format!("waypoint[{}].", i + 1);
        let position = lat_lon(c, &w.lat_deg, &w.lon_deg, &key);
        let line = Some(c.line_of(w.lat_deg.span().start));
        let radius = c.positive(
            &w.capture_radius_ft,
            &format!("{key}capture_radius_ft"),
            100_000.0,
            "ft",
        );
        let wp = Waypoint {
            position,
            depth_m: depth_ft(c, max_depth_ft, &w.depth_ft, &format!("{key}depth_ft")),
            speed: c.speed(&w.speed_rpm, &w.speed_kn, &key, line, false),
            capture_radius_m: radius * FT,
            popup: w.popup.unwrap_or(false),
            probe: w.probe.as_ref().and_then(|p| check_probe(c, p, &key)),
        };
        if check_region
            && position.is_valid()
            && !ufss_flight::mission::inside_region(&region, &position)
        {
            c.at(
                &w.lat_deg,
                &key[..key.len() - 1],
                "this waypoint is outside safety.region",
            );
        }
        names.push(
            w.name
                .clone()
                .unwrap_or_else(|| format!("waypoint {}", i + 1)),
        );
        let _ = table.waypoints.push(wp);
    }
    names
}

/// The default PRBS register length (511 bits: at a 5 s bit time, 42 min before it repeats).
pub const PROBE_DEFAULT_REGISTER: u8 = 9;

/// Checks a waypoint's or timed segment's `probe` table (`key` ends with a dot).
fn check_probe(c: &mut Checker<'_>, p: &ProbeDoc, key: &str) -> Option<Probe> {
    let key = format!("{key}probe.");
    let n0 = c.problems.len();
    let channel = match p.channel.get_ref().as_str() {
        "elevator" => Some(Channel::Elevator),
        "rudder" => Some(Channel::Rudder),
        other => {
            c.at(
                &p.channel,
                &format!("{key}channel"),
                format!("{other:?} is not a fin channel; allowed \"elevator\" or \"rudder\""),
            );
            None
        }
    };
    let amplitude = c.positive(
        &p.amplitude_deg,
        &format!("{key}amplitude_deg"),
        MAX_AMPLITUDE_DEG,
        "deg",
    );
    let time = |c: &mut Checker<'_>, v: &Option<S<f64>>, name: &str| match v {
        Some(v) => Some(c.positive(v, &format!("{key}{name}"), PROBE_MAX_TIME_S, "s")),
        None => {
            c.at(
                &p.signal,
                &format!("{key}{name}"),
                format!("missing {name}: this signal needs it"),
            );
            None
        }
    };
    let unused = |c: &mut Checker<'_>, present: bool, name: &str, signal: &str| {
        if present {
            c.at(
                &p.signal,
                &format!("{key}{name}"),
                format!("{name} does not apply to a {signal} signal"),
            );
        }
    };
    let signal = match p.signal.get_ref().as_str() {
        "square" => {
            unused(c, p.bit_s.is_some(), "bit_s", "square");
            unused(c, p.register.is_some(), "register", "square");
            unused(c, p.seed.is_some(), "seed", "square");
            time(c, &p.period_s, "period_s").map(|period_s| Signal::Square { period_s })
        }
        "prbs" => {
            unused(c, p.period_s.is_some(), "period_s", "prbs");
            let bit_s = time(c, &p.bit_s, "bit_s");
            let register = match &p.register {
                Some(r) => {
                    let (lo, hi) = (i64::from(PRBS_MIN_BITS), i64::from(PRBS_MAX_BITS));
                    let n = *r.get_ref();
                    if !(lo..=hi).contains(&n) {
                        c.at(
                            r,
                            &format!("{key}register"),
                            format!("{n} bits; allowed {lo}..{hi}"),
                        );
                    }
                    u8::try_from(n.clamp(lo, hi)).unwrap_or(PROBE_DEFAULT_REGISTER)
                }
                None => PROBE_DEFAULT_REGISTER,
            };
            let max_seed = (1i64 << register) - 1;
            let seed = match &p.seed {
                Some(v) => {
                    let x = *v.get_ref();
                    if !(1..=max_seed).contains(&x) {
                        c.at(v, &format!("{key}seed"), format!("{x} is not a register state; allowed 1..{max_seed} for {register} bits"));
                    }
                    u32::try_from(x.clamp(1, max_seed)).unwrap_or(1)
                }
                None => 1,
            };
            bit_s.map(|bit_s| Signal::Prbs {
                bit_s,
                register,
                seed,
            })
        }
        other => {
            c.at(
                &p.signal,
                &format!("{key}signal"),
                format!("{other:?} is not a probing signal; allowed \"square\" or \"prbs\""),
            );
            None
        }
    };
    if c.problems.len() > n0 {
        return None;
    }
    Some(Probe {
        channel: channel?,
        signal: signal?,
        amplitude_rad: amplitude.to_radians(),
    })
}

/// Checks the timed heading/depth segments.
fn check_timed(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc, max_depth_ft: f64) {
    // Timed heading/depth segments.
    if doc.timed.len() > MAX_TIMED {
        c.add(
            None,
            "timed",
            format!(
                "{} timed segments; at most {MAX_TIMED} allowed",
                doc.timed.len()
            ),
        );
    }
    let mut prev_end: Option<(f64, usize)> = None;
    for (i, g) in doc.timed.iter().enumerate() {
        let key = format!("timed[{}].", i + 1);
        let start = c.range(
            &g.start_s,
            &format!("{key}start_s"),
            0.0,
            7.0 * 86_400.0,
            "s",
            "not a mission time",
        );
        let end = match (&g.end_s, &g.duration_s) {
            (Some(e), None) => c.range(
                e,
                &format!("{key}end_s"),
                0.0,
                7.0 * 86_400.0,
                "s",
                "not a mission time",
            ),
            (None, Some(d)) => {
                start + c.positive(d, &format!("{key}duration_s"), 7.0 * 86_400.0, "s")
            }
            (Some(e), Some(_)) => {
                c.at(
                    e,
                    &format!("{key}end_s"),
                    "both end_s and duration_s given; give one",
                );
                f64::NAN
            }
            (None, None) => {
                c.at(
                    &g.start_s,
                    &format!("{key}end_s"),
                    "missing end: give end_s or duration_s",
                );
                f64::NAN
            }
        };
        let line = c.line_of(g.start_s.span().start);
        if end.is_finite() && start.is_finite() && end <= start {
            c.add(Some(line), format!("{key}end_s"), format!("ends at {end} s, not after its start {start} s; a segment must end after it starts"));
        }
        if let Some((pe, pi)) = prev_end {
            if start < pe {
                c.add(
                    Some(line),
                    format!("{key}start_s"),
                    format!("starts at {start} s, before timed[{pi}] ends ({pe} s); timed segments must be in time order and not overlap"),
                );
            }
        }
        if end.is_finite() {
            prev_end = Some((end, i + 1));
            if end > table.safety.time_limit_s && table.safety.time_limit_s > 0.0 {
                c.add(
                    Some(line),
                    format!("{key}end_s"),
                    format!(
                        "ends at {end} s, after safety.time_limit_s = {} s",
                        table.safety.time_limit_s
                    ),
                );
            }
        }
        let heading = g.heading_deg.as_ref().map(|h| {
            c.range(
                h,
                &format!("{key}heading_deg"),
                0.0,
                360.0,
                "deg",
                "not a heading",
            )
            .to_radians()
        });
        let d = g
            .depth_ft
            .as_ref()
            .map(|v| depth_ft(c, max_depth_ft, v, &format!("{key}depth_ft")));
        if heading.is_none() && d.is_none() {
            c.add(
                Some(line),
                &key[..key.len() - 1],
                "neither heading_deg nor depth_ft: a timed segment must command at least one",
            );
        }
        let _ = table.segments.push(TimedSegment {
            start_s: start,
            end_s: end,
            heading_rad: heading,
            depth_m: d,
            probe: g.probe.as_ref().and_then(|p| check_probe(c, p, &key)),
        });
    }
}

/// Checks the ballast control settings.
fn check_ballast(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc) {
    // Ballast control.
    if let Some(b) = &doc.ballast {
        match b.control.get_ref().as_str() {
            "open" => table.ballast.control = BallastMode::Open,
            "closed" => table.ballast.control = BallastMode::Closed,
            other => c.at(
                &b.control,
                "ballast.control",
                format!("\"{other}\" is not a ballast control; allowed: \"open\" (the table's ballast_lb commands, the paper's flown system) or \"closed\" (hold net_buoyancy_lb once in steady flight at depth)"),
            ),
        }
        let target = b.net_buoyancy_lb.as_ref().map(|v| {
            c.range(
                v,
                "ballast.net_buoyancy_lb",
                1.0,
                MAX_NET_BUOYANCY_LB,
                "lb",
                "not a net buoyancy",
            )
        });
        let floor = b.min_net_buoyancy_lb.as_ref().map(|v| {
            c.range(
                v,
                "ballast.min_net_buoyancy_lb",
                0.0,
                MAX_NET_BUOYANCY_LB,
                "lb",
                "not a net buoyancy",
            )
        });
        // The CCS's defaults (8 lb, floor 3 lb) stand in for a value not given.
        let (t, m) = (target.unwrap_or(8.0), floor.unwrap_or(3.0));
        let in_range =
            (1.0..=MAX_NET_BUOYANCY_LB).contains(&t) && (0.0..=MAX_NET_BUOYANCY_LB).contains(&m);
        if in_range && m > t {
            let at = b
                .min_net_buoyancy_lb
                .as_ref()
                .or(b.net_buoyancy_lb.as_ref())
                .map_or(Some(c.line_of(b.control.span().start)), |v| {
                    Some(c.line_of(v.span().start))
                });
            c.add(
                at,
                "ballast.min_net_buoyancy_lb",
                format!("the floor {m} lb is above the target net_buoyancy_lb = {t} lb; the floor must be at most the target (defaults 3 and 8 lb)"),
            );
        }
        table.ballast.net_buoyancy_n = target.map(|v| v * LBF);
        table.ballast.min_net_buoyancy_n = floor.map(|v| v * LBF);
    }
}

/// Checks the timed speed/trim/ballast commands, and that the mission is not empty.
fn check_commands(c: &mut Checker<'_>, table: &mut MissionTable, doc: &Doc) {
    // Timed speed/trim/ballast commands.
    if doc.command.len() > MAX_TIMED {
        c.add(
            None,
            "command",
            format!(
                "{} commands; at most {MAX_TIMED} allowed",
                doc.command.len()
            ),
        );
    }
    let mut prev_t: Option<(f64, usize)> = None;
    for (i, k) in doc.command.iter().enumerate() {
        let key = format!("command[{}].", i + 1);
        let t = c.range(
            &k.t_s,
            &format!("{key}t_s"),
            0.0,
            7.0 * 86_400.0,
            "s",
            "not a mission time",
        );
        let line = Some(c.line_of(k.t_s.span().start));
        if let Some((pt, pi)) = prev_t {
            if t < pt {
                c.at(
                    &k.t_s,
                    &format!("{key}t_s"),
                    format!(
                        "{t} s is before command[{pi}] ({pt} s); commands must be in time order"
                    ),
                );
            }
        }
        prev_t = Some((t, i + 1));
        let speed = c.speed(&k.speed_rpm, &k.speed_kn, &key, line, false);
        let trim = k.trim_in.as_ref().map(|v| {
            c.range(
                v,
                &format!("{key}trim_in"),
                -24.0,
                24.0,
                "in",
                "not a trim position",
            ) * INCH
        });
        let ballast = k.ballast_lb.as_ref().map(|v| {
            c.range(
                v,
                &format!("{key}ballast_lb"),
                0.0,
                500.0,
                "lb",
                "not a ballast load",
            ) * LB
        });
        if speed.is_none()
            && trim.is_none()
            && ballast.is_none()
            && k.speed_rpm.is_none()
            && k.speed_kn.is_none()
        {
            c.add(
                line,
                &key[..key.len() - 1],
                "commands nothing: give speed_rpm, speed_kn, trim_in or ballast_lb",
            );
        }
        let _ = table.setpoints.push(TimedSetpoint {
            t_s: t,
            speed,
            trim_m: trim,
            ballast_kg: ballast,
        });
    }

    if doc.waypoint.is_empty() && doc.timed.is_empty() {
        c.add(
            None,
            "",
            "the mission is empty: give at least one [[waypoint]] or [[timed]] segment",
        );
    }
}

/// Checks the `[controller]` table: a known law, and only the files that law takes.
fn check_controller(c: &mut Checker<'_>, doc: &Doc) -> Option<MissionController> {
    let d = doc.controller.as_ref()?;
    let n0 = c.problems.len();
    let name = d.law.get_ref().as_str();
    let law = CONTROLLERS.iter().copied().find(|l| *l == name);
    if law.is_none() {
        c.at(
            &d.law,
            "controller.law",
            format!(
                "{name:?} is not a flight controller; allowed: {}",
                CONTROLLERS
                    .iter()
                    .map(|l| format!("{l:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        );
    }
    let given = [&d.model, &d.controller_file, &d.design_model, &d.schedule];
    let mut files = vec![];
    for (&(key, kind, laws), v) in CONTROLLER_FILE_KEYS.iter().zip(given) {
        let Some(v) = v else { continue };
        let full = format!("controller.{key}");
        let text = v.get_ref();
        if text.trim().is_empty() {
            c.at(v, &full, "empty; give a file name or a path");
        } else if let Some(l) = law.filter(|l| !laws.contains(l)) {
            c.at(
                v,
                &full,
                format!(
                    "law {l:?} takes no {key}; it applies to law {}",
                    laws.iter()
                        .map(|l| format!("{l:?}"))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            );
        }
        files.push(ControllerFile {
            key,
            kind,
            value: text.clone(),
            line: c.line_of(v.span().start),
        });
    }
    if c.problems.len() > n0 {
        return None;
    }
    Some(MissionController {
        law: law?,
        line: c.line_of(d.law.span().start),
        files,
    })
}

/// Parses and validates mission TOML text; `source` names the file in messages.
pub fn parse_mission(text: &str, source: &Path) -> Result<Mission, MissionFileError> {
    let fail = |problems| MissionFileError {
        file: source.to_path_buf(),
        problems,
    };
    let doc: Doc = toml::from_str(text).map_err(|e| fail(vec![toml_problem(text, &e)]))?;
    let mut c = Checker {
        text,
        problems: vec![],
    };
    let mut table = MissionTable::default();

    // Each part of the file in turn; every problem is collected.
    // Safety first: the maximum depth bounds every other depth.
    let max_depth_ft = check_safety(&mut c, &mut table, &doc);
    check_launch(&mut c, &mut table, &doc);
    check_guidance(&mut c, &mut table, &doc);
    check_popup(&mut c, &mut table, &doc, max_depth_ft);
    let names = check_waypoints(&mut c, &mut table, &doc, max_depth_ft);
    check_timed(&mut c, &mut table, &doc, max_depth_ft);
    check_ballast(&mut c, &mut table, &doc);
    check_commands(&mut c, &mut table, &doc);
    let controller = check_controller(&mut c, &doc);

    if c.problems.is_empty() {
        // The flight code's own check, as a last line of defence.
        if let Err(e) = table.validate() {
            c.add(
                None,
                "",
                format!("refused by the flight-side table check: {e}"),
            );
        }
    }
    if !c.problems.is_empty() {
        c.problems.sort_by_key(|p| p.line.unwrap_or(0));
        return Err(fail(c.problems));
    }
    let name = doc.name.unwrap_or_else(|| {
        source
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "mission".into())
    });
    Ok(Mission {
        name,
        description: doc.description.unwrap_or_default(),
        waypoint_names: names,
        table,
        controller,
    })
}

/// Reads and validates a mission file.
pub fn load_mission(path: &Path) -> Result<Mission, MissionFileError> {
    parse_mission(&read_file(path, "mission")?, path)
}

/// The text of a `what` (mission, scenario) file, or a refusal naming it.
fn read_file(path: &Path, what: &str) -> Result<String, MissionFileError> {
    std::fs::read_to_string(path).map_err(|e| FileError::unreadable(path, what, &e))
}
