//! Tests of the identifier on simulated data of the seed paper's depth/pitch model.

use super::*;
use crate::linalg::{mat_vec, phi_psi};
use crate::ud::{CovarianceFilter, CovarianceForm};
use crate::Real;

/// SplitMix64 + Box-Muller: a tiny deterministic normal generator for tests.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// Plausible depth/pitch truth (the values of models/ufss_depth.toml): x = (x1 [deg/s^2],
/// theta-dot [deg/s], theta [deg], h-dot [ft/s], h [ft]), u = elevator [deg].
fn truth_model() -> LinearModel<f64, 5, 1, 3> {
    let mut m = LinearModel::<f64, 5, 1, 3>::zeros();
    m.a = [
        [-1.0, -0.5, -0.08, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-0.002, -0.01, -0.0589, -0.4, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
    ];
    m.b = [[0.04], [0.0], [0.0], [0.0], [0.0]];
    m.gamma[0] = [1.0, 0.0, 0.0, 0.0, 0.0];
    m.gamma[1] = [0.0, 0.0, 0.0, 1.0, 0.0];
    m.n_w = 2;
    m.q = [4e-4, 4e-4, 0.0, 0.0, 0.0];
    m.h = [
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
    ];
    m.r = [0.09, 0.01, 0.0025];
    m
}

struct Data {
    u: [f64; 1],
    z: [f64; 3],
}

/// Simulates `n` seconds at 1 s with a +-5 deg, 60 s period square wave (piecewise-constant
/// input and process noise over the step, exactly the model the filter assumes).
fn simulate(m: &LinearModel<f64, 5, 1, 3>, n: usize, seed: u64) -> std::vec::Vec<Data> {
    let (phi, psi) = phi_psi(&m.a, 1.0).unwrap();
    let mut rng = Rng(seed);
    let mut x = [0.0; 5];
    let mut out = std::vec::Vec::new();
    for k in 0..n {
        let u = if (k / 30) % 2 == 0 { 5.0 } else { -5.0 };
        let mut f = m.b_times(&[u]);
        for j in 0..m.n_w {
            let w = m.q[j].sqrt() * rng.normal();
            for i in 0..5 {
                f[i] += m.gamma[j][i] * w;
            }
        }
        let pf = mat_vec(&psi, &f);
        let px = mat_vec(&phi, &x);
        for i in 0..5 {
            x[i] = px[i] + pf[i];
        }
        let mut z = [0.0; 3];
        for i in 0..3 {
            z[i] = mat_vec(&[m.h[i], [0.0; 5], [0.0; 5], [0.0; 5], [0.0; 5]], &x)[0]
                + m.r[i].sqrt() * rng.normal();
        }
        out.push(Data { u: [u], z });
    }
    out
}

fn settings(scheme: Scheme) -> Settings<f64> {
    Settings {
        scheme,
        ..Settings::paper()
    }
}

fn spec(name: &str, sigma: f64) -> ParameterSpec<f64> {
    ParameterSpec {
        entry: Entry::parse(name).unwrap(),
        initial: 0.0,
        sigma,
        tau_s: 1e5,
    }
}

fn filter_model<T: Real>(m: &LinearModel<f64, 5, 1, 3>) -> LinearModel<T, 5, 1, 3> {
    LinearModel {
        a: m.a.map(|r| r.map(T::lit)),
        b: m.b.map(|r| r.map(T::lit)),
        gamma: m.gamma.map(|r| r.map(T::lit)),
        n_w: m.n_w,
        q: m.q.map(T::lit),
        h: m.h.map(|r| r.map(T::lit)),
        r: m.r.map(T::lit),
    }
}

fn run<T: Real, F: FoldableFilter<T, 7>>(
    id: &Identifier<T, 5, 1, 3, 2, 7>,
    st: &mut IdentifierState<T, F, 5, 1, 3, 2, 7>,
    data: &[Data],
) {
    for d in data {
        id.step(st, &[T::lit(d.u[0])]).unwrap();
        id.measure(st, &d.z.map(|v| Some(T::lit(v)))).unwrap();
    }
}

const X0_VAR: [f64; 5] = [1.0, 1.0, 1.0, 1.0, 1.0];

#[test]
fn batch_ud_identifies_a12_a13_from_zero() {
    let truth = truth_model();
    let data = simulate(&truth, 600, 1);
    let params = [spec("A12", 1.0), spec("A13", 0.3)];
    let id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        params,
        settings(Scheme::BatchSequential),
    )
    .unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    for d in &data {
        id.step(&mut st, &d.u).unwrap();
        if st.steps() % 5 == 0 {
            // a batch time: delta-p was folded into p-bar and reset to 0 (Fig. 9)
            assert_eq!(&st.filter().x()[5..], &[0.0, 0.0]);
            assert_eq!(st.nominal(), &st.estimate());
        }
        id.measure(&mut st, &d.z.map(Some)).unwrap();
    }
    let p = st.estimate();
    let s = st.sigma();
    for (i, t) in [-0.5, -0.08].iter().enumerate() {
        assert!(
            (p[i] - t).abs() < 0.1 * t.abs(),
            "p{i} = {} truth {t}",
            p[i]
        );
        assert!((p[i] - t).abs() < 3.0 * s[i], "p{i} outside 3 sigma");
    }
    assert_eq!(st.folds(), 120);
}

