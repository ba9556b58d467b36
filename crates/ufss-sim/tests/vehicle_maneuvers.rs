//! Manoeuvres: REMUS 100 against Fossen's PythonVehicleSimulator, UFSS key numbers.
use ufss_sim::vehicle::maneuvers::{run, steady_speed_at_rpm, Kind, Spec};
use ufss_sim::vehicle::*;

use ufss_flight::units::{FT, KN};

fn spec(kind: Kind, speed: f64, depth: f64, amp_deg: f64, rpm: Option<f64>) -> Spec {
    Spec {
        kind,
        speed,
        depth,
        amplitude: amp_deg.to_radians(),
        rpm,
        duration: None,
        step: 0.1,
        depth_hold: true,
    }
}

fn number(o: &maneuvers::Outcome, name: &str) -> f64 {
    o.numbers
        .iter()
        .find(|n| n.0 == name)
        .unwrap_or_else(|| panic!("no {name} in {:?}", o.numbers))
        .1
}

#[test]
fn remus100_turning_circle_matches_python_vehicle_simulator() {
    // PythonVehicleSimulator remus100.py (commit c717e07), 15 deg rudder, stern planes 0,
    // 1525 rpm, Euler 0.02 s, 300 s: steady diameter 36.92 m, yaw rate 0.13556 rad/s,
    // speed 2.5067 m/s.
    let d = Dynamics::new(load_vehicle("remus100").unwrap(), Ocean::uniform(1026.0)).unwrap();
    let mut s = spec(Kind::TurningCircle, 2.5536, 10.0, 15.0, Some(1525.0));
    s.depth_hold = false;
    s.duration = Some(300.0);
    s.step = 0.02;
    let o = run(d, &s).unwrap();
    let dia = number(&o, "turning_diameter");
    assert!((dia - 36.92).abs() < 0.2, "diameter {dia}");
    assert!((number(&o, "steady_yaw_rate") - 0.13556f64.to_degrees()).abs() < 0.05);
    assert!((number(&o, "steady_speed") - 2.5067).abs() < 0.005);
}

#[test]
fn ufss_design_speed_and_rpm() {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    assert!(
        (150.0..175.0).contains(&tr.inputs.rpm),
        "rpm for 5 kn {}",
        tr.inputs.rpm
    );
    // Full command (200 rpm) is power limited by the 1/2 hp motor and gives more than 5 kn.
    let (u, n) = steady_speed_at_rpm(&d, 200.0, 100.0 * FT, 5.0 * KN).unwrap();
    assert!(
        u > 5.0 * KN && u < 7.0 * KN,
        "speed at full power {} kn",
        u / KN
    );
    assert!(n < 200.0, "power limit should bind: {n} rpm");
}

#[test]
fn ufss_speed_run_holds_depth_and_reaches_level_flight_speed() {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let mut s = spec(Kind::SpeedRun, 5.0 * KN, 100.0 * FT, 0.0, Some(120.0));
    s.duration = Some(900.0);
    let o = run(d, &s).unwrap();
    assert!(number(&o, "depth_change").abs() < 1.0, "{:?}", o.numbers);
    let lf = number(&o, "level_flight_speed");
    assert!(
        (number(&o, "final_speed") - lf).abs() < 0.02 * lf,
        "{:?}",
        o.numbers
    );
}

#[test]
fn ufss_turning_circle_and_zigzag_numbers_are_sane() {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let o = run(
        d.clone(),
        &spec(Kind::TurningCircle, 5.0 * KN, 100.0 * FT, 25.0, None),
    )
    .unwrap();
    let dia = number(&o, "turning_diameter");
    assert!(dia > 3.0 * 6.096 && dia < 15.0 * 6.096, "diameter {dia} m");
    assert!(number(&o, "speed_loss") > 0.0);
    let z = run(d, &spec(Kind::Zigzag, 5.0 * KN, 100.0 * FT, 20.0, None)).unwrap();
    let o1 = number(&z, "first_overshoot");
    assert!(o1 > 0.0 && o1 < 20.0, "overshoot {o1}");
}

#[test]
fn npsauv_steady_speed_matches_healey_model_in_mss() {
    // MSS npsauv.m (Healey & Lienard 1993) run from u = 1.5 m/s at 20 m, fins 0, RK4 0.05 s,
    // 400 s: u = 1.2567 m/s at 1000 rpm, 1.8850 m/s at 1500 rpm.
    let d = Dynamics::new(load_vehicle("npsauv").unwrap(), Ocean::uniform(1000.0)).unwrap();
    for (rpm, want) in [(1000.0, 1.2567), (1500.0, 1.8850)] {
        let (u, _) = steady_speed_at_rpm(&d, rpm, 20.0, 1.5).unwrap();
        assert!((u - want).abs() < 0.005 * want, "{rpm} rpm: {u} m/s");
    }
    // Neutral in fresh water: level trim needs no pitch.
    let tr = trim_level(&d, 1.5, 20.0, 0.0).unwrap();
    assert!(tr.x[4].abs() < 1e-6 && tr.residual <= 1e-9);
}

#[test]
fn bad_arguments_are_refused_not_panicked_on() {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let base = spec(Kind::TurningCircle, 5.0 * KN, 100.0 * FT, 15.0, None);
    let cases: Vec<(Spec, &str)> = vec![
        (
            Spec {
                duration: Some(10.0),
                ..base.clone()
            },
            "duration",
        ),
        (
            Spec {
                duration: Some(f64::NAN),
                ..base.clone()
            },
            "duration",
        ),
        (
            Spec {
                kind: Kind::PitchStep,
                duration: Some(5.0),
                ..base.clone()
            },
            "duration",
        ),
        (
            Spec {
                amplitude: 90f64.to_radians(),
                ..base.clone()
            },
            "amplitude",
        ),
        (
            Spec {
                amplitude: f64::NAN,
                ..base.clone()
            },
            "amplitude",
        ),
        (
            Spec {
                rpm: Some(-100.0),
                ..base.clone()
            },
            "rpm",
        ),
        (
            Spec {
                rpm: Some(1e9),
                ..base.clone()
            },
            "rpm",
        ),
        (
            Spec {
                step: 0.0,
                ..base.clone()
            },
            "step",
        ),
        (
            Spec {
                speed: -1.0,
                ..base.clone()
            },
            "speed",
        ),
        (
            Spec {
                depth: f64::INFINITY,
                ..base.clone()
            },
            "depth",
        ),
    ];
    for (s, what) in cases {
        let e = run(d.clone(), &s).expect_err(what);
        assert!(e.starts_with(what), "{what}: {e}");
    }
    let short = Spec {
        kind: Kind::SpeedRun,
        rpm: Some(150.0),
        duration: Some(0.5),
        ..base
    };
    assert!(run(d, &short).is_ok());
}
