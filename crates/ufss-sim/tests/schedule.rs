//! The ground schedule: designs at every grid point, certification of the interpolated gains
//! (and its finding a schedule too coarse to be safe), the versioned file's round trip and its
//! refusals, and controller-file errors naming the file and key.

use std::path::{Path, PathBuf};
use ufss_sim::ident::model_file::ModelSpec;
use ufss_sim::schedule::controller::{Controller, ReferenceSpec};
use ufss_sim::schedule::{certify, compute, format, nominal, CertifyOptions};

fn data(kind: &str, name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../python/ufss/data/{kind}/{name}.toml"))
}

fn depth() -> (ModelSpec, Controller) {
    (
        ModelSpec::from_file(&data("models", "ufss_depth")).unwrap(),
        Controller::from_file(&data("controllers", "ufss_depth")).unwrap(),
    )
}

#[test]
fn the_shipped_depth_schedule_is_computed_and_certified() {
    let (m, c) = depth();
    let s = compute(&m, &c).unwrap();
    assert_eq!(s.points(), 1000);
    assert_eq!(s.k.len(), 6000);
    assert_eq!(s.l.len(), 15000);
    let cert = certify(&s, &m, &CertifyOptions::default()).unwrap();
    assert_eq!(cert.cells.len(), 729);
    assert_eq!(cert.checks, 1000 + 729 * 9);
    assert!(cert.passed(), "{:?}", cert.cells[cert.worst_cell]);
    assert!(cert.grid_worst.0 < 0.995 && cert.grid_worst.0 > 0.5);
}

#[test]
fn a_too_coarse_schedule_fails_certification_and_names_the_cell() {
    let (m, _) = depth();
    // Two levels of B11 over a range where the gain must change by a factor of 20.
    let text = std::fs::read_to_string(data("controllers", "ufss_depth")).unwrap();
    let cut = text.find("[[schedule.axis]]").unwrap();
    let coarse = format!(
        "{}[[schedule.axis]]\nname = \"B11\"\nlevels = [0.1, 20.0]\n",
        &text[..cut]
    );
    let c = Controller::from_str_named(&coarse, "coarse.toml").unwrap();
    let s = compute(&m, &c).unwrap();
    let cert = certify(&s, &m, &CertifyOptions::default()).unwrap();
    assert!(!cert.passed());
    assert_eq!(cert.cells.len(), 1);
    assert!(cert.cells[cert.worst_cell].worst() > 0.995);
}

#[test]
fn the_schedule_file_round_trips_and_refuses_damage() {
    let (m, c) = depth();
    let s = compute(&m, &c).unwrap();
    let bytes = format::encode(&s);
    assert_eq!(format::decode(&bytes, "s.ufss").unwrap(), s);
    let msg = |b: &[u8]| format::decode(b, "s.ufss").unwrap_err().to_string();
    assert!(
        msg(&bytes[..100]).contains("truncated"),
        "{}",
        msg(&bytes[..100])
    );
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(msg(&bad).starts_with("s.ufss: magic:"));
    let mut bad = bytes.clone();
    bad[8] = 2;
    assert!(msg(&bad).contains("version: 2; this build reads version 1"));
    let mut bad = bytes.clone();
    let last = bad.len() - 20;
    bad[last] ^= 1;
    assert!(msg(&bad).contains("checksum"), "{}", msg(&bad));
    let mut bad = bytes.clone();
    bad.push(0);
    assert!(msg(&bad).contains("after the checksum"));
    // Levels that are not increasing: swap the first two levels of the first axis (and
    // recompute the checksum so the level check is what refuses).
    let mut s2 = s.clone();
    s2.axes[0].1.swap(0, 1);
    assert!(msg(&format::encode(&s2)).contains("axis[1].levels: not strictly increasing"));
}

#[test]
fn nominal_design_has_both_loops() {
    let (m, c) = depth();
    let d = nominal(&m, &c).unwrap();
    assert_eq!(d.k.len(), 6);
    assert_eq!(d.l.len(), 15);
    assert!(d.poles_c.iter().all(|p| p.0 < 0.0));
    assert!(d.regulator_poles.iter().all(|p| p.0.hypot(p.1) < 1.0));
}

fn ctl_err(text: &str) -> String {
    let (m, _) = depth();
    match Controller::from_str_named(text, "c.toml") {
        Err(e) => e.to_string(),
        Ok(c) => compute(&m, &c).unwrap_err().to_string(),
    }
}

const BASE: &str = "loop = \"depth\"\nperiod_s = 1.0\n[limits]\nelevator_max_deg = 25.0\n\
                    depth_max_ft = 25.0\n";

