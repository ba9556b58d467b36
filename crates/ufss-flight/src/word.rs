//! Changing the word the flight code runs in (issue 10, item 15: "the f32 build flies the
//! study too").
//!
//! The ground side validates configurations in f64, from the files; a 32-bit flight computer
//! flies them in f32. [`CcsConfig::to_word`] and [`GainSchedule::to_word_into`] cast a
//! validated configuration to another [`Real`] word and validate it again there: every number
//! is rounded to nearest (`Real::lit`), and
//!
//! - a finite number that becomes infinite ([`WordProblem::Overflow`]) or a non-zero one that
//!   becomes zero or subnormal ([`WordProblem::Underflow`]) is an error;
//! - the cast parts go through their constructors again (`LqgLaw::new`, `Identifier::new`,
//!   `Supervisor::new`, `Adaptive::new`, the schedule's grid check, `Ccs::new` later), whose
//!   refusal is an error ([`WordProblem::Refused`]);
//! - the Phase II loops are checked for stability in the new word
//!   ([`crate::stc::closed_loop_radius`] computed in it): the fixed LQG design against its own
//!   model, the adaptive law's prior design and every schedule point against the plant at that
//!   point ([`WordProblem::Unstable`]).
//!
//! Each error names the field ([`WordError`]'s path, e.g.
//! `depth_law.adapt.identifier.model.q[0]`).
//!
//! The frames crossing the flight computer's boundary ([`SensorFrame`], [`ActuatorFrame`],
//! [`CcsTelemetry`]) convert without a check ([`SensorFrame::to_word`] etc.): an out-of-range
//! reading becomes infinite and is screened by the CCS like any non-finite reading.

// A `WordError` carries its field's path (up to 8 segments) by value: the flight code has no
// heap to box it, and the cast runs once, at start-up, off any hot path.
#![allow(clippy::result_large_err)]

use crate::autopilot::{
    BallastControl, BallastController, DepthAutopilot, FinMixer, HeadingAutopilot, RollAutopilot,
};
use crate::ccs::{ActuatorFrame, CcsConfig, CcsTelemetry, PerSensor, Reading, SensorFrame};
use crate::ident::{IdentError, Identifier, LinearModel, ParameterSpec, Settings};
use crate::lqg::{GainSchedule, Gains, Plant, ScheduleError, Spec};
use crate::nav::{FixReport, NavConfig};
use crate::stc::{
    closed_loop_radius, AdaptError, AdaptTelemetry, Adaptive, GainSource, HeadingSource, Law,
    LawError, LoopDesign, ScheduleSource, StcTelemetry,
};
use crate::Real;

/// Path segments a [`WordError`] keeps (the innermost ones when deeper).
const MAX_PATH: usize = 8;

/// One step of a [`WordError`]'s path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A named field.
    Field(&'static str),
    /// An array index (or a schedule's grid point).
    Index(usize),
}

/// What a constructor said when it refused a cast part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Refusal {
    /// `Identifier::new`.
    Identifier(IdentError),
    /// `LqgLaw::new`.
    Law(LawError),
    /// `Supervisor::new`.
    Supervisor(&'static str),
    /// `Adaptive::new` or its schedule check.
    Adapt(AdaptError),
    /// The schedule's grid check.
    Schedule(ScheduleError),
    /// A part the law needs is missing in the new word (the text says which).
    Missing(&'static str),
}

impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Refusal::Identifier(e) => write!(f, "{e}"),
            Refusal::Law(e) => write!(f, "{e}"),
            Refusal::Supervisor(e) => write!(f, "{e}"),
            Refusal::Adapt(e) => write!(f, "{e}"),
            Refusal::Schedule(e) => write!(f, "{e}"),
            Refusal::Missing(e) => write!(f, "{e}"),
        }
    }
}

/// What went wrong in the new word.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WordProblem {
    /// A finite value is beyond the word's range.
    Overflow {
        /// The value (in the old word).
        value: f64,
    },
    /// A non-zero value is below the word's smallest normal number (zero or subnormal).
    Underflow {
        /// The value (in the old word).
        value: f64,
    },
    /// The cast part was refused by its constructor.
    Refused(Refusal),
    /// The closed loop is not stable in the new word (spectral radius at least 1, or not
    /// computable: `None`).
    Unstable {
        /// The closed-loop spectral radius in the new word.
        radius: Option<f64>,
        /// ... and in the old word.
        was: Option<f64>,
    },
}

