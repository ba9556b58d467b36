//! Closed-loop ballast control in the loop (issue 5, item 6; seed paper, "Speed, Ballast and
//! Trim Control": "A closed loop ballast control system, which maintains a minimal positive
//! buoyancy for safety has been designed and simulated, but has not yet been implemented in
//! the software"; `ufss_flight::autopilot::BallastController`).
//!
//! A deep mission on the 6-DOF UFSS with the paper's sensors (12-bit A/D at 1 Hz): dive at
//! 60 s to 200 ft and hold it to 3000 s, then 1300 ft to 9000 s, then surface; flown with the
//! open-loop tank (the paper's flown system) and with the closed loop (`[ballast] control =
//! "closed"`, 8 lb), from two launch ballasts: the paper's 25 lb trim at the surface (20 kg of
//! water, 44.1 lb), and a tank trimmed to 8 lb at 200 ft. The true net buoyancy is the
//! simulator's: the fully submerged `rho(z) V(z) g` (hull compression and thermal expansion,
//! water density with temperature, salinity and pressure) minus the weight with the tank's
//! water (`sil` column `net_buoyancy`). The figures are printed with
//! `cargo test --release -p ufss-sim --test sil_ballast -- --nocapture` (docs/ccs.md,
//! "Closed-loop ballast control").
use std::path::Path;
use ufss_flight::autopilot::{BallastController, LBF};
use ufss_flight::mission::{BallastMode, MissionTable};
use ufss_sim::mission::parse_mission;
use ufss_sim::sil::{run_mission, SilOptions, SilRun};
use ufss_sim::vehicle::dynamics::Wrenches;
use ufss_sim::vehicle::params::G;
use ufss_sim::vehicle::*;

use ufss_flight::units::{FT, KN};
const LB: f64 = 0.453_592_37;

/// The deep mission; `control` is "open" or "closed".
fn mission(control: &str, ballast_lb: f64) -> MissionTable {
    let text = format!(
        r#"
name = "deep-ballast"
[launch]
lat_deg = 36.7
lon_deg = -122.05
dive_at_s = 60
speed_rpm = 161
ballast_lb = {ballast_lb}
[safety]
max_depth_ft = 1500
time_limit_s = 14400
min_battery_percent = 5
on_breach = "abort"
abort_rpm = 80
[ballast]
control = "{control}"
net_buoyancy_lb = 8
min_net_buoyancy_lb = 3
[[timed]]
start_s = 0
end_s = 3000
heading_deg = 90
depth_ft = 200
[[timed]]
start_s = 3000
end_s = 9000
heading_deg = 90
depth_ft = 1300
"#
    );
    let m = parse_mission(&text, Path::new("deep-ballast.toml")).unwrap();
    let want = if control == "open" {
        BallastMode::Open
    } else {
        BallastMode::Closed
    };
    assert_eq!(m.table.ballast.control, want);
    m.table
}

fn fly(t: &MissionTable) -> SilRun {
    let r = run_mission(t, &load_vehicle("ufss").unwrap(), &SilOptions::default()).unwrap();
    assert!(r.summary.completed && r.summary.surfaced && r.summary.abort.is_none());
    r
}

/// What a run measured (lb, deg, kg).
#[derive(Debug)]
struct Figures {
    /// Mean true net buoyancy over the last 600 s at 200 ft (2400-3000 s).
    b_shallow: f64,
    /// ... over the last 1500 s at 1300 ft (7500-9000 s).
    b_deep: f64,
    /// Mean estimate over the same windows.
    est_shallow: f64,
    est_deep: f64,
    /// Mean elevator command and pitch at 1300 ft (deg).
    elevator_deep: f64,
    pitch_deep: f64,
    /// Lowest true net buoyancy from 200 ft reached (300 s) to the end of the 1300 ft segment.
    b_min: f64,
    /// Water pumped in and out by the closed loop, from its take-over (kg), and the tank's
    /// range over the run (kg).
    pumped: f64,
    tank_range: (f64, f64),
    /// Reversals of the pump's direction (hunting).
    reversals: usize,
    /// First cycle with the closed loop in charge (s).
    takeover: Option<f64>,
}

