//! The fault set of issue 10 item 14 flown in the loop, from scenario text: non-finite depth
//! readings, a wild-point burst, a jammed elevator, and mid-mission changes of the vehicle
//! (a buoyancy change, scaled hydrodynamic terms). Each test checks that the truth does what
//! the fault says, against the same survey flown without it.
use std::path::Path;
use ufss_flight::ccs::{ActuatorFrame, Sensor};
use ufss_flight::units::{FT, LBF};
use ufss_sim::mission::scenario::parse_scenario;
use ufss_sim::mission::{load_mission, Mission};
use ufss_sim::sil::world::World;
use ufss_sim::sil::{run_mission, EventKind, SilOptions, SilRun};
use ufss_sim::vehicle::{load_vehicle, Perturbation, VehicleParams};

fn mission() -> Mission {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    load_mission(&root.join("missions/survey.toml")).unwrap()
}

fn options(scenario: &str) -> SilOptions {
    let sc = parse_scenario(scenario, Path::new("s.toml"), Some(&mission())).unwrap();
    let mut o = SilOptions::default();
    sc.apply(&mut o);
    o
}

fn fly_on(vehicle: &VehicleParams, scenario: &str) -> SilRun {
    let r = run_mission(&mission().table, vehicle, &options(scenario)).unwrap();
    for e in r.events.iter().filter(|e| e.kind != EventKind::FixAccepted) {
        println!("{:8.1} {:?} {}", e.t_s, e.kind, e.detail);
    }
    r
}

fn fly(scenario: &str) -> SilRun {
    fly_on(&load_vehicle("ufss").unwrap(), scenario)
}

/// Column `name` at the rows with `a <= t <= b`.
fn rows(r: &SilRun, name: &str, a: f64, b: f64) -> Vec<(f64, f64)> {
    let t = r.column("t").unwrap();
    t.into_iter()
        .zip(r.column(name).unwrap())
        .filter(|(t, _)| (a..=b).contains(t))
        .collect()
}

/// The rows' bits (NaN == NaN), for comparing runs.
fn bits(rows: &[[f64; ufss_sim::sil::NCOL]]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.iter().map(|v| v.to_bits()).collect())
        .collect()
}

fn events(r: &SilRun, kind: EventKind) -> Vec<(f64, i64, String)> {
    r.events
        .iter()
        .filter(|e| e.kind == kind)
        .map(|e| (e.t_s, e.index, e.detail.clone()))
        .collect()
}

fn completed(r: &SilRun) {
    let s = &r.summary;
    assert!(s.completed && s.surfaced && s.abort.is_none(), "{s:?}");
}

/// The broken converter's samples reach the CCS flagged valid with a NaN value (not as
/// dropouts), only inside the window; in flight the CCS screens every one (held last good
/// depth, logged), its depth error stays finite and the survey completes.
#[test]
fn nan_depth_readings_arrive_valid_and_the_ccs_holds_the_last_good_depth() {
    let text = "[[fault]]\nsensor = \"depth\"\nstart_s = 500\nend_s = 520\nkind = \"nan\"\n";
    let m = mission();
    let v = load_vehicle("ufss").unwrap();
    let mut o = options(&text.replace("500", "3").replace("520", "6"));
    o.sensors.analog.iter_mut().for_each(|a| a.noise_sd = 0.0);
    let mut w = World::new(&m.table, &v, &o, 10).unwrap();
    for k in 0..8 {
        let f = w.sense(k as f64);
        let d = f.analog[Sensor::Depth];
        if (3..6).contains(&k) {
            assert!(d.valid && d.value.is_nan(), "t = {k}: {d:?}");
        } else {
            assert!(d.valid && d.value.is_finite(), "t = {k}: {d:?}");
        }
        assert!(f.analog[Sensor::Pitch].value.is_finite());
        w.actuate(&ActuatorFrame::default()).unwrap();
    }

    let r = fly(text);
    completed(&r);
    let bit = i64::from(Sensor::Depth.bit());
    let screened = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::SensorScreened && e.index & bit != 0)
        .map(|e| e.t_s)
        .collect::<Vec<_>>();
    assert_eq!(screened, (500..520).map(f64::from).collect::<Vec<_>>());
    let e = rows(&r, "depth_error", 500.0, 519.0);
    assert!(
        e.iter().all(|(_, e)| e.is_finite() && e.abs() < 1.0),
        "{e:?}"
    );
    let start = events(&r, EventKind::FaultStarted);
    let end = events(&r, EventKind::FaultEnded);
    assert_eq!(start.len(), 1);
    assert_eq!((start[0].0, start[0].1), (500.0, bit));
    assert!(
        start[0].2.contains("depth nan, 500 s to 520 s"),
        "{start:?}"
    );
    assert_eq!(end[0].0, 520.0);
}

