//! Vehicle perturbations: scale factors on named hydrodynamic terms of a vehicle file and
//! offsets of its mass and buoyancy, for campaigns over hydrodynamic uncertainty.
//!
//! A term is named by its key in the vehicle file (`damping.linear[4]`,
//! `added_mass.pitch_kg_m2`, `lift.cl_alpha_per_rad`...; a fin term by its pair,
//! `elevators.deflection_effectiveness` scales both elevators). [`TERMS`] is the one table of
//! what may be perturbed. A [`Perturbation`] is validated when made (known names, each once,
//! scales finite and positive, offsets finite); [`Perturbation::apply`] changes the parsed
//! file and re-derives the model through the same checks as a file read from disk
//! ([`VehicleParams::from_file`]) and the mass-range check of [`super::Dynamics::new`], so a
//! perturbed vehicle is refused exactly when the same numbers written in a file would be.
//!
//! Units: a scale is dimensionless; the `mass` offset is in kg, the `buoyancy` offset in N.

use super::params::{VehicleFile, VehicleParams, G};
use std::fmt;

/// What a term's value means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TermKind {
    /// A dimensionless factor on the file's value (1: unchanged; finite and > 0).
    Scale,
    /// An additive offset in SI; the dimension as `ufss.units` names it (`"mass"`, `"force"`).
    Offset(&'static str),
}

/// One perturbable term of a vehicle file.
#[derive(Clone, Copy)]
pub struct Term {
    /// The name in a perturbation (the vehicle file's key where there is one).
    pub name: &'static str,
    /// Scale or offset.
    pub kind: TermKind,
    /// One line: what the term is, with Fossen's symbol where it has one.
    pub help: &'static str,
    /// Applies the value to a parsed file.
    apply: fn(&mut VehicleFile, f64),
}

impl fmt::Debug for Term {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Term")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .finish()
    }
}

/// Scales the fins whose name ends with `suffix` (`"rudder"`, `"elevator"`).
fn fins(file: &mut VehicleFile, suffix: &str, mut f: impl FnMut(&mut super::params::FinFile)) {
    for fin in file.fin.iter_mut().filter(|x| x.name.ends_with(suffix)) {
        f(fin);
    }
}

macro_rules! scale {
    ($name:literal, $help:literal, |$f:ident| $field:expr) => {
        Term {
            name: $name,
            kind: TermKind::Scale,
            help: $help,
            apply: |$f: &mut VehicleFile, s: f64| $field *= s,
        }
    };
}

macro_rules! fin_scale {
    ($name:literal, $suffix:literal, $field:ident, $help:literal) => {
        Term {
            name: $name,
            kind: TermKind::Scale,
            help: $help,
            apply: |f: &mut VehicleFile, s: f64| fins(f, $suffix, |x| x.$field *= s),
        }
    };
}

