//! The Phase I autopilots closed on simple linear plants: sign conventions, limits, modes,
//! integral logic and heading wrap-around (seed paper, "Heading Control", "Depth/Pitch Control").

use ufss_flight::autopilot::{
    wrap_pi, DepthAutopilot, DepthInput, DepthMode, DepthState, FinMixer, HeadingAutopilot,
    RollAutopilot, FT,
};

const D2R: f64 = std::f64::consts::PI / 180.0;

/// Heading plant (first-order Nomoto): r' = (-r + K delta) / T, psi' = r; controller at 1 Hz,
/// zero-order hold, plant integrated at 100 Hz. Returns psi (unwrapped, deg) and rudder (deg)
/// each second.
fn heading_run(psi0_deg: f64, psi_c_deg: f64, seconds: usize) -> (Vec<f64>, Vec<f64>) {
    let ap = HeadingAutopilot::<f64>::nominal();
    let (k, t) = (0.33, 1.5);
    let (mut psi, mut r) = (psi0_deg * D2R, 0.0);
    let (mut psis, mut rudders) = (vec![psi / D2R], vec![]);
    for _ in 0..seconds {
        let out = ap.step(psi, psi_c_deg * D2R, r);
        assert!(out.rudder.abs() <= 25.0 * D2R + 1e-12);
        rudders.push(out.rudder / D2R);
        for _ in 0..100 {
            let h = 0.01;
            r += h * (-r + k * out.rudder) / t;
            psi += h * r;
        }
        psis.push(psi / D2R);
    }
    (psis, rudders)
}

#[test]
fn nominal_gains_are_the_papers() {
    let ap = HeadingAutopilot::<f64>::nominal();
    assert_eq!(ap.k_psi, -0.3);
    assert_eq!(ap.k_r, -0.3);
    assert!((ap.rudder_limit - 25.0 * D2R).abs() < 1e-15);
    let d = DepthAutopilot::<f64>::nominal(1.0);
    // -0.3 deg/ft = -0.3 * (pi/180) / 0.3048 rad/m.
    assert!((d.k_d_depth - (-0.3 * D2R / 0.3048)).abs() < 1e-15);
    assert!((d.k_d_transition - (-1.5 * D2R / 0.3048)).abs() < 1e-15);
    assert_eq!((d.k_theta, d.k_q, d.k_i), (-1.0, -1.0, 0.01));
    assert!((d.pitch_limit_depth - 10.0 * D2R).abs() < 1e-15);
    assert!((d.pitch_limit_transition - 25.0 * D2R).abs() < 1e-15);
    assert!((d.surface_elevator - 15.0 * D2R).abs() < 1e-15);
}

#[test]
fn heading_error_sign_turns_toward_the_command() {
    let ap = HeadingAutopilot::<f64>::nominal();
    // Commanded 10 deg to starboard of the present heading: rudder +0.3 * 10 = +3 deg.
    let out = ap.step(0.0, 10.0 * D2R, 0.0);
    assert!((out.rudder - 3.0 * D2R).abs() < 1e-12);
    // Yaw rate to starboard is damped: -0.3 deg per deg/s.
    let out = ap.step(0.0, 0.0, 2.0 * D2R);
    assert!((out.rudder + 0.6 * D2R).abs() < 1e-12);
}

#[test]
fn wrap_is_the_short_way() {
    for (a, w) in [
        (350.0 - 10.0, -20.0),
        (10.0 - 350.0, 20.0),
        (180.0, 180.0),
        (-180.0, 180.0),
        (540.0, 180.0),
        (721.0, 1.0),
        (-359.0, 1.0),
    ] {
        let got = wrap_pi(a * D2R) / D2R;
        assert!((got - w).abs() < 1e-9, "wrap({a}) = {got}, expected {w}");
    }
    assert!(wrap_pi(f64::NAN).is_nan());
    assert!(wrap_pi(f32::INFINITY).is_nan());
}

#[test]
fn heading_350_to_10_turns_through_north() {
    let (psis, rudders) = heading_run(350.0, 10.0, 120);
    // Monotone increase from 350 to 370 (= 10 deg): never swings back the long way.
    for w in psis.windows(2) {
        assert!(
            w[1] >= w[0] - 1e-9,
            "heading reversed: {} -> {}",
            w[0],
            w[1]
        );
    }
    let last = *psis.last().unwrap();
    assert!((last - 370.0).abs() < 0.2, "final {last}");
    assert!(rudders[0] > 0.0, "first rudder must be to starboard");
}

