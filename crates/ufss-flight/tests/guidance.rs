//! Guidance geometry (capture, pass, cross-track sign, LOS), track following in a current,
//! timed segments, pop-ups, open-loop commands, and the table's own validation.

use ufss_flight::guidance::{
    leg_geometry, step, CommandSource, GuidanceInput, GuidanceState, LegEvent, PopupPhase,
};
use ufss_flight::mission::{
    inside_region, MissionError, MissionTable, SpeedCommand, TimedSegment, TimedSetpoint,
    TrackMode, Waypoint,
};
use ufss_flight::nav::{ned_offset, offset_position, LatLon};

const D2R: f64 = std::f64::consts::PI / 180.0;

fn origin() -> LatLon {
    LatLon::from_deg(36.0, -122.0)
}

/// A point `n`, `e` metres from the origin.
fn at(n: f64, e: f64) -> LatLon {
    offset_position(&origin(), n, e, 0.0)
}

fn wp(n: f64, e: f64, depth_m: f64) -> Waypoint {
    Waypoint {
        position: at(n, e),
        depth_m,
        speed: None,
        capture_radius_m: 20.0,
        popup: false,
        probe: None,
    }
}

fn table(waypoints: &[Waypoint]) -> MissionTable {
    let mut t = MissionTable::default();
    t.launch.position = origin();
    t.launch.dive_at_s = 0.0;
    t.launch.speed = SpeedCommand::Rpm(160.0);
    t.safety.max_depth_m = 300.0;
    t.safety.time_limit_s = 86_400.0;
    t.popup.depth_m = 1.0;
    t.popup.timeout_s = 600.0;
    for w in waypoints {
        t.waypoints.push(*w).unwrap();
    }
    t
}

fn input(t_s: f64, position: LatLon) -> GuidanceInput {
    GuidanceInput {
        t_s,
        dt_s: 1.0,
        position,
        depth_m: 30.0,
        heading_rad: 0.0,
        speed_mps: 2.5,
        current: [0.0, 0.0],
        fix_accepted: false,
    }
}

#[test]
fn cross_track_sign_along_track_and_bearing() {
    // Leg due east 2 km; the vehicle 100 m north of its middle is to port (left): e < 0.
    let (a, b) = (at(0.0, 0.0), at(0.0, 2000.0));
    let g = leg_geometry(&a, &b, &at(100.0, 1000.0));
    assert!((g.track_rad - 90.0 * D2R).abs() < 1e-4);
    assert!((g.cross_m + 100.0).abs() < 0.01, "{g:?}");
    assert!((g.along_m - 1000.0).abs() < 0.05, "{g:?}");
    assert!((g.length_m - 2000.0).abs() < 0.05);
    assert!((g.distance_m - 1000.0f64.hypot(100.0)).abs() < 0.05);
    // South of the track: to starboard, e > 0. Bearing to b is north of east... south of it.
    let g = leg_geometry(&a, &b, &at(-100.0, 1000.0));
    assert!((g.cross_m - 100.0).abs() < 0.05);
    assert!((g.bearing_rad - (90.0 * D2R - (100.0f64 / 1000.0).atan())).abs() < 1e-4);
    // Leg due north: a vehicle to the east is to starboard.
    let g = leg_geometry(&a, &at(2000.0, 0.0), &at(500.0, 50.0));
    assert!((g.cross_m - 50.0).abs() < 0.01 && g.track_rad.abs() < 1e-6);
}

#[test]
fn los_turns_back_toward_the_track() {
    let mut t = table(&[wp(0.0, 2000.0, 30.0)]);
    t.track = TrackMode::Los { lookahead_m: 200.0 };
    let mut st = GuidanceState::new(&t);
    // 100 m to starboard of an eastbound track: steer 90 - atan(100/200) = 63.4 deg.
    let out = step(&t, &mut st, &input(10.0, at(-100.0, 500.0)));
    let expect = 90.0 - (0.5f64).atan().to_degrees();
    assert!(
        (out.heading_rad / D2R - expect).abs() < 0.01,
        "{}",
        out.heading_rad / D2R
    );
    // The paper's steer-to-waypoint aims at the waypoint instead.
    let t2 = table(&[wp(0.0, 2000.0, 30.0)]);
    let mut st2 = GuidanceState::new(&t2);
    let out = step(&t2, &mut st2, &input(10.0, at(-100.0, 500.0)));
    let expect = 90.0 - (100.0f64 / 1500.0).atan().to_degrees();
    assert!((out.heading_rad / D2R - expect).abs() < 0.05);
    assert_eq!(out.source, CommandSource::Waypoint);
    assert!((out.depth_m - 30.0).abs() < 1e-12);
}

