//! Ground side of the Phase II gain schedule: the LQG design at every point of a grid over
//! model parameters (the model file's matrices with the axis entries substituted), the
//! certification of the interpolated gains, and the versioned schedule file ([`format`]).
//!
//! The designs are the flight code's ([`ufss_flight::lqg::Designer`], the gains of
//! [`ufss_flight::lqg::design`]) and the certification reads
//! the gains through the flight lookup ([`ufss_flight::lqg::GridRef`]), so what is certified is
//! what the vehicle would compute. Sizes: plant states 1 to [`MAX_STATES`] (one more with the
//! integral slot), one input, outputs 1 to [`MAX_OUTPUTS`] (padded to [`MAX_OUTPUTS`] with
//! unmeasured rows, which leaves L's real columns exactly as unpadded: the filter DARE's
//! weights stay block diagonal). `docs/phase2.md` describes the design and the files.

pub mod controller;
pub mod format;

use crate::files::FileError;
use crate::ident::model_file::ModelSpec;
use controller::{Controller, Loop, Resolved};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ufss_flight::ident::{Entry, Matrix};
use ufss_flight::lqg::{
    self, bryson, estimator_error, regulator_loop, spectral_radius, zoh, Gains, GridRef, Plant,
    Spec,
};
use ufss_flight::riccati::{lqr, Options};

/// Largest plant state dimension a schedule is built for.
pub const MAX_STATES: usize = 8;
/// Largest number of measurements (outputs) of a schedule's estimator.
pub const MAX_OUTPUTS: usize = 4;
/// The certification's default bound on the closed-loop spectral radius.
pub const RADIUS_MAX: f64 = 0.995;

/// A computed (or loaded) schedule, runtime-sized, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// The model's name.
    pub model: String,
    /// The controller's name.
    pub controller: String,
    /// The loop.
    pub loop_kind: Loop,
    /// The CCS period (s).
    pub period_s: f64,
    /// Plant states n (the gains K have n + 1 columns: the integral slot last).
    pub n: usize,
    /// Measurements z (L is n x z).
    pub z: usize,
    /// The integrated state and the output measuring it.
    pub integral: Option<(usize, usize)>,
    /// Axes: entry name and strictly increasing levels.
    pub axes: Vec<(String, Vec<f64>)>,
    /// K per grid point (row-major grid, the last axis fastest), n + 1 entries each.
    pub k: Vec<f64>,
    /// L per grid point, n x z row-major each.
    pub l: Vec<f64>,
}

impl Schedule {
    /// Grid points.
    pub fn points(&self) -> usize {
        self.axes.iter().map(|a| a.1.len()).product()
    }
    /// The axis values of grid point `p`.
    pub fn point(&self, p: usize) -> Vec<f64> {
        let idx = unravel(p, &self.counts());
        idx.iter().zip(&self.axes).map(|(&i, a)| a.1[i]).collect()
    }
    fn counts(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.1.len()).collect()
    }
}

/// The nominal design of `ufss design`: the gains and the matrices the margins need.
#[derive(Clone, Debug, PartialEq)]
pub struct Nominal {
    /// The CCS period (s).
    pub period_s: f64,
    /// Plant states n.
    pub n: usize,
    /// Measurements z.
    pub z: usize,
    /// The integrated state and its output.
    pub integral: Option<(usize, usize)>,
    /// Discrete augmented Phi_a ((n+1) x (n+1)), row-major.
    pub phi_a: Vec<f64>,
    /// Discrete augmented Gamma_a (n+1).
    pub gamma_a: Vec<f64>,
    /// H (z x n).
    pub h: Vec<f64>,
    /// K (n+1).
    pub k: Vec<f64>,
    /// L (n x z).
    pub l: Vec<f64>,
    /// LQ closed-loop poles (discrete).
    pub regulator_poles: Vec<(f64, f64)>,
    /// Estimator error poles (discrete).
    pub estimator_poles: Vec<(f64, f64)>,
    /// The continuous augmented A_a and B_a and the CARE gain with the same weights.
    pub a_c: Vec<f64>,
    /// Continuous B_a.
    pub b_c: Vec<f64>,
    /// Continuous K.
    pub k_c: Vec<f64>,
    /// Continuous closed-loop poles.
    pub poles_c: Vec<(f64, f64)>,
}