#[test]
fn heading_small_step_is_well_damped_and_settles() {
    let (psis, _) = heading_run(0.0, 10.0, 120);
    let peak = psis.iter().cloned().fold(f64::MIN, f64::max);
    assert!(peak < 10.0 * 1.02, "overshoot: peak {peak}");
    let settle = psis.iter().position(|&p| (p - 10.0).abs() <= 0.5).unwrap();
    assert!(psis[settle..].iter().all(|&p| (p - 10.0).abs() <= 0.5));
    assert!(settle > 5 && settle < 60, "95 % settling {settle} s");
}

#[test]
fn heading_180_deg_change_saturates_the_rudder_and_arrives() {
    let (psis, rudders) = heading_run(0.0, 179.0, 300);
    assert!(rudders.iter().take(5).all(|&d| (d - 25.0).abs() < 1e-9));
    assert!((psis.last().unwrap() - 179.0).abs() < 0.5);
    // 181 deg the other way turns to port.
    let (psis, rudders) = heading_run(0.0, 181.0, 300);
    assert!(rudders[0] < 0.0);
    assert!((psis.last().unwrap() + 179.0).abs() < 0.5);
}

#[test]
fn heading_bad_input_gives_zero_rudder() {
    let ap = HeadingAutopilot::<f32>::nominal();
    let out = ap.step(f32::NAN, 0.0, 0.0);
    assert_eq!(out.rudder, 0.0);
    assert!(out.saturated);
}

/// Depth-plane plant: pitch q' = -1.5 q - 0.3 theta + 0.8 delta_e, depth' = -U theta - v_b
/// (v_b: rise rate from the positive net buoyancy, so level flight needs a nose-down pitch).
struct DepthPlant {
    depth: f64,
    theta: f64,
    q: f64,
    u: f64,
    v_b: f64,
}

impl DepthPlant {
    fn advance(&mut self, elevator: f64, seconds: f64) {
        let n = (seconds * 100.0) as usize;
        let h = seconds / n as f64;
        for _ in 0..n {
            let qd = -1.5 * self.q - 0.3 * self.theta + 0.8 * elevator;
            self.q += h * qd;
            self.theta += h * self.q;
            self.depth += h * (-self.u * self.theta - self.v_b);
            if self.depth < 0.0 {
                self.depth = 0.0;
            }
        }
    }
}

struct DepthLog {
    depth_ft: Vec<f64>,
    pitch_c_deg: Vec<f64>,
    modes: Vec<DepthMode>,
    held: Vec<bool>,
    integrator_deg: Vec<f64>,
    theta_deg: Vec<f64>,
}

fn depth_run(
    ap: &DepthAutopilot<f64>,
    plant: &mut DepthPlant,
    depth_c_ft: f64,
    dive_at: usize,
    seconds: usize,
    st: &mut DepthState<f64>,
) -> DepthLog {
    let mut log = DepthLog {
        depth_ft: vec![],
        pitch_c_deg: vec![],
        modes: vec![],
        held: vec![],
        integrator_deg: vec![],
        theta_deg: vec![],
    };
    for k in 0..seconds {
        let out = ap.step(
            st,
            &DepthInput {
                depth: plant.depth,
                depth_c: depth_c_ft * FT,
                theta: plant.theta,
                q: plant.q,
                dive: k >= dive_at,
            },
        );
        assert!(out.elevator.abs() <= 25.0 * D2R + 1e-12);
        if k < dive_at {
            assert_eq!(out.mode, DepthMode::Surface);
            assert!(
                (out.elevator - 15.0 * D2R).abs() < 1e-12,
                "15 deg up before the dive"
            );
        }
        plant.advance(out.elevator, ap.dt);
        log.depth_ft.push(plant.depth / FT);
        log.pitch_c_deg.push(out.pitch_c / D2R);
        log.modes.push(out.mode);
        log.held.push(out.integrator_held);
        log.integrator_deg.push(out.integrator / D2R);
        log.theta_deg.push(plant.theta / D2R);
    }
    log
}

fn plant_at_surface() -> DepthPlant {
    DepthPlant {
        depth: 0.0,
        theta: 0.0,
        q: 0.0,
        u: 2.572,
        v_b: 0.02,
    }
}

