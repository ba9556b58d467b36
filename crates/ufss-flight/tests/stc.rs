//! The Phase II regulator's LQG law (`ufss_flight::stc`) on the linear depth/pitch model in
//! closed loop: depth steps regulated with zero steady error under a buoyancy offset, the
//! bumpless hand-over, the anti-windup, the unit map and its errors, f32.

#![allow(clippy::needless_range_loop)]
use ufss_flight::autopilot::{DepthMode, DepthOutput};
use ufss_flight::ccs::{PerSensor, Sensor};
use ufss_flight::lqg::{bryson, design, zoh, Plant, Spec};
use ufss_flight::riccati::Options;
use ufss_flight::stc::law::reference_input;
use ufss_flight::stc::{
    DepthLaw, DepthSituation, LawError, LoopDesign, LqgLaw, Reason, Reference, Signals, StcMode,
    StcState,
};
use ufss_flight::units::FT;
use ufss_flight::Real;

/// `models/ufss_depth_vehicle.toml` (the 6-DOF UFSS reduced at 5 kn; x1, pitch rate, pitch,
#[path = "common/depth_vehicle.rs"]
mod depth_vehicle;
use depth_vehicle::{A, B, H};
const OUTPUTS: [&str; 3] = ["depth", "pitch", "pitch_rate"];
const UNITS: [&str; 3] = ["ft", "deg", "deg/s"];
const FIN_LIMIT: f64 = 0.4363323129985824; // 25 deg

fn loop_design<T: Real>() -> LoopDesign<T> {
    let inf = f64::INFINITY;
    let q = bryson(&[inf, inf, 10.0, inf, 25.0, 250.0]).unwrap();
    let spec = Spec {
        period: 1.0,
        integral: Some(4),
        q,
        r: [[1.0 / 625.0]],
        process_var: [0.02f64.powi(2), 0.0, 0.0, 0.02f64.powi(2), 0.0],
        measurement_var: [0.32f64.powi(2), 0.1f64.powi(2), 0.05f64.powi(2)],
    };
    let d = design(&Plant { a: A, b: B, h: H }, &spec, &Options::default()).unwrap();
    let c = |v: f64| T::lit(v);
    LoopDesign {
        phi: core::array::from_fn(|r| core::array::from_fn(|j| c(d.phi_a[r][j]))),
        gamma: core::array::from_fn(|r| c(d.gamma_a[r][0])),
        h: core::array::from_fn(|r| core::array::from_fn(|j| c(H[r][j]))),
        gains: ufss_flight::lqg::Gains {
            k: [core::array::from_fn(|j| c(d.gains.k[0][j]))],
            l: core::array::from_fn(|r| core::array::from_fn(|j| c(d.gains.l[r][j]))),
        },
        period: T::one(),
        integral_state: 4,
    }
}

fn law<T: Real>(d: &LoopDesign<T>) -> DepthLaw<T> {
    let signals = Signals::new(&OUTPUTS, &UNITS, "deg", &d.h).unwrap();
    DepthLaw::Lqg {
        law: LqgLaw::new(signals, T::one(), T::lit(FIN_LIMIT), T::lit(5.0)).unwrap(),
        design: *d,
    }
}

/// The linear plant (model units) about a reference depth `D0`, discretized at 0.1 s, with a
/// constant acceleration `bias` (ft/s^2) on the depth rate (a buoyancy offset).
struct LinearVehicle {
    x: [f64; 5],
    phi: [[f64; 5]; 5],
    gamma: [f64; 5],
    psi: [[f64; 5]; 5],
    bias: f64,
}

const D0_FT: f64 = 100.0;

