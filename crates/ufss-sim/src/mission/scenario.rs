//! Scenario files (`scenarios/*.toml`): the world a mission is flown in, kept apart from the
//! mission table (what the vehicle knows): the ocean current, the position-fix receiver,
//! sensor faults (dropouts, offsets, non-finite readings, wild-point bursts) and jammed fins
//! (`[[fault]]`), changes of the vehicle in mid-mission (`[[change]]`: buoyancy, scaled
//! hydrodynamic terms), and the acoustic link with the commands the support ship sends and
//! when.
//!
//! Units are in the keys as in mission files (kn or m_s, ft, deg, s). Problems are reported
//! like a mission file's: file, line, key, what is wrong and what is allowed.

use super::{toml_problem, Checker, MissionFileError, S};
use crate::sil::acoustic::{AcousticConfig, ScheduledCommand, SOUND_SPEED_M_S};
use crate::sil::world::VehicleChange;
use crate::sil::SilOptions;
use crate::vehicle::actuators::{FinFault, StuckAt};
use crate::vehicle::params::FIN_NAMES;
use crate::vehicle::perturb::{self, Perturbation, TermKind};
use crate::vehicle::sensors::{
    AnalogSpec, FaultKind, FaultTarget, FaultWindow, FixSpec, Sensor, CEP_PER_SIGMA,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use ufss_flight::acoustic::{AcousticCommand, MAX_COMMAND_DEPTH_FT};

use ufss_flight::units::{FT, KN, LBF};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    name: Option<String>,
    description: Option<String>,
    ocean: Option<OceanDoc>,
    receiver: Option<ReceiverDoc>,
    acoustic: Option<AcousticDoc>,
    #[serde(default)]
    fault: Vec<FaultDoc>,
    #[serde(default)]
    change: Vec<ChangeDoc>,
    sensors: Option<SensorsDoc>,
}

/// `[sensors]`: the random noise, dropouts and wild points of the analog channels, all at
/// once (`noise_scale`) or per channel (`[sensors.depth]`, ...; the names of
/// [`Sensor::name`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsDoc {
    noise_scale: Option<S<f64>>,
    speed: Option<ChannelDoc>,
    heading: Option<ChannelDoc>,
    depth: Option<ChannelDoc>,
    pitch: Option<ChannelDoc>,
    roll: Option<ChannelDoc>,
    roll_rate: Option<ChannelDoc>,
    pitch_rate: Option<ChannelDoc>,
    yaw_rate: Option<ChannelDoc>,
    battery: Option<ChannelDoc>,
}

/// `[sensors.<channel>]`: one channel's noise scale, dropout and wild-point probabilities per
/// sample, and the wild-point size in the channel's unit (`wild_ft`, `wild_deg`, `wild_kn`,
/// `wild_deg_s`, `wild_frac`: the unit of its fault offsets).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ChannelDoc {
    noise_scale: Option<S<f64>>,
    dropout_probability: Option<S<f64>>,
    wild_probability: Option<S<f64>>,
    wild_ft: Option<S<f64>>,
    wild_deg: Option<S<f64>>,
    wild_kn: Option<S<f64>>,
    wild_deg_s: Option<S<f64>>,
    wild_frac: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OceanDoc {
    current_kn: Option<S<[f64; 2]>>,
    current_m_s: Option<S<[f64; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReceiverDoc {
    fix: S<String>,
    cep_m: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AcousticDoc {
    ship_lat_deg: Option<S<f64>>,
    ship_lon_deg: Option<S<f64>>,
    sound_speed_m_s: Option<S<f64>>,
    loss_probability: Option<S<f64>>,
    bit_error_probability: Option<S<f64>>,
    #[serde(default)]
    command: Vec<CommandDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandDoc {
    t_s: S<f64>,
    send: S<String>,
    depth_ft: Option<S<f64>>,
    heading_deg: Option<S<f64>>,
}

/// `[[fault]]`: a sensor's (`sensor`) or fins' (`actuator`) fault over a window.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultDoc {
    sensor: Option<S<String>>,
    actuator: Option<S<String>>,
    start_s: S<f64>,
    end_s: Option<S<f64>>,
    kind: S<String>,
    offset_ft: Option<S<f64>>,
    offset_deg: Option<S<f64>>,
    offset_kn: Option<S<f64>>,
    offset_deg_s: Option<S<f64>>,
    offset_frac: Option<S<f64>>,
    wild_probability: Option<S<f64>>,
    wild_ft: Option<S<f64>>,
    wild_deg: Option<S<f64>>,
    wild_kn: Option<S<f64>>,
    wild_deg_s: Option<S<f64>>,
    wild_frac: Option<S<f64>>,
    at_deg: Option<S<f64>>,
    at: Option<S<toml::Value>>,
}

impl FaultDoc {
    /// The offset keys, in the units a sensor may have.
    fn offsets(&self) -> [(&'static str, &Option<S<f64>>); 5] {
        [
            ("offset_ft", &self.offset_ft),
            ("offset_deg", &self.offset_deg),
            ("offset_kn", &self.offset_kn),
            ("offset_deg_s", &self.offset_deg_s),
            ("offset_frac", &self.offset_frac),
        ]
    }

    /// The wild-point size keys, in the units a sensor may have.
    fn wild_sizes(&self) -> [(&'static str, &Option<S<f64>>); 5] {
        [
            ("wild_ft", &self.wild_ft),
            ("wild_deg", &self.wild_deg),
            ("wild_kn", &self.wild_kn),
            ("wild_deg_s", &self.wild_deg_s),
            ("wild_frac", &self.wild_frac),
        ]
    }
}

/// `[[change]]`: the vehicle changed at `t_s`: its net buoyancy (`buoyancy_lbf` or
/// `buoyancy_n`, added to the starting vehicle's) and scale factors on named terms
/// (`perturb`, the names of [`perturb::TERMS`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ChangeDoc {
    t_s: S<f64>,
    buoyancy_lbf: Option<S<f64>>,
    buoyancy_n: Option<S<f64>>,
    perturb: Option<S<BTreeMap<String, S<f64>>>>,
}

/// The position-fix receiver a scenario asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Receiver {
    /// The paper's OMEGA receiver.
    Omega,
    /// A GPS receiver.
    Gps,
}

impl Receiver {
    /// The receiver's specification.
    pub fn spec(self) -> FixSpec {
        match self {
            Receiver::Omega => FixSpec::omega(),
            Receiver::Gps => FixSpec::gps(),
        }
    }
}

/// A parsed, validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name (the file stem when the file gives none).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Uniform current north, east (m/s).
    pub current_ne: [f64; 2],
    /// The receiver, when the scenario names one.
    pub receiver: Option<Receiver>,
    /// The acoustic link.
    pub acoustic: AcousticConfig,
    /// The receiver's circular error probable (m), replacing the named receiver's
    /// (`[receiver] cep_m`); `None`: the receiver's own.
    pub fix_cep_m: Option<f64>,
    /// Sensor faults.
    pub faults: Vec<FaultWindow>,
    /// Jammed fins.
    pub fin_faults: Vec<FinFault>,
    /// Changes of the vehicle in mid-mission, in time order.
    pub changes: Vec<VehicleChange>,
    /// Changes to the analog channels' random noise, dropouts and wild points (`[sensors]`).
    pub sensors: Vec<ChannelChange>,
    /// What is allowed but likely a mistake, against the mission the scenario was checked
    /// with (`file:line: key: message`), e.g. an acoustic command sent after the mission's
    /// time limit.
    pub warnings: Vec<String>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "calm".into(),
            description: String::new(),
            current_ne: [0.0, 0.0],
            receiver: None,
            fix_cep_m: None,
            acoustic: AcousticConfig::default(),
            faults: Vec::new(),
            fin_faults: Vec::new(),
            changes: Vec::new(),
            sensors: Vec::new(),
            warnings: Vec::new(),
        }
    }
}