#[test]
fn capture_and_pass_advance_the_leg_and_the_depth() {
    let t = table(&[
        wp(0.0, 1000.0, 30.0),
        wp(1000.0, 1000.0, 60.0),
        wp(1000.0, 0.0, 90.0),
    ]);
    let mut st = GuidanceState::new(&t);
    let out = step(&t, &mut st, &input(1.0, at(0.0, 500.0)));
    assert_eq!((out.leg, out.event), (0, LegEvent::None));
    // Within the 20 m radius: captured; the next leg's depth is commanded at once.
    let out = step(&t, &mut st, &input(2.0, at(5.0, 990.0)));
    assert_eq!(out.event, LegEvent::Captured(0));
    assert_eq!(out.leg, 1);
    assert!((out.depth_m - 60.0).abs() < 1e-12);
    assert!(out.heading_rad.abs() < 2.0 * D2R || (out.heading_rad - 360.0 * D2R).abs() < 2.0 * D2R);
    // Passing waypoint 2 off to the side (40 m east, beyond the radius): passed.
    let out = step(&t, &mut st, &input(3.0, at(1001.0, 1040.0)));
    assert_eq!(out.event, LegEvent::Passed(1));
    assert_eq!(out.leg, 2);
    assert!((out.depth_m - 90.0).abs() < 1e-12);
    // The last waypoint: complete, surfacing.
    let out = step(&t, &mut st, &input(4.0, at(1000.0, 10.0)));
    assert_eq!(out.event, LegEvent::Captured(2));
    assert!(out.complete && out.source == CommandSource::Complete && out.depth_m == 0.0);
    // Propeller stopped once at the surface.
    assert_eq!(out.speed, SpeedCommand::Rpm(160.0));
    let mut inp = input(5.0, at(1000.0, 10.0));
    inp.depth_m = 0.2;
    assert_eq!(step(&t, &mut st, &inp).speed, SpeedCommand::Rpm(0.0));
}

/// A kinematic vehicle: heading follows the command with a first-order lag (10 s), speed 2.5
/// m/s through the water, in a current; positions propagated on the ellipsoid.
fn run_track(mode: TrackMode, feedforward: bool, current: [f64; 2], seconds: usize) -> Vec<f64> {
    let mut t = table(&[wp(0.0, 6000.0, 30.0)]);
    t.waypoints.as_slice(); // one long leg east
    t.track = mode;
    t.current_feedforward = feedforward;
    let mut st = GuidanceState::new(&t);
    let (mut pos, mut psi) = (origin(), 90.0 * D2R);
    let mut cross = vec![];
    for k in 0..seconds {
        let mut inp = input(k as f64, pos);
        inp.heading_rad = psi;
        inp.current = current;
        let out = step(&t, &mut st, &inp);
        cross.push(out.geometry.cross_m);
        let err = ufss_flight::autopilot::wrap_pi(out.heading_rad - psi);
        psi += err / 10.0;
        let (vn, ve) = (2.5 * psi.cos() + current[0], 2.5 * psi.sin() + current[1]);
        pos = offset_position(&pos, vn, ve, 0.0);
    }
    cross
}