#[test]
fn initial_dive_transition_then_depth_mode_with_integral_logic() {
    let ap = DepthAutopilot::<f64>::nominal(1.0);
    let mut plant = plant_at_surface();
    let mut st = DepthState::default();
    let log = depth_run(&ap, &mut plant, 100.0, 10, 2400, &mut st);
    let first_depth_mode = log
        .modes
        .iter()
        .position(|&m| m == DepthMode::Depth)
        .unwrap();
    assert_eq!(log.modes[10], DepthMode::Transition);
    for k in 10..first_depth_mode {
        assert_eq!(log.modes[k], DepthMode::Transition);
        assert!(log.pitch_c_deg[k].abs() <= 25.0 + 1e-9);
        assert!(log.held[k], "integrator must be null above 10 ft");
        assert_eq!(log.integrator_deg[k], 0.0);
    }
    // The transition saturates the pitch command at -25 deg (nose down) on the dive command.
    assert!((log.pitch_c_deg[10] + 25.0).abs() < 1e-9);
    // Transition ends once deeper than 10 ft (the depth at the previous sample).
    assert!(log.depth_ft[first_depth_mode - 1] > 10.0);
    for k in first_depth_mode..log.modes.len() {
        assert_eq!(log.modes[k], DepthMode::Depth);
        assert!(log.pitch_c_deg[k].abs() <= 10.0 + 1e-9);
        // Held at null exactly while the error exceeds 25 ft (depth is past 10 ft here).
        let err_prev = (100.0 - log.depth_ft[k - 1]).abs();
        assert_eq!(log.held[k], err_prev > 25.0, "sample {k}");
        if log.held[k] {
            assert_eq!(log.integrator_deg[k], 0.0);
        }
    }
    // Type 1: no steady-state error, with a nose-down trim pitch that balances the buoyancy.
    let final_depth = *log.depth_ft.last().unwrap();
    assert!(
        (final_depth - 100.0).abs() < 0.2,
        "final depth {final_depth} ft"
    );
    let trim_pitch = -(plant.v_b / plant.u) / D2R;
    let theta = *log.theta_deg.last().unwrap();
    assert!(
        theta < 0.0 && (theta - trim_pitch).abs() < 0.05,
        "theta {theta}"
    );
    let max_depth = log.depth_ft.iter().cloned().fold(0.0, f64::max);
    assert!(max_depth < 110.0, "overshoot to {max_depth} ft");
}

#[test]
fn without_the_integrator_the_loop_is_type_0() {
    let mut ap = DepthAutopilot::<f64>::nominal(1.0);
    ap.k_i = 0.0;
    let mut plant = plant_at_surface();
    let mut st = DepthState::default();
    let log = depth_run(&ap, &mut plant, 100.0, 0, 1500, &mut st);
    let err = 100.0 - log.depth_ft.last().unwrap();
    // Steady state: K_D e (1 - 1/(1 + ...)) balances the buoyancy: a few feet shallow.
    assert!(err > 1.0, "expected a steady error, got {err} ft");
}

#[test]
fn small_step_is_underdamped_and_settles() {
    let ap = DepthAutopilot::<f64>::nominal(1.0);
    let mut plant = DepthPlant {
        depth: 100.0 * FT,
        theta: -(0.02 / 2.572),
        q: 0.0,
        u: 2.572,
        v_b: 0.02,
    };
    let mut st = DepthState {
        mode: DepthMode::Depth,
        // Trim: theta = -v_b / U needs theta_c = (1.1 / 0.8) theta from the inner loop.
        integrator: (1.1 / 0.8) * -(0.02 / 2.572),
        dived: true,
    };
    let log = depth_run(&ap, &mut plant, 110.0, 0, 1200, &mut st);
    let peak = log.depth_ft.iter().cloned().fold(0.0, f64::max);
    assert!(
        peak > 110.3,
        "integral compensation should overshoot a little: {peak}"
    );
    assert!(peak < 114.0, "overshoot too large: {peak}");
    assert!((log.depth_ft.last().unwrap() - 110.0).abs() < 0.2);
}