impl Scenario {
    /// Puts the scenario into run options: current, receiver (if named), acoustic link,
    /// faults and changes (added to those already there; the changes kept in time order).
    /// A receiver CEP replaces every receiver's (per axis sigma = CEP / [`CEP_PER_SIGMA`]), and
    /// the `[sensors]` changes act on every channel of their quantity (the battery monitor's
    /// too).
    pub fn apply(&self, o: &mut SilOptions) {
        o.current_ne = self.current_ne;
        if let Some(r) = self.receiver {
            o.sensors.fixes = vec![r.spec()];
        }
        if let Some(cep) = self.fix_cep_m {
            for f in &mut o.sensors.fixes {
                f.sigma_m = cep / CEP_PER_SIGMA;
            }
        }
        o.acoustic = self.acoustic.clone();
        o.sensors.faults.extend(self.faults.iter().copied());
        o.fin_faults.extend(self.fin_faults.iter().cloned());
        o.changes.extend(self.changes.iter().cloned());
        o.changes.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        let channels = o
            .sensors
            .analog
            .iter_mut()
            .chain(o.sensors.battery.as_mut());
        for a in channels {
            let q = a.quantity;
            for ch in self.sensors.iter().filter(|c| c.sensor == q) {
                ch.apply(a);
            }
        }
    }
}

/// One channel's random-error changes (`[sensors]`, `[sensors.<channel>]`), SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelChange {
    /// The channel's quantity.
    pub sensor: Sensor,
    /// Factor on its white-noise standard deviation.
    pub noise_scale: f64,
    /// Probability that a sample is missing, when given.
    pub dropout_probability: Option<f64>,
    /// Probability that a sample is a wild point, and the wild point's size (SI), when given.
    pub wild: Option<(f64, f64)>,
}

impl ChannelChange {
    fn apply(&self, a: &mut AnalogSpec) {
        if self.noise_scale != 1.0 {
            a.noise_sd *= self.noise_scale;
        }
        if let Some(p) = self.dropout_probability {
            a.dropout_prob = p;
        }
        if let Some((p, size)) = self.wild {
            a.wild_prob = p;
            a.wild_size = size;
        }
    }
}

/// The fault target that is not an A/D channel: every position-fix receiver.
const FIXES: &str = "fixes";
const COMMANDS: &str = "abort, new_depth, new_heading, skip_waypoint, status_ping";

/// Parses and validates scenario TOML text; `source` names the file in messages. With the
/// `mission` it is to be flown with, a new-depth command beyond the mission's maximum depth
/// is refused too (the CCS would refuse it in flight), and a command sent after the mission's
/// time limit is a warning ([`Scenario::warnings`]).
///
/// Phases: the TOML, the faults, the changes, the name, the ocean, the receiver, the acoustic
/// link and its commands, the sensors' noise, the checks against the mission; every problem
/// is collected before refusing.
pub fn parse_scenario(
    text: &str,
    source: &Path,
    mission: Option<&super::Mission>,
) -> Result<Scenario, MissionFileError> {
    let fail = |problems| MissionFileError {
        file: source.to_path_buf(),
        problems,
    };
    let doc: Doc = toml::from_str(text).map_err(|e| fail(vec![toml_problem(text, &e)]))?;
    let mut c = Checker {
        text,
        problems: vec![],
    };
    let name = doc.name.clone().unwrap_or_else(|| {
        source
            .file_stem()
            .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
    });
    let origin = source.display().to_string();
    let mut faults = Vec::new();
    let mut fin_faults = Vec::new();
    for (i, f) in doc.fault.iter().enumerate() {
        match fault(&mut c, &origin, i, f) {
            Some(Fault::Sensor(w)) => faults.push(w),
            Some(Fault::Fins(j)) => fin_faults.push(j),
            None => {}
        }
    }
    let changes = changes(&mut c, &origin, &doc.change);
    let mut sc = Scenario {
        name,
        description: doc.description.clone().unwrap_or_default(),
        current_ne: doc
            .ocean
            .as_ref()
            .map_or([0.0, 0.0], |o| ocean_current(&mut c, o)),
        receiver: doc.receiver.as_ref().and_then(|r| receiver(&mut c, r)),
        fix_cep_m: doc.receiver.as_ref().and_then(|r| {
            r.cep_m
                .as_ref()
                .map(|v| c.positive(v, "receiver.cep_m", 1e6, "m"))
        }),
        acoustic: doc
            .acoustic
            .as_ref()
            .map_or_else(AcousticConfig::default, |a| {
                acoustic_link(&mut c, a, mission)
            }),
        faults,
        fin_faults,
        changes,
        sensors: doc
            .sensors
            .as_ref()
            .map_or_else(Vec::new, |s| sensor_changes(&mut c, s)),
        warnings: Vec::new(),
    };
    if !c.problems.is_empty() {
        c.problems.sort_by_key(|p| p.line.unwrap_or(usize::MAX));
        return Err(fail(c.problems));
    }
    if let (Some(m), Some(a)) = (mission, &doc.acoustic) {
        sc.warnings = commands_after_the_end(text, source, a, m);
    }
    Ok(sc)
}

/// `[ocean]`: the uniform current, in kn or m/s (north, east).
fn ocean_current(c: &mut Checker, o: &OceanDoc) -> [f64; 2] {
    let mut current = |v: &S<[f64; 2]>, key: &str, k: f64, unit: &str, hi: f64| {
        let [n, e] = *v.get_ref();
        if !(n.is_finite() && e.is_finite() && n.hypot(e) <= hi) {
            c.at(
                v,
                key,
                format!(
                    "[{n}, {e}] is not a current; give [north, east], at most {hi} {unit} in all"
                ),
            );
        }
        [n * k, e * k]
    };
    match (&o.current_kn, &o.current_m_s) {
        (Some(v), None) => current(v, "ocean.current_kn", KN, "kn", 5.0),
        (None, Some(v)) => current(v, "ocean.current_m_s", 1.0, "m/s", 2.5),
        (Some(v), Some(_)) => {
            c.at(
                v,
                "ocean.current_kn",
                "both current_kn and current_m_s given; give one",
            );
            [0.0, 0.0]
        }
        (None, None) => [0.0, 0.0],
    }
}

/// `[receiver]`: which position-fix receiver.
fn receiver(c: &mut Checker, r: &ReceiverDoc) -> Option<Receiver> {
    match r.fix.get_ref().as_str() {
        "omega" => Some(Receiver::Omega),
        "gps" => Some(Receiver::Gps),
        other => {
            c.at(
                &r.fix,
                "receiver.fix",
                format!("{other:?} is not a receiver; allowed \"omega\", \"gps\""),
            );
            None
        }
    }
}

