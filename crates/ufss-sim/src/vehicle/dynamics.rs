//! 6-DOF nonlinear vehicle dynamics in Fossen's form, relative to the water:
//!
//! `M nu_r_dot + C_RB(omega) nu_r + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau`,
//! `nu_dot = nu_r_dot + nu_c_dot`, `eta_dot = J(eta) nu` (Fossen 2021, eqs. (2.40), (6.3),
//! (10.138)-(10.141)), with 12 states `x = (N, E, D, phi, theta, psi, u, v, w, p, q, r)`.
//!
//! `tau` collects hull lift and drag, strip-theory cross-flow drag, four tail fins, the
//! propeller, and restoring forces with a free surface (strip buoyancy).
use super::math::{cross, dot, mat3_vec, mat3t_vec, mat6_inv, mat6_vec, rzyx, M6, V3, V6};
use super::ocean::{Ocean, WaterProperties};
use super::params::{FinFlow, Planes, VehicleParams, G};
use ufss_flight::autopilot::FinMixer;

/// Number of dynamic states.
pub const NX: usize = 12;

/// Indices into the 12-element [`State`]: position in NED (`eta_1`), Euler angles
/// (`eta_2`, zyx convention), body linear velocities (`nu_1`) and body rates (`nu_2`)
/// (Fossen 2021, eqs. (2.19)-(2.20)). The only place these positions are defined.
pub mod idx {
    /// North position (m).
    pub const NORTH: usize = 0;
    /// East position (m).
    pub const EAST: usize = 1;
    /// Depth of the body origin, positive down (m).
    pub const DEPTH: usize = 2;
    /// Roll angle phi (rad).
    pub const ROLL: usize = 3;
    /// Pitch angle theta (rad).
    pub const PITCH: usize = 4;
    /// Yaw (heading) angle psi (rad).
    pub const YAW: usize = 5;
    /// Surge velocity u (m/s).
    pub const U: usize = 6;
    /// Sway velocity v (m/s).
    pub const V: usize = 7;
    /// Heave velocity w (m/s).
    pub const W: usize = 8;
    /// Roll rate p (rad/s).
    pub const P: usize = 9;
    /// Pitch rate q (rad/s).
    pub const Q: usize = 10;
    /// Yaw rate r (rad/s).
    pub const R: usize = 11;
}
use idx::{DEPTH, EAST, NORTH, P, PITCH, Q, R, ROLL, U, V, W, YAW};

/// Names of the states, in [`idx`] order.
pub const STATE_NAMES: [&str; NX] = {
    let mut n = [""; NX];
    n[NORTH] = "north";
    n[EAST] = "east";
    n[DEPTH] = "depth";
    n[ROLL] = "roll";
    n[PITCH] = "pitch";
    n[YAW] = "yaw";
    n[U] = "u";
    n[V] = "v";
    n[W] = "w";
    n[P] = "p";
    n[Q] = "q";
    n[R] = "r";
    n
};

/// Linear velocity `(u, v, w)` of state `x` (m/s).
#[inline]
pub fn linear_velocity(x: &State) -> V3 {
    [x[U], x[V], x[W]]
}

/// Body rates `(p, q, r)` of state `x` (rad/s).
#[inline]
pub fn angular_velocity(x: &State) -> V3 {
    [x[P], x[Q], x[R]]
}

/// Body velocity `nu = (u, v, w, p, q, r)` of state `x`.
#[inline]
pub fn body_velocity(x: &State) -> V6 {
    [x[U], x[V], x[W], x[P], x[Q], x[R]]
}

/// 12-element state vector.
pub type State = [f64; NX];

/// Actual actuator positions seen by the hydrodynamics (held over an integration step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Fin deflections (rad): upper rudder, lower rudder, port elevator, starboard elevator.
    pub fins: [f64; 4],
    /// Shaft speed (rpm).
    pub rpm: f64,
}

impl Inputs {
    /// Fin deflections from rudder, elevator and roll (differential) commands (rad), by the
    /// flight code's one mixing law, [`FinMixer::unlimited`] (no limit, roll on all four
    /// surfaces): upper = dr - da, lower = dr + da, port = de - da, starboard = de + da.
    /// Positive rudder turns to starboard, positive elevator pitches nose up, positive roll
    /// command rolls starboard down. A NaN command gives zero deflection.
    pub fn mix(rudder: f64, elevator: f64, roll: f64) -> [f64; 4] {
        FinMixer::unlimited().mix(rudder, elevator, roll).fins
    }
}

/// Mass properties for one ballast and trim-mass position.
#[derive(Debug, Clone)]
pub struct MassProps {
    /// Mass including ballast water (kg).
    pub m: f64,
    /// CG relative to CO (m).
    pub r_g: V3,
    /// Inertia about CO (kg m^2), full 3x3.
    pub i_o: [[f64; 3]; 3],
    /// Rigid-body mass matrix in CO (Fossen 2021, eq. (3.44)).
    pub m_rb: M6,
    /// Inverse of M_RB + M_A.
    pub m_inv: M6,
}