#[test]
fn three_parameters_including_b11() {
    let truth = truth_model();
    let data = simulate(&truth, 900, 7);
    let mut m = filter_model::<f64>(&truth);
    m.b[0][0] = 0.0;
    let params = [spec("A12", 1.0), spec("A13", 0.3), spec("B11", 0.1)];
    let id = Identifier::<f64, 5, 1, 3, 3, 8>::new(m, params, settings(Scheme::BatchSequential))
        .unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    for d in &data {
        id.step(&mut st, &d.u).unwrap();
        id.measure(&mut st, &d.z.map(Some)).unwrap();
    }
    let p = st.estimate();
    for (i, t) in [-0.5, -0.08, 0.04].iter().enumerate() {
        assert!(
            (p[i] - t).abs() < 0.1 * t.abs(),
            "p{i} = {} truth {t}",
            p[i]
        );
    }
}

#[test]
fn per_measurement_and_dense_baselines_identify_clean_data() {
    let truth = truth_model();
    let data = simulate(&truth, 600, 3);
    let params = [spec("A12", 1.0), spec("A13", 0.3)];
    let ekf_id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        params,
        settings(Scheme::PerMeasurement),
    )
    .unwrap();
    let mut ekf = ekf_id.init_ud([0.0; 5], X0_VAR).unwrap();
    run(&ekf_id, &mut ekf, &data);
    assert_eq!(ekf.folds(), 599);
    let dense_id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        params,
        settings(Scheme::BatchSequential),
    )
    .unwrap();
    let mut dense = dense_id
        .init_dense([0.0; 5], X0_VAR, CovarianceForm::Joseph)
        .unwrap();
    run(&dense_id, &mut dense, &data);
    let ud_id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        params,
        settings(Scheme::BatchSequential),
    )
    .unwrap();
    let mut ud = ud_id.init_ud([0.0; 5], X0_VAR).unwrap();
    run(&ud_id, &mut ud, &data);
    for (i, t) in [-0.5, -0.08].iter().enumerate() {
        assert!((ekf.estimate()[i] - t).abs() < 0.1 * t.abs());
        // same algorithm, two covariance mechanizations: equal to rounding in f64
        assert!((dense.estimate()[i] - ud.estimate()[i]).abs() < 1e-8);
    }
}