/// What the certification checks and found.
#[derive(Clone, Debug, PartialEq)]
pub struct Certification {
    /// The bound on the closed-loop spectral radius.
    pub radius_max: f64,
    /// Random interior points per cell.
    pub random_points: usize,
    /// Their seed.
    pub seed: u64,
    /// Models checked (grid points, cell centres, random interior points).
    pub checks: usize,
    /// Worst (LQ, estimator) spectral radius over the grid points.
    pub grid_worst: (f64, f64),
    /// Per cell (row-major over cells): worst LQ and estimator radius and where.
    pub cells: Vec<CellReport>,
    /// The cell with the largest radius.
    pub worst_cell: usize,
}

impl Certification {
    /// Whether every check is within the bound.
    pub fn passed(&self) -> bool {
        self.failed_cells() == 0 && self.grid_worst.0.max(self.grid_worst.1) <= self.radius_max
    }
    /// Cells with a check over the bound.
    pub fn failed_cells(&self) -> usize {
        self.cells
            .iter()
            .filter(|c| c.worst() > self.radius_max)
            .count()
    }
}

/// One cell's worst check.
#[derive(Clone, Debug, PartialEq)]
pub struct CellReport {
    /// The cell's lower grid index per axis.
    pub cell: Vec<usize>,
    /// Worst spectral radius of the LQ loop Phi_a - Gamma_a K (the interpolated K).
    pub lq: f64,
    /// Worst spectral radius of the estimator error Phi (I - L H) (the interpolated L).
    pub estimator: f64,
    /// The axis values of the worst check.
    pub at: Vec<f64>,
}

impl CellReport {
    /// The worse of the two radii (the LQG loop's, by separation).
    pub fn worst(&self) -> f64 {
        self.lq.max(self.estimator)
    }
}

fn unravel(mut p: usize, counts: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; counts.len()];
    for a in (0..counts.len()).rev() {
        idx[a] = p % counts[a];
        p /= counts[a];
    }
    idx
}

fn file_error(file: &str, key: &str, message: String) -> FileError {
    FileError::one(file, None, key, message)
}

fn check_sizes(model: &ModelSpec) -> Result<(), FileError> {
    if model.nx() > MAX_STATES {
        return Err(file_error(
            &model.file,
            "states",
            format!(
                "{} states; a schedule is built for 1 to {MAX_STATES}",
                model.nx()
            ),
        ));
    }
    if model.nz() > MAX_OUTPUTS {
        return Err(file_error(
            &model.file,
            "outputs",
            format!(
                "{} outputs; the estimator takes 1 to {MAX_OUTPUTS}",
                model.nz()
            ),
        ));
    }
    Ok(())
}

/// The design data at one instantiation: the base plant and the spec.
struct Setup<const N: usize, const NA: usize> {
    plant: Plant<f64, N, 1, MAX_OUTPUTS>,
    spec: Spec<f64, N, NA, 1, MAX_OUTPUTS>,
    entries: Vec<Entry>,
}

fn setup<const N: usize, const NA: usize>(
    model: &ModelSpec,
    period_s: f64,
    r: &Resolved,
) -> Result<Setup<N, NA>, FileError> {
    let plant = base_plant::<N>(model);
    let mut max = [f64::INFINITY; NA];
    max[..N].copy_from_slice(&r.state_max);
    max[N] = r.integral_max;
    let q = bryson(&max).map_err(|e| file_error(&model.file, "", e.to_string()))?;
    let mut process_var = [0.0; N];
    process_var.copy_from_slice(&r.process_var);
    let mut measurement_var = [1.0; MAX_OUTPUTS];
    measurement_var[..r.measurement_var.len()].copy_from_slice(&r.measurement_var);
    let spec = Spec {
        period: period_s,
        integral: r.integral.map(|(i, _)| i),
        q,
        r: [[1.0 / (r.input_max[0] * r.input_max[0])]],
        process_var,
        measurement_var,
    };
    Ok(Setup {
        plant,
        spec,
        entries: r.axes.iter().map(|a| a.1).collect(),
    })
}