/// Forces and moments in the body frame (N, N m), split by origin (for diagnostics).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wrenches {
    /// Restoring (weight and buoyancy, with free surface).
    pub restoring: V6,
    /// Propeller.
    pub propeller: V6,
    /// Fins.
    pub fins: V6,
    /// Hull lift, drag, cross-flow and linear damping.
    pub hull: V6,
    /// Buoyancy force magnitude (N) and submerged volume fraction.
    pub buoyancy: (f64, f64),
}

struct FinC {
    r: V3,
    n: V3,
    sign: f64,
    eff: f64,
    half_a: f64,
    cla: f64,
    cd0: f64,
    stall: f64,
    fossen: bool,
}

/// The vehicle in its ocean, ready to integrate: a pure model. Its settings (vehicle, ocean)
/// are checked once by [`Dynamics::new`] and read through getters; it holds no state. The
/// ballast water and trim-mass position belong to the actuator state: a caller turns them
/// into [`MassProps`] with [`Dynamics::mass_props`] and passes them to
/// [`Dynamics::derivative_in`] / [`Dynamics::rk4_step_in`] (the plain forms use the nominal
/// ballast and trim of the vehicle file).
#[derive(Debug, Clone)]
pub struct Dynamics {
    params: VehicleParams,
    ocean: Ocean,
    nominal: MassProps,
    nominal_state: (f64, f64),
    still: bool,
    // Precomputed constants.
    strips: Vec<(f64, f64, f64, f64)>, // x (body, at CB offset), weight, radius, 0.5 Cd D dx
    strip_total: f64,
    fins: Vec<FinC>,
    max_x: f64,
    max_radius: f64,
}

impl std::fmt::Debug for FinC {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FinC").field("r", &self.r).finish()
    }
}

impl Clone for FinC {
    fn clone(&self) -> Self {
        Self { ..*self }
    }
}

/// Why a model could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for ModelError {}

fn skew_mul(r: V3) -> [[f64; 3]; 3] {
    // S(r) (Fossen 2021, eq. (2.12)).
    [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]
}

impl Dynamics {
    /// Build the model of `params` in `ocean`, checking the ocean ([`Ocean::check`]) and that
    /// the mass matrix `M_RB + M_A` is invertible at every ballast and trim-mass position
    /// the actuators can reach (so [`Dynamics::mass_props`] cannot fail).
    pub fn new(params: VehicleParams, ocean: Ocean) -> Result<Self, ModelError> {
        ocean.check().map_err(ModelError)?;
        check_mass_range(&params)?;
        let ballast_kg = params.file.ballast.as_ref().map_or(0.0, |b| b.nominal_kg);
        let strip_area: Vec<f64> = params.strips.iter().map(|s| s.2 * s.2 * s.1).collect();
        let tot: f64 = strip_area.iter().sum();
        let xc0 = if tot > 0.0 {
            params
                .strips
                .iter()
                .zip(&strip_area)
                .map(|(s, a)| s.0 * a)
                .sum::<f64>()
                / tot
        } else {
            0.0
        };
        let cd = params.file.hull.crossflow_cd;
        let strips = params
            .strips
            .iter()
            .zip(&strip_area)
            .map(|(s, a)| {
                (
                    s.0 - xc0 + params.r_b[0],
                    *a,
                    0.5 * s.2,
                    0.5 * cd * s.2 * s.1,
                )
            })
            .collect();
        let fins = params
            .fins
            .iter()
            .map(|f| FinC {
                r: f.r,
                n: f.normal,
                sign: f.sign * f.effectiveness,
                eff: f.effectiveness,
                half_a: 0.5 * f.area,
                cla: f.cl_alpha,
                cd0: f.cd0,
                stall: f.stall,
                fossen: f.flow == FinFlow::Fossen,
            })
            .collect();
        let max_x = params
            .strips
            .iter()
            .map(|s| (s.0 - xc0 + params.r_b[0]).abs() + 0.5 * s.1)
            .fold(0.0, f64::max);
        let max_radius = 0.5 * params.file.hull.max_diameter_m;
        let nominal = mass_props_for(&params, ballast_kg, 0.0)?;
        Ok(Self {
            still: ocean.is_still(),
            params,
            ocean,
            nominal,
            nominal_state: (ballast_kg, 0.0),
            strips,
            strip_total: tot,
            fins,
            max_x,
            max_radius,
        })
    }

    /// The vehicle parameters (validated when loaded).
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// The ocean (checked by [`Dynamics::new`]).
    pub fn ocean(&self) -> &Ocean {
        &self.ocean
    }

    /// Nominal ballast water (kg) and trim-mass offset (m) of the vehicle file.
    pub fn nominal_mass_state(&self) -> (f64, f64) {
        self.nominal_state
    }

    /// The same model with `ballast_kg` of water and the trim mass `trim_m` forward as its
    /// nominal mass state (limited as in [`Self::mass_props`]): what [`Self::derivative`],
    /// trims and simulators started from it use.
    pub fn with_mass_state(&self, ballast_kg: f64, trim_m: f64) -> Self {
        let mut d = self.clone();
        d.nominal = self.mass_props(ballast_kg, trim_m);
        d.nominal_state = reachable(&self.params, ballast_kg, trim_m);
        d
    }

    /// Mass properties at the nominal ballast and trim.
    pub fn nominal_mass(&self) -> &MassProps {
        &self.nominal
    }

