//! Navigation: WGS-84 geometry against GeographicLib (geographiclib-rs), dead reckoning against
//! the exact rhumb line, fixes estimating a constant current, the residual gate.

use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use ufss_flight::nav::{
    meridian_radius, ned_offset, offset_position, transverse_radius, LatLon, NavConfig, NavError,
    Navigator, WGS84_A, WGS84_E2,
};
use ufss_flight::ud::CovarianceFilter;

/// Geodesic distance (m) between two points (GeographicLib, Karney 2013).
fn dist(a: &LatLon, b: &LatLon) -> f64 {
    let g = Geodesic::wgs84();
    InverseGeodesic::<f64>::inverse(&g, a.lat_deg(), a.lon_deg(), b.lat_deg(), b.lon_deg())
}

/// Isometric latitude on the ellipsoid (Snyder 1987, eq. (3-7)):
/// psi = atanh(sin L) - e atanh(e sin L).
fn isometric(lat: f64) -> f64 {
    let e = WGS84_E2.sqrt();
    lat.sin().atanh() - e * (e * lat.sin()).atanh()
}

/// The exact rhumb line (constant heading `az` in rad) of length `s` from `p`: the latitude
/// from the meridian arc s cos(az), computed by GeographicLib along the meridian (a geodesic),
/// the longitude from the isometric latitude (Snyder 1987, eq. (3-5) on the ellipsoid).
fn rhumb(p: &LatLon, az: f64, s: f64) -> LatLon {
    let g = Geodesic::wgs84();
    let (lat2, _lon2): (f64, f64) = g.direct(p.lat_deg(), p.lon_deg(), 0.0, s * az.cos());
    let lat2 = lat2.to_radians();
    let dlon = if az.cos().abs() < 1e-12 {
        s * az.sin() / (transverse_radius(p.lat) * p.lat.cos())
    } else {
        az.tan() * (isometric(lat2) - isometric(p.lat))
    };
    LatLon {
        lat: lat2,
        lon: p.lon + dlon,
    }
}

#[test]
fn radii_of_curvature_at_equator_and_pole() {
    assert!((transverse_radius(0.0) - WGS84_A).abs() < 1e-6);
    assert!((meridian_radius(0.0) - WGS84_A * (1.0 - WGS84_E2)).abs() < 1e-6);
    let polar = WGS84_A / (1.0 - WGS84_E2).sqrt();
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!((meridian_radius(half_pi) - polar).abs() < 1e-6);
    assert!((transverse_radius(half_pi) - polar).abs() < 1e-6);
    // Published values: R_M(0) = 6 335 439.327 m, polar radius of curvature 6 399 593.626 m.
    assert!((meridian_radius(0.0) - 6_335_439.327).abs() < 1e-3);
    assert!((polar - 6_399_593.626).abs() < 1e-3);
}

#[test]
fn local_offsets_match_geodesics() {
    let g = Geodesic::wgs84();
    for &(lat, lon, az, s) in &[
        (38.0, -75.0, 37.0, 5_000.0),
        (0.0, 179.99, 90.0, 3_000.0),
        (-60.0, 10.0, 200.0, 10_000.0),
        (70.0, 0.0, 315.0, 2_000.0),
    ] {
        let a = LatLon::from_deg(lat, lon);
        let (lat2, lon2, azi2): (f64, f64, f64) = g.direct(lat, lon, az, s);
        let b = LatLon::from_deg(lat2, lon2);
        let (dn, de) = ned_offset(&a, &b, 0.0);
        let d = dn.hypot(de);
        // Second-order accurate: millimetres at these distances.
        assert!(
            (d - s).abs() < 2e-3 * (s / 5_000.0).powi(2).max(1.0),
            "{lat} {az}: {d} vs {s}"
        );
        // The mid-point azimuth is between the start and end azimuths.
        let mid_az = de.atan2(dn).to_degrees().rem_euclid(360.0);
        let mean = az + 0.5 * ((azi2 - az + 540.0).rem_euclid(360.0) - 180.0);
        assert!(((mid_az - mean.rem_euclid(360.0) + 540.0).rem_euclid(360.0) - 180.0).abs() < 1e-3);
        // offset_position inverts ned_offset.
        let back = offset_position(&a, dn, de, 0.0);
        assert!(dist(&back, &b) < 1e-6);
    }
}

