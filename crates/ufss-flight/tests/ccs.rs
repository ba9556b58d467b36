//! The CCS cycle closed on a simple vehicle: a kinematic horizontal plane on the WGS-84
//! ellipsoid with a current, a first-order yaw plant and a linear pitch/depth plant. Modes,
//! surface elevator, pop-up fix, completion, sensor screening, safety aborts, zero allocation.

use ufss_flight::ccs::{
    ActuatorFrame, Breach, Ccs, CcsConfig, CcsError, CcsMode, CcsState, CcsTelemetry, PerSensor,
    PositionFix, Reading, Sensor, SensorFrame,
};
use ufss_flight::guidance::CommandSource;
use ufss_flight::mission::{MissionTable, SpeedCommand, Waypoint};
use ufss_flight::nav::{ned_offset, offset_position, LatLon};
use ufss_flight::Real;

const D2R: f64 = std::f64::consts::PI / 180.0;

fn origin() -> LatLon {
    LatLon::from_deg(36.6, -121.9)
}

fn at(n: f64, e: f64) -> LatLon {
    offset_position(&origin(), n, e, 0.0)
}

fn mission() -> MissionTable {
    let mut t = MissionTable::default();
    t.launch.position = origin();
    t.launch.dive_at_s = 30.0;
    t.launch.speed = SpeedCommand::Rpm(161.1);
    t.launch.ballast_kg = 10.0;
    t.safety.max_depth_m = 100.0;
    t.safety.time_limit_s = 4.0 * 3600.0;
    t.safety.min_battery = 0.2;
    t.safety.abort_rpm = 100.0;
    t.popup.depth_m = 1.0;
    t.popup.timeout_s = 600.0;
    for (n, e, d, popup) in [
        (0.0, 1200.0, 30.0, false),
        (1000.0, 1200.0, 40.0, true),
        (1000.0, 0.0, 30.0, false),
    ] {
        t.waypoints
            .push(Waypoint {
                position: at(n, e),
                depth_m: d,
                speed: Some(SpeedCommand::Knots(5.0)),
                capture_radius_m: 30.0,
                popup,
                probe: None,
            })
            .unwrap();
    }
    t
}

/// The simple vehicle (truth).
struct Plant {
    pos: LatLon,
    psi: f64,
    r: f64,
    depth: f64,
    theta: f64,
    q: f64,
    phi: f64,
    p: f64,
    u: f64,
    current: [f64; 2],
}

impl Plant {
    fn new() -> Self {
        Self {
            pos: origin(),
            psi: 45.0 * D2R,
            r: 0.0,
            depth: 0.0,
            theta: 0.0,
            q: 0.0,
            phi: 0.0,
            p: 0.0,
            u: 0.0,
            current: [0.05, -0.08],
        }
    }

    fn advance<T: Real>(&mut self, a: &ActuatorFrame<T>, dt: f64) {
        let f = a.fins.map(|x| x.wide());
        let rudder = 0.5 * (f[0] + f[1]);
        let elevator = 0.5 * (f[2] + f[3]);
        let roll = 0.5 * (f[3] - f[2]);
        let u_cmd = a.rpm.wide() * 2.572 / 161.1;
        let n = (dt * 100.0).round() as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            self.u += h * (u_cmd - self.u) / 20.0;
            let k = 0.33 * self.u / 2.572;
            self.r += h * (-self.r + k * rudder) / 1.5;
            self.psi += h * self.r;
            let qd =
                (-1.5 * self.q - 0.3 * self.theta + 0.8 * elevator) * (self.u / 2.572).max(0.05);
            self.q += h * qd;
            self.theta += h * self.q;
            self.depth = (self.depth + h * (-self.u * self.theta - 0.02)).max(0.0);
            self.p += h * (-0.8 * self.p - 0.6 * self.phi + 1.5 * roll + 0.01);
            self.phi += h * self.p;
            let (vn, ve) = (
                self.u * self.psi.cos() + self.current[0],
                self.u * self.psi.sin() + self.current[1],
            );
            self.pos = offset_position(&self.pos, vn * h, ve * h, -self.depth);
        }
    }

    fn sensors<T: Real>(&self, with_fix: bool) -> SensorFrame<T> {
        let ok = |x: f64| Reading::ok(T::lit(x));
        SensorFrame {
            analog: PerSensor::from_fn(|s| {
                ok(match s {
                    Sensor::Speed => self.u,
                    Sensor::Heading => self.psi.rem_euclid(std::f64::consts::TAU),
                    Sensor::Depth => self.depth,
                    Sensor::Pitch => self.theta,
                    Sensor::Roll => self.phi,
                    Sensor::RollRate => self.p,
                    Sensor::PitchRate => self.q,
                    Sensor::YawRate => self.r,
                    Sensor::Battery => 0.9,
                })
            }),
            // A GPS-like fix, 7 m off, while the antenna is within 1.2 m of the surface.
            fix: (with_fix && self.depth < 1.2).then(|| PositionFix {
                position: offset_position(&self.pos, 5.0, -5.0, 0.0),
                sigma_m: 10.0,
            }),
            acoustic: None,
        }
    }
}

