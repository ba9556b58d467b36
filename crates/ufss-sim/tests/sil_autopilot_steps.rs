//! The flight autopilots (`ufss_flight::autopilot`: the paper's Phase I heading, depth/pitch
//! with its gain schedule and integral logic, roll, fin mixer; "UFSS Guidance and Control",
//! Figs. 4-6) flying the 6-DOF UFSS at 5 kn, 1 Hz zero-order hold, noise-free sensors.
//! Measures the small heading step (overshoot, equivalent damping, 95 % settling), a full
//! 360 deg turn in four 90 deg command steps, the small depth step, and the 0 -> 500 ft
//! initial dive with and without the integral control logic. Numbers printed with
//! `cargo test --release -p ufss-sim --test sil_autopilot_steps -- --nocapture`
//! (docs/ccs.md, "Flight autopilots on the 6-DOF vehicle").
use ufss_flight::autopilot::{
    DepthAutopilot, DepthInput, DepthState, FinMixer, HeadingAutopilot, RollAutopilot,
};
use ufss_sim::vehicle::*;

use ufss_flight::units::{FT, KN};

struct Loop {
    heading: HeadingAutopilot<f64>,
    depth: DepthAutopilot<f64>,
    roll: RollAutopilot<f64>,
    mixer: FinMixer<f64>,
    st: DepthState<f64>,
}

impl Loop {
    fn new(depth: DepthAutopilot<f64>) -> Self {
        Self {
            heading: HeadingAutopilot::nominal(),
            depth,
            roll: RollAutopilot::nominal(),
            mixer: FinMixer {
                fin_limit: 25f64.to_radians(),
                roll_on_rudders: false,
            },
            st: DepthState::default(),
        }
    }

    /// One CCS sample from the vehicle state.
    fn step(&mut self, s: &Simulator, psi_c: f64, depth_c: f64, dive: bool, rpm: f64) -> Command {
        let x = s.state();
        let h = self.heading.step(x[5], psi_c, x[11]);
        let d = self.depth.step(
            &mut self.st,
            &DepthInput {
                depth: x[2],
                depth_c,
                theta: x[4],
                q: x[10],
                dive,
            },
        );
        let r = self.roll.step(x[3], 0.0, x[9]);
        let m = self.mixer.mix(h.rudder, d.elevator, r.roll);
        Command {
            fins: m.fins,
            rpm,
            ballast_kg: None,
            trim_m: None,
        }
    }
}

/// Runs `duration` s at 0.1 s with the loop sampled every 1 s; `cmd(t)` gives (psi_c, depth_c,
/// dive). Returns the record (every 1 s).
fn fly(
    sim: &mut Simulator,
    lp: &mut Loop,
    rpm: f64,
    duration: f64,
    cmd: impl Fn(f64) -> (f64, f64, bool),
) -> Record {
    let mut c = Command::mixed(0.0, 0.0, 0.0, rpm);
    sim.run(duration, 10, |t, s| {
        if (t - t.round()).abs() < 1e-6 {
            let (p, d, dive) = cmd(t);
            c = lp.step(s, p, d, dive, rpm);
        }
        c
    })
    .unwrap()
}

fn trimmed() -> (Simulator, Trim, Loop) {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    let sim = Simulator::from_trim(d, &tr, 0.1);
    let mut lp = Loop::new(DepthAutopilot::nominal(1.0));
    lp.st.dived = true;
    // Started trimmed in depth mode: the integrator at its steady value theta + delta_e.
    lp.st.integrator = tr.x[4] + tr.elevator;
    (sim, tr, lp)
}

/// Overshoot (fraction of the step) and 95 % settling time of a normalised response.
fn step_numbers(t: &[f64], y: &[f64]) -> (f64, f64) {
    let os = y.iter().cloned().fold(f64::MIN, f64::max) - 1.0;
    let settle = t
        .iter()
        .zip(y)
        .filter(|(_, v)| (*v - 1.0).abs() > 0.05)
        .map(|(t, _)| *t)
        .fold(0.0, f64::max);
    (os.max(0.0), settle)
}