/// Every term a perturbation may name: the one table (`ufss run --perturb`, campaigns, the
/// docs' list are all made from it).
pub const TERMS: &[Term] = &[
    scale!("added_mass.surge_kg", "surge added mass -X_udot", |f| f.added_mass.surge_kg),
    scale!("added_mass.sway_kg", "sway added mass -Y_vdot", |f| f.added_mass.sway_kg),
    scale!("added_mass.heave_kg", "heave added mass -Z_wdot", |f| f.added_mass.heave_kg),
    scale!("added_mass.roll_kg_m2", "roll added inertia -K_pdot", |f| f
        .added_mass
        .roll_kg_m2),
    scale!("added_mass.pitch_kg_m2", "pitch added inertia -M_qdot", |f| f
        .added_mass
        .pitch_kg_m2),
    scale!("added_mass.yaw_kg_m2", "yaw added inertia -N_rdot", |f| f
        .added_mass
        .yaw_kg_m2),
    scale!("added_mass.sway_yaw_kg_m", "sway-yaw added mass -Y_rdot = -N_vdot", |f| f
        .added_mass
        .sway_yaw_kg_m),
    scale!("added_mass.heave_pitch_kg_m", "heave-pitch added mass -Z_qdot = -M_wdot", |f| f
        .added_mass
        .heave_pitch_kg_m),
    scale!("damping.linear[0]", "linear surge damping -X_u (N s/m)", |f| f
        .damping
        .linear[0]),
    scale!("damping.linear[1]", "linear sway damping -Y_v (N s/m)", |f| f
        .damping
        .linear[1]),
    scale!("damping.linear[2]", "linear heave damping -Z_w (N s/m)", |f| f
        .damping
        .linear[2]),
    scale!("damping.linear[3]", "linear roll damping -K_p (N m s/rad)", |f| f
        .damping
        .linear[3]),
    scale!("damping.linear[4]", "linear pitch damping -M_q (N m s/rad)", |f| f
        .damping
        .linear[4]),
    scale!("damping.linear[5]", "linear yaw damping -N_r (N m s/rad)", |f| f
        .damping
        .linear[5]),
    scale!("damping.roll_quadratic", "quadratic roll damping -K_p|p|", |f| f
        .damping
        .roll_quadratic),
    scale!("hull.crossflow_cd", "hull cross-flow drag coefficient (Y_v|v|, Z_w|w|, M_q|q|, N_r|r|)", |f| f
        .hull
        .crossflow_cd),
    scale!("lift.cl_alpha_per_rad", "hull lift-curve slope (Z_w, M_w at speed; and Y_v, N_v unless the file gives the vertical slope)", |f| f
        .lift
        .cl_alpha_per_rad),
    Term {
        name: "lift.cl_alpha_vertical_per_rad",
        kind: TermKind::Scale,
        help: "hull lift-curve slope in the vertical plane (Z_w, M_w at speed); default the file's lift.cl_alpha_per_rad",
        apply: |f, s| {
            // A file without the vertical slope uses the horizontal one; a unit scale leaves
            // the file as it is.
            let l = &mut f.lift;
            if s != 1.0 || l.cl_alpha_vertical_per_rad.is_some() {
                l.cl_alpha_vertical_per_rad =
                    Some(l.cl_alpha_vertical_per_rad.unwrap_or(l.cl_alpha_per_rad) * s);
            }
        },
    },
    scale!("lift.cd0", "hull zero-lift (axial) drag coefficient (X_u|u|)", |f| f.lift.cd0),
    fin_scale!("rudders.cl_alpha_per_rad", "rudder", cl_alpha_per_rad, "both rudders' lift-curve slope (Y_v, N_v, Y_r, N_r from the fins)"),
    fin_scale!("rudders.deflection_effectiveness", "rudder", deflection_effectiveness, "both rudders' deflection effectiveness (Y_delta_r, N_delta_r)"),
    fin_scale!("rudders.cd0", "rudder", cd0, "both rudders' profile drag coefficient"),
    fin_scale!("elevators.cl_alpha_per_rad", "elevator", cl_alpha_per_rad, "both elevators' lift-curve slope (Z_w, M_w, Z_q, M_q from the fins)"),
    fin_scale!("elevators.deflection_effectiveness", "elevator", deflection_effectiveness, "both elevators' deflection effectiveness (Z_delta_e, M_delta_e)"),
    fin_scale!("elevators.cd0", "elevator", cd0, "both elevators' profile drag coefficient"),
    scale!("propeller.kt0", "propeller thrust coefficient KT at J = 0", |f| f.propeller.kt0),
    scale!("propeller.kq0", "propeller torque coefficient KQ at J = 0", |f| f.propeller.kq0),
    Term {
        name: "mass",
        kind: TermKind::Offset("mass"),
        help: "mass added at the CG (kg; negative removes): the net buoyancy falls by its weight, the inertia about the CG is kept",
        apply: |f, dm| {
            f.mass.mass_kg += dm;
            f.mass.net_buoyancy_n -= dm * G;
        },
    },
    Term {
        name: "buoyancy",
        kind: TermKind::Offset("force"),
        help: "net buoyancy added (N; negative: heavier) as displaced volume at the CB, the mass kept",
        apply: |f, db| {
            f.hull.volume_m3 += db / (f.mass.reference_density_kg_m3 * G);
            f.mass.net_buoyancy_n += db;
        },
    },
];

/// The term named `name`.
pub fn term(name: &str) -> Option<&'static Term> {
    TERMS.iter().find(|t| t.name == name)
}

/// A refused perturbation: one line naming the term and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct PerturbError(pub String);

impl fmt::Display for PerturbError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PerturbError {}

/// A validated perturbation: each named term once, in [`TERMS`] order. Empty is the identity
/// (the vehicle returned unchanged).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Perturbation {
    /// (index in [`TERMS`], value), in [`TERMS`] order.
    entries: Vec<(usize, f64)>,
}

impl Perturbation {
    /// The identity.
    pub fn identity() -> Self {
        Self::default()
    }