/// The model file's nominal plant at size N (its outputs padded to [`MAX_OUTPUTS`] rows of
/// zeros; the sizes were checked by [`check_sizes`]).
fn base_plant<const N: usize>(model: &ModelSpec) -> Plant<f64, N, 1, MAX_OUTPUTS> {
    let mut plant = Plant {
        a: [[0.0; N]; N],
        b: [[0.0; 1]; N],
        h: [[0.0; N]; MAX_OUTPUTS],
    };
    for i in 0..N {
        plant.a[i].copy_from_slice(&model.a[i]);
        plant.b[i][0] = model.b[i][0];
    }
    for (o, row) in model.h.iter().enumerate() {
        plant.h[o].copy_from_slice(row);
    }
    plant
}

fn substitute<const N: usize>(
    base: &Plant<f64, N, 1, MAX_OUTPUTS>,
    entries: &[Entry],
    values: &[f64],
) -> Plant<f64, N, 1, MAX_OUTPUTS> {
    let mut p = *base;
    for (e, &v) in entries.iter().zip(values) {
        match e.matrix {
            Matrix::A => p.a[e.row][e.col] = v,
            Matrix::B => p.b[e.row][e.col] = v,
        }
    }
    p
}

fn describe(names: &[String], values: &[f64]) -> String {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| format!("{n} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

macro_rules! dispatch {
    ($n:expr, $f:ident, $($args:expr),*) => {
        match $n {
            1 => $f::<1, 2>($($args),*),
            2 => $f::<2, 3>($($args),*),
            3 => $f::<3, 4>($($args),*),
            4 => $f::<4, 5>($($args),*),
            5 => $f::<5, 6>($($args),*),
            6 => $f::<6, 7>($($args),*),
            7 => $f::<7, 8>($($args),*),
            _ => $f::<8, 9>($($args),*),
        }
    };
}

/// Designs the LQG gains at every grid point of `controller`'s `[schedule]` for `model`.
/// Errors name the file and key (a design that fails names the grid point and the reason).
pub fn compute(model: &ModelSpec, controller: &Controller) -> Result<Schedule, FileError> {
    check_sizes(model)?;
    let r = controller.resolve(model)?;
    if r.axes.is_empty() {
        return Err(file_error(
            controller.file(),
            "schedule",
            "no [schedule] with axes in this controller file; add [[schedule.axis]] tables".into(),
        ));
    }
    dispatch!(model.nx(), compute_n, model, controller, &r)
}

fn compute_n<const N: usize, const NA: usize>(
    model: &ModelSpec,
    controller: &Controller,
    r: &Resolved,
) -> Result<Schedule, FileError> {
    let s = setup::<N, NA>(model, controller.period_s(), r)?;
    let names: Vec<String> = r.axes.iter().map(|a| a.0.clone()).collect();
    let counts: Vec<usize> = r.axes.iter().map(|a| a.2.len()).collect();
    let points: usize = counts.iter().product();
    let z = model.nz();
    let mut k = Vec::with_capacity(points * NA);
    let mut l = Vec::with_capacity(points * N * z);
    // One designer for the grid: the same gains as `lqg::design` at each point, verified by the
    // same checks without reporting the spectra (`certify` computes them at every point and
    // cell), with Phi, Psi and L shared between consecutive points that differ only in
    // entries of B.
    let mut designer = lqg::Designer::new(s.spec, Options::default());
    let mut values = vec![0.0; counts.len()];
    for p in 0..points {
        for (a, &i) in unravel(p, &counts).iter().enumerate() {
            values[a] = r.axes[a].2[i];
        }
        let plant = substitute(&s.plant, &s.entries, &values);
        let gains = designer.gains(&plant).map_err(|e| {
            file_error(
                controller.file(),
                "schedule.axis",
                format!(
                    "the design of {} fails at grid point {} ({}): {e}",
                    model.file,
                    p,
                    describe(&names, &values)
                ),
            )
        })?;
        k.extend_from_slice(&gains.k[0]);
        for row in &gains.l {
            l.extend_from_slice(&row[..z]);
        }
    }
    Ok(Schedule {
        model: model.name.clone(),
        controller: controller.name().to_string(),
        loop_kind: controller.loop_kind(),
        period_s: controller.period_s(),
        n: N,
        z,
        integral: r.integral,
        axes: r.axes.iter().map(|a| (a.0.clone(), a.2.clone())).collect(),
        k,
        l,
    })
}

/// The nominal design at the model file's own matrices, with the continuous LQ design (CARE,
/// same weights, `xi' = x_i`) beside it for the continuous-time margin claims.
pub fn nominal(model: &ModelSpec, controller: &Controller) -> Result<Nominal, FileError> {
    check_sizes(model)?;
    let r = controller.resolve(model)?;
    dispatch!(model.nx(), nominal_n, model, controller, &r)
}

fn nominal_n<const N: usize, const NA: usize>(
    model: &ModelSpec,
    controller: &Controller,
    r: &Resolved,
) -> Result<Nominal, FileError> {
    let s = setup::<N, NA>(model, controller.period_s(), r)?;
    let fail = |e: String| file_error(&model.file, "", format!("the nominal design fails: {e}"));
    let d = lqg::design(&s.plant, &s.spec, &Options::default()).map_err(|e| fail(e.to_string()))?;
    let mut a_c = [[0.0; NA]; NA];
    let mut b_c = [[0.0; 1]; NA];
    for i in 0..N {
        a_c[i][..N].copy_from_slice(&s.plant.a[i]);
        b_c[i] = s.plant.b[i];
    }
    match r.integral {
        Some((i, _)) => a_c[N][i] = 1.0,
        // No integral: the slot decays on its own (weight 0), decoupled.
        None => a_c[N][N] = -1.0,
    }
    let c = lqr(&a_c, &b_c, &s.spec.q, &s.spec.r, &Options::default())
        .map_err(|e| fail(format!("continuous LQ: {e}")))?;
    let z = model.nz();
    let flat = |m: &[[f64; NA]]| m.iter().flatten().copied().collect::<Vec<f64>>();
    let poles = |p: &[(f64, f64)]| p.to_vec();
    Ok(Nominal {
        period_s: controller.period_s(),
        n: N,
        z,
        integral: r.integral,
        phi_a: flat(&d.phi_a),
        gamma_a: d.gamma_a.iter().map(|r| r[0]).collect(),
        h: s.plant.h[..z].iter().flatten().copied().collect(),
        k: d.gains.k[0].to_vec(),
        l: d.gains.l.iter().flat_map(|r| r[..z].to_vec()).collect(),
        regulator_poles: poles(&d.regulator_poles),
        estimator_poles: poles(&d.estimator_poles),
        a_c: flat(&a_c),
        b_c: b_c.iter().map(|r| r[0]).collect(),
        k_c: c.k[0].to_vec(),
        poles_c: poles(&c.closed_loop),
    })
}

/// Certification settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CertifyOptions {
    /// Bound on the closed-loop spectral radius.
    pub radius_max: f64,
    /// Random interior points per cell (besides its centre; its corners are grid points).
    pub random_points: usize,
    /// Seed of the random points.
    pub seed: u64,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        Self {
            radius_max: RADIUS_MAX,
            random_points: 8,
            seed: 1,
        }
    }
}

