//! The world a software-in-the-loop run flies in: the vehicle (truth), its sensors through the
//! A/D and the receivers into a CCS [`SensorFrame`], its actuators driven by the CCS's
//! [`ActuatorFrame`] (zero-order hold over the cycle), and the acoustic water path between
//! the ship and the vehicle.
//!
//! The world also carries out the scenario's faults and changes at their times (its agenda,
//! checked before every integration step): sensor fault windows act in the sensor suite and
//! are only logged here, jammed fins hold in the actuator model
//! ([`Simulator::set_stuck`]), and a mid-mission change swaps the dynamics for the starting
//! vehicle perturbed by every change so far ([`Simulator::set_dynamics`]; made and checked
//! when the world is built). Each is an event ([`World::take_events`]).

use super::acoustic::{AcousticLink, LinkEvent};
use super::{EventKind, SilError, SilEvent, SilOptions};
use crate::vehicle::actuators::{ActuatorState, FinFault, StuckAt};
use crate::vehicle::dynamics::{idx, State};
use crate::vehicle::sensors::{Channel, FaultKind, FaultTarget, FaultWindow, SensorSuite};
use crate::vehicle::{Command, Dynamics, Ocean, Perturbation, Simulator, VehicleParams};
use ufss_flight::ccs::{ActuatorFrame, PositionFix, Reading, Sensor, SensorFrame};
use ufss_flight::mission::MissionTable;
use ufss_flight::nav::{ned_offset, offset_position, LatLon};

/// The vehicle's true condition at a cycle (SI; NED from the launch point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Vehicle state (12 elements, `vehicle::dynamics`).
    pub x: State,
    /// True latitude and longitude.
    pub position: LatLon,
    /// Through-water speed (m/s).
    pub speed: f64,
    /// Ocean current at the vehicle, NED (m/s).
    pub current_ned: [f64; 3],
    /// Battery state of charge (1 = full).
    pub soc: f64,
    /// Actuator positions.
    pub act: ActuatorState,
    /// Net buoyancy: fully submerged buoyancy at the depth minus the weight with the tank's
    /// water (N).
    pub net_buoyancy_n: f64,
}

/// A change of the vehicle in mid-mission (scenario `[[change]]`): from `t_s` on, the run's
/// starting vehicle (itself perhaps perturbed) perturbed by this change's terms and those of
/// every earlier change not named again ([`Perturbation::then`]).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleChange {
    /// Mission time (s).
    pub t_s: f64,
    /// The change's own terms (a buoyancy change is the `buoyancy` term, N).
    pub perturbation: Perturbation,
    /// Where the change was given (`file:line: key`), for messages about it.
    pub origin: String,
}

/// What the world does at a time of its agenda.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Action {
    /// Sensor fault `i` (of `SensorConfig::faults`) begins or ends.
    Sensor(usize, bool),
    /// Fin fault `i` (of `SilOptions::fin_faults`) begins or ends.
    Fins(usize, bool),
    /// Change `i` (of `SilOptions::changes`) happens.
    Change(usize),
}

/// One entry of the agenda.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Due {
    t_s: f64,
    action: Action,
}

/// The simulated world.
pub struct World {
    sim: Simulator,
    suite: SensorSuite,
    link: AcousticLink,
    link_events: Vec<LinkEvent>,
    origin: LatLon,
    ship_ne: (f64, f64),
    fixes_seen: Vec<usize>,
    substeps: usize,
    /// Faults and changes in time order (ends before changes before starts at one time).
    agenda: Vec<Due>,
    /// Agenda entries done.
    done: usize,
    fin_faults: Vec<FinFault>,
    changes: Vec<VehicleChange>,
    /// The dynamics in force from each change on, made when the world is built.
    changed: Vec<Dynamics>,
    events: Vec<SilEvent>,
}

