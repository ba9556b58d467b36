"""Parameter identification from logged data: the seed paper's batch-sequential U-D EKF.

The numerics run in Rust (``ufss._core.ident_*``, GIL released); this module converts inputs,
wraps the result and draws figures. See ``docs/identifier.md`` for the algorithm, the model
file and the accepted CSV column names.

Examples
--------
>>> import ufss
>>> res = ufss.identify("example", "ufss_depth")      # the shipped example log  # doctest: +SKIP
>>> res.estimate["A12"], res.sigma["A12"]                                      # doctest: +SKIP
>>> from ufss.identify import TELEMETRY_COLUMNS     # the telemetry of ufss run / ufss demo
>>> ufss.identify("out/demo/telemetry.csv", "ufss_depth",                       # doctest: +SKIP
...               columns=TELEMETRY_COLUMNS, trim="mean")
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from . import _core
from . import data as data_files
from .errors import UfssError
from .ident_diagnostics import analyse, sandwich

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = [
    "IMPORT_OPTIONS", "RATE_CHECK", "TELEMETRY_COLUMNS", "IdentificationResult", "half_rate_columns",
    "identify", "model_path", "rate_term", "simulate_log",
]

#: Options :func:`identify` passes to the Rust runner, with their allowed values.
OPTIONS: dict[str, str] = {
    "scheme": "'batch' (the paper's batch-sequential filter) or 'per_measurement' (normal EKF)",
    "covariance": "'ud' (U-D factors), 'conventional' or 'joseph'",
    "dtype": "'f64' or 'f32' (word length)",
    "gate_sigma": "residual gate in sigmas (float) or None for no gate; default from the model",
    "holdout": "fraction of rows at the end held out for the fit test, in [0, 0.95); 0.2",
    "horizon_s": "prediction horizon of the k-step-ahead fit, s; 10",
    "trim": "'none' or 'mean' (subtract each signal's mean over the identification part)",
    "fixed": "True: identify nothing, evaluate the model with its parameters at their initial "
             "values (ufss validate)",
}

#: ``uncertainty=`` of :func:`identify`: which parameter sigma is reported first.
UNCERTAINTY = ("robust", "filter")


#: The column map (:func:`identify`, ``columns``) for the telemetry of ``ufss run`` and
#: ``ufss demo`` with the depth/pitch models: the model's elevator input is the autopilot's
#: elevator command (held between rows), and pitch rate is not in the telemetry.
TELEMETRY_COLUMNS: dict[str, str | None] = {
    "elevator_deg": "elevator_cmd_deg",
    "pitch_rate_dps": None,
}


def model_path(model: str | os.PathLike[str]) -> Path:
    """Resolve a model argument: a path to a TOML file, or a shipped model name.

    Parameters
    ----------
    model
        ``"path/to/model.toml"``, or a shipped name such as ``"ufss_depth"``
        (:func:`ufss.data.names` ``("models")``).

    Returns
    -------
    pathlib.Path
        The model file.

    Raises
    ------
    UfssError
        If it is neither an existing file nor a shipped name (the message lists the names).
    """
    return data_files.resolve("models", model)


def _call(fn: Any, *args: Any, **kwargs: Any) -> Any:
    try:
        return fn(*args, **kwargs)
    except _core.IdentInputError as exc:
        raise UfssError(str(exc)) from None


@dataclass
class IdentificationResult:
    """What :func:`identify` returns.

    Attributes
    ----------
    names
        Parameter names (the paper's 1-based entries, e.g. ``"A12"``).
    estimate
        Final estimate per parameter.
    sigma
        Standard deviation per parameter as reported: sqrt(sigma_base^2 + sigma_rate^2),
        the statistical sigma with the rate check's model-error term (when it ran).
    sigma_base
        The statistical sigma: the model-error-robust (sandwich) sigma when
        ``uncertainty="robust"`` (the default; see :func:`ufss.ident_diagnostics.sandwich`),
        else the filter's.
    sigma_rate
        The rate check's term per parameter (:func:`rate_term`); empty when it did not run.
    sigma_filter
        The filter's own final sigma (sqrt of the diagonal of its covariance, eq. (7)),
        which assumes the model and its noise statistics are right.
    covariance
        Parameter covariance (np x np) as reported (robust or the filter's, scaled to
        ``sigma`` when the rate check added its term; correlations kept).
    covariance_filter
        The filter's own final parameter covariance.
    uncertainty
        ``"robust"`` or ``"filter"``: which one ``sigma`` and ``covariance`` are.
    rejected
        Scalar measurements rejected by the residual test (seed paper Fig. 8).
    rejected_by_output
        Rejections per output.
    fit
        Fit % = 100 (1 - NRMSE) per output: ``fit["prediction"]["used"|"holdout"][output]``
        (k-step-ahead, ``fit["horizon_s"]``) and ``fit["simulation"][...]`` (open loop).
    diagnostics
        :func:`ufss.ident_diagnostics.analyse`: residual whiteness and cross-correlation per
        output, poles, ``warnings``, ``status``, ``robust`` (the robust sigma's
        details) and ``consistency`` (segments identified alone).
    raw
        The dict returned by the native module (history arrays and all).
    log
        The :class:`ufss.logs.Log` identified from, when the data went through
        :func:`ufss.logs.load` (``None`` for data read as given).
    delay
        The input delay used (``steps``, ``delay_s``, ``dt_s``; for ``"auto"`` also the
        criteria), or None.
    """

    names: list[str]
    estimate: dict[str, float]
    sigma: dict[str, float]
    covariance: np.ndarray
    rejected: int
    rejected_by_output: dict[str, int]
    fit: dict[str, Any]
    raw: dict[str, Any] = field(repr=False)
    sigma_filter: dict[str, float] = field(default_factory=dict)
    covariance_filter: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    uncertainty: str = "filter"
    sigma_base: dict[str, float] = field(default_factory=dict)
    sigma_rate: dict[str, float] = field(default_factory=dict)
    log: Any = field(default=None, repr=False)
    delay: dict[str, Any] | None = field(default=None, repr=False)
    diagnostics: dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def _from_raw(cls, raw: dict[str, Any],
                  robust: Mapping[str, Any] | None = None) -> "IdentificationResult":
        names = list(raw["names"])
        outputs = list(raw["outputs"])
        fr = raw["fit"]
        fit = {
            "horizon_s": fr["horizon_s"],
            "prediction": {
                "used": dict(zip(outputs, fr["prediction_used"])),
                "holdout": dict(zip(outputs, fr["prediction_holdout"])),
            },
            "simulation": {
                "used": dict(zip(outputs, fr["simulation_used"])),
                "holdout": dict(zip(outputs, fr["simulation_holdout"])),
            },
        }
        sigma_filter = {n: float(v) for n, v in zip(names, raw["sigma"])}
        cov_filter = np.asarray(raw["covariance"])
        return cls(
            names=names,
            estimate={n: float(v) for n, v in zip(names, raw["estimate"])},
            sigma=dict(robust["sigma"]) if robust else dict(sigma_filter),
            sigma_base=dict(robust["sigma"]) if robust else dict(sigma_filter),
            covariance=np.asarray(robust["covariance"]) if robust else cov_filter,
            sigma_filter=sigma_filter,
            covariance_filter=cov_filter,
            uncertainty="robust" if robust else "filter",
            rejected=int(raw["rejected"]),
            rejected_by_output=dict(zip(outputs, (int(v) for v in raw["rejected_by_output"]))),
            fit=fit,
            raw=raw,
        )

    def _add_rate_term(self, term: Mapping[str, float]) -> None:
        """Add the rate check's term to the reported sigma and covariance (in quadrature;
        the covariance scaled per parameter, its correlations kept)."""
        self.sigma_rate = {n: float(term[n]) for n in self.names}
        total = {n: math.hypot(self.sigma_base[n], self.sigma_rate[n]) for n in self.names}
        scale = np.array([total[n] / self.sigma_base[n] if self.sigma_base[n] > 0 else 1.0
                          for n in self.names])
        self.covariance = np.asarray(self.covariance, float) * np.outer(scale, scale)
        self.sigma = total

    @property
    def history(self) -> "pd.DataFrame":
        """Parameter estimates and sigmas after each log row (index ``t_s``)."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {}
        for i, n in enumerate(self.names):
            cols[n] = self.raw["history_estimate"][i]
            cols[f"{n}_sigma"] = self.raw["history_sigma"][i]
        return pd.DataFrame(cols, index=pd.Index(self.raw["history_t"], name="t_s"))

    def to_json(self) -> dict[str, Any]:
        """The ``estimate.json`` document.

        Returns
        -------
        dict
            ``{"parameters": {name: {"estimate", "sigma"}}, "rejected", "fit", ...}``.
        """
        return {
            "parameters": {
                n: {"estimate": self.estimate[n], "sigma": self.sigma[n],
                    "sigma_base": self.sigma_base.get(n, self.sigma[n]),
                    **({"sigma_rate": self.sigma_rate[n]} if self.sigma_rate else {}),
                    "sigma_filter": self.sigma_filter[n]} for n in self.names
            },
            "uncertainty": self.uncertainty,
            "covariance": np.asarray(self.covariance).tolist(),
            "covariance_filter": np.asarray(self.covariance_filter).tolist(),
            "rejected": self.rejected,
            "rejected_by_output": self.rejected_by_output,
            "fit": self.fit,
            "rows_used": int(self.raw["rows_used"]),
            "rows_holdout": int(self.raw["rows_holdout"]),
            "failure": self.raw["failure"],
            "reinit_times": {o: [float(t) for t in ts] for o, ts in
                             zip(self.raw["outputs"], self.raw["reinit_times"])},
            **({"delay": self.delay} if self.delay is not None else {}),
            **_diagnostics_json(self.diagnostics),
        }

    @property
    def warnings(self) -> list[dict[str, Any]]:
        """The run's warnings (``{code, message, numbers}``; see :mod:`ufss.ident_diagnostics`)."""
        return list(self.diagnostics.get("warnings", []))

    def plot_fit(self, path: str | os.PathLike[str] | None = None,
                 title: str | None = None) -> "Figure":
        """Measured against model and residual correlations (see :func:`plot_fit`).

        Parameters
        ----------
        path
            PNG to save to.
        title
            Figure title.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        return plot_fit(self.raw, self.diagnostics, path=path, title=title)

    def plot(
        self,
        truth: Mapping[str, float] | Sequence[float] | None = None,
        path: str | os.PathLike[str] | None = None,
        title: str | None = None,
    ) -> "Figure":
        """Estimates over time with +-1 sigma and +-3 sigma bands (and truth when known).

        Parameters
        ----------
        truth
            True values, by name or in parameter order.
        path
            Where to save the figure (PNG); not saved when ``None``.
        title
            Figure title.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        return plot_history(
            self.names,
            self.raw["history_t"],
            self.raw["history_estimate"],
            self.raw["history_sigma"],
            truth=truth,
            path=path,
            title=title,
            warnings=self.warnings,
            final_sigma=self.sigma if self.uncertainty == "robust" or self.sigma_rate else None,
        )