/// Why a configuration could not be cast to another word: the field (path from the
/// configuration's root), the word and the problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WordError {
    word: &'static str,
    /// Innermost first.
    path: [Segment; MAX_PATH],
    len: usize,
    problem: WordProblem,
}

impl WordError {
    fn new<U: Real>(problem: WordProblem) -> Self {
        Self {
            word: U::NAME,
            path: [Segment::Index(0); MAX_PATH],
            len: 0,
            problem,
        }
    }

    /// A constructor refused the cast part.
    pub fn refused<U: Real>(r: Refusal) -> Self {
        Self::new::<U>(WordProblem::Refused(r))
    }

    fn push(mut self, s: Segment) -> Self {
        if self.len < MAX_PATH {
            self.path[self.len] = s;
            self.len += 1;
        }
        self
    }

    /// The same error inside field `name` (the caller's).
    pub fn within(self, name: &'static str) -> Self {
        self.push(Segment::Field(name))
    }

    /// The same error at index `i` of the caller's array.
    pub fn at(self, i: usize) -> Self {
        self.push(Segment::Index(i))
    }

    /// The word the cast was to (`"f32"`).
    pub fn word(&self) -> &'static str {
        self.word
    }

    /// The path from the configuration's root, outermost first.
    pub fn path(&self) -> impl Iterator<Item = Segment> + '_ {
        self.path[..self.len].iter().rev().copied()
    }

    /// What went wrong.
    pub fn problem(&self) -> WordProblem {
        self.problem
    }
}

impl core::fmt::Display for WordError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (i, s) in self.path().enumerate() {
            match s {
                Segment::Field(n) if i == 0 => write!(f, "{n}")?,
                Segment::Field(n) => write!(f, ".{n}")?,
                Segment::Index(k) => write!(f, "[{k}]")?,
            }
        }
        if self.len > 0 {
            write!(f, ": ")?;
        }
        let w = self.word;
        match self.problem {
            WordProblem::Overflow { value } => write!(f, "{value:e} overflows {w}"),
            WordProblem::Underflow { value } => {
                write!(
                    f,
                    "{value:e} underflows {w} (below its smallest normal number)"
                )
            }
            WordProblem::Refused(r) => write!(f, "refused in {w}: {r}"),
            WordProblem::Unstable { radius, was } => {
                write!(f, "the closed loop is not stable in {w} (spectral radius ")?;
                radius_text(f, radius)?;
                write!(f, "; ")?;
                radius_text(f, was)?;
                write!(f, " before)")
            }
        }
    }
}

fn radius_text(f: &mut core::fmt::Formatter<'_>, r: Option<f64>) -> core::fmt::Result {
    match r {
        Some(r) => write!(f, "{r}"),
        None => write!(f, "not computable"),
    }
}

/// `x` in the word `U`, checked: a finite `x` must stay finite and a non-zero one normal.
pub fn checked<T: Real, U: Real>(x: T) -> Result<U, WordError> {
    let v = x.wide();
    let y = U::lit(v);
    if v.is_finite() && !y.is_finite() {
        return Err(WordError::new::<U>(WordProblem::Overflow { value: v }));
    }
    if v.is_finite() && v != 0.0 && !y.is_normal() {
        return Err(WordError::new::<U>(WordProblem::Underflow { value: v }));
    }
    Ok(y)
}

/// [`checked`], element by element (the index named in an error).
pub fn checked_array<T: Real, U: Real, const N: usize>(x: &[T; N]) -> Result<[U; N], WordError> {
    let mut y = [U::zero(); N];
    for (i, (y, x)) in y.iter_mut().zip(x).enumerate() {
        *y = checked(*x).map_err(|e| e.at(i))?;
    }
    Ok(y)
}

/// [`checked`], for a matrix by rows.
pub fn checked_matrix<T: Real, U: Real, const R: usize, const C: usize>(
    x: &[[T; C]; R],
) -> Result<[[U; C]; R], WordError> {
    let mut y = [[U::zero(); C]; R];
    for (i, (y, x)) in y.iter_mut().zip(x).enumerate() {
        *y = checked_array(x).map_err(|e| e.at(i))?;
    }
    Ok(y)
}

