//! Phase II design and the gain schedule: discretization against a series reference, the
//! integral state's type-1 property against a constant (buoyancy-like) disturbance,
//! interpolation exactness, clamping flags and table errors.

#![allow(clippy::needless_range_loop)]
use ufss_flight::lqg::{
    augment_integral, bryson, design, zoh, Clamp, DesignError, Designer, GainSchedule, Gains,
    Plant, ScheduleError, Spec,
};
use ufss_flight::riccati::{Options, RiccatiError};

/// The nominal depth/pitch model of `python/ufss/data/models/ufss_depth.toml` (seed paper
/// eq. (1); states x1, pitch rate, pitch, depth rate, depth; deg, ft, s).
const A: [[f64; 5]; 5] = [
    [-11.564649, -8.043377, -0.319678, 0.0, 0.0],
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
    [-0.058782, -0.129303, -0.023765, -0.154180, 0.0],
    [0.0, 0.0, 0.0, 1.0, 0.0],
];
const B: [[f64; 1]; 5] = [[2.534855], [0.0], [0.0], [0.0], [0.0]];
const H: [[f64; 5]; 3] = [
    [0.0, 0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
];
const DEPTH: usize = 4;

fn spec(integral: bool) -> Spec<f64, 5, 6, 1, 3> {
    // Bryson: pitch 10 deg, depth 25 ft, integral 250 ft s, elevator 25 deg.
    let inf = f64::INFINITY;
    let q = bryson(&[
        inf,
        inf,
        10.0,
        inf,
        25.0,
        if integral { 250.0 } else { inf },
    ])
    .unwrap();
    Spec {
        period: 1.0,
        integral: integral.then_some(DEPTH),
        q,
        r: [[1.0 / 625.0]],
        process_var: [0.02f64.powi(2), 0.0, 0.0, 0.02f64.powi(2), 0.0],
        measurement_var: [0.32f64.powi(2), 0.1f64.powi(2), 0.05f64.powi(2)],
    }
}

fn plant() -> Plant<f64, 5, 1, 3> {
    Plant { a: A, b: B, h: H }
}

/// exp(A h) and int_0^h exp(A s) ds B by the Taylor series with 2^10 squarings.
fn series(h: f64) -> ([[f64; 5]; 5], [f64; 5]) {
    let s = 10;
    let hs = h / f64::from(1u32 << s);
    let mut phi = [[0.0; 5]; 5];
    let mut psi = [[0.0; 5]; 5];
    let mut term = [[0.0; 5]; 5];
    for i in 0..5 {
        term[i][i] = 1.0;
    }
    for k in 0..30 {
        for i in 0..5 {
            for j in 0..5 {
                phi[i][j] += term[i][j];
                psi[i][j] += term[i][j] * hs / (k as f64 + 1.0);
            }
        }
        let mut next = [[0.0; 5]; 5];
        for i in 0..5 {
            for j in 0..5 {
                for l in 0..5 {
                    next[i][j] += term[i][l] * A[l][j] * hs / (k as f64 + 1.0);
                }
            }
        }
        term = next;
    }
    for _ in 0..s {
        let mut p2 = [[0.0; 5]; 5];
        let mut s2 = psi;
        for i in 0..5 {
            for j in 0..5 {
                for l in 0..5 {
                    p2[i][j] += phi[i][l] * phi[l][j];
                    s2[i][j] += phi[i][l] * psi[l][j];
                }
            }
        }
        phi = p2;
        psi = s2;
    }
    let mut g = [0.0; 5];
    for i in 0..5 {
        for l in 0..5 {
            g[i] += psi[i][l] * B[l][0];
        }
    }
    (phi, g)
}

#[test]
fn zero_order_hold_matches_the_series() {
    let (phi, gamma, _) = zoh(&A, &B, 1.0).unwrap();
    let (rphi, rg) = series(1.0);
    for i in 0..5 {
        for j in 0..5 {
            assert!((phi[i][j] - rphi[i][j]).abs() < 1e-12, "{i} {j}");
        }
        assert!((gamma[i][0] - rg[i]).abs() < 1e-12, "{i}");
    }
    assert_eq!(zoh(&A, &B, 0.0).unwrap_err(), DesignError::Period);
}

/// The closed loop (LQ with full state, or LQG with the current estimator) under a constant
/// disturbance entering the depth rate's derivative (a buoyancy offset, ft/s^2); returns the
/// depth after `steps` periods.
fn steady_depth(integral: bool, estimator: bool, steps: usize) -> f64 {
    steady(integral, estimator, steps, false)
}

fn steady(integral: bool, estimator: bool, steps: usize, integrate_estimate: bool) -> f64 {
    let d = design(&plant(), &spec(integral), &Options::default()).unwrap();
    let (phi, gamma, psi) = zoh(&A, &B, 1.0).unwrap();
    let buoyancy = 0.05; // ft/s^2
    let k = d.gains.k[0];
    let l = d.gains.l;
    let mut x = [0.0; 5];
    let mut xb = [0.0; 5];
    let mut xi = 0.0;
    for _ in 0..steps {
        let y: Vec<f64> = H
            .iter()
            .map(|r| (0..5).map(|j| r[j] * x[j]).sum())
            .collect();
        let xh: [f64; 5] = if estimator {
            let inn: Vec<f64> = (0..3)
                .map(|r| y[r] - (0..5).map(|j| H[r][j] * xb[j]).sum::<f64>())
                .collect();
            core::array::from_fn(|i| xb[i] + (0..3).map(|r| l[i][r] * inn[r]).sum::<f64>())
        } else {
            x
        };
        let u = -(0..5).map(|j| k[j] * xh[j]).sum::<f64>() - k[5] * xi;
        let xn: [f64; 5] = core::array::from_fn(|i| {
            (0..5).map(|j| phi[i][j] * x[j]).sum::<f64>() + gamma[i][0] * u + psi[i][3] * buoyancy
        });
        xb = core::array::from_fn(|i| {
            (0..5).map(|j| phi[i][j] * xh[j]).sum::<f64>() + gamma[i][0] * u
        });
        // The integral accumulates the measured depth (the estimate would carry the
        // disturbance's bias).
        xi += if integrate_estimate { xh[DEPTH] } else { y[0] };
        x = xn;
    }
    x[DEPTH]
}

#[test]
fn the_integral_state_removes_a_constant_buoyancy_offset() {
    // Type 1: zero steady depth error with the integral, full state or estimated.
    assert!(steady_depth(true, false, 600).abs() < 1e-6);
    assert!(steady_depth(true, true, 600).abs() < 1e-6);
    // Without it the same disturbance leaves a standing error.
    let e = steady_depth(false, false, 600);
    assert!(e.abs() > 0.1, "{e}");
    assert!(
        (steady_depth(false, false, 700) - e).abs() < 1e-9,
        "settled"
    );
}

#[test]
fn design_is_stable_and_the_no_integral_slot_is_decoupled() {
    let d = design(&plant(), &spec(true), &Options::default()).unwrap();
    let r = |p: &[(f64, f64)]| p.iter().map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max);
    assert!(r(&d.regulator_poles) < 0.995);
    assert!(r(&d.estimator_poles) < 0.995);
    assert_eq!(d.phi_a[5][4], 1.0);
    let d0 = design(&plant(), &spec(false), &Options::default()).unwrap();
    assert_eq!(d0.gains.k[0][5], 0.0);
    assert_eq!(d0.phi_a[5], [0.0; 6]);
}