fn nav64() -> Navigator<f64> {
    Navigator::new(NavConfig::nominal(1.0)).unwrap()
}

#[test]
fn dead_reckoning_follows_the_exact_rhumb_line() {
    for &(az_deg, lat) in &[(37.0, 38.0), (90.0, 10.0), (180.0, -45.0), (300.0, 65.0)] {
        let start = LatLon::from_deg(lat, -70.0);
        let az = f64::to_radians(az_deg);
        let (u, steps) = (2.5, 14_400);
        let nav = nav64();
        let mut st = nav.init(start).unwrap();
        let nav32 = Navigator::<f32>::new(NavConfig::nominal(1.0)).unwrap();
        let mut st32 = nav32.init(start).unwrap();
        for _ in 0..steps {
            nav.predict(&mut st, u, az, 0.0).unwrap();
            nav32.predict(&mut st32, u as f32, az as f32, 0.0).unwrap();
        }
        let exact = rhumb(&start, az, u * steps as f64);
        let e64 = dist(&st.position, &exact);
        let e32 = dist(&st32.position, &exact);
        assert!(e64 < 1e-3, "heading {az_deg}: DR error {e64} m after 36 km");
        // f32 carries az rounded to f32 (1e-7 rad: 4 mm at 36 km) and per-step rounding.
        assert!(e32 < 0.05, "heading {az_deg}: f32 DR error {e32} m");
        // Uncertainty grows between fixes.
        let sd = st.position_sd();
        assert!(sd[0] > 10.0 && sd[1] > 10.0);
    }
}

/// Deterministic Gaussian numbers (xorshift64* and Box-Muller) for the fix errors.
struct Gauss(u64);
impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

#[test]
fn fixes_pull_the_estimate_and_estimate_a_constant_current() {
    let g = Geodesic::wgs84();
    let nav = nav64();
    let start = LatLon::from_deg(36.8, -122.0);
    let mut st = nav.init(start).unwrap();
    let mut truth = start;
    let (u, c_n, c_e) = (2.5, 0.15, 0.26); // 0.3 m/s setting 060 deg
    let mut rng = Gauss(0x1234_5678_9abc_def1);
    let sigma = 15.0;
    let mut err_before_fix = vec![];
    for k in 1..=5 * 1800 {
        // A lawnmower: heading 000 and 090 alternately, 15 min each.
        let psi = if (k / 900) % 2 == 0 {
            0.0f64
        } else {
            90f64.to_radians()
        };
        let (vn, ve) = (u * psi.cos() + c_n, u * psi.sin() + c_e);
        let (lat2, lon2): (f64, f64) = g.direct(
            truth.lat_deg(),
            truth.lon_deg(),
            ve.atan2(vn).to_degrees(),
            vn.hypot(ve),
        );
        truth = LatLon::from_deg(lat2, lon2);
        nav.predict(&mut st, u, psi, 0.0).unwrap();
        if k % 1800 == 0 {
            err_before_fix.push(dist(&st.position, &truth));
            let (lat_f, lon_f): (f64, f64) =
                g.direct(truth.lat_deg(), truth.lon_deg(), 0.0, sigma * rng.normal());
            let (lat_f, lon_f): (f64, f64) = g.direct(lat_f, lon_f, 90.0, sigma * rng.normal());
            let rep = nav
                .fix(&mut st, &LatLon::from_deg(lat_f, lon_f), sigma, 0.0)
                .unwrap();
            assert!(rep.accepted, "fix {k}: chi2 {}", rep.chi2);
            assert!(dist(&st.position, &truth) < 3.0 * sigma);
        }
    }
    // Without a current estimate the first DR error is c t = 0.3 * 1800 = 540 m.
    assert!(
        (err_before_fix[0] - 540.0).abs() < 30.0,
        "{:?}",
        err_before_fix
    );
    // Once the current is known, DR between fixes is an order of magnitude better.
    assert!(err_before_fix[4] < 50.0, "{:?}", err_before_fix);
    let [en, ee] = st.current();
    assert!(
        (en - c_n).abs() < 0.01 && (ee - c_e).abs() < 0.01,
        "current {en} {ee}"
    );
    let (set, drift) = st.set_and_drift();
    assert!((set.to_degrees() - 60.1).abs() < 4.0 && (drift - 0.3).abs() < 0.02);
    assert_eq!(st.fixes_accepted, 5);
}

