"""Tests of ufss.identify and the fig10 / identify / identify-study commands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ufss
from ufss import cli
from ufss.errors import UfssError
from ufss.identify import IdentificationResult, identify, model_path, simulate_log

MODEL = model_path("ufss_depth")
TRUTH = {"A12": -8.043377, "A13": -0.319678}
MY_COMMANDS = ("fig10", "identify", "identify_study")


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("ident") / "log.csv"
    simulate_log(MODEL, p, duration_s=900.0, seed=5)
    return p


@pytest.fixture()
def run_cli(monkeypatch: pytest.MonkeyPatch):
    # Only this area's commands, so the test does not depend on other areas' modules.
    monkeypatch.setattr(cli, "COMMANDS", MY_COMMANDS)
    return cli.main


def test_commands_are_registered() -> None:
    for name in MY_COMMANDS:
        assert name in cli.COMMANDS
    assert ufss.identify is identify


def test_identify_from_path_and_dataframe_agree(log_csv: Path) -> None:
    res = identify(log_csv, MODEL)
    assert isinstance(res, IdentificationResult)
    assert res.names == ["A12", "A13"]
    for n, t in TRUTH.items():
        assert abs(res.estimate[n] - t) < 0.1 * abs(t)
        assert abs(res.estimate[n] - t) < 3 * res.sigma[n]
    df = pd.read_csv(log_csv)
    df["ignored_extra"] = 1.0
    res2 = identify(df, MODEL)
    for n in TRUTH:
        assert res2.estimate[n] == pytest.approx(res.estimate[n], rel=1e-9)
    h = res.history
    assert list(h.columns) == ["A12", "A12_sigma", "A13", "A13_sigma"]
    assert h.index.name == "t_s"
    assert len(h) == res.raw["rows_used"] == 720
    assert h["A12"].iloc[0] == pytest.approx(0.0, abs=0.5)
    assert h["A12_sigma"].iloc[-1] < h["A12_sigma"].iloc[0] / 10
    assert res.covariance.shape == (2, 2)
    assert set(res.fit["prediction"]["holdout"]) == {"depth", "pitch", "pitch_rate"}
    assert res.fit["prediction"]["holdout"]["pitch"] > 50.0


def test_dataframe_nan_output_is_missing_and_rejections_reported(tmp_path: Path) -> None:
    d = simulate_log(MODEL, None, duration_s=600.0, seed=9, wild_output="depth", wild_fraction=0.05)
    df = pd.DataFrame(
        {
            "t_s": d["t"],
            "elevator_deg": d["u"]["elevator"],
            "depth_ft": d["z"]["depth"],
            "pitch_deg": d["z"]["pitch"],
            "pitch_rate_dps": d["z"]["pitch_rate"],
        }
    )
    df.loc[::10, "pitch_deg"] = np.nan
    res = identify(df, MODEL, holdout=0.0)
    n_wild = int(np.sum(d["wild"]))
    assert n_wild > 10
    assert res.rejected_by_output["depth"] >= n_wild
    for n, t in TRUTH.items():
        assert abs(res.estimate[n] - t) < 0.1 * abs(t)
    ungated = identify(df, MODEL, holdout=0.0, gate_sigma=None)
    assert ungated.rejected == 0


def test_plot_returns_figure(log_csv: Path, tmp_path: Path) -> None:
    res = identify(log_csv, MODEL)
    fig = res.plot(truth=TRUTH, path=tmp_path / "p.png")
    assert len(fig.axes) == 2
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_bad_options_and_inputs() -> None:
    with pytest.raises(UfssError, match="allowed"):
        identify("nope.csv", MODEL, colour="red")
    with pytest.raises(UfssError, match="nope.csv: no such log file"):
        identify("nope.csv", MODEL)
    with pytest.raises(UfssError, match="scheme `x`"):
        identify({"t_s": [0.0]}, MODEL, scheme="x")
    with pytest.raises(UfssError, match="missing input column for `elevator`"):
        identify({"t_s": [0.0, 1.0]}, MODEL)


def test_cli_identify_writes_outputs(run_cli, log_csv: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "o"
    assert run_cli(["identify", str(log_csv), "--model", str(MODEL), "--out", str(out)]) == 0
    doc = json.loads((out / "estimate.json").read_text())
    assert set(doc["parameters"]) == {"A12", "A13"}
    assert set(doc["parameters"]["A12"]) == {"estimate", "sigma", "sigma_base", "sigma_rate",
                                             "sigma_filter"}
    # The reported sigma is the robust one: never below the filter's.
    assert doc["uncertainty"] == "robust"
    for p in doc["parameters"].values():
        assert p["sigma"] >= p["sigma_filter"] > 0
    assert doc["robust"]["method"] == "max(filter, sandwich)"
    assert doc["rejected"] >= 0 and "fit" in doc
    hist = pd.read_csv(out / "history.csv")
    assert list(hist.columns) == ["t_s", "A12", "A12_sigma", "A13", "A13_sigma"]
    assert (out / "identify.png").is_file()
    printed = capsys.readouterr().out
    assert "A12" in printed and "fit %" in printed
    # the per-measurement EKF baseline through the same interface
    out2 = tmp_path / "o2"
    args = ["identify", str(log_csv), "--model", str(MODEL), "--out", str(out2)]
    assert run_cli(args + ["--scheme", "per_measurement", "--no-plot"]) == 0
    doc2 = json.loads((out2 / "estimate.json").read_text())
    assert doc2["options"]["scheme"] == "per_measurement"
    assert doc2["parameters"]["A12"]["estimate"] != doc["parameters"]["A12"]["estimate"]


def _cell(text: str, line: int, col: int, value: str) -> str:
    """Replace the cell at 1-based (line, column) of CSV text."""
    lines = text.split("\n")
    cells = lines[line - 1].split(",")
    cells[col - 1] = value
    lines[line - 1] = ",".join(cells)
    return "\n".join(lines)


@pytest.mark.parametrize(
    "edit, needles",
    [
        (lambda s: s.replace("pitch_rate_dps", "pitch_rate_xyz", 1), ["line 1", "pitch_rate_dps"]),
        (lambda s: _cell(s, 5, 2, "abc"), ["line 5", "column 2", "`abc`"]),
        (lambda s: _cell(s, 5, 2, "nan"), ["line 5", "NaN"]),
        (lambda s: _cell(s, 5, 1, "1"), ["line 5", "does not increase"]),
    ],
)
def test_cli_bad_log_exits_2_and_writes_nothing(
    run_cli, log_csv: Path, tmp_path: Path, capsys, edit, needles
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(edit(log_csv.read_text()))
    out = tmp_path / "o"
    assert run_cli(["identify", str(bad), "--model", str(MODEL), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err
    for n in needles:
        assert n in err, err
    assert not out.exists()
    assert not any(p.name.startswith(".ufss-") for p in tmp_path.iterdir())


def test_cli_bad_model_names_key(run_cli, log_csv: Path, tmp_path: Path, capsys) -> None:
    text = MODEL.read_text()
    cases = [
        (text.replace("gate_sigma = 4.0", "gate_sigma = 4.0\ngate = 3"), ["unknown field `gate`", ": identifier.gate: unknown field"]),
        (text.replace("[parameters.A13]", "[parameters.A16]"), ["parameters.A16", "not an entry"]),
        (text.replace("[0.0, 0.0, 0.0, 0.0, 1.0],\n  [0.0, 0.0, 1.0", "[0.0, 0.0, 1.0], \n  [0.0, 0.0, 1.0"), [": H: ", "3 x 5"]),
    ]
    for i, (t, needles) in enumerate(cases):
        m = tmp_path / f"m{i}.toml"
        m.write_text(t)
        out = tmp_path / f"o{i}"
        assert run_cli(["identify", str(log_csv), "--model", str(m), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"m{i}.toml" in err
        for n in needles:
            assert n in err, err
        assert not out.exists()


def test_cli_fig10(run_cli, tmp_path: Path, capsys) -> None:
    out = tmp_path / "f"
    assert run_cli(["fig10", "--out", str(out), "--duration", "300s"]) == 0
    for f in ("fig10.png", "fig10_history.csv", "fig10_3param.png", "fig10_3param_history.csv"):
        assert (out / f).is_file()
    s = json.loads((out / "fig10.json").read_text())
    two = s["fig10"]
    assert two["truth"] == [TRUTH["A12"], TRUTH["A13"]]
    assert two["convergence_s"] is not None and two["convergence_s"] <= 300
    assert all(abs(e) < 0.1 for e in two["final_relative_error"])
    h = pd.read_csv(out / "fig10_history.csv")
    assert h["A12"].iloc[0] == pytest.approx(0.0, abs=0.5)
    assert "converged" in capsys.readouterr().out


def test_cli_identify_study_small(run_cli, tmp_path: Path) -> None:
    out = tmp_path / "s"
    args = ["identify-study", "--out", str(out), "--seeds", "5", "--wild-seeds", "2"]
    assert run_cli(args + ["--fig10-seeds", "2", "--hours", "0.25"]) == 0
    doc = json.loads((out / "study.json").read_text())
    assert doc["consistency"]["seeds"] == 5
    assert 0.0 < doc["consistency"]["nees_mean"] < 20.0
    assert "batch U-D, gated" in doc["wild_points"]["runs"]
    assert (out / "study.md").read_text().startswith("# Identifier study")


def test_word_length_and_covariance_baselines_share_the_interface(log_csv: Path) -> None:
    ref = identify(log_csv, MODEL)
    for opts in ({"dtype": "f32"}, {"covariance": "conventional"}, {"covariance": "joseph", "dtype": "f32"}):
        r = identify(log_csv, MODEL, **opts)
        for n in TRUTH:
            assert r.estimate[n] == pytest.approx(ref.estimate[n], rel=1e-3), opts
    ekf = identify(log_csv, MODEL, scheme="per_measurement")
    for n, t in TRUTH.items():
        assert abs(ekf.estimate[n] - t) < 0.1 * abs(t)


def test_dataframe_with_non_numeric_extra_column(log_csv: Path) -> None:
    df = pd.read_csv(log_csv)
    df["note"] = "dive"
    res = identify(df, MODEL)
    assert set(res.estimate) == {"A12", "A13"}
    df2 = df.drop(columns=["pitch_deg"]).assign(pitch_deg="x")
    with pytest.raises(UfssError, match="not numeric, ignored: .*pitch_deg"):
        identify(df2, MODEL)


def test_trim_mean_removes_offsets(log_csv: Path) -> None:
    df = pd.read_csv(log_csv)
    off = df.assign(
        depth_ft=df["depth_ft"] + 300.0,
        pitch_deg=df["pitch_deg"] - 1.5,
        elevator_deg=df["elevator_deg"] + 2.0,
    )
    res = identify(off, MODEL, trim="mean")
    for n, t in TRUTH.items():
        assert abs(res.estimate[n] - t) < 0.1 * abs(t)
    raw = identify(off, MODEL)  # the offsets act as unmodelled inputs
    assert abs(raw.estimate["A13"] - TRUTH["A13"]) > 0.5 * abs(TRUTH["A13"])
    with pytest.raises(UfssError, match="trim `median`"):
        identify(off, MODEL, trim="median")


def test_half_rate_columns_hold_inputs_and_drop_outputs_per_segment() -> None:
    from ufss.identify import half_rate_columns

    cols = {"t_s": np.arange(7.0), "segment": np.array([0, 0, 0, 1, 1, 1, 1], float),
            "elevator_deg": np.arange(10.0, 17.0), "depth_ft": np.arange(20.0, 27.0)}
    h = half_rate_columns(cols, ["elevator"], ["depth"])
    # Segment 1 starts at row 3: its own rows 0, 2 are kept (global 3, 5).
    assert h["elevator_deg"].tolist() == [10, 10, 12, 13, 13, 15, 15]
    assert np.isnan(h["depth_ft"]).tolist() == [False, True, False, False, True, False, True]
    assert h["t_s"].tolist() == cols["t_s"].tolist() and cols["depth_ft"][1] == 21  # a copy
    # With the linear hold: the odd rows interpolate between the rows kept; a segment's last
    # row (global 6) is held.
    h = half_rate_columns(cols, ["elevator"], ["depth"], "linear")
    assert h["elevator_deg"].tolist() == [10, 11, 12, 13, 14, 15, 15]
    # A strict log's gap (no segment column) restarts the parity like a segment.
    gap = {"t_s": np.array([0.0, 1, 2, 10, 11, 12, 13]), "elevator_deg": np.arange(10.0, 17.0),
           "depth_ft": np.arange(20.0, 27.0)}
    h = half_rate_columns(gap, ["elevator"], ["depth"])
    assert h["elevator_deg"].tolist() == [10, 10, 12, 13, 13, 15, 15]


def test_rate_check_quiet_on_a_slow_input_warns_on_a_fast_one(tmp_path: Path) -> None:
    from ufss.identify import rate_term

    log = tmp_path / "log.csv"
    simulate_log("ufss_depth", log, duration_s=900.0, seed=5)  # 60 s square wave
    r = identify(log, "ufss_depth", resample=True)  # the default: the check runs
    rc = r.diagnostics["rate_check"]
    assert not rc["sensitive"] and "rate_sensitive" not in [w["code"] for w in r.warnings]
    for n, d in rc["parameters"].items():
        assert d["z"] < 3 and d["sigma_rate"] == rate_term(d["shift"], d["shift_sigma"])
        assert r.sigma[n] == pytest.approx(np.hypot(r.sigma_base[n], r.sigma_rate[n]))
        assert d["extrapolated"] == pytest.approx(2 * r.estimate[n] - d["half_rate"])
    # A PRBS switching every row: held over two rows at half rate it is a different input.
    simulate_log("ufss_depth", log, duration_s=900.0, seed=5, excitation="prbs")
    r = identify(log, "ufss_depth", resample=True)
    assert r.diagnostics["rate_check"]["sensitive"]
    w = [w for w in r.warnings if w["code"] == "rate_sensitive"]
    assert len(w) == 1 and w[0]["numbers"]["z"] > 3
    assert r.to_json()["rate_check"]["sensitive"] is True
    assert r.sigma["A12"] > 1.5 * r.sigma_base["A12"]
    # That input really is held at the row rate: declared so, the zero-order hold is kept
    # and the check, which would change a known input, is not run (said why).
    d = identify(log, "ufss_depth", input_hold="zero")
    assert "declared held at the row rate" in d.diagnostics["rate_check"]["skipped"]
    assert d.sigma == d.sigma_base and d.sigma_rate == {} and d.estimate == r.estimate
    assert "rate_sensitive" not in [w["code"] for w in d.warnings]
    assert "as command line says" in d.log.summary


def test_rate_term_is_the_shift_beyond_its_statistics() -> None:
    from ufss.identify import rate_term

    assert rate_term(0.5, 1.0) == 0.0 and rate_term(-0.5, 1.0) == 0.0
    assert rate_term(5.0, 3.0) == pytest.approx(4.0) and rate_term(-5.0, 3.0) == pytest.approx(4.0)


def _fast_command_log(tmp_path: Path, seed: int) -> Path:
    """A 1 Hz log of a vehicle flown with a multisine command changing every 0.2 s: each
    row carries the command at that time, which is not the command held until the next."""
    import re

    fine = tmp_path / "fine.toml"
    fine.write_text(re.sub(r"fine_steps = \d+", "fine_steps = 25", MODEL.read_text()))
    simulate_log(fine, tmp_path / "fast.csv", duration_s=900.0, seed=seed,
                 excitation="multisine")
    out = tmp_path / f"log{seed}.csv"
    pd.read_csv(tmp_path / "fast.csv").iloc[::5].to_csv(out, index=False)  # t = 0, 1, 2 s ...
    return out


def test_rate_check_detects_a_command_sampled_from_a_faster_one(tmp_path: Path) -> None:
    log = _fast_command_log(tmp_path, 2)
    r = identify(log, MODEL)  # the strict reader: the check runs there too
    assert "rate_sensitive" in [w["code"] for w in r.warnings]
    assert r.diagnostics["status"] == "warnings"
    assert r.sigma["A12"] > 2 * r.sigma_base["A12"] and r.sigma["A13"] > 2 * r.sigma_base["A13"]
    off = identify(log, MODEL, rate_check="off")
    assert off.sigma == off.sigma_base and "rate_check" not in off.diagnostics
    # When the half-rate identification locks out, nothing is added and a warning says so.
    r = identify(_fast_command_log(tmp_path, 1), MODEL)
    assert "locked out" in r.diagnostics["rate_check"]["error"]
    assert "rate_unchecked" in [w["code"] for w in r.warnings] and r.sigma == r.sigma_base


def test_rate_check_skipped_on_a_short_log_and_bad_values(tmp_path: Path) -> None:
    log = tmp_path / "short.csv"
    simulate_log(MODEL, log, duration_s=200.0, seed=5)
    r = identify(log, MODEL)
    assert "fewer than the 200 needed" in r.diagnostics["rate_check"]["skipped"]
    assert identify(log, MODEL, rate_check=True).diagnostics["rate_check"].get("parameters")
    for bad in ("sometimes", "", "ON"):
        with pytest.raises(UfssError, match=r"rate_check .*: allowed auto, on, off"):
            identify(log, MODEL, rate_check=bad)


def test_cli_rate_check(run_cli, log_csv: Path, tmp_path: Path, capsys) -> None:
    args = ["identify", str(log_csv), "--model", str(MODEL), "--no-plot"]
    for extra, ran in [([], True), (["--rate-check"], True), (["--rate-check", "off"], False),
                       (["--no-rate-check"], False), (["--rate-check", "auto"], True)]:
        out = tmp_path / f"o{len(extra)}{ran}"
        assert run_cli(args + extra + ["--out", str(out)]) == 0
        doc = json.loads((out / "estimate.json").read_text())
        printed = capsys.readouterr().out
        assert ("rate_check" in doc) is ran and ("rate check (the log at half" in printed) is ran
        if ran:
            assert set(doc["rate_check"]["parameters"]) == {"A12", "A13"}
            assert doc["rate_check"]["sensitive"] is False  # the 60 s square wave
            assert "(+) rate" in printed and "sigma_rate" in doc["parameters"]["A12"]
        else:
            assert "sigma_rate" not in doc["parameters"]["A12"]
    out = tmp_path / "declared"
    assert run_cli(args + ["--input-hold", "zero", "--out", str(out)]) == 0
    assert "rate check: not run (the input is declared held" in capsys.readouterr().out
    for bad in (["--rate-check", "sometimes"], ["--rate-check", "on", "--no-rate-check"]):
        o = tmp_path / "bad"
        assert run_cli(args + bad + ["--out", str(o)]) == 2 and not o.exists()
        assert "--rate-check" in capsys.readouterr().err


def test_cli_input_hold_linear(run_cli, log_csv: Path, tmp_path: Path) -> None:
    out = tmp_path / "o"
    args = ["identify", str(log_csv), "--model", str(MODEL), "--no-plot", "--out", str(out)]
    assert run_cli(args + ["--input-hold", "linear"]) == 0
    doc = json.loads((out / "estimate.json").read_text())
    assert "first-order hold" in " ".join(doc["import"]["summary"])
    assert doc["import"]["options"]["input_hold"] == "linear"