    /// Mass properties with `ballast_kg` of water in the tank and the trim mass `trim_m`
    /// forward of its nominal position, each limited to what the tank and the trim drive can
    /// reach. The inertia about the CG is held at the file's value (ballast and trim masses
    /// are small against the vehicle's).
    pub fn mass_props(&self, ballast_kg: f64, trim_m: f64) -> MassProps {
        let (b, t) = reachable(&self.params, ballast_kg, trim_m);
        // `check_mass_range` in `new` showed M_RB + M_A positive definite over the reachable
        // range (m > 0, inertia positive, M_A positive semi-definite), so it inverts.
        mass_props_for(&self.params, b, t)
            .expect("M_RB + M_A is positive definite (checked in Dynamics::new)")
    }

    /// Buoyancy force (N) when fully submerged at depth `z`: rho(z) V(z) g.
    pub fn buoyancy_at(&self, z: f64) -> f64 {
        let h = &self.params.file.hull;
        let rho = self.ocean.water(z).density;
        let v = self.ocean.hull_volume(
            h.volume_m3,
            h.compressibility_per_pa,
            h.thermal_expansion_per_k,
            h.reference_temperature_c,
            z,
        );
        rho * v * G
    }

    /// Current in the body frame (m/s) for state `x` at time `t`.
    pub fn current_body(&self, t: f64, x: &State) -> V3 {
        if self.still {
            return [0.0; 3];
        }
        let r = rzyx(x[ROLL], x[PITCH], x[YAW]);
        mat3t_vec(&r, self.ocean.current_ned(x[DEPTH], t))
    }

    /// State derivative `x_dot = f(t, x, u)` (the model equations in the module docs) at the
    /// nominal ballast and trim.
    pub fn derivative(&self, t: f64, x: &State, inp: &Inputs) -> State {
        self.derivative_in(&self.nominal, t, x, inp, None)
    }

    /// As [`Self::derivative`], optionally reporting the force breakdown.
    pub fn derivative_with(
        &self,
        t: f64,
        x: &State,
        inp: &Inputs,
        out: Option<&mut Wrenches>,
    ) -> State {
        self.derivative_in(&self.nominal, t, x, inp, out)
    }

    /// State derivative with the mass properties `mass` (from [`Self::mass_props`]),
    /// optionally reporting the force breakdown.
    pub fn derivative_in(
        &self,
        mass: &MassProps,
        t: f64,
        x: &State,
        inp: &Inputs,
        out: Option<&mut Wrenches>,
    ) -> State {
        let flow = self.relative_flow(t, x);
        let rho = flow.rho;
        let (vr, w) = (flow.vr, flow.w);
        let nu_r = [vr[0], vr[1], vr[2], w[0], w[1], w[2]];

        let (tau_g, b_full, frac) = self.restoring(mass, x, &flow);
        let crb = rigid_body_coriolis(mass, vr, w);
        let ca = self.added_mass_coriolis(&nu_r);
        let mut tau_h = [0.0; 6];
        self.hull_damping(&mut tau_h, &nu_r, flow.ur);
        self.crossflow_drag(&mut tau_h, vr, w, rho);
        self.hull_lift(&mut tau_h, vr, w, rho);
        let tau_f = self.fin_forces(inp, vr, w, rho);
        let tau_p = self.propeller(inp, flow.ur, rho);

        // tau = g + (-(C_RB + C_A) nu_r) + hull + fins + propeller, summed in this order.
        let mut tau = [0.0; 6];
        for k in 0..6 {
            tau[k] += tau_g[k];
        }
        for k in 0..6 {
            tau[k] -= crb[k] + ca[k];
        }
        for k in 0..6 {
            tau[k] += tau_h[k];
        }
        for k in 0..6 {
            tau[k] += tau_f[k];
        }
        for k in 0..6 {
            tau[k] += tau_p[k];
        }

        if let Some(o) = out {
            *o = Wrenches {
                restoring: tau_g,
                propeller: tau_p,
                fins: tau_f,
                hull: tau_h,
                buoyancy: (b_full * frac, frac),
            };
        }
        kinematics(mass, x, &flow, &tau)
    }

    /// Phase 1: the water relative to the vehicle. The current `v_c` in the body frame, its
    /// body-frame rate `nu_c_dot = R^T dv_c/dt - omega x v_c` (Fossen 2021, eqs. (2.40),
    /// (6.3); the module docs), the relative velocity `v_r = v - v_c` and the water at the
    /// vehicle's depth.
    fn relative_flow(&self, t: f64, x: &State) -> Flow {
        let rot = rzyx(x[ROLL], x[PITCH], x[YAW]);
        let v_abs = linear_velocity(x);
        let w = angular_velocity(x);
        let (v_c, vc_dot) = if self.still {
            ([0.0; 3], [0.0; 3])
        } else {
            let vcn = self.ocean.current_ned(x[DEPTH], t);
            let vc = mat3t_vec(&rot, vcn);
            let pdot = mat3_vec(&rot, v_abs);
            let an = self.ocean.current_rate_ned(x[DEPTH], pdot[2], t);
            let an_b = mat3t_vec(&rot, an);
            let wx = cross(w, vc);
            (vc, [an_b[0] - wx[0], an_b[1] - wx[1], an_b[2] - wx[2]])
        };
        let vr = [v_abs[0] - v_c[0], v_abs[1] - v_c[1], v_abs[2] - v_c[2]];
        let water = self.ocean.water(x[DEPTH]);
        let rho = water.density;
        let ur2 = dot(vr, vr);
        let ur = ur2.sqrt();
        Flow {
            rot,
            v_abs,
            w,
            vc_dot,
            vr,
            water,
            rho,
            ur,
        }
    }