/// `[acoustic]`: the ship, the water and the commands sent (in time order).
fn acoustic_link(
    c: &mut Checker,
    a: &AcousticDoc,
    mission: Option<&super::Mission>,
) -> AcousticConfig {
    let mut cfg = AcousticConfig::default();
    match (&a.ship_lat_deg, &a.ship_lon_deg) {
        (Some(la), Some(lo)) => cfg.ship = Some(super::lat_lon(c, la, lo, "acoustic.ship_")),
        (Some(v), None) | (None, Some(v)) => c.at(
            v,
            "acoustic.ship_lat_deg",
            "give both ship_lat_deg and ship_lon_deg, or neither (the launch point)",
        ),
        (None, None) => {}
    }
    cfg.sound_speed_m_s = match &a.sound_speed_m_s {
        Some(v) => c.range(
            v,
            "acoustic.sound_speed_m_s",
            1300.0,
            1700.0,
            "m/s",
            "not a sea-water sound speed",
        ),
        None => SOUND_SPEED_M_S,
    };
    let probability = |c: &mut Checker, v: &Option<S<f64>>, key: &str, default: f64| {
        v.as_ref().map_or(default, |v| {
            c.range(v, key, 0.0, 1.0, "", "not a probability")
        })
    };
    cfg.loss_probability = probability(
        c,
        &a.loss_probability,
        "acoustic.loss_probability",
        cfg.loss_probability,
    );
    cfg.bit_error_probability = probability(
        c,
        &a.bit_error_probability,
        "acoustic.bit_error_probability",
        cfg.bit_error_probability,
    );
    let mut last: Option<f64> = None;
    for (i, d) in a.command.iter().enumerate() {
        let key = format!("acoustic.command[{}].", i + 1);
        let t = c.range(
            &d.t_s,
            &format!("{key}t_s"),
            0.0,
            1e7,
            "s",
            "not a mission time",
        );
        if let Some(l) = last.filter(|l| t < *l) {
            c.at(
                &d.t_s,
                &format!("{key}t_s"),
                format!(
                    "{t} s is before the previous command's {l} s; give the commands in time order"
                ),
            );
        }
        last = Some(t);
        if let Some(command) = command(c, &key, d, mission) {
            cfg.commands.push(ScheduledCommand { t_s: t, command });
        }
    }
    cfg
}

/// One `[[acoustic.command]]`: the command and its argument (only new_depth takes depth_ft,
/// only new_heading heading_deg).
fn command(
    c: &mut Checker,
    key: &str,
    d: &CommandDoc,
    mission: Option<&super::Mission>,
) -> Option<AcousticCommand> {
    let name = d.send.get_ref().as_str();
    for (arg, given, takes) in [
        ("depth_ft", &d.depth_ft, "new_depth"),
        ("heading_deg", &d.heading_deg, "new_heading"),
    ] {
        if let Some(v) = given.as_ref().filter(|_| name != takes) {
            c.at(
                v,
                &format!("{key}{arg}"),
                format!("only {takes} takes {arg}, not {name}"),
            );
        }
    }
    let max_ft = mission.map_or(MAX_COMMAND_DEPTH_FT, |m| m.table.safety.max_depth_m / FT);
    match name {
        "abort" => Some(AcousticCommand::AbortSurface),
        "skip_waypoint" => Some(AcousticCommand::SkipWaypoint),
        "status_ping" => Some(AcousticCommand::StatusPing),
        "new_depth" => match &d.depth_ft {
            Some(v) => {
                let what = if mission.is_some() {
                    "beyond the mission's max_depth_ft"
                } else {
                    "not an operating depth"
                };
                let ft = c.range(v, &format!("{key}depth_ft"), 0.0, max_ft, "ft", what);
                Some(AcousticCommand::NewDepth { depth_m: ft * FT })
            }
            None => {
                c.at(
                    &d.send,
                    &format!("{key}depth_ft"),
                    "new_depth needs depth_ft (0..1500 ft)",
                );
                None
            }
        },
        "new_heading" => match &d.heading_deg {
            Some(v) => {
                let h = *v.get_ref();
                if !(h.is_finite() && (0.0..360.0).contains(&h)) {
                    c.at(
                        v,
                        &format!("{key}heading_deg"),
                        format!("{h} is not a heading; allowed 0 <= heading < 360 deg"),
                    );
                }
                Some(AcousticCommand::NewHeading {
                    heading_rad: h.to_radians(),
                })
            }
            None => {
                c.at(
                    &d.send,
                    &format!("{key}heading_deg"),
                    "new_heading needs heading_deg (0..360 deg)",
                );
                None
            }
        },
        other => {
            c.at(
                &d.send,
                &format!("{key}send"),
                format!("{other:?} is not a command; allowed {COMMANDS}"),
            );
            None
        }
    }
}

/// What a fault's sensor name names: an A/D channel ([`Sensor::name`]) or the receivers.
fn fault_target(c: &mut Checker, key: &str, sensor: &S<String>) -> Option<FaultTarget> {
    let name = sensor.get_ref().as_str();
    if name == FIXES {
        return Some(FaultTarget::Fixes);
    }
    if let Some(s) = Sensor::from_name(name) {
        return Some(FaultTarget::Analog(s));
    }
    let allowed: Vec<&str> = Sensor::ALL
        .iter()
        .map(|s| s.name())
        .chain([FIXES])
        .collect();
    c.at(
        sensor,
        &format!("{key}sensor"),
        format!("{name:?} is not a sensor; allowed {}", allowed.join(", ")),
    );
    None
}

/// The offset key of a sensor's faults (it carries the sensor's unit) and its factor to SI;
/// `None` for the receivers (their faults can only be dropouts).
pub(crate) fn offset_key(target: FaultTarget) -> Option<(&'static str, f64)> {
    match target {
        FaultTarget::Analog(s) => Some(match s {
            Sensor::Depth => ("offset_ft", FT),
            Sensor::Speed => ("offset_kn", KN),
            Sensor::Heading | Sensor::Pitch | Sensor::Roll => ("offset_deg", 1f64.to_radians()),
            Sensor::RollRate | Sensor::PitchRate | Sensor::YawRate => {
                ("offset_deg_s", 1f64.to_radians())
            }
            Sensor::Battery => ("offset_frac", 1.0),
        }),
        FaultTarget::Fixes => None,
    }
}

/// One parsed `[[fault]]`.
enum Fault {
    Sensor(FaultWindow),
    Fins(FinFault),
}

/// The sensor fault kinds, and the actuator's.
const SENSOR_KINDS: &str = "\"dropout\", \"offset\", \"nan\", \"wild\"";
const FIN_KINDS: &str = "\"stuck\"";
/// The fin names a fault may give besides [`FIN_NAMES`], and their fins.
const FIN_PAIRS: [(&str, [bool; 4]); 2] = [
    ("rudders", [true, true, false, false]),
    ("elevators", [false, false, true, true]),
];

/// One `[[fault]]`: the window (`end_s` left out: to the end of the run) and either a
/// sensor's fault or a jammed fin's.
fn fault(c: &mut Checker, origin: &str, i: usize, f: &FaultDoc) -> Option<Fault> {
    let key = format!("fault[{}].", i + 1);
    let time = |c: &mut Checker, v: &S<f64>, k: &str| {
        c.range(v, &format!("{key}{k}"), 0.0, 1e7, "s", "not a mission time")
    };
    let start = time(c, &f.start_s, "start_s");
    let end = f.end_s.as_ref().map_or(f64::INFINITY, |e| {
        let end = time(c, e, "end_s");
        if end <= start {
            c.at(
                e,
                &format!("{key}end_s"),
                format!("{end} s is not after start_s {start} s"),
            );
        }
        end
    });
    match (&f.sensor, &f.actuator) {
        (Some(s), None) => {
            let target = fault_target(c, &key, s)?;
            let kind = sensor_fault_kind(c, &key, target, s, f)?;
            Some(Fault::Sensor(FaultWindow {
                target,
                start_s: start,
                end_s: end,
                kind,
            }))
        }
        (None, Some(a)) => {
            let (fins, at) = fin_fault(c, &key, a, f)?;
            // Messages about the jam angle (beyond the vehicle's fin limit) name its key.
            let (span, k) = match &f.at_deg {
                Some(d) => (d.span(), "at_deg"),
                None => (a.span(), "actuator"),
            };
            let line = c.line_of(span.start);
            Some(Fault::Fins(FinFault {
                fins,
                start_s: start,
                end_s: end,
                at,
                origin: format!("{origin}:{line}: {key}{k}"),
            }))
        }
        (Some(_), Some(a)) => {
            c.at(
                a,
                &format!("{key}actuator"),
                "give sensor or actuator, not both",
            );
            None
        }
        (None, None) => {
            c.at(
                &f.kind,
                &format!("{key}sensor"),
                "give sensor = <channel> or actuator = <fin>",
            );
            None
        }
    }
}

