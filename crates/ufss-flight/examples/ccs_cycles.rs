//! Runs N cycles of the flight CCS (`ccs::Ccs::step`, f64, the paper's Phase I settings
//! `CcsConfig::nominal(1.0)`) on synthetic sensor frames, for instruction counting, and prints
//! the sizes of the configured CCS, its state and the mission table:
//! `cargo build --release -p ufss-flight --example ccs_cycles`, then
//! `valgrind --tool=callgrind target/release/examples/ccs_cycles N [LAW [LOOPS [WORD]]]` for
//! two N; the difference of the totals over the difference of N is the cost of one cycle.
//!
//! `WORD` (fourth argument, `f64` default, or `f32`) is the word the CCS flies in: the
//! configuration (and the schedule) is built in f64 and cast to f32 by
//! `CcsConfig::to_word` / `GainSchedule::to_word_into` (validated again there), as the SIL's
//! `--word f32` does, and the frames are rounded to f32 at the CCS's input.
//!
//! `LAW` is the depth law of depth-keeping flight: `classical` (default, the paper's Phase I),
//! `lqg` (the Phase II LQG, fixed gains), `adaptive` (the self-tuning regulator: identifier,
//! supervisor, schedule lookup on a 10 x 10 x 10 grid designed at start-up) or
//! `adaptive-online` (the DARE solved at every batch instead of the table); the Phase II laws
//! use the vehicle-derived model `models/ufss_depth_vehicle.toml` and the controller file
//! `controllers/ufss_depth_vehicle.toml`, written out here (the flight code reads no files).
//! `LOOPS` is `depth` (default) or `depth,heading`: the heading loop flown by the same law
//! on `models/ufss_heading.toml` with the grid of `controllers/ufss_heading.toml` (8 x 14).
//!
//! The mission table is built in code: a 3-leg, 60 km survey at 60 m, and a 4-vertex operating region, so that every cycle runs the screening, the safety checks
//! (region test included), waypoint guidance, the three autopilots, the mixer and the
//! navigation time update. The frames are a vehicle diving to 60 m at 5 kn on a slow
//! heading oscillation, with sensor noise from a cheap LCG, a dropped depth sample every 97
//! cycles, and an OMEGA fix (1.5 nmi CEP) every 600 cycles.
use std::hint::black_box;
use ufss_flight::ccs::{
    Ccs, CcsConfig, CcsState, PerSensor, PositionFix, Reading, Sensor, SensorFrame,
};
use ufss_flight::ident::{Entry, Identifier, LinearModel, ParameterSpec, Settings};
use ufss_flight::lqg::{bryson, design, Plant, Spec};
use ufss_flight::mission::{MissionTable, SpeedCommand, TimedSegment, TimedSetpoint, Waypoint};
use ufss_flight::nav::{offset_position, LatLon};
use ufss_flight::riccati::Options;
use ufss_flight::stc::{
    Adaptive, DepthLaw, DepthSchedule, GainSource, HeadingLaw, HeadingSchedule, HeadingSource,
    LqgLaw, NoSchedule, Reference, ScheduleSource, Signals, Supervisor, HN, HNA, HNC, HNI, HNP, HZ,
};
use ufss_flight::Real;

fn table() -> MissionTable {
    let origin = LatLon::from_deg(36.6, -121.9);
    let at = |n: f64, e: f64| offset_position(&origin, n, e, 0.0);
    let mut t = MissionTable::default();
    t.launch.position = origin;
    t.launch.dive_at_s = 30.0;
    t.launch.speed = SpeedCommand::Knots(5.0);
    t.safety.max_depth_m = 150.0;
    t.safety.time_limit_s = 1.0e9;
    t.safety.min_battery = 0.1;
    t.safety.abort_rpm = 100.0;
    t.popup.depth_m = 1.0;
    t.popup.timeout_s = 600.0;
    for (n, e) in [
        (-5000.0, -5000.0),
        (-5000.0, 65000.0),
        (65000.0, 65000.0),
        (65000.0, -5000.0),
    ] {
        t.safety.region.push(at(n, e)).expect("4 vertices fit");
    }
    for (n, e) in [(0.0, 20000.0), (20000.0, 20000.0), (20000.0, 40000.0)] {
        t.waypoints
            .push(Waypoint {
                position: at(n, e),
                depth_m: 60.0,
                speed: Some(SpeedCommand::Knots(5.0)),
                capture_radius_m: 60.0,
                popup: false,
                probe: None,
            })
            .expect("3 waypoints fit");
    }
    t
}