#[test]
fn controller_errors_name_the_file_and_key() {
    let axis = "[[schedule.axis]]\nname = \"A12\"\nfrom = -12.0\nto = -4.0\npoints = 3\n";
    let e = ctl_err(&format!("{BASE}bogus = 1\n{axis}"));
    assert!(e.starts_with("c.toml:") && e.contains("bogus"), "{e}");
    let e = ctl_err(&format!("{BASE}pitch_max_furlong = 3\n{axis}"));
    assert!(
        e.contains("c.toml:6: limits.pitch_max_furlong: unit \"furlong\""),
        "{e}"
    );
    let e = ctl_err(&format!("{BASE}speed_max_kn = 3\n{axis}"));
    assert!(
        e.contains("limits.speed_max_kn: not a state or input"),
        "{e}"
    );
    let e = ctl_err(&format!("{BASE}pitch_max_deg = -1\n{axis}"));
    assert!(e.contains("limits.pitch_max_deg: -1"), "{e}");
    let e = ctl_err(&format!(
        "{BASE}[[schedule.axis]]\nname = \"A12\"\nlevels = [1.0, 0.5]\n"
    ));
    assert!(
        e.contains("schedule.axis[1].levels: levels must be strictly increasing"),
        "{e}"
    );
    let e = ctl_err(&format!(
        "{BASE}[[schedule.axis]]\nname = \"A99\"\nlevels = [1.0, 2.0]\n"
    ));
    assert!(
        e.contains("schedule.axis[1].name: \"A99\" is not an entry"),
        "{e}"
    );
    let e = ctl_err(&format!(
        "loop = \"depth\"\nperiod_s = 1.0\n[limits]\ndepth_max_ft = 2.0\n{axis}"
    ));
    assert!(e.contains("no limit for the input elevator"), "{e}");
    let e = ctl_err(&format!(
        "{BASE}{}",
        axis.replace("A12", "B11")
            .replace("-12.0", "-1.0")
            .replace("-4.0", "1.0")
    ));
    assert!(e.contains("fails at grid point 1 (B11 = 0)"), "{e}");
    assert!(e.contains("not stabilizable"), "{e}");
    let e = ctl_err(&format!(
        "loop = \"heading\"\nperiod_s = 1.0\n[limits]\nelevator_max_deg = 1.0\n{axis}"
    ));
    assert!(
        e.contains("loop: the heading loop drives the input \"rudder\""),
        "{e}"
    );
    let e = ctl_err(&format!("integral_state = \"depth\"\n{BASE}{axis}"));
    assert!(e.contains("integral_time_s: required"), "{e}");
}

/// The on-line identifier's input delay in a controller file: read, optional, and refused by
/// name when negative, not finite or beyond 16 periods.
#[test]
fn the_controller_file_s_input_delay_is_read_and_checked() {
    let c = Controller::from_str_named(
        &format!("{BASE}[estimator]\ninput_delay_s = 0.2\n"),
        "c.toml",
    )
    .unwrap();
    assert_eq!(c.input_delay_s(), Some(0.2));
    assert_eq!(
        Controller::from_str_named(BASE, "c.toml")
            .unwrap()
            .input_delay_s(),
        None
    );
    for bad in ["-0.1", "17.0", "nan"] {
        let e = ctl_err(&format!("{BASE}[estimator]\ninput_delay_s = {bad}\n"));
        assert!(e.contains("estimator.input_delay_s"), "{bad}: {e}");
    }
}

/// A depth controller on `models/ufss_depth_vehicle.toml` with an integral of depth, before
/// its `[reference]`.
const DEPTH_LQG: &str = "loop = \"depth\"\nperiod_s = 1.0\nintegral_state = \"depth\"\n\
                         integral_time_s = 10.0\n[limits]\nelevator_max_deg = 25.0\n\
                         pitch_max_deg = 10.0\ndepth_max_ft = 25.0\n";

/// A heading controller on `models/ufss_heading.toml` with an integral of heading.
const HEADING_LQG: &str = "loop = \"heading\"\nperiod_s = 1.0\nintegral_state = \"heading\"\n\
                           integral_time_s = 20.0\n[limits]\nrudder_max_deg = 25.0\n\
                           heading_max_deg = 10.0\n";

fn model(name: &str) -> ModelSpec {
    ModelSpec::from_file(&data("models", name)).unwrap()
}

/// The `[reference]` that `base` followed by `[reference]` and `body` resolves to on the model
/// `model_name` (read, checked and resolved), or the error's text.
fn reference_of(
    base: &str,
    body: &str,
    model_name: &str,
) -> Result<Option<(ReferenceSpec, f64)>, String> {
    let text = format!("{base}[reference]\n{body}");
    let c = Controller::from_str_named(&text, "c.toml").map_err(|e| e.to_string())?;
    c.resolve(&model(model_name))
        .map(|r| r.reference)
        .map_err(|e| e.to_string())
}