/// A burst of depth wild points (probability 0.5 per sample, 330 ft): about half the window's
/// samples are wild and the CCS's gate rejects them; the run replays bit for bit, and
/// before the window it is the run without the fault.
#[test]
fn a_wild_point_burst_is_seeded_screened_and_replays() {
    let text = "[[fault]]\nsensor = \"depth\"\nstart_s = 600\nend_s = 640\nkind = \"wild\"\n\
                wild_probability = 0.5\nwild_ft = 330\n";
    let r = fly(text);
    completed(&r);
    let bit = i64::from(Sensor::Depth.bit());
    let n = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::SensorScreened && e.index & bit != 0)
        .filter(|e| (600.0..640.0).contains(&e.t_s))
        .count();
    println!("{n} of 40 samples screened");
    assert!((8..=32).contains(&n), "{n}");
    let dev = rows(&r, "depth", 600.0, 700.0)
        .iter()
        .map(|(_, d)| (d - 200.0 * FT).abs())
        .fold(0.0, f64::max);
    assert!(dev < 1.0, "{dev} m");
    assert_eq!(bits(&fly(text).rows), bits(&r.rows));
    let calm = fly("");
    let before = r.rows.iter().take_while(|row| row[0] < 600.0).count();
    assert_eq!(bits(&r.rows[..before]), bits(&calm.rows[..before]));
    assert_ne!(
        bits(&r.rows[..before + 60]),
        bits(&calm.rows[..before + 60])
    );
}

/// The port elevator jammed at 5 deg over 800..1000 s: its true angle is 5 deg from the first
/// step of the window to its end whatever the CCS commands (it keeps commanding), the
/// starboard elevator keeps following; then it is free again. Jammed `at = "current"`, it
/// stays where it was when the window opened. An angle beyond the vehicle's fin limit is
/// refused before the run, naming the file, line and key.
#[test]
fn a_stuck_elevator_holds_its_angle_while_the_ccs_keeps_commanding() {
    let text = "[[fault]]\nactuator = \"port_elevator\"\nstart_s = 800\nend_s = 1000\n\
                kind = \"stuck\"\nat_deg = 5\n";
    let r = fly(text);
    let port = rows(&r, "port_elevator", 801.0, 1000.0);
    assert!(
        port.iter()
            .all(|(_, a)| (a - 5f64.to_radians()).abs() < 1e-12),
        "{port:?}"
    );
    assert_ne!(
        rows(&r, "port_elevator", 800.0, 800.0)[0].1,
        5f64.to_radians()
    );
    let starboard = rows(&r, "starboard_elevator", 801.0, 1000.0);
    let spread = starboard
        .iter()
        .map(|(_, a)| a.to_degrees())
        .fold(f64::NAN, f64::max)
        - starboard
            .iter()
            .map(|(_, a)| a.to_degrees())
            .fold(f64::NAN, f64::min);
    assert!(
        spread > 0.5,
        "the starboard elevator stayed put: {spread} deg"
    );
    let cmd = rows(&r, "elevator_cmd", 801.0, 1000.0);
    assert!(cmd
        .iter()
        .any(|(_, c)| (c - 5f64.to_radians()).abs() > 1e-3));
    let after = rows(&r, "port_elevator", 1005.0, 1100.0);
    assert!(after
        .iter()
        .any(|(_, a)| (a - 5f64.to_radians()).abs() > 1e-3));
    let start = events(&r, EventKind::FaultStarted);
    assert_eq!((start[0].0, start[0].1), (800.0, 1 << 2));
    assert!(
        start[0].2.contains("port_elevator stuck at 5.00 deg"),
        "{start:?}"
    );
    assert!(events(&r, EventKind::FaultEnded)[0]
        .2
        .contains("port_elevator free"));

    let r = fly(&text
        .replace("at_deg = 5", "at = \"current\"")
        .replace("port_elevator", "elevators"));
    let before = rows(&r, "port_elevator", 800.0, 800.0)[0].1;
    let held = rows(&r, "port_elevator", 801.0, 1000.0);
    println!("jammed at {:.3} deg", before.to_degrees());
    // Held where the last step before the window left it (the row at 800 s is that state).
    assert!(
        held.iter().all(|(_, a)| (a - before).abs() < 1e-12),
        "{held:?}"
    );
    let sb = rows(&r, "starboard_elevator", 801.0, 1000.0);
    assert!(sb.windows(2).all(|w| w[0].1 == w[1].1));

    let o = options(&text.replace("at_deg = 5", "at_deg = 30"));
    let e = run_mission(&mission().table, &load_vehicle("ufss").unwrap(), &o)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("s.toml:6: fault[1].at_deg: 30 deg is beyond the port_elevator's deflection limit, 25 deg"),
        "{e}"
    );
}