/// The unit-carrying keys of one sensor fault (`offset_*`, `wild_*`): `key` the fault's key
/// prefix (`fault[1].`), `kind` its kind, `name` its sensor, `own` the sensor's offset key
/// (`offset_ft`; `""` for the receivers, which take none).
struct UnitKeys<'a> {
    key: &'a str,
    kind: &'a str,
    name: &'a str,
    own: &'a str,
}

impl UnitKeys<'_> {
    /// The SI value (times `factor`) of the `<takes>_<unit>` key in the sensor's own unit,
    /// when given: only kind `takes` (`"offset"`, `"wild"`) gives one; `what` names the value
    /// in messages. Every other given key is a problem.
    fn value(
        &self,
        c: &mut Checker,
        takes: &str,
        what: &str,
        factor: f64,
        given: [(&'static str, &Option<S<f64>>); 5],
    ) -> Option<f64> {
        let own = if self.own.is_empty() {
            String::new()
        } else {
            self.own.replacen("offset_", &format!("{takes}_"), 1)
        };
        let mut out = None;
        for (k, v) in given {
            let Some(v) = v else { continue };
            let at = format!("{}{k}", self.key);
            if self.kind != takes {
                c.at(
                    v,
                    &at,
                    format!("only kind = \"{takes}\" takes {k}, not {:?}", self.kind),
                );
            } else if k != own {
                c.at(
                    v,
                    &at,
                    if own.is_empty() {
                        "a receiver fault can only be a dropout".to_string()
                    } else {
                        format!("the {} sensor's {what} is {own}", self.name)
                    },
                );
            } else {
                let x = *v.get_ref();
                if !x.is_finite() {
                    c.at(v, &at, format!("{x} must be finite"));
                }
                out = Some(x * factor);
            }
        }
        out
    }
}

/// A sensor fault's kind: a dropout, an offset or a wild-point burst in the sensor's unit, or
/// non-finite readings; `at`/`at_deg` (a fin's) refused.
fn sensor_fault_kind(
    c: &mut Checker,
    key: &str,
    target: FaultTarget,
    sensor: &S<String>,
    f: &FaultDoc,
) -> Option<FaultKind> {
    let name = sensor.get_ref().as_str();
    let (own, factor) = offset_key(target).unwrap_or(("", 1.0));
    let kind = f.kind.get_ref().as_str();
    let keys = UnitKeys {
        key,
        kind,
        name,
        own,
    };
    let offset = keys.value(c, "offset", "offset", factor, f.offsets());
    let size = keys.value(c, "wild", "wild-point size", factor, f.wild_sizes());
    if let (Some(v), false) = (&f.wild_probability, kind == "wild") {
        c.at(
            v,
            &format!("{key}wild_probability"),
            format!("only kind = \"wild\" takes wild_probability, not {kind:?}"),
        );
    }
    if let Some(v) = &f.at_deg {
        c.at(
            v,
            &format!("{key}at_deg"),
            "only an actuator fault takes at_deg",
        );
    }
    if let Some(v) = &f.at {
        c.at(v, &format!("{key}at"), "only an actuator fault takes at");
    }
    if target == FaultTarget::Fixes && kind != "dropout" {
        c.at(
            &f.kind,
            &format!("{key}kind"),
            "a receiver fault can only be a dropout",
        );
        return None;
    }
    let needs = |c: &mut Checker, what: &str| {
        c.at(
            &f.kind,
            &format!("{key}{what}"),
            format!("kind = \"{kind}\" needs {what}"),
        );
    };
    match kind {
        "dropout" => Some(FaultKind::Dropout),
        "nan" => Some(FaultKind::Nan),
        "offset" => match offset {
            Some(o) => Some(FaultKind::Offset(o)),
            None => {
                needs(c, own);
                None
            }
        },
        "wild" => {
            let probability = f.wild_probability.as_ref().map(|v| {
                c.range(
                    v,
                    &format!("{key}wild_probability"),
                    0.0,
                    1.0,
                    "",
                    "not a probability",
                )
            });
            let wild_key = own.replacen("offset_", "wild_", 1);
            if probability.is_none() {
                needs(c, "wild_probability");
            }
            if size.is_none() {
                needs(c, &wild_key);
            }
            Some(FaultKind::Wild {
                probability: probability?,
                size: size?,
            })
        }
        other => {
            c.at(
                &f.kind,
                &format!("{key}kind"),
                format!("{other:?} is not a sensor fault; allowed {SENSOR_KINDS}"),
            );
            None
        }
    }
}

/// A fin fault: which fins (a name of [`FIN_NAMES`], or a pair of [`FIN_PAIRS`]) and where
/// they stick (`at_deg`, within any fin's limit of 90 deg; the vehicle's own limit is
/// checked when the run starts; or `at = "current"`); a sensor's keys refused.
fn fin_fault(
    c: &mut Checker,
    key: &str,
    actuator: &S<String>,
    f: &FaultDoc,
) -> Option<([bool; 4], StuckAt)> {
    let name = actuator.get_ref().as_str();
    let fins = FIN_NAMES
        .iter()
        .enumerate()
        .find(|(_, n)| **n == name)
        .map(|(i, _)| {
            let mut on = [false; 4];
            on[i] = true;
            on
        })
        .or_else(|| FIN_PAIRS.iter().find(|(n, _)| *n == name).map(|(_, f)| *f));
    if fins.is_none() {
        let allowed: Vec<&str> = FIN_NAMES
            .iter()
            .copied()
            .chain(FIN_PAIRS.iter().map(|(n, _)| *n))
            .collect();
        c.at(
            actuator,
            &format!("{key}actuator"),
            format!("{name:?} is not a fin; allowed {}", allowed.join(", ")),
        );
    }
    let sensor_keys = f
        .offsets()
        .into_iter()
        .chain(f.wild_sizes())
        .chain([("wild_probability", &f.wild_probability)]);
    for (k, v) in sensor_keys {
        if let Some(v) = v {
            c.at(
                v,
                &format!("{key}{k}"),
                format!("an actuator fault takes at_deg or at, not {k}"),
            );
        }
    }
    let kind = f.kind.get_ref().as_str();
    if kind != "stuck" {
        c.at(
            &f.kind,
            &format!("{key}kind"),
            format!("{kind:?} is not an actuator fault; allowed {FIN_KINDS}"),
        );
        return None;
    }
    let at = match (&f.at_deg, &f.at) {
        (Some(d), None) => Some(StuckAt::Angle(
            c.range(
                d,
                &format!("{key}at_deg"),
                -90.0,
                90.0,
                "deg",
                "beyond any fin's deflection",
            )
            .to_radians(),
        )),
        (None, Some(v)) if v.get_ref().as_str() == Some("current") => Some(StuckAt::Current),
        (None, Some(v)) => {
            c.at(
                v,
                &format!("{key}at"),
                format!(
                    "{} is not allowed; give at = \"current\" (where the fin is), or an angle \
                     with its unit, at_deg = ...",
                    v.get_ref()
                ),
            );
            None
        }
        (Some(d), Some(_)) => {
            c.at(d, &format!("{key}at_deg"), "give at_deg or at, not both");
            None
        }
        (None, None) => {
            c.at(
                &f.kind,
                &format!("{key}at_deg"),
                "kind = \"stuck\" needs at_deg = <angle> or at = \"current\"",
            );
            None
        }
    };
    Some((fins?, at?))
}

/// `[[change]]` tables, in time order: each a time, a buoyancy change (lbf or N) and scale
/// factors on named terms (scales only; an offset term goes by its own key with a unit).
fn changes(c: &mut Checker, origin: &str, docs: &[ChangeDoc]) -> Vec<VehicleChange> {
    let mut out = Vec::new();
    let mut last: Option<f64> = None;
    for (i, d) in docs.iter().enumerate() {
        let key = format!("change[{}].", i + 1);
        let t = c.range(
            &d.t_s,
            &format!("{key}t_s"),
            0.0,
            1e7,
            "s",
            "not a mission time",
        );
        if let Some(l) = last.filter(|l| t < *l) {
            c.at(
                &d.t_s,
                &format!("{key}t_s"),
                format!(
                    "{t} s is before the previous change's {l} s; give the changes in time order"
                ),
            );
        }
        last = Some(t);
        let mut pairs: Vec<(String, f64)> = Vec::new();
        match (&d.buoyancy_lbf, &d.buoyancy_n) {
            (Some(v), None) => pairs.push(("buoyancy".into(), buoyancy(c, &key, v, "lbf") * LBF)),
            (None, Some(v)) => pairs.push(("buoyancy".into(), buoyancy(c, &key, v, "n"))),
            (Some(v), Some(_)) => c.at(
                v,
                &format!("{key}buoyancy_lbf"),
                "both buoyancy_lbf and buoyancy_n given; give one",
            ),
            (None, None) => {}
        }
        if let Some(table) = &d.perturb {
            for (name, v) in table.get_ref() {
                if let Some(value) = scale_term(c, &key, name, v) {
                    pairs.push((name.clone(), value));
                }
            }
        }
        let given = d.buoyancy_lbf.is_some()
            || d.buoyancy_n.is_some()
            || d.perturb.as_ref().is_some_and(|t| !t.get_ref().is_empty());
        if !given {
            c.at(
                &d.t_s,
                &format!("{key}t_s"),
                "a change needs buoyancy_lbf, buoyancy_n or perturb = { <term> = <scale> }",
            );
            continue;
        }
        if pairs.is_empty() {
            continue;
        }
        match Perturbation::new(&pairs) {
            Ok(perturbation) => {
                let line = c.line_of(d.t_s.span().start);
                out.push(VehicleChange {
                    t_s: t,
                    perturbation,
                    origin: format!("{origin}:{line}: {key}t_s"),
                });
            }
            Err(e) => c.at(&d.t_s, &format!("{key}perturb"), e.0),
        }
    }
    out
}

/// A change's buoyancy (in `unit`, lbf or N): finite and within 1000 lbf.
fn buoyancy(c: &mut Checker, key: &str, v: &S<f64>, unit: &str) -> f64 {
    let (hi, shown) = if unit == "lbf" {
        (1000.0, "lbf")
    } else {
        (1000.0 * LBF, "N")
    };
    c.range(
        v,
        &format!("{key}buoyancy_{unit}"),
        -hi,
        hi,
        shown,
        "not a buoyancy change",
    )
}

/// One `perturb` entry: a scale term of [`perturb::TERMS`] and its factor (finite, > 0).
fn scale_term(c: &mut Checker, key: &str, name: &str, v: &S<f64>) -> Option<f64> {
    let at = format!("{key}perturb.\"{name}\"");
    let scales = || {
        perturb::TERMS
            .iter()
            .filter(|t| t.kind == TermKind::Scale)
            .map(|t| t.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    match perturb::term(name).map(|t| t.kind) {
        None => c.at(v, &at, format!("not a term; allowed {}", scales())),
        Some(TermKind::Offset(_)) => c.at(
            v,
            &at,
            format!(
                "{name} is an offset, not a scale; perturb takes scale factors ({}); a \
                 buoyancy change is buoyancy_lbf or buoyancy_n",
                scales()
            ),
        ),
        Some(TermKind::Scale) => {
            let x = *v.get_ref();
            if x.is_finite() && x > 0.0 && x <= 100.0 {
                return Some(x);
            }
            c.at(
                v,
                &at,
                format!("{x} is not a scale factor; allowed > 0 and <= 100 (1: unchanged)"),
            );
        }
    }
    None
}

/// `[sensors]`: the global noise scale and every channel's own table, one change per
/// channel the file names (and one per channel for a global scale alone).
fn sensor_changes(c: &mut Checker, s: &SensorsDoc) -> Vec<ChannelChange> {
    let scale = |c: &mut Checker, v: &Option<S<f64>>, key: &str| {
        v.as_ref().map_or(1.0, |v| {
            c.range(v, key, 0.0, 1000.0, "", "not a noise scale")
        })
    };
    let global = scale(c, &s.noise_scale, "sensors.noise_scale");
    let tables = [
        (Sensor::Speed, &s.speed),
        (Sensor::Heading, &s.heading),
        (Sensor::Depth, &s.depth),
        (Sensor::Pitch, &s.pitch),
        (Sensor::Roll, &s.roll),
        (Sensor::RollRate, &s.roll_rate),
        (Sensor::PitchRate, &s.pitch_rate),
        (Sensor::YawRate, &s.yaw_rate),
        (Sensor::Battery, &s.battery),
    ];
    let mut out = Vec::new();
    for (sensor, doc) in tables {
        let Some(d) = doc else {
            if global != 1.0 {
                out.push(ChannelChange {
                    sensor,
                    noise_scale: global,
                    dropout_probability: None,
                    wild: None,
                });
            }
            continue;
        };
        let key = format!("sensors.{}.", sensor.name());
        let probability = |c: &mut Checker, v: &Option<S<f64>>, k: &str| {
            v.as_ref()
                .map(|v| c.range(v, &format!("{key}{k}"), 0.0, 1.0, "", "not a probability"))
        };
        let own = scale(c, &d.noise_scale, &format!("{key}noise_scale"));
        let dropout = probability(c, &d.dropout_probability, "dropout_probability");
        let wild_p = probability(c, &d.wild_probability, "wild_probability");
        let wild = wild_size(c, &key, sensor, d, wild_p.is_some());
        out.push(ChannelChange {
            sensor,
            noise_scale: global * own,
            dropout_probability: dropout,
            wild: wild_p.map(|p| (p, wild.unwrap_or(0.0))),
        });
    }
    out
}

/// A channel's wild-point size: the one `wild_<unit>` key of its unit (the unit of its fault
/// offsets, [`offset_key`]), required with `wild_probability`; SI.
fn wild_size(
    c: &mut Checker,
    key: &str,
    sensor: Sensor,
    d: &ChannelDoc,
    needed: bool,
) -> Option<f64> {
    let (offset, factor) = offset_key(FaultTarget::Analog(sensor)).unwrap_or(("offset_frac", 1.0));
    let own = offset.replacen("offset_", "wild_", 1);
    let mut size = None;
    for (k, v) in [
        ("wild_ft", &d.wild_ft),
        ("wild_deg", &d.wild_deg),
        ("wild_kn", &d.wild_kn),
        ("wild_deg_s", &d.wild_deg_s),
        ("wild_frac", &d.wild_frac),
    ] {
        let Some(v) = v else { continue };
        if k != own {
            c.at(
                v,
                &format!("{key}{k}"),
                format!("the {} sensor's wild-point size is {own}", sensor.name()),
            );
        } else if !needed {
            c.at(v, &format!("{key}{k}"), "only given with wild_probability");
        } else {
            let x = *v.get_ref();
            if !x.is_finite() {
                c.at(v, &format!("{key}{k}"), format!("{x} must be finite"));
            }
            size = Some(x * factor);
        }
    }
    if needed && size.is_none() {
        c.add(
            None,
            format!("{key}{own}"),
            format!("wild_probability needs {own}"),
        );
    }
    size
}

/// A `--set` key part: a table's name, or `name[N]`, the N-th (from 1) table of an array of
/// tables (`fault[2]`, `change[1]`).
fn indexed(part: &str) -> Option<(&str, usize)> {
    let (name, rest) = part.split_once('[')?;
    let n = rest.strip_suffix(']')?.parse().ok()?;
    Some((name, n))
}

/// The table at a dotted path, made where missing (`name[N]` one past an array's end adds a
/// table to it); `Err(why)` where a part is not a table or an index is out of range.
fn table_at<'a>(mut t: &'a mut toml::Table, path: &[&str]) -> Result<&'a mut toml::Table, String> {
    for p in path {
        let (name, index) = indexed(p).map_or((*p, None), |(n, i)| (n, Some(i)));
        let slot = t.entry(name.to_string()).or_insert_with(|| match index {
            Some(_) => toml::Value::Array(Vec::new()),
            None => toml::Value::Table(toml::Table::new()),
        });
        t = match (slot, index) {
            (toml::Value::Table(x), None) => x,
            (toml::Value::Array(a), Some(i)) => {
                let n = a.len();
                if i == 0 || i > n + 1 {
                    return Err(format!(
                        "{p}: the file has {n} [[{name}]] table(s); give {name}[1] to {name}[{}] \
                         (the last adds one)",
                        n + 1
                    ));
                }
                if i == n + 1 {
                    a.push(toml::Value::Table(toml::Table::new()));
                }
                match &mut a[i - 1] {
                    toml::Value::Table(x) => x,
                    _ => return Err(format!("{p} is not a table")),
                }
            }
            (toml::Value::Array(_), None) => {
                return Err(format!(
                    "{name} is a list of [[{name}]] tables; give one by number, {name}[1]"
                ))
            }
            _ => return Err(format!("{p} is not a table")),
        };
    }
    Ok(t)
}

/// Sets `key = value` overrides (`ufss run --set`) in scenario TOML text (`""`: calm water)
/// and returns the text to parse. `key` is dotted (`ocean.current_kn`,
/// `sensors.depth.wild_probability`, `fault[2].start_s`, `change[1].perturb`): tables on the
/// way are made, and `name[N]` is the N-th table (from 1) of an array of tables such as
/// `[[fault]]` (one past the last adds one); `value` is a TOML value
/// (`0.5`, `[0.1, 0.2]`, `"gps"`), or else taken as text (`gps`). The result is checked by
/// [`parse_scenario`] like any file, so an unknown key is refused by name.
pub fn with_overrides(
    text: &str,
    source: &Path,
    overrides: &[(String, String)],
) -> Result<String, MissionFileError> {
    let fail = |problems| MissionFileError {
        file: source.to_path_buf(),
        problems,
    };
    let mut doc: toml::Table =
        toml::from_str(text).map_err(|e| fail(vec![toml_problem(text, &e)]))?;
    let mut c = Checker {
        text,
        problems: vec![],
    };
    for (key, value) in overrides {
        let v = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.clone()));
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            c.add(None, key.clone(), "--set: not a dotted scenario key");
            continue;
        }
        let (last, path) = parts.split_last().expect("split gives one part at least");
        match table_at(&mut doc, path) {
            Ok(t) => {
                t.insert(last.to_string(), v);
            }
            Err(why) => c.add(None, key.clone(), format!("--set: {why}")),
        }
    }
    if !c.problems.is_empty() {
        return Err(fail(c.problems));
    }
    toml::to_string(&doc).map_err(|e| {
        fail(vec![crate::files::Problem {
            line: None,
            key: "--set".into(),
            message: e.to_string(),
        }])
    })
}

