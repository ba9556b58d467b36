//! The one fin-mixing law: `FinMixer` in the flight code, behind the vehicle's `Inputs::mix`,
//! checked against hand-worked deflections and against the model's own fin geometry.
use ufss_flight::autopilot::FinMixer;
use ufss_sim::vehicle::dynamics::idx;
use ufss_sim::vehicle::*;

fn close(a: [f64; 4], b: [f64; 4]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15)
}

#[test]
fn open_loop_mixing_is_the_flight_mixer_unlimited() {
    // Hand-worked: rudder 0.10, elevator -0.05, roll 0.02 rad:
    // upper 0.10 - 0.02, lower 0.10 + 0.02, port -0.05 - 0.02, starboard -0.05 + 0.02.
    let want = [0.08, 0.12, -0.07, -0.03];
    assert!(close(Inputs::mix(0.10, -0.05, 0.02), want));
    assert!(close(
        FinMixer::<f64>::unlimited().mix(0.10, -0.05, 0.02).fins,
        want
    ));
    // A NaN command gives no deflection rather than a NaN fin.
    assert_eq!(Inputs::mix(f64::NAN, 0.0, 0.0), [0.0; 4]);
}

#[test]
fn flight_mixer_limits_roll_to_the_margin_left() {
    // Limit 0.2 rad, roll on the elevators only: elevator 0.15 leaves 0.05 for roll.
    let m = FinMixer {
        fin_limit: 0.2,
        roll_on_rudders: false,
    };
    let out = m.mix(0.1, 0.15, 0.1);
    assert!(close(out.fins, [0.1, 0.1, 0.1, 0.2]));
    assert!(out.roll_limited);
    assert!((out.roll_applied - 0.05).abs() < 1e-15);
}

#[test]
fn mixed_commands_move_the_model_the_documented_way() {
    // Positive rudder: starboard yaw (r_dot > 0); positive elevator: nose up (q_dot > 0);
    // positive roll: starboard down (p_dot > 0), at 5 kn trim.
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::uniform(1025.0)).unwrap();
    let tr = trim_level(&d, 2.572, 30.0, 0.0).unwrap();
    let base = d.derivative(0.0, &tr.x, &tr.inputs);
    for (cmd, k) in [
        ((0.05, 0.0, 0.0), idx::R),
        ((0.0, 0.05, 0.0), idx::Q),
        ((0.0, 0.0, 0.05), idx::P),
    ] {
        let mut inp = tr.inputs;
        let add = Inputs::mix(cmd.0, cmd.1, cmd.2);
        for (f, a) in inp.fins.iter_mut().zip(add) {
            *f += a;
        }
        let f = d.derivative(0.0, &tr.x, &inp);
        assert!(f[k] - base[k] > 0.0, "{cmd:?}: {} vs {}", f[k], base[k]);
    }
}