def _diagnostics_json(d: Mapping[str, Any]) -> dict[str, Any]:
    """The diagnostics part of ``estimate.json`` (NaN-free)."""
    if not d:
        return {}

    def fin(v: Any) -> Any:
        if isinstance(v, float) and not np.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: fin(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [fin(x) for x in v]
        return v

    keys = ("status", "warnings", "whiteness", "cross_correlation", "poles", "robust",
            "consistency", "rate_check")
    return fin({k: d[k] for k in keys if k in d})


def plot_fit(raw: Mapping[str, Any], diagnostics: Mapping[str, Any],
             path: str | os.PathLike[str] | None = None, title: str | None = None) -> "Figure":
    """Measured against model, per output: open-loop simulation and k-step prediction on the
    identification and hold-out parts, rejected samples (x) and re-initializations (|)
    marked; beside it the residual autocorrelation and the input-residual cross-correlation
    with their 99 % bands (as MATLAB ``resid``); the warnings in red underneath.

    Parameters
    ----------
    raw
        The native result (``IdentificationResult.raw``).
    diagnostics
        :func:`ufss.ident_diagnostics.analyse` of it.
    path
        PNG to save to.
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    outputs = list(raw["outputs"])
    t = np.asarray(raw["t"], float)
    n_used = int(raw["rows_used"])
    warn = [w["message"] for w in diagnostics.get("warnings", [])]
    nz = len(outputs)
    fig = Figure(figsize=(12.0, 2.6 * nz + 0.8 + 0.22 * len(warn)))
    gs = fig.add_gridspec(nz, 3, width_ratios=[3.2, 1, 1])
    h = raw["fit"]["horizon_s"]
    for k, o in enumerate(outputs):
        ax = fig.add_subplot(gs[k, 0])
        z = np.asarray(raw["measured"][k], float)
        ax.plot(t, z, color="k", lw=0.8, label="measured")
        ax.plot(t, np.asarray(raw["fit"]["simulation"][k], float), color="C1", lw=1.0,
                label="simulation")
        ax.plot(t, np.asarray(raw["fit"]["prediction"][k], float), color="C0", lw=0.8,
                ls="--", label=f"{h:g} s prediction")
        rt = np.asarray(raw["rejected_times"][k], float)
        if len(rt):
            zi = np.interp(rt, t, np.nan_to_num(z))
            ax.plot(rt, zi, "x", color="C3", ms=4, label=f"rejected ({len(rt)})")
        for tr in raw["reinit_times"][k]:
            ax.axvline(float(tr), color="C3", lw=0.8, alpha=0.6)
        if n_used < len(t):
            ax.axvspan(t[n_used], t[-1], color="0.85", alpha=0.5, lw=0)
            ax.text(t[n_used], 1.0, " hold-out", transform=ax.get_xaxis_transform(),
                    va="top", fontsize=8)
        ax.set_ylabel(o)
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(loc="upper right", fontsize=7, ncol=4)
        if k == nz - 1:
            ax.set_xlabel("time (s)")
        w = diagnostics.get("whiteness", {}).get(o, {})
        ax2 = fig.add_subplot(gs[k, 1])
        if w.get("acf"):
            lags = np.arange(len(w["acf"]))
            ax2.bar(lags, w["acf"], color="C0", width=0.6)
            ax2.axhspan(-w["band"], w["band"], color="C2", alpha=0.2, lw=0)
            ax2.set_title(f"{o} residual ACF (99 %: {'white' if w['white'] else 'coloured'})",
                          fontsize=8)
        ax2.set_xlabel("lag (samples)", fontsize=8)
        xc = diagnostics.get("cross_correlation", {}).get(o)
        ax3 = fig.add_subplot(gs[k, 2])
        if xc and xc["r"]:
            ax3.bar(xc["lags"], xc["r"], color="C1", width=0.6)
            if xc["band"]:
                ax3.axhspan(-xc["band"], xc["band"], color="C2", alpha=0.2, lw=0)
            ax3.set_title(f"input x {o} residual (99 % band)", fontsize=8)
        ax3.set_xlabel("lag (samples)", fontsize=8)
    for i, m in enumerate(warn):
        fig.text(0.01, 0.005 + 0.22 * i / fig.get_figheight(), "warning: " + m, color="C3",
                 fontsize=7, va="bottom")
    if title:
        fig.suptitle(title, fontsize=10)
    bottom = (0.5 + 0.22 * len(warn)) / fig.get_figheight()
    fig.subplots_adjust(left=0.07, right=0.98, bottom=min(0.5, bottom + 0.04),
                        top=0.93 if title else 0.97, hspace=0.45, wspace=0.25)
    if path is not None:
        fig.savefig(path, dpi=100)
    return fig


def plot_history(
    names: Sequence[str],
    t: np.ndarray,
    est: np.ndarray,
    sig: np.ndarray,
    truth: Mapping[str, float] | Sequence[float] | None = None,
    path: str | os.PathLike[str] | None = None,
    title: str | None = None,
    warnings: Sequence[Mapping[str, Any]] = (),
    final_sigma: Mapping[str, float] | None = None,
) -> "Figure":
    """Draw parameter histories (see :meth:`IdentificationResult.plot`).

    Parameters
    ----------
    names
        Parameter names.
    t
        Times (s), shape (n,).
    est, sig
        Estimates and sigmas, shape (np, n).
    truth
        True values by name or in order.
    path
        PNG path to save to.
    title
        Figure title.
    warnings
        Run warnings (``{code, message, ...}``), written in red under the axes.
    final_sigma
        The reported sigma per parameter (robust, with the rate term): drawn as a +-3 sigma bar at the end, and
        the bands are then labelled as the filter's.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    t = np.asarray(t)
    step = max(1, len(t) // 1500)
    t = t[::step]
    fig = Figure(figsize=(8.0, 2.4 * len(names) + 0.6))
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for i, (ax, n) in enumerate(zip(axes, names)):
        e = np.asarray(est[i])[::step]
        s = np.asarray(sig[i])[::step]
        lab = "filter " if final_sigma is not None else ""
        ax.fill_between(t, e - 3 * s, e + 3 * s, color="C0", alpha=0.15, lw=0,
                        label=f"{lab}±3σ")
        ax.fill_between(t, e - s, e + s, color="C0", alpha=0.35, lw=0, label=f"{lab}±1σ")
        ax.plot(t, e, color="C0", lw=1.2, label="estimate")
        if final_sigma is not None and len(e):
            ax.errorbar([t[-1]], [e[-1]], yerr=[3 * final_sigma[n]], color="C3", capsize=4,
                        lw=1.5, label="final ±3σ (reported)")
        tv = None
        if truth is not None:
            tv = truth[n] if isinstance(truth, Mapping) else truth[i]
        if tv is not None:
            ax.axhline(tv, color="k", ls="--", lw=1.0, label="truth")
            span = max(abs(tv), float(np.nanmax(np.abs(e))) if len(e) else 1.0)
            ax.set_ylim(tv - 1.5 * span, tv + 1.5 * span)
        elif len(e) > 10:
            # Limits from the bands after the first 2 % (the prior's band dwarfs the rest).
            k0 = len(e) // 50
            lo = float(np.nanmin(e[k0:] - 3 * s[k0:]))
            hi = float(np.nanmax(e[k0:] + 3 * s[k0:]))
            if final_sigma is not None:
                lo = min(lo, float(e[-1] - 3 * final_sigma[n]))
                hi = max(hi, float(e[-1] + 3 * final_sigma[n]))
            pad = 0.2 * max(hi - lo, 1e-12)
            ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel(n)
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.legend(loc="upper right", fontsize=8, ncol=4)
    axes[-1].set_xlabel("time (s)")
    if title:
        fig.suptitle(title, fontsize=10)
    wl = [w["message"] for w in warnings]
    for i, m in enumerate(wl):
        fig.text(0.01, 0.005 + 0.2 * i / fig.get_figheight(), "warning: " + m[:150],
                 color="C3", fontsize=6.5, va="bottom")
    bottom = 0.09 + 0.2 * len(wl) / fig.get_figheight()
    fig.subplots_adjust(left=0.11, right=0.97, bottom=min(0.5, bottom),
                        top=0.9 if title else 0.96)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def _with_columns(data: Any, columns: Mapping[str, str | None]) -> Any:
    """The data with the columns a map names added (see :func:`identify`, ``columns``)."""
    import pandas as pd

    if isinstance(data, (str, os.PathLike)):
        path = data_files.resolve("logs", data)
        try:
            frame = pd.read_csv(path)
        except (ValueError, OSError, UnicodeDecodeError) as exc:
            raise UfssError(f"{data}: cannot read as CSV: {exc}") from None
        source = str(data)
    elif hasattr(data, "columns") and hasattr(data, "__getitem__"):
        frame, source = data.copy(), "data"
    elif isinstance(data, Mapping):
        frame, source = pd.DataFrame(dict(data)), "data"
    else:
        return data  # refused with the usual message by _data_arg
    for name, src in columns.items():
        if not isinstance(name, str) or not name:
            raise UfssError(f"columns: {name!r}: a column name <signal>_<unit> is required")
        if src is None or src == "":
            frame[name] = np.nan  # not logged: every sample of this output missing
        elif src in frame.columns:
            frame[name] = frame[src]
        else:
            raise UfssError(f"columns: {name}={src}: {source} has no column {src!r}; it has "
                            f"{', '.join(map(str, frame.columns))}")
    return frame


def log_duration(log: str | os.PathLike[str]) -> float:
    """Time span (s) of a CSV log's ``t_s`` / ``time_s`` column, 0 when it cannot be read
    (the identifier then reports what is wrong with the log).

    Parameters
    ----------
    log
        CSV path or shipped log name.
    """
    import pandas as pd

    try:
        path = data_files.resolve("logs", log)
        t = pd.read_csv(path, usecols=lambda c: c in ("t_s", "time_s"))
        v = pd.to_numeric(t.iloc[:, 0], errors="coerce").dropna().to_numpy()
        return float(v.max() - v.min()) if len(v) > 1 else 0.0
    except (OSError, ValueError, IndexError, UfssError, pd.errors.ParserError):
        return 0.0


def _data_arg(data: Any) -> tuple[Any, list[str]]:
    """The data argument for the native call, and the names of non-numeric columns skipped."""
    if isinstance(data, (str, os.PathLike)):
        return str(data_files.resolve("logs", data)), []
    if hasattr(data, "columns") and hasattr(data, "__getitem__"):  # a DataFrame
        items = [(str(c), data[c]) for c in data.columns]
    elif isinstance(data, Mapping):
        items = [(str(k), v) for k, v in data.items()]
    else:
        raise UfssError(
            "data: a CSV path, a pandas DataFrame or a mapping of named columns is required"
        )
    cols: dict[str, np.ndarray] = {}
    skipped: list[str] = []
    for name, v in items:
        try:
            cols[name] = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            skipped.append(name)  # extra non-numeric columns are ignored like any extra column
    return cols, skipped



#: Keyword arguments of :func:`identify` that bring a log in its own shape onto the model's
#: grid through :func:`ufss.logs.load` (any of them, or several logs, selects that path).
IMPORT_OPTIONS: tuple[str, ...] = (
    "map", "format", "delimiter", "time_unit", "segments", "where", "gap", "tolerance",
    "input_hold",
)

#: ``rate_check=`` of :func:`identify`: ``auto`` (the default: on unless the log says its
#: input really is held at the row rate, or is too short to halve), ``on``, ``off``.
RATE_CHECK = ("auto", "on", "off")

#: The rate check runs (``rate_check="auto"``) only when the identification part has at
#: least this many grid rows (at half the rate, each half-rate run then keeps 100 or more
#: output samples per measured output, as a segment of the consistency check).
RATE_CHECK_MIN_ROWS = 200


def identify(
    data: Any,
    model: str | os.PathLike[str],
    *,
    columns: Mapping[str, str | None] | None = None,
    history_csv: str | os.PathLike[str] | None = None,
    resample: bool = False,
    map: str | Sequence[str] | None = None,
    format: Any = None,
    delimiter: str | None = None,
    time_unit: str | None = None,
    segments: Sequence[Any] = (),
    where: Sequence[str] = (),
    gap: float | None = None,
    tolerance: float | None = None,
    input_hold: str | None = None,
    uncertainty: str = "robust",
    delay: float | str | None = None,
    rate_check: bool | str = "auto",
    **options: Any,
) -> IdentificationResult:
    """Identify the model's parameters from logged data.

    A row's input is the command at that time, held until the next row (zero-order hold),
    unless ``input_hold`` (or the log's format) says otherwise; by default the rate check
    tests that assumption and the reported sigma carries what it finds.

    Parameters
    ----------
    data
        A CSV path or a shipped log name (``"example"``, :func:`ufss.data.names` ``("logs")``),
        a pandas DataFrame or a mapping of columns named ``<signal>_<unit>``
        (``t_s, elevator_deg, depth_ft, pitch_deg, pitch_rate_dps`` for the depth model; see
        ``docs/identifier.md``). In a DataFrame, NaN in an output column is a missing sample.
    model
        Model file (TOML) or a shipped model name (``"ufss_depth"``).
    columns
        Columns to add before reading, ``{name: source}``: the column ``name`` (a name the
        identifier recognizes, e.g. ``"elevator_deg"``) is a copy of the log's column
        ``source``; ``None`` or ``""`` adds it empty (an output that was not logged: every
        sample missing). :data:`TELEMETRY_COLUMNS` maps the telemetry of ``ufss run``.
    history_csv
        Also write the parameter history to this CSV (fast, from Rust).
    resample, map, format, delimiter, time_unit, segments, where, gap, tolerance, input_hold
        Read ``data`` (a path, a shipped name, or a list of them identified together) through
        :func:`ufss.logs.load`: a column map ``signal=EXPR:unit``, a log-format file, time
        ranges and conditions, resampling onto the model's grid (inputs held, outputs
        interpolated), gaps and several logs as segments (state re-initialized at each,
        parameters carried). Any of them, or a list of logs, selects this path; without them
        a path is read strictly by the native reader (rows on the fine grid). The
        :class:`ufss.logs.Log` used is ``result.log``. ``input_hold="zero"`` (given, or in
        the log format) declares that the input really is held at the row rate.
    uncertainty
        ``"robust"`` (default): the statistical sigma is the model-error-robust sandwich
        sigma (:func:`ufss.ident_diagnostics.sandwich`; np + 1 extra filter runs with the
        parameters frozen), ``sigma_filter`` the filter's; ``"filter"``: both are the
        filter's (no extra runs).
    delay
        Input delay: seconds (whole or fractional fine steps; :func:`ufss.ident_delay.
        delay_columns`), ``"auto"`` (chosen by the one-step prediction error,
        :func:`ufss.ident_delay.estimate_delay`) or None. Needs the log on the model's grid:
        any log read through the import options, or a strict log with one row every Dt.
        What was used is ``result.delay``.
    rate_check
        :data:`RATE_CHECK` (or True / False for ``"on"`` / ``"off"``). The log is identified
        again at half its grid rate (inputs held over two rows, or interpolated with
        ``input_hold="linear"``; every other output sample dropped; :func:`half_rate_columns`)
        and the estimates compared: their shift is the sensitivity to the input between rows
        and to the sampling, a model error the statistical sigma does not cover. A shift beyond
        its statistical size (Hausman's test) warns ``rate_sensitive``; the shift's excess
        over its statistical size is the rate term ``sigma_rate``, and the reported ``sigma``
        is sqrt(sigma_base^2 + sigma_rate^2) (:func:`rate_term`). ``"auto"`` runs it unless
        the input hold was declared ``"zero"`` (by ``input_hold`` or the log format: halving
        would then change a known input) or the identification part has fewer than
        :data:`RATE_CHECK_MIN_ROWS` rows; why it did not run is in
        ``diagnostics["rate_check"]["skipped"]``. Works on every reader path.
    **options
        See :data:`OPTIONS`: ``scheme``, ``covariance``, ``dtype``, ``gate_sigma``,
        ``holdout``, ``horizon_s``, ``trim``.

    Returns
    -------
    IdentificationResult
        Estimates, sigmas, history, rejections and fit.

    Raises
    ------
    UfssError
        Bad model, data or option (the message names the file, line, column or key), or the
        filter failing (e.g. a conventional covariance losing positive definiteness).
    """
    rate_check = _check_arguments(uncertainty, rate_check, options)
    mp = model_path(model)
    imports = {k: v for k, v in dict(map=map, format=format, delimiter=delimiter,
                                     time_unit=time_unit, gap=gap, tolerance=tolerance,
                                     input_hold=input_hold, segments=segments or None,
                                     where=where or None).items() if v is not None}
    data, log = _read_log(data, mp, columns, resample, imports)
    delay_info = None
    if delay is not None:
        data, delay_info = _with_delay(log, data, mp, delay, options)
    raw, arg = _run_native(mp, data, options, history_csv)
    res = _result(raw, mp, arg, options, uncertainty)
    res.log, res.delay = log, delay_info
    if log is not None and res.names and log.n_segments > 1:
        _add_consistency(res, data, mp, options, uncertainty)
    if _rate_check_runs(rate_check, res, log):
        _add_rate_check(res, data, log, mp, options)
    return res


def _check_arguments(uncertainty: str, rate_check: bool | str, options: Mapping[str, Any]) -> str:
    """Refuse unknown options; the rate check as one of :data:`RATE_CHECK`."""
    if uncertainty not in UNCERTAINTY:
        raise UfssError(f"uncertainty {uncertainty!r}: allowed {', '.join(UNCERTAINTY)}")
    unknown = set(options) - set(OPTIONS)
    if unknown:
        allowed = ", ".join(sorted(OPTIONS))
        raise UfssError(f"option(s) {', '.join(sorted(unknown))} not known; allowed: {allowed}")
    if isinstance(rate_check, bool):
        return "on" if rate_check else "off"
    if rate_check not in RATE_CHECK:
        raise UfssError(f"rate_check {rate_check!r}: allowed {', '.join(RATE_CHECK)} "
                        f"(or True / False)")
    return str(rate_check)


def _read_log(data: Any, mp: Path, columns: Mapping[str, str | None] | None, resample: bool,
              imports: Mapping[str, Any]) -> tuple[Any, Any]:
    """The data to identify from and the :class:`ufss.logs.Log` it came through (None on
    the strict path): through :func:`ufss.logs.load` when any import option, ``resample`` or
    a list of logs is given, else as given (with ``columns`` added)."""
    if resample or imports or isinstance(data, (list, tuple)):
        from . import logs as logs_mod

        if columns:
            raise UfssError("columns: not with a column map; write it as map=... "
                            "(e.g. map='elevator=elevator_cmd_deg')")
        log = logs_mod.load(data, mp, **imports)
        return log.columns(), log
    return (_with_columns(data, columns) if columns else data), None


def _run_native(mp: Path, data: Any, options: Mapping[str, Any],
                history_csv: str | os.PathLike[str] | None) -> tuple[dict[str, Any], Any]:
    """The native identification run, and the data argument it was given."""
    arg, skipped = _data_arg(data)
    try:
        raw = _call(_core.ident_identify, str(mp), arg, dict(options),
                    None if history_csv is None else str(history_csv))
    except UfssError as exc:
        if skipped:
            raise UfssError(f"{exc} (columns not numeric, ignored: {', '.join(skipped)})") from None
        raise
    if raw["failure"] is not None:
        t, msg = raw["failure"]
        raise UfssError(f"identification failed at t = {t} s: {msg}")
    return raw, arg


def _result(raw: dict[str, Any], mp: Path, arg: Any, options: Mapping[str, Any],
            uncertainty: str) -> IdentificationResult:
    """The result of a native run: its statistical sigma (robust or the filter's) and the
    diagnostics (:func:`ufss.ident_diagnostics.analyse`)."""
    info = _read_model(mp)
    robust = None
    if uncertainty == "robust" and raw["names"]:
        robust = _robust_uncertainty(mp, arg, options, raw, info)
    res = IdentificationResult._from_raw(raw, robust)
    res.diagnostics = analyse(raw, info)
    if robust is not None:
        res.diagnostics["robust"] = robust
    return res


def _rate_check_runs(mode: str, res: IdentificationResult, log: Any) -> bool:
    """Whether the rate check runs (``mode`` of :data:`RATE_CHECK`); when ``auto`` skips
    it, why goes to ``diagnostics["rate_check"]["skipped"]``."""
    if mode == "off" or not res.names:
        return False
    if mode == "on":
        return True
    why = None
    if log is not None and log.input_hold_declared and log.input_hold == "zero":
        why = (f"the input is declared held at the row rate (input_hold zero, as "
               f"{log.input_hold_source} says): halving the rate would change a known input")
    elif int(res.raw["rows_used"]) < RATE_CHECK_MIN_ROWS:
        why = (f"the identification part has {int(res.raw['rows_used'])} grid rows, fewer "
               f"than the {RATE_CHECK_MIN_ROWS} needed to halve it")
    if why is not None:
        res.diagnostics["rate_check"] = {"skipped": why}
        return False
    return True


def _grid_columns(data: Any) -> dict[str, np.ndarray]:
    """The identified data as numeric columns (a strict-reader path read as a table)."""
    if isinstance(data, (str, os.PathLike)):
        from .ident_delay import frame

        data = frame(data)
    cols, _ = _data_arg(data)
    return dict(cols)


def half_rate_columns(cols: Mapping[str, Any], inputs: Sequence[str], outputs: Sequence[str],
                      hold: str = "zero") -> dict[str, np.ndarray]:
    """The grid columns at half their rate: in each run of consecutive rows (a segment, or
    rows between gaps of a strict log) every other output sample missing and every input
    held over two rows (the odd rows take the value of the row before), or, for
    ``hold="linear"``, interpolated between the rows kept (the odd rows take the mean of
    their neighbours).

    Parameters
    ----------
    cols
        The grid columns identified (``t_s`` or ``time_s``, optional ``segment``,
        ``<signal>_<unit>``).
    inputs, outputs
        The model's input and output signal names (columns ``<name>_<unit>``).
    hold
        How the inputs were taken between rows (:data:`ufss.logs.INPUT_HOLDS`).

    Returns
    -------
    dict
        The same columns, thinned.
    """
    out = {k: np.array(v, dtype=float, copy=True) for k, v in cols.items()}
    t = out["t_s"] if "t_s" in out else out["time_s"]
    n = len(t)
    seg = out.get("segment", np.zeros(n))
    step = np.diff(t)
    regular = float(np.median(step)) if n > 1 else 0.0
    start = np.r_[True, (seg[1:] != seg[:-1]) | (step > 1.5 * regular)]
    first = np.maximum.accumulate(np.where(start, np.arange(n), 0))
    odd = (np.arange(n) - first) % 2 == 1
    rows = np.nonzero(odd)[0]
    prev = rows - 1
    nxt = np.minimum(rows + 1, n - 1)
    ok = (rows + 1 < n) & ~start[nxt]
    nxt = np.where(ok, nxt, prev)  # a run's last row: held
    linear = hold == "linear"

    def named(names: Sequence[str]) -> list[str]:
        return [k for k in out if any(k.startswith(f"{s}_") for s in names)]

    for key in named(inputs):
        v = out[key]
        v[rows] = 0.5 * (v[prev] + v[nxt]) if linear else v[prev]
    for key in named(outputs):
        out[key][odd] = np.nan
    return out


#: ``rate_sensitive`` warns when a parameter moves, at half the rate, by more than this many
#: sigmas of the shift (its statistical size if the model were right).
RATE_SHIFT_WARN = 3.0


def rate_term(shift: float, shift_sigma: float) -> float:
    """The rate check's model-error term of a parameter's sigma.

    To first order the bias of an input taken wrongly between rows grows with the row
    interval, so the shift from the full to the half rate is about the full-rate estimate's
    own bias b from it; under a right model the shift is zero with variance
    ``shift_sigma^2`` (Hausman 1978). Its excess over that size, sqrt(max(0, shift^2 -
    shift_sigma^2)), estimates |b| without inflating the sigma of a log on which the check
    finds nothing (on such a log shift^2 / shift_sigma^2 is chi-square with one degree of
    freedom: the term is zero in 68 % of logs and below 1.9 shift_sigma in 99 %).

    Parameters
    ----------
    shift
        Half-rate estimate minus full-rate estimate.
    shift_sigma
        The shift's statistical sigma, sqrt(sigma_half^2 - sigma^2).

    Returns
    -------
    float
        The term (same unit as the parameter), >= 0.
    """
    return math.sqrt(max(shift * shift - shift_sigma * shift_sigma, 0.0))


def _add_rate_check(res: IdentificationResult, cols: Any, log: Any, mp: Path,
                    options: Mapping[str, Any]) -> None:
    """Identify the log at half its rate, compare, and add the rate term to the sigma.

    Under a right model both estimates are consistent and the full-rate one the more
    efficient, so their difference has the variance sigma_half^2 - sigma^2 (Hausman 1978),
    here from the filter's sigmas at both rates times the full rate's robust factor
    (sigma_base / sigma_filter, per parameter);
    a larger shift is the estimate's sensitivity to the input between rows (a log's row
    carries the command at that time, held until the next: zero-order hold, unless read
    with the linear hold) and to the sampling. :func:`rate_term` turns the shift into the
    model-error term ``sigma_rate``; the reported ``sigma`` becomes sqrt(sigma_base^2 +
    sigma_rate^2) (the covariance scaled alike, correlations kept), and ``extrapolated`` =
    2 p - p_half is the estimate with the bias removed to first order (noisier; reported)."""
    from .ident_diagnostics import warn

    info = _read_model(mp)
    hold = log.input_hold if log is not None else "zero"
    thin = half_rate_columns(_grid_columns(cols), list(info["inputs"]), list(info["outputs"]),
                             hold)
    try:
        # The filter's sigma at half the rate (one run), scaled below by the full rate's
        # robust factor: the robust sigma's np + 1 frozen runs again would double the cost of
        # a long log for the same answer (docs/identifier.md, "The rate check by default").
        half = identify(thin, mp, uncertainty="filter", rate_check="off", **options)
    except UfssError as exc:  # e.g. too few rows at half the rate: reported, not fatal
        res.diagnostics["rate_check"] = {"error": str(exc)}
        return
    if half.diagnostics.get("status") == "locked_out":
        # Its estimates mean nothing, so neither would their shift: said, and not added.
        msg = ("the identification at half the rate locked out (most measurements rejected): "
               "the data move too fast for half the rate, so the check cannot size the error "
               "of the input between rows; the sigma reported is without it")
        res.diagnostics["rate_check"] = {"error": msg, "half_rate": dict(half.estimate)}
        res.diagnostics["warnings"].append(warn("rate_unchecked", msg))
        if res.diagnostics.get("status") == "ok":
            res.diagnostics["status"] = "warnings"
        return
    per: dict[str, Any] = {}
    worst: tuple[float, str] = (0.0, "")
    for n in res.names:
        p, ph = res.estimate[n], half.estimate[n]
        factor = res.sigma[n] / res.sigma_filter[n] if res.sigma_filter[n] > 0 else 1.0
        s, sh = res.sigma[n], factor * half.sigma_filter[n]
        shift = ph - p
        s_shift = factor * math.sqrt(max(half.sigma_filter[n] ** 2 - res.sigma_filter[n] ** 2,
                                          0.0)) or s
        z = abs(shift) / s_shift if s_shift > 0 else (0.0 if shift == 0 else math.inf)
        term = rate_term(shift, s_shift)
        total = math.hypot(s, term)
        per[n] = {"half_rate": ph, "half_rate_sigma": sh, "shift": shift,
                  "shift_sigma": s_shift, "z": z, "sigma_base": s, "sigma_rate": term,
                  "sigma_total": total, "sigma_total_rel": total / abs(p) if p else None,
                  "extrapolated": 2 * p - ph}
        worst = max(worst, (z, n))
    doc = {"parameters": per, "warn_z": RATE_SHIFT_WARN, "hold": hold,
           "sensitive": bool(worst[0] > RATE_SHIFT_WARN)}
    res.diagnostics["rate_check"] = doc
    res._add_rate_term({n: d["sigma_rate"] for n, d in per.items()})
    if doc["sensitive"]:
        d = per[worst[1]]
        res.diagnostics["warnings"].append(warn(
            "rate_sensitive",
            f"at half the log's rate {worst[1]} moves by {d['shift']:+.3g} ({d['z']:.1f} "
            f"sigmas of the shift; Hausman's test): the input between rows (taken "
            f"{'held' if hold == 'zero' else 'interpolated'}) or the sampling is a model "
            f"error of about that size; the sigma reported includes it "
            f"({d['sigma_total']:.3g}, {100 * (d['sigma_total_rel'] or 0):.0f} % of the "
            f"estimate; without it {d['sigma_base']:.3g}); if the logged command was sampled "
            f"from a faster one read it with input_hold linear or log it faster; if it really "
            f"is held at the row rate (a CCS telemetry log) declare input_hold zero; see "
            f"rate_check in estimate.json",
            parameter=worst[1], shift=d["shift"], z=d["z"], sigma_total=d["sigma_total"]))
        if res.diagnostics.get("status") == "ok":
            res.diagnostics["status"] = "warnings"


#: A segment is identified alone for the consistency check only when it has at least this
#: many rows in the identification part (shorter ones inform the parameters too little to be
#: compared; they are listed as skipped).
CONSISTENCY_MIN_ROWS = 100


def _add_consistency(res: IdentificationResult, cols: Mapping[str, Any], mp: Path,
                     options: Mapping[str, Any], uncertainty: str) -> None:
    """Identify each segment of the identification part alone and test whether the
    estimates agree (:func:`ufss.ident_diagnostics.consistency`, with each segment's reported
    covariance); the result goes to ``diagnostics["consistency"]``, a disagreement to the
    warnings. ``cols`` are the grid columns identified (with a ``segment`` column; inputs
    delayed if a delay was given). A segment whose identification fails alone is listed with
    the reason and left out."""
    from .ident_diagnostics import consistency, warn

    n_used = int(res.raw["rows_used"])
    seg = np.asarray(cols["segment"])[:n_used]
    opts = {k: v for k, v in options.items() if k != "holdout"}
    opts["holdout"] = 0.0
    runs: list[dict[str, Any]] = []
    skipped: list[int] = []
    failed: list[dict[str, Any]] = []
    est: list[list[float]] = []
    covs: list[np.ndarray] = []
    for sid in np.unique(seg):
        rows = np.nonzero(seg == sid)[0]
        if len(rows) < CONSISTENCY_MIN_ROWS:
            skipped.append(int(sid))
            continue
        part = {k: np.asarray(v)[rows] for k, v in cols.items()}
        try:
            r = identify(part, mp, uncertainty=uncertainty, rate_check="off", **opts)
        except UfssError as exc:
            failed.append({"segment": int(sid), "error": str(exc)})
            continue
        est.append([r.estimate[n] for n in res.names])
        covs.append(np.asarray(r.covariance))
        runs.append({"segment": int(sid), "t0_s": float(part["t_s"][0]),
                     "t1_s": float(part["t_s"][-1]), "rows": int(len(rows)),
                     "estimate": dict(r.estimate), "sigma": dict(r.sigma)})
    doc: dict[str, Any] = {"segments": runs, "skipped": skipped, "failed": failed,
                           "min_rows": CONSISTENCY_MIN_ROWS}
    if len(runs) >= 2:
        doc.update(consistency(est, covs))
        if not doc["consistent"]:
            res.diagnostics["warnings"].append(warn(
                "inconsistent",
                f"the {len(runs)} segments identified alone disagree beyond their sigmas "
                f"(chi2 = {doc['chi2']:.1f} > {doc['chi2_99']:.1f}, {doc['dof']} dof; the "
                f"sigmas would have to grow {doc['sigma_scale']:.2g} times): the parameters "
                f"are not the same in every segment (model error, a changed vehicle or "
                f"operating point); see consistency in estimate.json",
                chi2=doc["chi2"], dof=doc["dof"], sigma_scale=doc["sigma_scale"]))
            if res.diagnostics.get("status") == "ok":
                res.diagnostics["status"] = "warnings"
    res.diagnostics["consistency"] = doc


def _with_delay(log: Any, data: Any, mp: Path, delay: float | str,
                options: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The grid columns with the inputs delayed, and what delay was used."""
    from .ident_delay import delay_columns, estimate_delay, on_grid_columns

    info = _read_model(mp)
    dt = float(info["dt_s"])
    cols = log.columns() if log is not None else on_grid_columns(data, dt)
    if isinstance(delay, str):
        if delay != "auto":
            raise UfssError(f"delay {delay!r}: a time in seconds or 'auto' is required")
        est = estimate_delay(cols, mp, options=options)
    else:
        d = float(delay)
        if not (np.isfinite(d) and d >= 0):
            raise UfssError(f"delay {delay!r}: must be finite and >= 0 s")
        est = {"steps": d / dt, "delay_s": d, "dt_s": dt}
    return delay_columns(cols, list(info["inputs"]), float(est["steps"])), est


def _rows_at(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Row indices of ``times``, which are a subsequence of ``t`` in row order (the native
    run appends a rejected sample's time as it goes; times may repeat when they restart at a
    new log)."""
    rows = []
    j = 0
    for i, ti in enumerate(t):
        if j < len(times) and ti == times[j]:
            rows.append(i)
            j += 1
    return np.asarray(rows, dtype=np.int64)


def _robust_uncertainty(mp: Path, arg: Any, options: Mapping[str, Any], raw: Mapping[str, Any],
                        info: Mapping[str, Any]) -> dict[str, Any]:
    """The model-error-robust parameter covariance of a run (``uncertainty="robust"``).

    The model is evaluated with its parameters fixed at the estimate and at the estimate with
    each parameter moved by its filter sigma (np + 1 runs of the filter with the parameters
    frozen, no gate, same trim and identification part); the finite differences of the
    normalized innovations are the sensitivities psi of
    :func:`ufss.ident_diagnostics.sandwich`, whose bread also carries the prior
    (J + P0^-1, P0 = diag(prior sigma^2), so that a parameter the data do not inform keeps
    the prior's sigma). Rejected samples of the identification run are left out.

    Returns
    -------
    dict
        ``sigma`` and ``covariance`` (robust), ``factor`` (robust sigma / filter sigma),
        ``lag``, ``method``.
    """
    names = list(raw["names"])
    p_hat = np.asarray(raw["estimate"], float)
    s_raw = np.asarray(raw["sigma"], float)
    keep = ("scheme", "covariance", "dtype", "holdout", "trim")
    base = {k: v for k, v in options.items() if k in keep}
    base.update(fixed=True, gate_sigma=None, horizon_s=float(info["dt_s"]))

    def eps(values: np.ndarray) -> np.ndarray:
        r = _call(_core.ident_identify, str(mp), arg,
                  {**base, "parameter_values": dict(zip(names, map(float, values)))}, None)
        return np.asarray(r["innovations"], float).T  # (rows_used, nz)

    e0 = eps(p_hat)
    n = e0.shape[0]
    t = np.asarray(raw["t"], float)[:n]
    for k, rt in enumerate(raw["rejected_times"]):
        e0[_rows_at(t, np.asarray(rt, float)), k] = np.nan
    psi = np.empty(e0.shape + (len(names),))
    for i in range(len(names)):
        d = float(max(s_raw[i], 1e-9 * max(1.0, abs(p_hat[i]))))
        p = p_hat.copy()
        p[i] += d
        psi[:, :, i] = (eps(p) - e0) / d
    prior = {nm: float(s0) for nm, s0 in zip(info["names"], info["sigma"])}
    s0 = np.array([prior[nm] for nm in names])
    out = sandwich(e0, psi, prior_sigma=s0)
    s_sand = np.sqrt(np.clip(np.diag(out["covariance"]), 0.0, None))
    # The larger of the two, per parameter: the filter's sigma carries the model file's
    # parameter noise (a fading memory: the estimate is a recent average), the sandwich the
    # model error and coloured residuals of a constant parameter over the whole run; each
    # understates what the other describes. The filter's covariance is scaled, so its
    # correlations are kept.
    factor = np.maximum(1.0, s_sand / s_raw)
    cov = np.asarray(raw["covariance"], float) * np.outer(factor, factor)
    return {"method": "max(filter, sandwich)", "sigma": dict(zip(names, (s_raw * factor).tolist())),
            "covariance": cov.tolist(), "factor": dict(zip(names, factor.tolist())),
            "sigma_sandwich": dict(zip(names, s_sand.tolist())),
            "sigma_model": dict(zip(names, np.sqrt(np.diag(out["model_covariance"])).tolist())),
            "lag": out["lag"], "rows": out["rows"]}


def _read_model(mp: Path) -> dict[str, Any]:
    """What the diagnostics need of a model file (``_core.ident_model_info``)."""
    return dict(_call(_core.ident_model_info, str(mp)))


def simulate_log(
    model: str | os.PathLike[str],
    csv_path: str | os.PathLike[str] | None = None,
    **kwargs: Any,
) -> dict[str, Any]:
    """Simulate the model's linear dynamics to make test data (and optionally a CSV log).

    Parameters
    ----------
    model
        Model file or shipped model name.
    csv_path
        Write a log with the standard column names there.
    **kwargs
        ``duration_s, seed, excitation ('square'|'prbs'|'multisine'), amplitude, period_s,
        f_min_hz, f_max_hz, quantize, wild_output, wild_fraction, wild_sigma``.

    Returns
    -------
    dict
        ``t``, ``u``/``z``/``x`` (dicts of arrays by name), ``wild`` flags.
    """
    mp = model_path(model)
    return _call(
        _core.ident_simulate,
        str(mp),
        csv_path=None if csv_path is None else str(csv_path),
        **kwargs,
    )


def write_json(path: str | os.PathLike[str], doc: Mapping[str, Any]) -> None:
    """Write a JSON document (NaN-free: None for missing fit values).

    Parameters
    ----------
    path
        Destination.
    doc
        The document.
    """
    Path(path).write_text(json.dumps(doc, indent=2) + "\n")
