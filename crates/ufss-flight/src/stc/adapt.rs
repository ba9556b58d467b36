//! The adaptive part of the self-tuning regulator (seed paper, Fig. 7; issue 10, items 9, 10
//! and 12): the batch-sequential U-D identifier ([`crate::ident`]) run on line on the
//! depth/pitch channels, the gains from the schedule at the current estimate (or, on line,
//! from the verified DARE at each batch), the on-board stability check of every gain set
//! against the current best model, the supervisor's decision and the health and excitation
//! statistics. Generic over the loop's sizes (`N` states, `NA = N + 1`, `Z` outputs, `P`
//! parameters, `NI = N + P` identifier states, `NC = 2 N + 1` closed-loop states; the depth
//! loop's by default): the heading loop's regulator is another instance of the same code.
//!
//! Signals: the identifier sees the depth (absolute, model units: the model's depth is a pure
//! integrator, so its level is an initial condition), the pitch and the elevator as
//! deviations from a slowly tracked trim (first-order mean with time constant
//! [`Adaptive::trim_tau`]; the linear model is about trim and has no constant terms), the
//! pitch rate as measured; the elevator is the one commanded in the cycle (Phase I's or the
//! law's), held over the CCS period (zero-order hold), which is the identifier's fine step.
//! The heading loop's identifier sees the compass heading unwrapped (absolute, never jumping
//! by 360 deg: [`super::Signals::identifier_outputs`]), the yaw rate as measured and the
//! rudder referred to its tracked trim.

use super::law::LoopDesign;
use super::supervisor::{Decision, Health, Supervisor, MAX_WINDOW};
use super::{DN, DNA, DNC, DNP, DZ};
use crate::ident::{Entry, IdentError, Identifier, Matrix, UdIdentifierState};
use crate::linalg::phi_psi;
use crate::lqg::{design, spectral_radius, GainSchedule, Gains, LookupFlags, Plant, Spec};
use crate::riccati::dense::Rect;
use crate::riccati::Options;
use crate::Real;

/// The identifier's augmented size (states and parameters).
pub const DNI: usize = DN + DNP;
/// Grid points a depth schedule holds (10 x 10 x 10).
pub const SCHEDULE_CAPACITY: usize = 1000;
/// Levels per axis a depth schedule holds.
pub const SCHEDULE_LEVELS: usize = 16;

/// Grid points a heading schedule holds (16 x 16).
pub const HEADING_SCHEDULE_CAPACITY: usize = 256;

/// The depth/pitch identifier (batch-sequential, U-D) of the regulator.
pub type DepthIdentifier<T> = Identifier<T, DN, 1, DZ, DNP, DNI>;
/// Its state.
pub type DepthIdentifierState<T> = UdIdentifierState<T, DN, 1, DZ, DNP, DNI>;
/// The depth schedule the regulator reads: [`DNP`] axes, K 1 x [`DNA`], L [`DN`] x [`DZ`].
pub type DepthSchedule<T> =
    GainSchedule<T, DNP, SCHEDULE_LEVELS, SCHEDULE_CAPACITY, 1, DNA, DN, DZ>;
/// The heading schedule: [`super::HNP`] axes, K 1 x [`super::HNA`], L [`super::HN`] x
/// [`super::HZ`].
pub type HeadingSchedule<T> = GainSchedule<
    T,
    { super::HNP },
    SCHEDULE_LEVELS,
    HEADING_SCHEDULE_CAPACITY,
    1,
    { super::HNA },
    { super::HN },
    { super::HZ },
>;

/// Where the CCS finds a loop's gain table (`P` axes, K 1 x `NA`, L `N` x `Z`). The table is
/// large (a 10 x 10 x 10 grid of K and L is 168 kB in f64), so it is not part of the `Copy`
/// configuration: the configuration holds a `ScheduleSource`, which is a borrowed
/// `&GainSchedule` (the SIL owns the table for the run and lends it; a flight build points at
/// a `static`), an `Option` of one, or [`NoSchedule`] when the law needs none. A borrow keeps
/// the configuration `Copy` and immutable without copying the table, a leak or a heap.
pub trait ScheduleSource<
    T,
    const P: usize = DNP,
    const NA: usize = DNA,
    const N: usize = DN,
    const Z: usize = DZ,
