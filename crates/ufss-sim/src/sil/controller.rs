//! Which depth and heading laws the SIL's CCS flies (`ufss run --controller`, `--loops`): the
//! paper's Phase I autopilot, the Phase II LQG on a fixed design, or the self-tuning regulator
//! with its gains from the schedule or from the on-board DARE ([`ufss_flight::stc`]), each
//! loop from its own model file and controller file (docs/phase2.md, "In the CCS", "The
//! heading loop"). Both loops are prepared by the same generic code at their own sizes.
//!
//! The fixed design is the ground code's ([`crate::schedule::nominal`]: the flight
//! `lqg::design` at the model file's matrices), on the `design_model` when one is given (the
//! oracle: a model of the vehicle actually flown), else on the model file. The schedule is a
//! loaded one (`ufss schedule`'s folder) or computed in memory from the controller file
//! ([`crate::schedule::compute`]).

use crate::ident::model_file::ModelSpec;
use crate::schedule::controller::{Controller, Loop, ReferenceSpec, Resolved};
use crate::schedule::{compute, nominal, Schedule};
use ufss_flight::ccs::{CcsConfig, Sensor};
use ufss_flight::ident::{Identifier, LinearModel, ParameterSpec, Settings};
use ufss_flight::lqg::{bryson, GainSchedule, Gains, Plant, Spec};
use ufss_flight::stc::{
    Adaptive, DepthLaw, DepthSchedule, GainSource, HeadingLaw, HeadingSchedule, Law, LoopDesign,
    LqgLaw, NoSchedule, Reference, Signals, Supervisor, SCHEDULE_LEVELS,
};

/// The controller names `ufss run --controller` takes, in order.
pub const CONTROLLERS: &[&str] = &["classical", "lqg", "adaptive", "adaptive-online"];

/// The supervisor's health window (cycles at the CCS rate).
pub const HEALTH_WINDOW: usize = 30;
/// Mean NIS per scalar over the window above which the regulator holds its gains (about 2
/// sigma residuals on average) and above which it falls back (5 sigma: the filter diverges).
pub const NIS_BOUNDS: (f64, f64) = (4.0, 25.0);
/// Rejected fraction over the window above which it holds, and above which it falls back
/// (the filter locks itself out by rejecting most measurements).
pub const REJECTED_BOUNDS: (f64, f64) = (0.2, 0.5);
/// Time constant of the trim the identifier's pitch and elevator are referred to (s).
pub const TRIM_TAU_S: f64 = 300.0;
/// The heading LQG engages when the heading error is within this band (and stays engaged
/// within twice it): 10 deg, the heading controller's Bryson limit; the Phase I heading
/// autopilot keeps the turns.
pub const HEADING_CAPTURE_DEG: f64 = 10.0;

/// The loops `ufss run --loops` takes, in order (the default: both).
pub const LOOPS: &[&str] = &["depth", "heading"];

/// The Phase II files of one loop.
#[derive(Clone, Debug, PartialEq)]
pub struct StcFiles {
    /// The identifier/design model (its units and output names map the CCS's sensors).
    pub model: ModelSpec,
    /// The controller file (weights, noise scales, schedule grid).
    pub controller: Controller,
    /// The model the fixed LQG is designed on instead of `model` (the oracle; `lqg` only).
    pub design_model: Option<ModelSpec>,
    /// A schedule loaded from `ufss schedule`'s folder (`adaptive` only); `None`: computed
    /// from the controller file.
    pub schedule: Option<Schedule>,
}

/// The loops a Phase II controller flies, each with its files (`None`: that loop stays on
/// Phase I).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Loops {
    /// The depth/pitch loop (elevator).
    pub depth: Option<StcFiles>,
    /// The heading loop (rudder).
    pub heading: Option<StcFiles>,
}

/// The depth and heading laws of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ControllerChoice {
    /// The paper's Phase I autopilot throughout (the default, the flown system).
    #[default]
    Classical,
    /// The LQG on the fixed design of the files.
    Lqg(Loops),
    /// The self-tuning regulator with the schedule's gains.
    Adaptive(Loops),
    /// The self-tuning regulator with the DARE solved on board at each batch.
    AdaptiveOnline(Loops),
}

/// The laws ready to fly: each loop's law and, for the schedule, the table it borrows.
pub struct Prepared {
    /// The depth law (an adaptive one reads its table from `table`, lent by the run).
    pub law: DepthLaw<f64, NoSchedule>,
    /// The depth gain table.
    pub table: Option<Box<DepthSchedule<f64>>>,
    /// The heading law.
    pub heading: HeadingLaw<f64, NoSchedule>,
    /// The heading gain table.
    pub heading_table: Option<Box<HeadingSchedule<f64>>>,
}

