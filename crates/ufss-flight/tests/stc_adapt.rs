//! The self-tuning regulator (`ufss_flight::stc`, adaptive part) on the linear depth/pitch
//! model: the supervisor's decision per condition, the identifier converging on a plant off
//! nominal with the scheduled gains approaching the true-model design, each fallback
//! condition reverting to Phase I within the cycle, and no unsafe gain application.

#![allow(clippy::needless_range_loop)]
use ufss_flight::autopilot::{DepthMode, DepthOutput};
use ufss_flight::ccs::{PerSensor, Sensor};
use ufss_flight::ident::{Entry, Identifier, LinearModel, ParameterSpec, Settings};
use ufss_flight::lqg::{bryson, design, zoh, Plant, Spec};
use ufss_flight::riccati::Options;
use ufss_flight::stc::{
    Adaptive, DepthLaw, DepthSchedule, DepthSituation, GainSource, Health, LqgLaw, Reason, Signals,
    StcMode, StcState, Supervisor, DNP,
};
use ufss_flight::units::FT;

#[path = "common/gains.rs"]
mod gains;
use gains::relative_distance;
#[path = "common/depth_vehicle.rs"]
mod depth_vehicle;
use depth_vehicle::{A, B, H, SIGMA_Z};
const AXES: [(&str, f64, f64, usize); 3] = [
    ("A12", -1.3, -0.3, 6),
    ("A13", -0.045, -0.015, 4),
    ("B11", -0.6, 0.05, 6),
];
const FIN_LIMIT: f64 = 0.4363323129985824;

fn entries() -> [Entry; 3] {
    core::array::from_fn(|i| Entry::parse(AXES[i].0).unwrap())
}

fn spec() -> Spec<f64, 5, 6, 1, 3> {
    let inf = f64::INFINITY;
    Spec {
        period: 1.0,
        integral: Some(4),
        q: bryson(&[inf, inf, 10.0, inf, 25.0, 250.0]).unwrap(),
        r: [[1.0 / 625.0]],
        process_var: [0.02f64.powi(2), 0.0, 0.0, 0.02f64.powi(2), 0.0],
        measurement_var: SIGMA_Z.map(|s| s * s),
    }
}

fn plant_at(p: &[f64; 3]) -> Plant<f64, 5, 1, 3> {
    let mut pl = Plant { a: A, b: B, h: H };
    for (e, &v) in entries().iter().zip(p) {
        match e.matrix {
            ufss_flight::ident::Matrix::A => pl.a[e.row][e.col] = v,
            ufss_flight::ident::Matrix::B => pl.b[e.row][e.col] = v,
        }
    }
    pl
}

