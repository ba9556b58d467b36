//! Sensors, position fixes, battery and actuator limits.
use ufss_sim::vehicle::sensors::{FixSpec, SensorConfig, SensorSuite};
use ufss_sim::vehicle::*;

use ufss_flight::units::{FT, KN};

fn ufss() -> Dynamics {
    Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap()
}

fn trimmed(h: f64) -> Simulator {
    let d = ufss();
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    Simulator::from_trim(d, &tr, h)
}

fn hold(s: &Simulator) -> Command {
    Command {
        fins: s.actuators().fins,
        rpm: s.actuators().rpm,
        ballast_kg: None,
        trim_m: None,
    }
}

#[test]
fn analog_samples_are_12_bit_quantized_at_their_rate() {
    let mut sim = trimmed(0.1);
    let mut su = SensorSuite::new(SensorConfig::ufss(), 7);
    sim.run(60.0, 100, |_, s| {
        su.sample(s);
        hold(s)
    })
    .unwrap();
    let depth = su
        .channels
        .iter()
        .find(|c| c.name == "depth_gauge")
        .unwrap();
    assert_eq!(depth.t.len(), 60, "1 Hz for 60 s");
    let lsb = 2000.0 * FT / 4095.0;
    for v in &depth.v {
        let code = v / lsb;
        assert!(
            (code - code.round()).abs() < 1e-6,
            "not on the 12-bit grid: {v}"
        );
        assert!((v - 100.0 * FT).abs() < 1.0);
    }
}

#[test]
fn dropouts_and_wild_points_are_injected_and_seeded() {
    let mut cfg = SensorConfig::ufss();
    for a in &mut cfg.analog {
        a.dropout_prob = 0.2;
        a.wild_prob = 0.05;
        a.wild_size = 10.0 * FT;
    }
    let run = |seed: u64| {
        let mut sim = trimmed(0.5);
        let mut su = SensorSuite::new(cfg.clone(), seed);
        sim.run(1000.0, 1000, |_, s| {
            su.sample(s);
            hold(s)
        })
        .unwrap();
        su.channels
            .into_iter()
            .find(|c| c.name == "depth_gauge")
            .unwrap()
    };
    let a = run(1);
    let nan = a.v.iter().filter(|v| v.is_nan()).count() as f64 / a.v.len() as f64;
    assert!((0.15..0.25).contains(&nan), "dropout fraction {nan}");
    let wild =
        a.v.iter()
            .filter(|v| !v.is_nan() && (*v - 100.0 * FT).abs() > 2.0)
            .count();
    assert!(wild > 20 && wild < 80, "wild points {wild}");
    let b = run(1);
    assert!(
        a.v.iter()
            .zip(&b.v)
            .all(|(x, y)| x.to_bits() == y.to_bits()),
        "same seed, same data"
    );
    let c = run(2);
    assert!(a
        .v
        .iter()
        .zip(&c.v)
        .any(|(x, y)| x.to_bits() != y.to_bits()));
}

#[test]
fn omega_fixes_only_near_the_surface_after_settling() {
    // Deep: no fix.
    let mut sim = trimmed(0.5);
    let mut su = SensorSuite::new(SensorConfig::ufss(), 3);
    sim.run(600.0, 1000, |_, s| {
        su.sample(s);
        hold(s)
    })
    .unwrap();
    assert!(su.fixes[0].is_empty());
    // Floating at the surface: the first fix after the settling time.
    let mut sim = Simulator::at_surface(ufss(), 0.0, 0.5);
    let mut su = SensorSuite::new(SensorConfig::ufss(), 3);
    sim.run(600.0, 1000, |_, s| {
        su.sample(s);
        hold(s)
    })
    .unwrap();
    let f = &su.fixes[0];
    assert!(
        !f.is_empty() && f[0].t >= 120.0 && f[0].t < 121.0,
        "first fix at {:?}",
        f.first()
    );
}

#[test]
fn omega_error_is_about_1_5_nmi_cep_and_correlated_over_hours() {
    let mut radial = Vec::new();
    let mut wander = Vec::new();
    for seed in 0..300 {
        let mut sim = Simulator::at_surface(ufss(), 0.0, 1.0);
        let mut su = SensorSuite::new(SensorConfig::ufss(), seed);
        sim.run(200.0, 1000, |_, s| {
            su.sample(s);
            hold(s)
        })
        .unwrap();
        let f = &su.fixes[0];
        let e0 = ((f[0].north - 0.0).powi(2) + f[0].east.powi(2)).sqrt();
        radial.push(e0);
        let (x0, x1) = (&f[0], &f[f.len() - 1]);
        wander.push(((x1.north - x0.north).powi(2) + (x1.east - x0.east).powi(2)).sqrt());
    }
    radial.sort_by(f64::total_cmp);
    let cep_nmi = radial[radial.len() / 2] / ufss_flight::units::NMI;
    assert!((1.0..2.0).contains(&cep_nmi), "CEP {cep_nmi} nmi");
    // 80 s apart with a 6 h correlation time: the error moves by about
    // 1.1774 sigma sqrt(2 (1 - exp(-80/21600))) = 240 m (median), against 2800 m CEP.
    wander.sort_by(f64::total_cmp);
    let med = wander[wander.len() / 2];
    assert!(
        (150.0..350.0).contains(&med),
        "median fix wander over 80 s: {med} m"
    );
}

