//! Mission files: the shipped example parses; every class of bad input is refused with the
//! file, the line, the key, what is wrong and what is allowed.

use std::path::{Path, PathBuf};
use ufss_flight::mission::{SpeedCommand, TrackMode};
use ufss_sim::mission::{load_mission, parse_mission, MissionFileError};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const GOOD: &str = r#"
name = "t"
[launch]
lat_deg = 36.7
lon_deg = -122.05
dive_at_s = 60
speed_rpm = 161
[safety]
max_depth_ft = 500
time_limit_s = 3600
min_battery_percent = 30
on_breach = "abort"
[[waypoint]]
lat_deg = 36.71
lon_deg = -122.04
depth_ft = 200
speed_kn = 5
capture_radius_ft = 100
[[timed]]
start_s = 100
end_s = 200
heading_deg = 90
[[command]]
t_s = 50
ballast_lb = 10
"#;

fn err(text: &str) -> MissionFileError {
    parse_mission(text, Path::new("m.toml")).unwrap_err()
}

fn with(old: &str, new: &str) -> String {
    assert!(GOOD.contains(old), "{old}");
    GOOD.replacen(old, new, 1)
}

/// The message for a one-line change of GOOD, which must name the line of the change.
fn refused(old: &str, new: &str) -> String {
    let text = with(old, new);
    let e = err(&text);
    let msg = e.to_string();
    assert!(msg.starts_with("m.toml:"), "{msg}");
    let line = text[..text.find(new).unwrap()].lines().count() + usize::from(new.starts_with('\n'));
    let line = line.max(1);
    assert!(
        e.problems
            .iter()
            .any(|p| p.line.is_some_and(|l| l.abs_diff(line) <= 1)),
        "expected line {line}: {msg}"
    );
    msg
}

#[test]
fn the_example_survey_parses() {
    let m = load_mission(&root().join("missions/survey.toml")).unwrap();
    let t = &m.table;
    assert_eq!(m.name, "survey");
    assert_eq!(t.waypoints.len(), 7);
    assert_eq!(m.waypoint_names[6], "recovery");
    assert_eq!(t.segments.len(), 1);
    assert_eq!(t.setpoints.len(), 3);
    assert!(matches!(t.track, TrackMode::IntegralLos { .. }));
    assert_eq!(t.launch.speed, SpeedCommand::Rpm(161.0));
    assert!((t.safety.max_depth_m - 500.0 * 0.3048).abs() < 1e-9);
    assert!((t.waypoints.get(0).unwrap().depth_m - 200.0 * 0.3048).abs() < 1e-9);
    assert!((t.segments.get(0).unwrap().end_s - 2900.0).abs() < 1e-9);
    assert_eq!(t.safety.region.len(), 4);
    assert!(t.waypoints.get(1).unwrap().popup);
    t.validate().unwrap();
    let s = m.summary();
    assert!(
        s.track_length_m > 6000.0 && s.track_length_m < 9000.0,
        "{}",
        s.track_length_m
    );
    assert_eq!(s.popup_waypoints, 2);
}

#[test]
fn good_text_parses() {
    parse_mission(GOOD, Path::new("m.toml")).unwrap();
}

#[test]
fn out_of_range_values_are_refused_with_line_and_allowed_range() {
    let m = refused("lat_deg = 36.71", "lat_deg = 95.0");
    assert!(
        m.contains("waypoint[1].lat_deg") && m.contains("-90..90"),
        "{m}"
    );
    let m = refused("lon_deg = -122.04", "lon_deg = -190.0");
    assert!(
        m.contains("waypoint[1].lon_deg") && m.contains("-180..180"),
        "{m}"
    );
    let m = refused("depth_ft = 200", "depth_ft = 1600");
    assert!(m.contains("0..1500 ft"), "{m}");
    let m = refused("depth_ft = 200", "depth_ft = 600");
    assert!(m.contains("max_depth_ft = 500"), "{m}");
    let m = refused("depth_ft = 200", "depth_ft = -5");
    assert!(m.contains("depth_ft"), "{m}");
    let m = refused("speed_kn = 5", "speed_kn = -1");
    assert!(
        m.contains("waypoint[1].speed_kn") && m.contains("0..10 kn"),
        "{m}"
    );
    let m = refused("speed_rpm = 161", "speed_rpm = -3");
    assert!(
        m.contains("launch.speed_rpm") && m.contains("0..200 rpm"),
        "{m}"
    );
    let m = refused("capture_radius_ft = 100", "capture_radius_ft = 0");
    assert!(m.contains("capture_radius_ft") && m.contains("> 0"), "{m}");
    let m = refused("max_depth_ft = 500", "max_depth_ft = 2000");
    assert!(m.contains("safety.max_depth_ft"), "{m}");
    let m = refused("on_breach = \"abort\"", "on_breach = \"continue\"");
    assert!(m.contains("allowed: \"abort\""), "{m}");
}