impl LinearVehicle {
    fn new(bias: f64) -> Self {
        let (phi, gamma, psi) = zoh(&A, &B, 0.1).unwrap();
        Self {
            x: [0.0; 5],
            phi,
            gamma: core::array::from_fn(|r| gamma[r][0]),
            psi,
            bias,
        }
    }
    /// One CCS period (1 s) with the elevator `u_rad` held.
    fn advance(&mut self, u_rad: f64) {
        let u = u_rad.to_degrees();
        for _ in 0..10 {
            let mut n = [0.0; 5];
            for r in 0..5 {
                n[r] = self.gamma[r] * u + self.psi[r][3] * self.bias;
                for c in 0..5 {
                    n[r] += self.phi[r][c] * self.x[c];
                }
            }
            self.x = n;
        }
    }
    fn depth_m(&self) -> f64 {
        (D0_FT + self.x[4]) * FT
    }
    fn sensors<T: Real>(&self) -> PerSensor<T> {
        let mut s = PerSensor::splat(T::zero());
        s[Sensor::Depth] = T::lit(self.depth_m());
        s[Sensor::Pitch] = T::lit(self.x[2].to_radians());
        s[Sensor::PitchRate] = T::lit(self.x[1].to_radians());
        s
    }
}

/// The Phase I output the law replaces (depth-keeping mode, the given elevator).
fn phase1<T: Real>(depth_c: T, depth: T, elevator: T) -> DepthOutput<T> {
    DepthOutput {
        elevator,
        error: depth_c - depth,
        mode: DepthMode::Depth,
        ..DepthOutput::default()
    }
}

/// One regulated cycle on the readings `held` at the depth command `depth_c` (m), the Phase I
/// output it replaces in depth-keeping with a zero elevator.
fn cycle(
    law: &DepthLaw<f64>,
    st: &mut StcState<f64>,
    held: &PerSensor<f64>,
    depth_c: f64,
) -> (DepthOutput<f64>, ufss_flight::stc::StcTelemetry<f64>) {
    let s = DepthSituation {
        mission: true,
        held,
        depth_c,
    };
    law.regulate(st, &s, phase1(depth_c, held[Sensor::Depth], 0.0))
}

/// Flies `cycles` CCS cycles at `depth_c_ft`; returns the elevators (rad).
fn fly<T: Real>(
    law: &DepthLaw<T>,
    st: &mut StcState<T>,
    v: &mut LinearVehicle,
    depth_c_ft: f64,
    cycles: usize,
) -> Vec<f64> {
    let mut out = Vec::new();
    for _ in 0..cycles {
        let held = v.sensors::<T>();
        let depth_c = T::lit(depth_c_ft * FT);
        let s = DepthSituation {
            mission: true,
            held: &held,
            depth_c,
        };
        let (o, tel) = law.regulate(st, &s, phase1(depth_c, held[Sensor::Depth], T::zero()));
        assert_eq!(tel.mode, StcMode::Lqg);
        out.push(o.elevator.wide());
        v.advance(o.elevator.wide());
    }
    out
}

#[test]
fn depth_steps_settle_with_zero_error_under_a_buoyancy_offset() {
    let d = loop_design::<f64>();
    let law = law(&d);
    let mut st = StcState::default();
    let mut v = LinearVehicle::new(0.05);
    fly(&law, &mut st, &mut v, D0_FT, 400);
    let e0 = v.x[4];
    // A 10 ft step (within the capture band) under the same offset.
    let u = fly(&law, &mut st, &mut v, D0_FT + 10.0, 600);
    let e1 = v.x[4] - 10.0;
    println!("steady errors: {e0:.2e} ft, after the step {e1:.2e} ft");
    assert!(e0.abs() < 1e-3, "{e0}");
    assert!(e1.abs() < 1e-3, "{e1}");
    assert!(u.iter().all(|e| e.abs() <= FIN_LIMIT + 1e-12));
    // The offset needs a standing elevator: the integral supplies it.
    assert!(u.last().unwrap().abs() > 1e-3);
}

#[test]
fn without_the_offset_the_f32_law_regulates_too() {
    let d = loop_design::<f32>();
    let law = law(&d);
    let mut st = StcState::default();
    let mut v = LinearVehicle::new(0.05);
    fly(&law, &mut st, &mut v, D0_FT + 8.0, 600);
    let e = v.x[4] - 8.0;
    assert!(e.abs() < 0.05, "f32 steady error {e} ft");
}