    /// Phase 2: restoring forces `g(eta)` (weight at the CG, buoyancy `rho(z) V(z) g` at the
    /// CB; Fossen 2021, Chapter 4, restoring forces of a submerged vehicle) with a free
    /// surface: near the surface each strip of the hull carries the submerged fraction of its
    /// circular section ([`submerged_fraction`]; docs/vehicle-ufss.md section 1). The ballast
    /// and trim mass enter through `mass` (weight and CG). Returns the wrench (sign of `tau`),
    /// the fully submerged buoyancy (N) and the submerged volume fraction.
    fn restoring(&self, mass: &MassProps, x: &State, flow: &Flow) -> (V6, f64, f64) {
        let p = &self.params;
        let rot = &flow.rot;
        let theta = x[PITCH];
        let mut tau_g = [0.0; 6];
        let b_full = {
            let h = &p.file.hull;
            let vol = Ocean::hull_volume_in(
                &flow.water,
                h.volume_m3,
                h.compressibility_per_pa,
                h.thermal_expansion_per_k,
                h.reference_temperature_c,
            );
            flow.rho * vol * G
        };
        let weight = mass.m * G;
        let down_b = [rot[2][0], rot[2][1], rot[2][2]]; // NED down axis in body coordinates
        let fw = [weight * down_b[0], weight * down_b[1], weight * down_b[2]];
        add_wrench(&mut tau_g, fw, mass.r_g);
        let reach = self.max_x * theta.sin().abs() + self.max_radius * 1.01 + p.r_b[2].abs();
        let mut frac = 1.0;
        if x[DEPTH] - reach > 0.0 {
            let fb = [
                -b_full * down_b[0],
                -b_full * down_b[1],
                -b_full * down_b[2],
            ];
            add_wrench(&mut tau_g, fb, p.r_b);
        } else {
            let mut sub = 0.0;
            for s in &self.strips {
                let pt = [s.0, p.r_b[1], p.r_b[2]];
                let depth = x[DEPTH] + dot(down_b, pt);
                let a = submerged_fraction(depth, s.2);
                if a > 0.0 {
                    let bi = b_full * s.1 / self.strip_total * a;
                    sub += s.1 * a;
                    add_wrench(
                        &mut tau_g,
                        [-bi * down_b[0], -bi * down_b[1], -bi * down_b[2]],
                        pt,
                    );
                }
            }
            frac = sub / self.strip_total;
        }
        (tau_g, b_full, frac)
    }

    /// Phase 3b: added-mass Coriolis-centripetal term `C_A(nu_r) nu_r` (Fossen 2021,
    /// eq. (6.43), Munk moment included), or, with `ca_pruned`, the matrix with the REMUS
    /// entries removed as in Fossen's REMUS 100 model (eqs. (10.138)-(10.141)).
    fn added_mass_coriolis(&self, nu_r: &V6) -> V6 {
        let p = &self.params;
        let vr = [nu_r[0], nu_r[1], nu_r[2]];
        let w = [nu_r[3], nu_r[4], nu_r[5]];
        let ma = &p.m_a;
        let man = mat6_vec(ma, nu_r);
        let a3 = [man[0], man[1], man[2]];
        let b3 = [man[3], man[4], man[5]];
        if p.ca_pruned {
            let sa = skew_mul(a3);
            let sb = skew_mul(b3);
            let mut c = [[0.0; 6]; 6];
            for i in 0..3 {
                for j in 0..3 {
                    c[i][3 + j] = -sa[i][j];
                    c[3 + i][j] = -sa[i][j];
                    c[3 + i][3 + j] = -sb[i][j];
                }
            }
            for (i, j) in [
                (4, 0),
                (0, 4),
                (4, 2),
                (2, 4),
                (5, 0),
                (0, 5),
                (5, 1),
                (1, 5),
            ] {
                c[i][j] = 0.0;
            }
            mat6_vec(&c, nu_r)
        } else {
            let t1 = cross(w, a3);
            let t2 = cross(vr, a3);
            let t3 = cross(w, b3);
            [
                t1[0],
                t1[1],
                t1[2],
                t2[0] + t3[0],
                t2[1] + t3[1],
                t2[2] + t3[2],
            ]
        }
    }

