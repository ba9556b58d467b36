//! The ground schedule: designs at every grid point, certification of the interpolated gains
//! (and its finding a schedule too coarse to be safe), the versioned file's round trip and its
//! refusals, and controller-file errors naming the file and key.

use std::path::{Path, PathBuf};
use ufss_sim::ident::model_file::ModelSpec;
use ufss_sim::schedule::controller::Controller;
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