/// `x` in the word `U`, rounded to nearest, unchecked (a sensor reading or a command crossing
/// the flight computer's boundary).
#[inline(always)]
pub fn convert<T: Real, U: Real>(x: T) -> U {
    U::lit(x.wide())
}

fn convert_array<T: Real, U: Real, const N: usize>(x: &[T; N]) -> [U; N] {
    x.map(convert)
}

/// Casts the named fields of a struct with [`checked`], naming the field in an error.
macro_rules! cast_fields {
    ($src:expr, $ty:ident { $($f:ident),* $(,)? } $(, $rest:ident : $val:expr)* ) => {
        $ty {
            $($f: checked($src.$f).map_err(|e| e.within(stringify!($f)))?,)*
            $($rest: $val,)*
        }
    };
}

impl<T: Real> HeadingAutopilot<T> {
    /// The autopilot in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<HeadingAutopilot<U>, WordError> {
        Ok(cast_fields!(
            self,
            HeadingAutopilot {
                k_psi,
                k_r,
                rudder_limit
            }
        ))
    }
}

impl<T: Real> DepthAutopilot<T> {
    /// The autopilot in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<DepthAutopilot<U>, WordError> {
        Ok(cast_fields!(
            self,
            DepthAutopilot {
                k_d_transition,
                k_d_depth,
                pitch_limit_transition,
                pitch_limit_depth,
                k_theta,
                k_q,
                k_i,
                integrator_error_limit,
                integrator_min_depth,
                transition_depth,
                integrator_limit,
                elevator_limit,
                surface_elevator,
                dt,
            }
        ))
    }
}

impl<T: Real> RollAutopilot<T> {
    /// The roll loop in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<RollAutopilot<U>, WordError> {
        Ok(cast_fields!(self, RollAutopilot { k_phi, k_p, roll_limit }, enabled: self.enabled))
    }
}

impl<T: Real> FinMixer<T> {
    /// The mixer in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<FinMixer<U>, WordError> {
        Ok(cast_fields!(self, FinMixer { fin_limit }, roll_on_rudders: self.roll_on_rudders))
    }
}

impl<T: Real> NavConfig<T> {
    /// The navigation settings in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<NavConfig<U>, WordError> {
        Ok(cast_fields!(
            self,
            NavConfig {
                dt,
                speed_sd,
                heading_sd,
                current_walk,
                initial_position_sd,
                initial_current_sd,
                fix_gate_chi2,
                drift_fraction,
            },
            reset_after: self.reset_after
        ))
    }
}

impl<T: Real> BallastControl<T> {
    /// The ballast control in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<BallastControl<U>, WordError> {
        let c = &self.controller;
        let controller = cast_fields!(
            c,
            BallastController {
                target_n,
                min_n,
                z_alpha_n_per_rad,
                z_elevator_n_per_rad,
                u_ref,
                tau_s,
                depth_rate_tau_s,
                k_i,
                dead_band_n,
                release_n,
                pump_rate_kg_s,
                capacity_kg,
                compression_n_per_m,
                steady_depth_error_m,
                steady_pitch_rate,
                steady_yaw_rate,
                min_speed,
                min_depth_m,
                settle_s,
                dt,
            }
        );
        Ok(BallastControl {
            closed_loop: self.closed_loop,
            controller,
        })
    }
}

impl<T: Real, const M: usize, const NA: usize, const N: usize, const Z: usize>
    Gains<T, M, NA, N, Z>
{
    /// The gains in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<Gains<U, M, NA, N, Z>, WordError> {
        Ok(Gains {
            k: checked_matrix(&self.k).map_err(|e| e.within("k"))?,
            l: checked_matrix(&self.l).map_err(|e| e.within("l"))?,
        })
    }
}

impl<T: Real, const N: usize, const M: usize, const Z: usize> Plant<T, N, M, Z> {
    /// The plant in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<Plant<U, N, M, Z>, WordError> {
        Ok(Plant {
            a: checked_matrix(&self.a).map_err(|e| e.within("a"))?,
            b: checked_matrix(&self.b).map_err(|e| e.within("b"))?,
            h: checked_matrix(&self.h).map_err(|e| e.within("h"))?,
        })
    }
}