#[test]
fn rejected_measurement_changes_nothing() {
    let truth = truth_model();
    let data = simulate(&truth, 60, 5);
    let params = [spec("A12", 1.0), spec("A13", 0.3)];
    let id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        params,
        settings(Scheme::BatchSequential),
    )
    .unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    run(&id, &mut st, &data);
    id.step(&mut st, &[5.0]).unwrap();
    let before_x = st.state();
    let before_p = st.estimate();
    let before_f = *st.filter();
    let rep = id.measure(&mut st, &[Some(1e4), None, None]).unwrap();
    assert_eq!(rep.accepted, [Some(false), None, None]);
    assert_eq!(st.rejected(), 1);
    assert_eq!(st.state(), before_x);
    assert_eq!(st.estimate(), before_p);
    assert_eq!(*st.filter(), before_f);
    // a good one beside it is still used
    let hx = st.state()[2];
    let rep = id
        .measure(&mut st, &[Some(1e4), Some(hx + 0.05), None])
        .unwrap();
    assert_eq!(rep.accepted, [Some(false), Some(true), None]);
    assert_ne!(st.state(), before_x);
}

#[test]
fn f32_identifies_close_to_f64() {
    let truth = truth_model();
    let data = simulate(&truth, 600, 11);
    let p64 = {
        let id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
            filter_model(&truth),
            [spec("A12", 1.0), spec("A13", 0.3)],
            settings(Scheme::BatchSequential),
        )
        .unwrap();
        let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
        run(&id, &mut st, &data);
        st.estimate()
    };
    let s32 = Settings::paper();
    let sp = |n: &str, s: f32| ParameterSpec {
        entry: Entry::parse(n).unwrap(),
        initial: 0.0f32,
        sigma: s,
        tau_s: 1e5f32,
    };
    let id = Identifier::<f32, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        [sp("A12", 1.0), sp("A13", 0.3)],
        s32,
    )
    .unwrap();
    let mut st = id.init_ud([0.0; 5], [1.0; 5]).unwrap();
    run(&id, &mut st, &data);
    for i in 0..2 {
        let rel = (st.estimate()[i] as f64 - p64[i]).abs() / p64[i].abs();
        assert!(rel < 0.01, "f32 vs f64 parameter {i}: {rel}");
    }
}

#[test]
fn construction_refuses_bad_structure() {
    let m = filter_model::<f64>(&truth_model());
    let s = settings(Scheme::BatchSequential);
    let e = Identifier::<f64, 5, 1, 3, 2, 7>::new(m, [spec("A12", 1.0), spec("B21", 0.1)], s);
    assert!(e.is_ok(), "B21 is an entry of B (5 x 1)");
    let e = Identifier::<f64, 5, 1, 3, 2, 7>::new(m, [spec("A12", 1.0), spec("B12", 0.1)], s)
        .unwrap_err();
    assert_eq!(
        e,
        IdentError::Parameter {
            index: 1,
            problem: ParameterProblem::NotAnEntry
        }
    );
    let e = Identifier::<f64, 5, 1, 3, 2, 7>::new(m, [spec("A12", 1.0), spec("A12", 0.1)], s)
        .unwrap_err();
    assert!(matches!(
        e,
        IdentError::Parameter {
            problem: ParameterProblem::Duplicate,
            ..
        }
    ));
    let e = Identifier::<f64, 5, 1, 3, 2, 8>::new(m, [spec("A12", 1.0), spec("A13", 0.1)], s)
        .unwrap_err();
    assert_eq!(
        e,
        IdentError::AugmentedSize {
            expected: 7,
            found: 8
        }
    );
    let mut bad = s;
    bad.fine_steps = 0;
    assert!(matches!(
        Identifier::<f64, 5, 1, 3, 2, 7>::new(m, [spec("A12", 1.0), spec("A13", 0.1)], bad),
        Err(IdentError::Settings(_))
    ));
    // the initial state is checked where it is given: when a state is made
    let id =
        Identifier::<f64, 5, 1, 3, 2, 7>::new(m, [spec("A12", 1.0), spec("A13", 0.1)], s).unwrap();
    let mut var = X0_VAR;
    var[3] = 0.0;
    assert_eq!(
        id.init_ud([0.0; 5], var).unwrap_err(),
        IdentError::InitialState { index: 3 }
    );
}

