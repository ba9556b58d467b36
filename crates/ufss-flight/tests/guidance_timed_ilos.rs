//! Integral LOS and timed heading segments: the integral is frozen while a timed segment
//! commands the heading (found flying the 6-DOF vehicle in the loop, `ufss_sim::sil`: on the
//! survey's five-minute segment it wound up and carried the vehicle off line 3).

use ufss_flight::guidance::{step, CommandSource, GuidanceInput, GuidanceState};
use ufss_flight::mission::{MissionTable, SpeedCommand, TimedSegment, TrackMode, Waypoint};
use ufss_flight::nav::{offset_position, LatLon};

fn at(n: f64, e: f64) -> LatLon {
    offset_position(&LatLon::from_deg(36.0, -122.0), n, e, 0.0)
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
        })
        .unwrap();
    t.segments
        .push(TimedSegment {
            start_s: 10.0,
            end_s: 310.0,
            heading_rad: Some(90f64.to_radians()),
            depth_m: None,
        })
        .unwrap();
    // A depth-only segment does not override the heading: the integral keeps running.
    t.segments
        .push(TimedSegment {
            start_s: 400.0,
            end_s: 500.0,
            heading_rad: None,
            depth_m: Some(60.0),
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