impl<T: Real, const N: usize, const NA: usize, const M: usize, const Z: usize>
    Spec<T, N, NA, M, Z>
{
    /// The design spec in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<Spec<U, N, NA, M, Z>, WordError> {
        Ok(Spec {
            period: checked(self.period).map_err(|e| e.within("period"))?,
            integral: self.integral,
            q: checked_matrix(&self.q).map_err(|e| e.within("q"))?,
            r: checked_matrix(&self.r).map_err(|e| e.within("r"))?,
            process_var: checked_array(&self.process_var).map_err(|e| e.within("process_var"))?,
            measurement_var: checked_array(&self.measurement_var)
                .map_err(|e| e.within("measurement_var"))?,
        })
    }
}

impl<T: Real, const N: usize, const NA: usize, const Z: usize> LoopDesign<T, N, NA, Z> {
    /// The loop in the word `U`, checked ([`checked`]; its stability is checked by the law
    /// that flies it).
    pub fn to_word<U: Real>(&self) -> Result<LoopDesign<U, N, NA, Z>, WordError> {
        Ok(LoopDesign {
            phi: checked_matrix(&self.phi).map_err(|e| e.within("phi"))?,
            gamma: checked_array(&self.gamma).map_err(|e| e.within("gamma"))?,
            h: checked_matrix(&self.h).map_err(|e| e.within("h"))?,
            gains: self.gains.to_word().map_err(|e| e.within("gains"))?,
            period: checked(self.period).map_err(|e| e.within("period"))?,
            integral_state: self.integral_state,
        })
    }
}

impl<T: Real, const NX: usize, const NU: usize, const NZ: usize> LinearModel<T, NX, NU, NZ> {
    /// The model in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<LinearModel<U, NX, NU, NZ>, WordError> {
        Ok(LinearModel {
            a: checked_matrix(&self.a).map_err(|e| e.within("a"))?,
            b: checked_matrix(&self.b).map_err(|e| e.within("b"))?,
            gamma: checked_matrix(&self.gamma).map_err(|e| e.within("gamma"))?,
            n_w: self.n_w,
            q: checked_array(&self.q).map_err(|e| e.within("q"))?,
            h: checked_matrix(&self.h).map_err(|e| e.within("h"))?,
            r: checked_array(&self.r).map_err(|e| e.within("r"))?,
        })
    }
}

impl<T: Real> ParameterSpec<T> {
    /// The parameter in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<ParameterSpec<U>, WordError> {
        Ok(cast_fields!(self, ParameterSpec { initial, sigma, tau_s }, entry: self.entry))
    }
}

impl<T: Real> Settings<T> {
    /// The identifier settings in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<Settings<U>, WordError> {
        let gate_sigma = match self.gate_sigma {
            Some(g) => Some(checked(g).map_err(|e| e.within("gate_sigma"))?),
            None => None,
        };
        Ok(cast_fields!(
            self,
            Settings {
                batch_s,
                input_delay_s
            },
            fine_steps: self.fine_steps,
            gate_sigma: gate_sigma,
            scheme: self.scheme,
            reinit_after: self.reinit_after
        ))
    }
}

impl<T, const NX: usize, const NU: usize, const NZ: usize, const NP: usize, const N: usize>
    Identifier<T, NX, NU, NZ, NP, N>
where
    T: Real,
{
    /// The identifier configuration in the word `U`: model, parameters and settings checked
    /// ([`checked`]) and validated again by [`Identifier::new`].
    pub fn to_word<U: Real>(&self) -> Result<Identifier<U, NX, NU, NZ, NP, N>, WordError> {
        let model = self.model().to_word().map_err(|e| e.within("model"))?;
        let mut params = [ParameterSpec {
            entry: self.parameters()[0].entry,
            initial: U::zero(),
            sigma: U::one(),
            tau_s: U::infinity(),
        }; NP];
        for (i, (p, q)) in params.iter_mut().zip(self.parameters()).enumerate() {
            *p = q.to_word().map_err(|e| e.at(i).within("parameters"))?;
        }
        let settings = self
            .settings()
            .to_word()
            .map_err(|e| e.within("settings"))?;
        Identifier::new(model, params, settings)
            .map_err(|e| WordError::refused::<U>(Refusal::Identifier(e)))
    }
}

impl<T: Real, const N: usize, const NA: usize, const Z: usize> GainSource<T, N, NA, Z> {
    /// The gain source in the word `U`, checked ([`checked`]).
    pub fn to_word<U: Real>(&self) -> Result<GainSource<U, N, NA, Z>, WordError> {
        Ok(match self {
            GainSource::Table => GainSource::Table,
            GainSource::Online(s) => GainSource::Online(s.to_word().map_err(|e| e.within("spec"))?),
        })
    }
}