fn run<T: Real>(
    ccs: &Ccs<T>,
    plant: &mut Plant,
    st: &mut CcsState<T>,
    seconds: f64,
    mut check: impl FnMut(&Plant, &ActuatorFrame<T>, &CcsTelemetry<T>),
) {
    let dt = ccs.dt_s();
    for _ in 0..(seconds / dt).round() as usize {
        let (a, tel) = ccs.step(st, &plant.sensors(true));
        check(plant, &a, &tel);
        plant.advance(&a, dt);
    }
}

#[test]
fn a_mission_from_launch_to_recovery() {
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), mission()).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    let mut modes = vec![];
    let mut max_depth: f64 = 0.0;
    let mut fixes = 0;
    let mut at_completion = None;
    run(&ccs, &mut plant, &mut st, 3000.0, |p, a, tel| {
        if tel.mode == CcsMode::Complete && at_completion.is_none() {
            at_completion = Some(p.pos);
        }
        if modes.last() != Some(&tel.mode) {
            modes.push(tel.mode);
        }
        for f in a.fins {
            assert!(f.abs() <= 25.0 * D2R + 1e-12);
        }
        if tel.t_s < 30.0 {
            // Elevators 15 deg up, open loop, before the initial dive command.
            assert!((a.fins[2] - 15.0 * D2R).abs() < 2.0 * D2R);
            assert!((a.fins[3] - 15.0 * D2R).abs() < 2.0 * D2R);
            assert_eq!(
                a.rpm, 161.1,
                "launch speed until the first leg's own speed applies"
            );
        }
        if tel.source == CommandSource::Waypoint {
            assert!((a.rpm - 161.1).abs() < 1e-9, "5 kn at 32.22 rpm/kn");
        }
        if let Some(f) = tel.fix {
            fixes += 1;
            assert!(f.accepted);
        }
        assert!(tel.depth_c >= 0.0);
        max_depth = max_depth.max(p.depth);
    });
    assert_eq!(
        modes,
        vec![
            CcsMode::PreDive,
            CcsMode::Mission,
            CcsMode::Popup,
            CcsMode::Mission,
            CcsMode::Complete
        ],
        "{modes:?}"
    );
    assert!(fixes >= 1);
    assert!(
        max_depth > 39.0 && max_depth < 45.0,
        "max depth {max_depth}"
    );
    assert_eq!(st.guidance.leg, 3);
    // Recovery: the true position at completion is near the last waypoint (30 m capture
    // radius plus the navigation error); then it surfaces and stops the propeller.
    let (dn, de) = ned_offset(&at(1000.0, 0.0), &at_completion.unwrap(), 0.0);
    assert!(
        dn.hypot(de) < 60.0,
        "completed {} m from the point",
        dn.hypot(de)
    );
    assert!(plant.depth < 0.5);
    let (a, _) = ccs.step(&mut st, &plant.sensors(false));
    assert_eq!(a.rpm, 0.0);
    // The fix estimated the current in the right direction.
    let c = st.nav.current();
    assert!(c[0] * 0.05 + c[1] * -0.08 > 0.0, "current {c:?}");
}