>: Copy + core::fmt::Debug + PartialEq
{
    /// The table's gains at `p` (multilinear, clamped and flagged off the grid), if there is
    /// a table.
    fn lookup(&self, p: &[T; P]) -> Option<(Gains<T, 1, NA, N, Z>, LookupFlags<P>)>;

    /// The table's grid points (0 without a table), e.g. to check each one after a cast to
    /// another word ([`crate::word`]).
    fn points(&self) -> usize {
        0
    }

    /// Grid point `i`: its parameters and gains (`None` without a table or past its end).
    fn point(&self, _i: usize) -> Option<([T; P], Gains<T, 1, NA, N, Z>)> {
        None
    }

    /// The name of axis `a` (`None` without a table or past its axes).
    fn axis(&self, _a: usize) -> Option<&str> {
        None
    }
}

/// A heading loop's table source ([`ScheduleSource`] at the heading sizes; implemented for
/// every such source).
pub trait HeadingSource<T>:
    ScheduleSource<T, { super::HNP }, { super::HNA }, { super::HN }, { super::HZ }>
{
}

impl<T, S> HeadingSource<T> for S where
    S: ScheduleSource<T, { super::HNP }, { super::HNA }, { super::HN }, { super::HZ }>
{
}

/// No table (the classical, fixed-LQG and on-line laws).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoSchedule;

impl<T, const P: usize, const NA: usize, const N: usize, const Z: usize>
    ScheduleSource<T, P, NA, N, Z> for NoSchedule
{
    fn lookup(&self, _: &[T; P]) -> Option<(Gains<T, 1, NA, N, Z>, LookupFlags<P>)> {
        None
    }
}

impl<
        T: Real,
        const P: usize,
        const L: usize,
        const CAP: usize,
        const NA: usize,
        const N: usize,
        const Z: usize,
    > ScheduleSource<T, P, NA, N, Z> for &GainSchedule<T, P, L, CAP, 1, NA, N, Z>
{
    fn lookup(&self, p: &[T; P]) -> Option<(Gains<T, 1, NA, N, Z>, LookupFlags<P>)> {
        Some(GainSchedule::lookup(self, p))
    }

    fn points(&self) -> usize {
        GainSchedule::points(self)
    }

    fn point(&self, i: usize) -> Option<([T; P], Gains<T, 1, NA, N, Z>)> {
        let gains = *self.at(i)?;
        // Row-major grid: the last axis varies fastest.
        let (mut rest, mut p) = (i, [T::zero(); P]);
        for a in (0..P.min(self.axes())).rev() {
            let levels = self.levels(a);
            let j = rest % levels.len().max(1);
            rest /= levels.len().max(1);
            p[a] = *levels.get(j)?;
        }
        Some((p, gains))
    }

    fn axis(&self, a: usize) -> Option<&str> {
        (a < self.axes()).then(|| self.name(a))
    }
}

impl<T, S, const P: usize, const NA: usize, const N: usize, const Z: usize>
    ScheduleSource<T, P, NA, N, Z> for Option<S>
where
    S: ScheduleSource<T, P, NA, N, Z>,
{
    fn lookup(&self, p: &[T; P]) -> Option<(Gains<T, 1, NA, N, Z>, LookupFlags<P>)> {
        self.as_ref().and_then(|s| s.lookup(p))
    }

    fn points(&self) -> usize {
        self.as_ref().map_or(0, |s| s.points())
    }

    fn point(&self, i: usize) -> Option<([T; P], Gains<T, 1, NA, N, Z>)> {
        self.as_ref().and_then(|s| s.point(i))
    }

    fn axis(&self, a: usize) -> Option<&str> {
        self.as_ref().and_then(|s| s.axis(a))
    }
}

/// Where the adaptive gains come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GainSource<T, const N: usize = DN, const NA: usize = DNA, const Z: usize = DZ> {
    /// The schedule (multilinear lookup at the estimate).
    Table,
    /// The verified LQG design (`lqg::design`: ZOH, DARE for K, filter DARE for L) at the
    /// estimate, at every batch (`--controller adaptive-online`).
    Online(Spec<T, N, NA, 1, Z>),
}

/// Why an adaptive configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AdaptError {
    /// The identifier refused its configuration.
    Identifier(IdentError),
    /// The identifier's fine step is not the CCS period.
    FineStep,
    /// The trim time constant is not finite and positive.
    TrimTau,
    /// An identified entry is not the schedule's axis of the same position.
    Axis(usize),
    /// The integrated state is not a state.
    IntegralState,
    /// The sizes are not consistent (`NA = N + 1`, `NI = N + P`, `NC = 2 N + 1`).
    Sizes,
}

