"""Input delay for identification (issue #12, item 7): the inputs of a log on the model's grid
delayed by a whole or fractional number of fine steps Dt, and the delay chosen by the filter's
one-step prediction error.

A row's input is the command at that time, held until the next row (zero-order hold). A delay
tau = (m + f) Dt (m whole steps, 0 <= f < 1) means the vehicle responds at t to the command of
t - tau. Over the step [t_k, t_k + Dt) the delayed held input is then u_(k-m-1) for the first
f Dt and u_(k-m) for the rest: the zero-order-hold input splits over two samples (the modified
z-transform of a fractional delay, Franklin, Powell & Workman 1998, sec. 4.3.4). The
identifier holds one input over each step, so the split is replaced by its time average,

    u'_k = (1 - f) u_(k-m) + f u_(k-m-1),

which gives the state the same input integral over the step (exact for the integrating states,
an error of order f (1 - f) Dt^2 in the others; keep Dt short against the model's time
constants). Within each segment the first rows repeat the segment's first command.
"""

from __future__ import annotations

import math
import os
from typing import Any, Mapping

import numpy as np

from . import data as data_files
from .errors import UfssError

#: Largest delay tried by :func:`estimate_delay` by default, in fine steps.
MAX_DELAY_STEPS = 10
#: Resolution of the fractional refinement of :func:`estimate_delay`, in fine steps.
FRACTION_STEP = 0.1


def frame(log: Any) -> Any:
    """A strict-reader log (CSV path, shipped name, DataFrame or mapping) as a DataFrame.

    Parameters
    ----------
    log
        The log.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    if isinstance(log, (str, os.PathLike)):
        path = data_files.resolve("logs", log)
        try:
            return pd.read_csv(path)
        except (OSError, ValueError, UnicodeDecodeError, pd.errors.ParserError) as exc:
            raise UfssError(f"{path}: cannot read the log: {exc}") from None
    try:
        return pd.DataFrame(log)
    except (ValueError, TypeError) as exc:
        raise UfssError(f"<data>: not a table of columns: {exc}") from None


def input_columns(columns: Any, inputs: list[str]) -> list[str]:
    """The columns ``<input>_<unit>`` of the model's inputs."""
    return [str(c) for c in columns if any(str(c).startswith(f"{u}_") for u in inputs)]


def on_grid_columns(log: Any, dt: float) -> dict[str, np.ndarray]:
    """A strict-reader log as columns, checked to have one row every Dt within each segment
    (a delay is counted in rows).

    Parameters
    ----------
    log
        CSV path, shipped log name, DataFrame or mapping of columns.
    dt
        The model's fine step (s).

    Returns
    -------
    dict
        Column name -> values (non-numeric columns dropped).
    """
    df = frame(log)
    tcol = "t_s" if "t_s" in df.columns else "time_s"
    if tcol not in df.columns:
        raise UfssError("delay: the log has no t_s or time_s column")
    t = df[tcol].to_numpy(dtype=float)
    seg = (df["segment"].to_numpy(dtype=float) if "segment" in df.columns
           else np.zeros(len(t)))
    same = np.diff(seg) == 0
    if len(t) < 2 or not np.allclose(np.diff(t)[same], dt, rtol=1e-6, atol=1e-9):
        raise UfssError(f"delay: needs one row every Dt = {dt:g} s (the model's fine step) "
                        f"within each segment; give an import option (e.g. --resample) to "
                        f"resample the log onto the grid first")
    out: dict[str, np.ndarray] = {}
    for c in df.columns:
        try:
            out[str(c)] = df[c].to_numpy(dtype=float)
        except (TypeError, ValueError):
            continue
    return out