#[test]
fn integrator_rectangular_step_and_hold() {
    let ap = DepthAutopilot::<f64>::nominal(1.0);
    let mut st = DepthState {
        mode: DepthMode::Depth,
        integrator: 0.0,
        dived: true,
    };
    let inp = DepthInput {
        depth: 100.0 * FT,
        depth_c: 105.0 * FT,
        theta: 0.0,
        q: 0.0,
        dive: true,
    };
    let out = ap.step(&mut st, &inp);
    assert!(!out.integrator_held);
    assert_eq!(out.integrator, 0.0, "output uses I_k (forward rectangular)");
    let expect = 0.01 * ap.k_d_depth * (5.0 * FT) * 1.0;
    assert!((st.integrator - expect).abs() < 1e-15);
    // Pitch command: K_D e = -0.3 deg/ft * 5 ft = -1.5 deg (nose down to go deeper).
    assert!((out.pitch_c / D2R + 1.5).abs() < 1e-9);
    // Error beyond 25 ft: the integrator is reset to null and stays there.
    let far = DepthInput {
        depth_c: 130.0 * FT,
        ..inp
    };
    let out = ap.step(&mut st, &far);
    assert!(out.integrator_held);
    assert_eq!(st.integrator, 0.0);
    // Shallower than 10 ft: held too, whatever the error.
    st.integrator = 0.01;
    let shallow = DepthInput {
        depth: 8.0 * FT,
        depth_c: 9.0 * FT,
        ..inp
    };
    let out = ap.step(&mut st, &shallow);
    assert!(out.integrator_held && st.integrator == 0.0 && out.integrator == 0.0);
    assert_eq!(
        out.mode,
        DepthMode::Depth,
        "command not deeper than 10 ft: depth mode"
    );
    // The integrator is kept within its limit.
    let mut st = DepthState {
        mode: DepthMode::Depth,
        integrator: 9.99 * D2R,
        dived: true,
    };
    for _ in 0..100 {
        ap.step(&mut st, &inp);
    }
    assert!(st.integrator.abs() <= 10.0 * D2R + 1e-12);
}

#[test]
fn redive_after_popup_uses_transition_mode() {
    let ap = DepthAutopilot::<f64>::nominal(1.0);
    let mut st = DepthState {
        mode: DepthMode::Depth,
        integrator: 0.0,
        dived: true,
    };
    let out = ap.step(
        &mut st,
        &DepthInput {
            depth: 3.0 * FT,
            depth_c: 200.0 * FT,
            theta: 0.0,
            q: 0.0,
            dive: false,
        },
    );
    assert_eq!(out.mode, DepthMode::Transition);
    assert!((out.pitch_c / D2R + 25.0).abs() < 1e-9);
}

#[test]
fn depth_bad_input_leaves_state_and_zeroes_elevator() {
    let ap = DepthAutopilot::<f32>::nominal(1.0);
    let mut st = DepthState {
        mode: DepthMode::Depth,
        integrator: 0.01f32,
        dived: true,
    };
    let before = st;
    let out = ap.step(
        &mut st,
        &DepthInput {
            depth: f32::NAN,
            depth_c: 30.0,
            theta: 0.0,
            q: 0.0,
            dive: true,
        },
    );
    assert!(out.input_fault);
    assert_eq!(out.elevator, 0.0);
    assert_eq!(st, before);
}

#[test]
fn f32_and_f64_dives_agree() {
    let ap64 = DepthAutopilot::<f64>::nominal(1.0);
    let ap32 = DepthAutopilot::<f32>::nominal(1.0);
    let (mut s64, mut s32) = (DepthState::default(), DepthState::<f32>::default());
    let mut plant = plant_at_surface();
    for k in 0..600 {
        let i64_ = DepthInput {
            depth: plant.depth,
            depth_c: 100.0 * FT,
            theta: plant.theta,
            q: plant.q,
            dive: k > 0,
        };
        let o64 = ap64.step(&mut s64, &i64_);
        let o32 = ap32.step(
            &mut s32,
            &DepthInput {
                depth: i64_.depth as f32,
                depth_c: i64_.depth_c as f32,
                theta: i64_.theta as f32,
                q: i64_.q as f32,
                dive: i64_.dive,
            },
        );
        assert_eq!(o64.mode, o32.mode);
        assert!((o64.elevator - o32.elevator as f64).abs() < 1e-4);
        plant.advance(o64.elevator, 1.0);
    }
}