impl core::fmt::Display for AdaptError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            AdaptError::Identifier(e) => write!(f, "identifier: {e}"),
            AdaptError::FineStep => write!(
                f,
                "the identifier's fine step (batch_s / fine_steps) must be the CCS period"
            ),
            AdaptError::TrimTau => write!(f, "the trim time constant must be finite and > 0"),
            AdaptError::Axis(i) => write!(
                f,
                "schedule axis {i} is not the identified parameter {i} (the axes must be the \
                 identified entries, in order)"
            ),
            AdaptError::IntegralState => write!(f, "the integrated state is not a state"),
            AdaptError::Sizes => write!(
                f,
                "inconsistent sizes (the augmented, identifier and closed-loop sizes must be \
                 N + 1, N + P and 2 N + 1)"
            ),
        }
    }
}

/// The validated adaptive configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive<
    T,
    const N: usize = DN,
    const NA: usize = DNA,
    const Z: usize = DZ,
    const P: usize = DNP,
    const NI: usize = DNI,
    const NC: usize = DNC,
> {
    ident: Identifier<T, N, 1, Z, P, NI>,
    x0_sigma: [T; N],
    base: Plant<T, N, 1, Z>,
    entries: [Entry; P],
    supervisor: Supervisor<T, P>,
    period: T,
    integral_state: usize,
    trim_tau: T,
    gains: GainSource<T, N, NA, Z>,
}

/// A loop's identifier and its state.
type Run<T, const N: usize, const Z: usize, const P: usize, const NI: usize> = (
    Identifier<T, N, 1, Z, P, NI>,
    UdIdentifierState<T, N, 1, Z, P, NI>,
);

/// The adaptive part's state.
#[derive(Clone, Debug)]
pub struct AdaptState<
    T,
    const N: usize = DN,
    const NA: usize = DNA,
    const Z: usize = DZ,
    const P: usize = DNP,
    const NI: usize = DNI,
> {
    /// The identifier of the current run of depth-keeping flight (the configuration's, with
    /// the parameters started where the last run left them) and its state.
    ident: Option<Run<T, N, Z, P, NI>>,
    /// The estimate and sigma a paused run left (finite), carried into the next run.
    carry: Option<([T; P], [T; P])>,
    /// Trim pitch (model units; the trimmed output's, zero without one) and elevator (model
    /// units; the loop's fin).
    trim: [T; 2],
    trim_set: bool,
    /// The design in use (the last good one).
    in_use: Option<LoopDesign<T, N, NA, Z>>,
    /// Per-cycle NIS sums, scalars and rejections, ring of [`MAX_WINDOW`].
    nis: [T; MAX_WINDOW],
    scalars: [T; MAX_WINDOW],
    rejected: [T; MAX_WINDOW],
    log_sigma: [T; MAX_WINDOW],
    head: usize,
    cycles: usize,
    folds: u64,
    /// Unsafe gain applications (issue 10, item 10) so far.
    pub unsafe_count: u32,
}

impl<T: Real, const N: usize, const NA: usize, const Z: usize, const P: usize, const NI: usize>
    Default for AdaptState<T, N, NA, Z, P, NI>
{
    fn default() -> Self {
        Self {
            ident: None,
            carry: None,
            trim: [T::zero(); 2],
            trim_set: false,
            in_use: None,
            nis: [T::zero(); MAX_WINDOW],
            scalars: [T::zero(); MAX_WINDOW],
            rejected: [T::zero(); MAX_WINDOW],
            log_sigma: [T::zero(); MAX_WINDOW],
            head: 0,
            cycles: 0,
            folds: 0,
            unsafe_count: 0,
        }
    }
}

/// What the adaptive part reports each cycle (telemetry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptTelemetry<T, const P: usize = DNP> {
    /// The identifier runs.
    pub running: bool,
    /// Parameter estimates (model units).
    pub estimate: [T; P],
    /// Their standard deviations.
    pub sigma: [T; P],
    /// Schedule cell per axis (lower index).
    pub cell: [u8; P],
    /// Bit `a` set: axis `a` clamped (off the grid or NaN).
    pub clamped: u8,
    /// Mean NIS per scalar measurement over the window.
    pub nis: T,
    /// Rejected fraction over the window.
    pub rejected: T,
    /// Excitation: information gained over the window, `sum_i ln(sigma_i(k - W) /
    /// sigma_i(k))` (0: nothing learnt; ln 2 per parameter: each sigma halved).
    pub excitation: T,
    /// Unsafe gain applications so far.
    pub unsafe_count: u32,
    /// A DARE solution was attempted this cycle (on-line synthesis) and failed.
    pub synthesis_failed: bool,
}

