"""Diagnostics of an identification run (issue #12): residual whiteness and input
cross-correlation as MATLAB's ``resid``, covariance inflation for coloured residuals, the
consistency of estimates across logs or segments, and the warnings a user must not miss.

All statistics use the normalized innovations e_k = y_k / sqrt(S_k) of the filter
(``IdentificationResult.raw["innovations"]``): white, zero-mean and of unit variance when the
model and its noise statistics are right (seed paper eqs. (2)-(3)).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

#: Two-sided 99 % point of the standard normal: the confidence band of an autocorrelation of
#: white noise is +-Z99 / sqrt(N) (Ljung 1999, sec. 16.6; MATLAB ``resid``).
Z99 = 2.5758293035489
#: Default number of lags of the whiteness and cross-correlation tests.
MAX_LAG = 20
# Warning thresholds, calibrated (docs/identifier.md, "How the thresholds were set";
# reproduce with benches/identify_warnings.py) on
# 30 clean 600 s logs of the models themselves (square, PRBS, multisine), the shipped example
# log, the glider log, 20 closed-loop 6-DOF logs of benches/identify_real.py and logs with
# known problems: clean logs stay below every one with a margin, known problems exceed it.

#: Rejected fraction of an output's samples above which a warning is raised (clean logs at
#: most 0.002, the closed-loop 6-DOF logs 0.02; the glider with the 4-sigma gate 0.18).
REJECTED_WARN = 0.05
#: Largest |input-residual cross-correlation| sqrt(N) at lags <= 0 above which the data are
#: called closed-loop (open-loop logs at most 4.3, the example log with its model error;
#: the closed-loop 6-DOF logs 5.9 - 25.7, the glider's heading autopilot 14 - 20).
CLOSED_LOOP_WARN = 5.0
#: Final sigma / prior sigma above which a parameter is called poorly excited (clean logs at
#: most 0.014, the glider 0.14, a 1 %-amplitude excitation 0.26 - 0.32).
EXCITATION_WARN = 0.2
#: Largest |autocorrelation| of an output's normalized residuals (lags 1 .. MAX_LAG) above
#: which residuals that fail the 99 % Ljung-Box test are called coloured in a warning: an
#: effect size, since on long logs the test alone flags harmless colour (the 24 h log of the
#: model itself: Q 27 times its 99 % point, |r| at most 0.05). Clean 600 s logs at most 0.17,
#: the example 0.12; the closed-loop 6-DOF logs at least 0.53, the glider 0.79. An AR(1)
#: colour of 0.3 understates a sigma by sqrt(1.3 / 0.7) = 1.36. On short logs the bar is
#: twice the 99 % band (5 sigma of white-noise sampling) when that is higher (a 60 s log of
#: the model itself reaches 0.37 by chance). The test itself
#: (``whiteness(...)["white"]``) is in the diagnostics either way.
COLOURED_WARN = 0.3
#: Relative distance of an identified pole to the nearest pole of the model file's A above
#: which it "moved far" (clean logs at most 0.05, closed-loop 6-DOF 0.33, the glider 0.84 /
#: 1.84 with the gate, a 1 %-amplitude excitation 2.2).
POLE_MOVE_WARN = 1.0
#: Smallest pole magnitude (1/s) a pole move is measured against (a pole at the origin, an
#: integrator, has no scale of its own).
POLE_FLOOR = 0.01
#: |correlation| of two parameters' estimates above which only their combination is
#: identified.
CORRELATED_WARN = 0.99


def _clean(e: np.ndarray) -> np.ndarray:
    e = np.asarray(e, dtype=float)
    return e[np.isfinite(e)]


def autocorrelation(e: np.ndarray, max_lag: int = MAX_LAG) -> np.ndarray:
    """Sample autocorrelation r_k = c_k / c_0, k = 0..max_lag (biased c_k, mean removed).

    Parameters
    ----------
    e
        Residual series (NaN samples dropped).
    max_lag
        Largest lag.

    Returns
    -------
    numpy.ndarray
        r_0 (= 1) .. r_max_lag; empty when fewer than max_lag + 2 samples.
    """
    x = _clean(e)
    n = len(x)
    if n < max_lag + 2:
        return np.array([])
    x = x - x.mean()
    c0 = float(x @ x) / n
    if c0 <= 0.0:
        return np.array([])
    return _lagged_products(x, x, max_lag)[max_lag:] / n / c0


def cross_correlation(u: np.ndarray, e: np.ndarray, max_lag: int = MAX_LAG) -> np.ndarray:
    """Sample cross-correlation r_ue(k) = sum u_t e_{t+k} / (N s_u s_e), k = -max_lag..max_lag.

    Rows where either is NaN are dropped (pairs kept aligned).

    Returns
    -------
    numpy.ndarray
        2 max_lag + 1 values (lag -max_lag first); empty when too short or constant.
    """
    u = np.asarray(u, dtype=float)
    e = np.asarray(e, dtype=float)
    ok = np.isfinite(u) & np.isfinite(e)
    u, e = u[ok], e[ok]
    n = len(u)
    if n < max_lag + 2:
        return np.array([])
    u = u - u.mean()
    e = e - e.mean()
    su, se = math.sqrt(float(u @ u) / n), math.sqrt(float(e @ e) / n)
    if su <= 0.0 or se <= 0.0:
        return np.array([])
    return _lagged_products(u, e, max_lag) / (n * su * se)


def _lagged_products(u: np.ndarray, e: np.ndarray, max_lag: int) -> np.ndarray:
    """sum_t u_t e_(t+k) for k = -max_lag..max_lag (by FFT: a day of 10 Hz rows in
    milliseconds)."""
    n = len(u)
    m = 1 << int(math.ceil(math.log2(2 * n)))
    c = np.fft.irfft(np.conj(np.fft.rfft(u, m)) * np.fft.rfft(e, m), m)
    return np.concatenate([c[m - max_lag:], c[: max_lag + 1]])


def chi2_quantile(p: float, dof: int) -> float:
    """Quantile of the chi-square distribution (Wilson & Hilferty 1931 cube-root
    approximation, relative error below 1 % for dof >= 3 at p = 0.99).

    Parameters
    ----------
    p
        Probability (only 0.99 and 0.95 are tabulated for the normal point).
    dof
        Degrees of freedom (>= 1).
    """
    z = {0.99: 2.3263478740408408, 0.95: 1.6448536269514722}[p]
    k = float(dof)
    return k * (1.0 - 2.0 / (9.0 * k) + z * math.sqrt(2.0 / (9.0 * k))) ** 3


def whiteness(e: np.ndarray, max_lag: int = MAX_LAG) -> dict[str, Any]:
    """The whiteness test of one output's normalized innovations.

    Ljung-Box Q = N (N + 2) sum_{k=1..L} r_k^2 / (N - k) (Ljung & Box 1978) against the 99 %
    chi-square point with L degrees of freedom, and the count of lags outside the 99 % band
    +-Z99/sqrt(N) (as ``resid``). When coloured, the variance of a parameter estimated from
    the data is understated by about ``inflation = 1 + 2 sum_{k>=1} r_k`` (the long-run variance
    of a correlated series over its variance, i.e. N / N_eff; Box, Jenkins & Reinsel 2008,
    eq. (2.1.13)), summed over the lags while the band is exceeded.

    Returns
    -------
    dict
        ``n``, ``lags``, ``acf`` (r_0..r_L), ``band`` (99 %), ``outside`` (lags 1..L outside),
        ``ljung_box``, ``ljung_box_99``, ``white`` (Q below its 99 % point), ``inflation``
        (>= 1), ``mean`` and ``rms`` of e. ``white`` is None when too short.
    """
    x = _clean(e)
    n = len(x)
    r = autocorrelation(x, max_lag)
    if len(r) == 0:
        return {"n": n, "lags": max_lag, "acf": [], "band": None, "outside": None,
                "ljung_box": None, "ljung_box_99": None, "white": None, "inflation": 1.0,
                "mean": float(x.mean()) if n else None,
                "rms": float(np.sqrt(np.mean(x * x))) if n else None}
    band = Z99 / math.sqrt(n)
    k = np.arange(1, max_lag + 1)
    q = float(n * (n + 2) * np.sum(r[1:] ** 2 / (n - k)))
    q99 = chi2_quantile(0.99, max_lag)
    s = 0.0
    for rk in r[1:]:
        if abs(rk) <= band:
            break
        s += rk
    return {
        "n": n,
        "lags": max_lag,
        "acf": [float(v) for v in r],
        "band": band,
        "outside": int(np.sum(np.abs(r[1:]) > band)),
        "ljung_box": q,
        "ljung_box_99": q99,
        "white": bool(q <= q99),
        "inflation": max(1.0, 1.0 + 2.0 * s),
        "mean": float(x.mean()),
        "rms": float(np.sqrt(np.mean(x * x))),
    }


def consistency(estimates: Sequence[Sequence[float]],
                covariances: Sequence[np.ndarray]) -> dict[str, Any]:
    """Are estimates of the same parameters from several logs or segments consistent?

    The weighted mean p = (sum C_i^-1)^-1 sum C_i^-1 p_i and chi2 = sum (p_i - p)' C_i^-1
    (p_i - p), chi-square with (m - 1) np degrees of freedom when the runs are independent
    and their covariances right (Bar-Shalom, Li & Kirubarajan 2001, sec. 5.4).

    Parameters
    ----------
    estimates
        m estimate vectors (each np).
    covariances
        m covariance matrices (np x np).

    Returns
    -------
    dict
        ``mean``, ``chi2``, ``dof``, ``chi2_99``, ``consistent`` and ``sigma_scale`` =
        sqrt(chi2 / dof) (the factor by which the sigmas would have to grow to make the runs
        agree; 1 when they do).
    """
    p = [np.asarray(v, float) for v in estimates]
    c = [np.atleast_2d(np.asarray(v, float)) for v in covariances]
    m = len(p)
    if m < 2:
        raise ValueError("consistency needs at least two runs")
    w = [np.linalg.pinv(ci) for ci in c]
    wsum = sum(w)
    mean = np.linalg.pinv(wsum) @ sum(wi @ pi for wi, pi in zip(w, p))
    chi2 = float(sum((pi - mean) @ wi @ (pi - mean) for wi, pi in zip(w, p)))
    dof = (m - 1) * len(mean)
    q99 = chi2_quantile(0.99, dof)
    return {"mean": mean.tolist(), "chi2": chi2, "dof": dof, "chi2_99": q99,
            "consistent": bool(chi2 <= q99), "sigma_scale": max(1.0, math.sqrt(chi2 / dof))}


def warn(code: str, message: str, **numbers: Any) -> dict[str, Any]:
    """One warning of a run: ``{code, message, numbers}``.

    Parameters
    ----------
    code
        Short name (``rejected``, ``coloured``, ...).
    message
        What a user reads.
    **numbers
        The values behind it.
    """
    return {"code": code, "message": message, "numbers": numbers}


def _poles(a: np.ndarray) -> np.ndarray:
    return np.linalg.eigvals(a) if a.size else np.array([])


def model_poles(model: Mapping[str, Any], names: Sequence[str],
                values: Sequence[float], key: str = "a") -> np.ndarray:
    """Eigenvalues of the continuous A of a model with the named entries set.

    Parameters
    ----------
    model
        ``_core.ident_model_info`` of the model file (``a``: A with the parameters at their
        initial values).
    names, values
        Entries (``A12``, ``A10,3``, ...) and their values.
    key
        ``"a"`` (A with the parameters at their initial values) or ``"a_file"`` (A as the
        file writes it: the nominal model).
    """
    a = np.array(model[key], dtype=float)
    for n, v in zip(names, values):
        if n[0] == "A":
            i, j = n[1:].split(",") if "," in n else (n[1], n[2:])
            a[int(i) - 1, int(j) - 1] = v
    return _poles(a)


def analyse(raw: Mapping[str, Any], model: Mapping[str, Any], max_lag: int = MAX_LAG,
            ) -> dict[str, Any]:
    """Whiteness, cross-correlation, pole and excitation checks and the warnings of a run.

    Parameters
    ----------
    raw
        The native result (``IdentificationResult.raw``).
    model
        ``_core.ident_model_info`` of the model file.
    max_lag
        Lags of the correlation tests.

    Returns
    -------
    dict
        ``whiteness`` and ``cross_correlation`` per output, ``poles`` (nominal / identified,
        ``[re, im]`` pairs), ``warnings`` (list of
        ``{code, message, numbers}``) and ``status`` (``"ok"``, ``"warnings"`` or
        ``"locked_out"``).
    """
    outputs = list(raw["outputs"])
    names = list(raw["names"])
    inputs = [np.asarray(v) for v in raw["inputs"]]
    n_used = int(raw["rows_used"])
    warnings: list[dict[str, Any]] = []
    measures: dict[str, Any] = {"rejected_fraction": {}}
    white: dict[str, Any] = {}
    xcorr: dict[str, Any] = {}
    for k, o in enumerate(outputs):
        e = np.asarray(raw["innovations"][k], float)
        w = whiteness(e, max_lag)
        white[o] = w
        if inputs:
            xc = cross_correlation(inputs[0][:n_used], e, max_lag)
            xcorr[o] = {"lags": list(range(-max_lag, max_lag + 1)),
                        "r": xc.tolist(), "band": w["band"]}
        present = int(np.sum(np.isfinite(e)))
        rej = len(raw["rejected_times"][k])
        measures["rejected_fraction"][o] = rej / present if present else None
        if present and rej / present > REJECTED_WARN:
            warnings.append(warn(
                "rejected",
                f"{rej} of {present} {o} measurements ({100 * rej / present:.0f} %) rejected "
                f"by the residual gate: the model does not predict {o}, and the estimates use "
                f"little of it (check units, trim, the gate, or the model)",
                output=o, rejected=rej, present=present))
        nre = len(raw["reinit_times"][k])
        if nre:
            times = ", ".join(f"{t:.1f}" for t in list(raw["reinit_times"][k])[:5])
            warnings.append(warn(
                "reinitialized",
                f"the filter locked out on {o} and re-initialized its measured states {nre} "
                f"time(s) (t = {times}{' ...' if nre > 5 else ''} s): the nominal state had "
                f"drifted outside the gate",
                output=o, reinits=nre))
        q_ratio = (w["ljung_box"] / w["ljung_box_99"]) if w["ljung_box"] is not None else None
        r_max = float(np.max(np.abs(w["acf"][1:]))) if w["acf"] else None
        measures.setdefault("ljung_box_ratio", {})[o] = q_ratio
        measures.setdefault("residual_acf_max", {})[o] = r_max
        if (w["white"] is False and r_max is not None
                and r_max > max(COLOURED_WARN, 2.0 * w["band"])):
            warnings.append(warn(
                "coloured",
                f"{o} residuals are not white (Ljung-Box Q = {w['ljung_box']:.0f}, "
                f"{q_ratio:.1f} times its 99 % point; autocorrelation up to {r_max:.2f}, "
                f"{w['outside']} of {max_lag} lags outside the 99 % "
                f"band): model error; the filter's sigmas understate the uncertainty (the "
                f"robust sigma accounts for it: uncertainty='robust', the default)",
                output=o, ljung_box=w["ljung_box"], inflation=w["inflation"]))
    sig = np.asarray(raw["sigma"], float)
    # Poles.
    est = np.asarray(raw["estimate"], float)
    prior = {n: float(s0) for n, s0 in zip(model["names"], model["sigma"])}
    p_nom = model_poles(model, [], [], key="a_file" if "a_file" in model else "a")
    p_hat = model_poles(model, names, list(est))
    def near_nominal(p: complex) -> bool:
        return bool(np.min(np.abs(p_nom - p)) <= 1e-6 * max(1.0, abs(p)))

    unstable = [complex(p) for p in p_hat if p.real > 1e-9 and not near_nominal(p)]
    nominal_unstable = [complex(p) for p in p_nom if p.real > 1e-9]
    if nominal_unstable:
        warnings.append(warn(
            "nominal_unstable",
            "the nominal model itself is unstable: pole(s) "
            + ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" for p in nominal_unstable)
            + "; open-loop simulation fits of the affected outputs drift",
            poles=[[p.real, p.imag] for p in nominal_unstable]))
    if unstable:
        warnings.append(warn(
            "unstable",
            "the identified model is unstable: pole(s) "
            + ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" for p in unstable)
            + " in the right half plane (nominal max real part "
            f"{max(p.real for p in p_nom):.3g}); do not use it without checking",
            poles=[[p.real, p.imag] for p in unstable]))
    moved = []
    measures["pole_move"] = 0.0
    for p in p_hat:
        d = np.abs(p_nom - p)
        j = int(np.argmin(d))
        rel = float(d[j] / max(abs(p_nom[j]), POLE_FLOOR))
        measures["pole_move"] = max(measures["pole_move"], rel)
        if rel > POLE_MOVE_WARN:
            moved.append((p, p_nom[j], rel))
    if moved:
        warnings.append(warn(
            "poles_moved",
            "identified pole(s) far from the nominal's: "
            + ", ".join(f"{a.real:.3g}{a.imag:+.3g}j (nominal {b.real:.3g}{b.imag:+.3g}j)"
                        for a, b, _ in moved),
            moved=[[a.real, a.imag, b.real, b.imag] for a, b, _ in moved]))
    # Closed loop (Ljung 1999, sec. 16.6; MATLAB resid): in open loop the input is
    # independent of the innovations before it; a feedback law u = -K z makes it follow them,
    # which shows as input-residual cross-correlation at lags <= 0 (residual first).
    fb = [(float(np.max(np.abs(np.asarray(xc["r"][: max_lag + 1])))
                 * math.sqrt(white[o]["n"])), o)
          for o, xc in xcorr.items() if xc["r"]]
    z_fb, o_fb = max(fb) if fb else (None, "")
    measures["feedback_z"] = z_fb
    if z_fb is not None and z_fb > CLOSED_LOOP_WARN:
        warnings.append(warn(
            "closed_loop",
            f"the input follows the {o_fb} residuals (cross-correlation at lags <= 0 up to "
            f"{z_fb:.1f} / sqrt(N), the 99 % band being 2.6): closed-loop data. Noise fed "
            f"back through the controller correlates input and disturbance, so the open-loop "
            f"parameters are biased and some combinations are not identifiable; add an "
            f"external excitation (a dither on the command) or fly open-loop segments",
            z=z_fb, output=o_fb))
    # Excitation: sigma barely reduced from the prior.
    measures["sigma_over_prior"] = {n: float(s / prior[n]) if prior[n] > 0 else None
                                    for n, s in zip(names, sig)}
    for n, s in zip(names, sig):
        s0 = prior[n]
        if s0 > 0 and s / s0 > EXCITATION_WARN:
            warnings.append(warn(
                "excitation",
                f"{n}: sigma {s:.3g} is still {100 * s / s0:.0f} % of its prior {s0:.3g}: the "
                f"data hardly inform it (too little excitation, or a parameter the outputs do "
                f"not see)", parameter=n, sigma=float(s), prior=s0))
    cov = np.asarray(raw["covariance"], float)
    if cov.ndim == 2 and cov.shape[0] > 1:
        d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
        corr = cov / np.outer(d, d)
        iu = np.triu_indices(len(d), 1)
        worst = int(np.argmax(np.abs(corr[iu])))
        rc = float(corr[iu][worst])
        measures["parameter_correlation"] = rc
        if abs(rc) > CORRELATED_WARN:
            i, j = iu[0][worst], iu[1][worst]
            warnings.append(warn(
                "correlated",
                f"{names[i]} and {names[j]} are {rc:+.3f} correlated: only their combination "
                f"is identified from these data", correlation=rc))
    locked = any(
        len(raw["rejected_times"][k]) > 0.5 * max(1, int(np.sum(np.isfinite(
            np.asarray(raw["innovations"][k], float))))) for k in range(len(outputs)))
    status = "locked_out" if locked else ("warnings" if warnings else "ok")
    return {
        "whiteness": white,
        "cross_correlation": xcorr,
        "poles": {"nominal": [[float(p.real), float(p.imag)] for p in p_nom],
                  "identified": [[float(p.real), float(p.imag)] for p in p_hat]},
        "measures": measures,
        "warnings": warnings,
        "status": status,
    }


def bartlett_lag(scores: np.ndarray) -> int:
    """Truncation lag of the Bartlett long-run covariance chosen from the data (Andrews 1991,
    eq. (6.4) with AR(1) approximations of each score component): L = 1.1447 (alpha n)^(1/3),
    alpha = sum 4 rho_i^2 s_i^4 / ((1 - rho_i)^6 (1 + rho_i)^2) / sum s_i^4 / (1 - rho_i)^4.
    It grows with the scores' correlation time in rows, so it adapts to the sampling rate.

    Parameters
    ----------
    scores
        g, shape (n, np).

    Returns
    -------
    int
        L in rows, 1 .. n / 4.
    """
    g = np.asarray(scores, float)
    n = g.shape[0]
    num = den = 0.0
    for x in g.T:
        x = x - x.mean()
        d = float(x[:-1] @ x[:-1])
        if d <= 0.0:
            continue
        rho = float(np.clip((x[1:] @ x[:-1]) / d, -0.99, 0.99))
        s2 = float(np.mean((x[1:] - rho * x[:-1]) ** 2))
        num += 4.0 * rho ** 2 * s2 ** 2 / ((1.0 - rho) ** 6 * (1.0 + rho) ** 2)
        den += s2 ** 2 / (1.0 - rho) ** 4
    alpha = num / den if den > 0 else 0.0
    return int(max(1, min(n // 4, math.ceil(1.1447 * (alpha * n) ** (1.0 / 3.0)))))


def sandwich(residuals: np.ndarray, sensitivities: np.ndarray,
             max_lag: int | None = None,
             prior_sigma: np.ndarray | None = None) -> dict[str, Any]:
    """Model-error-robust covariance of prediction-error estimates (the sandwich).

    The filter's estimate is, to first order, the prediction-error estimate minimizing
    V(p) = sum_k eps_k(p)' eps_k(p) over the normalized innovations eps_k (Ljung 1999,
    sec. 7.3 and 9.2). With psi_k = d eps_k / dp and the scores g_k = psi_k' eps_k, its
    covariance is J^-1 G J^-1 with J = sum_k psi_k' psi_k and G the long-run covariance of
    the scores, G = Gamma_0 + sum_{l=1..L} (1 - l/(L+1)) (Gamma_l + Gamma_l'),
    Gamma_l = sum_k g_k g_(k+l)' (Bartlett weights: positive semi-definite; Newey & West
    1987). It needs neither white residuals nor the right noise statistics (Ljung 1999,
    sec. 9.3, the "general case"); when the model and its noise are right, G ~ J and the
    sandwich reduces to J^-1, the filter's own covariance.

    Parameters
    ----------
    residuals
        eps, shape (n, nz): normalized innovations per row and output at the estimate
        (NaN = not measured or rejected: left out).
    sensitivities
        psi, shape (n, nz, np): d eps / dp per row, output and parameter.
    max_lag
        Truncation lag L; default :func:`bartlett_lag` of the scores.
    prior_sigma
        The parameters' prior sigmas: P0^-1 = diag(prior_sigma^-2) is added to J in the
        bread (the information of the prior, which the filter starts from), so that a
        parameter the data do not inform keeps about its prior sigma instead of an unbounded
        one (the prior enters as one more independent pseudo-measurement: P0^-1 in the
        bread and in the meat).

    Returns
    -------
    dict
        ``covariance`` (np x np, the sandwich), ``model_covariance`` (J^-1), ``factor`` per
        parameter (sqrt of the ratio of their diagonals: how far the filter's sigmas
        understate), ``lag`` (L) and ``rows`` (rows with at least one residual).
    """
    eps = np.asarray(residuals, float)
    psi = np.asarray(sensitivities, float)
    ok = np.isfinite(eps) & np.all(np.isfinite(psi), axis=2)
    eps = np.where(ok, eps, 0.0)
    psi = np.where(ok[:, :, None], psi, 0.0)
    n = eps.shape[0]
    g = np.einsum("kop,ko->kp", psi, eps)
    lag = bartlett_lag(g) if max_lag is None else int(max(0, min(max_lag, n - 1)))
    j = np.einsum("kop,koq->pq", psi, psi)
    big = g.T @ g
    for lg in range(1, lag + 1):
        gam = g[: n - lg].T @ g[lg:]
        big += (1.0 - lg / (lag + 1.0)) * (gam + gam.T)
    if prior_sigma is not None:
        # The prior as one more independent pseudo-measurement of p: information P0^-1 in
        # the bread and a score of covariance P0^-1 in the meat.
        p0inv = np.diag(1.0 / np.asarray(prior_sigma, float) ** 2)
        j = j + p0inv
        big = big + p0inv
    try:
        jinv = np.linalg.inv(j)
    except np.linalg.LinAlgError:
        jinv = np.linalg.pinv(j)
    cov = jinv @ big @ jinv
    d_model = np.clip(np.diag(jinv), 1e-300, None)
    factor = np.sqrt(np.clip(np.diag(cov), 0.0, None) / d_model)
    return {"covariance": cov, "model_covariance": jinv, "factor": factor, "lag": lag,
            "rows": int(np.sum(ok.any(axis=1)))}