#[path = "../tests/common/depth_vehicle.rs"]
mod depth_vehicle;
use depth_vehicle::{A, B, H, SIGMA_Z};
// The controller file's grid.
const AXES: [(&str, f64, f64); 3] = [
    ("A12", -1.3, -0.3),
    ("A13", -0.045, -0.008),
    ("B11", -0.6, 0.05),
];
const POINTS: usize = 10;

fn spec() -> Spec<f64, 5, 6, 1, 3> {
    let inf = f64::INFINITY;
    Spec {
        period: 1.0,
        integral: Some(4),
        q: bryson(&[inf, inf, 10.0, inf, 25.0, 250.0]).expect("positive limits"),
        r: [[1.0 / 625.0]],
        process_var: [0.02f64.powi(2), 0.0, 0.0, 0.02f64.powi(2), 0.0],
        measurement_var: SIGMA_Z.map(|s| s * s),
    }
}

fn plant_at(p: &[f64; 3]) -> Plant<f64, 5, 1, 3> {
    let mut pl = Plant { a: A, b: B, h: H };
    pl.a[0][1] = p[0];
    pl.a[0][2] = p[1];
    pl.b[0][0] = p[2];
    pl
}

fn schedule() -> Box<DepthSchedule<f64>> {
    let lv: Vec<Vec<f64>> = AXES
        .iter()
        .map(|&(_, lo, hi)| {
            (0..POINTS)
                .map(|i| lo + (hi - lo) * i as f64 / (POINTS - 1) as f64)
                .collect()
        })
        .collect();
    let mut gains = Vec::new();
    for &a in &lv[0] {
        for &b in &lv[1] {
            for &c in &lv[2] {
                gains.push(
                    design(&plant_at(&[a, b, c]), &spec(), &Options::default())
                        .expect("design")
                        .gains,
                );
            }
        }
    }
    let names: Vec<&str> = AXES.iter().map(|a| a.0).collect();
    let refs: Vec<&[f64]> = lv.iter().map(|v| v.as_slice()).collect();
    Box::new(DepthSchedule::from_parts(&names, &refs, &gains).expect("valid grid"))
}

fn adaptive(gains: GainSource<f64>) -> Adaptive<f64> {
    let mut m = LinearModel::<f64, 5, 1, 3>::zeros();
    (m.a, m.b, m.h) = (A, B, H);
    m.gamma[0][0] = 1.0;
    m.gamma[1][3] = 1.0;
    m.q = [0.02f64.powi(2), 0.02f64.powi(2), 0.0, 0.0, 0.0];
    m.n_w = 2;
    m.r = SIGMA_Z.map(|s| s * s);
    let params = core::array::from_fn(|i| ParameterSpec {
        entry: Entry::parse(AXES[i].0).expect("an entry"),
        initial: [A[0][1], A[0][2], B[0][0]][i],
        sigma: 0.25 * (AXES[i].2 - AXES[i].1),
        tau_s: f64::INFINITY,
    });
    let settings = Settings::paper();
    let ident = Identifier::new(m, params, settings).expect("valid identifier");
    let sigma_max = core::array::from_fn(|i| (AXES[i].2 - AXES[i].1) / (POINTS - 1) as f64);
    let sup = Supervisor::new(sigma_max, (4.0, 25.0), (0.2, 0.5), 30).expect("valid supervisor");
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
    .expect("valid adaptive law")
}

fn lqg_law<S, H>(
    design: &ufss_flight::stc::LoopDesign<f64>,
    base: &CcsConfig<f64, S, H>,
) -> LqgLaw<f64> {
    let signals = Signals::new(
        &["depth", "pitch", "pitch_rate"],
        &["ft", "deg", "deg/s"],
        "deg",
        &design.h,
    )
    .expect("the model's outputs");
    // The controller file's [reference]: a 10 deg dive at the measured speed, 20 s to its rate.
    LqgLaw::new(
        signals,
        1.0,
        base.mixer.fin_limit,
        0.5 * base.depth.integrator_error_limit,
    )
    .and_then(|l| l.with_reference(Reference::DiveSine(10f64.to_radians().sin()), 20.0))
    .expect("valid law")
}