    /// Phase 4a: linear hull damping `-D_L nu_r` (sway and heave faded out with speed by
    /// `linear_fade_per_m_s`, the low-speed limit) and quadratic roll damping (Fossen 2021,
    /// eqs. (10.138)-(10.141); docs/vehicle-ufss.md section 4), added into `tau_h`.
    fn hull_damping(&self, tau_h: &mut V6, nu_r: &V6, ur: f64) {
        let d = &self.params.file.damping;
        let fade = if d.linear_fade_per_m_s > 0.0 {
            (-d.linear_fade_per_m_s * ur).exp()
        } else {
            1.0
        };
        for k in 0..6 {
            let dk = if k < 2 {
                d.linear[k] * fade
            } else {
                d.linear[k]
            };
            tau_h[k] -= dk * nu_r[k];
        }
        tau_h[3] -= d.roll_quadratic * nu_r[3] * nu_r[3].abs();
    }

    /// Phase 4b: strip-theory cross-flow drag (Fossen 2021, the cross-flow drag principle of
    /// the REMUS 100 model, eqs. (10.138)-(10.141)): each strip's drag on its local
    /// transverse flow `v + x r` (and `w - x q` with both planes), added into `tau_h`.
    fn crossflow_drag(&self, tau_h: &mut V6, vr: V3, w: V3, rho: f64) {
        let both = self.params.crossflow_planes == Planes::Both;
        for s in &self.strips {
            let xs = s.0;
            let vi = vr[1] + xs * w[2];
            let wi = if both { vr[2] - xs * w[1] } else { 0.0 };
            let c = (vi * vi + wi * wi).sqrt();
            let k = rho * s.3 * c;
            let fy = -k * vi;
            let fz = -k * wi;
            tau_h[1] += fy;
            tau_h[2] += fz;
            tau_h[4] -= xs * fz;
            tau_h[5] += xs * fy;
        }
    }

    /// Phase 4c: hull lift and drag as a low-aspect-ratio wing at `lift.x_m` (Fossen 2021,
    /// the REMUS 100 hull lift, eqs. (10.138)-(10.141); docs/vehicle-ufss.md section 4):
    /// lift normal to the local flow (no work), induced drag `CL^2 / (pi e AR)`, added into
    /// `tau_h`. Vertical plane only, per plane for a non-axisymmetric hull, or in the plane
    /// of the cross-flow for a body of revolution.
    fn hull_lift(&self, tau_h: &mut V6, vr: V3, w: V3, rho: f64) {
        let p = &self.params;
        let l = &p.file.lift;
        if l.area_m2 <= 0.0 || l.area_m2.is_nan() {
            return;
        }
        let rl = [l.x_m, 0.0, 0.0];
        let vl = {
            let c = cross(w, rl);
            [vr[0] + c[0], vr[1] + c[1], vr[2] + c[2]]
        };
        let q = 0.5 * rho * dot(vl, vl) * l.area_m2;
        let k_ind = 1.0 / (std::f64::consts::PI * l.oswald * l.aspect_ratio);
        if p.lift_planes == Planes::Vertical {
            let alpha = vl[2].atan2(vl[0]);
            let cl = l.cl_alpha_per_rad * alpha;
            let cd = l.cd0 + cl * cl * k_ind;
            let (sa, ca) = alpha.sin_cos();
            let f = [q * (-cd * ca + cl * sa), 0.0, q * (-cd * sa - cl * ca)];
            add_wrench(tau_h, f, rl);
        } else if let Some(clv) = l.cl_alpha_vertical_per_rad {
            // Non-axisymmetric hull: lift in each plane normal to the flow in that plane
            // (no work), one drag along the flow.
            let u2 = dot(vl, vl);
            let un = u2.sqrt();
            let mut f = [0.0; 3];
            let mut cl2 = 0.0;
            for (k, cla) in [(1usize, l.cl_alpha_per_rad), (2usize, clv)] {
                let a = vl[k].atan2(vl[0]);
                let (sa, ca) = a.sin_cos();
                let cl = cla * sa * ca;
                cl2 += cl * cl;
                f[0] += q * cl * sa;
                f[k] -= q * cl * ca;
            }
            if un > 0.0 {
                let cd = l.cd0 + cl2 * k_ind;
                for k in 0..3 {
                    f[k] -= q * cd * vl[k] / un;
                }
            }
            add_wrench(tau_h, f, rl);
        } else {
            let c = (vl[1] * vl[1] + vl[2] * vl[2]).sqrt();
            let alpha = c.atan2(vl[0]);
            let (sa, ca) = alpha.sin_cos();
            let cl = l.cl_alpha_per_rad * sa * ca;
            let cd = l.cd0 + cl * cl * k_ind;
            let fx = q * (-cd * ca + cl * sa);
            let fc = q * (-cd * sa - cl * ca);
            let (ey, ez) = if c > 0.0 {
                (vl[1] / c, vl[2] / c)
            } else {
                (0.0, 0.0)
            };
            add_wrench(tau_h, [fx, fc * ey, fc * ez], rl);
        }
    }

