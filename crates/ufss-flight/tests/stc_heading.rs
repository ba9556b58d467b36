//! The Phase II regulator on the heading loop (`ufss_flight::stc::HeadingLaw`: the same code
//! as the depth loop's at the heading model's sizes) on the linear heading model of
//! `models/ufss_heading.toml`, with the Phase I heading autopilot beside it: the LQG holds a
//! heading with zero steady error under a constant yaw moment, the heading error wraps at
//! +-180 deg (for the law and for the identifier), the identifier converges on a plant off
//! nominal with the scheduled gains approaching the true-model design, and each fallback
//! condition reverts to Phase I within the cycle, with no unsafe gain application; the f32
//! law across the wrap.

#![allow(clippy::needless_range_loop)]
use ufss_flight::autopilot::{wrap_pi, HeadingAutopilot, HeadingOutput};
use ufss_flight::ccs::{PerSensor, Sensor};
use ufss_flight::ident::{Entry, Identifier, LinearModel, ParameterSpec, Settings};
use ufss_flight::lqg::{bryson, design, zoh, GainSchedule, Plant, Spec};
use ufss_flight::riccati::Options;
use ufss_flight::stc::{
    Adaptive, GainSource, HeadingLaw, HeadingSchedule, HeadingStcState, LoopDesign, LqgLaw, Reason,
    Signals, Situation, StcMode, HN, HNA, HNC, HNI, HNP, HZ,
};

#[path = "common/gains.rs"]
mod gains;
use gains::relative_distance;
#[path = "common/heading_model.rs"]
mod heading_model;
use heading_model::{A, B, H, OUTPUTS, SCHEDULE_AXES as AXES, SIGMA_W, SIGMA_Z, UNITS};
const FIN_LIMIT: f64 = 0.4363323129985824; // 25 deg
const CAPTURE_RAD: f64 = 0.17453292519943295; // 10 deg

type Adapt = Adaptive<f64, HN, HNA, HZ, HNP, HNI, HNC>;

fn entries() -> [Entry; 2] {
    core::array::from_fn(|i| Entry::parse(AXES[i].0).unwrap())
}

/// The controller file's design: Bryson rudder 25 deg, heading 10 deg, yaw rate 5 deg/s,
/// integral 200 deg s; the model's noise.
fn spec() -> Spec<f64, HN, HNA, 1, HZ> {
    let inf = f64::INFINITY;
    Spec {
        period: 1.0,
        integral: Some(2),
        q: bryson(&[inf, 5.0, 10.0, 200.0]).unwrap(),
        r: [[1.0 / 625.0]],
        process_var: [SIGMA_W[0].powi(2), SIGMA_W[1].powi(2), 0.0],
        measurement_var: SIGMA_Z.map(|s| s * s),
    }
}

fn plant_at(p: &[f64; 2]) -> Plant<f64, HN, 1, HZ> {
    let mut pl = Plant { a: A, b: B, h: H };
    for (e, &v) in entries().iter().zip(p) {
        match e.matrix {
            ufss_flight::ident::Matrix::A => pl.a[e.row][e.col] = v,
            ufss_flight::ident::Matrix::B => pl.b[e.row][e.col] = v,
        }
    }
    pl
}

const NOMINAL: [f64; 2] = [A[1][1], B[1][0]];

fn fixed_design(p: &[f64; 2]) -> LoopDesign<f64, HN, HNA, HZ> {
    let d = design(&plant_at(p), &spec(), &Options::default()).unwrap();
    LoopDesign {
        phi: core::array::from_fn(|r| core::array::from_fn(|j| d.phi_a[r][j])),
        gamma: core::array::from_fn(|r| d.gamma_a[r][0]),
        h: H,
        gains: d.gains,
        period: 1.0,
        integral_state: 2,
    }
}

