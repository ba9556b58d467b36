//! Vehicle parameter files (`vehicles/*.toml`): the file schema, its validation and the
//! derived SI model ([`VehicleParams`]).
//!
//! Keys carry their unit as a suffix (`_m`, `_kg`, `_kg_m2`, `_deg`, `_rpm`, `_s`, `_w`, ...).
//! Unknown keys, missing required keys and non-physical values are refused with a message
//! naming the file, the key, the value and the allowed range.
use super::math::{cross, M6, V3};
use crate::files::{key_line, FileError, Problem};
use serde::Deserialize;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// Standard gravity (m/s^2).
pub use ufss_flight::units::G;

/// Relative tolerance of the buoyancy consistency check: `|rho V g - m g - B_net|` must not
/// exceed this fraction of the displacement `rho V g`.
pub const BUOYANCY_TOLERANCE: f64 = 0.005;

/// A refused vehicle file: every problem found, one line each
/// ([`crate::files::FileError`]: `file:line: key: what; what is allowed`).
pub type VehicleFileError = FileError;

/// `[vehicle]`: identity and provenance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetaFile {
    /// Short name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Where the numbers come from (required: every file documents its provenance).
    pub provenance: String,
    /// Nominal cruise speed through the water (m/s): the command line's default speed.
    #[serde(default)]
    pub cruise_speed_m_s: Option<f64>,
    /// Nominal cruise depth (m): the command line's default depth.
    #[serde(default)]
    pub cruise_depth_m: Option<f64>,
}

/// `[hull]`: geometry of the body of revolution.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullFile {
    /// Overall length (m).
    pub length_m: f64,
    /// Maximum diameter (m).
    pub max_diameter_m: f64,
    /// Displaced volume at the reference temperature and zero gauge pressure (m^3).
    pub volume_m3: f64,
    /// Body x of the profile stations (m, forward positive, strictly decreasing from nose to tail).
    pub profile_x_m: Vec<f64>,
    /// Hull diameter at each station (m).
    pub profile_diameter_m: Vec<f64>,
    /// Number of strips for cross-flow drag and surface buoyancy.
    pub strips: usize,
    /// `"midpoint"` (strip centres, total width L) or `"fossen_endpoints"` (n + 1 points from
    /// tail to nose, each of width L/n, as crossFlowDrag in Fossen's gnc.py).
    pub strip_rule: String,
    /// 2-D cross-flow drag coefficient of a section.
    pub crossflow_cd: f64,
    /// `"both"` (axisymmetric cross-flow) or `"horizontal"` (sway/yaw only, as Fossen's REMUS).
    pub crossflow_planes: String,
    /// Hull volumetric compressibility (1/Pa); sea water's is about 4.4e-10.
    pub compressibility_per_pa: f64,
    /// Hull volumetric thermal expansion (1/K).
    pub thermal_expansion_per_k: f64,
    /// Temperature at which `volume_m3` is stated (deg C).
    pub reference_temperature_c: f64,
}

/// `[mass]`: rigid-body mass properties (at the nominal ballast and trim positions).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassFile {
    /// Mass including nominal ballast water and the trim mass (kg).
    pub mass_kg: f64,
    /// Net buoyancy (upward positive) at the reference density, at the surface (N).
    pub net_buoyancy_n: f64,
    /// Sea-water density for which `net_buoyancy_n` is stated (kg/m^3).
    pub reference_density_kg_m3: f64,
    /// Centre of gravity relative to the body origin CO (m).
    pub cg_m: [f64; 3],
    /// Centre of buoyancy relative to CO (m).
    pub cb_m: [f64; 3],
    /// Principal moments of inertia about the CG (kg m^2).
    pub inertia_kg_m2: [f64; 3],
}

/// `[added_mass]`: the hydrodynamic added-mass matrix M_A in CO (positive entries).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddedMassFile {
    /// -X_udot (kg).
    pub surge_kg: f64,
    /// -Y_vdot (kg).
    pub sway_kg: f64,
    /// -Z_wdot (kg).
    pub heave_kg: f64,
    /// -K_pdot (kg m^2).
    pub roll_kg_m2: f64,
    /// -M_qdot (kg m^2).
    pub pitch_kg_m2: f64,
    /// -N_rdot (kg m^2).
    pub yaw_kg_m2: f64,
    /// -Y_rdot = -N_vdot (kg m).
    #[serde(default)]
    pub sway_yaw_kg_m: f64,
    /// -Z_qdot = -M_wdot (kg m).
    #[serde(default)]
    pub heave_pitch_kg_m: f64,
    /// `"full"`: C_A(nu_r) from M_A (Fossen 2021, eq. (6.43)); `"fossen_pruned"`: with the Munk
    /// and quadratic pitch/yaw terms removed as in Fossen's remus100.py.
    pub coriolis: String,
}