fn levels(a: usize) -> Vec<f64> {
    let (_, lo, hi, n) = AXES[a];
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

fn schedule() -> Box<DepthSchedule<f64>> {
    let lv: Vec<Vec<f64>> = (0..3).map(levels).collect();
    let mut gains = Vec::new();
    for &a in &lv[0] {
        for &b in &lv[1] {
            for &c in &lv[2] {
                gains.push(
                    design(&plant_at(&[a, b, c]), &spec(), &Options::default())
                        .unwrap()
                        .gains,
                );
            }
        }
    }
    let names: Vec<&str> = AXES.iter().map(|a| a.0).collect();
    let refs: Vec<&[f64]> = lv.iter().map(|v| v.as_slice()).collect();
    Box::new(DepthSchedule::from_parts(&names, &refs, &gains).unwrap())
}

fn adaptive(gains: GainSource<f64>) -> Adaptive<f64> {
    let mut m = LinearModel::<f64, 5, 1, 3>::zeros();
    m.a = A;
    m.b = B;
    m.h = H;
    m.gamma[0][0] = 1.0;
    m.gamma[1][3] = 1.0;
    m.q[0] = 0.02f64.powi(2);
    m.q[1] = 0.02f64.powi(2);
    m.n_w = 2;
    m.r = SIGMA_Z.map(|s| s * s);
    let params = core::array::from_fn(|i| ParameterSpec {
        entry: entries()[i],
        initial: [A[0][1], A[0][2], B[0][0]][i],
        sigma: 0.25 * (AXES[i].2 - AXES[i].1),
        tau_s: f64::INFINITY,
    });
    let settings = Settings::paper();
    let ident = Identifier::new(m, params, settings).unwrap();
    let sigma_max = core::array::from_fn(|i| (AXES[i].2 - AXES[i].1) / (AXES[i].3 - 1) as f64);
    let sup = Supervisor::new(sigma_max, (4.0, 25.0), (0.2, 0.5), 30).unwrap();
    Adaptive::new(
        ident,
        [1.0; 5],
        Plant { a: A, b: B, h: H },
        sup,
        1.0,
        4,
        300.0,
        gains,
    )
    .unwrap()
}

fn law(adapt: &Adaptive<f64>, s: &DepthSchedule<f64>) -> LqgLaw<f64> {
    let d = adapt.prior_design(&s).unwrap();
    let signals = Signals::new(
        &["depth", "pitch", "pitch_rate"],
        &["ft", "deg", "deg/s"],
        "deg",
        &d.h,
    )
    .unwrap();
    LqgLaw::new(signals, 1.0, FIN_LIMIT, 5.0).unwrap()
}

/// The linear plant at true parameters `p`, 0.1 s steps, a buoyancy-like bias, sensor noise.
struct Vehicle {
    x: [f64; 5],
    phi: [[f64; 5]; 5],
    gamma: [f64; 5],
    psi: [[f64; 5]; 5],
    rng: u64,
}

impl Vehicle {
    fn new(p: &[f64; 3]) -> Self {
        let pl = plant_at(p);
        let (phi, gamma, psi) = zoh(&pl.a, &pl.b, 0.1).unwrap();
        Self {
            x: [0.0; 5],
            phi,
            gamma: core::array::from_fn(|r| gamma[r][0]),
            psi,
            rng: 0x9E3779B97F4A7C15,
        }
    }
    fn advance(&mut self, u_rad: f64) {
        let u = u_rad.to_degrees();
        for _ in 0..10 {
            let mut n = [0.0; 5];
            for r in 0..5 {
                n[r] = self.gamma[r] * u + self.psi[r][3] * 0.02;
                for c in 0..5 {
                    n[r] += self.phi[r][c] * self.x[c];
                }
            }
            self.x = n;
        }
    }
    /// A standard normal deviate (Box-Muller on xorshift64).
    fn normal(&mut self) -> f64 {
        let mut u = || {
            self.rng ^= self.rng << 13;
            self.rng ^= self.rng >> 7;
            self.rng ^= self.rng << 17;
            ((self.rng >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
    fn sensors(&mut self) -> PerSensor<f64> {
        let mut s = PerSensor::splat(0.0);
        s[Sensor::Depth] = (100.0 + self.x[4] + SIGMA_Z[0] * self.normal()) * FT;
        s[Sensor::Pitch] = (self.x[2] + SIGMA_Z[1] * self.normal()).to_radians();
        s[Sensor::PitchRate] = (self.x[1] + SIGMA_Z[2] * self.normal()).to_radians();
        s
    }
}

fn phase1(depth_c: f64, depth: f64) -> DepthOutput<f64> {
    DepthOutput {
        elevator: 0.0,
        error: depth_c - depth,
        mode: DepthMode::Depth,
        ..DepthOutput::default()
    }
}

/// Depth command: 100 ft plus a 6 ft square wave of period 200 s (the excitation of the
/// depth changes a mission makes).
fn depth_c_m(k: usize) -> f64 {
    (100.0 + if (k / 100) % 2 == 0 { 3.0 } else { -3.0 }) * FT
}

#[test]
fn the_identifier_converges_off_nominal_and_the_gains_approach_the_true_design() {
    let table = schedule();
    let adapt = adaptive(GainSource::Table);
    let law = DepthLaw::Adaptive {
        law: law(&adapt, &table),
        adapt,
        schedule: &*table,
    };
    let truth = [-0.6, -0.025, -0.25];
    let mut v = Vehicle::new(&truth);
    let mut st = StcState::default();
    let mut modes = std::collections::BTreeMap::new();
    let mut last = None;
    for k in 0..3000 {
        let held = v.sensors();
        let depth_c = depth_c_m(k);
        let s = DepthSituation {
            mission: true,
            held: &held,
            depth_c,
        };
        let (o, tel) = law.regulate(&mut st, &s, phase1(depth_c, held[Sensor::Depth]));
        *modes.entry(tel.mode.name()).or_insert(0) += 1;
        assert_eq!(tel.adapt.unsafe_count, 0);
        v.advance(o.elevator);
        last = Some(tel);
    }
    let tel = last.unwrap();
    println!("modes {modes:?}");
    println!(
        "estimate {:?} sigma {:?} (truth {truth:?})",
        tel.adapt.estimate, tel.adapt.sigma
    );
    for i in 0..DNP {
        let span = AXES[i].2 - AXES[i].1;
        assert!(
            (tel.adapt.estimate[i] - truth[i]).abs() < 0.1 * span,
            "parameter {i}: {} vs {}",
            tel.adapt.estimate[i],
            truth[i]
        );
    }
    assert_eq!(tel.mode, StcMode::Adapting);
    let k_true = design(&plant_at(&truth), &spec(), &Options::default())
        .unwrap()
        .gains
        .k[0];
    let k_nom = design(
        &plant_at(&[A[0][1], A[0][2], B[0][0]]),
        &spec(),
        &Options::default(),
    )
    .unwrap()
    .gains
    .k[0];
    let (d_in_use, d_nominal) = (
        relative_distance(&tel.k, &k_true),
        relative_distance(&k_nom, &k_true),
    );
    println!("|K - K_true| / |K_true|: in use {d_in_use:.3}, nominal {d_nominal:.3}");
    assert!(d_in_use < 0.5 * d_nominal, "{d_in_use} vs {d_nominal}");
}

fn health() -> Health<f64> {
    Health {
        filter_error: false,
        estimate: [-0.8, -0.03, -0.37],
        sigma: [0.01; 3],
        off_grid: false,
        cycles: 30,
        nis: 1.0,
        rejected: 0.0,
        candidate_stable: true,
        held_stable: true,
    }
}

#[test]
fn the_supervisor_names_every_condition() {
    use ufss_flight::stc::Decision::*;
    let sup = Supervisor::new([0.2, 0.01, 0.13], (4.0, 25.0), (0.2, 0.5), 30).unwrap();
    let h = health();
    assert_eq!(sup.decide(&h), Adapt);
    let cases: [(Health<f64>, ufss_flight::stc::Decision); 12] = [
        (
            Health {
                filter_error: true,
                ..h
            },
            Fallback(Reason::FilterError),
        ),
        (
            Health {
                estimate: [f64::NAN, 0.0, 0.0],
                ..h
            },
            Fallback(Reason::NotFinite),
        ),
        (
            Health {
                sigma: [0.0, f64::INFINITY, 0.0],
                ..h
            },
            Fallback(Reason::NotFinite),
        ),
        (
            Health {
                off_grid: true,
                ..h
            },
            Fallback(Reason::OffGrid),
        ),
        (Health { nis: 30.0, ..h }, Fallback(Reason::Diverging)),
        (Health { nis: f64::NAN, ..h }, Fallback(Reason::Diverging)),
        (Health { rejected: 0.6, ..h }, Fallback(Reason::LockedOut)),
        (Health { cycles: 3, ..h }, Hold(Reason::WarmingUp)),
        (
            Health {
                sigma: [0.3, 0.001, 0.01],
                ..h
            },
            Hold(Reason::SigmaHigh),
        ),
        (Health { nis: 5.0, ..h }, Hold(Reason::Unhealthy)),
        (
            Health {
                candidate_stable: false,
                ..h
            },
            Hold(Reason::CandidateUnstable),
        ),
        (
            Health {
                candidate_stable: false,
                held_stable: false,
                ..h
            },
            Fallback(Reason::Unstable),
        ),
    ];
    for (h, want) in cases {
        assert_eq!(sup.decide(&h), want, "{h:?}");
    }
    // Holding gains that do not stabilize the current model is not allowed either.
    assert_eq!(
        sup.decide(&Health {
            sigma: [1.0; 3],
            held_stable: false,
            ..h
        }),
        Fallback(Reason::Unstable)
    );
    assert!(Supervisor::new([0.0, 1.0, 1.0], (4.0, 25.0), (0.2, 0.5), 30).is_err());
    assert!(Supervisor::new([1.0; 3], (30.0, 25.0), (0.2, 0.5), 30).is_err());
    assert!(Supervisor::new([1.0; 3], (4.0, 25.0), (0.2, 1.5), 30).is_err());
    assert!(Supervisor::new([1.0; 3], (4.0, 25.0), (0.2, 0.5), 0).is_err());
}

/// Flies the adaptive law with its gains from `gains` (the table: [`schedule`]) from rest on
/// the plant with the parameters `truth` for `cycles` cycles; `corrupt(k, &mut held)` may
/// spoil the readings the law sees. Returns per cycle (mode, reason, elevator flown, Phase
/// I's elevator).
fn fly(
    gains: GainSource<f64>,
    truth: &[f64; 3],
    cycles: usize,
    mut corrupt: impl FnMut(usize, &mut PerSensor<f64>),
) -> Vec<(StcMode, Reason, f64, f64)> {
    let table = schedule();
    let adapt = adaptive(gains);
    let law = DepthLaw::Adaptive {
        law: law(&adapt, &table),
        adapt,
        schedule: &*table,
    };
    let st = &mut StcState::default();
    let mut v = Vehicle::new(truth);
    let mut out = Vec::new();
    for k in 0..cycles {
        let mut held = v.sensors();
        corrupt(k, &mut held);
        let depth_c = depth_c_m(k);
        let s = DepthSituation {
            mission: true,
            held: &held,
            depth_c,
        };
        let p1 = DepthOutput {
            elevator: 0.05,
            ..phase1(depth_c, held[Sensor::Depth])
        };
        let (o, tel) = law.regulate(st, &s, p1);
        assert_eq!(tel.adapt.unsafe_count, 0, "cycle {k}: {tel:?}");
        out.push((tel.mode, tel.reason, o.elevator, p1.elevator));
        let u = if o.elevator.is_finite() {
            o.elevator
        } else {
            0.0
        };
        v.advance(u);
    }
    out
}

#[test]
fn a_non_finite_reading_reverts_to_phase1_in_the_same_cycle() {
    let log = fly(GainSource::Table, &[-0.8, -0.03, -0.35], 400, |k, h| {
        if k == 300 {
            h[Sensor::Pitch] = f64::NAN;
        }
    });
    assert!(log[299].0.is_lqg(), "{:?}", log[299]);
    let (mode, reason, elevator, phase1) = log[300];
    assert_eq!((mode, reason), (StcMode::Fallback, Reason::FilterError));
    assert_eq!(elevator, phase1);
    // The identifier refused the cycle and went on; the LQG flies again afterwards.
    println!("{:?}", &log[298..320]);
    assert!(log[310..].iter().any(|l| l.0.is_lqg()));
}

#[test]
fn a_filter_locking_itself_out_reverts_to_phase1() {
    // From cycle 200, every pitch-rate reading is a wild point (+-20 deg/s): the gate
    // rejects them, one output of three.
    let log = fly(GainSource::Table, &[-0.8, -0.03, -0.35], 400, |k, h| {
        if k >= 200 {
            h[Sensor::PitchRate] = 20f64.to_radians() * if k % 2 == 0 { 1.0 } else { -1.0 };
        }
    });
    let first = log
        .iter()
        .position(|l| l.0 == StcMode::Fallback)
        .expect("a fallback");
    println!("first fallback at cycle {first}: {:?}", log[first]);
    assert!(first >= 200);
    assert!(matches!(
        log[first].1,
        Reason::LockedOut | Reason::Diverging
    ));
    assert_eq!(log[first].2, log[first].3);
}

#[test]
fn an_estimate_off_the_grid_reverts_to_phase1() {
    // A plant whose pitch stiffness A12 is beyond the grid's end (-1.3).
    let log = fly(GainSource::Table, &[-2.5, -0.03, -0.35], 1500, |_, _| {});
    let off = log
        .iter()
        .position(|l| l.1 == Reason::OffGrid)
        .expect("off the grid");
    println!("off the grid from cycle {off}");
    assert_eq!(log[off].0, StcMode::Fallback);
    assert_eq!(log[off].2, log[off].3);
}

#[test]
fn the_online_synthesis_adapts_from_verified_designs() {
    let truth = [-0.6, -0.025, -0.25];
    let log = fly(GainSource::Online(spec()), &truth, 2000, |_, _| {});
    assert!(log.iter().any(|l| l.0 == StcMode::Adapting));
    let k_true = design(&plant_at(&truth), &spec(), &Options::default())
        .unwrap()
        .gains
        .k[0];
    println!("true K {k_true:?}");
}