fn figures(r: &SilRun) -> Figures {
    let t = r.column("t").unwrap();
    let b = r.column("net_buoyancy").unwrap();
    let est = r.column("net_buoyancy_est").unwrap();
    let elev = r.column("elevator_cmd").unwrap();
    let pitch = r.column("pitch").unwrap();
    let tank = r.column("ballast").unwrap();
    let cmd = r.column("ballast_cmd").unwrap();
    let active = r.column("ballast_active").unwrap();
    let mean = |v: &[f64], a: f64, z: f64| {
        let s: Vec<f64> = t
            .iter()
            .zip(v)
            .filter(|(t, x)| (a..z).contains(*t) && x.is_finite())
            .map(|(_, x)| *x)
            .collect();
        assert!(s.len() > 100, "window {a}..{z}: {} samples", s.len());
        s.iter().sum::<f64>() / s.len() as f64
    };
    let mut pumped = 0.0;
    let mut reversals = 0;
    let mut last_dir = 0.0f64;
    for k in 1..t.len() {
        if active[k - 1] == 1.0 {
            pumped += (tank[k] - tank[k - 1]).abs();
        }
        let d = cmd[k] - cmd[k - 1];
        if d.abs() > 1e-9 {
            if last_dir != 0.0 && d.signum() != last_dir {
                reversals += 1;
            }
            last_dir = d.signum();
        }
    }
    let in_run = |k: &usize| (300.0..9000.0).contains(&t[*k]);
    Figures {
        b_shallow: mean(&b, 2400.0, 3000.0) / LBF,
        b_deep: mean(&b, 7500.0, 9000.0) / LBF,
        est_shallow: mean(&est, 2400.0, 3000.0) / LBF,
        est_deep: mean(&est, 7500.0, 9000.0) / LBF,
        elevator_deep: mean(&elev, 7500.0, 9000.0).to_degrees(),
        pitch_deep: mean(&pitch, 7500.0, 9000.0).to_degrees(),
        b_min: (0..t.len())
            .filter(in_run)
            .map(|k| b[k])
            .fold(f64::INFINITY, f64::min)
            / LBF,
        pumped,
        tank_range: tank
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, z), v| {
                (a.min(*v), z.max(*v))
            }),
        reversals,
        takeover: (0..t.len()).find(|k| active[*k] == 1.0).map(|k| t[k]),
    }
}

fn report(name: &str, f: &Figures) {
    println!(
        "{name:32} B 200 ft {:6.2} lb (est {:6.2})  B 1300 ft {:6.2} lb (est {:6.2})  min {:6.2} lb  \
         elevator {:5.2} deg pitch {:5.2} deg at 1300 ft  tank {:5.2}..{:5.2} kg, {:5.2} kg pumped \
         by the closed loop, {} pump reversals, closed loop from {:?} s",
        f.b_shallow,
        f.est_shallow,
        f.b_deep,
        f.est_deep,
        f.b_min,
        f.elevator_deep,
        f.pitch_deep,
        f.tank_range.0,
        f.tank_range.1,
        f.pumped,
        f.reversals,
        f.takeover
    );
}

/// Launched with the paper's trim (25 lb positive at the surface, 20 kg in the tank): open
/// loop the vehicle is 29 lb positive at 200 ft and drifts 10 lb heavy to 18 lb at 1300 ft,
/// carried by a nose-down pitch and the elevators; the closed loop takes on water at 200 ft
/// and pumps out going deep, holding 8 lb at both depths with a smaller elevator load, and
/// never goes near the floor on the way down.
#[test]
fn closed_loop_holds_the_target_where_open_loop_drifts_heavy() {
    let open = figures(&fly(&mission("open", 20.0 / LB)));
    let closed = figures(&fly(&mission("closed", 20.0 / LB)));
    report("paper's trim, open loop", &open);
    report("paper's trim, closed loop", &closed);
    // Open loop: the tank never moves; the vehicle gets heavier with depth.
    assert_eq!(open.pumped, 0.0);
    assert!(open.takeover.is_none());
    assert!(
        open.b_shallow - open.b_deep > 8.0,
        "open loop lost {:.2} lb",
        open.b_shallow - open.b_deep
    );
    assert!(open.b_deep - 8.0 > 8.0, "{open:?}");
    // The estimator, running open loop, reads the truth within 1.5 lb at both depths.
    assert!((open.est_shallow - open.b_shallow).abs() < 1.5, "{open:?}");
    assert!((open.est_deep - open.b_deep).abs() < 1.5, "{open:?}");
    // Closed loop: the target held at 200 ft and at 1300 ft.
    assert!((closed.b_shallow - 8.0).abs() < 1.5, "{closed:?}");
    assert!((closed.b_deep - 8.0).abs() < 1.0, "{closed:?}");
    assert!((closed.est_deep - closed.b_deep).abs() < 1.5, "{closed:?}");
    let t0 = closed.takeover.expect("the closed loop took over");
    assert!((240.0..600.0).contains(&t0), "take-over at {t0} s");
    // Never below the 3 lb floor, and well above it, on the 1100 ft descent.
    assert!(closed.b_min > 6.0, "{closed:?}");
    // Smaller steady elevator and pitch load at depth.
    assert!(
        closed.elevator_deep.abs() < 0.6 * open.elevator_deep.abs(),
        "elevator {:.2} vs {:.2} deg",
        closed.elevator_deep,
        open.elevator_deep
    );
    assert!(closed.pitch_deep.abs() < 0.6 * open.pitch_deep.abs());
    // The tank within its 40 kg, the pump not hunting.
    assert!(closed.tank_range.0 >= 0.0 && closed.tank_range.1 <= 40.0);
    assert!(closed.pumped > 15.0 && closed.pumped < 25.0, "{closed:?}");
    assert!(closed.reversals <= 12, "{} reversals", closed.reversals);
}