#[test]
fn order_and_emptiness() {
    let text = format!("{GOOD}\n[[timed]]\nstart_s = 150\nend_s = 300\ndepth_ft = 100\n");
    let m = err(&text).to_string();
    assert!(
        m.contains("timed[2].start_s") && m.contains("time order"),
        "{m}"
    );
    let text = format!("{GOOD}\n[[command]]\nt_s = 10\nspeed_rpm = 100\n");
    let m = err(&text).to_string();
    assert!(
        m.contains("command[2].t_s") && m.contains("time order"),
        "{m}"
    );
    let m = refused("end_s = 200", "end_s = 50");
    assert!(m.contains("end after it starts"), "{m}");
    let empty = GOOD[..GOOD.find("[[waypoint]]").unwrap()].to_string();
    let m = err(&empty).to_string();
    assert!(m.contains("the mission is empty"), "{m}");
}

#[test]
fn unknown_keys_wrong_types_and_syntax() {
    let m = refused("depth_ft = 200", "depth_m = 60");
    assert!(
        m.contains("unknown field `depth_m`") && m.contains("expected"),
        "{m}"
    );
    let m = refused("speed_kn = 5", "speed_kn = \"fast\"");
    assert!(m.contains("invalid type") || m.contains("expected"), "{m}");
    let m = refused("dive_at_s = 60", "dive_at_s = [60]");
    assert!(m.contains("dive_at_s") || m.contains("invalid type"), "{m}");
    let m = err("[launch\nlat_deg = 1").to_string();
    assert!(m.starts_with("m.toml:1"), "{m}");
    let m = err(&GOOD.replace("min_battery_percent = 30\n", "")).to_string();
    assert!(
        m.contains("safety.min_battery_percent: missing field"),
        "{m}"
    );
    let m = refused("speed_kn = 5", "speed_kn = \"fast\"");
    assert!(
        m.contains("waypoint[1].speed_kn: invalid type: string \"fast\", expected a number"),
        "{m}"
    );
}

#[test]
fn several_problems_are_all_reported() {
    let text = with("lat_deg = 36.71", "lat_deg = 95.0")
        .replace("capture_radius_ft = 100", "capture_radius_ft = -1");
    let e = err(&text);
    assert_eq!(e.problems.len(), 2, "{e}");
    assert_eq!(e.to_string().lines().count(), 2);
}

#[test]
fn region_is_checked() {
    let text = GOOD.replace(
        "on_breach = \"abort\"",
        "on_breach = \"abort\"\nregion = [[36.0, -123.0], [36.0, -122.0], [36.705, -122.0], [36.705, -123.0]]",
    );
    let m = err(&text).to_string();
    assert!(
        m.contains("waypoint[1]: this waypoint is outside safety.region"),
        "{m}"
    );
    let text = GOOD.replace(
        "on_breach = \"abort\"",
        "on_breach = \"abort\"\nregion = [[36.0, -123.0], [36.0, -122.0]]",
    );
    assert!(err(&text).to_string().contains("at least 3"));
}

#[test]
fn a_missing_file_is_an_error_not_a_panic() {
    let e = load_mission(Path::new("/nonexistent/m.toml")).unwrap_err();
    assert!(e.to_string().contains("cannot read the mission file"));
}

#[test]
fn too_many_waypoints() {
    let mut text = GOOD.to_string();
    for _ in 0..64 {
        text.push_str("\n[[waypoint]]\nlat_deg = 36.71\nlon_deg = -122.04\ndepth_ft = 200\ncapture_radius_ft = 100\n");
    }
    assert!(err(&text).to_string().contains("at most 64"));
}