    /// Phase 5: the four tail fins, each at its own deflection (docs/vehicle-ufss.md
    /// sections 1 and 4). `Fossen` flow: Fossen's REMUS 100 fin model (lift on `u^2 + v_n^2`
    /// with the deflection, quadratic induced drag; eqs. (10.138)-(10.141)); otherwise the
    /// local flow at the fin including `omega x r`, lift normal to it ([`fin_cl`], stall)
    /// and profile drag along it.
    fn fin_forces(&self, inp: &Inputs, vr: V3, w: V3, rho: f64) -> V6 {
        let mut tau_f = [0.0; 6];
        for (f, &delta) in self.fins.iter().zip(inp.fins.iter()) {
            let alpha_d = f.sign * delta;
            if f.fossen {
                let vn = dot(vr, f.n);
                let q = f.half_a * rho * (vr[0] * vr[0] + vn * vn);
                let fnrm = q * f.cla * alpha_d;
                let fx = -q * f.cla * f.eff * delta * delta;
                add_wrench(
                    &mut tau_f,
                    [fx + fnrm * f.n[0], fnrm * f.n[1], fnrm * f.n[2]],
                    f.r,
                );
            } else {
                let c = cross(w, f.r);
                let vf = [vr[0] + c[0], vr[1] + c[1], vr[2] + c[2]];
                let ul = vf[0];
                let vn = dot(vf, f.n);
                let u2 = ul * ul + vn * vn;
                if u2 <= 0.0 {
                    continue;
                }
                let uf = u2.sqrt();
                let mut alpha = alpha_d - vn.atan2(ul);
                // Reverse flow: a symmetric section, angle wrapped into (-pi/2, pi/2].
                let half_pi = std::f64::consts::FRAC_PI_2;
                while alpha > half_pi {
                    alpha -= std::f64::consts::PI;
                }
                while alpha <= -half_pi {
                    alpha += std::f64::consts::PI;
                }
                let cl = fin_cl(alpha, f.cla, f.stall);
                let q = f.half_a * rho * u2;
                // Lift normal to the local flow in the (x, n) plane; drag along it.
                let fx = q * (cl * (-vn) - f.cd0 * ul) / uf;
                let fnrm = q * (cl * ul - f.cd0 * vn) / uf;
                add_wrench(
                    &mut tau_f,
                    [fx + fnrm * f.n[0], fnrm * f.n[1], fnrm * f.n[2]],
                    f.r,
                );
            }
        }
        tau_f
    }

    /// Phase 6: propeller thrust and roll reaction torque, open-water `KT`, `KQ` linear in
    /// the advance ratio `J` (Fossen 2021, Section 9.1): `T = rho D^4 (KT0 n|n| + KT' (Va/D)
    /// |n|)`, `Va = (1 - w) U_r`, `X = (1 - t) T`; astern, the bollard coefficients only.
    fn propeller(&self, inp: &Inputs, ur: f64, rho: f64) -> V6 {
        let mut tau_p = [0.0; 6];
        let pr = &self.params.file.propeller;
        let n = inp.rpm / 60.0;
        if n != 0.0 {
            let dp = pr.diameter_m;
            let va = (1.0 - pr.wake_fraction) * ur;
            let (thrust, torque) = if n > 0.0 {
                (
                    rho * dp.powi(4) * (pr.kt0 * n * n.abs() + pr.kt_slope * (va / dp) * n.abs()),
                    rho * dp.powi(5) * (pr.kq0 * n * n.abs() + pr.kq_slope * (va / dp) * n.abs()),
                )
            } else {
                (
                    rho * dp.powi(4) * pr.kt0 * n * n.abs(),
                    rho * dp.powi(5) * pr.kq0 * n * n.abs(),
                )
            };
            tau_p[0] = (1.0 - pr.thrust_deduction) * thrust;
            tau_p[3] = pr.roll_torque_factor * torque;
        }
        tau_p
    }

    /// One classical 4th-order Runge-Kutta step of length `h` with inputs held
    /// (zero-order hold) over the step, at the nominal ballast and trim.
    pub fn rk4_step(&self, t: f64, x: &State, inp: &Inputs, h: f64) -> State {
        self.rk4_step_in(&self.nominal, t, x, inp, h)
    }