/// A tank trimmed for 8 lb at 200 ft: open loop the vehicle is 2 lb negative at 1300 ft (it
/// holds depth only on its pitch and elevators and would sink with the propeller stopped); the
/// closed loop keeps it at 8 lb and above the 3 lb floor the whole way.
#[test]
fn closed_loop_keeps_a_lightly_ballasted_vehicle_positive_deep() {
    let v = load_vehicle("ufss").unwrap();
    let d = Dynamics::new(v, Ocean::default()).unwrap();
    let (nominal, _) = d.nominal_mass_state();
    let b200 = d.buoyancy_at(200.0 * FT) - d.nominal_mass().m * G;
    let tank_kg = nominal + (b200 - 8.0 * LBF) / G;
    let tank_lb = tank_kg / LB;
    let open = figures(&fly(&mission("open", tank_lb)));
    let closed = figures(&fly(&mission("closed", tank_lb)));
    println!("launch tank {tank_kg:.2} kg ({tank_lb:.2} lb)");
    report("trimmed at 200 ft, open loop", &open);
    report("trimmed at 200 ft, closed loop", &closed);
    assert!((open.b_shallow - 8.0).abs() < 0.2, "{open:?}");
    assert!(
        open.b_deep < 0.0,
        "open loop at 1300 ft: {:.2} lb",
        open.b_deep
    );
    assert!((closed.b_deep - 8.0).abs() < 1.0, "{closed:?}");
    assert!(closed.b_min > 3.0, "{closed:?}");
    assert!(closed.b_deep - open.b_deep > 8.0);
}