#[test]
fn bad_inputs_leave_state_unchanged() {
    let m = filter_model::<f64>(&truth_model());
    let id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        m,
        [spec("A12", 1.0), spec("A13", 0.3)],
        settings(Scheme::BatchSequential),
    )
    .unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    id.step(&mut st, &[1.0]).unwrap();
    let before = (st.state(), st.estimate(), *st.filter(), st.steps());
    assert_eq!(
        id.step(&mut st, &[f64::NAN]).unwrap_err(),
        IdentError::NonFiniteInput { index: 0 }
    );
    assert_eq!(
        id.measure(&mut st, &[Some(0.0), Some(f64::INFINITY), None])
            .unwrap_err(),
        IdentError::NonFiniteMeasurement { index: 1 }
    );
    assert_eq!(
        before,
        (st.state(), st.estimate(), *st.filter(), st.steps())
    );
}

#[test]
fn fold_keeps_parameter_covariance_then_applies_markov() {
    let m = filter_model::<f64>(&truth_model());
    let mut p = [spec("A12", 1.0), spec("A13", 0.3)];
    p[0].tau_s = 50.0;
    let id =
        Identifier::<f64, 5, 1, 3, 2, 7>::new(m, p, settings(Scheme::BatchSequential)).unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    // Before any measurement, after one batch: var = m^2 sigma^2 + sigma^2 (1 - m^2) = sigma^2.
    for _ in 0..5 {
        id.step(&mut st, &[5.0]).unwrap();
    }
    assert!((st.sigma()[0] - 1.0).abs() < 1e-12);
    // With information, the variance relaxes toward sigma^2 by exactly the Markov law.
    let data = simulate(&truth_model(), 40, 2);
    for d in &data[..39] {
        id.step(&mut st, &d.u).unwrap();
        id.measure(&mut st, &d.z.map(Some)).unwrap();
    }
    // 39 + 5 = 44 steps; the next step ends the 9th batch and folds.
    let v0 = st.sigma()[0].powi(2);
    let x_before = st.estimate();
    id.step(&mut st, &data[39].u).unwrap();
    assert_eq!(st.folds(), 9);
    let mk = (-5.0f64 / 50.0).exp();
    let want = mk * mk * v0 + 1.0 * (1.0 - mk * mk);
    assert!((st.sigma()[0].powi(2) - want).abs() < 1e-9 * want);
    // delta-p (held) was folded into the nominal: estimate unchanged by the fold
    assert!((st.estimate()[0] - x_before[0]).abs() < 1e-15);
    assert_eq!(st.filter().x()[5], 0.0);
}

#[test]
fn entry_names_round_trip() {
    let mut buf = [0u8; 12];
    for (name, m, r, c) in [
        ("A12", Matrix::A, 0, 1),
        ("B11", Matrix::B, 0, 0),
        ("A10,3", Matrix::A, 9, 2),
    ] {
        let e = Entry::parse(name).unwrap();
        assert_eq!(e, Entry::new(m, r, c));
        assert_eq!(e.name(&mut buf), name);
    }
    for bad in ["A1", "C12", "A0,1", "A123", "", "A1,", "Ax2"] {
        assert_eq!(Entry::parse(bad), Err(EntryNameError::Syntax), "{bad}");
    }
}

#[test]
fn identifier_cycle_allocates_nothing() {
    let truth = truth_model();
    let data = simulate(&truth, 100, 21);
    let id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        [spec("A12", 1.0), spec("A13", 0.3)],
        settings(Scheme::BatchSequential),
    )
    .unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    let info = allocation_counter::measure(|| {
        for d in &data {
            id.step(&mut st, &d.u).unwrap();
            id.measure(&mut st, &d.z.map(Some)).unwrap();
        }
    });
    assert_eq!(st.folds(), 20);
    assert_eq!(info.count_total, 0);
}