#[test]
fn nan_and_infinity_are_refused_with_their_line() {
    for (old, new, key) in [
        ("lat_deg = 36.71", "lat_deg = nan", "waypoint[1].lat_deg"),
        ("depth_ft = 200", "depth_ft = inf", "waypoint[1].depth_ft"),
        (
            "capture_radius_ft = 100",
            "capture_radius_ft = +inf",
            "capture_radius_ft",
        ),
        ("end_s = 200", "end_s = nan", "timed[1].end_s"),
        ("t_s = 50", "t_s = -inf", "command[1].t_s"),
        (
            "time_limit_s = 3600",
            "time_limit_s = nan",
            "safety.time_limit_s",
        ),
    ] {
        let m = refused(old, new);
        assert!(m.contains(key) && m.contains("allowed"), "{m}");
        assert!(
            !m.contains("flight-side"),
            "caught before the flight check: {m}"
        );
    }
}

/// The `[ballast]` table (closed-loop ballast control, docs/ccs.md section 7): parsed into the
/// flight table in N; a bad value, a floor above the target, an unknown control or key is
/// refused with its line, the key, and what is allowed.
#[test]
fn the_ballast_table_is_parsed_and_checked() {
    use ufss_flight::mission::BallastMode;
    let lbf = 4.448_221_615_260_5;
    let ballast = |body: &str| format!("{GOOD}[ballast]\n{body}\n");
    let line = GOOD.lines().count() + 2;
    let m = parse_mission(
        &ballast("control = \"closed\"\nnet_buoyancy_lb = 10\nmin_net_buoyancy_lb = 4"),
        Path::new("m.toml"),
    )
    .unwrap();
    let b = m.table.ballast;
    assert_eq!(b.control, BallastMode::Closed);
    assert!((b.net_buoyancy_n.unwrap() - 10.0 * lbf).abs() < 1e-9);
    assert!((b.min_net_buoyancy_n.unwrap() - 4.0 * lbf).abs() < 1e-9);
    let m = parse_mission(&ballast("control = \"open\""), Path::new("m.toml")).unwrap();
    assert_eq!(m.table.ballast.control, BallastMode::Open);
    assert_eq!(m.table.ballast.net_buoyancy_n, None);
    // Without the table: as the CCS is configured (open loop nominally).
    let m = parse_mission(GOOD, Path::new("m.toml")).unwrap();
    assert_eq!(m.table.ballast.control, BallastMode::FromConfig);

    let m = err(&ballast("control = \"auto\"")).to_string();
    assert!(
        m.starts_with(&format!(
            "m.toml:{line}: ballast.control: \"auto\" is not a ballast control"
        )) && m.contains("\"open\"")
            && m.contains("\"closed\""),
        "{m}"
    );
    let m = err(&ballast("control = \"closed\"\nnet_buoyancy_lb = 80")).to_string();
    assert!(
        m.starts_with(&format!("m.toml:{}: ballast.net_buoyancy_lb: 80", line + 1))
            && m.contains("allowed 1..50 lb"),
        "{m}"
    );
    let m = err(&ballast("control = \"closed\"\nnet_buoyancy_lb = nan")).to_string();
    assert!(
        m.contains("ballast.net_buoyancy_lb") && m.contains("allowed"),
        "{m}"
    );
    let m = err(&ballast(
        "control = \"closed\"\nnet_buoyancy_lb = 5\nmin_net_buoyancy_lb = 6",
    ))
    .to_string();
    assert!(
        m.starts_with(&format!(
            "m.toml:{}: ballast.min_net_buoyancy_lb: the floor 6 lb",
            line + 2
        )) && m.contains("at most the target"),
        "{m}"
    );
    // The default floor (3 lb) is above a 2 lb target.
    let m = err(&ballast("control = \"closed\"\nnet_buoyancy_lb = 2")).to_string();
    assert!(m.contains("the floor 3 lb is above the target"), "{m}");
    let m = err(&ballast("control = \"closed\"\ntarget_lb = 8")).to_string();
    assert!(
        m.starts_with(&format!(
            "m.toml:{}: ballast.target_lb: unknown field `target_lb`",
            line + 1
        )) && m.contains("net_buoyancy_lb"),
        "{m}"
    );
    let m = err(&ballast("net_buoyancy_lb = 8")).to_string();
    assert!(
        m.contains("ballast") && m.contains("missing field `control`"),
        "{m}"
    );
    let m = err(&ballast("control = 1")).to_string();
    assert!(
        m.contains("ballast.control") && m.contains("invalid type"),
        "{m}"
    );
}

