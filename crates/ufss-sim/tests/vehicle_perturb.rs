//! Vehicle perturbations (`ufss_sim::vehicle::perturb`): the identity changes nothing, a
//! scaled term changes exactly that coefficient, bad perturbations are refused by name.
use ufss_sim::vehicle::perturb::{term, TermKind, TERMS};
use ufss_sim::vehicle::{
    linearize, load_vehicle, trim_level, Dynamics, Ocean, Perturbation, VehicleParams,
};

fn ufss() -> VehicleParams {
    load_vehicle("ufss").expect("shipped vehicle")
}

fn perturbed(pairs: &[(&str, f64)]) -> Result<VehicleParams, String> {
    let p = Perturbation::new(pairs).map_err(|e| e.to_string())?;
    p.apply(&ufss()).map_err(|e| e.to_string())
}

/// The parsed file as text, to compare every field.
fn file_text(v: &VehicleParams) -> String {
    format!("{:?}", v.file())
}

#[test]
fn identity_and_unit_scales_change_nothing() {
    let v = ufss();
    let id = Perturbation::identity().apply(&v).unwrap();
    assert_eq!(file_text(&id), file_text(&v));
    // Explicit unit scales and zero offsets re-derive the same model, bit for bit.
    let ones: Vec<(&str, f64)> = TERMS
        .iter()
        .map(|t| {
            (
                t.name,
                match t.kind {
                    TermKind::Scale => 1.0,
                    TermKind::Offset(_) => 0.0,
                },
            )
        })
        .collect();
    let p = perturbed(&ones).unwrap();
    assert_eq!(file_text(&p), file_text(&v));
    assert_eq!(
        format!("{:?}", p.added_mass()),
        format!("{:?}", v.added_mass())
    );
    assert_eq!(format!("{:?}", p.fins()), format!("{:?}", v.fins()));
}

#[test]
fn a_scale_changes_exactly_its_term() {
    let v = ufss();
    let p = perturbed(&[("damping.linear[4]", 1.5)]).unwrap();
    assert_eq!(p.file().damping.linear[4], 1.5 * v.file().damping.linear[4]);
    let mut back = p.file().clone();
    back.damping.linear[4] = v.file().damping.linear[4];
    assert_eq!(format!("{back:?}"), file_text(&v));

    let p = perturbed(&[("elevators.deflection_effectiveness", 0.5)]).unwrap();
    for (a, b) in p.file().fin.iter().zip(&v.file().fin) {
        let want = if a.name.ends_with("elevator") {
            0.5
        } else {
            1.0
        } * b.deflection_effectiveness;
        assert_eq!(a.deflection_effectiveness, want, "{}", a.name);
    }
}

#[test]
fn pitch_damping_scale_moves_only_the_pitch_rate_column_of_the_linearization() {
    let v = ufss();
    let p = perturbed(&[("damping.linear[4]", 2.0)]).unwrap();
    let lin = |v: VehicleParams| {
        let d = Dynamics::new(v, Ocean::default()).unwrap();
        let t = trim_level(&d, 2.5, 30.0, 0.0).unwrap();
        linearize(&d, &t.x, &t.inputs)
    };
    let (a0, a1) = (lin(v.clone()), lin(p));
    const Q: usize = 10;
    for i in 0..a0.a.len() {
        for j in 0..a0.a.len() {
            if j != Q {
                assert_eq!(a0.a[i][j], a1.a[i][j], "A[{i}][{j}]");
            }
        }
    }
    // d(q')/dq falls by the added damping over the pitch inertia (rigid + added).
    let extra = v.file().damping.linear[4];
    let iy = v.inertia()[1] + v.added_mass()[4][4];
    let want = -extra / iy;
    let got = a1.a[Q][Q] - a0.a[Q][Q];
    assert!((got - want).abs() < 0.02 * want.abs(), "{got} vs {want}");
}

#[test]
fn mass_and_buoyancy_offsets_keep_the_file_consistent() {
    let v = ufss();
    let p = perturbed(&[("mass", 5.0), ("buoyancy", -10.0)]).unwrap();
    let (f0, f1) = (v.file(), p.file());
    assert_eq!(f1.mass.mass_kg, f0.mass.mass_kg + 5.0);
    let g = ufss_sim::vehicle::params::G;
    let want = f0.mass.net_buoyancy_n - 5.0 * g - 10.0;
    assert!((f1.mass.net_buoyancy_n - want).abs() < 1e-9);
    let displacement = |f: &ufss_sim::vehicle::params::VehicleFile| {
        f.mass.reference_density_kg_m3 * f.hull.volume_m3 * g
    };
    assert!((displacement(f1) - displacement(f0) + 10.0).abs() < 1e-6);
}

#[test]
fn bad_perturbations_are_refused_by_name() {
    let e = perturbed(&[("Mq", 1.1)]).unwrap_err();
    assert!(
        e.contains("unknown term `Mq`") && e.contains("damping.linear[4]"),
        "{e}"
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = perturbed(&[("damping.linear[4]", bad)]).unwrap_err();
        assert!(e.contains("damping.linear[4]") && e.contains("> 0"), "{e}");
    }
    let e = perturbed(&[("mass", f64::NAN)]).unwrap_err();
    assert!(e.contains("`mass`") && e.contains("finite"), "{e}");
    let e = perturbed(&[("mass", 1.0), ("mass", 2.0)]).unwrap_err();
    assert!(e.contains("twice"), "{e}");
    // Re-validated: an elevator effectiveness over 1 is refused as the file would be.
    let e = perturbed(&[("elevators.deflection_effectiveness", 4.0)]).unwrap_err();
    assert!(
        e.contains("perturbed by elevators.deflection_effectiveness=4.0:")
            && e.contains("deflection_effectiveness")
            && e.contains("allowed [0, 1]"),
        "{e}"
    );
    // Too light to carry its ballast: refused, the perturbation named.
    let e = perturbed(&[("mass", -3600.0)]).unwrap_err();
    assert!(e.contains("perturbed by mass=-3600.0kg: "), "{e}");
    assert!(term("mass").is_some() && term("Mq").is_none());
}
