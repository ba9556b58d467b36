//! The flight code's cycles allocate nothing (DESIGN.md, testing: a zero-allocation test
//! around the flight-code cycle): the U-D filter's, and the whole CCS cycle (`Ccs::step`)
//! over a mission of thousands of cycles. The crate is `no_std` without `alloc`, so this also guards
//! against a future dependency that allocates behind the API.

use ufss_flight::ud::{CovarianceFilter, ScalarUpdate, UdFilter};

#[test]
fn ud_cycle_allocates_nothing() {
    let mut f = UdFilter::<f64, 7>::from_diagonal([0.0; 7], [1.0; 7]).unwrap();
    let mut phi = [[0.0; 7]; 7];
    for (i, row) in phi.iter_mut().enumerate() {
        row[i] = 1.0;
        if i + 1 < 7 {
            row[i + 1] = 0.1;
        }
    }
    let g = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    ];
    let h = [
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ];
    let mut out = [ScalarUpdate::default(); 3];
    let info = allocation_counter::measure(|| {
        for k in 0..100 {
            f.predict(&phi, &g, &[0.01, 0.02]).unwrap();
            f.update_vector(
                &[k as f64, 0.1, 0.2],
                &h,
                &[1.0, 0.1, 0.1],
                Some(4.0),
                &mut out,
            )
            .unwrap();
            f.markov_decay(&[5, 6], &[10.0, 20.0], &[1.0, 1.0], 1.0)
                .unwrap();
            f.update_correlated(
                &[0.0, 0.1],
                &h[..2],
                &[1.0, 0.2, 0.2, 1.0],
                None,
                &mut out[..2],
            )
            .unwrap();
        }
    });
    assert_eq!(info.count_total, 0, "the filter cycle allocated");
    assert!(f.x().iter().all(|v| v.is_finite()));
}

mod ccs_cycle {
    use ufss_flight::acoustic::AcousticCommand;
    use ufss_flight::ccs::{
        ActuatorFrame, Ccs, CcsConfig, CcsMode, PerSensor, PositionFix, Reading, Sensor,
        SensorFrame,
    };
    use ufss_flight::guidance::CommandSource;
    use ufss_flight::mission::{MissionTable, SpeedCommand, Waypoint};
    use ufss_flight::nav::{offset_position, LatLon};

    const CYCLES: usize = 4000;

    fn origin() -> LatLon {
        LatLon::from_deg(36.6, -121.9)
    }

    fn table() -> MissionTable {
        let mut t = MissionTable::default();
        t.launch.position = origin();
        t.launch.dive_at_s = 20.0;
        t.launch.speed = SpeedCommand::Rpm(161.1);
        t.launch.ballast_kg = 10.0;
        t.safety.max_depth_m = 100.0;
        t.safety.time_limit_s = 2.0 * 3600.0;
        t.safety.min_battery = 0.2;
        t.safety.abort_rpm = 100.0;
        t.popup.depth_m = 1.0;
        t.popup.timeout_s = 300.0;
        for (n, e, d, popup) in [
            (0.0, 900.0, 30.0, false),
            (800.0, 900.0, 40.0, true),
            (800.0, 0.0, 20.0, false),
        ] {
            t.waypoints
                .push(Waypoint {
                    position: offset_position(&origin(), n, e, 0.0),
                    depth_m: d,
                    speed: Some(SpeedCommand::Knots(5.0)),
                    capture_radius_m: 40.0,
                    popup,
                    probe: None,
                })
                .unwrap();
        }
        t
    }

    /// A kinematic vehicle: speed, heading and depth follow the commands with first-order
    /// lags; enough to take the CCS through every phase of a mission.
    struct Plant {
        pos: LatLon,
        psi: f64,
        r: f64,
        depth: f64,
        theta: f64,
        q: f64,
        u: f64,
    }