#[test]
fn integral_los_removes_the_cross_track_error_of_a_current() {
    let current = [0.3, 0.0]; // 0.3 m/s setting north across an eastbound track
    let los = run_track(TrackMode::Los { lookahead_m: 100.0 }, false, current, 2000);
    let ilos = run_track(
        TrackMode::IntegralLos {
            lookahead_m: 100.0,
            sigma: 0.5,
        },
        false,
        current,
        2000,
    );
    let ff = run_track(TrackMode::Los { lookahead_m: 100.0 }, true, current, 2000);
    let los_end = *los.last().unwrap();
    // Plain LOS settles to port of the track (pushed north): e = -Delta tan(crab) ~ -12 m.
    assert!(los_end < -8.0, "LOS steady cross-track {los_end}");
    assert!(
        ilos.last().unwrap().abs() < 1.0,
        "ILOS {}",
        ilos.last().unwrap()
    );
    assert!(
        ff.last().unwrap().abs() < 1.0,
        "feed-forward {}",
        ff.last().unwrap()
    );
}

#[test]
fn timed_segments_override_and_time_only_missions_complete() {
    let mut t = table(&[wp(0.0, 5000.0, 30.0)]);
    t.segments
        .push(TimedSegment {
            start_s: 100.0,
            end_s: 200.0,
            heading_rad: Some(45.0 * D2R),
            depth_m: Some(80.0),
            probe: None,
        })
        .unwrap();
    let mut st = GuidanceState::new(&t);
    let out = step(&t, &mut st, &input(50.0, at(0.0, 100.0)));
    assert_eq!(out.source, CommandSource::Waypoint);
    let out = step(&t, &mut st, &input(150.0, at(0.0, 300.0)));
    assert_eq!(out.source, CommandSource::Timed);
    assert!((out.heading_rad - 45.0 * D2R).abs() < 1e-12 && out.depth_m == 80.0);
    let out = step(&t, &mut st, &input(200.0, at(100.0, 400.0)));
    assert_eq!(out.source, CommandSource::Waypoint);
    assert_eq!(out.depth_m, 30.0);

    // Timed only: hold between segments, complete after the last one.
    let mut t = table(&[]);
    for (a, b, h) in [(0.0, 100.0, 10.0), (150.0, 300.0, 200.0)] {
        t.segments
            .push(TimedSegment {
                start_s: a,
                end_s: b,
                heading_rad: Some(h * D2R),
                depth_m: Some(50.0),
                probe: None,
            })
            .unwrap();
    }
    t.validate().unwrap();
    let mut st = GuidanceState::new(&t);
    assert!((step(&t, &mut st, &input(10.0, origin())).heading_rad - 10.0 * D2R).abs() < 1e-12);
    let hold = step(&t, &mut st, &input(120.0, origin()));
    assert!((hold.heading_rad - 10.0 * D2R).abs() < 1e-12 && hold.depth_m == 50.0);
    assert!((step(&t, &mut st, &input(299.0, origin())).heading_rad - 200.0 * D2R).abs() < 1e-12);
    assert!(step(&t, &mut st, &input(300.0, origin())).complete);
}

#[test]
fn popups_on_schedule_and_at_waypoints_with_timeout() {
    let mut w = wp(0.0, 3000.0, 30.0);
    w.popup = true;
    let mut t = table(&[w, wp(0.0, 9000.0, 30.0)]);
    t.launch.dive_at_s = 10.0;
    t.popup.interval_s = Some(1000.0);
    let mut st = GuidanceState::new(&t);
    // Before the dive: surface, no pop-up, depth 0.
    let out = step(&t, &mut st, &input(5.0, origin()));
    assert!(!out.dive && out.source == CommandSource::Surface && out.depth_m == 0.0);
    let out = step(&t, &mut st, &input(10.0, origin()));
    assert!(out.dive && out.source == CommandSource::Waypoint);
    assert!(!step(&t, &mut st, &input(1009.0, at(0.0, 500.0))).popup_active);
    // 1000 s after the dive: pop up to 1 m.
    let out = step(&t, &mut st, &input(1010.0, at(0.0, 600.0)));
    assert!(out.popup_active && out.depth_m == 1.0 && out.source == CommandSource::Popup);
    // Held until a fix is accepted.
    assert!(step(&t, &mut st, &input(1200.0, at(0.0, 700.0))).popup_active);
    let mut inp = input(1300.0, at(0.0, 800.0));
    inp.fix_accepted = true;
    let out = step(&t, &mut st, &inp);
    assert!(!out.popup_active && out.depth_m == 30.0);
    assert_eq!(st.popup, PopupPhase::Idle);
    // Reaching the pop-up waypoint starts one at once; without a fix it times out (600 s).
    let out = step(&t, &mut st, &input(1400.0, at(0.0, 2990.0)));
    assert_eq!(out.event, LegEvent::Captured(0));
    assert!(out.popup_active);
    assert!(step(&t, &mut st, &input(1999.0, at(0.0, 3500.0))).popup_active);
    let out = step(&t, &mut st, &input(2000.0, at(0.0, 3600.0)));
    assert!(!out.popup_active);
    assert_eq!((st.popups, st.popup_timeouts), (2, 1));
}