#[path = "../tests/common/heading_model.rs"]
mod heading_model;
use heading_model::SCHEDULE_AXES as HEADING_AXES;

fn heading_spec() -> Spec<f64, HN, HNA, 1, HZ> {
    let inf = f64::INFINITY;
    let w = heading_model::SIGMA_W;
    Spec {
        period: 1.0,
        integral: Some(2),
        q: bryson(&[inf, 5.0, 10.0, 200.0]).expect("positive limits"),
        r: [[1.0 / 625.0]],
        process_var: [w[0] * w[0], w[1] * w[1], 0.0],
        measurement_var: heading_model::SIGMA_Z.map(|s| s * s),
    }
}

fn heading_plant(p: &[f64; 2]) -> Plant<f64, HN, 1, HZ> {
    use heading_model::{A, B, H};
    let mut pl = Plant { a: A, b: B, h: H };
    pl.a[1][1] = p[0];
    pl.b[1][0] = p[1];
    pl
}

fn heading_schedule() -> Box<HeadingSchedule<f64>> {
    let lv: Vec<Vec<f64>> = HEADING_AXES
        .iter()
        .map(|&(_, lo, hi, n)| {
            (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect()
        })
        .collect();
    let mut gains = Vec::new();
    for &a in &lv[0] {
        for &b in &lv[1] {
            let d = design(
                &heading_plant(&[a, b]),
                &heading_spec(),
                &Options::default(),
            );
            gains.push(d.expect("design").gains);
        }
    }
    let names: Vec<&str> = HEADING_AXES.iter().map(|a| a.0).collect();
    let refs: Vec<&[f64]> = lv.iter().map(|v| v.as_slice()).collect();
    Box::new(HeadingSchedule::from_parts(&names, &refs, &gains).expect("valid grid"))
}

type HeadingAdaptive = Adaptive<f64, HN, HNA, HZ, HNP, HNI, HNC>;

fn heading_adaptive(gains: GainSource<f64, HN, HNA, HZ>) -> HeadingAdaptive {
    use heading_model::{A, B, H, SIGMA_W, SIGMA_Z};
    let mut m = LinearModel::<f64, HN, 1, HZ>::zeros();
    (m.a, m.b, m.h) = (A, B, H);
    m.gamma[0][0] = 1.0;
    m.gamma[1][1] = 1.0;
    m.q = [SIGMA_W[0].powi(2), SIGMA_W[1].powi(2), 0.0];
    m.n_w = 2;
    m.r = SIGMA_Z.map(|s| s * s);
    let params = core::array::from_fn(|i| ParameterSpec {
        entry: Entry::parse(HEADING_AXES[i].0).expect("an entry"),
        initial: [A[1][1], B[1][0]][i],
        sigma: 0.25 * (HEADING_AXES[i].2 - HEADING_AXES[i].1),
        tau_s: f64::INFINITY,
    });
    let settings = Settings::paper();
    let ident = Identifier::new(m, params, settings).expect("valid identifier");
    let sigma_max = core::array::from_fn(|i| {
        let (_, lo, hi, n) = HEADING_AXES[i];
        (hi - lo) / (n - 1) as f64
    });
    let sup = Supervisor::new(sigma_max, (4.0, 25.0), (0.2, 0.5), 30).expect("valid supervisor");
    let plant = Plant { a: A, b: B, h: H };
    Adaptive::new(ident, [1.0; 3], plant, sup, 1.0, 2, 300.0, gains).expect("valid law")
}

fn heading_lqg_law(base: &CcsConfig<f64>) -> LqgLaw<f64, HZ> {
    let signals = Signals::for_loop(
        Sensor::Heading,
        None,
        &heading_model::OUTPUTS,
        &heading_model::UNITS,
        "deg",
        &heading_model::H,
    )
    .expect("the model's outputs");
    LqgLaw::new(signals, 1.0, base.mixer.fin_limit, 10f64.to_radians()).expect("valid law")
}

/// The heading law of `which` (the depth law's name).
fn heading_law<'a>(
    which: &str,
    base: &CcsConfig<f64>,
    table: &'a HeadingSchedule<f64>,
) -> HeadingLaw<f64, Option<&'a HeadingSchedule<f64>>> {
    match which {
        "lqg" => {
            let a = heading_adaptive(GainSource::Table);
            let d = a.prior_design(&table).expect("nominal design");
            HeadingLaw::Lqg {
                law: heading_lqg_law(base),
                design: d,
            }
        }
        "adaptive" | "adaptive-online" => {
            let gains = if which == "adaptive" {
                GainSource::Table
            } else {
                GainSource::Online(heading_spec())
            };
            HeadingLaw::Adaptive {
                law: heading_lqg_law(base),
                adapt: heading_adaptive(gains),
                schedule: Some(table),
            }
        }
        _ => HeadingLaw::Classical,
    }
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000);
    let which = std::env::args()
        .nth(2)
        .unwrap_or_else(|| "classical".into());
    let loops = std::env::args().nth(3).unwrap_or_else(|| "depth".into());
    let word = std::env::args().nth(4).unwrap_or_else(|| "f64".into());
    if word != "f64" && word != "f32" {
        eprintln!("word {word:?}: allowed f64, f32");
        return;
    }
    let heading_table = heading_schedule();
    let mut h32 = Box::new(HeadingSchedule::<f32>::empty());
    heading_table
        .to_word_into(&mut h32)
        .expect("the heading table fits f32");
    let base = CcsConfig::<f64>::nominal(1.0);
    let base = match loops.as_str() {
        "depth" => {
            base.with_heading_law(HeadingLaw::<f64, Option<&HeadingSchedule<f64>>>::Classical)
        }
        "depth,heading" => base.with_heading_law(heading_law(&which, &base, &heading_table)),
        other => {
            eprintln!("loops {other:?}: allowed depth, depth,heading");
            return;
        }
    };
    let table = schedule();
    let mut t32 = Box::new(DepthSchedule::<f32>::empty());
    table.to_word_into(&mut t32).expect("the table fits f32");
    match which.as_str() {
        "classical" => fly_in(n, &word, base, NoSchedule, &*h32),
        "lqg" => {
            let a = adaptive(GainSource::Table);
            let d = a.prior_design(&&*table).expect("nominal design");
            let config = base.with_depth_law(DepthLaw::<f64, NoSchedule>::Lqg {
                law: lqg_law(&d, &base),
                design: d,
            });
            fly_in(n, &word, config, NoSchedule, &*h32)
        }
        "adaptive" | "adaptive-online" => {
            let gains = if which == "adaptive" {
                GainSource::Table
            } else {
                GainSource::Online(spec())
            };
            let a = adaptive(gains);
            let d = a.prior_design(&&*table).expect("nominal design");
            let law = DepthLaw::Adaptive {
                law: lqg_law(&d, &base),
                adapt: a,
                schedule: &*table,
            };
            fly_in(n, &word, base.with_depth_law(law), &*t32, &*h32)
        }
        other => eprintln!("law {other:?}: allowed classical, lqg, adaptive, adaptive-online"),
    }
}