#[test]
fn the_hand_over_starts_from_the_phase1_elevator() {
    let d = loop_design::<f64>();
    let law = law(&d);
    let mut st = StcState::default();
    let v = LinearVehicle::new(0.0);
    let held = v.sensors::<f64>();
    let depth_c = (D0_FT + 3.0) * FT;
    let s = DepthSituation {
        mission: true,
        held: &held,
        depth_c,
    };
    let p1 = phase1(depth_c, held[Sensor::Depth], 0.1);
    let (o, tel) = law.regulate(&mut st, &s, p1);
    assert_eq!(tel.mode, StcMode::Lqg);
    assert!((o.elevator - 0.1).abs() < 1e-12, "{}", o.elevator);
}

#[test]
fn phase1_flies_outside_depth_keeping_and_beyond_the_band() {
    let d = loop_design::<f64>();
    let law = law(&d);
    let mut st = StcState::default();
    let v = LinearVehicle::new(0.0);
    let held = v.sensors::<f64>();
    let cases = [
        (true, DepthMode::Transition, 2.0, Reason::NotDepthKeeping),
        (false, DepthMode::Depth, 2.0, Reason::NotDepthKeeping),
        (true, DepthMode::Depth, 30.0, Reason::OutsideBand),
    ];
    for (mission, mode, err_ft, reason) in cases {
        let depth_c = (D0_FT + err_ft) * FT;
        let s = DepthSituation {
            mission,
            held: &held,
            depth_c,
        };
        let p1 = DepthOutput {
            mode,
            ..phase1(depth_c, held[Sensor::Depth], 0.2)
        };
        let (o, tel) = law.regulate(&mut st, &s, p1);
        assert_eq!((tel.mode, tel.reason), (StcMode::Phase1, reason));
        assert_eq!(o, p1);
    }
    // Engaged, it stays on up to twice the band (5 m), and leaves beyond.
    let mut stay = |err_m: f64| {
        let depth_c = held[Sensor::Depth] + err_m;
        let s = DepthSituation {
            mission: true,
            held: &held,
            depth_c,
        };
        law.regulate(&mut st, &s, phase1(depth_c, held[Sensor::Depth], 0.0))
            .1
            .mode
    };
    assert_eq!(stay(4.0), StcMode::Lqg);
    assert_eq!(stay(9.0), StcMode::Lqg);
    assert_eq!(stay(10.5), StcMode::Phase1);
    assert_eq!(stay(6.0), StcMode::Phase1);
}

#[test]
fn the_integral_is_held_while_the_fin_limit_is_active() {
    let d = loop_design::<f64>();
    // A wide capture band: a 40 ft step is flown by the LQG, far beyond its linear range.
    let signals = Signals::new(&OUTPUTS, &UNITS, "deg", &d.h).unwrap();
    let law = DepthLaw::Lqg {
        law: LqgLaw::new(signals, 1.0, FIN_LIMIT, 20.0).unwrap(),
        design: d,
    };
    let mut st = StcState::default();
    let mut v = LinearVehicle::new(0.05);
    fly(&law, &mut st, &mut v, D0_FT, 300);
    let (mut held_cycles, mut saturated, mut overshoot) = (0, 0, 0.0f64);
    for _ in 0..600 {
        let (o, tel) = cycle(&law, &mut st, &v.sensors(), (D0_FT + 40.0) * FT);
        assert_eq!(tel.mode, StcMode::Lqg);
        held_cycles += usize::from(tel.integral_held);
        saturated += usize::from(o.elevator_saturated);
        assert!(o.elevator.abs() <= FIN_LIMIT + 1e-12);
        v.advance(o.elevator);
        overshoot = overshoot.max(v.x[4] - 40.0);
    }
    println!(
        "saturated {saturated} cycles, integral held {held_cycles}, overshoot {overshoot:.2} ft"
    );
    assert!(saturated > 0 && held_cycles > 0);
    // The step settles; the overshoot (21 %, the integral's accumulation over the approach,
    // not wind-up at the limit) stays bounded.
    assert!(overshoot < 0.25 * 40.0, "{overshoot}");
    assert!((v.x[4] - 40.0).abs() < 1e-2, "{}", v.x[4]);
}