impl<T: Default, const P: usize> Default for AdaptTelemetry<T, P> {
    fn default() -> Self {
        Self {
            running: false,
            estimate: core::array::from_fn(|_| T::default()),
            sigma: core::array::from_fn(|_| T::default()),
            cell: [0; P],
            clamped: 0,
            nis: T::default(),
            rejected: T::default(),
            excitation: T::default(),
            unsafe_count: 0,
            synthesis_failed: false,
        }
    }
}

/// The decision of one cycle with the design to fly (when not falling back).
pub struct Cycle<
    T,
    const N: usize = DN,
    const NA: usize = DNA,
    const Z: usize = DZ,
    const P: usize = DNP,
> {
    /// The supervisor's decision.
    pub decision: Decision,
    /// The design to fly (None: Phase I).
    pub design: Option<LoopDesign<T, N, NA, Z>>,
    /// Telemetry.
    pub tel: AdaptTelemetry<T, P>,
}

impl<
        T: Real,
        const N: usize,
        const NA: usize,
        const Z: usize,
        const P: usize,
        const NI: usize,
        const NC: usize,
    > Adaptive<T, N, NA, Z, P, NI, NC>
{
    /// Validates: the identifier's fine step must be the CCS `period`; `trim_tau` (s) finite
    /// and positive; `integral_state` (the depth) a state. `x0_sigma`: the initial state
    /// deviations of a new identifier run; `base`: the continuous model (model units) whose
    /// identified entries the estimate replaces.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ident: Identifier<T, N, 1, Z, P, NI>,
        x0_sigma: [T; N],
        base: Plant<T, N, 1, Z>,
        supervisor: Supervisor<T, P>,
        period: T,
        integral_state: usize,
        trim_tau: T,
        gains: GainSource<T, N, NA, Z>,
    ) -> Result<Self, AdaptError> {
        if NA != N + 1 || NI != N + P || NC != 2 * N + 1 {
            return Err(AdaptError::Sizes);
        }
        if integral_state >= N {
            return Err(AdaptError::IntegralState);
        }
        if (ident.dt() - period).abs() > T::lit(1e-9) * period {
            return Err(AdaptError::FineStep);
        }
        if !(trim_tau.is_finite() && trim_tau > T::zero()) {
            return Err(AdaptError::TrimTau);
        }
        let entries = core::array::from_fn(|i| ident.parameters()[i].entry);
        Ok(Self {
            ident,
            x0_sigma,
            base,
            entries,
            supervisor,
            period,
            integral_state,
            trim_tau,
            gains,
        })
    }

    /// Checks that the schedule's axes are the identified entries, in order.
    pub fn check_schedule<const L: usize, const CAP: usize>(
        &self,
        s: &GainSchedule<T, P, L, CAP, 1, NA, N, Z>,
    ) -> Result<(), AdaptError> {
        for (i, e) in self.entries.iter().enumerate() {
            let mut buf = [0u8; 12];
            if s.axes() != P || s.name(i) != e.name(&mut buf) {
                return Err(AdaptError::Axis(i));
            }
        }
        Ok(())
    }

    /// The trim-tracking time constant (s).
    pub fn trim_tau(&self) -> T {
        self.trim_tau
    }

    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor<T, P> {
        &self.supervisor
    }

    /// The gain source.
    pub fn gain_source(&self) -> &GainSource<T, N, NA, Z> {
        &self.gains
    }

    /// The identifier configuration.
    pub fn identifier(&self) -> &Identifier<T, N, 1, Z, P, NI> {
        &self.ident
    }

    /// The continuous model at parameters `p`.
    pub fn plant_at(&self, p: &[T; P]) -> Plant<T, N, 1, Z> {
        let mut m = self.base;
        for (e, &v) in self.entries.iter().zip(p) {
            match e.matrix {
                Matrix::A => m.a[e.row][e.col] = v,
                Matrix::B => m.b[e.row][e.col] = v,
            }
        }
        m
    }

    /// The discrete loop at `p` with `gains` (None when the discretization fails).
    fn loop_at(&self, p: &[T; P], gains: Gains<T, 1, NA, N, Z>) -> Option<LoopDesign<T, N, NA, Z>> {
        let m = self.plant_at(p);
        let (phi, psi) = phi_psi(&m.a, self.period).ok()?;
        let mut gamma = [T::zero(); N];
        for r in 0..N {
            for c in 0..N {
                gamma[r] = gamma[r] + psi[r][c] * m.b[c][0];
            }
        }
        let d = LoopDesign {
            phi,
            gamma,
            h: m.h,
            gains,
            period: self.period,
            integral_state: self.integral_state,
        };
        d.is_finite().then_some(d)
    }

    /// The first design (before any identification): the gains at the prior estimate.
    pub fn prior_design<S: ScheduleSource<T, P, NA, N, Z>>(
        &self,
        source: &S,
    ) -> Option<LoopDesign<T, N, NA, Z>> {
        let p = core::array::from_fn(|i| self.ident.parameters()[i].initial);
        let gains = self.gains_at(source, &p, true).0?;
        self.loop_at(&p, gains)
    }

    /// The gains at `p`: the schedule's lookup, or on line the verified design (only when
    /// `batch`, i.e. a batch was folded this cycle; `None` otherwise, and `true` in the
    /// second slot when the design failed).
    #[allow(clippy::type_complexity)]
    fn gains_at<S: ScheduleSource<T, P, NA, N, Z>>(
        &self,
        source: &S,
        p: &[T; P],
        batch: bool,
    ) -> (Option<Gains<T, 1, NA, N, Z>>, bool, Option<LookupFlags<P>>) {
        match &self.gains {
            GainSource::Table => match source.lookup(p) {
                Some((g, f)) => (Some(g), false, Some(f)),
                None => (None, false, None),
            },
            GainSource::Online(spec) => {
                if !batch {
                    return (None, false, None);
                }
                match design(&self.plant_at(p), spec, &Options::default()) {
                    Ok(d) => (Some(d.gains), false, None),
                    Err(_) => (None, true, None),
                }
            }
        }
    }

    /// Starts (or restarts) the identifier at the measured state, the parameters at their
    /// prior (or where the last run left them), the health window empty; the trim, the first
    /// time, at the current pitch and elevator (model units).
    fn start(&self, st: &mut AdaptState<T, N, NA, Z, P, NI>, z: &[T; Z], pitch: T, elevator: T) {
        let mut x0 = [T::zero(); N];
        let h = &self.ident.model().h;
        for (i, row) in h.iter().enumerate() {
            let mut nz = row.iter().enumerate().filter(|(_, v)| **v != T::zero());
            if let (Some((j, &hij)), None) = (nz.next(), nz.next()) {
                x0[j] = z[i] / hij;
            }
        }
        let var = core::array::from_fn(|i| self.x0_sigma[i] * self.x0_sigma[i]);
        let floor = self.supervisor.sigma_max();
        let mut params = *self.ident.parameters();
        if let Some((est, sig)) = st.carry {
            for i in 0..P {
                params[i].initial = est[i];
                let f = floor[i] * T::lit(0.5);
                params[i].sigma = if sig[i] > f { sig[i] } else { f };
            }
        }
        st.ident = Identifier::new(*self.ident.model(), params, *self.ident.settings())
            .ok()
            .and_then(|id| id.init_ud(x0, var).ok().map(|s| (id, s)));
        // The trim is the vehicle's, not the run's: kept across runs once set.
        if !st.trim_set {
            st.trim = [pitch, elevator];
            st.trim_set = true;
        }
        st.folds = 0;
        st.cycles = 0;
    }

    /// One cycle, before the elevator is chosen: the measurement update of the identifier
    /// (started on the first cycle of a run of depth-keeping flight), the health window, the
    /// gains at the estimate and the supervisor's decision; `z` are the model outputs with
    /// the depth absolute (model units), `elevator` the elevator of the last cycle (model
    /// units, for the trim at a start), `pitch_index` the output referred to the tracked
    /// trim (none: no output is), `level` whether the vehicle flies level at its command
    /// (the first run starts only then, its trim taken there; until then the gains in use
    /// are held).
    #[allow(clippy::too_many_arguments)]
    pub fn decide<S: ScheduleSource<T, P, NA, N, Z>>(
        &self,
        st: &mut AdaptState<T, N, NA, Z, P, NI>,
        source: &S,
        z: &[T; Z],
        pitch_index: Option<usize>,
        elevator: T,
        level: bool,
    ) -> Cycle<T, N, NA, Z, P> {
        if st.in_use.is_none() {
            st.in_use = self.prior_design(source);
        }
        if st.ident.is_none() && !st.trim_set && !level {
            return Cycle {
                decision: Decision::Hold(super::Reason::WarmingUp),
                design: st.in_use,
                tel: AdaptTelemetry {
                    unsafe_count: st.unsafe_count,
                    ..AdaptTelemetry::default()
                },
            };
        }
        if st.ident.is_none() {
            self.start(st, z, pitch_index.map_or(T::zero(), |i| z[i]), elevator);
        }
        let mut zd = *z;
        if let Some(i) = pitch_index {
            zd[i] = zd[i] - st.trim[0];
        }
        let mut filter_error = st.ident.is_none();
        let (mut nis, mut scalars, mut rejected) = (T::zero(), T::zero(), T::zero());
        if let Some((seg, id)) = st.ident.as_mut() {
            let meas = core::array::from_fn(|i| Some(zd[i]));
            match seg.measure(id, &meas) {
                Ok(r) => {
                    for i in 0..Z {
                        if let Some(a) = r.accepted[i] {
                            scalars = scalars + T::one();
                            if r.s[i] > T::zero() {
                                nis = nis + r.y[i] * r.y[i] / r.s[i];
                            }
                            if !a {
                                rejected = rejected + T::one();
                            }
                        }
                    }
                }
                Err(_) => filter_error = true,
            }
        }
        let (estimate, sigma, folds) = match &st.ident {
            Some((_, id)) => (id.estimate(), id.sigma(), id.folds()),
            None => ([T::nan(); P], [T::nan(); P], 0),
        };
        let log_sigma = sigma.iter().fold(T::zero(), |a, s| a + s.ln());
        let w = self.supervisor.window();
        let slot = st.head % MAX_WINDOW;
        let oldest_log = if st.cycles >= w {
            st.log_sigma[(st.head + MAX_WINDOW - w) % MAX_WINDOW]
        } else {
            log_sigma
        };
        st.nis[slot] = nis;
        st.scalars[slot] = scalars;
        st.rejected[slot] = rejected;
        st.log_sigma[slot] = log_sigma;
        st.head = (st.head + 1) % MAX_WINDOW;
        st.cycles = st.cycles.saturating_add(1);
        let n = st.cycles.min(w);
        let (mut wn, mut ws, mut wr) = (T::zero(), T::zero(), T::zero());
        for k in 0..n {
            let i = (st.head + MAX_WINDOW - 1 - k) % MAX_WINDOW;
            wn = wn + st.nis[i];
            ws = ws + st.scalars[i];
            wr = wr + st.rejected[i];
        }
        let (nis_mean, rej_frac) = if ws > T::zero() {
            (wn / ws, wr / ws)
        } else {
            (T::zero(), T::zero())
        };
        let batch = folds != st.folds;
        st.folds = folds;
        let finite = estimate.iter().all(|v| v.is_finite());
        let (gains, synthesis_failed, flags) = if finite {
            self.gains_at(source, &estimate, batch)
        } else {
            (None, false, None)
        };
        let off_grid = flags.is_some_and(|f| f.any_clamped());
        let best = if finite {
            self.loop_at(&estimate, st.in_use.map_or(zero_gains(), |d| d.gains))
        } else {
            None
        };
        let candidate = gains.and_then(|g| self.loop_at(&estimate, g));
        let stable_on_best = |d: &LoopDesign<T, N, NA, Z>| {
            best.as_ref()
                .is_some_and(|b| stable::<T, N, NA, Z, NC>(b, d))
        };
        let held_stable = st.in_use.as_ref().is_some_and(stable_on_best);
        // Without a new candidate (on line between batches) the held gains are the candidate.
        let candidate_stable = match &candidate {
            Some(c) => stable_on_best(c),
            None => held_stable && !synthesis_failed,
        };
        let health = Health {
            filter_error,
            estimate,
            sigma,
            off_grid,
            cycles: st.cycles,
            nis: nis_mean,
            rejected: rej_frac,
            candidate_stable,
            held_stable,
        };
        let decision = self.supervisor.decide(&health);
        let design = match decision {
            Decision::Adapt => {
                if let Some(c) = candidate {
                    st.in_use = Some(c);
                }
                st.in_use
            }
            Decision::Hold(_) => st.in_use,
            Decision::Fallback(_) => None,
        };
        // The independent check of item 10: gains in use that do not stabilize the current
        // best model, or gains other than the fallback's while a fallback condition holds.
        let fallback_condition = filter_error || !finite || off_grid;
        if let Some(d) = &design {
            if fallback_condition || !stable_on_best(d) {
                st.unsafe_count = st.unsafe_count.saturating_add(1);
            }
        }
        let mut cell = [0u8; P];
        let mut clamped = 0u8;
        if let Some(f) = flags {
            for a in 0..P {
                cell[a] = f.cell[a].min(255) as u8;
                if f.clamped[a] != crate::lqg::Clamp::Inside {
                    clamped |= 1 << a;
                }
            }
        }
        let tel = AdaptTelemetry {
            running: st.ident.is_some(),
            estimate,
            sigma,
            cell,
            clamped,
            nis: nis_mean,
            rejected: rej_frac,
            excitation: oldest_log - log_sigma,
            unsafe_count: st.unsafe_count,
            synthesis_failed,
        };
        Cycle {
            decision,
            design,
            tel,
        }
    }

    /// One cycle, after the elevator is chosen: the trim tracking (only while `level`: flying
    /// level at the command) and the identifier's time update with the elevator flown
    /// (`elevator`, model units, held over the period). A failing time update restarts the
    /// identifier at the next cycle.
    pub fn advance(
        &self,
        st: &mut AdaptState<T, N, NA, Z, P, NI>,
        pitch: T,
        elevator: T,
        level: bool,
    ) {
        let a = self.period / self.trim_tau;
        let a = if a > T::one() { T::one() } else { a };
        if !(pitch.is_finite() && elevator.is_finite()) {
            // A refused reading: no trim update, no time update (the identifier restarts
            // from its estimate).
            end_run(st);
            return;
        }
        if level {
            st.trim[0] = st.trim[0] + a * (pitch - st.trim[0]);
            st.trim[1] = st.trim[1] + a * (elevator - st.trim[1]);
        }
        let u = [elevator - st.trim[1]];
        if let Some((seg, id)) = st.ident.as_mut() {
            if seg.step(id, &u).is_err() {
                end_run(st);
            }
        }
    }

    /// Stops the identifier (the vehicle leaves depth-keeping flight), keeping a finite
    /// estimate and its sigmas for the next run of depth-keeping flight, which starts there
    /// (each sigma at least half its adaptation threshold, so the new run has to confirm
    /// the estimate before the gains follow it).
    pub fn pause(&self, st: &mut AdaptState<T, N, NA, Z, P, NI>) {
        end_run(st);
        st.cycles = 0;
    }
}