/// Probing signals on waypoint legs and timed segments: the shipped probe survey parses; a
/// good probe becomes the flight table's; every bad field is refused with its line and key.
#[test]
fn probes_are_parsed_and_checked() {
    use ufss_flight::probe::{Channel, Signal};
    let m = load_mission(&root().join("missions/survey_probe.toml")).unwrap();
    let p = m.table.waypoints.get(3).unwrap().probe.unwrap();
    assert_eq!(p.channel, Channel::Elevator);
    assert_eq!(
        p.signal,
        Signal::Prbs {
            bit_s: 5.0,
            register: 9,
            seed: 1
        }
    );
    assert!((p.amplitude_rad - 2f64.to_radians()).abs() < 1e-15);
    assert_eq!(
        m.table
            .waypoints
            .as_slice()
            .iter()
            .filter(|w| w.probe.is_some())
            .count(),
        1
    );
    let base = load_mission(&root().join("missions/survey.toml")).unwrap();
    assert!(base
        .table
        .waypoints
        .as_slice()
        .iter()
        .all(|w| w.probe.is_none()));
    let prbs =
        "probe = { channel = \"rudder\", signal = \"prbs\", amplitude_deg = 1.5, bit_s = 3 }";
    let t = parse_mission(
        &with(
            "capture_radius_ft = 100",
            &format!("capture_radius_ft = 100\n{prbs}"),
        ),
        Path::new("m.toml"),
    )
    .unwrap();
    let p = t.table.waypoints.get(0).unwrap().probe.unwrap();
    assert_eq!(p.channel, Channel::Rudder);
    assert_eq!(
        p.signal,
        Signal::Prbs {
            bit_s: 3.0,
            register: 9,
            seed: 1
        }
    );
    let sq =
        "probe = { channel = \"elevator\", signal = \"square\", amplitude_deg = 2, period_s = 60 }";
    let t = parse_mission(
        &with("heading_deg = 90", &format!("heading_deg = 90\n{sq}")),
        Path::new("m.toml"),
    )
    .unwrap();
    assert_eq!(
        t.table.segments.get(0).unwrap().probe.unwrap().signal,
        Signal::Square { period_s: 60.0 }
    );
    let bad = |probe: &str, want: &[&str]| {
        let text = with(
            "capture_radius_ft = 100",
            &format!("capture_radius_ft = 100\n{probe}"),
        );
        let line = text[..text.find("probe =").unwrap()].lines().count() + 1;
        let e = err(&text);
        assert!(
            e.problems.iter().all(|p| p.line == Some(line)),
            "line {line}: {e}"
        );
        let m = e.to_string();
        for w in want {
            assert!(m.contains(w), "{w:?} not in {m}");
        }
    };
    bad(
        "probe = { channel = \"aileron\", signal = \"prbs\", amplitude_deg = 2, bit_s = 5 }",
        &["waypoint[1].probe.channel", "\"rudder\""],
    );
    bad(
        "probe = { channel = \"elevator\", signal = \"sine\", amplitude_deg = 2, bit_s = 5 }",
        &["probe.signal", "\"prbs\""],
    );
    bad(
        "probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 12, bit_s = 5 }",
        &["probe.amplitude_deg", "<= 10 deg"],
    );
    bad(
        "probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 0, bit_s = 5 }",
        &["probe.amplitude_deg", "> 0"],
    );
    bad(
        "probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 2 }",
        &["probe.bit_s", "missing"],
    );
    bad(
        "probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 2, bit_s = -1 }",
        &["probe.bit_s", "<= 3600 s"],
    );
    bad("probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 2, bit_s = 5, register = 20 }", &["probe.register", "3..16"]);
    bad("probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 2, bit_s = 5, register = 4, seed = 16 }", &["probe.seed", "1..15"]);
    bad("probe = { channel = \"elevator\", signal = \"prbs\", amplitude_deg = 2, bit_s = 5, period_s = 3 }", &["probe.period_s", "does not apply"]);
    bad(
        "probe = { channel = \"elevator\", signal = \"square\", amplitude_deg = 2, bit_s = 5 }",
        &["probe.period_s", "missing", "probe.bit_s"],
    );
    bad("probe = { channel = \"elevator\", signal = \"square\", amplitude_deg = 2, period_s = 5, gain = 1 }", &["gain"]);
    bad("probe = { channel = \"elevator\", signal = \"square\", amplitude_deg = \"2\", period_s = 5 }", &["waypoint[1].probe", "expected a number"]);
}