#[test]
fn the_unit_map_refuses_unknown_outputs_and_units() {
    let h: [[f64; 5]; 3] = H;
    assert_eq!(
        Signals::<f64>::new(&["depth", "pitch", "heave"], &UNITS, "deg", &h).unwrap_err(),
        LawError::UnknownOutput { index: 2 }
    );
    assert_eq!(
        Signals::<f64>::new(&OUTPUTS, &["ft", "ft", "deg/s"], "deg", &h).unwrap_err(),
        LawError::Unit { index: Some(1) }
    );
    assert_eq!(
        Signals::<f64>::new(&OUTPUTS, &UNITS, "ft", &h).unwrap_err(),
        LawError::Unit { index: None }
    );
    assert_eq!(
        Signals::<f64>::new(
            &["pitch_rate", "pitch", "pitch_rate"],
            &["deg/s", "deg", "deg/s"],
            "deg",
            &h
        )
        .unwrap_err(),
        LawError::NoDepth
    );
    // SI files work as well as the paper's units.
    let s = Signals::<f64>::new(&OUTPUTS, &["m", "rad", "rad/s"], "rad", &h).unwrap();
    assert_eq!(s.input_scale(), 1.0);
    assert!((s.output_scale(0) - 1.0).abs() < 1e-15);
    let s = Signals::<f64>::new(&OUTPUTS, &UNITS, "deg", &h).unwrap();
    assert!((s.output_scale(0) - 1.0 / FT).abs() < 1e-12);
    assert!((s.input_scale() - 180.0 / core::f64::consts::PI).abs() < 1e-9);
}