impl<
        T: Real,
        const N: usize,
        const NA: usize,
        const Z: usize,
        const P: usize,
        const NI: usize,
        const NC: usize,
    > Adaptive<T, N, NA, Z, P, NI, NC>
{
    /// The adaptive configuration in the word `U`: identifier, supervisor, model and gain
    /// source checked and validated again by their constructors and [`Adaptive::new`]
    /// ([`crate::word`]; the stability checks are the loop law's).
    #[allow(clippy::result_large_err)] // crate::word::WordError, by value (no heap)
    pub fn to_word<U: Real>(
        &self,
    ) -> Result<Adaptive<U, N, NA, Z, P, NI, NC>, crate::word::WordError> {
        use crate::word::{checked, checked_array, Refusal, WordError};
        Adaptive::new(
            self.ident.to_word().map_err(|e| e.within("identifier"))?,
            checked_array(&self.x0_sigma).map_err(|e| e.within("x0_sigma"))?,
            self.base.to_word().map_err(|e| e.within("base"))?,
            self.supervisor
                .to_word()
                .map_err(|e| e.within("supervisor"))?,
            checked(self.period).map_err(|e| e.within("period"))?,
            self.integral_state,
            checked(self.trim_tau).map_err(|e| e.within("trim_tau"))?,
            self.gains.to_word().map_err(|e| e.within("gains"))?,
        )
        .map_err(|e| WordError::refused::<U>(Refusal::Adapt(e)))
    }

    /// The discrete loop at parameters `p` flying `gains` (None when the discretization
    /// fails), e.g. to check a schedule point's stability.
    pub fn loop_with(
        &self,
        p: &[T; P],
        gains: Gains<T, 1, NA, N, Z>,
    ) -> Option<LoopDesign<T, N, NA, Z>> {
        self.loop_at(p, gains)
    }
}