impl<
        T: Real,
        const AX: usize,
        const P: usize,
        const CAP: usize,
        const M: usize,
        const NA: usize,
        const N: usize,
        const Z: usize,
    > GainSchedule<T, AX, P, CAP, M, NA, N, Z>
{
    /// Fills `dst` (a table in the word `U`, e.g. boxed by the caller: the table is too large
    /// for a second copy on a flight computer's stack) with this table: the levels and every
    /// point's gains checked ([`checked`]; an error names `levels[axis][level]` or
    /// `point[i].k`/`.l`) and the grid validated again in `U` (levels that are no longer
    /// strictly increasing are refused). On an error `dst` is left empty or unchanged.
    pub fn to_word_into<U: Real>(
        &self,
        dst: &mut GainSchedule<U, AX, P, CAP, M, NA, N, Z>,
    ) -> Result<(), WordError> {
        let axes = self.axes();
        let mut levels = [[U::zero(); P]; AX];
        let mut names = [""; AX];
        for a in 0..axes {
            names[a] = self.name(a);
            for (j, v) in self.levels(a).iter().enumerate() {
                levels[a][j] = checked(*v).map_err(|e| e.at(j).at(a).within("levels"))?;
            }
        }
        let lv: [&[U]; AX] = core::array::from_fn(|a| &levels[a][..self.levels(a).len()]);
        let mut bad = None;
        let loaded = dst.load_with(&names[..axes], &lv[..axes], |i| {
            let g = self.at(i)?;
            match g.to_word() {
                Ok(g) => Some(g),
                Err(e) => {
                    bad = Some(e.at(i).within("point"));
                    None
                }
            }
        });
        if let Some(e) = bad {
            return Err(e);
        }
        loaded.map_err(|e| WordError::refused::<U>(Refusal::Schedule(e)))
    }
}