#[test]
fn a_wild_fix_is_rejected_by_the_gate() {
    let g = Geodesic::wgs84();
    let nav = nav64();
    let start = LatLon::from_deg(36.8, -122.0);
    let mut st = nav.init(start).unwrap();
    for _ in 0..600 {
        nav.predict(&mut st, 2.5, 0.5, 30.0).unwrap();
    }
    let before = st.clone();
    let (lat, lon): (f64, f64) =
        g.direct(st.position.lat_deg(), st.position.lon_deg(), 45.0, 5_000.0);
    let rep = nav
        .fix(&mut st, &LatLon::from_deg(lat, lon), 15.0, 0.0)
        .unwrap();
    assert!(!rep.accepted && rep.chi2 > 100.0);
    assert_eq!(st.position, before.position);
    assert_eq!(st.filter.x(), before.filter.x());
    assert_eq!(st.fixes_rejected, 1);
    // A fix near the estimate is accepted and moves it part of the way.
    let (lat, lon): (f64, f64) = g.direct(st.position.lat_deg(), st.position.lon_deg(), 45.0, 30.0);
    let fix = LatLon::from_deg(lat, lon);
    let rep = nav.fix(&mut st, &fix, 15.0, 0.0).unwrap();
    assert!(rep.accepted);
    let moved = dist(&st.position, &before.position);
    assert!(moved > 15.0 && moved < 30.0, "moved {moved}");
    assert!(dist(&st.position, &fix) < 15.0);
}

#[test]
fn bad_data_is_refused_and_leaves_the_state() {
    let nav = nav64();
    assert_eq!(
        nav.init(LatLon::from_deg(91.0, 0.0)).unwrap_err(),
        NavError::Position
    );
    let mut st = nav.init(LatLon::from_deg(10.0, 20.0)).unwrap();
    let before = st.clone();
    assert!(nav.predict(&mut st, f64::NAN, 0.0, 0.0).is_err());
    assert!(nav.predict(&mut st, 1.0, f64::INFINITY, 0.0).is_err());
    assert_eq!(
        nav.fix(&mut st, &LatLon::from_deg(f64::NAN, 0.0), 10.0, 0.0)
            .unwrap_err(),
        NavError::Position
    );
    assert_eq!(
        nav.fix(&mut st, &LatLon::from_deg(10.0, 20.0), -1.0, 0.0)
            .unwrap_err(),
        NavError::FixSigma
    );
    assert_eq!(st.position, before.position);
    assert_eq!(st.filter.x(), before.filter.x());
    let mut cfg = NavConfig::<f64>::nominal(1.0);
    cfg.dt = 0.0;
    assert_eq!(Navigator::new(cfg).unwrap_err(), NavError::Config);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// offset_position inverts ned_offset, and both agree with GeographicLib's distance.
        #[test]
        fn offsets_round_trip_and_match_geodesics(lat in -80.0f64..80.0, lon in -180.0f64..180.0,
                                                   dn in -5000.0f64..5000.0, de in -5000.0f64..5000.0) {
            let a = LatLon::from_deg(lat, lon);
            let b = offset_position(&a, dn, de, 0.0);
            let (n2, e2) = ned_offset(&a, &b, 0.0);
            prop_assert!((n2 - dn).abs() < 1e-6 && (e2 - de).abs() < 1e-6);
            let s = dn.hypot(de);
            prop_assert!((dist(&a, &b) - s).abs() < 0.02 + 1e-6 * s, "{} vs {}", dist(&a, &b), s);
        }
    }
}