/// `[damping]`: linear and quadratic damping.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingFile {
    /// Linear damping diagonal (N s/m for surge/sway/heave, N m s/rad for roll/pitch/yaw).
    pub linear: [f64; 6],
    /// Surge and sway linear damping multiplied by exp(-k U_r) (1/(m/s)); 0 = constant.
    pub linear_fade_per_m_s: f64,
    /// Quadratic roll damping K_p|p| (N m s^2/rad^2).
    pub roll_quadratic: f64,
}

/// `[lift]`: hull lift and drag as a low-aspect-ratio wing (Beard & McLain 2012; Fossen 2021,
/// Section 8.4.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftFile {
    /// Reference area (m^2).
    pub area_m2: f64,
    /// Lift-curve slope (1/rad); with `planes = "both"` and `cl_alpha_vertical_per_rad`
    /// given, the horizontal-plane (sideslip) slope.
    pub cl_alpha_per_rad: f64,
    /// Vertical-plane (angle of attack) slope for a hull that is not axisymmetric (1/rad);
    /// default: `cl_alpha_per_rad`.
    #[serde(default)]
    pub cl_alpha_vertical_per_rad: Option<f64>,
    /// Zero-lift drag coefficient on `area_m2` (axial drag of hull and appendages).
    pub cd0: f64,
    /// Aspect ratio for induced drag.
    pub aspect_ratio: f64,
    /// Oswald efficiency.
    pub oswald: f64,
    /// Body x of the centre of lift (m).
    pub x_m: f64,
    /// `"both"` (axisymmetric) or `"vertical"` (alpha only, as Fossen's REMUS).
    pub planes: String,
}

/// `[[fin]]`: one control surface.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinFile {
    /// `"upper_rudder"`, `"lower_rudder"`, `"port_elevator"` or `"starboard_elevator"`.
    pub name: String,
    /// Centre of pressure relative to CO (m).
    pub position_m: [f64; 3],
    /// Planform area (m^2).
    pub area_m2: f64,
    /// Lift-curve slope (1/rad).
    pub cl_alpha_per_rad: f64,
    /// Profile drag coefficient.
    pub cd0: f64,
    /// Lift of a deflection relative to the same angle of attack (1 for an all-moving fin,
    /// about 0.5-0.7 for a trailing-edge flap on a fixed fin).
    pub deflection_effectiveness: f64,
    /// Stall angle (deg); lift falls to zero at 90 deg beyond it.
    pub stall_deg: f64,
    /// Deflection limit (deg).
    pub max_deflection_deg: f64,
    /// Servo rate limit (deg/s).
    pub max_rate_deg_s: f64,
    /// Servo first-order time constant (s).
    pub time_constant_s: f64,
    /// `"local"`: angle of attack from the local flow at the fin; `"fossen"`: deflection only,
    /// drag CL delta^2, as Fossen's remus100.py.
    pub flow_model: String,
}

/// `[propeller]`: thrust and torque from rpm (open-water KT, KQ linear in J) and the motor.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerFile {
    /// Diameter (m).
    pub diameter_m: f64,
    /// KT at J = 0.
    pub kt0: f64,
    /// dKT/dJ.
    pub kt_slope: f64,
    /// KQ at J = 0.
    pub kq0: f64,
    /// dKQ/dJ.
    pub kq_slope: f64,
    /// Wake fraction w (Va = (1 - w) U).
    pub wake_fraction: f64,
    /// Thrust deduction t (X = (1 - t) T).
    pub thrust_deduction: f64,
    /// Fraction of the shaft torque felt by the hull in roll (signed).
    pub roll_torque_factor: f64,
    /// Maximum shaft speed (rpm).
    pub max_rpm: f64,
    /// Maximum shaft power (W).
    pub max_power_w: f64,
    /// Shaft-speed first-order time constant (s).
    pub time_constant_s: f64,
    /// Shaft acceleration limit (rpm/s).
    pub max_rate_rpm_s: f64,
}

/// `[ballast]`: variable-buoyancy water tank.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallastFile {
    /// Tank capacity (kg of water).
    pub capacity_kg: f64,
    /// Water in the tank at the nominal condition of `[mass]` (kg).
    pub nominal_kg: f64,
    /// Pump rate (kg/s).
    pub pump_rate_kg_s: f64,
    /// Tank centroid relative to CO (m).
    pub position_m: [f64; 3],
}