/// The coefficients in `BallastController::ufss` are the vehicle model's: the heave-force
/// derivatives of the hull and fins at the 5 kn, 100 ft trim by central differences, the
/// force balance reproducing the true net buoyancy at other ballasts, depths and speeds, and
/// the compression feed-forward the model's buoyancy slope in water of constant temperature.
#[test]
fn coefficients_match_the_vehicle_model() {
    let c = BallastController::<f64>::ufss(1.0);
    let v = load_vehicle("ufss").unwrap();
    let heave = |d: &Dynamics, x: &State, inp: &Inputs| {
        let mut w = Wrenches::default();
        d.derivative_with(0.0, x, inp, Some(&mut w));
        w.fins[2] + w.hull[2]
    };
    let d = Dynamics::new(v.clone(), Ocean::default()).unwrap();
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    let (u, a0) = (tr.x[6].hypot(tr.x[8]), tr.alpha);
    let h = 1e-4;
    let at_alpha = |a: f64| {
        let mut x = tr.x;
        x[6] = u * a.cos();
        x[8] = u * a.sin();
        heave(&d, &x, &tr.inputs)
    };
    let z_alpha = (at_alpha(a0 + h) - at_alpha(a0 - h)) / (2.0 * h);
    let at_elev = |e: f64| {
        let mut i = tr.inputs;
        i.fins[2] += e;
        i.fins[3] += e;
        heave(&d, &tr.x, &i)
    };
    let z_de = (at_elev(h) - at_elev(-h)) / (2.0 * h);
    println!("model at 5 kn, 100 ft: Z_alpha {z_alpha:.1} N/rad, Z_de {z_de:.1} N/rad");
    assert!((z_alpha / c.z_alpha_n_per_rad - 1.0).abs() < 0.01);
    assert!((z_de / c.z_elevator_n_per_rad - 1.0).abs() < 0.01);
    // The force balance at trims with other ballast, depth and speed.
    for (kg, depth_ft, kn, tol) in [
        (10.0, 100.0, 5.0, 0.03),
        (30.0, 100.0, 5.0, 0.03),
        (10.0, 1300.0, 5.0, 0.03),
        (20.0, 1300.0, 4.0, 0.03),
        (10.0, 100.0, 3.0, 0.06),
    ] {
        let d = Dynamics::new(v.clone(), Ocean::default())
            .unwrap()
            .with_mass_state(kg, 0.0);
        let z = depth_ft * FT;
        let truth = d.buoyancy_at(z) - d.nominal_mass().m * G;
        let tr = trim_level(&d, kn * KN, z, 0.0).unwrap();
        let est = c.net_buoyancy(kn * KN, tr.x[4], tr.elevator, 0.0);
        println!("{kg} kg, {depth_ft} ft, {kn} kn: truth {truth:.1} N, balance {est:.1} N");
        assert!(
            (est - truth).abs() < tol * truth.abs().max(50.0),
            "{est} {truth}"
        );
    }
    // Compression: the buoyancy slope in isothermal water is the feed-forward's.
    let mut ocean = Ocean::default();
    ocean.profile_temperature_c = vec![12.0; ocean.profile_depth_m.len()];
    let d = Dynamics::new(v.clone(), ocean).unwrap();
    let slope = (d.buoyancy_at(60.0) - d.buoyancy_at(400.0)) / 340.0;
    // ... and in the default thermocline, 200 to 1300 ft.
    let d = Dynamics::new(v, Ocean::default()).unwrap();
    let net = (d.buoyancy_at(200.0 * FT) - d.buoyancy_at(1300.0 * FT)) / (1100.0 * FT);
    println!("buoyancy lost per m: {slope:.3} N/m isothermal, {net:.3} N/m in the thermocline");
    assert!(
        (slope / c.compression_n_per_m - 1.0).abs() < 0.03,
        "{slope}"
    );
    assert!(net > 0.0 && net < slope);
}

/// The same with other noise seeds: the target held at 1300 ft within 1 lb, no hunting.
#[test]
fn closed_loop_holds_the_target_across_seeds() {
    let v = load_vehicle("ufss").unwrap();
    for seed in 1..=3 {
        let o = SilOptions {
            seed,
            ..SilOptions::default()
        };
        let f = figures(&run_mission(&mission("closed", 20.0 / LB), &v, &o).unwrap());
        report(&format!("paper's trim, closed, seed {seed}"), &f);
        assert!((f.b_deep - 8.0).abs() < 1.0, "seed {seed}: {f:?}");
        assert!((f.b_shallow - 8.0).abs() < 1.5, "seed {seed}: {f:?}");
        assert!(f.b_min > 6.0 && f.reversals <= 12, "seed {seed}: {f:?}");
    }
}

/// The shipped survey flown closed loop: completed with every waypoint, the controller in
/// charge on the 200 ft lines, and the table's later "lighten for the recovery leg" command
/// (`ballast_lb = 39.1`) obeyed: it hands the tank back to the table.
#[test]
fn the_survey_flies_closed_loop_and_the_recovery_command_is_obeyed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut m = ufss_sim::mission::load_mission(&root.join("missions/survey.toml")).unwrap();
    m.table.ballast.control = BallastMode::Closed;
    let recovery = m
        .table
        .setpoints
        .as_slice()
        .iter()
        .rev()
        .find_map(|c| c.ballast_kg.map(|b| (c.t_s, b)))
        .expect("the survey lightens for recovery");
    let r = fly(&m.table);
    let s = &r.summary;
    assert_eq!(s.waypoints_captured, s.waypoints_total);
    let t = r.column("t").unwrap();
    let active = r.column("ballast_active").unwrap();
    let cmd = r.column("ballast_cmd").unwrap();
    let b = r.column("net_buoyancy").unwrap();
    let on: Vec<usize> = (0..t.len()).filter(|k| active[*k] == 1.0).collect();
    assert!(on.len() > 600, "in charge {} s", on.len());
    let before = *on.last().unwrap();
    assert!(t[before] < recovery.0 + 1.0);
    assert!(t[..]
        .iter()
        .zip(&cmd)
        .all(|(t, c)| *t <= recovery.0 + 1.0 || *c == recovery.1));
    println!(
        "survey closed loop: in charge {:.0}-{:.0} s, net buoyancy {:.2} lb when it handed back",
        t[on[0]],
        t[before],
        b[before] / LBF
    );
}