fn schedule() -> Box<HeadingSchedule<f64>> {
    let lv: Vec<Vec<f64>> = (0..2)
        .map(|a| {
            let (_, lo, hi, n) = AXES[a];
            (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect()
        })
        .collect();
    let mut gains = Vec::new();
    for &a in &lv[0] {
        for &b in &lv[1] {
            gains.push(
                design(&plant_at(&[a, b]), &spec(), &Options::default())
                    .unwrap()
                    .gains,
            );
        }
    }
    let names: Vec<&str> = AXES.iter().map(|a| a.0).collect();
    let refs: Vec<&[f64]> = lv.iter().map(|v| v.as_slice()).collect();
    Box::new(GainSchedule::from_parts(&names, &refs, &gains).unwrap())
}

fn lqg_law() -> LqgLaw<f64, HZ> {
    let signals = Signals::for_loop(Sensor::Heading, None, &OUTPUTS, &UNITS, "deg", &H).unwrap();
    LqgLaw::new(signals, 1.0, FIN_LIMIT, CAPTURE_RAD).unwrap()
}

fn adaptive(gains: GainSource<f64, HN, HNA, HZ>) -> Adapt {
    let mut m = LinearModel::<f64, HN, 1, HZ>::zeros();
    m.a = A;
    m.b = B;
    m.h = H;
    m.gamma[0][0] = 1.0;
    m.gamma[1][1] = 1.0;
    m.q[0] = SIGMA_W[0].powi(2);
    m.q[1] = SIGMA_W[1].powi(2);
    m.n_w = 2;
    m.r = SIGMA_Z.map(|s| s * s);
    let params = core::array::from_fn(|i| ParameterSpec {
        entry: entries()[i],
        initial: NOMINAL[i],
        sigma: 0.25 * (AXES[i].2 - AXES[i].1),
        tau_s: f64::INFINITY,
    });
    let settings = Settings::paper();
    let ident = Identifier::new(m, params, settings).unwrap();
    let sigma_max = core::array::from_fn(|i| (AXES[i].2 - AXES[i].1) / (AXES[i].3 - 1) as f64);
    let sup = ufss_flight::stc::Supervisor::new(sigma_max, (4.0, 25.0), (0.2, 0.5), 30).unwrap();
    Adaptive::new(
        ident,
        [1.0; 3],
        Plant { a: A, b: B, h: H },
        sup,
        1.0,
        2,
        300.0,
        gains,
    )
    .unwrap()
}

/// The linear heading plant at parameters `p` (0.1 s steps), its heading `psi0_deg` plus the
/// model's heading state, a constant yaw moment `bias` (deg/s^2 on the yaw rate), sensor
/// noise when `noise`.
struct Vehicle {
    x: [f64; 3],
    psi0_deg: f64,
    phi: [[f64; 3]; 3],
    gamma: [f64; 3],
    psi: [[f64; 3]; 3],
    bias: f64,
    noise: bool,
    rng: u64,
}

impl Vehicle {
    fn new(p: &[f64; 2], psi0_deg: f64, bias: f64, noise: bool) -> Self {
        let pl = plant_at(p);
        let (phi, gamma, psi) = zoh(&pl.a, &pl.b, 0.1).unwrap();
        Self {
            x: [0.0; 3],
            psi0_deg,
            phi,
            gamma: core::array::from_fn(|r| gamma[r][0]),
            psi,
            bias,
            noise,
            rng: 0x9E3779B97F4A7C15,
        }
    }
    /// One CCS period (1 s) with the rudder `u_rad` held.
    fn advance(&mut self, u_rad: f64) {
        let u = u_rad.to_degrees();
        for _ in 0..10 {
            let mut n = [0.0; 3];
            for r in 0..3 {
                n[r] = self.gamma[r] * u + self.psi[r][1] * self.bias;
                for c in 0..3 {
                    n[r] += self.phi[r][c] * self.x[c];
                }
            }
            self.x = n;
        }
    }
    fn normal(&mut self) -> f64 {
        if !self.noise {
            return 0.0;
        }
        let mut u = || {
            self.rng ^= self.rng << 13;
            self.rng ^= self.rng >> 7;
            self.rng ^= self.rng << 17;
            ((self.rng >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
    /// The true heading (deg, unwrapped).
    fn heading_deg(&self) -> f64 {
        self.psi0_deg + self.x[2]
    }
    /// The compass (wrapped to +-180 deg, as the CCS sees it) and the rate gyro.
    fn sensors(&mut self) -> PerSensor<f64> {
        let mut s = PerSensor::splat(0.0);
        let psi = (self.heading_deg() + SIGMA_Z[0] * self.normal()).to_radians();
        s[Sensor::Heading] = wrap_pi(psi);
        s[Sensor::YawRate] = (self.x[1] + SIGMA_Z[1] * self.normal()).to_radians();
        s
    }
}

/// One cycle's record: mode, reason, rudder flown, Phase I's rudder, error (rad).
type Record = (StcMode, Reason, f64, f64, f64);

/// Flies `cycles` cycles at the heading command `psi_c(k)` (rad); `corrupt` may spoil the
/// readings.
fn fly<S: ufss_flight::stc::HeadingSource<f64>>(
    law: &HeadingLaw<f64, S>,
    st: &mut HeadingStcState<f64>,
    v: &mut Vehicle,
    cycles: usize,
    psi_c: impl Fn(usize) -> f64,
    mut corrupt: impl FnMut(usize, &mut PerSensor<f64>),
) -> Vec<Record> {
    let phase1 = HeadingAutopilot::<f64>::nominal();
    let mut out = Vec::new();
    for k in 0..cycles {
        let mut held = v.sensors();
        corrupt(k, &mut held);
        let c = psi_c(k);
        let p1: HeadingOutput<f64> = phase1.step(held[Sensor::Heading], c, held[Sensor::YawRate]);
        let s = Situation {
            mission: true,
            held: &held,
            depth_c: c,
        };
        let (o, tel) = law.regulate(st, &s, p1);
        assert_eq!(tel.adapt.unsafe_count, 0, "cycle {k}: {tel:?}");
        out.push((tel.mode, tel.reason, o.rudder, p1.rudder, o.error));
        v.advance(if o.rudder.is_finite() { o.rudder } else { 0.0 });
    }
    out
}

#[test]
fn the_lqg_holds_heading_with_zero_steady_error_under_a_constant_yaw_moment() {
    let law = HeadingLaw::<f64>::Lqg {
        law: lqg_law(),
        design: fixed_design(&NOMINAL),
    };
    // 0.2 deg/s^2 of yaw moment: about 0.55 deg of rudder to trim it.
    let mut v = Vehicle::new(&NOMINAL, 25.0, 0.2, false);
    let mut st = HeadingStcState::default();
    let log = fly(
        &law,
        &mut st,
        &mut v,
        900,
        |_| 30f64.to_radians(),
        |_, _| {},
    );
    assert!(
        log.iter().all(|r| r.0 == StcMode::Lqg),
        "engaged throughout"
    );
    let err_deg = wrap_pi(v.heading_deg().to_radians() - 30f64.to_radians()).to_degrees();
    println!(
        "steady heading error {err_deg:.2e} deg, rudder {:.3} deg",
        log[899].2.to_degrees()
    );
    assert!(err_deg.abs() < 1e-6, "{err_deg} deg");
    // The trim rudder of the model's steady state (r = 0, v = -B1 u / A11): the yaw moment
    // balanced by the rudder's direct and sway-coupled effect.
    let static_gain = B[1][0] - A[1][0] * B[0][0] / A[0][0];
    let trim_deg = -0.2 / static_gain;
    assert!(
        (log[899].2.to_degrees() - trim_deg).abs() < 1e-6,
        "{trim_deg}"
    );
    // Without the integral state's action the error would stay: its contribution is held.
    assert!(st.law.xi.abs() > 1.0);
}

#[test]
fn the_heading_error_wraps_at_180_deg() {
    let law = HeadingLaw::<f64>::Lqg {
        law: lqg_law(),
        design: fixed_design(&NOMINAL),
    };
    // From 176 deg to a command of 179 deg, then to -177 deg (183 deg): across +-180.
    let mut v = Vehicle::new(&NOMINAL, 176.0, 0.0, false);
    let mut st = HeadingStcState::default();
    let psi_c = |k: usize| if k < 300 { 179f64 } else { -177f64 }.to_radians();
    let log = fly(&law, &mut st, &mut v, 700, psi_c, |_, _| {});
    assert!(
        log.iter().all(|r| r.0 == StcMode::Lqg),
        "engaged throughout"
    );
    let max_rudder = log
        .iter()
        .map(|r| r.2.abs())
        .fold(0.0, f64::max)
        .to_degrees();
    println!(
        "largest rudder {max_rudder:.2} deg (a 4 deg step); final heading {:.4} deg",
        v.heading_deg()
    );
    // The 4 deg step turns the short way (through 180), with the rudder of a 4 deg step.
    assert!(max_rudder < 10.0, "{max_rudder}");
    assert!(
        (v.heading_deg() - 183.0).abs() < 1e-3,
        "{}",
        v.heading_deg()
    );
    // The error the law regulated never jumped by 360 deg.
    assert!(log.iter().all(|r| r.4.abs() < 5f64.to_radians()));
}

/// Square-wave heading command of +-4 deg about 180 deg (period 200 s): every half period
/// the vehicle crosses +-180 deg, where the compass wraps.
fn square_about_180(k: usize) -> f64 {
    wrap_pi((180f64 + if (k / 100) % 2 == 0 { 4.0 } else { -4.0 }).to_radians())
}

#[test]
fn the_identifier_converges_off_nominal_across_the_wrap_and_the_gains_follow() {
    let table = schedule();
    let adapt = adaptive(GainSource::Table);
    let law = HeadingLaw::Adaptive {
        law: lqg_law(),
        adapt,
        schedule: &*table,
    };
    // Yaw damping x1.3, rudder effectiveness x0.7.
    let truth = [1.3 * NOMINAL[0], 0.7 * NOMINAL[1]];
    let mut v = Vehicle::new(&truth, 180.0, 0.0, true);
    let mut st = HeadingStcState::default();
    let mut tel_last = None;
    let mut modes = std::collections::BTreeMap::new();
    let phase1 = HeadingAutopilot::<f64>::nominal();
    for k in 0..3000 {
        let held = v.sensors();
        let c = square_about_180(k);
        let p1 = phase1.step(held[Sensor::Heading], c, held[Sensor::YawRate]);
        let s = Situation {
            mission: true,
            held: &held,
            depth_c: c,
        };
        let (o, tel) = law.regulate(&mut st, &s, p1);
        assert_eq!(tel.adapt.unsafe_count, 0);
        // The identifier never errs at the wrap (a 360 deg jump would be a wild residual).
        assert_ne!(tel.reason, Reason::FilterError, "cycle {k}");
        *modes.entry(tel.mode.name()).or_insert(0) += 1;
        v.advance(o.rudder);
        tel_last = Some(tel);
    }
    let tel = tel_last.unwrap();
    println!("modes {modes:?}");
    println!(
        "estimate {:?} sigma {:?} (truth {truth:?}), rejected {:.3}, NIS {:.2}",
        tel.adapt.estimate, tel.adapt.sigma, tel.adapt.rejected, tel.adapt.nis
    );
    assert!(tel.adapt.rejected < 0.05, "{}", tel.adapt.rejected);
    for i in 0..HNP {
        let span = AXES[i].2 - AXES[i].1;
        assert!(
            (tel.adapt.estimate[i] - truth[i]).abs() < 0.05 * span,
            "parameter {i}: {} vs {}",
            tel.adapt.estimate[i],
            truth[i]
        );
    }
    assert_eq!(tel.mode, StcMode::Adapting);
    let k_of = |p: &[f64; 2]| {
        design(&plant_at(p), &spec(), &Options::default())
            .unwrap()
            .gains
            .k[0]
    };
    let (k_true, k_nom) = (k_of(&truth), k_of(&NOMINAL));
    let (d_in_use, d_nominal) = (
        relative_distance(&tel.k, &k_true),
        relative_distance(&k_nom, &k_true),
    );
    println!("|K - K_true| / |K_true|: in use {d_in_use:.3}, nominal {d_nominal:.3}");
    assert!(d_in_use < 0.5 * d_nominal, "{d_in_use} vs {d_nominal}");
}

fn adaptive_law(table: &HeadingSchedule<f64>) -> HeadingLaw<f64, &HeadingSchedule<f64>> {
    HeadingLaw::Adaptive {
        law: lqg_law(),
        adapt: adaptive(GainSource::Table),
        schedule: table,
    }
}

fn is_fallback(r: Reason) -> bool {
    matches!(
        r,
        Reason::FilterError
            | Reason::NotFinite
            | Reason::OffGrid
            | Reason::Diverging
            | Reason::LockedOut
            | Reason::Unstable
            | Reason::InputFault
    )
}

#[test]
fn a_non_finite_heading_or_yaw_rate_reverts_to_phase1_in_the_same_cycle() {
    let table = schedule();
    let law = adaptive_law(&table);
    let mut st = HeadingStcState::default();
    let mut v = Vehicle::new(&NOMINAL, 10.0, 0.0, true);
    let log = fly(
        &law,
        &mut st,
        &mut v,
        420,
        |_| 12f64.to_radians(),
        |k, h| {
            if k == 300 {
                h[Sensor::YawRate] = f64::NAN;
            }
            if k == 400 {
                h[Sensor::Heading] = f64::NAN;
            }
        },
    );
    assert!(log[299].0.is_lqg(), "{:?}", log[299]);
    for k in [300, 400] {
        let (mode, reason, rudder, phase1, _) = log[k];
        println!("cycle {k}: {} ({})", mode.name(), reason.name());
        assert!(!mode.is_lqg() && is_fallback(reason), "{:?}", log[k]);
        assert!(
            rudder == phase1 || (rudder.is_nan() && phase1.is_nan()),
            "{:?}",
            log[k]
        );
    }
    // The law takes over again after the bad reading.
    assert!(log[330].0.is_lqg(), "{:?}", log[330]);
}

#[test]
fn an_estimate_off_the_grid_reverts_to_phase1_within_the_cycle() {
    let table = schedule();
    let law = adaptive_law(&table);
    let mut st = HeadingStcState::default();
    // Yaw damping 0.3 of nominal (A22 = -0.39): beyond the grid's -0.65.
    let mut v = Vehicle::new(&[0.3 * NOMINAL[0], NOMINAL[1]], 0.0, 0.0, true);
    let log = fly(
        &law,
        &mut st,
        &mut v,
        2000,
        |k| square_about_180(k) + std::f64::consts::PI,
        |_, _| {},
    );
    let first = log
        .iter()
        .position(|r| r.1 == Reason::OffGrid)
        .expect("the estimate leaves the grid");
    println!("off the grid from cycle {first}");
    for (k, r) in log.iter().enumerate() {
        if is_fallback(r.1) {
            assert!(!r.0.is_lqg(), "cycle {k}: {r:?}");
            assert_eq!(r.2, r.3, "cycle {k}: Phase I's rudder in a fallback cycle");
        }
    }
    assert_eq!(log[first].0, StcMode::Fallback);
}

#[test]
fn the_f32_heading_law_holds_heading_too() {
    let d = fixed_design(&NOMINAL);
    let c = |v: f64| v as f32;
    let d32 = LoopDesign::<f32, HN, HNA, HZ> {
        phi: d.phi.map(|r| r.map(c)),
        gamma: d.gamma.map(c),
        h: d.h.map(|r| r.map(c)),
        gains: ufss_flight::lqg::Gains {
            k: d.gains.k.map(|r| r.map(c)),
            l: d.gains.l.map(|r| r.map(c)),
        },
        period: 1.0,
        integral_state: 2,
    };
    let signals =
        Signals::<f32, HZ>::for_loop(Sensor::Heading, None, &OUTPUTS, &UNITS, "deg", &d32.h)
            .unwrap();
    let law = HeadingLaw::<f32>::Lqg {
        law: LqgLaw::new(signals, 1.0, FIN_LIMIT as f32, CAPTURE_RAD as f32).unwrap(),
        design: d32,
    };
    let phase1 = HeadingAutopilot::<f32>::nominal();
    // Across the wrap: from 175 deg to a command of -178 deg (182 deg).
    let mut v = Vehicle::new(&NOMINAL, 175.0, 0.1, false);
    let mut st = ufss_flight::stc::StcState::<f32, HN, HNA, HZ, HNP, HNI>::default();
    let psi_c = (-178f32).to_radians();
    for _ in 0..900 {
        let s64 = v.sensors();
        let held = PerSensor::from_fn(|s| s64[s] as f32);
        let p1 = phase1.step(held[Sensor::Heading], psi_c, held[Sensor::YawRate]);
        let s = Situation {
            mission: true,
            held: &held,
            depth_c: psi_c,
        };
        let (o, tel) = law.regulate(&mut st, &s, p1);
        assert_eq!(tel.mode, StcMode::Lqg);
        v.advance(f64::from(o.rudder));
    }
    let err = v.heading_deg() - 182.0;
    println!("f32: steady heading error {err:.2e} deg");
    assert!(err.abs() < 1e-3, "{err}");
}