#[test]
fn one_configuration_drives_independent_states() {
    // The point of the settings/state split: one immutable configuration, two logs, two
    // states; each state ends exactly where a separately built identifier ends, and the
    // configuration is untouched (it is only borrowed).
    let truth = truth_model();
    let logs = [simulate(&truth, 120, 31), simulate(&truth, 120, 32)];
    let params = [spec("A12", 1.0), spec("A13", 0.3)];
    let make = || {
        Identifier::<f64, 5, 1, 3, 2, 7>::new(
            filter_model(&truth),
            params,
            settings(Scheme::BatchSequential),
        )
        .unwrap()
    };
    let shared = make();
    let before = (*shared.model(), *shared.parameters(), *shared.settings());
    let mut a = shared.init_ud([0.0; 5], X0_VAR).unwrap();
    let mut b = shared
        .init_dense([0.0; 5], X0_VAR, CovarianceForm::Joseph)
        .unwrap();
    // interleaved: advancing one state must not disturb the other
    for (da, db) in logs[0].iter().zip(logs[1].iter()) {
        shared.step(&mut a, &da.u).unwrap();
        shared.step(&mut b, &db.u).unwrap();
        shared.measure(&mut a, &da.z.map(Some)).unwrap();
        shared.measure(&mut b, &db.z.map(Some)).unwrap();
    }
    let alone_a = make();
    let mut sa = alone_a.init_ud([0.0; 5], X0_VAR).unwrap();
    run(&alone_a, &mut sa, &logs[0]);
    let alone_b = make();
    let mut sb = alone_b
        .init_dense([0.0; 5], X0_VAR, CovarianceForm::Joseph)
        .unwrap();
    run(&alone_b, &mut sb, &logs[1]);
    assert_eq!(
        (a.estimate(), a.state(), *a.filter(), a.folds()),
        (sa.estimate(), sa.state(), *sa.filter(), sa.folds())
    );
    assert_eq!(
        (b.estimate(), b.state(), *b.filter(), b.folds()),
        (sb.estimate(), sb.state(), *sb.filter(), sb.folds())
    );
    assert_eq!(a.folds(), 24);
    // different data, different estimates: the states really are independent
    assert_ne!(a.estimate(), b.estimate());
    assert_eq!(
        before,
        (*shared.model(), *shared.parameters(), *shared.settings())
    );
}

fn settings_reinit(reinit_after: u32) -> Settings<f64> {
    Settings {
        reinit_after,
        ..settings(Scheme::BatchSequential)
    }
}

/// Runs A12, A13 from zero on `data` (depth offset by `depth_offset_ft`, i.e. a true initial
/// depth the filter's x0 = 0, sigma 1 ft does not admit) and returns (estimate, sigma,
/// rejected, reinits).
fn run_offset(
    data: &[Data],
    depth_offset_ft: f64,
    reinit_after: u32,
) -> ([f64; 2], [f64; 2], u64, u64) {
    let truth = truth_model();
    let id = Identifier::<f64, 5, 1, 3, 2, 7>::new(
        filter_model(&truth),
        [spec("A12", 1.0), spec("A13", 0.3)],
        settings_reinit(reinit_after),
    )
    .unwrap();
    let mut st = id.init_ud([0.0; 5], X0_VAR).unwrap();
    for d in data {
        id.step(&mut st, &d.u).unwrap();
        let mut z = d.z.map(Some);
        z[0] = Some(d.z[0] + depth_offset_ft);
        id.measure(&mut st, &z).unwrap();
    }
    (st.estimate(), st.sigma(), st.rejected(), st.reinits())
}

/// Issue #12, item 4: a nominal state far outside its variance (the true depth 30 ft off
/// x0, sigma 1 ft) locks the gated filter out: without recovery the depth measurement is
/// rejected almost always; with the re-initialization after 5 consecutive rejections it is
/// re-initialized once and the estimates converge as on clean data.
#[test]
fn lockout_is_detected_and_recovered() {
    let data = simulate(&truth_model(), 600, 1);
    let (p0, _, rej0, re0) = run_offset(&data, 30.0, 0);
    assert_eq!(re0, 0);
    assert!(rej0 > 500, "without recovery: {rej0} of 1800 rejected");
    let (p, s, rej, re) = run_offset(&data, 30.0, 5);
    std::println!(
        "locked out: {rej0} of 1800 rejected, estimate {p0:?}; recovered: {rej} rejected, \
         {re} re-initializations, estimate {p:?} sigma {s:?}"
    );
    assert!((1..=3).contains(&re), "reinits {re}");
    assert!(rej < 30, "with recovery: {rej} rejected");
    for (i, t) in [-0.5, -0.08].iter().enumerate() {
        assert!(
            (p[i] - t).abs() < 0.1 * t.abs(),
            "p{i} = {} truth {t}",
            p[i]
        );
        assert!((p[i] - t).abs() < 3.0 * s[i], "p{i} outside 3 sigma");
    }
    // the locked-out run did not get there
    assert!((p0[0] + 0.5).abs() > (p[0] + 0.5).abs() || rej0 > 10 * rej);
}