impl World {
    /// The vehicle at rest floating at the launch point, heading toward the first waypoint,
    /// with the options' sensors, current and acoustic link; `substeps` integration steps
    /// per CCS cycle.
    pub fn new(
        table: &MissionTable,
        vehicle: &VehicleParams,
        o: &SilOptions,
        substeps: usize,
    ) -> Result<Self, SilError> {
        let ocean = ocean(vehicle, o);
        let changed = changed_dynamics(vehicle, &ocean, &o.changes).map_err(SilError::Vehicle)?;
        check_fin_faults(vehicle, &o.fin_faults).map_err(SilError::Option)?;
        let dynamics = Dynamics::new(vehicle.clone(), ocean).map_err(|e| SilError::Vehicle(e.0))?;
        let origin = table.launch.position;
        let psi0 = table.waypoints.as_slice().first().map_or(0.0, |w| {
            let (dn, de) = ned_offset(&origin, &w.position, 0.0);
            de.atan2(dn)
        });
        let link = AcousticLink::new(o.acoustic.clone(), o.seed);
        let ship_ne = ned_offset(&origin, &link.ship(&origin), 0.0);
        Ok(Self {
            sim: Simulator::at_surface(dynamics, psi0, o.step_s),
            suite: SensorSuite::new(o.sensors.clone(), o.seed),
            link,
            link_events: Vec::new(),
            origin,
            ship_ne,
            fixes_seen: vec![0; o.sensors.fixes.len()],
            substeps,
            agenda: agenda(&o.sensors.faults, &o.fin_faults, &o.changes),
            done: 0,
            fin_faults: o.fin_faults.clone(),
            changes: o.changes.clone(),
            changed,
            events: Vec::new(),
        })
    }

    /// The faults begun and ended and the changes made since the last call.
    pub fn take_events(&mut self) -> Vec<SilEvent> {
        std::mem::take(&mut self.events)
    }

    /// Carries out the agenda entries due by the simulator's time.
    fn happen(&mut self) -> Result<(), SilError> {
        let now = self.sim.t();
        while let Some(d) = self.agenda.get(self.done).copied() {
            if d.t_s > now + 1e-9 {
                break;
            }
            self.done += 1;
            let (kind, index, detail) = match d.action {
                Action::Sensor(i, on) => {
                    let w = &self.suite.config.faults[i];
                    let index = match w.target {
                        FaultTarget::Analog(s) => i64::from(s.bit()),
                        FaultTarget::Fixes => -1,
                    };
                    (started(on), index, describe_sensor_fault(w))
                }
                Action::Fins(i, on) => {
                    let detail = self.jam(i, on, now)?;
                    (started(on), fin_bits(&self.fin_faults[i]), detail)
                }
                Action::Change(i) => {
                    self.sim.set_dynamics(self.changed[i].clone());
                    let c = &self.changes[i];
                    let all = self.changes[..=i]
                        .iter()
                        .fold(Perturbation::identity(), |a, c| a.then(&c.perturbation));
                    let detail = format!(
                        "{} (in force: {}, relative to the starting vehicle)",
                        c.perturbation.describe(),
                        all.describe()
                    );
                    (EventKind::VehicleChanged, i as i64 + 1, detail)
                }
            };
            self.events.push(SilEvent {
                t_s: now,
                kind,
                index,
                detail,
            });
        }
        Ok(())
    }

    /// Jams (`on`) or frees fin fault `i`'s fins at `now`; returns the event's detail. A fin
    /// another fault still holds stays jammed.
    fn jam(&mut self, i: usize, on: bool, now: f64) -> Result<String, SilError> {
        let f = &self.fin_faults[i];
        let mut parts = Vec::new();
        for k in (0..4).filter(|k| f.fins[*k]) {
            let name = crate::vehicle::params::FIN_NAMES[k];
            let angle = if on {
                Some(match f.at {
                    StuckAt::Angle(a) => a,
                    StuckAt::Current => self.sim.actuators().fins[k],
                })
            } else {
                let held = self
                    .fin_faults
                    .iter()
                    .enumerate()
                    .any(|(j, g)| j != i && g.fins[k] && g.start_s <= now && now < g.end_s);
                if held {
                    parts.push(format!("{name} still held by another fault"));
                    continue;
                }
                None
            };
            self.sim
                .set_stuck(k, angle)
                .map_err(|e| SilError::Option(format!("{}: {e}", f.origin)))?;
            parts.push(match angle {
                Some(a) => format!("{name} stuck at {:.2} deg", a.to_degrees()),
                None => format!("{name} free"),
            });
        }
        Ok(parts.join(", "))
    }

    /// The truth now.
    pub fn truth(&self) -> Truth {
        let (sim, x) = (&self.sim, *self.sim.state());
        let d = sim.dynamics();
        Truth {
            x,
            position: offset_position(&self.origin, x[idx::NORTH], x[idx::EAST], 0.0),
            speed: sim.speed(),
            current_ned: d.ocean().current_ned(x[idx::DEPTH], sim.t()),
            soc: sim.soc(),
            act: *sim.actuators(),
            net_buoyancy_n: d.buoyancy_at(x[idx::DEPTH]) - sim.mass().m * crate::vehicle::params::G,
        }
    }