/// `base` + `[reference]` + `body` is refused with one problem, on the line of `key` in
/// `[reference]` (its header when `key` is not written), naming `reference.<key>`, saying
/// each of `says`.
fn refused(base: &str, body: &str, model_name: &str, key: &str, says: &[&str]) {
    let e = match reference_of(base, body, model_name) {
        Err(e) => e,
        Ok(r) => panic!("{body:?} resolved to {r:?}"),
    };
    let header = base.lines().count() + 1;
    let line = body
        .lines()
        .position(|l| l.split('=').next().unwrap().trim() == key)
        .map_or(header, |i| header + 1 + i);
    let head = format!("c.toml:{line}: reference.{key}: ");
    assert!(!e.contains('\n'), "{body:?}: one problem expected:\n{e}");
    assert!(e.starts_with(&head), "{body:?}: {e}\n(expected {head:?})");
    for s in says {
        assert!(e.contains(s), "{body:?}: {e}\n(expected {s:?})");
    }
}

/// Every bad `[reference]` gives one error naming the file, the line, the key and what is
/// allowed (docs/phase2.md, "Controller files").
#[test]
fn a_bad_reference_is_refused_by_name() {
    let (d, h) = (DEPTH_LQG, HEADING_LQG);
    let depth = "ufss_depth_vehicle";
    let accel = "accel_time_s = 20\n";
    // Rates and angles: finite and over 0 (TOML's nan and inf included).
    for (v, shown) in [
        ("0", "0"),
        ("-1.5", "-1.5"),
        ("nan", "NaN"),
        ("inf", "inf"),
        ("-inf", "-inf"),
    ] {
        let rate = format!("{shown}; a reference rate must be finite and over 0");
        refused(
            d,
            &format!("rate_ft_s = {v}\n{accel}"),
            depth,
            "rate_ft_s",
            &[&rate],
        );
        let angle = format!("{shown}; a dive angle must be finite and over 0");
        refused(
            d,
            &format!("dive_angle_deg = {v}\n{accel}"),
            depth,
            "dive_angle_deg",
            &[&angle],
        );
    }
    let depth_keys = "allowed: rate_ft_s, rate_m_s, rate_kn, dive_angle_deg, dive_angle_rad";
    refused(
        d,
        &format!("rate = 1\n{accel}"),
        depth,
        "rate",
        &["the unit goes in the key", depth_keys],
    );
    refused(
        d,
        &format!("dive_angle = 10\n{accel}"),
        depth,
        "dive_angle",
        &["the unit goes in the key", depth_keys],
    );
    // A unit of the wrong dimension, a dive angle on a loop that regulates no length, an
    // unknown angle unit.
    refused(
        d,
        &format!("rate_deg_s = 1\n{accel}"),
        depth,
        "rate_deg_s",
        &[
            "\"deg_s\" is not a unit of depth's rate (ft/s, speed)",
            depth_keys,
        ],
    );
    refused(
        h,
        &format!("dive_angle_deg = 10\n{accel}"),
        "ufss_heading",
        "dive_angle_deg",
        &[
            "a dive angle moves a depth",
            "heading is in deg",
            "allowed: rate_deg_s, rate_rad_s",
        ],
    );
    refused(
        h,
        &format!("rate_ft_s = 1\n{accel}"),
        "ufss_heading",
        "rate_ft_s",
        &[
            "\"ft_s\" is not a unit of heading's rate (deg/s, angular rate)",
            "allowed: rate_deg_s, rate_rad_s",
        ],
    );
    refused(
        d,
        &format!("dive_angle_grad = 10\n{accel}"),
        depth,
        "dive_angle_grad",
        &["\"grad\" is not an angle unit", depth_keys],
    );
    // One reference only (the second in the table's key order is named).
    refused(
        d,
        &format!("rate_ft_s = 1\nrate_m_s = 0.3\n{accel}"),
        depth,
        "rate_m_s",
        &[
            "a second reference besides rate_ft_s",
            "one of rate_<unit> or dive_angle_<unit>",
        ],
    );
    refused(
        d,
        &format!("rate_ft_s = 1\ndive_angle_deg = 10\n{accel}"),
        depth,
        "rate_ft_s",
        &["a second reference besides dive_angle_deg"],
    );
    // Not a [reference] key at all.
    refused(
        d,
        &format!("rate_ft_s = 1\nspeed_kn = 3\n{accel}"),
        depth,
        "speed_kn",
        &[
            "not a [reference] key",
            "rate_<unit> or dive_angle_<unit>",
            "accel_time_s",
        ],
    );
    // The acceleration time: required with a reference, only with one, over 0, at most 1 h.
    refused(
        d,
        "rate_ft_s = 1\n",
        depth,
        "accel_time_s",
        &["required with rate_ft_s", "over 0, at most 3600 s"],
    );
    refused(
        d,
        accel,
        depth,
        "accel_time_s",
        &[
            "given without a reference",
            "rate_<unit> or dive_angle_<unit>",
        ],
    );
    for (v, shown) in [
        ("0", "0"),
        ("-20", "-20"),
        ("3600.5", "3600.5"),
        ("nan", "NaN"),
        ("inf", "inf"),
    ] {
        refused(
            d,
            &format!("dive_angle_deg = 10\naccel_time_s = {v}\n"),
            depth,
            "accel_time_s",
            &[&format!(
                "{shown}; must be finite, over 0 and at most 3600 s"
            )],
        );
    }
    // A dive angle is at most 90 deg, in any unit.
    refused(
        d,
        &format!("dive_angle_deg = 90.5\n{accel}"),
        depth,
        "dive_angle_deg",
        &["90.5 deg; a dive angle is at most 90 deg"],
    );
    refused(
        d,
        &format!("dive_angle_rad = 2\n{accel}"),
        depth,
        "dive_angle_rad",
        &["2 rad (114.6 deg); a dive angle is at most 90 deg"],
    );
    // The reference moves the integrated state's command: there must be one.
    let no_integral = d.replace("integral_state = \"depth\"\nintegral_time_s = 10.0\n", "");
    assert_ne!(no_integral, d);
    refused(
        &no_integral,
        &format!("rate_ft_s = 1\n{accel}"),
        depth,
        "rate_ft_s",
        &["name it in integral_state"],
    );
    // Not a number.
    refused(
        d,
        &format!("rate_ft_s = \"fast\"\n{accel}"),
        depth,
        "rate_ft_s",
        &["expected a number"],
    );
}

