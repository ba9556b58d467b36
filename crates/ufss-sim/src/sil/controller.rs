//! Which depth law the SIL's CCS flies (`ufss run --controller`): the paper's Phase I
//! autopilot, the Phase II LQG on a fixed design, or the self-tuning regulator with its gains
//! from the schedule or from the on-board DARE ([`ufss_flight::stc`]), all from a model file
//! and a controller file (docs/phase2.md, "In the CCS").
//!
//! The fixed design is the ground code's ([`crate::schedule::nominal`]: the flight
//! `lqg::design` at the model file's matrices), on the `design_model` when one is given (the
//! oracle: a model of the vehicle actually flown), else on the model file. The schedule is a
//! loaded one (`ufss schedule`'s folder) or computed in memory from the controller file
//! ([`crate::schedule::compute`]).

use crate::ident::model_file::ModelSpec;
use crate::schedule::controller::{Controller, Loop, Resolved};
use crate::schedule::{compute, nominal, Schedule};
use ufss_flight::ccs::CcsConfig;
use ufss_flight::ident::{Identifier, LinearModel, ParameterSpec, Settings};
use ufss_flight::lqg::{bryson, Gains, Plant, Spec};
use ufss_flight::stc::{
    Adaptive, DepthLaw, DepthSchedule, GainSource, LoopDesign, LqgLaw, NoSchedule, Signals,
    Supervisor, DN, DNA, DNP, DZ,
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

/// The Phase II files of a run.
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

/// The depth law of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ControllerChoice {
    /// The paper's Phase I autopilot throughout (the default, the flown system).
    #[default]
    Classical,
    /// The LQG on the fixed design of the files.
    Lqg(StcFiles),
    /// The self-tuning regulator with the schedule's gains.
    Adaptive(StcFiles),
    /// The self-tuning regulator with the DARE solved on board at each batch.
    AdaptiveOnline(StcFiles),
}

/// A depth law ready to fly: the law and, for the schedule, the table it borrows.
pub struct Prepared {
    /// The law (an adaptive one reads its table from `table`, lent by the run).
    pub law: DepthLaw<f64, NoSchedule>,
    /// The gain table.
    pub table: Option<Box<DepthSchedule<f64>>>,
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

    /// The depth law for the CCS settings `config` (period, fin limit, Phase I window);
    /// errors name the file and what is wrong.
    pub fn prepare(&self, config: &CcsConfig<f64>) -> Result<Prepared, String> {
        let plain = |law| Prepared { law, table: None };
        match self {
            ControllerChoice::Classical => Ok(plain(DepthLaw::Classical)),
            ControllerChoice::Lqg(f) => {
                let design_model = f.design_model.as_ref().unwrap_or(&f.model);
                let design = fixed_design(design_model, &f.controller, config.dt_s)?;
                let law = law(&f.model, &design, config)?;
                Ok(plain(DepthLaw::Lqg { law, design }))
            }
            ControllerChoice::Adaptive(f) | ControllerChoice::AdaptiveOnline(f) => {
                let online = matches!(self, ControllerChoice::AdaptiveOnline(_));
                adaptive(f, config, online)
            }
        }
    }
}

/// Checks that `model` is a depth/pitch model of the STC's sizes.
fn check_model(model: &ModelSpec) -> Result<(), String> {
    if model.nx() != DN || model.nz() != DZ || model.nu() != 1 {
        return Err(format!(
            "{}: the CCS's LQG flies a depth/pitch model of {DN} states, {DZ} outputs and one \
             input (elevator); this one has {} states, {} outputs, {} inputs",
            model.file,
            model.nx(),
            model.nz(),
            model.nu()
        ));
    }
    Ok(())
}

/// Checks the controller file against the CCS: the depth loop, its period, integral action.
fn check_controller(
    model: &ModelSpec,
    controller: &Controller,
    dt_s: f64,
) -> Result<Resolved, String> {
    check_model(model)?;
    if controller.loop_kind() != Loop::Depth {
        return Err(format!(
            "{}: loop: the CCS's LQG flies the depth loop; this file is for the {} loop",
            controller.file(),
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
            "{}: integral_state: the CCS's LQG needs the integral of the depth error \
             (integral_state = \"depth\")",
            controller.file()
        ));
    }
    Ok(r)
}

/// The fixed LQG design of `controller` on `model` at the CCS period `dt_s`.
pub fn fixed_design(
    model: &ModelSpec,
    controller: &Controller,
    dt_s: f64,
) -> Result<LoopDesign<f64>, String> {
    check_controller(model, controller, dt_s)?;
    let d = nominal(model, controller).map_err(|e| e.to_string())?;
    let mut design = LoopDesign {
        phi: [[0.0; DN]; DN],
        gamma: [0.0; DN],
        h: [[0.0; DN]; DZ],
        gains: Gains {
            k: [[0.0; DNA]],
            l: [[0.0; DZ]; DN],
        },
        period: dt_s,
        integral_state: d.integral.map_or(0, |(i, _)| i),
    };
    for r in 0..DN {
        design.phi[r].copy_from_slice(&d.phi_a[r * DNA..r * DNA + DN]);
        design.gamma[r] = d.gamma_a[r];
        design.gains.l[r].copy_from_slice(&d.l[r * DZ..(r + 1) * DZ]);
    }
    for r in 0..DZ {
        design.h[r].copy_from_slice(&d.h[r * DN..(r + 1) * DN]);
    }
    design.gains.k[0].copy_from_slice(&d.k);
    Ok(design)
}