#[test]
fn design_errors_name_the_reason() {
    let mut p = plant();
    p.b = [[0.0]; 5];
    assert!(matches!(
        design(&p, &spec(true), &Options::default()),
        Err(DesignError::Regulator(RiccatiError::NotStabilizable { .. }))
    ));
    // Depth not measured: its integrator is undetectable for the estimator.
    let mut p = plant();
    p.h[0] = [0.0, 0.0, 0.0, 1.0, 0.0];
    let e = design(&p, &spec(true), &Options::default()).unwrap_err();
    assert!(matches!(e, DesignError::Estimator(_)), "{e:?}");
    assert!(matches!(
        bryson(&[1.0, 0.0]),
        Err(DesignError::Weight { index: 1, .. })
    ));
    assert!(matches!(
        bryson(&[f64::NAN]),
        Err(DesignError::Weight { index: 0, .. })
    ));
    let mut s = spec(true);
    s.integral = Some(5);
    assert_eq!(
        design(&plant(), &s, &Options::default()).unwrap_err(),
        DesignError::IntegralState {
            index: 5,
            states: 5
        }
    );
    let (phi, gamma, _) = zoh(&A, &B, 1.0).unwrap();
    assert!(matches!(
        augment_integral::<f64, 5, 7, 1>(&phi, &gamma, None, 1.0),
        Err(DesignError::AugmentedSize {
            expected: 6,
            found: 7
        })
    ));
}