    /// As [`Self::rk4_step`] with the mass properties `mass` held over the step.
    pub fn rk4_step_in(&self, mass: &MassProps, t: f64, x: &State, inp: &Inputs, h: f64) -> State {
        let f = |t: f64, x: &State| self.derivative_in(mass, t, x, inp, None);
        let k1 = f(t, x);
        let x2 = axpy(x, 0.5 * h, &k1);
        let k2 = f(t + 0.5 * h, &x2);
        let x3 = axpy(x, 0.5 * h, &k2);
        let k3 = f(t + 0.5 * h, &x3);
        let x4 = axpy(x, h, &k3);
        let k4 = f(t + h, &x4);
        let mut y = *x;
        for i in 0..NX {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        y
    }

    /// Mechanical energy for a still, uniform ocean, fully submerged (J):
    /// `1/2 nu^T (M_RB + M_A) nu + B z_B - W z_G` (NED, z down), the Lyapunov function of
    /// Fossen 2021, Section 6.6 (passivity of C and D); nominal ballast and trim.
    pub fn mechanical_energy(&self, x: &State) -> f64 {
        let mut mt = self.nominal.m_rb;
        for i in 0..6 {
            for j in 0..6 {
                mt[i][j] += self.params.m_a[i][j];
            }
        }
        let nu = body_velocity(x);
        let mn = mat6_vec(&mt, &nu);
        let kin = 0.5 * nu.iter().zip(mn.iter()).map(|(a, b)| a * b).sum::<f64>();
        let rot = rzyx(x[ROLL], x[PITCH], x[YAW]);
        let zg = x[DEPTH] + mat3_vec(&rot, self.nominal.r_g)[2];
        let zb = x[DEPTH] + mat3_vec(&rot, self.params.r_b)[2];
        kin - self.nominal.m * G * zg + self.buoyancy_at(x[DEPTH]) * zb
    }
}

/// Mass properties with `ballast_kg` of water in the tank and the trim mass moved `trim_m`
/// forward of its nominal position. The inertia about the CG is held at the file's value
/// (ballast and trim masses are small against the vehicle's).
fn mass_props_for(
    p: &VehicleParams,
    ballast_kg: f64,
    trim_m: f64,
) -> Result<MassProps, ModelError> {
    let m0 = p.mass;
    let (nom, r_t) = p
        .file
        .ballast
        .as_ref()
        .map_or((0.0, [0.0; 3]), |b| (b.nominal_kg, b.position_m));
    let dm = ballast_kg - nom;
    let m_hg = p.file.trim_mass.as_ref().map_or(0.0, |t| t.mass_kg);
    let m = m0 + dm;
    let mut r_g = [0.0; 3];
    for k in 0..3 {
        r_g[k] = (m0 * p.r_g[k] + dm * r_t[k]) / m;
    }
    r_g[0] += m_hg * trim_m / m;
    let [ix, iy, iz] = p.inertia;
    let rr = dot(r_g, r_g);
    let mut i_o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let ig = if i == j { [ix, iy, iz][i] } else { 0.0 };
            i_o[i][j] = ig + m * (if i == j { rr } else { 0.0 } - r_g[i] * r_g[j]);
        }
    }
    let s = skew_mul(r_g);
    let mut m_rb = [[0.0; 6]; 6];
    for i in 0..3 {
        m_rb[i][i] = m;
        for j in 0..3 {
            m_rb[i][3 + j] = -m * s[i][j];
            m_rb[3 + i][j] = m * s[i][j];
            m_rb[3 + i][3 + j] = i_o[i][j];
        }
    }
    let mut mt = m_rb;
    for i in 0..6 {
        for j in 0..6 {
            mt[i][j] += p.m_a[i][j];
        }
    }
    let m_inv = mat6_inv(&mt).ok_or_else(|| {
        ModelError(format!(
            "{}: the mass matrix M_RB + M_A is singular; check [mass] and [added_mass]",
            p.source.display()
        ))
    })?;
    Ok(MassProps {
        m,
        r_g,
        i_o,
        m_rb,
        m_inv,
    })
}

/// Ballast (kg) and trim offset (m) limited to what the tank and the trim drive reach.
fn reachable(p: &VehicleParams, ballast_kg: f64, trim_m: f64) -> (f64, f64) {
    let b = p
        .file
        .ballast
        .as_ref()
        .map_or(ballast_kg, |b| ballast_kg.clamp(0.0, b.capacity_kg));
    let t = p
        .file
        .trim_mass
        .as_ref()
        .map_or(trim_m, |t| trim_m.clamp(t.travel_m[0], t.travel_m[1]));
    (b, t)
}

/// `M_RB + M_A` must be invertible wherever the actuators can take the ballast and trim
/// mass. `M_RB` is positive definite when the mass is positive and the principal inertia
/// positive (the Schur complement of `m I` in eq. (3.44) is the inertia about the CG), so
/// it is enough that the mass stays positive with the tank empty and that `M_A` is positive
/// semi-definite (the fluid's kinetic energy is never negative; Fossen 2021, Section 6.3).
/// The corners of the range are inverted as well, to catch ill-conditioning.
pub(crate) fn check_mass_range(p: &VehicleParams) -> Result<(), ModelError> {
    let src = p.source.display();
    let nominal = p.file.ballast.as_ref().map_or(0.0, |b| b.nominal_kg);
    if p.mass - nominal <= 0.0 {
        return Err(ModelError(format!(
            "{src}: mass.mass_kg {} leaves no dry mass once the {} kg of nominal ballast is pumped out; the mass must stay positive",
            p.mass, nominal
        )));
    }
    if !positive_semidefinite(&p.m_a) {
        return Err(ModelError(format!(
            "{src}: added_mass: the added-mass matrix is not positive semi-definite (a coupling exceeds the geometric mean of its diagonal terms); allowed: |coupling| <= sqrt(product of the two diagonal terms)"
        )));
    }
    let bs = p
        .file
        .ballast
        .as_ref()
        .map_or([0.0; 2], |b| [0.0, b.capacity_kg]);
    let ts = p.file.trim_mass.as_ref().map_or([0.0; 2], |t| t.travel_m);
    for b in bs {
        for t in ts {
            mass_props_for(p, b, t)?;
        }
    }
    Ok(())
}

/// Whether the symmetric 6 x 6 matrix `m` is positive semi-definite (Cholesky of
/// `m + eps I`, eps relative to the largest diagonal term).
fn positive_semidefinite(m: &M6) -> bool {
    let eps = 1e-12
        * (0..6)
            .map(|i| m[i][i].abs())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
    let mut l = [[0.0; 6]; 6];
    for j in 0..6 {
        let d = m[j][j] + eps - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..6 {
            let v = 0.5 * (m[i][j] + m[j][i]) - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = v / l[j][j];
        }
    }
    true
}