/// Certifies `schedule` against `model` (the model it was computed from, or one of the same
/// sizes): at every grid point, every cell's centre and `random_points` seeded random interior
/// points of every cell, the gains read by the flight lookup must give an LQ loop and an
/// estimator error with spectral radius at most `radius_max`.
pub fn certify(
    schedule: &Schedule,
    model: &ModelSpec,
    opts: &CertifyOptions,
) -> Result<Certification, FileError> {
    check_sizes(model)?;
    let key = |k: &str| k.to_string();
    if model.nx() != schedule.n || model.nz() != schedule.z || model.nu() != 1 {
        return Err(file_error(
            &model.file,
            &key("states"),
            format!(
                "the schedule is for {} states, 1 input and {} outputs; the model has {}, {} and {}",
                schedule.n,
                schedule.z,
                model.nx(),
                model.nu(),
                model.nz()
            ),
        ));
    }
    if !(opts.radius_max.is_finite() && opts.radius_max > 0.0) {
        return Err(file_error(
            "",
            "radius_max",
            "must be finite and over 0".into(),
        ));
    }
    let mut entries = Vec::new();
    for (name, _) in &schedule.axes {
        match Entry::parse(name) {
            Ok(e)
                if e.row < model.nx()
                    && e.col < if e.matrix == Matrix::A { model.nx() } else { 1 } =>
            {
                entries.push(e)
            }
            _ => {
                return Err(file_error(
                    &model.file,
                    "",
                    format!(
                        "the schedule's axis {name:?} is not an entry of this model; allowed: {}",
                        model.allowed_entries()
                    ),
                ))
            }
        }
    }
    dispatch!(schedule.n, certify_n, schedule, model, &entries, opts)
}