/// One loop's law ready to fly.
struct PreparedLoop<L, Tb> {
    law: L,
    table: Option<Box<Tb>>,
}

impl<L: Default, Tb> PreparedLoop<L, Tb> {
    /// The Phase I autopilot throughout (the law's default, [`Law::Classical`]), no table.
    fn classical() -> Self {
        Self {
            law: L::default(),
            table: None,
        }
    }
}

/// What differs between the loops: the loop kind, the sensor regulated (its deviation
/// wraps for the heading), the output the identifier refers to its trim, the capture band
/// (SI).
#[derive(Clone, Copy)]
struct LoopKind {
    kind: Loop,
    /// The model's kind in messages.
    what: &'static str,
    regulated: Sensor,
    trimmed: Option<Sensor>,
    capture: f64,
}

impl LoopKind {
    fn depth(config: &CcsConfig<f64>) -> Self {
        LoopKind {
            kind: Loop::Depth,
            what: "depth/pitch",
            regulated: Sensor::Depth,
            trimmed: Some(Sensor::Pitch),
            capture: 0.5 * config.depth.integrator_error_limit,
        }
    }

    fn heading() -> Self {
        LoopKind {
            kind: Loop::Heading,
            what: "heading",
            regulated: Sensor::Heading,
            trimmed: None,
            capture: HEADING_CAPTURE_DEG.to_radians(),
        }
    }
}

impl ControllerChoice {
    /// The name (`ufss run --controller`).
    pub fn name(&self) -> &'static str {
        match self {
            ControllerChoice::Classical => CONTROLLERS[0],
            ControllerChoice::Lqg(_) => CONTROLLERS[1],
            ControllerChoice::Adaptive(_) => CONTROLLERS[2],
            ControllerChoice::AdaptiveOnline(_) => CONTROLLERS[3],
        }
    }

    /// Whether the Phase II telemetry columns are written.
    pub fn phase2(&self) -> bool {
        !matches!(self, ControllerChoice::Classical)
    }

    /// The loops and their files (none for the classical controller).
    pub fn loops(&self) -> Option<&Loops> {
        match self {
            ControllerChoice::Classical => None,
            ControllerChoice::Lqg(l)
            | ControllerChoice::Adaptive(l)
            | ControllerChoice::AdaptiveOnline(l) => Some(l),
        }
    }

    /// The depth and heading laws for the CCS settings `config` (period, fin limit, Phase I
    /// window); errors name the file and what is wrong.
    pub fn prepare(&self, config: &CcsConfig<f64>) -> Result<Prepared, String> {
        let none = Loops::default();
        let loops = self.loops().unwrap_or(&none);
        let depth = match &loops.depth {
            Some(f) => self.prepare_loop(f, LoopKind::depth(config), config)?,
            None => PreparedLoop::classical(),
        };
        let heading = match &loops.heading {
            Some(f) => self.prepare_loop(f, LoopKind::heading(), config)?,
            None => PreparedLoop::classical(),
        };
        Ok(Prepared {
            law: depth.law,
            table: depth.table,
            heading: heading.law,
            heading_table: heading.table,
        })
    }

    /// One loop's law at its sizes (`N` states, `Z` outputs, `P` parameters).
    #[allow(clippy::type_complexity)]
    fn prepare_loop<
        const N: usize,
        const NA: usize,
        const Z: usize,
        const P: usize,
        const NI: usize,
        const NC: usize,
        const CAP: usize,
    >(
        &self,
        f: &StcFiles,
        kind: LoopKind,
        config: &CcsConfig<f64>,
    ) -> Result<
        PreparedLoop<
            Law<f64, NoSchedule, N, NA, Z, P, NI, NC>,
            GainSchedule<f64, P, SCHEDULE_LEVELS, CAP, 1, NA, N, Z>,
        >,
        String,
    > {
        match self {
            ControllerChoice::Classical => Ok(PreparedLoop::classical()),
            ControllerChoice::Lqg(_) => {
                let design_model = f.design_model.as_ref().unwrap_or(&f.model);
                let design =
                    loop_design::<N, NA, Z>(design_model, &f.controller, config.dt_s, kind)?;
                let law = law(&f.model, &f.controller, &design, config, kind)?;
                Ok(PreparedLoop {
                    law: Law::Lqg { law, design },
                    table: None,
                })
            }
            ControllerChoice::Adaptive(_) | ControllerChoice::AdaptiveOnline(_) => {
                let online = matches!(self, ControllerChoice::AdaptiveOnline(_));
                adaptive(f, config, online, kind)
            }
        }
    }
}