/// The monitor does not change a run it does not trigger in, bit for bit.
#[test]
fn lockout_monitor_leaves_clean_runs_unchanged() {
    let data = simulate(&truth_model(), 600, 3);
    let off = run_offset(&data, 0.0, 0);
    let on = run_offset(&data, 0.0, 5);
    assert_eq!(on.3, 0);
    assert_eq!(off.0, on.0);
    assert_eq!(off.1, on.1);
    assert_eq!(off.2, on.2);
}

/// The delayed input: whole steps shift the held command exactly; a fraction blends the two
/// commands the step sees, weighted by the time each is seen.
#[test]
fn delayed_input_shifts_and_blends() {
    use super::delayed_input;
    let u = |back: usize| -> f64 { [5.0, 4.0, 3.0, 2.0][back.min(3)] };
    assert_eq!(delayed_input(u, 0.0), 5.0);
    assert_eq!(delayed_input(u, 2.0), 3.0);
    assert!((delayed_input(u, 0.25) - (0.75 * 5.0 + 0.25 * 4.0)).abs() < 1e-12);
    assert!((delayed_input(u, 1.5) - 3.5).abs() < 1e-12);
    // Before the first command the oldest stands in.
    assert_eq!(delayed_input(u, 7.0), 2.0);
}

/// The identifier holds the delayed input: with a delay of 2.5 fine steps it predicts the
/// nominal state exactly as one fed the blended commands without a delay.
#[test]
fn identifier_delays_its_input() {
    let m = filter_model::<f64>(&truth_model());
    let params = [spec("A12", 1.0), spec("A13", 0.1)];
    let base = settings(Scheme::BatchSequential);
    let delayed = Settings {
        input_delay_s: 2.5,
        ..base
    };
    let a = Identifier::<f64, 5, 1, 3, 2, 7>::new(m, params, delayed).unwrap();
    let b = Identifier::<f64, 5, 1, 3, 2, 7>::new(m, params, base).unwrap();
    let mut sa = a.init_ud([0.0; 5], [1.0; 5]).unwrap();
    let mut sb = b.init_ud([0.0; 5], [1.0; 5]).unwrap();
    let cmds = [1.0, -2.0, 0.5, 3.0, 3.0, -1.0, 0.0, 2.0];
    for k in 0..cmds.len() {
        a.step(&mut sa, &[cmds[k]]).unwrap();
        let c = |back: usize| cmds[k.saturating_sub(back)];
        let blended = 0.5 * c(2) + 0.5 * c(3);
        b.step(&mut sb, &[blended]).unwrap();
        for (x, y) in sa.state().iter().zip(sb.state().iter()) {
            assert!((x - y).abs() < 1e-12, "step {k}: {x} vs {y}");
        }
    }
}

/// The input delay is validated: beyond MAX_INPUT_DELAY_STEPS fine steps, negative or NaN
/// is refused by name.
#[test]
fn input_delay_is_validated() {
    let model = filter_model::<f64>(&truth_model());
    let params = [spec("A12", 1.0), spec("A13", 0.1)];
    for delay in [17.5, -0.1, f64::NAN] {
        let s = Settings {
            input_delay_s: delay,
            ..settings(Scheme::BatchSequential)
        };
        let e = Identifier::<f64, 5, 1, 3, 2, 7>::new(model, params, s).unwrap_err();
        assert!(
            matches!(e, IdentError::Settings(m) if m.contains("input_delay_s")),
            "{delay}: {e:?}"
        );
    }
}
