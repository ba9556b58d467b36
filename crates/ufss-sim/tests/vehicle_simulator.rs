//! The `Simulator`'s API: time kept as a step count (exact at whole seconds for a 0.1 s
//! step), and a step the model refuses returned as an error with the simulator unchanged.
use ufss_sim::vehicle::*;

fn ufss() -> Dynamics {
    Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap()
}

#[test]
fn time_is_whole_steps_and_exact_at_whole_seconds() {
    let mut sim = Simulator::at_surface(ufss(), 0.0, 0.1);
    let cmd = Command::mixed(0.0, 0.0, 0.0, 100.0);
    for k in 1..=3000u64 {
        sim.step(&cmd).unwrap();
        assert_eq!(sim.steps(), k);
        if k % 10 == 0 {
            assert_eq!(sim.t(), (k / 10) as f64, "at step {k}");
        }
    }
    // A step that is not a whole fraction of a second: steps times h.
    let mut sim = Simulator::at_surface(ufss(), 0.0, 0.07);
    for _ in 0..3 {
        sim.step(&cmd).unwrap();
    }
    assert_eq!(sim.t(), 3.0 * 0.07);
}

#[test]
fn a_step_to_a_non_finite_state_is_refused_and_changes_nothing() {
    let mut sim = Simulator::at_surface(ufss(), 0.0, 0.1);
    sim.step(&Command::mixed(0.0, 0.0, 0.0, 100.0)).unwrap();
    let (x, act, t) = (*sim.state(), *sim.actuators(), sim.t());
    let e = sim
        .step(&Command::mixed(0.0, 0.0, 0.0, f64::NAN))
        .unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    assert_eq!((*sim.state(), *sim.actuators(), sim.t()), (x, act, t));
    let rec = sim.run(1.0, 1, |_, _| Command::mixed(0.0, 0.0, 0.0, f64::NAN));
    assert!(rec.is_err(), "run stops at the refused step");
}