/// A good `[reference]` resolves to the model's unit per second (a rate) or to rad (a dive
/// angle), with its acceleration time; none without `[reference]`.
#[test]
fn a_good_reference_resolves_to_the_model_s_units() {
    let depth = |body: &str| {
        reference_of(DEPTH_LQG, body, "ufss_depth_vehicle")
            .unwrap()
            .unwrap()
    };
    let heading = |body: &str| {
        reference_of(HEADING_LQG, body, "ufss_heading")
            .unwrap()
            .unwrap()
    };
    let rate = |r: (ReferenceSpec, f64)| match r.0 {
        ReferenceSpec::Rate(v) => v,
        other => panic!("{other:?}"),
    };
    let angle = |r: (ReferenceSpec, f64)| match r.0 {
        ReferenceSpec::DiveAngle(v) => v,
        other => panic!("{other:?}"),
    };
    // The depth model is in ft: a rate in ft/s, m/s or kn becomes ft/s (integers are numbers).
    assert_eq!(
        depth("rate_ft_s = 1\naccel_time_s = 20\n"),
        (ReferenceSpec::Rate(1.0), 20.0)
    );
    assert!((rate(depth("rate_m_s = 0.3048\naccel_time_s = 20\n")) - 1.0).abs() < 1e-12);
    let kn_in_ft_s = 1852.0 / 3600.0 / 0.3048;
    assert!((rate(depth("rate_kn = 1\naccel_time_s = 20\n")) - kn_in_ft_s).abs() < 1e-12);
    // A dive angle becomes rad; 90 deg is the largest, 3600 s the longest acceleration time.
    let r = depth("dive_angle_deg = 10\naccel_time_s = 20.0\n");
    assert!((angle(r) - 0.174_532_925_199_432_95).abs() < 1e-15 && r.1 == 20.0);
    assert_eq!(
        angle(depth("dive_angle_rad = 0.2\naccel_time_s = 1\n")),
        0.2
    );
    assert_eq!(
        depth("dive_angle_deg = 90\naccel_time_s = 3600\n"),
        (
            ReferenceSpec::DiveAngle(std::f64::consts::FRAC_PI_2),
            3600.0
        )
    );
    // The heading model is in deg: deg/s stays, rad/s becomes deg/s.
    assert_eq!(
        heading("rate_deg_s = 2\naccel_time_s = 10\n"),
        (ReferenceSpec::Rate(2.0), 10.0)
    );
    assert!(
        (rate(heading("rate_rad_s = 0.01\naccel_time_s = 10\n")) - 0.01f64.to_degrees()).abs()
            < 1e-12
    );
    // No [reference]: none (the LQG flies only within the capture band).
    let c = Controller::from_str_named(DEPTH_LQG, "c.toml").unwrap();
    assert_eq!(
        c.resolve(&model("ufss_depth_vehicle")).unwrap().reference,
        None
    );
    // The shipped depth controller: 10 deg at the measured speed, 20 s.
    let c = Controller::from_file(&data("controllers", "ufss_depth_vehicle")).unwrap();
    let r = c
        .resolve(&model("ufss_depth_vehicle"))
        .unwrap()
        .reference
        .unwrap();
    assert!((angle(r) - 10f64.to_radians()).abs() < 1e-15 && r.1 == 20.0);
}