/// A buoyancy change at 1200 s: the true net buoyancy drops by the change's 2 lbf at once (the
/// run is the unchanged one up to it). A hydrodynamic change at 1500 s (pitch damping 0.6,
/// elevator effectiveness 1.5) keeps the state and the buoyancy change: the dynamics differ
/// from the next step on. Both are events, the second with both terms in force. A change is
/// relative to the starting vehicle, which may itself be perturbed.
#[test]
fn mid_mission_changes_act_at_their_time_and_keep_the_state() {
    let text = "[[change]]\nt_s = 1200\nbuoyancy_lbf = -2\n\
                [[change]]\nt_s = 1500\nperturb = { \"damping.linear[4]\" = 0.6, \
                \"elevators.deflection_effectiveness\" = 1.5 }\n";
    let calm = fly("");
    let r = fly(text);
    completed(&r);
    let upto = r.rows.iter().take_while(|row| row[0] <= 1200.0).count();
    assert_eq!(bits(&r.rows[..upto]), bits(&calm.rows[..upto]));
    let nb = |r: &SilRun| rows(r, "net_buoyancy", 1201.0, 1201.0)[0].1;
    let drop = nb(&r) - nb(&calm);
    println!(
        "net buoyancy change after 1 s: {drop:.4} N (-2 lbf = {:.4} N)",
        -2.0 * LBF
    );
    assert!((drop + 2.0 * LBF).abs() < 0.02 * 2.0 * LBF, "{drop}");

    // Only the buoyancy change: the two runs agree to 1500 s and differ after.
    let only = fly(&text[..text.find("[[change]]\nt_s = 1500").unwrap()]);
    let upto = r.rows.iter().take_while(|row| row[0] <= 1500.0).count();
    assert_eq!(bits(&r.rows[..upto]), bits(&only.rows[..upto]));
    let q = |r: &SilRun| rows(r, "pitch", 1502.0, 1502.0)[0].1;
    assert_ne!(q(&r), q(&only));
    let ch = events(&r, EventKind::VehicleChanged);
    assert_eq!(ch.len(), 2);
    assert_eq!((ch[0].0, ch[0].1, ch[1].0, ch[1].1), (1200.0, 1, 1500.0, 2));
    assert!(
        ch[1].2.contains(
            "in force: damping.linear[4]=0.6,elevators.deflection_effectiveness=1.5,buoyancy="
        ),
        "{ch:?}"
    );

    // On a vehicle already 2 lbf light, the same change brings it back to the nominal
    // buoyancy: the change adds to the starting vehicle's.
    let v = load_vehicle("ufss").unwrap();
    let light = Perturbation::new(&[("buoyancy", 2.0 * LBF)])
        .unwrap()
        .apply(&v)
        .unwrap();
    let r = fly_on(&light, "[[change]]\nt_s = 1200\nbuoyancy_lbf = -2\n");
    let d = nb(&r) - nb(&calm);
    assert!(d.abs() < 0.02 * 2.0 * LBF, "{d}");
}

/// A change the vehicle model refuses (the hull's cross-flow drag coefficient scaled past the
/// vehicle file's range) is refused before the run starts, naming the change.
#[test]
fn a_change_the_model_refuses_is_refused_before_the_run() {
    let o = options("[[change]]\nt_s = 10\nperturb = { \"hull.crossflow_cd\" = 50 }\n");
    let e = run_mission(&mission().table, &load_vehicle("ufss").unwrap(), &o)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("s.toml:2: change[1].t_s: ") && e.contains("hull.crossflow_cd"),
        "{e}"
    );
}
