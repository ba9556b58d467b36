"""The Markov parameter model keeps the estimates from drifting without excitation (issue #10
item 11, docs/phase2.md "Excitation").

The 6-DOF UFSS flies ``missions/probe_quiet.toml``: a 2 deg elevator PRBS over one leg (about
20 min), then about 26 min of steady level flight at 200 ft. The depth/pitch model's A12 and
A13 are identified over both parts (telemetry: a row's elevator command held until the next
row, zero-order hold) with the model file's Markov time constant and with shorter ones, down
to the batch interval (corrections nearly independent from batch to batch: the unconstrained
case), and as a random constant (tau = inf). Over the quiet part the estimate of the file's
model may move by at most ``MAX_DRIFT_SIGMAS`` of its sigma of the moment and
``MAX_DRIFT_FRACTION`` of its value; for every tau the sigma stays within the prior's (the
Markov model's steady state). Run with ``-s`` for the table (docs/phase2.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ufss
from ufss.data import resolve
from ufss.telemetry import file_frame

#: The largest move allowed over the quiet part, in sigmas of the moment, with the model
#: file's Markov time constant (1e6 s).
MAX_DRIFT_SIGMAS = 1.5
#: ... and as a fraction of the estimate at the quiet part's start.
MAX_DRIFT_FRACTION = 0.10
#: The excited leg and the quiet leg of probe_quiet (leg_index), and the depth band kept.
EXCITED, QUIET = 1, 2


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, float, float, float]:
    res = ufss.run("probe_quiet")
    frame = file_frame(res)
    path = tmp_path_factory.mktemp("drift") / "telemetry.csv"
    frame.to_csv(path, index=False)
    legs = frame["leg_index"].to_numpy()
    t = frame["time_s"].to_numpy()
    start, quiet, end = t[legs == EXCITED][0], t[legs == QUIET][0], t[legs == QUIET][-1]
    assert np.all(frame["probe_elevator_deg"].to_numpy()[legs == QUIET] == 0.0)
    assert np.any(frame["probe_elevator_deg"].to_numpy()[legs == EXCITED] != 0.0)
    return path, quiet - start, end - start, start


def identify(log_path: Path, tmp: Path, tau_s: str, start: float, end: float) -> ufss.IdentificationResult:
    text = Path(resolve("models", "ufss_depth")).read_text()
    assert text.count("tau_s = 1.0e6") == 2
    model = tmp / f"ufss_depth_tau_{tau_s}.toml"
    model.write_text(text.replace("tau_s = 1.0e6", f"tau_s = {tau_s}"))
    return ufss.identify(str(log_path), str(model), format="telemetry", trim="mean",
                         segments=[f"{start}s:{end}s"], holdout=0.0)


def drift(res: ufss.IdentificationResult, t_quiet: float) -> dict[str, tuple[float, ...]]:
    """Per parameter over the quiet part: the estimate and sigma at its start and at its end,
    and the largest move from the start estimate in sigmas of the moment."""
    h = res.history
    out: dict[str, tuple[float, ...]] = {}
    for p in ("A12", "A13"):
        before = h[h.index <= t_quiet]
        after = h[h.index >= t_quiet]
        p0, s0 = before[p].iloc[-1], before[f"{p}_sigma"].iloc[-1]
        move = np.abs(after[p].to_numpy() - p0) / after[f"{p}_sigma"].to_numpy()
        out[p] = (float(p0), float(s0), float(after[p].iloc[-1]),
                  float(after[f"{p}_sigma"].iloc[-1]), float(np.max(move)))
    return out


def test_markov_model_keeps_estimates_from_drifting(log: tuple[Path, float, float, float],
                                                    tmp_path: Path) -> None:
    path, quiet_rel, end_rel, t0 = log
    rows = {}
    for tau in ("inf", "1.0e6", "3600.0", "600.0", "5.0"):
        res = identify(path, tmp_path, tau, t0, t0 + end_rel)
        rows[tau] = drift(res, t0 + quiet_rel)
    print("\ntau_s  param  estimate, sigma at quiet start  at quiet end  max move (sigmas)")
    for tau, d in rows.items():
        for p, (p0, s0, p1, s1, move) in d.items():
            print(f"{tau:>7}  {p}  {p0:10.5g} {s0:10.4g}  {p1:10.5g} {s1:10.4g}  {move:8.2f}")
    for p, (p0, s0, p1, s1, move) in rows["1.0e6"].items():
        assert move <= MAX_DRIFT_SIGMAS, f"{p} drifted {move:.2f} sigmas in the quiet part"
        assert abs(p1 - p0) <= MAX_DRIFT_FRACTION * abs(p0), f"{p}: {p0} -> {p1}"
    # The Markov model bounds the parameter variance by the prior's (its steady state), for
    # every time constant: no covariance wind-up however long the quiet part.
    prior = {"A12": 10.0, "A13": 0.5}
    for tau, d in rows.items():
        for p, v in d.items():
            assert v[3] <= prior[p] * (1 + 1e-9), (tau, p, v[3])
