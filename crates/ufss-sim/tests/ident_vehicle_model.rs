//! `models/ufss_depth_vehicle.toml` is the reduction of the committed 6-DOF UFSS model.
//! If this fails after a change to the vehicle, regenerate the file's A and B from the
//! numbers printed (docs/identifier.md, "Vehicle-derived model").

use ufss_sim::ident::reduce::depth_plane_to_paper;
use ufss_sim::ident::ModelSpec;
use ufss_sim::vehicle::{linearize, load_vehicle, trim_level, Dynamics, Ocean};

#[test]
fn vehicle_derived_model_matches_the_vehicle() {
    let d = Dynamics::new(load_vehicle("ufss").unwrap(), Ocean::default()).unwrap();
    let tr = trim_level(
        &d,
        5.0 * ufss_flight::units::KN,
        100.0 * ufss_flight::units::FT,
        0.0,
    )
    .unwrap();
    let p = linearize(&d, &tr.x, &tr.inputs).depth_plane();
    assert_eq!(p.states, vec!["w", "q", "depth", "pitch"]);
    let (a, b) = depth_plane_to_paper(&p.a, &p.b);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/ufss_depth_vehicle.toml"
    );
    let m = ModelSpec::from_file(std::path::Path::new(path)).unwrap();
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-3 * y.abs().max(1e-3);
    for i in 0..5 {
        for j in 0..5 {
            assert!(
                close(m.a[i][j], a[i][j]),
                "A{}{}: file {} vehicle {}\nA = {a:?}\nB = {b:?}",
                i + 1,
                j + 1,
                m.a[i][j],
                a[i][j]
            );
        }
        assert!(
            close(m.b[i][0], b[i]),
            "B{}1: file {} vehicle {}\nA = {a:?}\nB = {b:?}",
            i + 1,
            m.b[i][0],
            b[i]
        );
    }
}