fn certify_n<const N: usize, const NA: usize>(
    sch: &Schedule,
    model: &ModelSpec,
    entries: &[Entry],
    opts: &CertifyOptions,
) -> Result<Certification, FileError> {
    let base = base_plant::<N>(model);
    let points = sch.points();
    let gains = unpack::<N, NA>(sch);
    let levels: Vec<&[f64]> = sch.axes.iter().map(|a| a.1.as_slice()).collect();
    let grid = GridRef::new(&levels, &gains)
        .map_err(|e| file_error(&sch.controller, "schedule", e.to_string()))?;
    let integral = sch.integral.map(|(i, _)| i);
    // The radii of the loop at parameter values `v`, with the gains the lookup gives there.
    let check = |v: &[f64]| -> (f64, f64) {
        let plant = substitute(&base, entries, v);
        let Ok((phi, gamma, _)) = zoh(&plant.a, &plant.b, sch.period_s) else {
            return (f64::INFINITY, f64::INFINITY);
        };
        let Ok((pa, ga)) =
            lqg::augment_integral::<f64, N, NA, 1>(&phi, &gamma, integral, sch.period_s)
        else {
            return (f64::INFINITY, f64::INFINITY);
        };
        let mut p3 = [f64::NAN; 3];
        p3[..v.len()].copy_from_slice(v);
        let (g, _) = grid.lookup(&p3);
        let lq = spectral_radius(&regulator_loop(&pa, &ga, &g.k)).unwrap_or(f64::INFINITY);
        let est = spectral_radius(&estimator_error(&phi, &plant.h, &g.l)).unwrap_or(f64::INFINITY);
        (lq, est)
    };
    let counts = sch.counts();
    let mut checks = 0usize;
    let mut grid_worst = (0.0f64, 0.0f64);
    for p in 0..points {
        let (a, b) = check(&sch.point(p));
        grid_worst = (grid_worst.0.max(a), grid_worst.1.max(b));
        checks += 1;
    }
    let cell_counts: Vec<usize> = counts.iter().map(|c| c - 1).collect();
    let ncells: usize = cell_counts.iter().product();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut cells = Vec::with_capacity(ncells);
    let mut v = vec![0.0; counts.len()];
    for c in 0..ncells {
        let idx = unravel(c, &cell_counts);
        let mut rep = CellReport {
            cell: idx.clone(),
            lq: 0.0,
            estimator: 0.0,
            at: Vec::new(),
        };
        for j in 0..=opts.random_points {
            for (a, &i) in idx.iter().enumerate() {
                let lv = &sch.axes[a].1;
                let t = if j == 0 { 0.5 } else { rng.random::<f64>() };
                v[a] = lv[i] + t * (lv[i + 1] - lv[i]);
            }
            let (a, b) = check(&v);
            checks += 1;
            if a.max(b) >= rep.worst() || rep.at.is_empty() {
                rep.lq = rep.lq.max(a);
                rep.estimator = rep.estimator.max(b);
                rep.at = v.clone();
            } else {
                rep.lq = rep.lq.max(a);
                rep.estimator = rep.estimator.max(b);
            }
        }
        cells.push(rep);
    }
    let worst_cell = (0..cells.len())
        .max_by(|&a, &b| cells[a].worst().total_cmp(&cells[b].worst()))
        .unwrap_or(0);
    Ok(Certification {
        radius_max: opts.radius_max,
        random_points: opts.random_points,
        seed: opts.seed,
        checks,
        grid_worst,
        cells,
        worst_cell,
    })
}

