//! Which depth law the SIL's CCS flies (`ufss run --controller`): the paper's Phase I
//! autopilot, or the Phase II LQG ([`ufss_flight::stc`]) designed from a model file and a
//! controller file (docs/phase2.md, "In the CCS").
//!
//! The design is the ground code's ([`crate::schedule::nominal`]: the flight
//! `lqg::design` at the model file's matrices), on the `design_model` when one is given (the
//! oracle: a model of the vehicle actually flown), else on the model file.

use crate::ident::model_file::ModelSpec;
use crate::schedule::controller::{Controller, Loop};
use crate::schedule::nominal;
use ufss_flight::ccs::CcsConfig;
use ufss_flight::lqg::Gains;
use ufss_flight::stc::{DepthLaw, LoopDesign, LqgLaw, Signals, DN, DNA, DZ};

/// The controller names `ufss run --controller` takes, in order.
pub const CONTROLLERS: &[&str] = &["classical", "lqg"];

/// The Phase II files of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct StcFiles {
    /// The identifier/design model (its units and output names map the CCS's sensors).
    pub model: ModelSpec,
    /// The controller file (weights, noise scales, schedule grid).
    pub controller: Controller,
    /// The model the fixed LQG is designed on instead of `model` (the oracle).
    pub design_model: Option<ModelSpec>,
}

/// The depth law of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ControllerChoice {
    /// The paper's Phase I autopilot throughout (the default, the flown system).
    #[default]
    Classical,
    /// The LQG on the fixed design of the files.
    Lqg(StcFiles),
}

impl ControllerChoice {
    /// The name (`ufss run --controller`).
    pub fn name(&self) -> &'static str {
        match self {
            ControllerChoice::Classical => "classical",
            ControllerChoice::Lqg(_) => "lqg",
        }
    }

    /// Whether the Phase II telemetry columns are written.
    pub fn phase2(&self) -> bool {
        !matches!(self, ControllerChoice::Classical)
    }

    /// Sets `config.depth_law` for this choice (the CCS period and fin limit are the
    /// config's); errors name the file and what is wrong.
    pub fn configure(&self, config: &mut CcsConfig<f64>) -> Result<(), String> {
        match self {
            ControllerChoice::Classical => {
                config.depth_law = DepthLaw::Classical;
                Ok(())
            }
            ControllerChoice::Lqg(files) => {
                let design_model = files.design_model.as_ref().unwrap_or(&files.model);
                let design = fixed_design(design_model, &files.controller, config.dt_s)?;
                let law = law(&files.model, &design, config)?;
                config.depth_law = DepthLaw::Lqg { law, design };
                Ok(())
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

/// The fixed LQG design of `controller` on `model` at the CCS period `dt_s`.
pub fn fixed_design(
    model: &ModelSpec,
    controller: &Controller,
    dt_s: f64,
) -> Result<LoopDesign<f64>, String> {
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
    let d = nominal(model, controller).map_err(|e| e.to_string())?;
    if d.integral.is_none() {
        return Err(format!(
            "{}: integral_state: the CCS's LQG needs the integral of the depth error \
             (integral_state = \"depth\")",
            controller.file()
        ));
    }
    let mut design = LoopDesign {
        phi: [[0.0; DN]; DN],
        gamma: [0.0; DN],
        h: [[0.0; DN]; DZ],
        gains: Gains {
            k: [[0.0; DNA]],
            l: [[0.0; DZ]; DN],
        },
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
