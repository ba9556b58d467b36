//! The shipped `missions/survey.toml` flown by the flight CCS on a simple linear vehicle
//! (first-order yaw, linear pitch/depth, kinematics on the WGS-84 ellipsoid, a current; not
//! the 6-DOF simulator): the table is flyable end to end, with the initial dive, the timed
//! segment, pop-up fixes and recovery, inside its safety limits.

use std::path::Path;
use ufss_flight::ccs::{
    ActuatorFrame, Ccs, CcsConfig, CcsMode, PerSensor, PositionFix, Reading, Sensor, SensorFrame,
};
use ufss_flight::guidance::CommandSource;
use ufss_flight::nav::{ned_offset, offset_position, LatLon};
use ufss_sim::mission::load_mission;

struct Plant {
    pos: LatLon,
    psi: f64,
    r: f64,
    depth: f64,
    theta: f64,
    q: f64,
    u: f64,
    current: [f64; 2],
}

impl Plant {
    fn advance(&mut self, a: &ActuatorFrame<f64>, dt: f64) {
        let rudder = 0.5 * (a.fins[0] + a.fins[1]);
        let elevator = 0.5 * (a.fins[2] + a.fins[3]);
        let u_cmd = a.rpm * 2.572 / 161.1;
        let n = (dt * 50.0).round() as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            self.u += h * (u_cmd - self.u) / 20.0;
            self.r += h * (-self.r + 0.33 * self.u / 2.572 * rudder) / 1.5;
            self.psi += h * self.r;
            let s = (self.u / 2.572).max(0.05);
            self.q += h * s * (-1.5 * self.q - 0.3 * self.theta + 0.8 * elevator);
            self.theta += h * self.q;
            self.depth = (self.depth + h * (-self.u * self.theta - 0.02)).max(0.0);
            let vn = self.u * self.psi.cos() + self.current[0];
            let ve = self.u * self.psi.sin() + self.current[1];
            self.pos = offset_position(&self.pos, vn * h, ve * h, -self.depth);
        }
    }

    fn sensors(&self, k: usize) -> SensorFrame<f64> {
        let ok = Reading::ok;
        SensorFrame {
            analog: PerSensor::from_fn(|s| {
                ok(match s {
                    Sensor::Speed => self.u,
                    Sensor::Heading => self.psi.rem_euclid(std::f64::consts::TAU),
                    Sensor::Depth => self.depth,
                    Sensor::Pitch => self.theta,
                    Sensor::PitchRate => self.q,
                    Sensor::YawRate => self.r,
                    Sensor::Battery => 0.8,
                    Sensor::Roll | Sensor::RollRate => 0.0,
                })
            }),
            fix: (self.depth < 1.2 && k % 10 == 0).then(|| PositionFix {
                position: offset_position(&self.pos, 8.0, 6.0, 0.0),
                sigma_m: 15.0,
            }),
            acoustic: None,
        }
    }
}

#[test]
fn the_survey_mission_flies_from_launch_to_recovery() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let m = load_mission(&root.join("missions/survey.toml")).unwrap();
    let ccs = Ccs::new(CcsConfig::nominal(1.0), m.table).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant {
        pos: m.table.launch.position,
        psi: 0.0,
        r: 0.0,
        depth: 0.0,
        theta: 0.0,
        q: 0.0,
        u: 0.0,
        current: [0.06, 0.08],
    };
    let ft = ufss_flight::units::FT;
    let mut modes = vec![];
    let (mut max_depth, mut fixes, mut timed) = (0.0f64, 0, 0);
    let mut at_completion = None;
    for k in 0..6 * 3600 {
        let (a, tel) = ccs.step(&mut st, &plant.sensors(k));
        assert!(
            !matches!(tel.mode, CcsMode::Abort(_)),
            "abort at {k} s: {:?}",
            tel.mode
        );
        if modes.last() != Some(&tel.mode) {
            modes.push(tel.mode);
        }
        if tel.source == CommandSource::Timed {
            timed += 1;
            assert!((tel.heading_c - 90f64.to_radians()).abs() < 1e-9);
            assert!((tel.depth_c - 300.0 * ft).abs() < 1e-9);
        }
        if tel.fix.is_some_and(|f| f.accepted) {
            fixes += 1;
        }
        max_depth = max_depth.max(plant.depth);
        if tel.mode == CcsMode::Complete {
            at_completion.get_or_insert(plant.pos);
            if plant.depth < 0.3 && a.rpm == 0.0 {
                break;
            }
        }
        plant.advance(&a, 1.0);
    }
    assert_eq!(timed, 300, "the five-minute timed segment");
    assert!(
        st.guidance.popups >= 2 && fixes >= 2,
        "{} pop-ups, {fixes} fixes",
        st.guidance.popups
    );
    assert_eq!(st.guidance.popup_timeouts, 0);
    assert!(
        max_depth > 290.0 * ft && max_depth < 320.0 * ft,
        "{} ft",
        max_depth / ft
    );
    assert_eq!(modes.first(), Some(&CcsMode::PreDive));
    assert_eq!(modes.last(), Some(&CcsMode::Complete));
    let recovery = m.table.waypoints.get(6).unwrap().position;
    let (dn, de) = ned_offset(&recovery, &at_completion.unwrap(), 0.0);
    assert!(
        dn.hypot(de) < 150.0,
        "completed {:.0} m from the recovery point",
        dn.hypot(de)
    );
}
