//! Physics claims of the 6-DOF model: passivity, roll stability, trim, current, free
//! surface, buoyancy with depth, and agreement with Fossen's REMUS 100.
use ufss_sim::vehicle::dynamics::idx;
use ufss_sim::vehicle::*;

use ufss_flight::units::{FT, KN};

fn model(name: &str, ocean: Ocean) -> Dynamics {
    Dynamics::new(load_vehicle(name).expect("shipped vehicle"), ocean).expect("model")
}

/// A vehicle in a uniform ocean with an incompressible, thermally inert hull, so that the
/// restoring forces derive from a potential and `Dynamics::mechanical_energy` is exact.
fn conservative(name: &str) -> Dynamics {
    let p = load_vehicle(name).unwrap();
    let mut f = p.file().clone();
    f.hull.compressibility_per_pa = 0.0;
    f.hull.thermal_expansion_per_k = 0.0;
    let p = VehicleParams::from_file(f, p.source()).unwrap();
    Dynamics::new(p, Ocean::uniform(1025.0)).unwrap()
}

#[test]
fn unforced_energy_never_grows() {
    for name in ["ufss", "remus100", "npsauv"] {
        let d = conservative(name);
        let mut x = [0.0; 12];
        x[2] = 300.0;
        x[3] = 0.4;
        x[4] = -0.2;
        x[6] = 2.0;
        x[7] = 0.5;
        x[8] = -0.3;
        x[9] = 0.2;
        x[10] = -0.1;
        x[11] = 0.15;
        let inp = Inputs {
            fins: [0.0; 4],
            rpm: 0.0,
        };
        let mut e = d.mechanical_energy(&x);
        let e0 = e;
        let h = 0.02;
        for k in 0..20_000 {
            x = d.rk4_step(k as f64 * h, &x, &inp, h);
            let en = d.mechanical_energy(&x);
            assert!(
                en <= e + 1e-9 * e0.abs().max(1.0),
                "{name}: energy grew from {e} to {en} at step {k}"
            );
            e = en;
        }
        assert!(e < e0, "{name}: no dissipation at all");
    }
}

#[test]
fn roll_is_stable_with_the_half_inch_offset() {
    let d = model("ufss", Ocean::default());
    assert!((d.params().r_g()[2] - d.params().r_b()[2] - 0.5 * 0.0254).abs() < 1e-6);
    // At rest, deep: a 20 deg roll decays and oscillates about zero.
    let mut x = [0.0; 12];
    x[2] = 100.0;
    x[3] = 20f64.to_radians();
    let inp = Inputs {
        fins: [0.0; 4],
        rpm: 0.0,
    };
    let mut min_roll = f64::MAX;
    for k in 0..6000 {
        x = d.rk4_step(k as f64 * 0.05, &x, &inp, 0.05);
        min_roll = min_roll.min(x[3]);
    }
    assert!(min_roll < 0.0, "roll should oscillate through zero");
    assert!(
        x[3].abs() < 2f64.to_radians(),
        "roll did not decay: {}",
        x[3].to_degrees()
    );
    // Under way: the linearized roll mode is stable.
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    let lin = linearize(&d, &tr.x, &tr.inputs);
    // Roll subsystem (phi, p): restoring A[9][3] < 0 and damping A[9][9] < 0.
    assert!(
        lin.a[9][3] < 0.0 && lin.a[9][9] < 0.0,
        "{} {}",
        lin.a[9][3],
        lin.a[9][9]
    );
}

#[test]
fn trim_is_an_equilibrium_to_1e_9() {
    for (name, speeds, depth) in [
        ("ufss", vec![3.0 * KN, 5.0 * KN, 6.0 * KN], 100.0 * FT),
        ("ufss", vec![5.0 * KN], 1500.0 * FT),
        ("remus100", vec![1.0, 1.5, 2.0], 20.0),
    ] {
        let d = model(name, Ocean::default());
        for u in speeds {
            let tr = trim_level(&d, u, depth, 0.3).unwrap();
            let f = d.derivative(0.0, &tr.x, &tr.inputs);
            let worst = f[2..].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            assert!(worst <= 1e-9, "{name} at {u} m/s: residual {worst}");
            let speed = (tr.x[6].powi(2) + tr.x[7].powi(2) + tr.x[8].powi(2)).sqrt();
            assert!((speed - u).abs() < 1e-9);
        }
    }
}