impl<
        T: Real,
        S: ScheduleSource<T, P, NA, N, Z>,
        const N: usize,
        const NA: usize,
        const Z: usize,
        const P: usize,
        const NI: usize,
        const NC: usize,
    > Law<T, S, N, NA, Z, P, NI, NC>
{
    /// The loop's law (depth or heading) in the word `U` reading its table from `schedule`
    /// (the table cast by [`GainSchedule::to_word_into`]): laws, designs and the adaptive
    /// configuration checked and validated again in `U`, and every Phase II loop checked for
    /// stability in `U` (the module notes). Errors name the field under the law (the caller
    /// names the law: `depth_law`, `heading_law`).
    pub fn to_word<U: Real, S2: ScheduleSource<U, P, NA, N, Z>>(
        &self,
        schedule: S2,
    ) -> Result<Law<U, S2, N, NA, Z, P, NI, NC>, WordError> {
        Ok(match self {
            Law::Classical => Law::Classical,
            Law::Lqg { law, design } => {
                let law = law.to_word().map_err(|e| e.within("law"))?;
                let d = design.to_word().map_err(|e| e.within("design"))?;
                Self::check_stable(design, &d).map_err(|e| e.within("design"))?;
                Law::Lqg { law, design: d }
            }
            Law::Adaptive {
                law,
                adapt,
                schedule: old,
            } => {
                let law = law.to_word().map_err(|e| e.within("law"))?;
                let a = adapt.to_word().map_err(|e| e.within("adapt"))?;
                Self::check_adaptive(adapt, old, &a, &schedule)?;
                Law::Adaptive {
                    law,
                    adapt: a,
                    schedule,
                }
            }
        })
    }

    /// The loop `new` (in the new word) must be stable when `old` is (each flying its own
    /// plant).
    fn check_stable<U: Real>(
        old: &LoopDesign<T, N, NA, Z>,
        new: &LoopDesign<U, N, NA, Z>,
    ) -> Result<(), WordError> {
        let was = closed_loop_radius::<T, N, NA, Z, NC>(old, old);
        let radius = closed_loop_radius::<U, N, NA, Z, NC>(new, new);
        let stable = |r: Option<f64>| r.is_some_and(|r| r < 1.0);
        if stable(was) && !stable(radius) {
            return Err(WordError::new::<U>(WordProblem::Unstable { radius, was }));
        }
        Ok(())
    }

    /// The adaptive law in the new word (`old` reading `old_table`, `new` reading
    /// `new_table`): a table it reads fits it, its prior design exists and is stable, and
    /// every point of the table it reads stabilizes the plant at that point.
    fn check_adaptive<U: Real, S2: ScheduleSource<U, P, NA, N, Z>>(
        old: &Adaptive<T, N, NA, Z, P, NI, NC>,
        old_table: &S,
        new: &Adaptive<U, N, NA, Z, P, NI, NC>,
        new_table: &S2,
    ) -> Result<(), WordError> {
        let reads_table = matches!(old.gain_source(), GainSource::Table) && old_table.points() > 0;
        if reads_table {
            Self::check_grid(old_table, new_table)?;
        }
        if let Some(po) = old.prior_design(old_table) {
            let Some(pn) = new.prior_design(new_table) else {
                return Err(WordError::refused::<U>(Refusal::Missing(
                    "no verified design at the prior estimate",
                ))
                .within("adapt.prior_design"));
            };
            Self::check_stable(&po, &pn).map_err(|e| e.within("adapt.prior_design"))?;
        }
        if !reads_table {
            return Ok(());
        }
        for i in 0..old_table.points() {
            let (Some((po, go)), Some((pn, gn))) = (old_table.point(i), new_table.point(i)) else {
                continue;
            };
            let (Some(lo), Some(ln)) = (old.loop_with(&po, go), new.loop_with(&pn, gn)) else {
                continue;
            };
            Self::check_stable(&lo, &ln).map_err(|e| e.at(i).within("schedule.point"))?;
        }
        Ok(())
    }

    /// The table in the new word has the old one's points and axes (the identified entries,
    /// in order: checked on the old table by the configuration's loader, the cast table must
    /// keep them).
    fn check_grid<U: Real, S2: ScheduleSource<U, P, NA, N, Z>>(
        old_table: &S,
        new_table: &S2,
    ) -> Result<(), WordError> {
        if new_table.points() != old_table.points() {
            return Err(WordError::refused::<U>(Refusal::Missing(
                "the law reads a gain table and none was given in the new word",
            ))
            .within("schedule"));
        }
        for a in 0..P {
            if new_table.axis(a).is_none() || new_table.axis(a) != old_table.axis(a) {
                return Err(
                    WordError::refused::<U>(Refusal::Adapt(AdaptError::Axis(a))).within("schedule")
                );
            }
        }
        Ok(())
    }
}

impl<T: Real, S: ScheduleSource<T>, H: HeadingSource<T>> CcsConfig<T, S, H> {
    /// The CCS settings in the word `U` (a 32-bit flight computer flying a configuration
    /// validated in f64), the depth law reading its table from `schedule` and the heading law
    /// from `heading_schedule` (each cast by [`GainSchedule::to_word_into`] and lent, not
    /// copied; [`crate::stc::NoSchedule`] for the laws without one): every number checked
    /// and every part validated again (the module notes; `Ccs::new` checks the rest). The
    /// settings kept in f64 in every word (period, speed map, sensor gates) are copied.
    pub fn to_word<U: Real, S2: ScheduleSource<U>, H2: HeadingSource<U>>(
        &self,
        schedule: S2,
        heading_schedule: H2,
    ) -> Result<CcsConfig<U, S2, H2>, WordError> {
        Ok(CcsConfig {
            dt_s: self.dt_s,
            heading: self.heading.to_word().map_err(|e| e.within("heading"))?,
            depth: self.depth.to_word().map_err(|e| e.within("depth"))?,
            roll: self.roll.to_word().map_err(|e| e.within("roll"))?,
            mixer: self.mixer.to_word().map_err(|e| e.within("mixer"))?,
            nav: self.nav.to_word().map_err(|e| e.within("nav"))?,
            rpm_per_knot: self.rpm_per_knot,
            max_rpm: self.max_rpm,
            sensor_timeout_cycles: self.sensor_timeout_cycles,
            max_step: self.max_step,
            ballast: self.ballast.to_word().map_err(|e| e.within("ballast"))?,
            depth_law: self
                .depth_law
                .to_word(schedule)
                .map_err(|e| e.within("depth_law"))?,
            heading_law: self
                .heading_law
                .to_word(heading_schedule)
                .map_err(|e| e.within("heading_law"))?,
        })
    }
}

