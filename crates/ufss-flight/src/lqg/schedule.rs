//! The gain schedule: (K, L) stored on a grid of up to [`MAX_AXES`] model parameters (named by
//! the model file's entries, `A12`, `A13`, `B11`, ...), read by multilinear interpolation.
//!
//! Off the grid the lookup clamps each coordinate to the axis's edge and flags it
//! ([`Clamp`]); it never extrapolates and never fails (a NaN coordinate is flagged
//! [`Clamp::NotFinite`] and read at the axis's first level). The table is filled once from
//! validated arrays ([`GainSchedule::from_parts`], [`GainSchedule::load`]; the ground code reads
//! the versioned file) and has a fixed capacity: `AX` axes of at most `P` levels, `CAP` grid
//! points.

use super::design::Gains;
use crate::Real;

/// The most axes a schedule has.
pub const MAX_AXES: usize = 3;

/// An axis name: ASCII, 1 to 8 bytes, NUL-padded.
pub type AxisName = [u8; 8];

/// Where a coordinate fell on its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Clamp {
    /// Inside the axis's range (the edges included): interpolated.
    #[default]
    Inside,
    /// Below the first level: read at the first level.
    Below,
    /// Above the last level: read at the last level.
    Above,
    /// NaN: read at the first level.
    NotFinite,
}

/// What a lookup did: per axis, the clamp and the cell (the lower grid index of the
/// interpolation interval, `0..levels - 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LookupFlags<const AX: usize> {
    /// Per axis (the first [`GainSchedule::axes`] entries are meaningful).
    pub clamped: [Clamp; AX],
    /// Per axis, the cell's lower index.
    pub cell: [usize; AX],
}

impl<const AX: usize> LookupFlags<AX> {
    /// Whether any coordinate was off the grid (or NaN).
    pub fn any_clamped(&self) -> bool {
        self.clamped.iter().any(|c| *c != Clamp::Inside)
    }
}

/// Why a table was refused (nothing is changed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScheduleError {
    /// The number of axes (names, level lists) is 0, over `AX`, or the lists disagree.
    Axes {
        /// Axes given.
        found: usize,
        /// Capacity.
        max: usize,
    },
    /// An axis name is empty, longer than 8 bytes or not ASCII alphanumeric/underscore.
    Name {
        /// The axis.
        axis: usize,
    },
    /// An axis has fewer than 2 or more than `P` levels.
    Points {
        /// The axis.
        axis: usize,
        /// Levels given.
        found: usize,
        /// Capacity.
        max: usize,
    },
    /// A level is NaN or infinite.
    NonFiniteLevel {
        /// The axis.
        axis: usize,
        /// The level's index.
        index: usize,
    },
    /// Levels are not strictly increasing (`levels[index] <= levels[index - 1]`).
    NotIncreasing {
        /// The axis.
        axis: usize,
        /// The first offending index.
        index: usize,
    },
    /// The grid has more points than the capacity.
    Capacity {
        /// Grid points.
        needed: usize,
        /// `CAP`.
        capacity: usize,
    },
    /// The number of gain sets is not the number of grid points.
    GainCount {
        /// Grid points.
        expected: usize,
        /// Gain sets given.
        found: usize,
    },
    /// A gain is NaN or infinite.
    NonFiniteGain {
        /// The grid point (row-major, last axis fastest).
        point: usize,
    },
}

impl core::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScheduleError::Axes { found, max } => {
                write!(
                    f,
                    "{found} axes given (names and levels must agree); allowed 1 to {max}"
                )
            }
            ScheduleError::Name { axis } => write!(
                f,
                "axis {axis}: the name must be 1 to 8 ASCII letters, digits or underscores"
            ),
            ScheduleError::Points { axis, found, max } => {
                write!(f, "axis {axis}: {found} levels given; allowed 2 to {max}")
            }
            ScheduleError::NonFiniteLevel { axis, index } => {
                write!(f, "axis {axis}: level {index} is not finite")
            }
            ScheduleError::NotIncreasing { axis, index } => write!(
                f,
                "axis {axis}: levels must be strictly increasing (level {index} is not above \
                 level {})",
                index - 1
            ),
            ScheduleError::Capacity { needed, capacity } => write!(
                f,
                "the grid has {needed} points; the table holds at most {capacity}"
            ),
            ScheduleError::GainCount { expected, found } => {
                write!(f, "{found} gain sets given for {expected} grid points")
            }
            ScheduleError::NonFiniteGain { point } => {
                write!(f, "grid point {point}: a gain is not finite")
            }
        }
    }
}

