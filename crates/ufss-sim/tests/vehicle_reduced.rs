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