/// A probing signal added after the law (`ccs::fly`, `probe::superpose`) reaches the plant:
/// `DepthLaw::applied` makes the estimator predict with it, `xb = Phi xh + Gamma u_applied`,
/// exactly as if the law had commanded it.
#[test]
fn the_estimator_predicts_with_the_elevator_applied() {
    let d = loop_design::<f64>();
    let law = law(&d);
    let v = LinearVehicle::new(0.0);
    let held = v.sensors::<f64>();
    let depth_c = (D0_FT + 3.0) * FT;
    let s = DepthSituation {
        mission: true,
        held: &held,
        depth_c,
    };
    let p1 = phase1(depth_c, held[Sensor::Depth], 0.1);
    let mut plain = StcState::default();
    let (o, _) = law.regulate(&mut plain, &s, p1);
    let mut probed = plain.clone();
    let probe = 2f64.to_radians();
    law.applied(&mut probed, o.elevator + probe);
    let mut same = plain.clone();
    law.applied(&mut same, o.elevator);
    assert_eq!(same.law.xb, plain.law.xb, "no probe: nothing changes");
    let scale = 1f64.to_degrees(); // the model's elevator is in deg
    for r in 0..5 {
        let want = plain.law.xb[r] + d.gamma[r] * probe * scale;
        assert!(
            (probed.law.xb[r] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "xb[{r}] {} want {want}",
            probed.law.xb[r]
        );
    }
    assert_eq!(probed.law.last_elevator, o.elevator + probe);
    // Phase I flying: the applied elevator is remembered (the next hand-over starts there),
    // the estimate is not touched.
    let classical = DepthLaw::<f64>::Classical;
    let mut st = StcState::default();
    classical.applied(&mut st, 0.3);
    assert_eq!(st.law, StcState::<f64>::default().law);
}

/// The law of [`law`] with a reference moving at `rate_ft_s`, capture band 5 ft.
fn law_with_reference(d: &LoopDesign<f64>, rate_ft_s: f64) -> DepthLaw<f64> {
    let signals = Signals::new(&OUTPUTS, &UNITS, "deg", &d.h).unwrap();
    let law = LqgLaw::new(signals, 1.0, FIN_LIMIT, 5.0 * FT)
        .unwrap()
        .with_reference(Reference::Rate(rate_ft_s * FT), 10.0)
        .unwrap();
    DepthLaw::Lqg { law, design: *d }
}

#[test]
fn the_reference_input_is_the_steady_flight_of_the_reference_rate() {
    let d = loop_design::<f64>();
    let v = 0.8; // ft/s
    let (x, u) = reference_input(&d, v, 4);
    // Phi x + Gamma u = x + h v e_depth, and the depth deviation zero (dense check).
    for r in 0..5 {
        let mut lhs = d.gamma[r] * u;
        for c in 0..5 {
            lhs += d.phi[r][c] * x[c];
        }
        let rhs = x[r] + if r == 4 { d.period * v } else { 0.0 };
        assert!((lhs - rhs).abs() < 1e-12, "row {r}: {lhs} vs {rhs}");
    }
    assert_eq!(x[4], 0.0);
    // The continuous steady state of the model's rows: pitch rate zero, depth rate v.
    assert!(x[1].abs() < 1e-12 && (x[3] - v).abs() < 1e-9, "{x:?}");
    // At rest (and for a non-finite rate) nothing.
    assert_eq!(reference_input(&d, 0.0, 4), ([0.0; 5], 0.0));
    assert_eq!(reference_input(&d, f64::NAN, 4), ([0.0; 5], 0.0));
}

#[test]
fn a_law_with_a_reference_flies_a_depth_change_on_its_reference() {
    let d = loop_design::<f64>();
    let law = law_with_reference(&d, 1.0);
    let mut st = StcState::default();
    let mut v = LinearVehicle::new(0.0);
    fly(&law, &mut st, &mut v, D0_FT, 60);
    // A 50 ft step, far beyond the 5 ft capture band: the law stays engaged and its reference
    // moves toward the command at up to 1 ft per cycle.
    let mut refs = Vec::new();
    let mut errs = Vec::new();
    let mut elevators = Vec::new();
    let mut held = Vec::new();
    for _ in 0..200 {
        let (o, tel) = cycle(&law, &mut st, &v.sensors(), (D0_FT + 50.0) * FT);
        assert_eq!(tel.mode, StcMode::Lqg, "engaged through the change");
        refs.push(tel.reference / FT - D0_FT);
        errs.push(v.x[4] - (tel.reference / FT - D0_FT));
        elevators.push(o.elevator.to_degrees());
        held.push(tel.integral_held);
        v.advance(o.elevator);
    }
    // The reference speeds up at 0.1 ft/s^2 (1 ft/s reached in the 10 s acceleration time),
    // moves at 1 ft/s, slows down as fast and stops at the command, at rest.
    let rates: Vec<f64> = (0..refs.len())
        .map(|k| refs[k] - if k == 0 { 0.0 } else { refs[k - 1] })
        .collect();
    for k in 0..10 {
        assert!(
            (rates[k] - 0.1 * (k + 1) as f64).abs() < 1e-9,
            "{k}: {}",
            rates[k]
        );
    }
    assert!(rates.iter().all(|r| *r <= 1.0 + 1e-12 && *r >= 0.0));
    let arrived = refs.iter().position(|r| *r == 50.0).expect("arrives");
    assert!(rates[..arrived].iter().all(|r| *r > 0.0));
    assert!((55..62).contains(&arrived), "{arrived}");
    for k in 0..arrived {
        assert!(
            held[k],
            "the integral is held while the reference moves ({k})"
        );
    }
    assert!(refs[arrived..].iter().all(|r| *r == 50.0));
    // The reference input keeps the vehicle on the moving reference: on the steady part of
    // the dive the depth follows it within 0.2 ft, the pitch-over's lag dying away (the
    // design model is the plant; without the reference input it would lag by feet).
    let lag = errs[30..arrived - 10]
        .iter()
        .fold(0.0f64, |m, e| m.max(e.abs()));
    println!("largest depth - reference on the steady dive {lag:.4} ft");
    assert!(lag < 0.2, "{lag}");
    // No kick: the elevator moves less than 2.5 deg per cycle, most where the speed-up and the
    // slow-down start and end (the reference input is the steady rate's); the Phase I depth
    // gain alone would ask 15 deg at a 50 ft error.
    let kick = elevators
        .windows(2)
        .fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs()));
    println!("largest elevator change {kick:.3} deg per cycle");
    assert!(kick < 2.5, "{kick} deg per cycle");
    // It arrives: within 0.1 ft of the command at the end; the overshoot (about 2 ft, 4.5 % of
    // the step) is the lag through the slow-down, whose reference input is the steady rate's.
    let overshoot = errs[arrived..].iter().fold(0.0f64, |m, e| m.max(*e));
    println!("overshoot {overshoot:.3} ft");
    assert!(overshoot < 3.0, "{overshoot} ft");
    assert!((v.x[4] - 50.0).abs() < 0.1, "{}", v.x[4]);
}