/// Warnings (`file:line: key: message`) for acoustic commands sent at or after the mission's
/// time limit: by then the CCS has aborted, and it carries out nothing but a status ping.
fn commands_after_the_end(
    text: &str,
    source: &Path,
    a: &AcousticDoc,
    m: &super::Mission,
) -> Vec<String> {
    let limit = m.table.safety.time_limit_s;
    let mut w = Checker {
        text,
        problems: vec![],
    };
    for (i, d) in a.command.iter().enumerate() {
        let t = *d.t_s.get_ref();
        if t >= limit {
            w.at(
                &d.t_s,
                &format!("acoustic.command[{}].t_s", i + 1),
                format!(
                    "{t} s is at or after the mission's time limit ({limit} s, safety.time_limit_s): \
                     the vehicle will have aborted, and only a status ping is answered then"
                ),
            );
        }
    }
    w.problems
        .into_iter()
        .map(|p| {
            MissionFileError {
                file: source.to_path_buf(),
                problems: vec![p],
            }
            .to_string()
        })
        .collect()
}

/// The scenario of a run: the file at `path` (none: calm water) with `key = value` overrides
/// set on top ([`with_overrides`]), validated for `mission` like a file. Without overrides this
/// is [`load_scenario`] (or the default); with them, problems name the file "with --set" and
/// the line of the merged text, and the scenario keeps the file's name (the file stem, or
/// "calm").
pub fn load_scenario_with(
    path: Option<&Path>,
    overrides: &[(String, String)],
    mission: Option<&super::Mission>,
) -> Result<Scenario, MissionFileError> {
    if overrides.is_empty() {
        return path.map_or_else(|| Ok(Scenario::default()), |p| load_scenario(p, mission));
    }
    let (text, source) = match path {
        Some(p) => (super::read_file(p, "scenario")?, p.to_path_buf()),
        None => (String::new(), Path::new("calm").to_path_buf()),
    };
    let name = source
        .file_stem()
        .map_or("calm".into(), |s| s.to_string_lossy().into_owned());
    let has_name = text
        .parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("name"));
    let mut all = overrides.to_vec();
    if !has_name && !overrides.iter().any(|(k, _)| k == "name") {
        all.insert(0, ("name".into(), format!("{name:?}")));
    }
    let merged = with_overrides(&text, &source, &all)?;
    let label = format!("{} with --set", source.display());
    parse_scenario(&merged, Path::new(&label), mission)
}