/// Checks that `model` is a model of the loop's sizes.
fn check_model<const N: usize, const Z: usize>(
    model: &ModelSpec,
    kind: LoopKind,
) -> Result<(), String> {
    if model.nx() != N || model.nz() != Z || model.nu() != 1 {
        return Err(format!(
            "{}: the CCS's LQG flies a {} model of {N} states, {Z} outputs and one input ({}); \
             this one has {} states, {} outputs, {} inputs",
            model.file,
            kind.what,
            kind.kind.input(),
            model.nx(),
            model.nz(),
            model.nu()
        ));
    }
    Ok(())
}

/// Checks the controller file against the CCS: the loop, its period, integral action.
fn check_controller<const N: usize, const Z: usize>(
    model: &ModelSpec,
    controller: &Controller,
    dt_s: f64,
    kind: LoopKind,
) -> Result<Resolved, String> {
    check_model::<N, Z>(model, kind)?;
    if controller.loop_kind() != kind.kind {
        return Err(format!(
            "{}: loop: the CCS's LQG flies the {} loop with this file; it is for the {} loop",
            controller.file(),
            kind.kind.name(),
            controller.loop_kind().name()
        ));
    }
    if (controller.period_s() - dt_s).abs() > 1e-9 * dt_s {
        return Err(format!(
            "{}: period_s: {} s; the CCS runs at {dt_s} s",
            controller.file(),
            controller.period_s()
        ));
    }
    let r = controller.resolve(model).map_err(|e| e.to_string())?;
    if r.integral.is_none() {
        return Err(format!(
            "{}: integral_state: the CCS's LQG needs the integral of the {} error \
             (integral_state = \"{}\")",
            controller.file(),
            kind.kind.name(),
            kind.kind.name()
        ));
    }
    Ok(r)
}

/// The fixed LQG design of the depth `controller` on `model` at the CCS period `dt_s`.
pub fn fixed_design(
    model: &ModelSpec,
    controller: &Controller,
    dt_s: f64,
) -> Result<LoopDesign<f64>, String> {
    let config = CcsConfig::<f64>::nominal(dt_s);
    loop_design(model, controller, dt_s, LoopKind::depth(&config))
}

/// The fixed LQG design of a loop's `controller` on `model` at the CCS period `dt_s`.
fn loop_design<const N: usize, const NA: usize, const Z: usize>(
    model: &ModelSpec,
    controller: &Controller,
    dt_s: f64,
    kind: LoopKind,
) -> Result<LoopDesign<f64, N, NA, Z>, String> {
    check_controller::<N, Z>(model, controller, dt_s, kind)?;
    let d = nominal(model, controller).map_err(|e| e.to_string())?;
    let mut design = LoopDesign {
        phi: [[0.0; N]; N],
        gamma: [0.0; N],
        h: [[0.0; N]; Z],
        gains: Gains {
            k: [[0.0; NA]],
            l: [[0.0; Z]; N],
        },
        period: dt_s,
        integral_state: d.integral.map_or(0, |(i, _)| i),
    };
    for r in 0..N {
        design.phi[r].copy_from_slice(&d.phi_a[r * NA..r * NA + N]);
        design.gamma[r] = d.gamma_a[r];
        design.gains.l[r].copy_from_slice(&d.l[r * Z..(r + 1) * Z]);
    }
    for r in 0..Z {
        design.h[r].copy_from_slice(&d.h[r * N..(r + 1) * N]);
    }
    design.gains.k[0].copy_from_slice(&d.k);
    Ok(design)
}

/// The law on `model`'s signals (names, units) with the config's period and fin limit and
/// the loop's capture band (depth: engage within half the Phase I integrator's window, stay
/// within it; heading: [`HEADING_CAPTURE_DEG`], stay within twice it).
fn law<const N: usize, const NA: usize, const Z: usize>(
    model: &ModelSpec,
    controller: &Controller,
    design: &LoopDesign<f64, N, NA, Z>,
    config: &CcsConfig<f64>,
    kind: LoopKind,
) -> Result<LqgLaw<f64, Z>, String> {
    check_model::<N, Z>(model, kind)?;
    let names: [&str; Z] = std::array::from_fn(|i| model.outputs[i].as_str());
    let units: [&str; Z] = std::array::from_fn(|i| model.output_units[i].as_str());
    let signals = Signals::for_loop(
        kind.regulated,
        kind.trimmed,
        &names,
        &units,
        &model.input_units[0],
        &design.h,
    )
    .map_err(|e| format!("{}: {e}", model.file))?;
    let reference = reference(model, controller, &signals)?;
    LqgLaw::new(signals, config.dt_s, config.mixer.fin_limit, kind.capture)
        .and_then(|l| match reference {
            Some((r, accel_s)) => l.with_reference(r, accel_s),
            None => Ok(l),
        })
        .map_err(|e| format!("{}: {e}", model.file))
}

