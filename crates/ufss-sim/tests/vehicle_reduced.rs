//! The paper's 5-state depth/pitch model derived from the 6-DOF UFSS.
use ufss_sim::vehicle::reduced::depth_model;
use ufss_sim::vehicle::*;

#[test]
fn depth_model_has_the_papers_structure_and_fits_the_6dof_response() {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let m = depth_model(
        &d,
        5.0 * ufss_flight::units::KN,
        30.48,
        2.0,
        60.0,
        600.0,
        0.1,
    )
    .unwrap();
    println!("A = {:?}\nB = {:?}\nfit = {:?}", m.a, m.b, m.fit_percent);
    // Sparsity: A11 A12 A13 A21 A32 A41 A42 A43 A44 A54, B11.
    for i in 0..5 {
        for j in 0..5 {
            let allowed = matches!(
                (i, j),
                (0, 0)
                    | (0, 1)
                    | (0, 2)
                    | (1, 0)
                    | (2, 1)
                    | (3, 0)
                    | (3, 1)
                    | (3, 2)
                    | (3, 3)
                    | (4, 3)
            );
            if !allowed {
                assert_eq!(m.a[i][j], 0.0);
            }
        }
    }
    assert!(m.b[1..].iter().all(|v| *v == 0.0));
    assert!(m.b[0] > 0.0, "up elevator accelerates the pitch up");
    // Depth falls when the nose is up (h is depth): A43 < 0.
    assert!(m.a[3][2] < 0.0);
    for (k, name) in ["depth", "pitch", "pitch rate"].iter().enumerate() {
        assert!(m.fit_percent[k] > 85.0, "{name} fit {}", m.fit_percent[k]);
    }
}

/// Issue #12: on REMUS 100 the equation-error start is unstable at most speeds and the
/// output-error fit used to return NaN; across speeds 1-2 m/s and depths 2-20 m the fit is now
/// finite (from the linearized start when needed) and matches the 6-DOF response.
#[test]
fn remus_depth_model_is_finite_across_speeds_and_depths() {
    let d = Dynamics::new(load_vehicle("remus100").unwrap(), Ocean::default()).unwrap();
    for speed in [1.0, 1.45, 2.0] {
        for depth in [2.0, 4.0, 20.0] {
            let m = depth_model(&d, speed, depth, 2.0, 60.0, 600.0, 0.1).unwrap();
            assert!(
                m.a.iter()
                    .flatten()
                    .chain(m.b.iter())
                    .all(|v| v.is_finite()),
                "{speed} m/s {depth} m: A {:?} B {:?}",
                m.a,
                m.b
            );
            assert!(
                m.fit_percent.iter().all(|f| *f > 40.0),
                "{speed} m/s {depth} m: fit {:?}",
                m.fit_percent
            );
        }
    }
}