#[test]
fn f32_ccs_at_2_hz_flies_the_same_mission() {
    let ccs = Ccs::<f32>::new(CcsConfig::nominal(0.5), mission()).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    let mut last = CcsMode::PreDive;
    run(&ccs, &mut plant, &mut st, 3000.0, |_, _, tel| {
        last = tel.mode
    });
    assert_eq!(last, CcsMode::Complete);
}

#[test]
fn sensor_dropouts_are_held_then_abort() {
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), mission()).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    run(&ccs, &mut plant, &mut st, 300.0, |_, _, _| {});
    let mut frame = plant.sensors::<f64>(false);
    frame.analog[Sensor::Heading] = Reading::missing();
    frame.analog[Sensor::PitchRate].value = f64::NAN;
    let (_, tel) = ccs.step(&mut st, &frame);
    assert_eq!(tel.sensor_faults, (1 << 1) | (1 << 6));
    assert_eq!(tel.mode, CcsMode::Mission);
    for _ in 0..30 {
        ccs.step(&mut st, &frame);
    }
    let (a, tel) = ccs.step(&mut st, &frame);
    assert_eq!(tel.mode, CcsMode::Abort(Breach::SensorLoss));
    assert_eq!((a.rpm, a.ballast_kg, tel.depth_c), (100.0, 0.0, 0.0));
    // Latched even when the sensor comes back.
    let (_, tel) = ccs.step(&mut st, &plant.sensors(false));
    assert_eq!(tel.mode, CcsMode::Abort(Breach::SensorLoss));
}

#[test]
fn acoustic_words_are_decoded_and_carried_out() {
    use ufss_flight::acoustic::{decode, AcousticCommand, StatusReply};
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), mission()).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    run(&ccs, &mut plant, &mut st, 200.0, |_, _, _| {});
    let send = |st: &mut CcsState<f64>, plant: &Plant, word: u32| {
        let mut f = plant.sensors::<f64>(false);
        f.acoustic = Some(word);
        ccs.step(st, &f)
    };
    // Garbage: every word that is not a sealed command is refused and changes nothing but
    // the cycle count (a pseudo-random sweep of the 32-bit space, plus all-ones).
    let mut x = 0x9E37_79B9u32;
    let mut refused = 0;
    for _ in 0..5000 {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        for w in [x, u32::MAX] {
            if decode(w).is_ok() {
                continue;
            }
            let (mut before, mut after) = (st.clone(), st.clone());
            let (a, tel) = send(&mut after, &plant, w);
            let rep = tel.acoustic.unwrap();
            assert!(!rep.acted && rep.decoded.is_err() && a.transponder.is_none());
            ccs.step(&mut before, &plant.sensors(false));
            assert_eq!(after.mode, before.mode);
            assert_eq!(after.guidance, before.guidance);
            refused += 1;
        }
    }
    assert!(refused > 9000, "{refused}");
    // A ping is answered with the screened depth and the navigation estimate.
    let ping = AcousticCommand::StatusPing.encode().unwrap();
    let pos = st.nav.position;
    let (a, tel) = send(&mut st, &plant, ping);
    assert!(tel.acoustic.unwrap().acted);
    let r = StatusReply::decode(&a.transponder.unwrap()).unwrap();
    assert!(
        (r.depth_m - plant.depth).abs() < 0.01,
        "{} {}",
        r.depth_m,
        plant.depth
    );
    let (dn, de) = ned_offset(&pos, &r.position, 0.0);
    assert!(dn.hypot(de) < 0.02 && r.mode == CcsMode::Mission.code());
    // New depth and heading override guidance until the leg ends.
    let w = AcousticCommand::NewDepth { depth_m: 50.0 }
        .encode()
        .unwrap();
    let (_, tel) = send(&mut st, &plant, w);
    assert!(tel.acoustic.unwrap().acted);
    assert!(
        (tel.depth_c - 50.0).abs() < 0.02 && tel.source == CommandSource::Acoustic,
        "{tel:?}"
    );
    // Deeper than the mission's 100 m maximum: refused.
    let w = AcousticCommand::NewDepth { depth_m: 120.0 }
        .encode()
        .unwrap();
    let (_, tel) = send(&mut st, &plant, w);
    assert!(!tel.acoustic.unwrap().acted);
    let w = AcousticCommand::NewHeading { heading_rad: 1.0 }
        .encode()
        .unwrap();
    let (_, tel) = send(&mut st, &plant, w);
    assert!((tel.heading_c - 1.0).abs() < 1e-4 && (tel.depth_c - 50.0).abs() < 0.02);
    // Skip: the leg advances on the next cycle and the overrides end with it.
    let leg = st.guidance.leg;
    let w = AcousticCommand::SkipWaypoint.encode().unwrap();
    send(&mut st, &plant, w);
    let (_, tel) = ccs.step(&mut st, &plant.sensors(false));
    assert_eq!(st.guidance.leg, leg + 1);
    assert!(tel.source != CommandSource::Acoustic && st.guidance.depth_override_m.is_none());
    // Abort: latched, and later commands other than a ping are not carried out.
    let w = AcousticCommand::AbortSurface.encode().unwrap();
    let (a, tel) = send(&mut st, &plant, w);
    assert_eq!(tel.mode, CcsMode::Abort(Breach::Commanded));
    assert_eq!((a.rpm, a.ballast_kg, tel.depth_c), (100.0, 0.0, 0.0));
    let w = AcousticCommand::NewDepth { depth_m: 30.0 }
        .encode()
        .unwrap();
    let (_, tel) = send(&mut st, &plant, w);
    assert!(!tel.acoustic.unwrap().acted && tel.depth_c == 0.0);
    let (a, _) = send(&mut st, &plant, ping);
    let r = StatusReply::decode(&a.transponder.unwrap()).unwrap();
    assert_eq!(r.mode, CcsMode::Abort(Breach::Commanded).code());
}