#[test]
fn a_law_without_a_reference_leaves_the_band_to_phase1_and_a_dive_reference_waits_for_the_speed() {
    let d = loop_design::<f64>();
    let mut st = StcState::default();
    let mut v = LinearVehicle::new(0.0);
    fly(&law(&d), &mut st, &mut v, D0_FT, 10);
    let depth_c = (D0_FT + 50.0) * FT;
    let (_, tel) = cycle(&law(&d), &mut st, &v.sensors(), depth_c);
    assert_eq!(
        (tel.mode, tel.reason),
        (StcMode::Phase1, Reason::OutsideBand)
    );
    // A dive reference moves at the speed times the dive angle's sine (from rest: a tenth of
    // it in the first cycle, the acceleration time being 10 s); without a speed reading it
    // waits.
    let signals = Signals::new(&OUTPUTS, &UNITS, "deg", &d.h).unwrap();
    let dive = LqgLaw::new(signals, 1.0, FIN_LIMIT, 5.0 * FT)
        .unwrap()
        .with_reference(Reference::DiveSine(0.5), 10.0)
        .unwrap();
    let law = DepthLaw::Lqg {
        law: dive,
        design: d,
    };
    let mut st = StcState::default();
    let mut v = LinearVehicle::new(0.0);
    fly(&law, &mut st, &mut v, D0_FT, 10);
    for (speed, moved_ft) in [(f64::NAN, 0.0), (2.0, 0.1 * 2.0 * 0.5 / FT)] {
        let r0 = st.law.depth_c;
        let mut sensors = v.sensors::<f64>();
        sensors[Sensor::Speed] = speed;
        let (_, tel) = cycle(&law, &mut st, &sensors, depth_c);
        assert_eq!(tel.mode, StcMode::Lqg);
        assert!(
            ((tel.reference - r0) / FT - moved_ft).abs() < 1e-9,
            "speed {speed}"
        );
    }
    // A vehicle that does not follow its reference (here a reading 30 ft off it, beyond twice
    // the 5 ft band) is handed back to the Phase I autopilot.
    let mut sensors = v.sensors::<f64>();
    sensors[Sensor::Speed] = 2.0;
    sensors[Sensor::Depth] = st.law.depth_c + 30.0 * FT;
    let (_, tel) = cycle(&law, &mut st, &sensors, depth_c);
    assert_eq!(
        (tel.mode, tel.reason),
        (StcMode::Phase1, Reason::OutsideBand)
    );
    // Refused settings name what is wrong.
    let signals = Signals::new(&OUTPUTS, &UNITS, "deg", &d.h).unwrap();
    let base = LqgLaw::new(signals, 1.0, FIN_LIMIT, 5.0 * FT).unwrap();
    for bad in [
        Reference::Rate(0.0),
        Reference::Rate(-1.0),
        Reference::Rate(f64::INFINITY),
        Reference::DiveSine(1.5),
        Reference::DiveSine(f64::NAN),
    ] {
        assert_eq!(
            base.with_reference(bad, 10.0),
            Err(LawError::Setting("reference rate")),
            "{bad:?}"
        );
    }
}