/// A `Designer` gives exactly the gains of `design` at every point of a grid over entries of
/// A and B (its shared Phi, Psi and L are renewed whenever A changes), and the same errors.
#[test]
fn the_grid_designer_gives_the_designs_gains() {
    let s = spec(true);
    let opts = Options::default();
    let mut designer = Designer::new(s, opts);
    let mut n = 0;
    for a12 in [-12.0, -8.0, -4.0] {
        for a13 in [-0.8, -0.3, 0.2] {
            for b11 in [1.5, 2.5, 3.5] {
                let mut p = plant();
                p.a[0][1] = a12;
                p.a[0][2] = a13;
                p.b[0][0] = b11;
                let want = design(&p, &s, &opts).unwrap().gains;
                assert_eq!(designer.gains(&p).unwrap(), want, "{a12} {a13} {b11}");
                n += 1;
            }
        }
    }
    assert_eq!(n, 27);
    // Errors as design's, and the designer recovers on the next good plant.
    let mut p = plant();
    p.b = [[0.0]; 5];
    assert_eq!(
        designer.gains(&p).unwrap_err(),
        design(&p, &s, &opts).unwrap_err()
    );
    let mut p = plant();
    p.h[0] = [0.0, 0.0, 0.0, 1.0, 0.0];
    let e = designer.gains(&p).unwrap_err();
    assert!(matches!(e, DesignError::Estimator(_)), "{e:?}");
    assert_eq!(
        designer.gains(&plant()).unwrap(),
        design(&plant(), &s, &opts).unwrap().gains
    );
}

type Table = GainSchedule<f64, 3, 8, 512, 1, 2, 2, 1>;

fn f(p: [f64; 3]) -> Gains<f64, 1, 2, 2, 1> {
    // Multilinear in (p0, p1, p2).
    let [a, b, c] = p;
    Gains {
        k: [[1.0 + 2.0 * a - b + 0.5 * a * b * c, c - 3.0 * a * c]],
        l: [[a * b], [4.0 - b * c + a]],
    }
}

fn grid() -> (Vec<Vec<f64>>, Vec<Gains<f64, 1, 2, 2, 1>>) {
    let levels = vec![
        vec![-1.0, 0.0, 0.5, 2.0],
        vec![10.0, 11.0, 15.0],
        vec![0.1, 0.2, 0.3, 0.7, 0.8],
    ];
    let mut gains = Vec::new();
    for &a in &levels[0] {
        for &b in &levels[1] {
            for &c in &levels[2] {
                gains.push(f([a, b, c]));
            }
        }
    }
    (levels, gains)
}

fn table() -> Table {
    let (levels, gains) = grid();
    let lv: Vec<&[f64]> = levels.iter().map(|v| v.as_slice()).collect();
    Table::from_parts(&["A12", "A13", "B11"], &lv, &gains).unwrap()
}

#[test]
fn lookup_is_exact_on_multilinear_functions() {
    let t = table();
    assert_eq!(t.axes(), 3);
    assert_eq!(t.name(1), "A13");
    assert_eq!(t.points(), 60);
    let mut s = 12345u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..500 {
        let p = [-1.0 + 3.0 * rnd(), 10.0 + 5.0 * rnd(), 0.1 + 0.7 * rnd()];
        let (g, flags) = t.lookup(&p);
        assert!(!flags.any_clamped());
        let e = f(p);
        for (u, v) in
            g.k.iter()
                .flatten()
                .chain(g.l.iter().flatten())
                .zip(e.k.iter().flatten().chain(e.l.iter().flatten()))
        {
            assert!((u - v).abs() < 1e-12, "{p:?}: {u} {v}");
        }
    }
    // A grid point reads its stored gains, and names its cell.
    let (g, flags) = t.lookup(&[0.5, 11.0, 0.3]);
    assert_eq!(g, f([0.5, 11.0, 0.3]));
    assert_eq!(flags.cell, [2, 1, 2]);
}

#[test]
fn lookup_clamps_and_flags_off_the_grid() {
    let t = table();
    let (g, flags) = t.lookup(&[-5.0, 20.0, f64::NAN]);
    assert_eq!(
        flags.clamped,
        [Clamp::Below, Clamp::Above, Clamp::NotFinite]
    );
    assert!(flags.any_clamped());
    assert_eq!(flags.cell, [0, 1, 0]);
    assert_eq!(g, f([-1.0, 15.0, 0.1]));
    let (g, flags) = t.lookup(&[2.0, 10.0, 0.8]);
    assert!(!flags.any_clamped(), "the edges are inside");
    assert_eq!(g, f([2.0, 10.0, 0.8]));
    let (_, flags) = t.lookup(&[f64::INFINITY, f64::NEG_INFINITY, 0.5]);
    assert_eq!(flags.clamped[..2], [Clamp::Above, Clamp::Below]);
}