#[test]
fn safety_limits_abort_and_surface() {
    let mut t = mission();
    t.safety.max_depth_m = 20.0;
    t.waypoints = Default::default();
    t.waypoints
        .push(Waypoint {
            position: at(0.0, 3000.0),
            depth_m: 15.0,
            speed: None,
            capture_radius_m: 30.0,
            popup: false,
            probe: None,
        })
        .unwrap();
    // The plant is moved 6 m down in one cycle; the depth wild-point gate (3 m per cycle,
    // `CcsConfig::max_step`, flown in ufss-sim's sil_faults) would hold that reading, so it
    // is off here.
    let mut config = CcsConfig::nominal(1.0);
    config.max_step[Sensor::Depth] = f64::INFINITY;
    let ccs = Ccs::<f64>::new(config, t).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    run(&ccs, &mut plant, &mut st, 200.0, |_, _, _| {});
    plant.depth = 21.0;
    let (a, tel) = ccs.step(&mut st, &plant.sensors(false));
    assert_eq!(tel.mode, CcsMode::Abort(Breach::MaxDepth));
    assert_eq!(a.ballast_kg, 0.0, "tank emptied: positive buoyancy");
    // It surfaces.
    run(&ccs, &mut plant, &mut st, 600.0, |_, _, _| {});
    assert!(plant.depth < 1.0, "depth {}", plant.depth);

    // Region: a small box around the launch point; the first leg leaves it.
    let mut t = mission();
    for (n, e) in [
        (-200.0, -200.0),
        (-200.0, 500.0),
        (200.0, 500.0),
        (200.0, -200.0),
    ] {
        t.safety.region.push(at(n, e)).unwrap();
    }
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), t).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    let mut breach = None;
    run(&ccs, &mut plant, &mut st, 600.0, |_, _, tel| {
        if let (None, CcsMode::Abort(b)) = (breach, tel.mode) {
            breach = Some((b, tel.position));
        }
    });
    let (b, pos) = breach.unwrap();
    assert_eq!(b, Breach::Region);
    let (_, e) = ned_offset(&origin(), &pos, 0.0);
    assert!(e > 495.0 && e < 510.0, "left the region at {e} m east");

    // Battery and time limit.
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), mission()).unwrap();
    let mut st = ccs.init().unwrap();
    let mut frame = Plant::new().sensors::<f64>(false);
    frame.analog[Sensor::Battery] = Reading::ok(0.1);
    assert_eq!(
        ccs.step(&mut st, &frame).1.mode,
        CcsMode::Abort(Breach::Battery)
    );
    let mut t = mission();
    t.safety.time_limit_s = 10.0;
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), t).unwrap();
    let mut st = ccs.init().unwrap();
    let frame = Plant::new().sensors::<f64>(false);
    for _ in 0..10 {
        assert_eq!(ccs.step(&mut st, &frame).1.mode, CcsMode::PreDive);
    }
    assert_eq!(
        ccs.step(&mut st, &frame).1.mode,
        CcsMode::Abort(Breach::TimeLimit)
    );
}