    /// Checks `(name, value)` pairs: every name in [`TERMS`] and given once, a scale finite
    /// and > 0, an offset finite (SI: kg for `mass`, N for `buoyancy`).
    pub fn new<S: AsRef<str>>(pairs: &[(S, f64)]) -> Result<Self, PerturbError> {
        let mut entries: Vec<(usize, f64)> = Vec::with_capacity(pairs.len());
        for (name, value) in pairs {
            let name = name.as_ref();
            let i = TERMS.iter().position(|t| t.name == name).ok_or_else(|| {
                PerturbError(format!(
                    "perturbation: unknown term `{name}`; allowed: {}",
                    TERMS.iter().map(|t| t.name).collect::<Vec<_>>().join(", ")
                ))
            })?;
            if entries.iter().any(|(e, _)| *e == i) {
                return Err(PerturbError(format!(
                    "perturbation: `{name}` is given twice; give each term once"
                )));
            }
            match TERMS[i].kind {
                TermKind::Scale if !(value.is_finite() && *value > 0.0) => {
                    return Err(PerturbError(format!(
                        "perturbation: `{name}` scale {value} is not allowed; a scale factor is finite and > 0 (1: unchanged)"
                    )))
                }
                TermKind::Offset(dim) if !value.is_finite() => {
                    return Err(PerturbError(format!(
                        "perturbation: `{name}` offset {value} is not allowed; an offset is a finite {dim} (SI)"
                    )))
                }
                _ => {}
            }
            entries.push((i, *value));
        }
        entries.sort_by_key(|(i, _)| *i);
        Ok(Self { entries })
    }

    /// This perturbation followed by `later`: every term of either, `later`'s value where both
    /// name it (each value stays relative to the unperturbed vehicle; a mid-mission change
    /// that names a term again replaces its value, it does not compound).
    pub fn then(&self, later: &Perturbation) -> Perturbation {
        let mut entries: Vec<(usize, f64)> = self
            .entries
            .iter()
            .filter(|(i, _)| !later.entries.iter().any(|(j, _)| j == i))
            .chain(&later.entries)
            .copied()
            .collect();
        entries.sort_by_key(|(i, _)| *i);
        Perturbation { entries }
    }

    /// Whether nothing is perturbed.
    pub fn is_identity(&self) -> bool {
        self.entries.is_empty()
    }

    /// The (name, value) pairs, in [`TERMS`] order.
    pub fn entries(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.entries.iter().map(|(i, v)| (TERMS[*i].name, *v))
    }

    /// `name=value,...` (offsets in SI with their unit; shortest round-trip digits, an
    /// exponent for very large or small values), for messages.
    pub fn describe(&self) -> String {
        self.entries
            .iter()
            .map(|(i, v)| {
                let t = &TERMS[*i];
                match t.kind {
                    TermKind::Scale => format!("{}={v:?}", t.name),
                    TermKind::Offset("mass") => format!("{}={v:?}kg", t.name),
                    TermKind::Offset(_) => format!("{}={v:?}N", t.name),
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The vehicle with this perturbation: `vehicle` itself (a clone) for the identity,
    /// otherwise its file changed term by term and checked again as a file read from disk
    /// would be, plus the dynamics' mass-range check (dry mass positive, M_RB + M_A
    /// invertible over the ballast and trim range).
    pub fn apply(&self, vehicle: &VehicleParams) -> Result<VehicleParams, PerturbError> {
        if self.is_identity() {
            return Ok(vehicle.clone());
        }
        let mut file = vehicle.file().clone();
        for (i, v) in &self.entries {
            (TERMS[*i].apply)(&mut file, *v);
        }
        let refused = |why: String| {
            PerturbError(format!(
                "{}: perturbed by {}: {why}",
                vehicle.source().display(),
                self.describe()
            ))
        };
        let p = VehicleParams::from_file(file, vehicle.source()).map_err(|e| {
            refused(
                e.problems
                    .iter()
                    .map(|p| format!("{}: {}", p.key, p.message))
                    .collect::<Vec<_>>()
                    .join("; "),
            )
        })?;
        super::dynamics::check_mass_range(&p).map_err(|e| {
            let m = e.to_string();
            let prefix = format!("{}: ", vehicle.source().display());
            refused(m.strip_prefix(&prefix).unwrap_or(&m).to_string())
        })?;
        Ok(p)
    }
}