/// The law on `model`'s signals (names, units) with the config's period, fin limit and
/// capture band (engage within half the Phase I integrator's window, stay within it).
fn law(
    model: &ModelSpec,
    design: &LoopDesign<f64>,
    config: &CcsConfig<f64>,
) -> Result<LqgLaw<f64>, String> {
    check_model(model)?;
    let names: [&str; DZ] = std::array::from_fn(|i| model.outputs[i].as_str());
    let units: [&str; DZ] = std::array::from_fn(|i| model.output_units[i].as_str());
    let signals = Signals::new(&names, &units, &model.input_units[0], &design.h)
        .map_err(|e| format!("{}: {e}", model.file))?;
    LqgLaw::new(
        signals,
        config.dt_s,
        config.mixer.fin_limit,
        0.5 * config.depth.integrator_error_limit,
    )
    .map_err(|e| format!("{}: {e}", model.file))
}

/// The flight model of a model file (A, B at their nominal values, the noise).
fn flight_model(spec: &ModelSpec) -> LinearModel<f64, DN, 1, DZ> {
    let mut m = LinearModel::<f64, DN, 1, DZ>::zeros();
    for i in 0..DN {
        m.a[i].copy_from_slice(&spec.a[i]);
        m.b[i][0] = spec.b[i][0];
    }
    for (k, &(state, sigma)) in spec.process_noise.iter().enumerate() {
        m.gamma[k][state] = 1.0;
        m.q[k] = sigma * sigma;
    }
    m.n_w = spec.process_noise.len();
    for i in 0..DZ {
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
fn adaptive(f: &StcFiles, config: &CcsConfig<f64>, online: bool) -> Result<Prepared, String> {
    let r = check_controller(&f.model, &f.controller, config.dt_s)?;
    let file = f.controller.file();
    if r.axes.len() != DNP {
        return Err(format!(
            "{file}: schedule.axis: the self-tuning regulator identifies {DNP} parameters, the \
             schedule's axes; this file has {}",
            r.axes.len()
        ));
    }
    let model = &f.model;
    let mut params = [ParameterSpec {
        entry: r.axes[0].1,
        initial: 0.0,
        sigma: 1.0,
        tau_s: f64::INFINITY,
    }; DNP];
    let mut sigma_max = [0.0; DNP];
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
        input_delay_s: model.input_delay_s,
        input_rate: model.input_rate_limit,
    };
    let ident = Identifier::new(flight_model(model), params, settings)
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
        GainSource::Online(spec(&r, config.dt_s)?)
    } else {
        GainSource::Table
    };
    let integral_state = r.integral.map_or(0, |(i, _)| i);
    let adapt = Adaptive::new(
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
        let t = table(&s, file)?;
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
    let law = law(model, &prior, config)?;
    Ok(Prepared {
        law: DepthLaw::Adaptive {
            law,
            adapt,
            schedule: NoSchedule,
        },
        table,
    })
}

/// The design spec of the resolved controller at the CCS period.
fn spec(r: &Resolved, dt_s: f64) -> Result<Spec<f64, DN, DNA, 1, DZ>, String> {
    let mut max = [f64::INFINITY; DNA];
    max[..DN].copy_from_slice(&r.state_max);
    max[DN] = r.integral_max;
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
fn table(s: &Schedule, file: &str) -> Result<Box<DepthSchedule<f64>>, String> {
    if s.n != DN || s.z != DZ || s.axes.len() != DNP {
        return Err(format!(
            "{file}: the schedule has {} states, {} outputs, {} axes; the regulator takes {DN}, \
             {DZ}, {DNP}",
            s.n,
            s.z,
            s.axes.len()
        ));
    }
    let names: Vec<&str> = s.axes.iter().map(|a| a.0.as_str()).collect();
    let levels: Vec<&[f64]> = s.axes.iter().map(|a| a.1.as_slice()).collect();
    let gains: Vec<Gains<f64, 1, DNA, DN, DZ>> = (0..s.points())
        .map(|p| Gains {
            k: [std::array::from_fn(|j| s.k[p * DNA + j])],
            l: std::array::from_fn(|r| std::array::from_fn(|c| s.l[p * DN * DZ + r * DZ + c])),
        })
        .collect();
    let mut t = Box::new(
        DepthSchedule::from_parts(&["A"], &[&[0.0, 1.0]], &[zero_gains(), zero_gains()])
            .map_err(|e| format!("{file}: {e}"))?,
    );
    t.load(&names, &levels, &gains)
        .map_err(|e| format!("{file}: schedule: {e}"))?;
    Ok(t)
}

fn zero_gains() -> Gains<f64, 1, DNA, DN, DZ> {
    Gains {
        k: [[0.0; DNA]],
        l: [[0.0; DZ]; DN],
    }
}