    impl Plant {
        fn advance(&mut self, a: &ActuatorFrame<f64>) {
            let rudder = 0.5 * (a.fins[0] + a.fins[1]);
            let elevator = 0.5 * (a.fins[2] + a.fins[3]);
            for _ in 0..10 {
                let h = 0.1;
                self.u += h * (a.rpm * 2.572 / 161.1 - self.u) / 20.0;
                self.r += h * (-self.r + 0.33 * self.u / 2.572 * rudder) / 1.5;
                self.psi += h * self.r;
                let s = (self.u / 2.572).max(0.05);
                self.q += h * s * (-1.5 * self.q - 0.3 * self.theta + 0.8 * elevator);
                self.theta += h * self.q;
                self.depth = (self.depth + h * (-self.u * self.theta - 0.02)).max(0.0);
                let (vn, ve) = (self.u * self.psi.cos(), self.u * self.psi.sin());
                self.pos = offset_position(&self.pos, vn * h, ve * h, -self.depth);
            }
        }

        /// The frame of cycle `k`: a depth dropout every 97 cycles, a wild heading every 131,
        /// a fix near the surface, and acoustic words now and then (a status ping, a new
        /// depth, a damaged word).
        fn frame(&self, k: usize, words: &[(usize, u32)]) -> SensorFrame<f64> {
            let ok = Reading::ok;
            SensorFrame {
                analog: PerSensor::from_fn(|s| match s {
                    Sensor::Speed => ok(self.u),
                    Sensor::Heading if k % 131 == 130 => {
                        ok((self.psi + 2.0).rem_euclid(std::f64::consts::TAU))
                    }
                    Sensor::Heading => ok(self.psi.rem_euclid(std::f64::consts::TAU)),
                    Sensor::Depth if k % 97 == 96 => Reading::missing(),
                    Sensor::Depth => ok(self.depth),
                    Sensor::Pitch => ok(self.theta),
                    Sensor::PitchRate => ok(self.q),
                    Sensor::YawRate => ok(self.r),
                    Sensor::Battery => ok(1.0 - 1e-5 * k as f64),
                    Sensor::Roll | Sensor::RollRate => ok(0.0),
                }),
                fix: (self.depth < 1.2 && k % 5 == 0).then(|| PositionFix {
                    position: offset_position(&self.pos, 4.0, -3.0, 0.0),
                    sigma_m: 10.0,
                }),
                acoustic: words.iter().find(|(at, _)| *at == k).map(|(_, w)| *w),
            }
        }
    }

    /// A whole mission (launch, dive, legs, pop-up with fixes, acoustic commands, screening,
    /// completion) through `Ccs::step`, thousands of cycles, allocates nothing.
    #[test]
    fn a_whole_mission_of_ccs_cycles_allocates_nothing() {
        let ccs = Ccs::<f64>::new(CcsConfig::nominal(1.0), table()).unwrap();
        let mut st = ccs.init().unwrap();
        let words = [
            (300, AcousticCommand::StatusPing.encode().unwrap()),
            (
                400,
                AcousticCommand::NewDepth { depth_m: 25.0 }
                    .encode()
                    .unwrap(),
            ),
            (500, 0xdead_beef),
        ];
        let mut plant = Plant {
            pos: origin(),
            psi: 1.2,
            r: 0.0,
            depth: 0.0,
            theta: 0.0,
            q: 0.0,
            u: 0.0,
        };
        let mut seen = [false; 4];
        let (mut replies, mut fixes, mut screened) = (0, 0, 0);
        let info = allocation_counter::measure(|| {
            for k in 0..CYCLES {
                let (a, tel) = ccs.step(&mut st, &plant.frame(k, &words));
                seen[0] |= tel.mode == CcsMode::Mission;
                seen[1] |= tel.mode == CcsMode::Popup;
                seen[2] |= tel.source == CommandSource::Complete;
                seen[3] |= matches!(tel.mode, CcsMode::Abort(_));
                replies += usize::from(a.transponder.is_some());
                fixes += usize::from(tel.fix.is_some_and(|f| f.accepted));
                screened += usize::from(tel.sensor_faults != 0);
                plant.advance(&a);
            }
        });
        assert_eq!(info.count_total, 0, "the CCS cycle allocated");
        assert_eq!(
            seen,
            [true, true, true, false],
            "mission, pop-up, completion, no abort"
        );
        assert_eq!(replies, 1, "the status ping was answered");
        assert!(
            fixes > 0 && screened > 0,
            "fixes {fixes}, screened {screened}"
        );
    }
}