#[test]
fn ufss_needs_negative_angle_of_attack_for_positive_buoyancy() {
    // Paper: a negative steady-state angle of attack gives the negative lift that holds depth.
    let d = model("ufss", Ocean::default());
    let tr = trim_level(&d, 5.0 * KN, 100.0 * FT, 0.0).unwrap();
    assert!(
        tr.alpha < 0.0 && tr.x[4] < 0.0,
        "alpha {} theta {}",
        tr.alpha,
        tr.x[4]
    );
    // 5 kn within 0..200 rpm and within the 1/2 hp motor.
    assert!(
        tr.inputs.rpm > 100.0 && tr.inputs.rpm < 200.0,
        "rpm {}",
        tr.inputs.rpm
    );
}

#[test]
fn uniform_current_carries_the_vehicle_with_the_water() {
    let mut ocean = Ocean::uniform(1026.0);
    ocean.current_uniform = [0.0, 0.5, 0.0];
    let d = model("remus100", ocean);
    let mut x = [0.0; 12];
    x[2] = 20.0;
    let inp = Inputs {
        fins: [0.0; 4],
        rpm: 0.0,
    };
    let h = 0.05;
    for k in 0..12_000 {
        x = d.rk4_step(k as f64 * h, &x, &inp, h);
    }
    // After 600 s the vehicle moves with the water: ground velocity = current.
    let rot = math::rzyx(x[3], x[4], x[5]);
    let vn = math::mat3_vec(&rot, [x[6], x[7], x[8]]);
    assert!(
        (vn[1] - 0.5).abs() < 0.01 && vn[0].abs() < 0.01,
        "ground velocity {vn:?}"
    );
    assert!(x[1] > 0.5 * 600.0 * 0.9, "east drift {} m", x[1]);
}

#[test]
fn current_acts_through_relative_velocity_under_way() {
    // Same rpm, with and without a head current: through-water speed is the same, ground
    // speed differs by the current.
    let run = |cur: f64| {
        let mut ocean = Ocean::uniform(1026.0);
        ocean.current_uniform = [cur, 0.0, 0.0];
        let d = model("remus100", ocean);
        let mut sim = Simulator::new(
            d,
            {
                let mut x = [0.0; 12];
                x[2] = 20.0;
                x[6] = cur;
                x
            },
            ActuatorState {
                fins: [0.0; 4],
                rpm: 0.0,
                ballast_kg: 0.0,
                trim_m: 0.0,
            },
            0.05,
        )
        .unwrap();
        sim.run(200.0, 100, |_, _| Command::mixed(0.0, 0.0, 0.0, 1000.0))
            .unwrap();
        (sim.state()[6], sim.speed())
    };
    let (u0, s0) = run(0.0);
    let (u1, s1) = run(-0.4);
    assert!((s0 - s1).abs() < 1e-3, "through-water speeds {s0} {s1}");
    assert!((u0 - u1 - 0.4).abs() < 1e-3, "ground speeds {u0} {u1}");
}

#[test]
fn depth_profile_current_is_felt_at_depth_only() {
    let mut ocean = Ocean::uniform(1026.0);
    ocean.current_profile_depth_m = vec![0.0, 40.0, 60.0];
    ocean.current_profile_ne = vec![[0.0, 0.0], [0.0, 0.0], [0.3, 0.0]];
    let d = model("remus100", ocean);
    let drift = |z0: f64| {
        let mut x = [0.0; 12];
        x[2] = z0;
        let inp = Inputs {
            fins: [0.0; 4],
            rpm: 0.0,
        };
        for k in 0..6000 {
            x = d.rk4_step(k as f64 * 0.05, &x, &inp, 0.05);
        }
        x[0]
    };
    assert!(drift(20.0).abs() < 1e-6);
    assert!(drift(80.0) > 0.3 * 300.0 * 0.8);
}

/// At rest, level, heading north, at depth `z` (m), actuators neutral; step `h` (s).
fn released_at(d: Dynamics, z: f64, h: f64) -> Simulator {
    let (ballast_kg, trim_m) = d.nominal_mass_state();
    let mut x = [0.0; 12];
    x[idx::DEPTH] = z;
    let act = ActuatorState {
        fins: [0.0; 4],
        rpm: 0.0,
        ballast_kg,
        trim_m,
    };
    Simulator::new(d, x, act, h).unwrap()
}