/// The controller's `[reference]` for the flight law (SI: a rate per s from the model's unit
/// of the regulated state per s; a dive angle as its sine) and its acceleration time (s).
fn reference<const Z: usize>(
    model: &ModelSpec,
    controller: &Controller,
    signals: &Signals<f64, Z>,
) -> Result<Option<(Reference<f64>, f64)>, String> {
    let r = controller.resolve(model).map_err(|e| e.to_string())?;
    Ok(r.reference.map(|(spec, accel_s)| {
        let reference = match spec {
            ReferenceSpec::Rate(v) => {
                Reference::Rate(v / signals.output_scale(signals.depth_output()))
            }
            ReferenceSpec::DiveAngle(a) => Reference::DiveSine(a.sin()),
        };
        (reference, accel_s)
    }))
}

/// The flight model of a model file (A, B at their nominal values, the noise).
fn flight_model<const N: usize, const Z: usize>(spec: &ModelSpec) -> LinearModel<f64, N, 1, Z> {
    let mut m = LinearModel::<f64, N, 1, Z>::zeros();
    for i in 0..N {
        m.a[i].copy_from_slice(&spec.a[i]);
        m.b[i][0] = spec.b[i][0];
    }
    for (k, &(state, sigma)) in spec.process_noise.iter().enumerate() {
        m.gamma[k][state] = 1.0;
        m.q[k] = sigma * sigma;
    }
    m.n_w = spec.process_noise.len();
    for i in 0..Z {
        m.h[i].copy_from_slice(&spec.h[i]);
        m.r[i] = spec.measurement_sigma[i] * spec.measurement_sigma[i];
    }
    m
}

/// The self-tuning regulator of the files: the identified parameters are the schedule's
/// axes (the grid is their expected range): each starts at the model's value with a prior
/// sigma of a quarter of its axis's span (the grid covers +-2 sigma) and the model file's
/// correlation time when the file lists it (else a random constant); it adapts once every
/// sigma is below one grid spacing.
#[allow(clippy::type_complexity)]
fn adaptive<
    const N: usize,
    const NA: usize,
    const Z: usize,
    const P: usize,
    const NI: usize,
    const NC: usize,
    const CAP: usize,
>(
    f: &StcFiles,
    config: &CcsConfig<f64>,
    online: bool,
    kind: LoopKind,
) -> Result<
    PreparedLoop<
        Law<f64, NoSchedule, N, NA, Z, P, NI, NC>,
        GainSchedule<f64, P, SCHEDULE_LEVELS, CAP, 1, NA, N, Z>,
    >,
    String,