#[test]
fn speed_trim_and_ballast_commands_pass_through_in_order() {
    let mut w1 = wp(0.0, 1000.0, 30.0);
    w1.speed = Some(SpeedCommand::Knots(4.0));
    let mut w2 = wp(0.0, 2000.0, 30.0);
    w2.speed = Some(SpeedCommand::Rpm(120.0));
    let mut t = table(&[w1, w2]);
    t.launch.trim_m = 0.01;
    t.launch.ballast_kg = 5.0;
    for (ts, sp, tr, ba) in [
        (100.0, Some(SpeedCommand::Rpm(180.0)), None, Some(8.0)),
        (200.0, None, Some(-0.02), None),
    ] {
        t.setpoints
            .push(TimedSetpoint {
                t_s: ts,
                speed: sp,
                trim_m: tr,
                ballast_kg: ba,
            })
            .unwrap();
    }
    t.validate().unwrap();
    let mut st = GuidanceState::new(&t);
    let out = step(&t, &mut st, &input(0.0, origin()));
    assert_eq!(out.speed, SpeedCommand::Knots(4.0), "the first leg's speed");
    assert_eq!((out.trim_m, out.ballast_kg), (0.01, 5.0));
    let out = step(&t, &mut st, &input(100.0, at(0.0, 200.0)));
    assert_eq!((out.speed, out.ballast_kg), (SpeedCommand::Rpm(180.0), 8.0));
    let out = step(&t, &mut st, &input(250.0, at(0.0, 400.0)));
    assert_eq!((out.speed, out.trim_m), (SpeedCommand::Rpm(180.0), -0.02));
    // The next leg's own speed replaces it when the leg starts.
    let out = step(&t, &mut st, &input(300.0, at(0.0, 995.0)));
    assert_eq!(out.speed, SpeedCommand::Rpm(120.0));
}

#[test]
fn table_validation_refuses_bad_values() {
    let good = table(&[wp(0.0, 1000.0, 30.0)]);
    good.validate().unwrap();
    assert_eq!(table(&[]).validate(), Err(MissionError::Empty));
    let mut t = good;
    t.waypoints = Default::default();
    let mut w = wp(0.0, 1000.0, 301.0);
    t.waypoints.push(w).unwrap();
    assert!(matches!(
        t.validate(),
        Err(MissionError::Depth { index: 0, .. })
    ));
    let mut t = good;
    t.safety.max_depth_m = 500.0; // beyond 1500 ft = 457.2 m
    assert_eq!(t.validate(), Err(MissionError::Safety("max_depth")));
    w.depth_m = 30.0;
    w.capture_radius_m = 0.0;
    let mut t = good;
    t.waypoints.push(w).unwrap();
    assert_eq!(t.validate(), Err(MissionError::CaptureRadius(1)));
    let mut t = good;
    w.capture_radius_m = 10.0;
    w.speed = Some(SpeedCommand::Knots(-1.0));
    t.waypoints.push(w).unwrap();
    assert!(matches!(
        t.validate(),
        Err(MissionError::Speed { index: 1, .. })
    ));
    let mut t = good;
    w.speed = None;
    w.position = LatLon::from_deg(95.0, 0.0);
    t.waypoints.push(w).unwrap();
    assert_eq!(t.validate(), Err(MissionError::WaypointPosition(1)));
    let mut t = good;
    for (a, b) in [(100.0, 200.0), (150.0, 300.0)] {
        t.segments
            .push(TimedSegment {
                start_s: a,
                end_s: b,
                heading_rad: None,
                depth_m: None,
                probe: None,
            })
            .unwrap();
    }
    assert!(matches!(
        t.validate(),
        Err(MissionError::Order { index: 1, .. })
    ));
    // Capacity: the 65th waypoint is refused.
    let mut t = table(&[]);
    for _ in 0..64 {
        t.waypoints.push(wp(0.0, 1.0, 1.0)).unwrap();
    }
    assert!(t.waypoints.push(wp(0.0, 1.0, 1.0)).is_err());
}