/// One read of `schedule` through the flight lookup: K (n + 1), L (n x z row-major), and per
/// axis the clamp and the cell. `params` has one value per axis (missing ones read as NaN:
/// clamped and flagged).
pub fn lookup(schedule: &Schedule, params: &[f64]) -> Result<Lookup, String> {
    dispatch!(schedule.n, lookup_n, schedule, params)
}

/// What [`lookup`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct Lookup {
    /// K, n + 1 entries.
    pub k: Vec<f64>,
    /// L, n x z row-major.
    pub l: Vec<f64>,
    /// Per axis.
    pub clamped: Vec<lqg::Clamp>,
    /// Per axis, the cell's lower index.
    pub cell: Vec<usize>,
}

fn lookup_n<const N: usize, const NA: usize>(
    sch: &Schedule,
    params: &[f64],
) -> Result<Lookup, String> {
    let z = sch.z;
    if sch.k.len() != sch.points() * NA || sch.l.len() != sch.points() * N * z || z > MAX_OUTPUTS {
        return Err("the schedule's gain arrays do not match its grid".into());
    }
    let gains = unpack::<N, NA>(sch);
    let levels: Vec<&[f64]> = sch.axes.iter().map(|a| a.1.as_slice()).collect();
    let grid = GridRef::new(&levels, &gains).map_err(|e| e.to_string())?;
    let mut p3 = [f64::NAN; 3];
    for (d, s) in p3.iter_mut().zip(params) {
        *d = *s;
    }
    let (g, flags) = grid.lookup(&p3);
    let axes = sch.axes.len();
    Ok(Lookup {
        k: g.k[0].to_vec(),
        l: g.l.iter().flat_map(|r| r[..z].to_vec()).collect(),
        clamped: flags.clamped[..axes].to_vec(),
        cell: flags.cell[..axes].to_vec(),
    })
}

/// The schedule's gains as the flight code's [`Gains`] (L padded to [`MAX_OUTPUTS`] columns).
fn unpack<const N: usize, const NA: usize>(
    sch: &Schedule,
) -> Vec<Gains<f64, 1, NA, N, MAX_OUTPUTS>> {
    let z = sch.z;
    (0..sch.points())
        .map(|p| {
            let mut g = Gains {
                k: [[0.0; NA]],
                l: [[0.0; MAX_OUTPUTS]; N],
            };
            if let Some(k) = sch.k.get(p * NA..(p + 1) * NA) {
                g.k[0].copy_from_slice(k);
            }
            for i in 0..N {
                let at = p * N * z + i * z;
                if let Some(l) = sch.l.get(at..at + z) {
                    g.l[i][..z].copy_from_slice(l);
                }
            }
            g
        })
        .collect()
}