> {
    let r = check_controller::<N, Z>(&f.model, &f.controller, config.dt_s, kind)?;
    let file = f.controller.file();
    if r.axes.len() != P {
        return Err(format!(
            "{file}: schedule.axis: the {} self-tuning regulator identifies {P} parameters, \
             the schedule's axes; this file has {}",
            kind.kind.name(),
            r.axes.len()
        ));
    }
    let model = &f.model;
    let mut params = [ParameterSpec {
        entry: r.axes[0].1,
        initial: 0.0,
        sigma: 1.0,
        tau_s: f64::INFINITY,
    }; P];
    let mut sigma_max = [0.0; P];
    for (p, (a, sm)) in params.iter_mut().zip(r.axes.iter().zip(&mut sigma_max)) {
        let (lo, hi) = (a.2[0], a.2[a.2.len() - 1]);
        p.entry = a.1;
        p.initial = model.entry_value(&a.1);
        p.sigma = 0.25 * (hi - lo);
        p.tau_s = model
            .parameters
            .iter()
            .find(|q| q.entry == a.1)
            .map_or(f64::INFINITY, |q| q.tau_s);
        *sm = (hi - lo) / (a.2.len() - 1) as f64;
    }
    let settings = Settings {
        batch_s: model.batch_s,
        fine_steps: model.fine_steps,
        gate_sigma: model.gate_sigma,
        scheme: ufss_flight::ident::Scheme::BatchSequential,
        reinit_after: model.reinit_after,
        input_delay_s: f.controller.input_delay_s().unwrap_or(model.input_delay_s),
    };
    let ident = Identifier::new(flight_model::<N, Z>(model), params, settings)
        .map_err(|e| format!("{}: identifier: {e}", model.file))?;
    let x0_sigma = std::array::from_fn(|i| model.initial_state_sigma[i]);
    let base = Plant {
        a: std::array::from_fn(|i| std::array::from_fn(|j| model.a[i][j])),
        b: std::array::from_fn(|i| [model.b[i][0]]),
        h: std::array::from_fn(|i| std::array::from_fn(|j| model.h[i][j])),
    };
    let supervisor = Supervisor::new(sigma_max, NIS_BOUNDS, REJECTED_BOUNDS, HEALTH_WINDOW)
        .map_err(|e| format!("supervisor: {e}"))?;
    let gains = if online {
        GainSource::Online(spec::<N, NA, Z>(&r, config.dt_s)?)
    } else {
        GainSource::Table
    };
    let integral_state = r.integral.map_or(0, |(i, _)| i);
    let adapt = Adaptive::<f64, N, NA, Z, P, NI, NC>::new(
        ident,
        x0_sigma,
        base,
        supervisor,
        config.dt_s,
        integral_state,
        TRIM_TAU_S,
        gains,
    )
    .map_err(|e| format!("{}: {e}", model.file))?;
    let table = if online {
        None
    } else {
        let s = match &f.schedule {
            Some(s) => s.clone(),
            None => compute(model, &f.controller).map_err(|e| e.to_string())?,
        };
        let t = table::<N, NA, Z, P, CAP>(&s, file)?;
        adapt
            .check_schedule(&t)
            .map_err(|e| format!("{file}: {e}"))?;
        Some(t)
    };
    let prior = match &table {
        Some(t) => adapt.prior_design(&&**t),
        None => adapt.prior_design(&NoSchedule),
    };
    let prior = prior.ok_or_else(|| {
        format!(
            "{}: no verified design at the model's nominal parameters",
            model.file
        )
    })?;
    let law = law(model, &f.controller, &prior, config, kind)?;
    Ok(PreparedLoop {
        law: Law::Adaptive {
            law,
            adapt,
            schedule: NoSchedule,
        },
        table,
    })
}

/// The design spec of the resolved controller at the CCS period.
fn spec<const N: usize, const NA: usize, const Z: usize>(
    r: &Resolved,
    dt_s: f64,
) -> Result<Spec<f64, N, NA, 1, Z>, String> {
    let mut max = [f64::INFINITY; NA];
    max[..N].copy_from_slice(&r.state_max);
    max[N] = r.integral_max;
    let q = bryson(&max).map_err(|e| e.to_string())?;
    Ok(Spec {
        period: dt_s,
        integral: r.integral.map(|(i, _)| i),
        q,
        r: [[1.0 / (r.input_max[0] * r.input_max[0])]],
        process_var: std::array::from_fn(|i| r.process_var[i]),
        measurement_var: std::array::from_fn(|i| r.measurement_var[i]),
    })
}

/// The flight table of a schedule (its sizes checked against the regulator's).
#[allow(clippy::type_complexity)]
fn table<const N: usize, const NA: usize, const Z: usize, const P: usize, const CAP: usize>(
    s: &Schedule,
    file: &str,
) -> Result<Box<GainSchedule<f64, P, SCHEDULE_LEVELS, CAP, 1, NA, N, Z>>, String> {
    if s.n != N || s.z != Z || s.axes.len() != P {
        return Err(format!(
            "{file}: the schedule has {} states, {} outputs, {} axes; the regulator takes {N}, \
             {Z}, {P}",
            s.n,
            s.z,
            s.axes.len()
        ));
    }
    let names: Vec<&str> = s.axes.iter().map(|a| a.0.as_str()).collect();
    let levels: Vec<&[f64]> = s.axes.iter().map(|a| a.1.as_slice()).collect();
    let gains: Vec<Gains<f64, 1, NA, N, Z>> = (0..s.points())
        .map(|p| Gains {
            k: [std::array::from_fn(|j| s.k[p * NA + j])],
            l: std::array::from_fn(|r| std::array::from_fn(|c| s.l[p * N * Z + r * Z + c])),
        })
        .collect();
    let mut t = Box::new(
        GainSchedule::from_parts(&["A"], &[&[0.0, 1.0]], &[zero_gains(), zero_gains()])
            .map_err(|e| format!("{file}: {e}"))?,
    );
    t.load(&names, &levels, &gains)
        .map_err(|e| format!("{file}: schedule: {e}"))?;
    Ok(t)
}

fn zero_gains<const N: usize, const NA: usize, const Z: usize>() -> Gains<f64, 1, NA, N, Z> {
    Gains {
        k: [[0.0; NA]],
        l: [[0.0; Z]; N],
    }
}