/// A fixed-capacity gain schedule: `AX` axes of at most `P` levels, at most `CAP` grid points,
/// each holding the [`Gains`] (K: M x NA, L: N x Z) of the design at that point.
#[derive(Clone, Debug, PartialEq)]
pub struct GainSchedule<
    T,
    const AX: usize,
    const P: usize,
    const CAP: usize,
    const M: usize,
    const NA: usize,
    const N: usize,
    const Z: usize,
> {
    axes: usize,
    names: [AxisName; AX],
    levels: [[T; P]; AX],
    counts: [usize; AX],
    points: usize,
    gains: [Gains<T, M, NA, N, Z>; CAP],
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
    /// An empty table (no axes, no points), e.g. the initial contents of a table that lives in
    /// a boxed or static home and is filled by [`Self::load`] or [`Self::load_with`]. Its
    /// [`Self::lookup`] gives zero gains: check [`Self::is_empty`] before flying it.
    pub fn empty() -> Self {
        let zero = Gains {
            k: [[T::zero(); NA]; M],
            l: [[T::zero(); Z]; N],
        };
        Self {
            axes: 0,
            names: [[0; 8]; AX],
            levels: [[T::zero(); P]; AX],
            counts: [0; AX],
            points: 0,
            gains: [zero; CAP],
        }
    }

    /// Whether the table holds no grid points (as made by [`Self::empty`], or left by a failed
    /// [`Self::load_with`]).
    pub fn is_empty(&self) -> bool {
        self.points == 0
    }

    /// A validated table: axis `a` is called `names[a]` and has the strictly increasing
    /// `levels[a]`; `gains` lists the grid points row-major (the last axis fastest).
    pub fn from_parts(
        names: &[&str],
        levels: &[&[T]],
        gains: &[Gains<T, M, NA, N, Z>],
    ) -> Result<Self, ScheduleError> {
        let mut s = Self::empty();
        s.load(names, levels, gains)?;
        Ok(s)
    }

    /// Replaces the table's contents with validated ones (all or nothing: on an error the
    /// table is unchanged).
    pub fn load(
        &mut self,
        names: &[&str],
        levels: &[&[T]],
        gains: &[Gains<T, M, NA, N, Z>],
    ) -> Result<(), ScheduleError> {
        let points = self.check_grid(names, levels)?;
        if gains.len() != points {
            return Err(ScheduleError::GainCount {
                expected: points,
                found: gains.len(),
            });
        }
        if let Some(point) = gains.iter().position(|g| !finite(g)) {
            return Err(ScheduleError::NonFiniteGain { point });
        }
        self.set_axes(names, levels, points);
        self.gains[..points].copy_from_slice(gains);
        Ok(())
    }

    /// Fills the table in place, point by point (row-major), from `gain(i)` (e.g. a decoder
    /// reading a file straight into a table too large for a second copy). The grid is checked
    /// first (an error there leaves the table unchanged); a point that is missing (`None`) or
    /// not finite then leaves the table empty ([`Self::is_empty`]), since its old contents
    /// are partly overwritten by then.
    pub fn load_with(
        &mut self,
        names: &[&str],
        levels: &[&[T]],
        mut gain: impl FnMut(usize) -> Option<Gains<T, M, NA, N, Z>>,
    ) -> Result<(), ScheduleError> {
        let points = self.check_grid(names, levels)?;
        self.points = 0;
        self.axes = 0;
        for i in 0..points {
            match gain(i) {
                Some(g) if finite(&g) => self.gains[i] = g,
                Some(_) => return Err(ScheduleError::NonFiniteGain { point: i }),
                None => {
                    return Err(ScheduleError::GainCount {
                        expected: points,
                        found: i,
                    })
                }
            }
        }
        self.set_axes(names, levels, points);
        Ok(())
    }

    fn check_grid(&self, names: &[&str], levels: &[&[T]]) -> Result<usize, ScheduleError> {
        let points = validate::<T, AX, P>(names, levels)?;
        if points > CAP {
            return Err(ScheduleError::Capacity {
                needed: points,
                capacity: CAP,
            });
        }
        Ok(points)
    }

    fn set_axes(&mut self, names: &[&str], levels: &[&[T]], points: usize) {
        self.axes = names.len();
        for (a, (name, lv)) in names.iter().zip(levels).enumerate() {
            self.names[a] = [0; 8];
            self.names[a][..name.len()].copy_from_slice(name.as_bytes());
            self.levels[a][..lv.len()].copy_from_slice(lv);
            self.counts[a] = lv.len();
        }
        self.points = points;
    }

    /// Number of axes.
    pub fn axes(&self) -> usize {
        self.axes
    }

    /// Axis `a`'s name (empty for an axis beyond [`Self::axes`]).
    pub fn name(&self, a: usize) -> &str {
        match self.names.get(a) {
            Some(n) if a < self.axes => {
                let len = n.iter().position(|&b| b == 0).unwrap_or(n.len());
                core::str::from_utf8(&n[..len]).unwrap_or("")
            }
            _ => "",
        }
    }

    /// Axis `a`'s levels (empty beyond [`Self::axes`]).
    pub fn levels(&self, a: usize) -> &[T] {
        if a < self.axes {
            &self.levels[a][..self.counts[a]]
        } else {
            &[]
        }
    }

    /// Number of grid points.
    pub fn points(&self) -> usize {
        self.points
    }

    /// The stored gains at grid point `i` (row-major), if any.
    pub fn at(&self, i: usize) -> Option<&Gains<T, M, NA, N, Z>> {
        self.gains[..self.points].get(i)
    }

    /// The gains at `params` (one coordinate per axis, in axis order; entries beyond
    /// [`Self::axes`] are ignored) by multilinear interpolation over the enclosing cell's
    /// `2^axes` corners. A coordinate off its axis is clamped to the edge and flagged; no
    /// allocation, no failure. Exact for functions that are multilinear in the coordinates.
    pub fn lookup(&self, params: &[T; AX]) -> (Gains<T, M, NA, N, Z>, LookupFlags<AX>) {
        let levels: [&[T]; AX] = core::array::from_fn(|a| &self.levels[a][..self.counts[a].min(P)]);
        interpolate(&levels[..self.axes], &self.gains[..self.points], params)
    }
}

