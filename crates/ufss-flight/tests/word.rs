//! Casting validated configurations to another word (`ufss_flight::word`): the f64 nominal
//! CCS cast to f32 is the f32 nominal, a cast to the same word changes nothing, the Phase II
//! laws (fixed LQG, table and on-line regulators) cast and stay stable, and every failure
//! (overflow, underflow, a grid that collapses, a gain beyond f32) is refused naming the
//! field.

use ufss_flight::ccs::CcsConfig;
use ufss_flight::ident::{Entry, Identifier, LinearModel, Matrix, ParameterSpec, Settings};
use ufss_flight::lqg::{bryson, design, Gains, Plant, Spec};
use ufss_flight::riccati::Options;
use ufss_flight::stc::{
    Adaptive, DepthLaw, DepthSchedule, GainSource, LqgLaw, NoSchedule, Signals, Supervisor, DN,
    DNA, DNC, DZ,
};
use ufss_flight::word::WordProblem;

#[path = "common/depth_vehicle.rs"]
mod depth_vehicle;
use depth_vehicle::{A, B, H, SIGMA_Z};

const AXES: [(&str, f64, f64, usize); 3] = [
    ("A12", -1.3, -0.3, 3),
    ("A13", -0.045, -0.015, 3),
    ("B11", -0.6, 0.05, 3),
];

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

fn entry(i: usize) -> Entry {
    Entry::parse(AXES[i].0).unwrap()
}