impl<T: Real> SensorFrame<T> {
    /// The frame as a flight computer in the word `U` reads it (each reading rounded to
    /// nearest; the fix and the acoustic word unchanged).
    pub fn to_word<U: Real>(&self) -> SensorFrame<U> {
        SensorFrame {
            analog: PerSensor::from_fn(|s| Reading {
                value: convert(self.analog[s].value),
                valid: self.analog[s].valid,
            }),
            fix: self.fix,
            acoustic: self.acoustic,
        }
    }
}

impl<T: Real> ActuatorFrame<T> {
    /// The commands in the word `U` (exact when widening).
    pub fn to_word<U: Real>(&self) -> ActuatorFrame<U> {
        ActuatorFrame {
            fins: convert_array(&self.fins),
            rpm: convert(self.rpm),
            ballast_kg: convert(self.ballast_kg),
            trim_m: convert(self.trim_m),
            transponder: self.transponder,
        }
    }
}

impl<T: Real> FixReport<T> {
    /// The report in the word `U`.
    pub fn to_word<U: Real>(&self) -> FixReport<U> {
        FixReport {
            accepted: self.accepted,
            y: convert_array(&self.y),
            chi2: convert(self.chi2),
            reset: self.reset,
        }
    }
}

impl<T: Real, const P: usize> AdaptTelemetry<T, P> {
    /// The telemetry in the word `U`.
    pub fn to_word<U: Real>(&self) -> AdaptTelemetry<U, P> {
        AdaptTelemetry {
            running: self.running,
            estimate: convert_array(&self.estimate),
            sigma: convert_array(&self.sigma),
            cell: self.cell,
            clamped: self.clamped,
            nis: convert(self.nis),
            rejected: convert(self.rejected),
            excitation: convert(self.excitation),
            unsafe_count: self.unsafe_count,
            synthesis_failed: self.synthesis_failed,
        }
    }
}

impl<T: Real, const NA: usize, const P: usize> StcTelemetry<T, NA, P> {
    /// The telemetry in the word `U`.
    pub fn to_word<U: Real>(&self) -> StcTelemetry<U, NA, P> {
        StcTelemetry {
            mode: self.mode,
            reason: self.reason,
            k: convert_array(&self.k),
            integral: convert(self.integral),
            reference: convert(self.reference),
            integral_held: self.integral_held,
            adapt: self.adapt.to_word(),
        }
    }
}

impl<T: Real> CcsTelemetry<T> {
    /// The cycle's telemetry in the word `U` (exact when widening: the ground side records
    /// an f32 flight computer's telemetry in f64 without changing it).
    pub fn to_word<U: Real>(&self) -> CcsTelemetry<U> {
        CcsTelemetry {
            t_s: self.t_s,
            cycle: self.cycle,
            mode: self.mode,
            source: self.source,
            leg: self.leg,
            event: self.event,
            heading_c: convert(self.heading_c),
            heading_error: convert(self.heading_error),
            depth_c: convert(self.depth_c),
            depth_error: convert(self.depth_error),
            pitch_c: convert(self.pitch_c),
            depth_mode: self.depth_mode,
            integrator: convert(self.integrator),
            integrator_held: self.integrator_held,
            rudder: convert(self.rudder),
            elevator: convert(self.elevator),
            probe_rudder: convert(self.probe_rudder),
            probe_elevator: convert(self.probe_elevator),
            roll_deflection: convert(self.roll_deflection),
            rudder_saturated: self.rudder_saturated,
            pitch_saturated: self.pitch_saturated,
            elevator_saturated: self.elevator_saturated,
            roll_saturated: self.roll_saturated,
            cross_track_m: self.cross_track_m,
            distance_m: self.distance_m,
            prior_position: self.prior_position,
            position: self.position,
            position_sd: convert_array(&self.position_sd),
            current: convert_array(&self.current),
            fix: self.fix.map(|f| f.to_word()),
            sensor_faults: self.sensor_faults,
            popup_active: self.popup_active,
            popup_timed_out: self.popup_timed_out,
            rpm: convert(self.rpm),
            ballast_kg: convert(self.ballast_kg),
            net_buoyancy_est: convert(self.net_buoyancy_est),
            ballast_active: self.ballast_active,
            acoustic: self.acoustic,
            stc: self.stc.to_word(),
            stc_heading: self.stc_heading.to_word(),
        }
    }
}