/// A validated grid over borrowed arrays: the same lookup as [`GainSchedule::lookup`] without
/// a capacity (for ground code holding the grid in its own storage).
#[derive(Clone, Copy, Debug)]
pub struct GridRef<'a, T, const M: usize, const NA: usize, const N: usize, const Z: usize> {
    levels: [&'a [T]; MAX_AXES],
    axes: usize,
    gains: &'a [Gains<T, M, NA, N, Z>],
}

impl<'a, T: Real, const M: usize, const NA: usize, const N: usize, const Z: usize>
    GridRef<'a, T, M, NA, N, Z>
{
    /// Checks the grid (as [`GainSchedule::load`], with at most [`MAX_AXES`] axes of any
    /// length) and borrows it.
    pub fn new(
        levels: &[&'a [T]],
        gains: &'a [Gains<T, M, NA, N, Z>],
    ) -> Result<Self, ScheduleError> {
        let names = ["x"; MAX_AXES];
        let points =
            validate::<T, MAX_AXES, { usize::MAX }>(&names[..levels.len().min(MAX_AXES)], levels)?;
        if gains.len() != points {
            return Err(ScheduleError::GainCount {
                expected: points,
                found: gains.len(),
            });
        }
        let mut lv: [&[T]; MAX_AXES] = [&[]; MAX_AXES];
        lv[..levels.len()].copy_from_slice(levels);
        Ok(Self {
            levels: lv,
            axes: levels.len(),
            gains,
        })
    }

    /// As [`GainSchedule::lookup`].
    pub fn lookup<const AX: usize>(
        &self,
        params: &[T; AX],
    ) -> (Gains<T, M, NA, N, Z>, LookupFlags<AX>) {
        interpolate(&self.levels[..self.axes.min(AX)], self.gains, params)
    }
}

/// Multilinear interpolation on validated levels (each at least 2, strictly increasing) and
/// gains (row-major, the last axis fastest); a missing gain set reads as zero (cannot happen
/// after validation; no panic either way).
fn finite<T: Real, const M: usize, const NA: usize, const N: usize, const Z: usize>(
    g: &Gains<T, M, NA, N, Z>,
) -> bool {
    g.k.iter()
        .flatten()
        .chain(g.l.iter().flatten())
        .all(|v| v.is_finite())
}

fn interpolate<
    T: Real,
    const AX: usize,
    const M: usize,
    const NA: usize,
    const N: usize,
    const Z: usize,
>(
    levels: &[&[T]],
    gains: &[Gains<T, M, NA, N, Z>],
    params: &[T; AX],
) -> (Gains<T, M, NA, N, Z>, LookupFlags<AX>) {
    let mut flags = LookupFlags {
        clamped: [Clamp::Inside; AX],
        cell: [0; AX],
    };
    let axes = levels.len().min(AX);
    let mut frac = [T::zero(); AX];
    for a in 0..axes {
        let (cell, t, clamp) = locate(levels[a], params[a]);
        flags.cell[a] = cell;
        flags.clamped[a] = clamp;
        frac[a] = t;
    }
    let mut out = Gains {
        k: [[T::zero(); NA]; M],
        l: [[T::zero(); Z]; N],
    };
    for corner in 0..(1usize << axes) {
        let mut w = T::one();
        let mut index = 0usize;
        for a in 0..axes {
            let up = (corner >> a) & 1 == 1;
            w = w * if up { frac[a] } else { T::one() - frac[a] };
            index = index * levels[a].len() + flags.cell[a] + usize::from(up);
        }
        let Some(g) = gains.get(index) else { continue };
        if w == T::zero() {
            continue;
        }
        for (o, v) in out.k.iter_mut().flatten().zip(g.k.iter().flatten()) {
            *o = *o + w * *v;
        }
        for (o, v) in out.l.iter_mut().flatten().zip(g.l.iter().flatten()) {
            *o = *o + w * *v;
        }
    }
    (out, flags)
}

/// Checks the axes and returns the number of grid points.
fn validate<T: Real, const AX: usize, const P: usize>(
    names: &[&str],
    levels: &[&[T]],
) -> Result<usize, ScheduleError> {
    if names.is_empty() || names.len() > AX || names.len() != levels.len() {
        return Err(ScheduleError::Axes {
            found: names.len().max(levels.len()),
            max: AX,
        });
    }
    let mut points = 1usize;
    for (axis, (name, lv)) in names.iter().zip(levels).enumerate() {
        let ok = !name.is_empty()
            && name.len() <= 8
            && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
        if !ok {
            return Err(ScheduleError::Name { axis });
        }
        if lv.len() < 2 || lv.len() > P {
            return Err(ScheduleError::Points {
                axis,
                found: lv.len(),
                max: P,
            });
        }
        if let Some(index) = lv.iter().position(|v| !v.is_finite()) {
            return Err(ScheduleError::NonFiniteLevel { axis, index });
        }
        if let Some(index) = (1..lv.len()).find(|&i| lv[i] <= lv[i - 1]) {
            return Err(ScheduleError::NotIncreasing { axis, index });
        }
        points = points.saturating_mul(lv.len());
    }
    Ok(points)
}

/// The cell (lower index), the fraction in it and the clamp of `p` on `levels` (at least 2,
/// strictly increasing).
fn locate<T: Real>(levels: &[T], p: T) -> (usize, T, Clamp) {
    if levels.len() < 2 {
        return (0, T::zero(), Clamp::NotFinite);
    }
    let last = levels.len() - 1;
    if p.is_nan() {
        return (0, T::zero(), Clamp::NotFinite);
    }
    if p < levels[0] {
        return (0, T::zero(), Clamp::Below);
    }
    if p > levels[last] {
        return (last - 1, T::one(), Clamp::Above);
    }
    // The largest i <= last - 1 with levels[i] <= p (binary search).
    let (mut lo, mut hi) = (0usize, last);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if levels[mid] <= p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = (p - levels[lo]) / (levels[lo + 1] - levels[lo]);
    (lo, t, Clamp::Inside)
}