/// The water relative to the vehicle at one state (phase 1 of [`Dynamics::derivative_in`]).
struct Flow {
    /// Body-to-NED rotation `R(Theta)` (Fossen 2021, eq. (2.18)).
    rot: [[f64; 3]; 3],
    /// Body linear velocity over ground `v` (m/s).
    v_abs: V3,
    /// Body angular velocity `omega` (rad/s).
    w: V3,
    /// Body-frame rate of the current `nu_c_dot` (m/s^2).
    vc_dot: V3,
    /// Velocity relative to the water `v_r = v - v_c` (m/s).
    vr: V3,
    /// The water at the vehicle's depth.
    water: WaterProperties,
    /// Its density (kg/m^3).
    rho: f64,
    /// Relative speed `|v_r|` (m/s).
    ur: f64,
}

/// Add force `f` acting at body point `r` to the wrench `tau`: `(f, r x f)`.
fn add_wrench(tau: &mut V6, f: V3, r: V3) {
    let m = cross(r, f);
    for k in 0..3 {
        tau[k] += f[k];
        tau[3 + k] += m[k];
    }
}

/// Phase 3a: rigid-body Coriolis-centripetal term `C_RB(omega) nu_r` in the
/// linear-velocity-independent form (Fossen 2021, eq. (3.60)) about CO with the CG at `r_g`
/// (ballast and trim included in `mass`), on the relative velocity.
fn rigid_body_coriolis(mass: &MassProps, vr: V3, w: V3) -> V6 {
    let m = mass.m;
    let rg = mass.r_g;
    let wv = cross(w, vr);
    let wrw = cross(w, cross(rg, w));
    let io = &mass.i_o;
    let iw = [dot(io[0], w), dot(io[1], w), dot(io[2], w)];
    let top = [
        m * (wv[0] - wrw[0]),
        m * (wv[1] - wrw[1]),
        m * (wv[2] - wrw[2]),
    ];
    let rgwv = cross(rg, wv);
    let wiw = cross(w, iw);
    [
        top[0],
        top[1],
        top[2],
        m * rgwv[0] + wiw[0],
        m * rgwv[1] + wiw[1],
        m * rgwv[2] + wiw[2],
    ]
}

/// Phase 7: accelerations and kinematics. `nu_r_dot = M^-1 tau`, `nu_dot = nu_r_dot +
/// nu_c_dot`, position rate `R(Theta) v` and Euler-angle rates `T(Theta) omega` (Fossen 2021,
/// eqs. (2.40), (2.41); `cos theta` kept off zero).
fn kinematics(mass: &MassProps, x: &State, flow: &Flow, tau: &V6) -> State {
    let (phi, theta) = (x[ROLL], x[PITCH]);
    let (w, vc_dot) = (flow.w, flow.vc_dot);
    let nr_dot = mat6_vec(&mass.m_inv, tau);
    let pdot = mat3_vec(&flow.rot, flow.v_abs);
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let ct = if ct.abs() < 1e-9 {
        1e-9_f64.copysign(ct)
    } else {
        ct
    };
    let tt = st / ct;
    let mut xd = [0.0; NX];
    xd[NORTH] = pdot[0];
    xd[EAST] = pdot[1];
    xd[DEPTH] = pdot[2];
    // Euler-angle rates, eta_2_dot = T(eta_2) nu_2 (Fossen 2021, eq. (2.41)).
    xd[ROLL] = w[0] + (sf * w[1] + cf * w[2]) * tt;
    xd[PITCH] = cf * w[1] - sf * w[2];
    xd[YAW] = (sf * w[1] + cf * w[2]) / ct;
    xd[U] = nr_dot[0] + vc_dot[0];
    xd[V] = nr_dot[1] + vc_dot[1];
    xd[W] = nr_dot[2] + vc_dot[2];
    xd[P] = nr_dot[3];
    xd[Q] = nr_dot[4];
    xd[R] = nr_dot[5];
    xd
}

#[inline]
fn axpy(x: &State, a: f64, k: &State) -> State {
    let mut y = *x;
    for i in 0..NX {
        y[i] += a * k[i];
    }
    y
}

/// Fin lift coefficient: linear to the stall angle, then falling as a cosine to zero at
/// 90 deg (a simple post-stall model; Hoerner 1985, ch. 4).
#[inline]
pub fn fin_cl(alpha: f64, cla: f64, stall: f64) -> f64 {
    let a = alpha.abs();
    if a <= stall {
        cla * alpha
    } else {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let s = ((a - stall) / (half_pi - stall)).min(1.0);
        (cla * stall * (s * half_pi).cos()).copysign(alpha)
    }
}

/// Submerged fraction of a circle of radius `r` whose centre is `depth` below the surface.
#[inline]
pub fn submerged_fraction(depth: f64, r: f64) -> f64 {
    if depth >= r {
        1.0
    } else if depth <= -r {
        0.0
    } else {
        let d = depth / r;
        ((-d).acos() + d * (1.0 - d * d).sqrt()) / std::f64::consts::PI
    }
}