#[test]
fn roll_loop_reduces_a_torque_heel_and_mixes_differentially() {
    let roll = RollAutopilot::<f64>::nominal();
    let mixer = FinMixer {
        fin_limit: 25.0 * D2R,
        roll_on_rudders: false,
    };
    // Roll plant: p' = -0.8 p - 0.6 phi + 1.5 a + torque.
    let run = |closed: bool| {
        let (mut phi, mut p) = (0.0f64, 0.0f64);
        for _ in 0..200 {
            let a = if closed {
                roll.step(phi, 0.0, p).roll
            } else {
                0.0
            };
            for _ in 0..100 {
                let h = 0.01;
                p += h * (-0.8 * p - 0.6 * phi + 1.5 * a + 0.02);
                phi += h * p;
            }
        }
        phi
    };
    let open = run(false);
    let closed = run(true);
    assert!(
        open > 0.0 && closed.abs() < 0.5 * open,
        "open {open}, closed {closed}"
    );
    // Positive roll deflection: port elevator down (-), starboard up (+); rudders untouched.
    let m = mixer.mix(2.0 * D2R, 3.0 * D2R, 1.0 * D2R);
    assert!((m.fins[0] - 2.0 * D2R).abs() < 1e-15 && (m.fins[1] - 2.0 * D2R).abs() < 1e-15);
    assert!((m.fins[2] - 2.0 * D2R).abs() < 1e-15 && (m.fins[3] - 4.0 * D2R).abs() < 1e-15);
    // Roll authority is cut so the elevator command survives at the fin limit.
    let m = mixer.mix(0.0, 24.0 * D2R, 5.0 * D2R);
    assert!(m.roll_limited && (m.roll_applied - 1.0 * D2R).abs() < 1e-12);
    assert!(m.fins.iter().all(|f| f.abs() <= 25.0 * D2R + 1e-12));
    let mixer4 = FinMixer {
        fin_limit: 25.0 * D2R,
        roll_on_rudders: true,
    };
    let m = mixer4.mix(0.0, 0.0, 1.0 * D2R);
    assert!((m.fins[0] + 1.0 * D2R).abs() < 1e-15 && (m.fins[1] - 1.0 * D2R).abs() < 1e-15);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// wrap_pi lands in (-pi, pi] and differs from its input by a whole number of turns.
        #[test]
        fn wrap_is_a_whole_number_of_turns(a in -1.0e4f64..1.0e4) {
            let w = wrap_pi(a);
            let pi = std::f64::consts::PI;
            prop_assert!(w > -pi && w <= pi);
            let turns = (a - w) / std::f64::consts::TAU;
            prop_assert!((turns - turns.round()).abs() < 1e-9);
        }

        /// The rudder is the paper's law whenever it is inside the limit, else the limit.
        #[test]
        fn rudder_is_the_law_or_the_limit(psi in 0.0f64..6.3, psi_c in 0.0f64..6.3, r in -0.3f64..0.3) {
            let ap = HeadingAutopilot::<f64>::nominal();
            let out = ap.step(psi, psi_c, r);
            let law = -0.3 * wrap_pi(psi - psi_c) - 0.3 * r;
            let lim = 25.0 * D2R;
            prop_assert!((out.rudder - law.clamp(-lim, lim)).abs() < 1e-12);
            prop_assert_eq!(out.saturated, law.abs() > lim);
        }

        /// The pitch command never exceeds the mode's limit; the elevator never exceeds 25 deg.
        #[test]
        fn depth_limits_hold(depth_ft in 0.0f64..1500.0, cmd_ft in 0.0f64..1500.0,
                             theta in -0.5f64..0.5, q in -0.2f64..0.2, i in -0.2f64..0.2) {
            let ap = DepthAutopilot::<f64>::nominal(1.0);
            let mut st = DepthState { mode: DepthMode::Depth, integrator: i, dived: true };
            let out = ap.step(&mut st, &DepthInput {
                depth: depth_ft * FT, depth_c: cmd_ft * FT, theta, q, dive: true });
            let lim = match out.mode { DepthMode::Transition => 25.0, _ => 10.0 } * D2R;
            prop_assert!(out.pitch_c.abs() <= lim + 1e-12);
            prop_assert!(out.elevator.abs() <= 25.0 * D2R + 1e-12);
            prop_assert!(st.integrator.abs() <= 10.0 * D2R + 1e-12);
            if out.integrator_held { prop_assert_eq!(st.integrator, 0.0); }
        }
    }
}