    /// Slant range from the ship at the surface to the vehicle (m).
    fn range_m(&self) -> f64 {
        let x = self.sim.state();
        (x[idx::NORTH] - self.ship_ne.0)
            .hypot(x[idx::EAST] - self.ship_ne.1)
            .hypot(x[idx::DEPTH])
    }

    /// The sensor frame of the cycle at mission time `t_s`: the A/D samples due now (a
    /// channel without one, or with a dropout, reads missing), the newest fix of a receiver
    /// that produced one since the last cycle, and the word the acoustic decoder heard.
    pub fn sense(&mut self, t_s: f64) -> SensorFrame<f64> {
        self.suite.sample(&self.sim);
        let now = self.sim.t();
        let mut frame = SensorFrame::<f64>::default();
        for (spec, channel) in self.suite.config.analog.iter().zip(&self.suite.channels) {
            let nan_ok = self.suite.reads_valid_nan(spec.quantity, now);
            frame.analog[spec.quantity] = latest(channel, now, nan_ok);
        }
        let nan_ok = self.suite.reads_valid_nan(Sensor::Battery, now);
        frame.analog[Sensor::Battery] = match self.suite.config.battery {
            Some(_) => latest(&self.suite.battery, now, nan_ok),
            None => Reading::missing(),
        };
        for (k, spec) in self.suite.config.fixes.iter().enumerate() {
            let list = &self.suite.fixes[k];
            if list.len() > self.fixes_seen[k] {
                self.fixes_seen[k] = list.len();
                if let Some(f) = list.last() {
                    frame.fix = Some(PositionFix {
                        position: offset_position(&self.origin, f.north, f.east, 0.0),
                        sigma_m: spec.sigma_m,
                    });
                }
            }
        }
        let range = self.range_m();
        frame.acoustic = self.link.downlink(t_s, range, &mut self.link_events);
        frame
    }

    /// Puts the transponder's reply, if any, in the water at `t_s`; returns what the link did
    /// since the last call (commands sent, words lost, replies heard).
    pub fn transmit(&mut self, t_s: f64, act: &ActuatorFrame<f64>) -> Vec<LinkEvent> {
        let range = self.range_m();
        self.link
            .uplink(t_s, range, act.transponder, &mut self.link_events);
        std::mem::take(&mut self.link_events)
    }

    /// Holds the actuator frame on the actuators over one CCS cycle.
    pub fn actuate(&mut self, act: &ActuatorFrame<f64>) -> Result<(), SilError> {
        let cmd = Command {
            fins: act.fins,
            rpm: act.rpm,
            ballast_kg: Some(act.ballast_kg),
            trim_m: Some(act.trim_m),
        };
        for _ in 0..self.substeps {
            self.happen()?;
            self.sim
                .step(&cmd)
                .map_err(|e| SilError::Vehicle(e.to_string()))?;
        }
        Ok(())
    }
}

/// The channel's sample taken at `t` (s), or missing (none then, or a dropout); with
/// `nan_ok` (a broken-converter fault, [`FaultKind::Nan`]) a NaN sample arrives flagged valid.
fn latest(c: &Channel, t: f64, nan_ok: bool) -> Reading<f64> {
    match (c.t.last(), c.v.last()) {
        (Some(ts), Some(v)) if (ts - t).abs() < 1e-6 && (v.is_finite() || nan_ok) => {
            Reading::ok(*v)
        }
        _ => Reading::missing(),
    }
}

fn started(on: bool) -> EventKind {
    if on {
        EventKind::FaultStarted
    } else {
        EventKind::FaultEnded
    }
}

/// The fins of a fin fault as a bit set (bit `i`: `FIN_NAMES[i]`).
fn fin_bits(f: &FinFault) -> i64 {
    (0..4).filter(|k| f.fins[*k]).map(|k| 1i64 << k).sum()
}

/// A sensor fault in words (SI values with their unit), for events.
fn describe_sensor_fault(w: &FaultWindow) -> String {
    let (what, unit) = match w.target {
        FaultTarget::Analog(s) => (s.name(), s.unit()),
        FaultTarget::Fixes => ("fixes", ""),
    };
    let kind = match w.kind {
        FaultKind::Offset(o) => format!("offset {o} {unit}"),
        FaultKind::Wild { probability, size } => {
            format!("wild points, probability {probability} per sample, size {size} {unit}")
        }
        k => k.name().to_string(),
    };
    let end = if w.end_s.is_finite() {
        format!("{} s", w.end_s)
    } else {
        "the end".into()
    };
    format!("{what} {kind}, {} s to {end}", w.start_s)
}