/// GOOD with a `[controller]` table appended.
fn with_controller(table: &str) -> String {
    format!("{GOOD}[controller]\n{table}")
}

#[test]
fn the_controller_table_is_parsed_with_its_files_and_lines() {
    let m = parse_mission(&with_controller(""), Path::new("m.toml"));
    assert!(m.is_err(), "law is required");
    assert!(load_mission(&root().join("missions/survey.toml"))
        .unwrap()
        .controller
        .is_none());
    let text = with_controller(
        "law = \"adaptive\"\nmodel = \"ufss_depth_vehicle\"\ncontroller_file = \"c/x.toml\"\nschedule = \"sched\"\n",
    );
    let m = parse_mission(&text, Path::new("m.toml")).unwrap();
    let c = m.controller.unwrap();
    assert_eq!(c.law(), "adaptive");
    let law_line = text.lines().position(|l| l.starts_with("law")).unwrap() + 1;
    assert_eq!(c.line(), law_line);
    let got: Vec<_> = c
        .files()
        .iter()
        .map(|f| (f.key(), f.kind(), f.value(), f.line()))
        .collect();
    assert_eq!(
        got,
        vec![
            ("model", "models", "ufss_depth_vehicle", law_line + 1),
            ("controller_file", "controllers", "c/x.toml", law_line + 2),
            ("schedule", "schedule", "sched", law_line + 3),
        ]
    );
    let m = parse_mission(
        &with_controller("law = \"classical\"\n"),
        Path::new("m.toml"),
    )
    .unwrap();
    assert_eq!(m.controller.unwrap().law(), "classical");
}

#[test]
fn bad_controller_tables_are_refused_naming_line_and_key() {
    let case = |table: &str, key: &str, what: &str| {
        let text = with_controller(table);
        let e = parse_mission(&text, Path::new("m.toml")).unwrap_err();
        let msg = e.to_string();
        let p = e
            .problems
            .iter()
            .find(|p| p.key == key)
            .unwrap_or_else(|| panic!("{key}: {msg}"));
        let line = p.line.expect("a line");
        let expected = text
            .lines()
            .position(|l| l.starts_with(&key[11..]))
            .unwrap()
            + 1;
        assert_eq!(line, expected, "{msg}");
        assert!(msg.contains(what), "{what}: {msg}");
    };
    case(
        "law = \"pid\"\n",
        "controller.law",
        "\"pid\" is not a flight controller; allowed: \"classical\", \"lqg\", \"adaptive\", \"adaptive-online\"",
    );
    case(
        "law = \"classical\"\nmodel = \"ufss_depth\"\n",
        "controller.model",
        "law \"classical\" takes no model",
    );
    case(
        "law = \"adaptive\"\ndesign_model = \"m\"\n",
        "controller.design_model",
        "applies to law \"lqg\"",
    );
    case(
        "law = \"lqg\"\nschedule = \"s\"\n",
        "controller.schedule",
        "applies to law \"adaptive\"",
    );
    case(
        "law = \"adaptive-online\"\nschedule = \"s\"\n",
        "controller.schedule",
        "law \"adaptive-online\" takes no schedule",
    );
    case(
        "law = \"lqg\"\nmodel = \" \"\n",
        "controller.model",
        "empty",
    );
    // Unknown keys and wrong types: the TOML layer names the key and the line.
    let e = err(&with_controller("law = \"lqg\"\ngains = 3\n"));
    assert!(e.to_string().contains("gains"), "{e}");
    let e = err(&with_controller("law = 3\n"));
    assert!(e.to_string().contains("law"), "{e}");
    assert!(e.problems[0].line.is_some(), "{e}");
}