/// Ends the identifier's run, keeping a finite estimate and its sigmas for the next one.
fn end_run<
    T: Real,
    const N: usize,
    const NA: usize,
    const Z: usize,
    const P: usize,
    const NI: usize,
>(
    st: &mut AdaptState<T, N, NA, Z, P, NI>,
) {
    if let Some((_, id)) = &st.ident {
        let (e, s) = (id.estimate(), id.sigma());
        if e.iter().chain(s.iter()).all(|v| v.is_finite()) {
            st.carry = Some((e, s));
        }
    }
    st.ident = None;
}

fn zero_gains<T: Real, const N: usize, const NA: usize, const Z: usize>() -> Gains<T, 1, NA, N, Z> {
    Gains {
        k: [[T::zero(); NA]],
        l: [[T::zero(); Z]; N],
    }
}

/// Whether the law with `law`'s model and gains stabilizes the plant `plant` (the current
/// best model): the spectral radius of the closed loop of plant state, a-priori estimate and
/// integral, noise free, below 1.
///
/// `y = H x`, `xh = xb + L (y - H xb)`, `u = -K [xh; xi]`, `x+ = Phi_p x + Gamma_p u`,
/// `xb+ = Phi_c xh + Gamma_c u`, `xi+ = xi + h x_i` (the law's period and integrated state);
/// `NC = 2 N + 1` closed-loop states ([`DNC`] for the depth loop).
pub fn stable<T: Real, const N: usize, const NA: usize, const Z: usize, const NC: usize>(
    plant: &LoopDesign<T, N, NA, Z>,
    law: &LoopDesign<T, N, NA, Z>,
) -> bool {
    closed_loop_radius::<T, N, NA, Z, NC>(plant, law).is_some_and(|r| r < 1.0)
}