/// Reads and validates a scenario file (for `mission`, when given: see [`parse_scenario`]).
pub fn load_scenario(
    path: &Path,
    mission: Option<&super::Mission>,
) -> Result<Scenario, MissionFileError> {
    parse_scenario(&super::read_file(path, "scenario")?, path, mission)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Result<Scenario, MissionFileError> {
        parse_scenario(t, Path::new("s.toml"), None)
    }

    #[test]
    fn a_full_scenario_reads() {
        let s = parse(
            r#"
name = "x"
[ocean]
current_kn = [0.2, 0.3]
[receiver]
fix = "gps"
[acoustic]
ship_lat_deg = 36.7
ship_lon_deg = -122.0
loss_probability = 0.1
[[acoustic.command]]
t_s = 10
send = "status_ping"
[[acoustic.command]]
t_s = 20
send = "new_depth"
depth_ft = 250
[[acoustic.command]]
t_s = 30
send = "new_heading"
heading_deg = 270
[[fault]]
sensor = "depth"
start_s = 100
end_s = 110
kind = "offset"
offset_ft = 300
[[fault]]
sensor = "fixes"
start_s = 0
end_s = 50
kind = "dropout"
"#,
        )
        .unwrap();
        assert!((s.current_ne[0] - 0.2 * KN).abs() < 1e-12);
        assert_eq!(s.receiver, Some(Receiver::Gps));
        assert_eq!(s.acoustic.commands.len(), 3);
        assert_eq!(
            s.acoustic.commands[1].command,
            AcousticCommand::NewDepth {
                depth_m: 250.0 * FT
            }
        );
        assert_eq!(s.faults.len(), 2);
        assert_eq!(s.faults[0].kind, FaultKind::Offset(300.0 * FT));
        assert_eq!(s.faults[1].target, FaultTarget::Fixes);
    }

    fn problems(t: &str) -> String {
        parse(t).unwrap_err().to_string()
    }

    #[test]
    fn bad_scenarios_are_refused_with_the_line_and_key() {
        let e = problems("[acoustic]\nloss_probability = 1.5\n");
        assert!(
            e.contains("s.toml:2: acoustic.loss_probability: 1.5"),
            "{e}"
        );
        let e = problems("[[acoustic.command]]\nt_s = 5\nsend = \"dive\"\n");
        assert!(
            e.contains("acoustic.command[1].send") && e.contains("status_ping"),
            "{e}"
        );
        let e = problems("[acoustic]\n[[acoustic.command]]\nt_s = 50\nsend = \"status_ping\"\n[[acoustic.command]]\nt_s = 40\nsend = \"abort\"\n");
        assert!(
            e.contains(":6: acoustic.command[2].t_s") && e.contains("time order"),
            "{e}"
        );
        let e = problems("[[acoustic.command]]\nt_s = 5\nsend = \"new_depth\"\ndepth_ft = 1600\n");
        assert!(e.contains("depth_ft: 1600"), "{e}");
        let e = problems("[[acoustic.command]]\nt_s = 5\nsend = \"new_heading\"\n");
        assert!(e.contains("needs heading_deg"), "{e}");
        let e = problems("[[fault]]\nsensor = \"depth\"\nstart_s = 5\nend_s = 4\nkind = \"offset\"\noffset_deg = 3\n");
        assert!(
            e.contains("end_s: 4 s is not after") && e.contains("offset is offset_ft"),
            "{e}"
        );
        let e = problems("[ocean]\ncurrent = [1, 2]\n");
        assert!(e.contains("unknown field") && e.contains("current"), "{e}");
        let e = problems("[receiver]\nfix = \"loran\"\n");
        assert!(e.contains("receiver.fix") && e.contains("\"omega\""), "{e}");
        // Against a mission: its own maximum depth bounds a new-depth command.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let m = super::super::load_mission(&root.join("missions/survey.toml")).unwrap();
        let t = "[[acoustic.command]]\nt_s = 5\nsend = \"new_depth\"\ndepth_ft = 600\n";
        assert!(parse(t).is_ok());
        let e = parse_scenario(t, Path::new("s.toml"), Some(&m))
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.toml:4: acoustic.command[1].depth_ft: 600 is beyond the mission's max_depth_ft; allowed 0..500"), "{e}");
        let e = problems("[ocean]\ncurrent_kn = [\"a\", 1]\n");
        assert!(e.contains("s.toml:2"), "{e}");
        let e = problems("[[fault]]\nsensor = \"p\"\nstart_s = 1\nend_s = 2\nkind = \"dropout\"\n");
        assert!(
            e.contains("allowed speed, heading, depth, pitch, roll, roll_rate, pitch_rate, yaw_rate, battery, fixes"),
            "{e}"
        );
    }

    #[test]
    fn sensor_faults_name_the_ccs_channels() {
        for s in Sensor::ALL {
            let (key, _) = offset_key(FaultTarget::Analog(s)).unwrap();
            let t = format!(
                "[[fault]]\nsensor = \"{}\"\nstart_s = 1\nend_s = 2\nkind = \"offset\"\n{key} = 0.5\n",
                s.name()
            );
            let sc = parse(&t).unwrap();
            assert_eq!(sc.faults[0].target, FaultTarget::Analog(s));
        }
        let e = problems("[[fault]]\nsensor = \"battery\"\nstart_s = 1\nend_s = 2\nkind = \"offset\"\noffset_ft = 3\n");
        assert!(
            e.contains("the battery sensor's offset is offset_frac"),
            "{e}"
        );
    }

    #[test]
    fn commands_after_the_missions_time_limit_are_warned_about() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let m = super::super::load_mission(&root.join("missions/survey.toml")).unwrap();
        let limit = m.table.safety.time_limit_s;
        let t = format!(
            "[[acoustic.command]]\nt_s = 10\nsend = \"status_ping\"\n[[acoustic.command]]\nt_s = {}\nsend = \"abort\"\n",
            limit + 60.0
        );
        let sc = parse_scenario(&t, Path::new("s.toml"), Some(&m)).unwrap();
        assert_eq!(sc.warnings.len(), 1, "{:?}", sc.warnings);
        assert!(
            sc.warnings[0].starts_with("s.toml:5: acoustic.command[2].t_s: ")
                && sc.warnings[0].contains("time limit"),
            "{:?}",
            sc.warnings
        );
        // Without a mission there is no end to be after.
        assert!(parse(&t).unwrap().warnings.is_empty());
    }

    #[test]
    fn sensor_noise_wild_points_and_receiver_quality_apply_to_the_run_options() {
        let s = parse(
            "[receiver]\nfix = \"gps\"\ncep_m = 10\n[sensors]\nnoise_scale = 2\n[sensors.depth]\nnoise_scale = 1.5\nwild_probability = 0.01\nwild_ft = 100\n",
        )
        .unwrap();
        let mut o = SilOptions::default();
        let before = o.sensors.clone();
        s.apply(&mut o);
        assert!((o.sensors.fixes[0].sigma_m - 10.0 / CEP_PER_SIGMA).abs() < 1e-12);
        for (a, b) in o.sensors.analog.iter().zip(&before.analog) {
            let k = if a.quantity == Sensor::Depth {
                3.0
            } else {
                2.0
            };
            assert!((a.noise_sd - k * b.noise_sd).abs() < 1e-15, "{}", a.name);
        }
        let d = o
            .sensors
            .analog
            .iter()
            .find(|a| a.quantity == Sensor::Depth)
            .unwrap();
        assert_eq!((d.wild_prob, d.wild_size), (0.01, 100.0 * FT));
        let e = problems("[sensors.depth]\nwild_probability = 0.1\n");
        assert!(
            e.contains("sensors.depth.wild_ft: wild_probability needs wild_ft"),
            "{e}"
        );
        let e = problems("[sensors.heading]\nwild_probability = 0.1\nwild_ft = 3\n");
        assert!(e.contains("wild-point size is wild_deg"), "{e}");
        let e = problems("[sensors.sonar]\nnoise_scale = 1\n");
        assert!(e.contains("unknown field") && e.contains("sonar"), "{e}");
    }

    #[test]
    fn overrides_set_dotted_keys_and_are_checked_like_the_file() {
        let set = |k: &str, v: &str| (k.to_string(), v.to_string());
        let t = with_overrides(
            "[ocean]\ncurrent_kn = [0.1, 0.0]\n",
            Path::new("s.toml"),
            &[
                set("ocean.current_kn", "[0.5, 0.25]"),
                set("receiver.fix", "gps"),
            ],
        )
        .unwrap();
        let s = parse(&t).unwrap();
        assert_eq!(s.current_ne, [0.5 * KN, 0.25 * KN]);
        assert_eq!(s.receiver, Some(Receiver::Gps));
        let t = with_overrides("", Path::new("s.toml"), &[set("ocean.speed", "1")]).unwrap();
        assert!(parse(&t).unwrap_err().to_string().contains("speed"));
        let e = with_overrides("name = \"x\"\n", Path::new("s.toml"), &[set("name.a", "1")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("name.a: --set: name is not a table"), "{e}");
        let s = load_scenario_with(None, &[set("acoustic.loss_probability", "0.5")], None).unwrap();
        assert_eq!(
            (s.name.as_str(), s.acoustic.loss_probability),
            ("calm", 0.5)
        );
    }

    #[test]
    fn nan_wild_stuck_and_change_entries_read_with_their_units() {
        let s = parse(
            r#"
[[fault]]
sensor = "depth"
start_s = 100
end_s = 120
kind = "nan"
[[fault]]
sensor = "pitch"
start_s = 200
end_s = 230
kind = "wild"
wild_probability = 0.25
wild_deg = 10
[[fault]]
actuator = "port_elevator"
start_s = 300
end_s = 400
kind = "stuck"
at_deg = -5
[[fault]]
actuator = "rudders"
start_s = 500
kind = "stuck"
at = "current"
[[change]]
t_s = 600
buoyancy_lbf = -2
[[change]]
t_s = 700
perturb = { "damping.linear[4]" = 0.6, "elevators.deflection_effectiveness" = 1.5 }
"#,
        )
        .unwrap();
        assert_eq!(s.faults[0].kind, FaultKind::Nan);
        assert_eq!(
            s.faults[1].kind,
            FaultKind::Wild {
                probability: 0.25,
                size: 10f64.to_radians()
            }
        );
        assert_eq!(s.fin_faults.len(), 2);
        assert_eq!(s.fin_faults[0].fins, [false, false, true, false]);
        assert_eq!(s.fin_faults[0].at, StuckAt::Angle((-5f64).to_radians()));
        assert_eq!(s.fin_faults[1].fins, [true, true, false, false]);
        assert_eq!(s.fin_faults[1].at, StuckAt::Current);
        assert!(s.fin_faults[1].end_s.is_infinite());
        assert!(
            s.fin_faults[0].origin.starts_with("s.toml:"),
            "{}",
            s.fin_faults[0].origin
        );
        let b: Vec<_> = s.changes[0].perturbation.entries().collect();
        assert_eq!(b, vec![("buoyancy", -2.0 * LBF)]);
        let p: Vec<_> = s.changes[1].perturbation.entries().collect();
        assert_eq!(
            p,
            vec![
                ("damping.linear[4]", 0.6),
                ("elevators.deflection_effectiveness", 1.5)
            ]
        );
        let mut o = SilOptions::default();
        s.apply(&mut o);
        assert_eq!(
            (o.sensors.faults.len(), o.fin_faults.len(), o.changes.len()),
            (2, 2, 2)
        );
    }

    #[test]
    fn bad_faults_and_changes_name_the_line_and_key() {
        let fault = |body: &str| problems(&format!("[[fault]]\nstart_s = 1\n{body}"));
        let e = fault("actuator = \"aft_fin\"\nkind = \"stuck\"\nat_deg = 1\n");
        assert!(
            e.contains("s.toml:3: fault[1].actuator: \"aft_fin\" is not a fin; allowed upper_rudder, lower_rudder, port_elevator, starboard_elevator, rudders, elevators"),
            "{e}"
        );
        let e = fault("actuator = \"elevators\"\nkind = \"stuck\"\nat_deg = 120\n");
        assert!(
            e.contains("s.toml:5: fault[1].at_deg: 120 is beyond"),
            "{e}"
        );
        let e = fault("actuator = \"elevators\"\nkind = \"stuck\"\nat = 5\n");
        assert!(
            e.contains("s.toml:5: fault[1].at: 5 is not allowed") && e.contains("at_deg"),
            "{e}"
        );
        let e = fault("actuator = \"elevators\"\nkind = \"stuck\"\n");
        assert!(
            e.contains("fault[1].at_deg: kind = \"stuck\" needs at_deg"),
            "{e}"
        );
        let e = fault("actuator = \"elevators\"\nkind = \"nan\"\n");
        assert!(
            e.contains("\"nan\" is not an actuator fault; allowed \"stuck\""),
            "{e}"
        );
        let e = fault("sensor = \"depth\"\nkind = \"stuck\"\n");
        assert!(
            e.contains("allowed \"dropout\", \"offset\", \"nan\", \"wild\""),
            "{e}"
        );
        let e = fault("sensor = \"depth\"\nactuator = \"rudders\"\nkind = \"nan\"\n");
        assert!(
            e.contains("fault[1].actuator: give sensor or actuator, not both"),
            "{e}"
        );
        let e = fault("kind = \"nan\"\n");
        assert!(
            e.contains("give sensor = <channel> or actuator = <fin>"),
            "{e}"
        );
        let e = fault("sensor = \"depth\"\nkind = \"wild\"\nwild_probability = 0.5\n");
        assert!(
            e.contains("fault[1].wild_ft: kind = \"wild\" needs wild_ft"),
            "{e}"
        );
        let e = fault("sensor = \"depth\"\nkind = \"wild\"\nwild_probability = 2\nwild_deg = 1\n");
        assert!(
            e.contains("s.toml:5: fault[1].wild_probability: 2 is not a probability")
                && e.contains(
                    "s.toml:6: fault[1].wild_deg: the depth sensor's wild-point size is wild_ft"
                ),
            "{e}"
        );
        let e = fault("sensor = \"depth\"\nkind = \"nan\"\noffset_ft = 3\nat_deg = 1\n");
        assert!(
            e.contains("fault[1].offset_ft: only kind = \"offset\" takes offset_ft, not \"nan\"")
                && e.contains("fault[1].at_deg: only an actuator fault takes at_deg"),
            "{e}"
        );
        let e = fault("sensor = \"fixes\"\nkind = \"nan\"\n");
        assert!(
            e.contains("fault[1].kind: a receiver fault can only be a dropout"),
            "{e}"
        );
        let e = problems("[[change]]\nt_s = -1\nbuoyancy_n = 3\n");
        assert!(
            e.contains("s.toml:2: change[1].t_s: -1 is not a mission time"),
            "{e}"
        );
        let e = problems("[[change]]\nt_s = nan\nbuoyancy_n = 3\n");
        assert!(
            e.contains("s.toml:2: change[1].t_s: NaN is not a mission time"),
            "{e}"
        );
        let e = problems("[[change]]\nt_s = 5\nperturb = { \"damping.linear[9]\" = 0.5 }\n");
        assert!(
            e.contains("s.toml:3: change[1].perturb.\"damping.linear[9]\": not a term; allowed added_mass.surge_kg"),
            "{e}"
        );
        let e = problems("[[change]]\nt_s = 5\nperturb = { buoyancy = 5 }\n");
        assert!(e.contains("buoyancy is an offset, not a scale"), "{e}");
        let e = problems("[[change]]\nt_s = 5\nperturb = { \"lift.cd0\" = 0 }\n");
        assert!(e.contains("0 is not a scale factor"), "{e}");
        let e = problems("[[change]]\nt_s = 5\nbuoyancy = 5\n");
        assert!(e.contains("unknown field") && e.contains("buoyancy"), "{e}");
        let e = problems("[[change]]\nt_s = 5\n");
        assert!(
            e.contains("change[1].t_s: a change needs buoyancy_lbf"),
            "{e}"
        );
        let e =
            problems("[[change]]\nt_s = 9\nbuoyancy_n = 1\n[[change]]\nt_s = 5\nbuoyancy_n = 1\n");
        assert!(
            e.contains("s.toml:5: change[2].t_s") && e.contains("time order"),
            "{e}"
        );
    }

    #[test]
    fn set_reaches_fault_and_change_tables_by_number() {
        let set = |k: &str, v: &str| (k.to_string(), v.to_string());
        let file = "[[fault]]\nsensor = \"depth\"\nstart_s = 10\nend_s = 20\nkind = \"nan\"\n";
        let t = with_overrides(
            file,
            Path::new("s.toml"),
            &[
                set("fault[1].start_s", "15"),
                set("fault[2].actuator", "port_elevator"),
                set("fault[2].start_s", "30"),
                set("fault[2].kind", "stuck"),
                set("fault[2].at", "current"),
                set("change[1].t_s", "40"),
                set("change[1].perturb", "{ \"damping.linear[4]\" = 0.6 }"),
            ],
        )
        .unwrap();
        let s = parse(&t).unwrap();
        assert_eq!(s.faults[0].start_s, 15.0);
        assert_eq!(s.fin_faults[0].at, StuckAt::Current);
        assert_eq!(s.changes[0].t_s, 40.0);
        let e = with_overrides(file, Path::new("s.toml"), &[set("fault[3].kind", "nan")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("fault[3].kind: --set: fault[3]: the file has 1 [[fault]] table(s); give fault[1] to fault[2]"), "{e}");
        let e = with_overrides(file, Path::new("s.toml"), &[set("fault.kind", "nan")])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fault is a list of [[fault]] tables; give one by number"),
            "{e}"
        );
    }
}
