"""The adaptive-control study's metrics (issue #10, item 14; docs/adapt-study.md): what one
flown mission scores, computed from its telemetry the same way for every controller.

Every function takes time series in SI (s, m, rad; one sample per CCS cycle, a row's input
being the command at that time, held until the next row: zero-order hold) and a judged window
``[t0, t1)``. They are pure functions of their arrays, so each is unit-tested on crafted
signals whose answers are known (``python/tests/test_adapt_study.py``).

- :func:`rms`: root mean square of an error over the window (NaN samples left out).
- :func:`steps` and :func:`step_response`: the command's steps inside the window, and per step
  the overshoot (percent of the step, beyond the new command in the step's direction) and the
  settling time (from the step until the response stays inside a band of
  :data:`SETTLING_BAND` of the step about the new command, up to the next step; ``None`` when
  it never does).
- :func:`rate_rms` and :func:`held_time`: fin activity (RMS fin rate from first differences)
  and time spent with a flag set (e.g. a fin saturated).
- :func:`bryson_limits` and :func:`lq_cost`: the controller file's Bryson limits (``[limits]
  <state or input>_max_<unit>``) and the mean quadratic cost ``sum_i (x_i / x_i,max)^2`` per
  sample over the window.
- :func:`convergence`: when parameter estimates converge to the truth (first time after which
  every relative error stays inside a band) and the relative error at the window's end.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Mapping, NamedTuple, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import UfssError
from .units import UNITS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SETTLING_BAND", "CONVERGENCE_BAND", "Step", "StepResponse", "window", "rms",
           "steps", "step_response", "step_summary", "rate_rms", "held_time",
           "bryson_limits", "lq_cost", "convergence", "relative_change", "wrap"]

#: Settling band: the response has settled when it stays within 2 % of the step size of the
#: new command.
SETTLING_BAND = 0.02
#: Convergence band of the parameter estimates: within 10 % of the truth's magnitude.
CONVERGENCE_BAND = 0.10


class Step(NamedTuple):
    """One step of a command inside the judged window.

    Attributes
    ----------
    start
        The sample at which the new command first holds.
    end
        One past the last sample before the next step (or the window's end).
    before, after
        The command before and after the step.
    """

    start: int
    end: int
    before: float
    after: float


class StepResponse(NamedTuple):
    """The response to one :class:`Step`.

    Attributes
    ----------
    overshoot_percent
        Largest excursion beyond the new command in the step's direction, percent of the step
        size (0 when the response never passes the command).
    settling_s
        Time from the step until the response stays inside the band, or ``None`` when it is
        still outside at the step's end.
    """

    overshoot_percent: float
    settling_s: float | None


def wrap(a: ArrayLike) -> NDArray[np.float64]:
    """Angles wrapped to ``[-pi, pi)`` (heading errors)."""
    x = np.asarray(a, dtype=float)
    return (x + math.pi) % (2.0 * math.pi) - math.pi


def window(t: ArrayLike, t0: float, t1: float) -> NDArray[np.bool_]:
    """The samples with ``t0 <= t < t1`` (half open: a command changing at ``t1`` starts
    the next window, not a step of this one)."""
    tt = np.asarray(t, dtype=float)
    return (tt >= t0) & (tt < t1)


def rms(err: ArrayLike, mask: ArrayLike | None = None) -> float:
    """Root mean square of ``err`` over ``mask`` (all samples when ``None``), non-finite
    samples left out; NaN when nothing is left."""
    e = np.asarray(err, dtype=float)
    if mask is not None:
        e = e[np.asarray(mask, dtype=bool)]
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e * e))) if e.size else math.nan


def steps(cmd: ArrayLike, mask: ArrayLike, least: float = 0.0) -> list[Step]:
    """The steps of a piecewise-constant command that happen inside ``mask`` (a contiguous
    window): every change larger than ``least`` in magnitude.

    Parameters
    ----------
    cmd
        The command, one sample per cycle.
    mask
        The judged window (:func:`window`).
    least
        Changes up to this size are not steps (e.g. float noise of a held command).

    Returns
    -------
    list of Step
        In time order; each ends where the next begins or at the window's end.
    """
    c = np.asarray(cmd, dtype=float)
    m = np.asarray(mask, dtype=bool)
    idx = np.flatnonzero(m)
    if idx.size < 2:
        return []
    lo, hi = int(idx[0]), int(idx[-1]) + 1
    change = [i for i in range(max(lo, 1), hi)
              if np.isfinite(c[i]) and np.isfinite(c[i - 1]) and abs(c[i] - c[i - 1]) > least]
    out = []
    for k, i in enumerate(change):
        end = change[k + 1] if k + 1 < len(change) else hi
        out.append(Step(i, end, float(c[i - 1]), float(c[i])))
    return out


def step_response(t: ArrayLike, y: ArrayLike, step: Step,
                  band: float = SETTLING_BAND) -> StepResponse:
    """Overshoot and settling time of ``y`` after one step (see :class:`StepResponse`).

    Parameters
    ----------
    t, y
        Time (s) and the response (same unit as the command; an angle's error should be
        wrapped by the caller, see :func:`wrap`).
    step
        From :func:`steps`.
    band
        Settling band, a fraction of the step size.
    """
    tt = np.asarray(t, dtype=float)
    seg = np.asarray(y, dtype=float)[step.start:step.end]
    size = step.after - step.before
    if size == 0.0 or seg.size == 0:
        return StepResponse(0.0, 0.0)
    beyond = (seg - step.after) * math.copysign(1.0, size)
    finite = np.isfinite(beyond)
    over = float(np.max(beyond[finite])) if finite.any() else math.nan
    overshoot = max(0.0, 100.0 * over / abs(size)) if math.isfinite(over) else math.nan
    inside = np.abs(seg - step.after) <= band * abs(size)
    outside = np.flatnonzero(~inside)
    if outside.size == 0:
        return StepResponse(overshoot, 0.0)
    last = int(outside[-1])
    if last == seg.size - 1:
        return StepResponse(overshoot, None)
    # Settled from the first sample of the final stay inside the band, timed from the first
    # sample holding the new command.
    return StepResponse(overshoot, float(tt[step.start + last + 1] - tt[step.start]))


def step_summary(t: ArrayLike, y: ArrayLike, cmd: ArrayLike, mask: ArrayLike,
                 least: float = 0.0, band: float = SETTLING_BAND
                 ) -> tuple[float, float | None, int]:
    """Worst overshoot (percent) and worst settling time (s; ``None`` when a step never
    settles) over the command's steps in the window, and the number of steps (NaN overshoot
    and 0 s settling when there is none)."""
    ss = steps(cmd, mask, least)
    if not ss:
        return math.nan, math.nan, 0
    rs = [step_response(t, y, s, band) for s in ss]
    settle = [r.settling_s for r in rs]
    worst = None if any(s is None for s in settle) else max(s for s in settle if s is not None)
    return max(r.overshoot_percent for r in rs), worst, len(ss)


def rate_rms(t: ArrayLike, x: ArrayLike, mask: ArrayLike) -> float:
    """RMS rate of ``x`` (first differences over the sample time) over the window: fin
    activity."""
    tt, xx = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    m = np.asarray(mask, dtype=bool)
    rate = np.diff(xx) / np.diff(tt)
    return rms(rate, m[1:] & m[:-1])


def held_time(t: ArrayLike, flag: ArrayLike, mask: ArrayLike) -> float:
    """Time (s) the flag is set inside the window, each sample holding until the next
    (zero-order hold)."""
    tt = np.asarray(t, dtype=float)
    f = np.asarray(flag, dtype=float)
    m = np.asarray(mask, dtype=bool)
    if tt.size < 2:
        return 0.0
    dt = np.append(np.diff(tt), np.diff(tt)[-1])
    on = m & np.isfinite(f) & (f != 0.0)
    return float(np.sum(dt[on]))


def _unit(suffix: str) -> tuple[str, float]:
    """The dimension and SI factor of a unit written in a key (``deg``, ``ft``, ``deg_s``)."""
    unit = suffix.replace("_", "/")
    for dim, units in UNITS.items():
        if unit in units:
            return dim, units[unit]
    raise KeyError(suffix)


def bryson_limits(controller: str | Path) -> dict[str, float]:
    """The Bryson limits of a controller file (``[limits] <name>_max_<unit> = value``), in SI
    by name (``{"elevator": 0.436, "pitch": 0.175, "depth": 7.62}``); a controller file or
    a shipped controller name.

    Raises
    ------
    UfssError
        The file cannot be read, or a key is not ``<name>_max_<unit>`` with a known unit and
        a positive value.
    """
    from . import data

    p = data.resolve("controllers", controller)
    try:
        doc = tomllib.loads(p.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UfssError(f"{p}: cannot read the controller file: {exc}") from None
    limits = doc.get("limits")
    if not isinstance(limits, dict) or not limits:
        raise UfssError(f"{p}: [limits]: missing; the study weighs the LQ cost by them")
    out: dict[str, float] = {}
    for key, value in limits.items():
        name, sep, suffix = key.partition("_max_")
        try:
            _, k = _unit(suffix)
        except KeyError:
            k = math.nan
        if (not sep or not name or math.isnan(k) or isinstance(value, bool)
                or not isinstance(value, (int, float)) or not value > 0):
            raise UfssError(f"{p}: [limits] {key}: not <name>_max_<unit> = a positive number")
        out[name] = float(value) * k
    return out


def lq_cost(signals: Mapping[str, ArrayLike], limits: Mapping[str, float],
            mask: ArrayLike) -> float:
    """Mean over the window of ``sum_i (x_i / limit_i)^2``, Bryson's weights (``Q = diag(1 /
    max^2)``, ``R`` likewise): one value per sample, non-finite samples left out.

    Parameters
    ----------
    signals
        By the limits' names: the deviations weighed (SI), e.g. ``{"depth": depth error,
        "pitch": pitch minus trim, "elevator": elevator minus trim}``. A limit without a
        signal is refused.
    limits
        :func:`bryson_limits`.
    mask
        The judged window.
    """
    m = np.asarray(mask, dtype=bool)
    total = np.zeros(int(m.sum()))
    for name, lim in limits.items():
        if name not in signals:
            raise UfssError(f"LQ cost: no signal for the limit {name!r}; given: "
                            f"{', '.join(signals)}")
        total = total + (np.asarray(signals[name], dtype=float)[m] / lim) ** 2
    total = total[np.isfinite(total)]
    return float(np.mean(total)) if total.size else math.nan


def convergence(t: ArrayLike, estimates: Mapping[str, ArrayLike],
                truth: Mapping[str, float], mask: ArrayLike,
                band: float = CONVERGENCE_BAND) -> tuple[float | None, float]:
    """When the estimates converge to the truth, and how far off they end.

    Parameters
    ----------
    t
        Time (s).
    estimates
        Parameter name -> its estimate per sample.
    truth
        Parameter name -> the truth linearization's value (non-zero).
    mask
        The judged window: the final error is taken at its last sample.
    band
        Converged while every ``|estimate - truth| / |truth|`` is at most ``band``.

    Returns
    -------
    tuple
        The first time from which every relative error stays inside the band to the end of
        the run (``None``: not converged at the end), and the largest relative error at the
        window's last sample (NaN when a parameter has no estimate there).
    """
    tt = np.asarray(t, dtype=float)
    idx = np.flatnonzero(np.asarray(mask, dtype=bool))
    if not estimates or idx.size == 0:
        return None, math.nan
    rel = np.vstack([np.abs(np.asarray(estimates[n], dtype=float) - truth[n]) / abs(truth[n])
                     for n in estimates])
    last = int(idx[-1])
    final = float(np.max(rel[:, last])) if np.all(np.isfinite(rel[:, last])) else math.nan
    ok = np.all(np.isfinite(rel) & (rel <= band), axis=0)[: last + 1]
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        return float(tt[0]), final
    if int(bad[-1]) == last:
        return None, final
    return float(tt[int(bad[-1]) + 1]), final


def relative_change(nominal: Mapping[str, float], truth: Mapping[str, float],
                    names: Sequence[str]) -> float:
    """How much a model is off: the largest ``|truth - nominal| / |nominal|`` over ``names``."""
    return max(abs(truth[n] - nominal[n]) / abs(nominal[n]) for n in names)
