"""Input delay for identification (issue #12, item 7): the log's inputs delayed by whole fine
steps Dt, and the delay chosen over a grid by the filter's one-step prediction error.

A row's input is the command at that time, held until the next row (zero-order hold); a
delay of d steps means the vehicle responds at t to the command of t - d Dt, so the delayed log
has u'(t_k) = u(t_(k-d)) (the first d rows repeat the first command).
"""

from __future__ import annotations

import os
from typing import Any, Mapping

import numpy as np

from . import data as data_files
from .errors import UfssError

#: Largest delay tried by :func:`estimate_delay` by default, in fine steps.
MAX_DELAY_STEPS = 10


def _frame(log: Any) -> Any:
    import pandas as pd

    if isinstance(log, (str, os.PathLike)):
        path = data_files.resolve("logs", log)
        try:
            return pd.read_csv(path)
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise UfssError(f"{path}: cannot read the log: {exc}") from None
    return pd.DataFrame(log)


def _input_columns(df: Any, inputs: list[str]) -> list[str]:
    return [c for c in df.columns if any(str(c).startswith(f"{u}_") for u in inputs)]


def delayed(log: Any, model: Any, steps: int) -> Any:
    """The log with every model input delayed by ``steps`` rows.

    Parameters
    ----------
    log
        CSV path, shipped log name, DataFrame or mapping of columns.
    model
        Model file or shipped name (for its input names).
    steps
        Delay in rows (fine steps; rows must be every Dt).

    Returns
    -------
    pandas.DataFrame
        The delayed log.
    """
    from .identify import _read_model, model_path

    df = _frame(log).copy()
    m = _read_model(model_path(model))
    cols = _input_columns(df, list(m["inputs"]))
    if not cols:
        raise UfssError(f"no input column of the model ({', '.join(m['inputs'])}_<unit>) in the log")
    if steps > 0:
        for c in cols:
            v = df[c].to_numpy(dtype=float)
            df[c] = np.concatenate([np.full(steps, v[0]), v[:-steps]])
    return df


def estimate_delay(log: Any, model: Any, max_steps: int = MAX_DELAY_STEPS,
                   options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Choose the input delay d in 0..max_steps fine steps by the identifier's one-step
    prediction error: for each d the log is identified with its inputs delayed by d and the
    mean squared normalized innovation (over all outputs and rows, rejected ones included) is
    the criterion; the smallest wins (the prediction-error choice, Ljung 1999 sec. 7.2, rather
    than the input-output cross-correlation, which closed-loop data bias).

    Parameters
    ----------
    log
        CSV path, shipped log name, DataFrame or mapping of columns.
    model
        Model file or shipped name.
    max_steps
        Largest delay tried (steps of the model's Dt).
    options
        Passed to :func:`ufss.identify.identify`.

    Returns
    -------
    dict
        ``steps`` and ``delay_s`` chosen, ``criterion`` per delay tried (list), ``dt_s``.
    """
    from .identify import _read_model, identify, model_path

    m = _read_model(model_path(model))
    dt = float(m["dt_s"])
    df = _frame(log)
    tcol = "t_s" if "t_s" in df.columns else "time_s"
    t = df[tcol].to_numpy(dtype=float) if tcol in df.columns else np.array([])
    if len(t) < 2 or not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-9):
        raise UfssError(f"delay estimation needs one row every Dt = {dt:g} s (the model's fine "
                        f"step); resample the log first")
    if not 0 <= max_steps < len(t) // 4:
        raise UfssError(f"max delay {max_steps} steps: must be 0 to {len(t) // 4 - 1}")
    crit = []
    for d in range(max_steps + 1):
        res = identify(delayed(df, model, d), model, **dict(options or {}))
        e = np.concatenate([np.asarray(v, float) for v in res.raw["innovations"]])
        e = e[np.isfinite(e)]
        crit.append(float(np.mean(e * e)) if len(e) else float("inf"))
    best = int(np.argmin(crit))
    return {"steps": best, "delay_s": best * dt, "dt_s": dt, "criterion": crit}