#[test]
fn gps_option_gives_metre_level_fixes() {
    let mut cfg = SensorConfig::ufss();
    cfg.fixes = vec![FixSpec::gps()];
    let mut radial = Vec::new();
    for seed in 0..200 {
        let mut sim = Simulator::at_surface(ufss(), 0.0, 1.0);
        let mut su = SensorSuite::new(cfg.clone(), seed);
        sim.run(40.0, 1000, |_, s| {
            su.sample(s);
            hold(s)
        })
        .unwrap();
        let f = su.fixes[0][0];
        radial.push((f.north.powi(2) + (f.east - sim.state()[1]).powi(2)).sqrt());
    }
    radial.sort_by(f64::total_cmp);
    let cep = radial[radial.len() / 2];
    assert!((2.0..4.5).contains(&cep), "GPS CEP {cep} m");
}

#[test]
fn battery_lasts_about_24_hours_at_design_speed() {
    let mut sim = trimmed(0.5);
    sim.run(3600.0, 100_000, |_, s| hold(s)).unwrap();
    let hours = 1.0 / (1.0 - sim.soc());
    assert!((20.0..28.0).contains(&hours), "endurance {hours} h");
}

#[test]
fn ballast_pump_and_trim_drive_are_rate_and_range_limited() {
    let mut sim = trimmed(0.5);
    let mut cmd = hold(&sim);
    cmd.ballast_kg = Some(100.0); // beyond the 40 kg tank
    cmd.trim_m = Some(0.2);
    let rec = sim.run(10.0, 1, |_, _| cmd).unwrap();
    let b = rec.signal("ballast").unwrap();
    let tr = rec.signal("trim").unwrap();
    // 0.05 kg/s and 0.01 m/s.
    assert!(
        (b.last().unwrap() - (20.0 + 0.5)).abs() < 1e-9,
        "ballast {}",
        b.last().unwrap()
    );
    assert!(
        (tr.last().unwrap() - 0.1).abs() < 1e-9,
        "trim {}",
        tr.last().unwrap()
    );
    let flag = rec.signal("sat_ballast_trim").unwrap();
    assert_eq!(*flag.last().unwrap(), 1.0);
    // Taking on water makes the vehicle heavier: the net buoyancy falls by 0.5 kg g.
    let nb = rec.signal("net_buoyancy").unwrap();
    assert!((nb[0] - nb.last().unwrap() - 0.5 * 9.80665).abs() < 0.05);
}

/// The battery monitor is an A/D channel like the others (12-bit over 0..1, noisy, not
/// truth) with a generator of its own: the paper's channels and fixes are bit for bit the
/// same with or without it.
#[test]
fn the_battery_monitor_is_quantized_noisy_and_leaves_the_other_sensors_alone() {
    let fly = |cfg: SensorConfig| {
        let mut sim = trimmed(0.1);
        let mut su = SensorSuite::new(cfg, 11);
        let mut soc = Vec::new();
        sim.run(300.0, 1000, |_, s| {
            su.sample(s);
            if su.battery.t.len() > soc.len() {
                soc.push(s.soc());
            }
            hold(s)
        })
        .unwrap();
        (su, soc)
    };
    let (with, soc) = fly(SensorConfig::ufss());
    let mut cfg = SensorConfig::ufss();
    cfg.battery = None;
    let (without, _) = fly(cfg);
    assert_eq!(with.channels, without.channels);
    assert_eq!(with.fixes, without.fixes);
    assert!(without.battery.v.is_empty());
    let b = &with.battery;
    assert_eq!(b.t.len(), 300, "1 Hz for 300 s");
    let lsb = 1.0 / 4095.0;
    let err: Vec<f64> = b.v.iter().zip(&soc).map(|(v, s)| v - s).collect();
    for v in &b.v {
        assert!(
            ((v / lsb) - (v / lsb).round()).abs() < 1e-6,
            "off the grid: {v}"
        );
    }
    let sd = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
    assert!(
        sd > 0.003 && sd < 0.008,
        "monitor noise {sd} (0.005 nominal)"
    );
}