#[test]
fn operating_region() {
    let square = [
        at(-1000.0, -1000.0),
        at(-1000.0, 1000.0),
        at(1000.0, 1000.0),
        at(1000.0, -1000.0),
    ];
    assert!(inside_region(&square, &at(0.0, 0.0)));
    assert!(inside_region(&square, &at(900.0, -900.0)));
    assert!(!inside_region(&square, &at(1100.0, 0.0)));
    assert!(!inside_region(&square, &at(0.0, -1100.0)));
    // Straddling 180 deg.
    let c = LatLon::from_deg(0.0, 179.999);
    let sq: Vec<LatLon> = [(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)]
        .iter()
        .map(|&(n, e)| offset_position(&c, n * 1000.0, e * 1000.0, 0.0))
        .collect();
    let inside = offset_position(&c, 0.0, 500.0, 0.0);
    assert!(inside.lon < 0.0, "east of 180");
    assert!(inside_region(&sq, &inside));
    let (_, e) = ned_offset(&c, &inside, 0.0);
    assert!((e - 500.0).abs() < 1e-6);
}

/// Found flying the 6-DOF vehicle in the loop (`ufss_sim::sil`): on the survey's five-minute
/// timed segment the integral wound up and carried the vehicle off line 3.
#[test]
fn the_ilos_integral_is_frozen_during_a_timed_heading_segment() {
    let mut t = MissionTable::default();
    t.launch.position = at(0.0, 0.0);
    t.launch.dive_at_s = 0.0;
    t.launch.speed = SpeedCommand::Rpm(160.0);
    t.safety.max_depth_m = 300.0;
    t.safety.time_limit_s = 86_400.0;
    t.popup.depth_m = 1.0;
    t.popup.timeout_s = 600.0;
    t.track = TrackMode::IntegralLos {
        lookahead_m: 180.0,
        sigma: 0.5,
    };
    t.waypoints
        .push(Waypoint {
            position: at(0.0, 5000.0),
            depth_m: 30.0,
            speed: None,
            capture_radius_m: 20.0,
            popup: false,
            probe: None,
        })
        .unwrap();
    t.segments
        .push(TimedSegment {
            start_s: 10.0,
            end_s: 310.0,
            heading_rad: Some(90f64.to_radians()),
            depth_m: None,
            probe: None,
        })
        .unwrap();
    // A depth-only segment does not override the heading: the integral keeps running.
    t.segments
        .push(TimedSegment {
            start_s: 400.0,
            end_s: 500.0,
            heading_rad: None,
            depth_m: Some(60.0),
            probe: None,
        })
        .unwrap();
    t.validate().unwrap();
    let mut st = GuidanceState::new(&t);
    // 40 m off the line (north of an eastbound leg).
    let p = at(40.0, 1000.0);
    for k in 0..10 {
        step(&t, &mut st, &input(k as f64, p));
    }
    let before = st.ilos_integral;
    assert!(before != 0.0);
    for k in 10..310 {
        let out = step(&t, &mut st, &input(k as f64, p));
        assert_eq!(out.source, CommandSource::Timed);
    }
    assert_eq!(st.ilos_integral, before);
    step(&t, &mut st, &input(310.0, p));
    assert!(st.ilos_integral != before);
    let mid = st.ilos_integral;
    step(&t, &mut st, &input(450.0, p));
    assert!(st.ilos_integral != mid);
}