#[test]
fn construction_refuses_bad_settings() {
    let mut c = CcsConfig::<f64>::nominal(1.0);
    c.dt_s = 2.0;
    assert_eq!(
        Ccs::new(c, mission()).unwrap_err(),
        CcsError::Config("depth.dt")
    );
    let c = CcsConfig::<f64>::nominal(0.0);
    assert_eq!(
        Ccs::new(c, mission()).unwrap_err(),
        CcsError::Config("dt_s")
    );
    let mut t = mission();
    t.waypoints = Default::default();
    assert!(matches!(
        Ccs::new(CcsConfig::<f64>::nominal(1.0), t),
        Err(CcsError::Mission(_))
    ));
}

#[test]
fn the_cycle_allocates_nothing() {
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), mission()).unwrap();
    let mut st = ccs.init().unwrap();
    let plant = Plant::new();
    let frames: Vec<SensorFrame<f64>> = (0..10).map(|_| plant.sensors(true)).collect();
    assert!(frames[0].fix.is_some(), "the fix path is measured too");
    let info = allocation_counter::measure(|| {
        for f in &frames {
            let (a, _) = ccs.step(&mut st, f);
            std::hint::black_box(a);
        }
    });
    assert_eq!(info.count_total, 0);
}

/// A PRBS on the third leg's elevator: added after the depth autopilot on that leg only
/// (the telemetry's `probe_elevator` is what was added, the fins carry it), off before the
/// dive, on the other legs, during the pop-up and after completion; the value follows the
/// leg's clock.
#[test]
fn a_probe_is_added_on_its_leg_only() {
    use ufss_flight::probe::{Channel, Probe, Signal};
    let probe = Probe {
        channel: Channel::Elevator,
        signal: Signal::Prbs {
            bit_s: 5.0,
            register: 7,
            seed: 1,
        },
        amplitude_rad: 2.0 * D2R,
    };
    let mut table = mission();
    let mut wps = ufss_flight::mission::FixedList::<Waypoint, 64>::new();
    for (i, w) in table.waypoints.as_slice().iter().enumerate() {
        let mut w = *w;
        if i == 2 {
            w.probe = Some(probe);
        }
        wps.push(w).unwrap();
    }
    table.waypoints = wps;
    let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), table).unwrap();
    let mut st = ccs.init().unwrap();
    let mut plant = Plant::new();
    let (mut on, mut popup_on_leg, mut leg_start) = (0, 0, None);
    run(&ccs, &mut plant, &mut st, 3000.0, |_, a, tel| {
        if tel.leg == 2 && leg_start.is_none() {
            leg_start = Some(tel.t_s);
        }
        let probing = tel.leg == 2 && tel.source == CommandSource::Waypoint;
        if tel.leg == 2 && tel.source == CommandSource::Popup {
            popup_on_leg += 1;
        }
        if probing {
            // The leg's clock runs from the capture of waypoint 1, through the pop-up it asked for.
            let t0: f64 = leg_start.unwrap_or(tel.t_s);
            let v: f64 = probe.value(tel.t_s - t0);
            // Limited only where the autopilot's command is within 2 deg of the fin limit.
            if (tel.elevator - tel.probe_elevator).abs() < 23.0 * D2R {
                assert!((tel.probe_elevator - v).abs() < 1e-12, "{} {v}", tel.t_s);
                on += 1;
            }
            let mean = 0.5 * (a.fins[2] + a.fins[3]);
            assert!(
                (mean - tel.elevator).abs() < 1e-9,
                "the fins carry the probe"
            );
        } else {
            assert_eq!(tel.probe_elevator, 0.0, "t = {} {:?}", tel.t_s, tel.source);
        }
        assert_eq!(tel.probe_rudder, 0.0);
    });
    assert!(on > 100, "{on} probing cycles");
    assert!(
        popup_on_leg > 10,
        "{popup_on_leg} pop-up cycles on the probed leg"
    );
}