/// The qualification campaign's "GPS fixes locked out": 30 s of 2 m GPS fixes at the surface
/// pin the current down, then 1400 s of dead reckoning at 5 m/s end 200 m off (the campaign's
/// replay was 206 m, chi2 16-17 against the 13.8 gate). With the drift noise (1 % of distance
/// run) the position sigma covers that error and the fix is accepted.
#[test]
fn an_honest_dead_reckoning_error_after_a_long_run_is_inside_the_gate() {
    let g = Geodesic::wgs84();
    let nav = nav64();
    let mut st = nav.init(LatLon::from_deg(36.7, -122.05)).unwrap();
    for _ in 0..30 {
        nav.predict(&mut st, 1.0, 0.0, 0.0).unwrap();
        let p = st.position;
        nav.fix(&mut st, &p, 2.0, 0.0).unwrap();
    }
    for _ in 0..1400 {
        nav.predict(&mut st, 5.0, 1.0, 60.0).unwrap();
    }
    let sd = st.position_sd();
    assert!(sd[0] >= 70.0 && sd[1] >= 70.0, "sd {sd:?} after 7 km");
    let (lat, lon): (f64, f64) =
        g.direct(st.position.lat_deg(), st.position.lon_deg(), 135.0, 206.0);
    let rep = nav
        .fix(&mut st, &LatLon::from_deg(lat, lon), 2.0, 0.0)
        .unwrap();
    assert!(rep.accepted && !rep.reset, "chi2 {}", rep.chi2);
}

/// A run of rejected fixes that agree with each other resets the navigator to them; fixes that
/// scatter (wild points) never do.
#[test]
fn consistent_rejections_reset_the_navigator() {
    let g = Geodesic::wgs84();
    let nav = nav64();
    let n = nav.config.reset_after;
    let mut st = nav.init(LatLon::from_deg(36.8, -122.0)).unwrap();
    let off = |st: &ufss_flight::nav::NavState<f64>, az: f64, s: f64| {
        let (lat, lon): (f64, f64) = g.direct(st.position.lat_deg(), st.position.lon_deg(), az, s);
        LatLon::from_deg(lat, lon)
    };
    // Scattered wild fixes, 5 km off in changing directions: rejected, no reset.
    for k in 0..2 * n {
        let f = off(&st, 37.0 * k as f64, 5_000.0);
        let rep = nav.fix(&mut st, &f, 5.0, 0.0).unwrap();
        assert!(!rep.accepted && !rep.reset);
    }
    // The same point n times (within its sigma): the n-th resets to it.
    let f = off(&st, 45.0, 5_000.0);
    for k in 1..=n {
        let rep = nav.fix(&mut st, &f, 5.0, 0.0).unwrap();
        assert_eq!(rep.reset, k == n, "fix {k}");
        assert_eq!(rep.accepted, k == n, "fix {k}");
    }
    assert!(dist(&st.position, &f) < 1e-3);
    let sd = st.position_sd();
    assert!((sd[0] - 5.0).abs() < 1e-9 && (sd[1] - 5.0).abs() < 1e-9);
    // The next fix near the reset position is accepted normally.
    let f2 = off(&st, 0.0, 3.0);
    let rep = nav.fix(&mut st, &f2, 5.0, 0.0).unwrap();
    assert!(rep.accepted && !rep.reset);
}