/// Damping ratio of the second-order system with this overshoot (1 when none).
fn zeta(os: f64) -> f64 {
    if os <= 1e-4 {
        return 1.0;
    }
    let l = os.ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

#[test]
fn heading_step_and_full_turn() {
    let (mut sim, tr, mut lp) = trimmed();
    let psi0 = tr.x[5];
    let step = 10f64.to_radians();
    let rec = fly(&mut sim, &mut lp, tr.inputs.rpm, 200.0, |_| {
        (psi0 + step, tr.x[2], true)
    });
    let y: Vec<f64> = rec
        .signal("yaw")
        .unwrap()
        .iter()
        .map(|v| (v - psi0) / step)
        .collect();
    let (os, ts) = step_numbers(&rec.t, &y);
    println!(
        "heading step 10 deg: overshoot {:.1} %, damping ratio {:.2}, 95 % settling {:.0} s",
        100.0 * os,
        zeta(os),
        ts
    );
    assert!(os < 0.05 && (20.0..=40.0).contains(&ts), "{os} {ts}");

    // 360 deg: four 90 deg command steps, 90 s apart.
    let (mut sim, tr, mut lp) = trimmed();
    let rec = fly(&mut sim, &mut lp, tr.inputs.rpm, 480.0, |t| {
        let k = ((t / 90.0).floor() + 1.0).min(4.0);
        (psi0 + k * 90f64.to_radians(), tr.x[2], true)
    });
    let yaw = rec.signal("yaw").unwrap();
    let roll = rec.signal("roll").unwrap();
    let z = rec.signal("depth").unwrap();
    let turned = (yaw.last().unwrap() - psi0).to_degrees();
    let max_roll = roll
        .iter()
        .map(|r| r.abs())
        .fold(0.0, f64::max)
        .to_degrees();
    let dz = z.iter().map(|d| (d - tr.x[2]).abs()).fold(0.0, f64::max) / FT;
    let last_rates = rec.signal("r").unwrap();
    let r_end = last_rates.last().unwrap().abs().to_degrees();
    println!(
        "360 deg turn (4 x 90 deg): turned {turned:.1} deg, max roll {max_roll:.1} deg, \
         max depth excursion {dz:.1} ft, final yaw rate {r_end:.3} deg/s"
    );
    assert!((turned - 360.0).abs() < 1.0, "{turned}");
    assert!(max_roll < 15.0 && dz < 30.0 && r_end < 0.05);
}

#[test]
fn depth_step_and_dive_with_and_without_integral_logic() {
    let (mut sim, tr, mut lp) = trimmed();
    let z0 = tr.x[2];
    let step = 10.0 * FT;
    let rec = fly(&mut sim, &mut lp, tr.inputs.rpm, 900.0, |_| {
        (tr.x[5], z0 + step, true)
    });
    let y: Vec<f64> = rec
        .signal("depth")
        .unwrap()
        .iter()
        .map(|v| (v - z0) / step)
        .collect();
    let (os, ts) = step_numbers(&rec.t, &y);
    println!(
        "depth step 10 ft: overshoot {:.1} %, damping ratio {:.2}, 95 % settling {:.0} s",
        100.0 * os,
        zeta(os),
        ts
    );
    assert!(
        os > 0.02 && os < 0.4 && (100.0..=500.0).contains(&ts),
        "{os} {ts}"
    );

    // The initial dive from the surface: 60 s at the surface (elevators 15 deg up), then
    // 500 ft; with the paper's integral logic, and with the integrator always running.
    let mut over = vec![];
    for logic in [true, false] {
        let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
        let mut sim = Simulator::at_surface(d, 0.0, 0.1);
        let mut ap = DepthAutopilot::nominal(1.0);
        if !logic {
            ap.integrator_error_limit = f64::INFINITY;
            ap.integrator_min_depth = 0.0;
        }
        let mut lp = Loop::new(ap);
        let rec = fly(&mut sim, &mut lp, 161.1, 1800.0, |t| {
            (0.0, if t < 60.0 { 0.0 } else { 500.0 * FT }, t >= 60.0)
        });
        let z = rec.signal("depth").unwrap();
        let max = z.iter().cloned().fold(0.0, f64::max) / FT;
        let end = z.last().unwrap() / FT;
        let reach = rec
            .t
            .iter()
            .zip(&z)
            .find(|(_, d)| **d >= 475.0 * FT)
            .map_or(f64::NAN, |(t, _)| t - 60.0);
        println!(
            "dive 0 -> 500 ft, integral logic {}: overshoot {:.1} ft, 95 % reached {:.0} s after \
             the dive command, depth at 1800 s {:.1} ft",
            if logic { "on " } else { "off" },
            max - 500.0,
            reach,
            end
        );
        assert!((end - 500.0).abs() < 5.0, "{end}");
        over.push(max - 500.0);
    }
    // The paper: the logic "effectively reduces depth overshoot for large depth changes and
    // during the initial dive".
    assert!(over[0] < over[1], "{over:?}");
}