#[test]
fn lookup_does_not_allocate() {
    let t = table();
    let info = allocation_counter::measure(|| {
        let (g, _) = t.lookup(&[0.3, 12.0, 0.4]);
        std::hint::black_box(g);
    });
    assert_eq!(info.count_total, 0);
}

#[test]
fn tables_refuse_bad_grids_and_leave_the_old_contents() {
    let (levels, gains) = grid();
    let lv: Vec<&[f64]> = levels.iter().map(|v| v.as_slice()).collect();
    let mut t = table();
    let before = t.clone();
    let bad = [&[0.0, 1.0, 1.0][..], lv[1], lv[2]];
    assert_eq!(
        t.load(&["A12", "A13", "B11"], &bad, &gains),
        Err(ScheduleError::NotIncreasing { axis: 0, index: 2 })
    );
    assert_eq!(
        t.load(&["A12", "A13", "B11"], &lv, &gains[..59]),
        Err(ScheduleError::GainCount {
            expected: 60,
            found: 59
        })
    );
    assert_eq!(
        t.load(&["A12", "A13", "too_long_name"], &lv, &gains),
        Err(ScheduleError::Name { axis: 2 })
    );
    let nine: Vec<f64> = (0..9).map(f64::from).collect();
    assert_eq!(
        t.load(&["A12", "A13", "B11"], &[lv[0], lv[1], &nine], &gains),
        Err(ScheduleError::Points {
            axis: 2,
            found: 9,
            max: 8
        })
    );
    assert_eq!(
        t.load(
            &["A12", "A13", "B11"],
            &[lv[0], &[f64::NAN, 1.0], lv[2]],
            &gains
        ),
        Err(ScheduleError::NonFiniteLevel { axis: 1, index: 0 })
    );
    let mut nan = gains.clone();
    nan[7].l[1][0] = f64::NAN;
    assert_eq!(
        t.load(&["A12", "A13", "B11"], &lv, &nan),
        Err(ScheduleError::NonFiniteGain { point: 7 })
    );
    assert_eq!(t, before);
    // Capacity: 8 x 8 x 8 = 512 fits; a smaller table refuses it.
    let big: Vec<f64> = (0..8).map(f64::from).collect();
    let g512 = vec![f([0.0; 3]); 512];
    assert!(Table::from_parts(&["a", "b", "c"], &[&big, &big, &big], &g512).is_ok());
    type Small = GainSchedule<f64, 3, 8, 100, 1, 2, 2, 1>;
    assert_eq!(
        Small::from_parts(&["a", "b", "c"], &[&big, &big, &big], &g512).unwrap_err(),
        ScheduleError::Capacity {
            needed: 512,
            capacity: 100
        }
    );
}

/// `empty` and the in-place `load_with`: a good source fills the table as `load` does; a bad
/// grid leaves it unchanged, a bad or missing point leaves it empty.
#[test]
fn empty_tables_and_the_in_place_loader() {
    let mut t = Box::new(Table::empty());
    assert!(t.is_empty() && t.axes() == 0);
    let (levels, gains) = grid();
    let lv: Vec<&[f64]> = levels.iter().map(|v| v.as_slice()).collect();
    t.load_with(&["a", "b", "c"], &lv, |i| gains.get(i).copied())
        .unwrap();
    assert_eq!(
        *t,
        Table::from_parts(&["a", "b", "c"], &lv, &gains).unwrap()
    );
    assert!(!t.is_empty());
    let e = t.load_with(&["a", "b"], &lv, |i| gains.get(i).copied());
    assert!(matches!(e, Err(ScheduleError::Axes { .. })), "{e:?}");
    assert_eq!(t.points(), gains.len());
    let e = t.load_with(&["a", "b", "c"], &lv, |i| {
        gains.get(i.min(3)).copied().filter(|_| i < 5)
    });
    assert_eq!(
        e,
        Err(ScheduleError::GainCount {
            expected: gains.len(),
            found: 5
        })
    );
    assert!(t.is_empty() && t.axes() == 0);
    let mut bad = gains[2];
    bad.l[0][0] = f64::NAN;
    let e = t.load_with(&["a", "b", "c"], &lv, |i| {
        Some(if i == 2 { bad } else { gains[i] })
    });
    assert_eq!(e, Err(ScheduleError::NonFiniteGain { point: 2 }));
    assert!(t.is_empty());
}