#[test]
fn vehicle_floats_at_the_surface_with_reduced_buoyancy() {
    let d = model("ufss", Ocean::default());
    let mut sim = released_at(d, 2.0, 0.05); // released 2 m down: it rises and floats
    let rec = sim
        .run(600.0, 20, |_, _| Command::mixed(0.0, 0.0, 0.0, 0.0))
        .unwrap();
    let frac = rec.signal("submerged_fraction").unwrap();
    let nb = rec.signal("net_buoyancy").unwrap();
    let f_end = *frac.last().unwrap();
    assert!(f_end < 1.0 && f_end > 0.95, "submerged fraction {f_end}");
    assert!(
        nb.last().unwrap().abs() < 5.0,
        "floating: net vertical force {}",
        nb.last().unwrap()
    );
    assert!(
        sim.state()[2] < 0.6 && sim.state()[2] > 0.3,
        "axis depth {} (radius 0.61 m)",
        sim.state()[2]
    );
}

#[test]
fn running_at_the_surface_with_up_elevator_broaches_and_stays_up() {
    // Paper: before the dive the elevators are held 15 deg up for a tail-down surface run.
    let d = model("ufss", Ocean::default());
    let mut sim = Simulator::at_surface(d, 0.0, 0.05);
    let rec = sim
        .run(300.0, 20, |_, _| {
            Command::mixed(0.0, 15f64.to_radians(), 0.0, 160.0)
        })
        .unwrap();
    let frac = rec.signal("submerged_fraction").unwrap();
    let depth = rec.signal("depth").unwrap();
    assert!(frac.iter().all(|f| *f < 1.0), "should stay at the surface");
    assert!(depth.iter().all(|z| *z < 1.0));
    let pitch = rec.signal("pitch").unwrap();
    assert!(
        *pitch.last().unwrap() > 2f64.to_radians(),
        "tail down at the surface"
    );
    assert!(sim.speed() > 1.0, "moves at the surface: {}", sim.speed());
}

#[test]
fn buoyancy_is_lost_at_depth() {
    let d = model("ufss", Ocean::default());
    let b0 = d.buoyancy_at(25.0 * FT);
    let b1 = d.buoyancy_at(1500.0 * FT);
    let loss_lb = (b0 - b1) / 4.448_221_615;
    assert!(loss_lb > 5.0 && loss_lb < 25.0, "loss {loss_lb} lb");
    // Fresher water: buoyancy falls; saltier: it rises (salinity either way).
    let fresh = Ocean {
        profile_salinity_psu: vec![34.0; 5],
        ..Ocean::default()
    };
    let salty = Ocean {
        profile_salinity_psu: vec![36.0; 5],
        ..Ocean::default()
    };
    let p = load_vehicle("ufss").unwrap();
    let bf = Dynamics::new(p.clone(), fresh).unwrap().buoyancy_at(100.0);
    let bs = Dynamics::new(p, salty).unwrap().buoyancy_at(100.0);
    assert!(bf < d.buoyancy_at(100.0) && bs > d.buoyancy_at(100.0));
}

#[test]
fn remus100_matches_fossens_python_vehicle_simulator() {
    // PythonVehicleSimulator (commit c717e07) remus100.py, stepInput with zero fins and 1525 rpm,
    // Euler at 0.02 s, 200 s from rest at 10 m: u = 2.553646 m/s, depth 10.5879 m.
    let d = model("remus100", Ocean::uniform(1026.0));
    let mut sim = released_at(d, 10.0, 0.02);
    sim.run(200.0, 1000, |_, _| Command::mixed(0.0, 0.0, 0.0, 1525.0))
        .unwrap();
    let u = sim.state()[6];
    assert!((u - 2.553646).abs() < 0.005, "u = {u}");
}

#[test]
fn slowly_varying_tidal_current_moves_the_vehicle_back_and_forth() {
    let ocean = Ocean {
        tidal_amplitude_ne: [0.4, 0.0],
        tidal_period_s: 1200.0,
        ..Ocean::uniform(1026.0)
    };
    let d = model("remus100", ocean);
    let mut x = [0.0; 12];
    x[2] = 20.0;
    let inp = Inputs {
        fins: [0.0; 4],
        rpm: 0.0,
    };
    let h = 0.1;
    let mut north_max = f64::MIN;
    for k in 0..12_000 {
        x = d.rk4_step(k as f64 * h, &x, &inp, h);
        if k == 6000 {
            // Half a period: the water has moved 2 A T / (2 pi) = 153 m north.
            north_max = x[0];
        }
    }
    assert!(
        (north_max - 0.4 * 1200.0 / std::f64::consts::PI).abs() < 15.0,
        "{north_max}"
    );
    // A full period: back near the start.
    assert!(x[0].abs() < 15.0, "after one period {}", x[0]);
}