/// The agenda of the faults and changes: each window's start and end, each change, in time
/// order; at one time, ends first, then changes, then starts.
fn agenda(sensors: &[FaultWindow], fins: &[FinFault], changes: &[VehicleChange]) -> Vec<Due> {
    let mut a = Vec::new();
    let mut window = |start: f64, end: f64, make: &dyn Fn(bool) -> Action| {
        a.push(Due {
            t_s: start,
            action: make(true),
        });
        if end.is_finite() {
            a.push(Due {
                t_s: end,
                action: make(false),
            });
        }
    };
    for (i, w) in sensors.iter().enumerate() {
        window(w.start_s, w.end_s, &|on| Action::Sensor(i, on));
    }
    for (i, f) in fins.iter().enumerate() {
        window(f.start_s, f.end_s, &|on| Action::Fins(i, on));
    }
    a.extend(changes.iter().enumerate().map(|(i, c)| Due {
        t_s: c.t_s,
        action: Action::Change(i),
    }));
    let rank = |d: &Due| match d.action {
        Action::Sensor(_, false) | Action::Fins(_, false) => 0,
        Action::Change(_) => 1,
        _ => 2,
    };
    a.sort_by(|x, y| x.t_s.total_cmp(&y.t_s).then(rank(x).cmp(&rank(y))));
    a
}

/// The ocean of a run: the vehicle's default with the options' uniform current added.
fn ocean(vehicle: &VehicleParams, o: &SilOptions) -> Ocean {
    let mut ocean = Ocean::default_for(vehicle.file.mass.reference_density_kg_m3);
    ocean.current_uniform[0] += o.current_ne[0];
    ocean.current_uniform[1] += o.current_ne[1];
    ocean
}

/// Checks the options' jammed fins and mid-mission changes against `vehicle` as a run would
/// when it starts (a jam angle within the fin's limit; every changed vehicle accepted by the
/// model), so a caller can refuse a scenario before anything is flown or written; the message
/// starts with the fault's or change's `file:line: key`.
pub fn check_on_vehicle(vehicle: &VehicleParams, o: &SilOptions) -> Result<(), String> {
    check_fin_faults(vehicle, &o.fin_faults)?;
    changed_dynamics(vehicle, &ocean(vehicle, o), &o.changes).map(|_| ())
}

/// The dynamics in force from each change on: the starting vehicle perturbed by the changes
/// so far, checked as a perturbed vehicle is ([`Perturbation::apply`], [`Dynamics::new`]).
fn changed_dynamics(
    vehicle: &VehicleParams,
    ocean: &Ocean,
    changes: &[VehicleChange],
) -> Result<Vec<Dynamics>, String> {
    let mut all = Perturbation::identity();
    let mut out = Vec::with_capacity(changes.len());
    for c in changes {
        all = all.then(&c.perturbation);
        let refused = |e: String| format!("{}: {e}", c.origin);
        let p = all.apply(vehicle).map_err(|e| refused(e.0))?;
        out.push(Dynamics::new(p, ocean.clone()).map_err(|e| refused(e.0))?);
    }
    Ok(out)
}

/// An angle (rad) in degrees, rounded to 1e-9 deg for messages.
fn degrees(a: f64) -> f64 {
    (a.to_degrees() * 1e9).round() / 1e9
}

/// Refuses a jam angle beyond a jammed fin's deflection limit.
fn check_fin_faults(vehicle: &VehicleParams, faults: &[FinFault]) -> Result<(), String> {
    for f in faults {
        let StuckAt::Angle(a) = f.at else { continue };
        for (fin, _) in vehicle.fins().iter().zip(f.fins).filter(|(_, on)| *on) {
            if !(a.is_finite() && a.abs() <= fin.max_deflection + 1e-12) {
                return Err(format!(
                    "{}: {} deg is beyond the {}'s deflection limit, {} deg on vehicle {}",
                    f.origin,
                    degrees(a),
                    fin.name,
                    degrees(fin.max_deflection),
                    vehicle.name()
                ));
            }
        }
    }
    Ok(())
}