fn plant_at(p: &[f64; 3]) -> Plant<f64, 5, 1, 3> {
    let mut pl = Plant { a: A, b: B, h: H };
    for (i, &v) in p.iter().enumerate() {
        let e = entry(i);
        match e.matrix {
            Matrix::A => pl.a[e.row][e.col] = v,
            Matrix::B => pl.b[e.row][e.col] = v,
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

fn schedule_with(lv: &[Vec<f64>]) -> Box<DepthSchedule<f64>> {
    let mut gains = Vec::new();
    for &a in &lv[0] {
        for &b in &lv[1] {
            for &c in &lv[2] {
                let d = design(&plant_at(&[a, b, c]), &spec(), &Options::default()).unwrap();
                gains.push(d.gains);
            }
        }
    }
    let names: Vec<&str> = AXES.iter().map(|a| a.0).collect();
    let refs: Vec<&[f64]> = lv.iter().map(|v| v.as_slice()).collect();
    Box::new(DepthSchedule::from_parts(&names, &refs, &gains).unwrap())
}

fn schedule() -> Box<DepthSchedule<f64>> {
    schedule_with(&(0..3).map(levels).collect::<Vec<_>>())
}

fn adaptive(gains: GainSource<f64>) -> Adaptive<f64> {
    let mut m = LinearModel::<f64, 5, 1, 3>::zeros();
    (m.a, m.b, m.h) = (A, B, H);
    m.gamma[0][0] = 1.0;
    m.gamma[1][3] = 1.0;
    m.q[0] = 0.02f64.powi(2);
    m.q[1] = 0.02f64.powi(2);
    m.n_w = 2;
    m.r = SIGMA_Z.map(|s| s * s);
    let params = core::array::from_fn(|i| ParameterSpec {
        entry: entry(i),
        initial: [A[0][1], A[0][2], B[0][0]][i],
        sigma: 0.25 * (AXES[i].2 - AXES[i].1),
        tau_s: f64::INFINITY,
    });
    let settings = Settings {
        input_delay_s: 0.2,
        ..Settings::paper()
    };
    let ident = Identifier::new(m, params, settings).unwrap();
    let sigma_max = core::array::from_fn(|i| (AXES[i].2 - AXES[i].1) / (AXES[i].3 - 1) as f64);
    let sup = Supervisor::new(sigma_max, (4.0, 25.0), (0.2, 0.5), 30).unwrap();
    let base = Plant { a: A, b: B, h: H };
    Adaptive::new(ident, [1.0; 5], base, sup, 1.0, 4, 300.0, gains).unwrap()
}

fn lqg_law(h: &[[f64; 5]; 3], base: &CcsConfig<f64>) -> LqgLaw<f64> {
    let names = ["depth", "pitch", "pitch_rate"];
    let signals = Signals::new(&names, &["ft", "deg", "deg/s"], "deg", h).unwrap();
    let band = 0.5 * base.depth.integrator_error_limit;
    LqgLaw::new(signals, 1.0, base.mixer.fin_limit, band).unwrap()
}

fn text(e: impl std::fmt::Display) -> String {
    e.to_string()
}

#[test]
fn the_f64_nominal_cast_to_f32_is_the_f32_nominal() {
    let c64 = CcsConfig::<f64>::nominal(1.0);
    let c32 = c64.to_word::<f32, _, _>(NoSchedule, NoSchedule).unwrap();
    assert_eq!(c32, CcsConfig::<f32>::nominal(1.0));
    assert_eq!(
        c64.to_word::<f64, _, _>(NoSchedule, NoSchedule).unwrap(),
        c64
    );
}

#[test]
fn a_cast_to_the_same_word_changes_nothing_with_every_law() {
    let base = CcsConfig::<f64>::nominal(1.0);
    let table = schedule();
    let a = adaptive(GainSource::Table);
    let d = a.prior_design(&&*table).unwrap();
    let lqg = base.with_depth_law(DepthLaw::<f64, NoSchedule>::Lqg {
        law: lqg_law(&d.h, &base),
        design: d,
    });
    assert_eq!(
        lqg.to_word::<f64, _, _>(NoSchedule, NoSchedule).unwrap(),
        lqg
    );
    let table_law = base.with_depth_law(DepthLaw::Adaptive {
        law: lqg_law(&d.h, &base),
        adapt: a,
        schedule: &*table,
    });
    assert_eq!(
        table_law.to_word::<f64, _, _>(&*table, NoSchedule).unwrap(),
        table_law
    );
    let mut copy = Box::new(DepthSchedule::<f64>::empty());
    table.to_word_into(&mut copy).unwrap();
    assert_eq!(copy, table);
}

#[test]
fn the_phase2_laws_cast_to_f32_and_stay_stable() {
    let base = CcsConfig::<f64>::nominal(1.0);
    let table = schedule();
    let mut t32 = Box::new(DepthSchedule::<f32>::empty());
    table.to_word_into(&mut t32).unwrap();
    assert_eq!(t32.points(), table.points());
    for i in 0..table.points() {
        let (g64, g32) = (table.at(i).unwrap(), t32.at(i).unwrap());
        for (x, y) in g64.k[0].iter().zip(&g32.k[0]) {
            assert!((x - *y as f64).abs() <= x.abs() * f32::EPSILON as f64);
        }
    }
    let a = adaptive(GainSource::Table);
    let d = a.prior_design(&&*table).unwrap();
    let lqg = base.with_depth_law(DepthLaw::<f64, NoSchedule>::Lqg {
        law: lqg_law(&d.h, &base),
        design: d,
    });
    let DepthLaw::Lqg { design: d32, .. } = lqg
        .to_word::<f32, _, _>(NoSchedule, NoSchedule)
        .unwrap()
        .depth_law
    else {
        panic!("the cast keeps the law");
    };
    assert!(ufss_flight::stc::stable::<f32, DN, DNA, DZ, DNC>(
        &d32, &d32
    ));
    let table_law = base.with_depth_law(DepthLaw::Adaptive {
        law: lqg_law(&d.h, &base),
        adapt: a,
        schedule: &*table,
    });
    let c32 = table_law.to_word::<f32, _, _>(&*t32, NoSchedule).unwrap();
    let DepthLaw::Adaptive { adapt: a32, .. } = c32.depth_law else {
        panic!("the cast keeps the law");
    };
    assert!(a32.prior_design(&&*t32).is_some());
    let online = base.with_depth_law(DepthLaw::<f64, NoSchedule>::Adaptive {
        law: lqg_law(&d.h, &base),
        adapt: adaptive(GainSource::Online(spec())),
        schedule: NoSchedule,
    });
    online.to_word::<f32, _, _>(NoSchedule, NoSchedule).unwrap();
}

#[test]
fn a_table_law_without_its_table_in_the_new_word_is_refused() {
    let base = CcsConfig::<f64>::nominal(1.0);
    let table = schedule();
    let a = adaptive(GainSource::Table);
    let d = a.prior_design(&&*table).unwrap();
    let table_law = base.with_depth_law(DepthLaw::Adaptive {
        law: lqg_law(&d.h, &base),
        adapt: a,
        schedule: &*table,
    });
    let e = table_law
        .to_word::<f32, _, _>(NoSchedule, NoSchedule)
        .unwrap_err();
    assert!(
        text(e).starts_with("depth_law.schedule: refused in f32"),
        "{e}"
    );
}

#[test]
fn an_overflowing_gain_is_refused_by_name() {
    let mut c = CcsConfig::<f64>::nominal(1.0);
    c.depth.k_q = 1e300;
    let e = c.to_word::<f32, _, _>(NoSchedule, NoSchedule).unwrap_err();
    assert_eq!(e.problem(), WordProblem::Overflow { value: 1e300 });
    assert_eq!(text(e), "depth.k_q: 1e300 overflows f32");
    // f64 holds it.
    c.to_word::<f64, _, _>(NoSchedule, NoSchedule).unwrap();
}

#[test]
fn an_underflowing_setting_is_refused_by_name() {
    let mut c = CcsConfig::<f64>::nominal(1.0);
    c.nav.current_walk = 1e-60;
    let e = c.to_word::<f32, _, _>(NoSchedule, NoSchedule).unwrap_err();
    assert!(
        text(e).starts_with("nav.current_walk: 1e-60 underflows f32"),
        "{e}"
    );
    // A subnormal f32 is lost precision too.
    c.nav.current_walk = 1e-40;
    let e = c.to_word::<f32, _, _>(NoSchedule, NoSchedule).unwrap_err();
    assert!(matches!(e.problem(), WordProblem::Underflow { .. }), "{e}");
}

#[test]
fn a_schedule_gain_beyond_f32_is_refused_naming_its_point() {
    let table = schedule();
    let names: Vec<&str> = AXES.iter().map(|a| a.0).collect();
    let lv: Vec<Vec<f64>> = (0..3).map(levels).collect();
    let refs: Vec<&[f64]> = lv.iter().map(|v| v.as_slice()).collect();
    let mut gains: Vec<Gains<f64, 1, 6, 5, 3>> =
        (0..table.points()).map(|i| *table.at(i).unwrap()).collect();
    gains[7].l[2][1] = -1e39;
    let bad = DepthSchedule::from_parts(&names, &refs, &gains).unwrap();
    let mut t32 = Box::new(DepthSchedule::<f32>::empty());
    let e = bad.to_word_into(&mut t32).unwrap_err();
    assert_eq!(text(e), "point[7].l[2][1]: -1e39 overflows f32");
}

#[test]
fn a_grid_that_collapses_in_f32_is_refused() {
    let mut lv: Vec<Vec<f64>> = (0..3).map(levels).collect();
    // Strictly increasing in f64, equal in f32.
    lv[1][2] = lv[1][1] + 1e-12;
    let table = schedule_with(&lv);
    let mut t32 = Box::new(DepthSchedule::<f32>::empty());
    let e = table.to_word_into(&mut t32).unwrap_err();
    assert!(matches!(e.problem(), WordProblem::Refused(_)), "{e}");
    assert!(text(e).starts_with("refused in f32: "), "{e}");
    assert!(t32.is_empty());
}

/// A fixed LQG design on the edge of stability: the gains scaled until the f64 closed loop's
/// spectral radius is within 1e-12 below 1 (bisection on the scale), where f32's rounding
/// decides. Some such design (the first of the gain entries tried whose f32 radius is not
/// below 1) must be refused in f32 naming the design and both radii, and accepted in f64.
#[test]
fn a_stability_margin_lost_in_f32_is_refused_by_name() {
    use ufss_flight::stc::closed_loop_radius;
    let base = CcsConfig::<f64>::nominal(1.0);
    let a = adaptive(GainSource::Table);
    let nominal = a.prior_design(&&*schedule()).unwrap();
    let scaled = |entry: usize, s: f64| {
        let mut d = nominal;
        if entry < 6 {
            d.gains.k[0][entry] *= s;
        } else {
            d.gains.l[(entry - 6) / 3][(entry - 6) % 3] *= s;
        }
        d
    };
    let radius = |d: &ufss_flight::stc::LoopDesign<f64>| {
        closed_loop_radius::<f64, DN, DNA, DZ, DNC>(d, d).unwrap()
    };
    let mut refused = None;
    for entry in 0..21 {
        // A scale where the loop is unstable, then bisect to the edge from the stable side.
        let Some(hi) = [0.0, 0.5, 2.0, 4.0, 8.0, 16.0, -1.0]
            .into_iter()
            .find(|&s| radius(&scaled(entry, s)) >= 1.0)
        else {
            continue;
        };
        let (mut lo, mut hi) = (1.0, hi);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if radius(&scaled(entry, mid)) < 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let d = scaled(entry, lo);
        assert!(
            radius(&d) < 1.0 && radius(&d) > 1.0 - 1e-9,
            "{}",
            radius(&d)
        );
        let config = base.with_depth_law(DepthLaw::<f64, NoSchedule>::Lqg {
            law: lqg_law(&d.h, &base),
            design: d,
        });
        config.to_word::<f64, _, _>(NoSchedule, NoSchedule).unwrap();
        if let Err(e) = config.to_word::<f32, _, _>(NoSchedule, NoSchedule) {
            refused = Some(e);
            break;
        }
    }
    let e = refused.expect("some design on the edge loses its margin in f32");
    println!("{e}");
    assert!(matches!(e.problem(), WordProblem::Unstable { .. }), "{e}");
    assert!(
        text(e).starts_with(
            "depth_law.design: the closed loop is not stable in f32 (spectral radius "
        ),
        "{e}"
    );
}