/// `[trim_mass]`: moving (mercury) trim mass on the body x axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrimMassFile {
    /// Moving mass (kg), part of `mass.mass_kg`.
    pub mass_kg: f64,
    /// Travel from the nominal position: [aft limit, forward limit] (m).
    pub travel_m: [f64; 2],
    /// Shift rate (m/s).
    pub rate_m_s: f64,
}

/// `[battery]`: lead-acid battery.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryFile {
    /// Usable energy at the rated discharge (Wh).
    pub capacity_wh: f64,
    /// Hotel load: electronics and sensors (W).
    pub hotel_power_w: f64,
    /// Motor and inverter efficiency (shaft / electrical).
    pub motor_efficiency: f64,
    /// Peukert exponent (1 = ideal; lead-acid about 1.1-1.3).
    pub peukert_exponent: f64,
    /// Power at which `capacity_wh` is rated (W).
    pub rated_power_w: f64,
}

/// The whole vehicle file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// Identity.
    pub vehicle: MetaFile,
    /// Hull geometry.
    pub hull: HullFile,
    /// Mass properties.
    pub mass: MassFile,
    /// Added mass.
    pub added_mass: AddedMassFile,
    /// Damping.
    pub damping: DampingFile,
    /// Hull lift.
    pub lift: LiftFile,
    /// Control surfaces.
    pub fin: Vec<FinFile>,
    /// Propeller and motor.
    pub propeller: PropellerFile,
    /// Variable ballast (optional).
    pub ballast: Option<BallastFile>,
    /// Moving trim mass (optional).
    pub trim_mass: Option<TrimMassFile>,
    /// Battery (optional).
    pub battery: Option<BatteryFile>,
}

/// Which plane(s) a hull force acts in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Planes {
    /// Axisymmetric: both the horizontal and vertical planes.
    Both,
    /// Horizontal plane only (sway/yaw).
    Horizontal,
    /// Vertical plane only (heave/pitch).
    Vertical,
}

/// Fin force model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinFlow {
    /// Angle of attack = deflection minus local flow angle at the fin; lift normal to the flow.
    Local,
    /// Deflection only (Fossen's remus100.py).
    Fossen,
}

/// A control surface in SI.
#[derive(Debug, Clone)]
pub struct Fin {
    /// Name.
    pub name: String,
    /// Centre of pressure (m, body).
    pub r: V3,
    /// Unit normal of the fin plane (body).
    pub normal: V3,
    /// +1 or -1: a positive deflection gives force along `sign * normal`.
    pub sign: f64,
    /// Area (m^2).
    pub area: f64,
    /// Lift-curve slope (1/rad).
    pub cl_alpha: f64,
    /// Profile drag coefficient.
    pub cd0: f64,
    /// Deflection effectiveness (see [`FinFile`]).
    pub effectiveness: f64,
    /// Stall angle (rad).
    pub stall: f64,
    /// Deflection limit (rad).
    pub max_deflection: f64,
    /// Rate limit (rad/s).
    pub max_rate: f64,
    /// Servo time constant (s).
    pub time_constant: f64,
    /// Force model.
    pub flow: FinFlow,
}

/// The four fins in the fixed order used for control vectors.
pub const FIN_NAMES: [&str; 4] = [
    "upper_rudder",
    "lower_rudder",
    "port_elevator",
    "starboard_elevator",
];

/// Validated vehicle model in SI units: built only by the checked constructors
/// ([`VehicleParams::from_toml_str`], [`VehicleParams::load`], [`VehicleParams::from_file`])
/// and read through getters, so a model is never changed after its checks.
#[derive(Debug, Clone)]
pub struct VehicleParams {
    /// As read from the file.
    pub(crate) file: VehicleFile,
    /// Where it was read from.
    pub(crate) source: PathBuf,
    /// Mass (kg) at nominal ballast.
    pub(crate) mass: f64,
    /// CG relative to CO at nominal trim (m).
    pub(crate) r_g: V3,
    /// CB relative to CO (m).
    pub(crate) r_b: V3,
    /// Principal inertia about CG (kg m^2).
    pub(crate) inertia: V3,
    /// Added-mass matrix (CO).
    pub(crate) m_a: M6,
    /// Fossen-pruned C_A.
    pub(crate) ca_pruned: bool,
    /// Displaced volume at reference conditions (m^3).
    pub(crate) volume: f64,
    /// Strip centres (body x, m), widths (m) and diameters (m).
    pub(crate) strips: Vec<(f64, f64, f64)>,
    /// Cross-flow planes.
    pub(crate) crossflow_planes: Planes,
    /// Lift planes.
    pub(crate) lift_planes: Planes,
    /// Fins in [`FIN_NAMES`] order.
    pub(crate) fins: [Fin; 4],
}

