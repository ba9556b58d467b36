//! The world a software-in-the-loop run flies in: the vehicle (truth), its sensors through the
//! A/D and the receivers into a CCS [`SensorFrame`], its actuators driven by the CCS's
//! [`ActuatorFrame`] (zero-order hold over the cycle), and the acoustic water path between
//! the ship and the vehicle.

use super::acoustic::{AcousticLink, LinkEvent};
use super::{SilError, SilOptions};
use crate::vehicle::actuators::ActuatorState;
use crate::vehicle::dynamics::{idx, State};
use crate::vehicle::sensors::{Channel, SensorSuite};
use crate::vehicle::{Command, Dynamics, Ocean, Simulator, VehicleParams};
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
        let mut ocean = Ocean::default_for(vehicle.file.mass.reference_density_kg_m3);
        ocean.current_uniform[0] += o.current_ne[0];
        ocean.current_uniform[1] += o.current_ne[1];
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
        })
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
            frame.analog[spec.quantity] = latest(channel, now);
        }
        frame.analog[Sensor::Battery] = match self.suite.config.battery {
            Some(_) => latest(&self.suite.battery, now),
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
            self.sim
                .step(&cmd)
                .map_err(|e| SilError::Vehicle(e.to_string()))?;
        }
        Ok(())
    }
}

/// The channel's sample taken at `t` (s), or missing (none then, or a dropout).
fn latest(c: &Channel, t: f64) -> Reading<f64> {
    match (c.t.last(), c.v.last()) {
        (Some(ts), Some(v)) if (ts - t).abs() < 1e-6 && v.is_finite() => Reading::ok(*v),
        _ => Reading::missing(),
    }
}