def delay_columns(columns: Mapping[str, Any], inputs: list[str], steps: float) -> dict[str, Any]:
    """The grid columns with every model input delayed by ``steps`` fine steps (whole or
    fractional; see the module docstring), segment by segment (column ``segment`` if
    present).

    Parameters
    ----------
    columns
        ``t_s``, optional ``segment`` and ``<signal>_<unit>`` columns, one row every Dt.
    inputs
        The model's input names.
    steps
        Delay in fine steps, >= 0.

    Returns
    -------
    dict
        A copy with the input columns delayed.
    """
    if not (math.isfinite(steps) and steps >= 0):
        raise UfssError(f"delay: {steps} steps: must be finite and >= 0")
    cols = input_columns(columns, inputs)
    if not cols:
        raise UfssError(f"delay: no input column of the model ({', '.join(inputs)}_<unit>)")
    out = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    n = len(out[cols[0]])
    seg = out.get("segment", np.zeros(n))
    starts = np.concatenate([[0], np.nonzero(np.diff(seg) != 0)[0] + 1])
    first = np.repeat(starts, np.diff(np.concatenate([starts, [n]])))
    k = np.arange(n)
    m = int(math.floor(steps + 1e-9))
    f = max(0.0, steps - m)
    i0 = np.maximum(k - m, first)
    i1 = np.maximum(k - m - 1, first)
    for c in cols:
        u = out[c]
        out[c] = (1.0 - f) * u[i0] + f * u[i1] if f > 0 else u[i0]
    return out


def _criterion(columns: Mapping[str, Any], inputs: list[str], steps: float, model: Any,
               options: Mapping[str, Any]) -> float:
    from .identify import identify

    res = identify(delay_columns(columns, inputs, steps), model, uncertainty="filter",
                   rate_check="off",
                   **dict(options))
    e = np.concatenate([np.asarray(v, float) for v in res.raw["innovations"]])
    e = e[np.isfinite(e)]
    return float(np.mean(e * e)) if len(e) else float("inf")


def estimate_delay(columns: Mapping[str, Any], model: Any, max_steps: int = MAX_DELAY_STEPS,
                   options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Choose the input delay by the identifier's one-step prediction error.

    For each whole d in 0..max_steps fine steps the log is identified with its inputs
    delayed by d, and the mean squared normalized innovation (all outputs and rows of the
    identification part, rejected ones included) is the criterion (the prediction-error
    choice, Ljung 1999 sec. 7.2, rather than the input-output cross-correlation, which
    closed-loop data bias). The best whole d is then refined over fractional delays
    d - 1 + j :data:`FRACTION_STEP` (j = 1..19, clipped at 0), where the model allows it,
    i.e. always: the fractional delay is the time-averaged split of :func:`delay_columns`.

    Parameters
    ----------
    columns
        Grid columns (``t_s``, optional ``segment``, ``<signal>_<unit>``), one row every Dt.
    model
        Model file or shipped name.
    max_steps
        Largest whole delay tried (steps of the model's Dt).
    options
        Passed to :func:`ufss.identify.identify`.

    Returns
    -------
    dict
        ``steps`` (float) and ``delay_s`` chosen, ``dt_s``, ``criterion`` per whole delay
        tried (list) and ``fractional`` (``[[steps, criterion], ...]`` of the refinement).
    """
    from .identify import _read_model, model_path

    m = _read_model(model_path(model))
    dt = float(m["dt_s"])
    inputs = list(m["inputs"])
    n = len(np.asarray(next(iter(columns.values()))))
    if not 0 <= max_steps < n // 4:
        raise UfssError(f"delay: max delay {max_steps} steps: must be 0 to {n // 4 - 1} for "
                        f"a log of {n} rows")
    opts = dict(options or {})
    crit = [_criterion(columns, inputs, float(d), model, opts) for d in range(max_steps + 1)]
    best = int(np.argmin(crit))
    frac: list[list[float]] = [[float(best), crit[best]]]
    for j in range(1, int(round(2 / FRACTION_STEP))):
        d = round(best - 1 + j * FRACTION_STEP, 6)
        if d < 0 or d > max_steps or abs(d - best) < 1e-9:
            continue
        frac.append([d, _criterion(columns, inputs, d, model, opts)])
    frac.sort()
    steps, _ = min(frac, key=lambda p: p[1])
    return {"steps": float(steps), "delay_s": float(steps) * dt, "dt_s": dt,
            "criterion": crit, "fractional": frac}