/// Collects every problem of one vehicle file, each with its key and (when the text is
/// known) its line.
struct Check<'a> {
    file: &'a Path,
    text: Option<&'a str>,
    problems: RefCell<Vec<Problem>>,
}

impl<'a> Check<'a> {
    fn new(file: &'a Path, text: Option<&'a str>) -> Self {
        Self {
            file,
            text,
            problems: RefCell::new(Vec::new()),
        }
    }
    fn add(&self, key: &str, message: impl Into<String>) {
        self.problems.borrow_mut().push(Problem {
            line: self.text.and_then(|t| key_line(t, key)),
            key: key.to_string(),
            message: message.into(),
        });
    }
    fn range(&self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !v.is_finite() || v < lo || v > hi {
            self.add(
                key,
                format!("value {v} is out of range; allowed [{lo}, {hi}] {unit}"),
            );
        }
    }
    fn positive(&self, key: &str, v: f64, hi: f64, unit: &str) {
        if !v.is_finite() || v <= 0.0 || v > hi {
            self.add(
                key,
                format!("value {v} is out of range; allowed (0, {hi}] {unit}"),
            );
        }
    }
    /// `v` when allowed; otherwise the problem is recorded and the first allowed value stands
    /// in (the file is refused at the end of the checks).
    fn choice<'s>(&self, key: &str, v: &'s str, allowed: &[&'s str]) -> &'s str {
        if allowed.contains(&v) {
            v
        } else {
            self.add(
                key,
                format!(
                    "value \"{v}\" is not allowed; allowed: {}",
                    allowed.join(", ")
                ),
            );
            allowed[0]
        }
    }
    /// Every problem found, in file order, or nothing.
    fn finish(&self) -> Result<(), VehicleFileError> {
        let problems = self.problems.take();
        if problems.is_empty() {
            return Ok(());
        }
        Err(FileError {
            file: self.file.to_path_buf(),
            problems,
        }
        .in_file_order())
    }
}

/// The added-mass matrix M_A in CO (symmetric; Fossen 2021, eq. (6.33)).
fn added_mass_matrix(a: &AddedMassFile) -> M6 {
    let mut m_a = [[0.0; 6]; 6];
    m_a[0][0] = a.surge_kg;
    m_a[1][1] = a.sway_kg;
    m_a[2][2] = a.heave_kg;
    m_a[3][3] = a.roll_kg_m2;
    m_a[4][4] = a.pitch_kg_m2;
    m_a[5][5] = a.yaw_kg_m2;
    m_a[1][5] = a.sway_yaw_kg_m;
    m_a[5][1] = a.sway_yaw_kg_m;
    m_a[2][4] = a.heave_pitch_kg_m;
    m_a[4][2] = a.heave_pitch_kg_m;
    m_a
}

/// Hull strips (body x of the centre, width, diameter), nose to tail with the diameter
/// interpolated in the profile: midpoints, or Fossen's end points when `endpoints`.
fn hull_strips(h: &HullFile, endpoints: bool) -> Vec<(f64, f64, f64)> {
    let xs: Vec<f64> = h.profile_x_m.iter().rev().copied().collect();
    let ds: Vec<f64> = h.profile_diameter_m.iter().rev().copied().collect();
    let x_nose = h.profile_x_m[0];
    let x_tail = *h.profile_x_m.last().unwrap_or(&x_nose);
    let n = h.strips;
    let dx = (x_nose - x_tail) / n as f64;
    if endpoints {
        (0..=n)
            .map(|i| {
                let x = x_tail + i as f64 * dx;
                (x, dx, super::math::interp(&xs, &ds, x))
            })
            .collect()
    } else {
        (0..n)
            .map(|i| {
                let x = x_tail + (i as f64 + 0.5) * dx;
                (x, dx, super::math::interp(&xs, &ds, x))
            })
            .collect()
    }
}

/// Checks the vehicle's nominal cruise point, when the file gives one (the vehicle commands'
/// default speed and depth).
fn check_cruise(c: &Check<'_>, file: &VehicleFile) {
    if let Some(v) = file.vehicle.cruise_speed_m_s {
        c.positive("vehicle.cruise_speed_m_s", v, 100.0, "m/s");
    }
    if let Some(v) = file.vehicle.cruise_depth_m {
        c.range("vehicle.cruise_depth_m", v, 0.0, 11_000.0, "m");
    }
}

/// Checks the hull: dimensions, profile, strips, cross-flow and compressibility.
fn check_hull(c: &Check<'_>, file: &VehicleFile) -> Planes {
    let h = &file.hull;
    c.positive("hull.length_m", h.length_m, 1000.0, "m");
    c.positive(
        "hull.max_diameter_m",
        h.max_diameter_m,
        h.length_m,
        "m (at most hull.length_m)",
    );
    c.positive(
        "hull.volume_m3",
        h.volume_m3,
        h.length_m * h.max_diameter_m.powi(2),
        "m^3 (at most length x diameter^2)",
    );
    if h.profile_x_m.len() < 2 || h.profile_x_m.len() != h.profile_diameter_m.len() {
        c.add(
            "hull.profile_diameter_m",
            format!(
                "needs the same number of entries as hull.profile_x_m (at least 2); got {} and {}",
                h.profile_diameter_m.len(),
                h.profile_x_m.len()
            ),
        );
    }
    for w in h.profile_x_m.windows(2) {
        if w[1] >= w[0] {
            c.add(
                "hull.profile_x_m",
                "stations must be strictly decreasing (nose first, body x forward positive)",
            );
            break;
        }
    }
    for (i, &d) in h.profile_diameter_m.iter().enumerate() {
        c.range(
            &format!("hull.profile_diameter_m[{i}]"),
            d,
            0.0,
            h.max_diameter_m * 1.0001,
            "m (0 to hull.max_diameter_m)",
        );
    }
    if !(2..=200).contains(&h.strips) {
        c.add(
            "hull.strips",
            format!("value {} is out of range; allowed [2, 200]", h.strips),
        );
    }
    c.range("hull.crossflow_cd", h.crossflow_cd, 0.0, 3.0, "");
    let crossflow_planes = match c.choice(
        "hull.crossflow_planes",
        &h.crossflow_planes,
        &["both", "horizontal"],
    ) {
        "both" => Planes::Both,
        _ => Planes::Horizontal,
    };
    c.range(
        "hull.compressibility_per_pa",
        h.compressibility_per_pa,
        0.0,
        1e-8,
        "1/Pa",
    );
    c.range(
        "hull.thermal_expansion_per_k",
        h.thermal_expansion_per_k,
        -1e-3,
        1e-3,
        "1/K",
    );
    c.range(
        "hull.reference_temperature_c",
        h.reference_temperature_c,
        -5.0,
        40.0,
        "deg C",
    );
    crossflow_planes
}

/// Checks the mass: mass, inertia, CG below CB, and the buoyancy balance.
fn check_mass(c: &Check<'_>, file: &VehicleFile) {
    let h = &file.hull;
    let m = &file.mass;
    c.positive("mass.mass_kg", m.mass_kg, 1e7, "kg");
    c.range(
        "mass.reference_density_kg_m3",
        m.reference_density_kg_m3,
        super::ocean::DENSITY_RANGE.0,
        super::ocean::DENSITY_RANGE.1,
        "kg/m^3",
    );
    for (i, v) in m.inertia_kg_m2.iter().enumerate() {
        c.positive(&format!("mass.inertia_kg_m2[{i}]"), *v, 1e9, "kg m^2");
    }
    let [ix, iy, iz] = m.inertia_kg_m2;
    if ix + iy < iz || iy + iz < ix || ix + iz < iy {
        c.add(
            "mass.inertia_kg_m2",
            "principal moments violate the triangle inequality (Ix + Iy >= Iz etc.)",
        );
    }
    for (k, r) in [("mass.cg_m", m.cg_m), ("mass.cb_m", m.cb_m)] {
        for (i, v) in r.iter().enumerate() {
            c.range(
                &format!("{k}[{i}]"),
                *v,
                -0.5 * h.length_m,
                0.5 * h.length_m,
                "m (within half the hull length of CO)",
            );
        }
    }
    if m.cg_m[2] <= m.cb_m[2] {
        c.add("mass.cg_m", format!(
            "the CG must be below the CB for roll stability: cg_m[2] = {} must exceed cb_m[2] = {} (z down)",
            m.cg_m[2], m.cb_m[2]
        ));
    }
    let displacement = m.reference_density_kg_m3 * h.volume_m3 * G;
    let residual = displacement - m.mass_kg * G - m.net_buoyancy_n;
    if residual.abs() > BUOYANCY_TOLERANCE * displacement {
        c.add("mass.net_buoyancy_n", format!(
            "inconsistent with volume and mass: rho V g - m g = {:.1} N but net_buoyancy_n = {:.1} N; \
             allowed difference {:.1} N ({}% of the displacement)",
            displacement - m.mass_kg * G,
            m.net_buoyancy_n,
            BUOYANCY_TOLERANCE * displacement,
            BUOYANCY_TOLERANCE * 100.0
        ));
    }
}

/// Checks the added mass: the diagonal terms and the Coriolis form (true: Fossen-pruned).
fn check_added_mass(c: &Check<'_>, file: &VehicleFile) -> bool {
    let h = &file.hull;
    let m = &file.mass;
    let a = &file.added_mass;
    for (k, v, unit) in [
        ("added_mass.surge_kg", a.surge_kg, "kg"),
        ("added_mass.sway_kg", a.sway_kg, "kg"),
        ("added_mass.heave_kg", a.heave_kg, "kg"),
        ("added_mass.roll_kg_m2", a.roll_kg_m2, "kg m^2"),
        ("added_mass.pitch_kg_m2", a.pitch_kg_m2, "kg m^2"),
        ("added_mass.yaw_kg_m2", a.yaw_kg_m2, "kg m^2"),
    ] {
        c.range(
            k,
            v,
            0.0,
            10.0 * m.mass_kg.max(1.0) * h.length_m.powi(2).max(1.0),
            unit,
        );
    }
    let ca_pruned = c.choice(
        "added_mass.coriolis",
        &a.coriolis,
        &["full", "fossen_pruned"],
    ) == "fossen_pruned";
    ca_pruned
}

/// Checks the damping: linear, fading and quadratic roll terms, none adding energy.
fn check_damping(c: &Check<'_>, file: &VehicleFile) {
    let d = &file.damping;
    for (i, v) in d.linear.iter().enumerate() {
        c.range(
            &format!("damping.linear[{i}]"),
            *v,
            0.0,
            1e9,
            "(SI, non-negative: damping may not add energy)",
        );
    }
    c.range(
        "damping.linear_fade_per_m_s",
        d.linear_fade_per_m_s,
        0.0,
        100.0,
        "1/(m/s)",
    );
    c.range(
        "damping.roll_quadratic",
        d.roll_quadratic,
        0.0,
        1e9,
        "N m s^2/rad^2",
    );
}

/// Checks the hull lift: area, slopes, drag, planes.
fn check_lift(c: &Check<'_>, file: &VehicleFile) -> Planes {
    let h = &file.hull;
    let l = &file.lift;
    c.range("lift.area_m2", l.area_m2, 0.0, 1e4, "m^2");
    c.range(
        "lift.cl_alpha_per_rad",
        l.cl_alpha_per_rad,
        0.0,
        10.0,
        "1/rad",
    );
    if let Some(v) = l.cl_alpha_vertical_per_rad {
        c.range("lift.cl_alpha_vertical_per_rad", v, 0.0, 10.0, "1/rad");
    }
    c.range("lift.cd0", l.cd0, 0.0, 2.0, "");
    c.positive("lift.aspect_ratio", l.aspect_ratio, 100.0, "");
    c.positive("lift.oswald", l.oswald, 1.0, "");
    c.range("lift.x_m", l.x_m, -0.5 * h.length_m, 0.5 * h.length_m, "m");
    let lift_planes = match c.choice("lift.planes", &l.planes, &["both", "vertical"]) {
        "both" => Planes::Both,
        _ => Planes::Vertical,
    };
    lift_planes
}

/// Checks the fins: the four named surfaces, their sections and geometry.
fn check_fins(c: &Check<'_>, file: &VehicleFile) -> Vec<Fin> {
    let h = &file.hull;
    if file.fin.len() != 4 {
        c.add(
            "fin",
            format!(
                "exactly four [[fin]] tables are needed ({}); got {}",
                FIN_NAMES.join(", "),
                file.fin.len()
            ),
        );
    }
    let mut fins: Vec<Fin> = Vec::with_capacity(4);
    for (i, want) in FIN_NAMES.iter().enumerate() {
        let Some(f) = file.fin.iter().find(|f| f.name == *want) else {
            c.add(
                &format!("fin[{i}].name"),
                format!(
                    "no fin named \"{want}\"; the four fins must be named {}",
                    FIN_NAMES.join(", ")
                ),
            );
            continue;
        };
        let k = |s: &str| format!("fin[name=\"{want}\"].{s}");
        c.range(&k("area_m2"), f.area_m2, 0.0, 1e3, "m^2");
        c.range(
            &k("cl_alpha_per_rad"),
            f.cl_alpha_per_rad,
            0.0,
            2.0 * std::f64::consts::PI,
            "1/rad",
        );
        c.range(&k("cd0"), f.cd0, 0.0, 2.0, "");
        c.range(
            &k("deflection_effectiveness"),
            f.deflection_effectiveness,
            0.0,
            1.0,
            "",
        );
        c.range(&k("stall_deg"), f.stall_deg, 1.0, 89.0, "deg");
        c.positive(&k("max_deflection_deg"), f.max_deflection_deg, 90.0, "deg");
        c.positive(&k("max_rate_deg_s"), f.max_rate_deg_s, 1e4, "deg/s");
        c.range(&k("time_constant_s"), f.time_constant_s, 0.0, 100.0, "s");
        for (j, v) in f.position_m.iter().enumerate() {
            c.range(
                &k(&format!("position_m[{j}]")),
                *v,
                -h.length_m,
                h.length_m,
                "m",
            );
        }
        let flow = match c.choice(&k("flow_model"), &f.flow_model, &["local", "fossen"]) {
            "local" => FinFlow::Local,
            _ => FinFlow::Fossen,
        };
        let rudder = want.ends_with("rudder");
        // Span direction: from the axis out through the fin; on the axis, by kind.
        let (py, pz) = (f.position_m[1], f.position_m[2]);
        let rr = (py * py + pz * pz).sqrt();
        let span: V3 = if rr > 1e-9 {
            [0.0, py / rr, pz / rr]
        } else if rudder {
            if *want == "upper_rudder" {
                [0.0, 0.0, -1.0]
            } else {
                [0.0, 0.0, 1.0]
            }
        } else if *want == "starboard_elevator" {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, -1.0, 0.0]
        };
        let normal = cross([1.0, 0.0, 0.0], span);
        // Positive rudder: force to port (-y) at the tail, i.e. positive (starboard) yaw
        // moment; positive elevator ("up", trailing edge up): downward force, nose up.
        let want_dir: V3 = if rudder {
            [0.0, -1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        let s = super::math::dot(normal, want_dir);
        if s.abs() < 0.5 {
            c.add(
                &k("position_m"),
                format!(
                "a {} must stand {}; its position gives a fin plane that cannot produce that force",
                if rudder { "rudder" } else { "elevator" },
                if rudder { "vertically (y = 0)" } else { "horizontally (z = 0)" }
            ),
            );
            continue;
        }
        fins.push(Fin {
            name: want.to_string(),
            r: f.position_m,
            normal,
            sign: s.signum(),
            area: f.area_m2,
            cl_alpha: f.cl_alpha_per_rad,
            cd0: f.cd0,
            effectiveness: f.deflection_effectiveness,
            stall: f.stall_deg.to_radians(),
            max_deflection: f.max_deflection_deg.to_radians(),
            max_rate: f.max_rate_deg_s.to_radians(),
            time_constant: f.time_constant_s,
            flow,
        });
    }
    fins
}

/// Checks the propeller: open-water coefficients, limits and lags.
fn check_propeller(c: &Check<'_>, file: &VehicleFile) {
    let h = &file.hull;
    let p = &file.propeller;
    c.positive(
        "propeller.diameter_m",
        p.diameter_m,
        h.max_diameter_m * 2.0,
        "m",
    );
    c.range("propeller.kt0", p.kt0, 0.0, 2.0, "");
    c.range(
        "propeller.kt_slope",
        p.kt_slope,
        -5.0,
        0.0,
        "(dKT/dJ, non-positive)",
    );
    c.range("propeller.kq0", p.kq0, 0.0, 1.0, "");
    c.range(
        "propeller.kq_slope",
        p.kq_slope,
        -2.0,
        0.0,
        "(dKQ/dJ, non-positive)",
    );
    c.range("propeller.wake_fraction", p.wake_fraction, 0.0, 0.6, "");
    c.range(
        "propeller.thrust_deduction",
        p.thrust_deduction,
        0.0,
        0.5,
        "",
    );
    c.range(
        "propeller.roll_torque_factor",
        p.roll_torque_factor,
        -1.0,
        1.0,
        "",
    );
    c.positive("propeller.max_rpm", p.max_rpm, 1e5, "rpm");
    c.positive("propeller.max_power_w", p.max_power_w, 1e8, "W");
    c.range(
        "propeller.time_constant_s",
        p.time_constant_s,
        0.0,
        100.0,
        "s",
    );
    c.positive("propeller.max_rate_rpm_s", p.max_rate_rpm_s, 1e6, "rpm/s");
}

/// Checks the ballast tank, trim mass and battery, when fitted.
fn check_stores(c: &Check<'_>, file: &VehicleFile) {
    let h = &file.hull;
    let m = &file.mass;
    if let Some(b) = &file.ballast {
        c.range(
            "ballast.capacity_kg",
            b.capacity_kg,
            0.0,
            m.mass_kg,
            "kg (at most the vehicle mass)",
        );
        c.range(
            "ballast.nominal_kg",
            b.nominal_kg,
            0.0,
            b.capacity_kg,
            "kg (0 to ballast.capacity_kg)",
        );
        c.positive("ballast.pump_rate_kg_s", b.pump_rate_kg_s, 1e4, "kg/s");
        for (j, v) in b.position_m.iter().enumerate() {
            c.range(
                &format!("ballast.position_m[{j}]"),
                *v,
                -0.5 * h.length_m,
                0.5 * h.length_m,
                "m",
            );
        }
    }
    if let Some(t) = &file.trim_mass {
        c.range(
            "trim_mass.mass_kg",
            t.mass_kg,
            0.0,
            0.5 * m.mass_kg,
            "kg (at most half the vehicle mass)",
        );
        c.range(
            "trim_mass.travel_m[0]",
            t.travel_m[0],
            -h.length_m,
            0.0,
            "m (aft limit, <= 0)",
        );
        c.range(
            "trim_mass.travel_m[1]",
            t.travel_m[1],
            0.0,
            h.length_m,
            "m (forward limit, >= 0)",
        );
        c.positive("trim_mass.rate_m_s", t.rate_m_s, 100.0, "m/s");
    }
    if let Some(bt) = &file.battery {
        c.positive("battery.capacity_wh", bt.capacity_wh, 1e9, "Wh");
        c.range("battery.hotel_power_w", bt.hotel_power_w, 0.0, 1e7, "W");
        c.positive("battery.motor_efficiency", bt.motor_efficiency, 1.0, "");
        c.range(
            "battery.peukert_exponent",
            bt.peukert_exponent,
            1.0,
            1.6,
            "",
        );
        c.positive("battery.rated_power_w", bt.rated_power_w, 1e8, "W");
    }
}

impl VehicleParams {
    /// Parse and validate vehicle TOML text; `source` names the file in error messages.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self, VehicleFileError> {
        let file: VehicleFile =
            toml::from_str(text).map_err(|e| FileError::toml(source, text, &e))?;
        Self::checked(file, source, Some(text))
    }

    /// Read a vehicle file from disk.
    pub fn load(path: &Path) -> Result<Self, VehicleFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FileError::unreadable(path, "vehicle", &e))?;
        Self::from_toml_str(&text, path)
    }

    /// Validate a parsed file and derive the SI model.
    pub fn from_file(file: VehicleFile, source: &Path) -> Result<Self, VehicleFileError> {
        Self::checked(file, source, None)
    }

    fn checked(
        file: VehicleFile,
        source: &Path,
        text: Option<&str>,
    ) -> Result<Self, VehicleFileError> {
        let c = Check::new(source, text);
        // Each part of the file in turn; every problem is collected.
        check_cruise(&c, &file);
        let crossflow_planes = check_hull(&c, &file);
        check_mass(&c, &file);
        let ca_pruned = check_added_mass(&c, &file);
        check_damping(&c, &file);
        let lift_planes = check_lift(&c, &file);
        let fins = check_fins(&c, &file);
        check_propeller(&c, &file);
        check_stores(&c, &file);
        let h = &file.hull;
        let m = &file.mass;
        let a = &file.added_mass;
        let endpoints = c.choice(
            "hull.strip_rule",
            &h.strip_rule,
            &["midpoint", "fossen_endpoints"],
        ) == "fossen_endpoints";
        // Every check done: refuse the file with all its problems, or derive the model.
        c.finish()?;

        // Derived model.
        let m_a = added_mass_matrix(a);
        let strips = hull_strips(h, endpoints);
        let fins: [Fin; 4] = fins
            .try_into()
            .map_err(|_| FileError::one(source, None, "fin", "internal: fin list"))?;
        Ok(Self {
            mass: m.mass_kg,
            r_g: m.cg_m,
            r_b: m.cb_m,
            inertia: m.inertia_kg_m2,
            m_a,
            ca_pruned,
            volume: h.volume_m3,
            strips,
            crossflow_planes,
            lift_planes,
            fins,
            source: source.to_path_buf(),
            file,
        })
    }

    /// Vehicle name.
    pub fn name(&self) -> &str {
        &self.file.vehicle.name
    }

    /// The file as read (validated; units as the file's key suffixes).
    pub fn file(&self) -> &VehicleFile {
        &self.file
    }

    /// Where the file came from (for messages).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// Mass including the nominal ballast (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// CG relative to CO (m, body axes).
    pub fn r_g(&self) -> V3 {
        self.r_g
    }

    /// CB relative to CO (m, body axes).
    pub fn r_b(&self) -> V3 {
        self.r_b
    }

    /// Principal inertia about the CG (kg m^2).
    pub fn inertia(&self) -> V3 {
        self.inertia
    }

    /// Added-mass matrix M_A in CO.
    pub fn added_mass(&self) -> &M6 {
        &self.m_a
    }

    /// Displaced volume at reference conditions (m^3).
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// The four fins in [`FIN_NAMES`] order.
    pub fn fins(&self) -> &[Fin; 4] {
        &self.fins
    }
}
