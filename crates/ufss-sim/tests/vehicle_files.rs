//! Bad vehicle files give a clear error naming the file, the key and the allowed range.
use std::path::Path;
use ufss_sim::vehicle::{load_vehicle, VehicleParams};

const UFSS: &str = include_str!("../../../vehicles/ufss.toml");

fn refuse(text: &str) -> String {
    let e = VehicleParams::from_toml_str(text, Path::new("bad/vehicle.toml"))
        .expect_err("file should be refused");
    let m = e.to_string();
    assert!(
        m.starts_with("bad/vehicle.toml"),
        "message must name the file: {m}"
    );
    m
}

#[test]
fn shipped_vehicles_load() {
    for name in ["ufss", "remus100", "vehicles/ufss.toml"] {
        let p = load_vehicle(name).or_else(|_| load_vehicle(&format!("../../{name}")));
        assert!(p.is_ok(), "{name}: {:?}", p.err());
    }
}

#[test]
fn unknown_key_is_named() {
    let m = refuse(&UFSS.replace("length_m = 6.096", "length_m = 6.096\nlenght_ft = 20.0"));
    assert!(
        m.contains("lenght_ft") && m.contains("unknown field"),
        "{m}"
    );
    // The key named is the unknown one alone (in its table), not the list of allowed keys
    // after it.
    assert!(m.contains(": hull.lenght_ft: unknown field"), "{m}");
}

#[test]
fn missing_field_is_named() {
    let m = refuse(&UFSS.replace("volume_m3 = 3.5396", ""));
    assert!(m.contains("volume_m3") && m.contains("missing"), "{m}");
}

#[test]
fn negative_mass_is_refused_with_range() {
    let m = refuse(&UFSS.replace("mass_kg = 3616.756", "mass_kg = -3616.756"));
    assert!(m.contains("mass.mass_kg") && m.contains("allowed"), "{m}");
}

#[test]
fn zero_inertia_is_refused_with_range() {
    let m = refuse(&UFSS.replace("inertia_kg_m2 = [537.61,", "inertia_kg_m2 = [0.0,"));
    assert!(
        m.contains("mass.inertia_kg_m2[0]") && m.contains("allowed (0,"),
        "{m}"
    );
}

#[test]
fn fin_limit_over_90_deg_is_refused() {
    let m = refuse(&UFSS.replacen("max_deflection_deg = 25.0", "max_deflection_deg = 95.0", 1));
    assert!(m.contains("max_deflection_deg") && m.contains("90"), "{m}");
}

#[test]
fn buoyancy_inconsistent_with_volume_and_mass_is_refused() {
    let m = refuse(&UFSS.replace("net_buoyancy_n = 111.2055", "net_buoyancy_n = 1111.0"));
    assert!(
        m.contains("mass.net_buoyancy_n") && m.contains("0.5%"),
        "{m}"
    );
    // Within the stated tolerance it is accepted.
    assert!(VehicleParams::from_toml_str(
        &UFSS.replace("net_buoyancy_n = 111.2055", "net_buoyancy_n = 140.0"),
        Path::new("ok.toml")
    )
    .is_ok());
}

#[test]
fn cg_above_cb_is_refused() {
    let m = refuse(&UFSS.replace("cg_m = [0.0, 0.0, 0.0127]", "cg_m = [0.0, 0.0, -0.0127]"));
    assert!(
        m.contains("mass.cg_m") && m.contains("roll stability"),
        "{m}"
    );
}

#[test]
fn bad_choice_lists_the_allowed_values() {
    let m = refuse(&UFSS.replace("coriolis = \"full\"", "coriolis = \"partial\""));
    assert!(
        m.contains("added_mass.coriolis") && m.contains("full, fossen_pruned"),
        "{m}"
    );
}

#[test]
fn wrong_type_is_reported_not_panicked() {
    let m = refuse(&UFSS.replace("strips = 24", "strips = \"many\""));
    let line = UFSS
        .lines()
        .position(|l| l.starts_with("strips = 24"))
        .unwrap()
        + 1;
    assert!(m.contains(&format!(":{line}: hull.strips: ")), "{m}");
}

#[test]
fn missing_file_names_the_path_and_the_shipped_names() {
    let e = load_vehicle("no/such/vehicle.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no/such/vehicle.toml") && e.contains("ufss"),
        "{e}"
    );
}

#[test]
fn every_problem_is_reported_one_line_each_with_its_line_and_key() {
    let text = UFSS
        .replace("crossflow_cd = 0.8", "crossflow_cd = 9.0")
        .replace("coriolis = \"full\"", "coriolis = \"partial\"")
        .replacen("max_deflection_deg = 25.0", "max_deflection_deg = 95.0", 1);
    let m = refuse(&text);
    let lines: Vec<&str> = m.lines().collect();
    let line_of = |pat: &str| text.lines().position(|l| l.starts_with(pat)).unwrap() + 1;
    let want = [
        (line_of("crossflow_cd = 9.0"), "hull.crossflow_cd"),
        (line_of("coriolis = "), "added_mass.coriolis"),
        (
            line_of("max_deflection_deg = 95.0"),
            "fin[name=\"upper_rudder\"].max_deflection_deg",
        ),
    ];
    for (line, key) in want {
        let prefix = format!("bad/vehicle.toml:{line}: {key}: ");
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with(&prefix) && l.contains("allowed")),
            "no line starting {prefix:?} in:\n{m}"
        );
    }
    assert_eq!(lines.len(), 3, "{m}");
}

#[test]
fn the_model_checks_its_ocean_not_only_the_bindings() {
    use ufss_sim::vehicle::{Dynamics, Ocean};
    let p = load_vehicle("ufss").unwrap();
    let e = Dynamics::new(p.clone(), Ocean::uniform(1200.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ocean: density 1200") && e.contains("[990, 1060]"),
        "{e}"
    );
    let mut o = Ocean::default();
    o.profile_salinity_psu.pop();
    let e = Dynamics::new(p, o).unwrap_err().to_string();
    assert!(e.contains("profile_salinity_psu"), "{e}");
}