/// Flies the f64 configuration in `word`, cast with its tables read from `t32` (depth) and
/// `h32` (heading) in f32.
fn fly_in<
    S: ScheduleSource<f64>,
    H: HeadingSource<f64>,
    S32: ScheduleSource<f32>,
    H32: HeadingSource<f32>,
>(
    n: u64,
    word: &str,
    config: CcsConfig<f64, S, H>,
    t32: S32,
    h32: H32,
) {
    if word == "f32" {
        fly(
            n,
            config
                .to_word(t32, Some(h32))
                .expect("the configuration fits f32"),
        );
    } else {
        fly(n, config);
    }
}

fn fly<T: Real, S: ScheduleSource<T>, H: HeadingSource<T>>(n: u64, config: CcsConfig<T, S, H>) {
    let table = table();
    let ccs = Ccs::new(config, table).expect("valid CCS");
    let mut st = ccs.init().expect("valid launch point");
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut checksum = 0.0;
    for k in 0..n {
        let t = k as f64;
        let depth = (t * 0.5).min(60.0) + 0.1 * noise();
        let psi = (std::f64::consts::FRAC_PI_2 + 0.05 * (t / 60.0).sin() + 0.005 * noise())
            .rem_euclid(std::f64::consts::TAU);
        let frame: SensorFrame<f64> = SensorFrame {
            analog: PerSensor::from_fn(|s| match s {
                Sensor::Speed => Reading::ok(2.572 + 0.02 * noise()),
                Sensor::Heading => Reading::ok(psi),
                Sensor::Depth if k % 97 == 96 => Reading::missing(),
                Sensor::Depth => Reading::ok(depth),
                Sensor::Pitch => Reading::ok(0.01 * noise()),
                Sensor::Roll => Reading::ok(0.002 * noise()),
                Sensor::RollRate | Sensor::PitchRate | Sensor::YawRate => {
                    Reading::ok(0.001 * noise())
                }
                Sensor::Battery => Reading::ok(1.0 - 1e-6 * t),
            }),
            fix: (k % 600 == 599).then(|| PositionFix {
                position: st.nav.position,
                sigma_m: 1.5 * ufss_flight::units::NMI / 1.1774,
            }),
            acoustic: None,
        };
        let (a, tel) = ccs.step(&mut st, black_box(&frame.to_word::<T>()));
        checksum += (a.fins[0] + a.fins[2] + tel.depth_error).wide();
    }
    println!("word {}", T::NAME);
    println!(
        "cycles {n}, mode {:?}, leg {}, depth law mode {:?}, unsafe {}, heading law mode {:?}, \
         unsafe {}, checksum {checksum:.6}",
        st.mode,
        st.guidance.leg,
        st.stc.mode,
        st.stc.adapt.unsafe_count,
        st.stc_heading.mode,
        st.stc_heading.adapt.unsafe_count
    );
    println!(
        "size_of: Ccs<f64> {} B (of which CcsConfig<f64> {} B, MissionTable {} B), \
         CcsState<f64> {} B, SensorFrame<f64> {} B",
        core::mem::size_of::<Ccs<f64>>(),
        core::mem::size_of::<CcsConfig<f64>>(),
        core::mem::size_of::<MissionTable>(),
        core::mem::size_of::<CcsState<f64>>(),
        core::mem::size_of::<SensorFrame<f64>>(),
    );
    println!(
        "size_of table entries: Waypoint {} B, TimedSegment {} B, TimedSetpoint {} B, \
         region vertex (LatLon) {} B",
        core::mem::size_of::<Waypoint>(),
        core::mem::size_of::<TimedSegment>(),
        core::mem::size_of::<TimedSetpoint>(),
        core::mem::size_of::<LatLon>(),
    );
    println!(
        "size_of (f32): Ccs<f32> {} B (CcsConfig<f32> {} B), CcsState<f32> {} B",
        core::mem::size_of::<Ccs<f32>>(),
        core::mem::size_of::<CcsConfig<f32>>(),
        core::mem::size_of::<CcsState<f32>>(),
    );
    println!(
        "size_of Phase II: DepthLaw<f64> {} B, StcState<f64> {} B (AdaptState {} B), \
         DepthSchedule<f64> {} B (not in the config: borrowed); HeadingLaw<f64> {} B, \
         HeadingStcState<f64> {} B, HeadingSchedule<f64> {} B",
        core::mem::size_of::<DepthLaw<f64>>(),
        core::mem::size_of::<ufss_flight::stc::StcState<f64>>(),
        core::mem::size_of::<ufss_flight::stc::AdaptState<f64>>(),
        core::mem::size_of::<DepthSchedule<f64>>(),
        core::mem::size_of::<HeadingLaw<f64>>(),
        core::mem::size_of::<ufss_flight::stc::HeadingStcState<f64>>(),
        core::mem::size_of::<HeadingSchedule<f64>>(),
    );
    println!(
        "size_of Phase II (f32): DepthLaw<f32> {} B, StcState<f32> {} B (AdaptState {} B), \
         DepthSchedule<f32> {} B, SensorFrame<f32> {} B",
        core::mem::size_of::<DepthLaw<f32>>(),
        core::mem::size_of::<ufss_flight::stc::StcState<f32>>(),
        core::mem::size_of::<ufss_flight::stc::AdaptState<f32>>(),
        core::mem::size_of::<DepthSchedule<f32>>(),
        core::mem::size_of::<SensorFrame<f32>>(),
    );
}
