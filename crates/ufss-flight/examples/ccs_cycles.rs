//! Runs N cycles of the flight CCS (`ccs::Ccs::step`, f64, the paper's Phase I settings
//! `CcsConfig::nominal(1.0)`) on synthetic sensor frames, for instruction counting, and prints
//! the sizes of the configured CCS, its state and the mission table:
//! `cargo build --release -p ufss-flight --example ccs_cycles`, then
//! `valgrind --tool=callgrind target/release/examples/ccs_cycles N` for two N; the difference
//! of the totals over the difference of N is the cost of one cycle.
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
use ufss_flight::mission::{MissionTable, SpeedCommand, TimedSegment, TimedSetpoint, Waypoint};
use ufss_flight::nav::{offset_position, LatLon};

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

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000);
    let table = table();
    let ccs = Ccs::new(CcsConfig::<f64>::nominal(1.0), table).expect("valid CCS");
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
        let frame = SensorFrame {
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
        let (a, tel) = ccs.step(&mut st, black_box(&frame));
        checksum += a.fins[0] + a.fins[2] + tel.depth_error;
    }
    println!(
        "cycles {n}, mode {:?}, leg {}, checksum {checksum:.6}",
        st.mode, st.guidance.leg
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
}