/// The spectral radius of [`stable`]'s closed loop (None when not computable, or when `NC` is
/// not `2 N + 1`).
pub fn closed_loop_radius<
    T: Real,
    const N: usize,
    const NA: usize,
    const Z: usize,
    const NC: usize,
>(
    plant: &LoopDesign<T, N, NA, Z>,
    law: &LoopDesign<T, N, NA, Z>,
) -> Option<f64> {
    if NC != 2 * N + 1 || NA != N + 1 {
        return None;
    }
    let (k, l) = (&law.gains.k[0], &law.gains.l);
    // xh = (I - L H) xb + L H x =: Mb xb + Mx x
    let mut mx: Rect<T, N, N> = [[T::zero(); N]; N];
    let mut mb: Rect<T, N, N> = [[T::zero(); N]; N];
    for r in 0..N {
        for c in 0..N {
            let mut lh = T::zero();
            for i in 0..Z {
                lh = lh + l[r][i] * plant.h[i][c];
            }
            let mut lhc = T::zero();
            for i in 0..Z {
                lhc = lhc + l[r][i] * law.h[i][c];
            }
            mx[r][c] = lh;
            mb[r][c] = if r == c { T::one() } else { T::zero() } - lhc;
        }
    }
    // u = -Kx (Mx x + Mb xb) - Ki xi =: ux x + ub xb + ui xi
    let mut ux = [T::zero(); N];
    let mut ub = [T::zero(); N];
    for c in 0..N {
        for j in 0..N {
            ux[c] = ux[c] - k[j] * mx[j][c];
            ub[c] = ub[c] - k[j] * mb[j][c];
        }
    }
    let ui = -k[N];
    let depth = law.integral_state;
    if depth >= N {
        return None;
    }
    let mut a: Rect<T, NC, NC> = [[T::zero(); NC]; NC];
    for r in 0..N {
        for c in 0..N {
            a[r][c] = plant.phi[r][c] + plant.gamma[r] * ux[c];
            a[r][N + c] = plant.gamma[r] * ub[c];
            let mut vx = law.gamma[r] * ux[c];
            let mut vb = law.gamma[r] * ub[c];
            for j in 0..N {
                vx = vx + law.phi[r][j] * mx[j][c];
                vb = vb + law.phi[r][j] * mb[j][c];
            }
            a[N + r][c] = vx;
            a[N + r][N + c] = vb;
        }
        a[r][NC - 1] = plant.gamma[r] * ui;
        a[N + r][NC - 1] = law.gamma[r] * ui;
    }
    a[NC - 1][depth] = law.period;
    a[NC - 1][NC - 1] = T::one();
    spectral_radius(&a)
}
