"""Tests of ufss.logs: reading logs in their own shape, the column map and its expressions,
units, resampling, gaps, segments and several logs, and every bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ufss
from ufss import cli, logs
from ufss.errors import UfssError
from ufss.identify import identify, model_path, simulate_log

MODEL = model_path("ufss_depth")  # dt = 1 s; elevator deg; depth ft, pitch deg, pitch_rate deg/s
FT = 0.3048


def raw_log(n: int = 400, seed: int = 0, jitter: bool = True) -> pd.DataFrame:
    """A log in its own shape: metres, radians, two elevator halves, jittered 0.5 s times."""
    rng = np.random.default_rng(seed)
    dt = rng.choice([0.4, 0.6], n) if jitter else np.full(n, 0.5)
    t = 100.0 + np.concatenate([[0.0], np.cumsum(dt[:-1])])
    return pd.DataFrame({
        "stamp": t,
        "port": np.sign(np.sin(2 * np.pi * t / 60.0)),
        "stbd": np.sign(np.sin(2 * np.pi * t / 60.0)) + 0.2,
        "depth_m": 30.0 + np.sin(t / 10.0),
        "pitch_rad": 0.01 * np.cos(t / 10.0),
    })


MAP = "time=stamp:s,elevator=0.5*(port+stbd):deg,depth=depth_m:m,pitch=pitch_rad:rad"


# --- expressions ------------------------------------------------------------------------------

def test_expressions_evaluate_and_refuse_everything_else() -> None:
    cols = {"a": np.array([1.0, -2.0]), "b c": np.array([3.0, 4.0])}
    e = logs.parse_expression("0.5*(a + `b c`) - -abs(a) + max(a, 0) / 2")
    assert e.names == ("a", "b c")
    np.testing.assert_allclose(e.evaluate(cols), [0.5 * 4 + 1 + 0.5, 0.5 * 2 + 2 + 0.0])
    for bad, what in [
        ("__import__('os')", "call"), ("a.real", "attribute"), ("a[0]", "subscript"),
        ("a ** 2", "operator"), ("'x'", "'x'"), ("lambda: 1", "lambda"), ("_x", "underscore"),
        ("open(a)", "call"), ("abs(a, a)", "2 arguments"), ("a > 1", "compare"),
    ]:
        with pytest.raises(UfssError, match=what):
            logs.parse_expression(bad)
    with pytest.raises(UfssError, match=r"'a \+', column \d+: does not parse"):
        logs.parse_expression("a +")


def test_conditions_with_units() -> None:
    cond = logs.parse_expression("depth > 2m and not rpm < 100", condition=True)
    v = cond.evaluate({"depth": np.array([5.0, 7.0, 7.0]), "rpm": np.array([200.0, 200, 50])},
                      {"depth": "ft", "rpm": None})
    np.testing.assert_array_equal(v, [0.0, 1.0, 0.0])  # 2 m = 6.56 ft
    bad = logs.parse_expression("depth > 2deg", condition=True)
    with pytest.raises(UfssError, match="2deg is a angle, depth is in ft"):
        bad.evaluate({"depth": np.ones(2)}, {"depth": "ft"})
    with pytest.raises(UfssError, match="whose unit is not known"):
        logs.parse_expression("x > 2m", condition=True).evaluate({"x": np.ones(2)}, {"x": None})
    assert logs.parse_expression("x > 1e3", condition=True).evaluate(
        {"x": np.array([2e3])}).tolist() == [1.0]


# --- the map and log-format files ------------------------------------------------------------

def test_map_parsing() -> None:
    m = logs.parse_map("depth=depth_m:m, elevator=0.5*(max(p, s)+min(p, s)):deg,pitch_rate=")
    assert [e.signal for e in m] == ["depth", "elevator", "pitch_rate"]
    assert m[0].unit == "m" and m[1].unit == "deg" and m[2].expression is None
    assert m[1].expression is not None and m[1].expression.names == ("p", "s")
    for bad, needle in [("depth", "signal=EXPR:unit"), ("depth=d:furlong", "furlong"),
                        ("depth=d:m,depth=e:m", "mapped twice"), ("depth=(d:m", "does not parse")]:
        with pytest.raises(UfssError, match=needle):
            logs.parse_map(bad)


def test_format_file_is_strict(tmp_path: Path) -> None:
    f = tmp_path / "f.toml"
    f.write_text('time = "stamp:s"\ngap = "3s"\nsegments = ["10s:20s"]\n[map]\ndepth = "d:m"\n')
    fmt = logs.read_format(f)
    assert fmt.gap_s == 3.0 and fmt.segments == ((10.0, 20.0),)
    assert [e.signal for e in fmt.map] == ["time", "depth"]
    f.write_text('tiem = "stamp:s"\n')
    with pytest.raises(UfssError, match=r"f.toml: unknown key\(s\) tiem; allowed: description"):
        logs.read_format(f)
    f.write_text('gap = 3\n')
    with pytest.raises(UfssError, match="f.toml: gap: a time with unit"):
        logs.read_format(f)
    assert logs.read_format("telemetry").map[1].signal == "elevator"


# --- resampling ------------------------------------------------------------------------------

def test_resampling_holds_inputs_and_interpolates_outputs() -> None:
    df = raw_log()
    log = logs.load(df, MODEL, map=MAP)
    t = log.time_s
    assert t[0] == 0.0 and np.allclose(np.diff(t), 1.0)  # from the first row, on Dt = 1 s
    raw_t = df["stamp"].to_numpy() - 100.0
    # Inputs: the last command at or before each grid time (zero-order hold).
    idx = np.searchsorted(raw_t, t, side="right") - 1
    want_u = (0.5 * (df["port"] + df["stbd"])).to_numpy()[idx]
    np.testing.assert_array_equal(log.channels["elevator"].values, want_u)
    # Outputs: linear interpolation in the model's unit (ft) where a sample is within Dt/2.
    depth = log.channels["depth"].values
    ok = ~np.isnan(depth)
    assert ok.mean() > 0.95
    want = np.interp(t, raw_t, df["depth_m"].to_numpy()) / FT
    np.testing.assert_allclose(depth[ok], want[ok], rtol=1e-12)
    np.testing.assert_allclose(log.channels["pitch"].values[ok],
                               np.degrees(np.interp(t, raw_t, df["pitch_rad"]))[ok], rtol=1e-12)
    # No pitch-rate channel: not measured.
    assert np.isnan(log.channels["pitch_rate"].values).all()
    assert log.channels["pitch_rate"].source == "not logged"
    assert ("inputs held (zero-order: a row's command until the next row; the default, tested by "
            "the rate check), outputs interpolated within 0.5 s") in log.summary
    assert "not measured (no channel): pitch_rate" in log.summary


def test_slow_outputs_are_left_missing_between_samples() -> None:
    df = raw_log(jitter=False).iloc[::8].reset_index(drop=True)  # a sample every 4 s
    log = logs.load(df, MODEL, map=MAP)
    d = log.channels["depth"].values
    assert 0.2 < np.mean(~np.isnan(d)) < 0.3  # each sample feeds about one 1 s grid point


def test_gaps_split_into_segments_and_short_pieces_are_dropped() -> None:
    df = raw_log(jitter=False)
    df.loc[df.index >= 200, "stamp"] += 30.0  # a 30 s gap
    df = df.drop(index=range(300, 303))       # a 2 s gap (under 5 median intervals: kept)
    log = logs.load(df, MODEL, map=MAP)
    assert log.n_segments == 2
    assert "1 gap > 2.5 s" in log.summary
    start = np.nonzero(np.diff(log.segment))[0][0] + 1
    assert log.time_s[start] == pytest.approx(100.0 + 30.0)  # re-anchored after the gap
    cut = logs.load(df, MODEL, map=MAP, gap=1.2)
    assert cut.n_segments == 3


def test_time_ranges_and_conditions_choose_segments() -> None:
    df = raw_log(jitter=False)
    df["rpm"] = np.where((df["stamp"] > 150) & (df["stamp"] < 220), 0.0, 500.0)
    log = logs.load(df, MODEL, map=MAP, segments=["10s:120s"])
    assert log.time_s[0] == 10.0 and log.time_s[-1] <= 120.0
    log = logs.load(df, MODEL, map=MAP, where=["rpm > 100"])
    assert log.n_segments == 2
    log = logs.load(df, MODEL, map=MAP, where=["depth > 30m"])  # depth in the map: unit-aware
    assert log.n_segments > 1
    both = logs.load(df, MODEL, map=MAP, segments=["0s:50s", "100s:150s"])
    assert both.n_segments == 2


def test_minutes_and_datetime_times_and_delimiters(tmp_path: Path) -> None:
    df = raw_log(jitter=False)
    p = tmp_path / "semi.txt"
    d2 = df.assign(minutes=df["stamp"] / 60.0).drop(columns="stamp")
    d2.to_csv(p, sep=";", index=False)
    a = logs.load(p, MODEL, map=MAP.replace("stamp:s", "minutes:min"))
    w = tmp_path / "ws.dat"
    w.write_text(df.to_string(index=False))
    b = logs.load(w, MODEL, map=MAP)
    np.testing.assert_allclose(a.channels["depth"].values, b.channels["depth"].values,
                               rtol=1e-5, equal_nan=True)
    d3 = df.assign(stamp=pd.Timestamp("2016-06-22") + pd.to_timedelta(df["stamp"], unit="s"))
    c = logs.load(d3, MODEL, map=MAP.replace("stamp:s", "stamp"))
    np.testing.assert_allclose(c.channels["depth"].values, b.channels["depth"].values,
                               rtol=1e-5, equal_nan=True)
    iso = tmp_path / "iso.csv"
    d3.assign(stamp=d3["stamp"].dt.strftime("%Y-%m-%dT%H:%M:%S.%f")).to_csv(iso, index=False)
    e = logs.load(iso, MODEL, map=MAP.replace("stamp:s", "stamp"))
    np.testing.assert_allclose(e.channels["depth"].values, c.channels["depth"].values,
                               rtol=1e-9, equal_nan=True)


def test_parquet_round_trip(tmp_path: Path) -> None:
    df = raw_log()
    p = tmp_path / "log.parquet"
    df.to_parquet(p)
    a = logs.load(p, MODEL, map=MAP)
    b = logs.load(df, MODEL, map=MAP)
    np.testing.assert_array_equal(a.channels["depth"].values, b.channels["depth"].values)


def test_telemetry_file_with_the_shipped_format(tmp_path: Path) -> None:
    from ufss.run import run
    from ufss.telemetry import file_frame

    res = run("survey", duration=120.0, progress=False)
    p = tmp_path / "telemetry.parquet"

    file_frame(res).to_parquet(p)
    log = logs.load(p, MODEL, format="telemetry")
    assert log.channels["elevator"].source == "elevator=elevator_cmd_deg:deg"
    assert np.isnan(log.channels["pitch_rate"].values).all()
    t = file_frame(res)["time_s"].to_numpy()
    np.testing.assert_allclose(log.channels["depth"].values[:5],
                               file_frame(res)["depth_ft"].to_numpy()[:5])
    assert log.time_s[-1] == pytest.approx(t[-1] - t[0])
    # The CCS holds its command over each cycle and logs a row per cycle: the format declares
    # the zero-order hold, so it is kept and the rate check (halving) is not run.
    assert log.input_hold == "zero" and log.input_hold_declared
    assert log.input_hold_source == "telemetry" and "as telemetry says" in log.summary
    r = ufss.identify(p, MODEL, format="telemetry", trim="mean", uncertainty="filter")
    assert "as telemetry says" in r.diagnostics["rate_check"]["skipped"]
    assert r.sigma == r.sigma_base


# --- identification through the import path -------------------------------------------------

@pytest.fixture(scope="module")
def sim_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("logs") / "sim.csv"
    simulate_log(MODEL, p, duration_s=900.0, seed=5)
    return p


def test_on_grid_log_through_the_import_path_gives_the_same_estimate(sim_csv: Path) -> None:
    strict = identify(sim_csv, MODEL)
    resampled = identify(sim_csv, MODEL, resample=True)
    for n in strict.names:
        assert resampled.estimate[n] == pytest.approx(strict.estimate[n], rel=1e-12)
    assert resampled.log is not None and resampled.log.n_segments == 1


def test_several_logs_are_segments_with_parameters_carried(tmp_path: Path, sim_csv: Path) -> None:
    other = tmp_path / "other.csv"
    # Short: this model's parameter noise (tau_s) forgets a prior within a few hundred seconds.
    simulate_log(MODEL, other, duration_s=150.0, seed=6)
    a = identify(sim_csv, MODEL, resample=True, holdout=0.0)
    b = identify(other, MODEL, resample=True, holdout=0.0)
    ab = identify([sim_csv, other], MODEL, holdout=0.0)
    assert ab.log.n_segments == 2
    for n in a.names:
        assert ab.sigma_base[n] < min(a.sigma_base[n], b.sigma_base[n])  # statistical
    h = ab.history
    assert h[a.names[0]].iloc[899] == a.estimate[a.names[0]]  # first segment = first log
    # Each segment is also identified alone, and the two agree (same vehicle).
    cons = ab.diagnostics["consistency"]
    assert [s["rows"] for s in cons["segments"]] == [900, 150]
    assert cons["consistent"] and cons["dof"] == 2
    assert "inconsistent" not in {w["code"] for w in ab.warnings}


def test_segments_of_different_vehicles_are_flagged(tmp_path: Path, sim_csv: Path) -> None:
    """A second log from a vehicle with A12 25 % smaller: identified together, the segments
    alone disagree far beyond their sigmas and the run says so."""
    other_model = tmp_path / "other.toml"
    text = MODEL.read_text()
    assert "-8.043377" in text
    other_model.write_text(text.replace("-8.043377", "-6.0"))
    other = tmp_path / "other.csv"
    simulate_log(other_model, other, duration_s=600.0, seed=6)
    ab = identify([sim_csv, other], MODEL, holdout=0.0)
    cons = ab.diagnostics["consistency"]
    assert not cons["consistent"] and cons["sigma_scale"] > 3, cons
    alone = [s["estimate"]["A12"] for s in cons["segments"]]
    assert alone[0] == pytest.approx(-8.04, rel=0.03) and alone[1] == pytest.approx(-6.0, rel=0.05)
    msg = next(w["message"] for w in ab.warnings if w["code"] == "inconsistent")
    assert "2 segments identified alone disagree" in msg
    assert ab.diagnostics["status"] == "warnings"


# --- bad input -------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, needles", [
    (dict(map="time=stamp:s,elevator=nosuch:deg"), ["no column 'nosuch'", "stamp, port"]),
    (dict(map="time=stamp:s,elevator=port+:deg"), ["elevator", "does not parse"]),
    (dict(map=MAP.replace("depth_m:m", "depth_m:deg")),
     ["depth=depth_m:deg", "unit deg is a angle", "depth is a length", "allowed: m, ft, nmi"]),
    (dict(map=MAP + ",heading=port:deg"), ["'heading' is not a signal", "allowed: time"]),
    (dict(map=MAP, segments=["2h:3h"]), ["no rows in the requested segment", "covers 0 to"]),
    (dict(map="time=stamp:s,elevator=port:deg,depth=,pitch="), ["no output", "depth, pitch, pitch_rate"]),
    (dict(map="time=stamp:deg," + MAP[13:]), ["'stamp'", "not a time unit"]),
    (dict(map=MAP, where=["nosuch > 1"]), ["where 'nosuch > 1'", "no column or signal"]),
    (dict(map=MAP, delimiter=";;"), ["one character"]),
])
def test_bad_input_is_one_clear_error(tmp_path: Path, kwargs: dict, needles: list[str]) -> None:
    p = tmp_path / "raw.csv"
    raw_log().to_csv(p, index=False)
    with pytest.raises(UfssError) as exc:
        logs.load(p, MODEL, **kwargs)
    msg = str(exc.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, msg


def test_bad_rows_name_the_line(tmp_path: Path) -> None:
    p = tmp_path / "raw.csv"
    df = raw_log(jitter=False)
    df.loc[5, "stamp"] = df.loc[3, "stamp"]
    df.to_csv(p, index=False)
    with pytest.raises(UfssError, match=r"raw.csv: line 7: time .* does not increase"):
        logs.load(p, MODEL, map=MAP)
    # Comment and blank lines count: the line named is the file's line.
    body = p.read_text().splitlines()
    text = "# logged by the vehicle\n# units: ms, m, rad\n" + body[0] + "\n" + "\n".join(
        body[1:4]) + "\n\n# a note in the middle\n" + "\n".join(body[4:]) + "\n"
    p.write_text(text)
    lines = text.splitlines()
    bad = 11  # two comments, the header, three rows, a blank line, a comment, two rows
    assert lines[bad - 1] == body[6]
    with pytest.raises(UfssError, match=rf"raw.csv: line {bad}: time .* does not increase"):
        logs.load(p, MODEL, map=MAP)
    df = raw_log(jitter=False).assign(depth_m=np.nan)
    df["pitch_rad"] = np.nan
    with pytest.raises(UfssError, match="every output sample is missing"):
        logs.load(df, MODEL, map=MAP)


def test_cli_identify_with_map_writes_outputs_and_bad_map_writes_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(cli, "COMMANDS", ("identify",))
    p = tmp_path / "raw.csv"
    d = simulate_log(MODEL, None, duration_s=600.0, seed=3)
    pd.DataFrame({"time": d["t"] * 1000.0, "elev": d["u"]["elevator"],
                  "depth_m": d["z"]["depth"] * FT, "pitch": d["z"]["pitch"]}).to_csv(
        p, sep="\t", index=False)
    out = tmp_path / "o"
    args = ["identify", str(p), "--model", str(MODEL), "--map",
            "time=time/1000:s,elevator=elev:deg,depth=depth_m:m,pitch=pitch:deg",
            "--no-plot", "--out", str(out)]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    assert "raw.csv: 600 rows" in text and "not measured (no channel): pitch_rate" in text
    doc = json.loads((out / "estimate.json").read_text())
    assert doc["import"]["channels"]["depth"]["source"] == "depth=depth_m:m"
    bad = tmp_path / "o2"
    assert cli.main(args[:5] + ["time=time/1000:s,elevator=nope:deg", "--out", str(bad)]) == 2
    assert "no column 'nope'" in capsys.readouterr().err
    assert not bad.exists()
    # --delay with the import options, and the reported sigmas.
    delayed = tmp_path / "o3"
    assert cli.main(args[:-1] + [str(delayed), "--delay", "1.5s"]) == 0
    text = capsys.readouterr().out
    assert "input delay: 1.5 s = 1.5 fine step(s) of 1 s" in text
    assert "= robust" in text and "(+) rate" in text and "filter sigma" in text
    doc = json.loads((delayed / "estimate.json").read_text())
    assert doc["delay"]["steps"] == 1.5 and doc["uncertainty"] == "robust"
    # A strict log with a gap cannot be delayed by rows: one line, nothing written.
    gap = tmp_path / "gap.csv"
    pd.read_csv(p, sep="\t").assign(t_s=lambda f: f["time"] / 1000.0).rename(columns={
        "elev": "elevator_deg", "pitch": "pitch_deg"}).drop(index=range(100, 110)).assign(
        depth_ft=lambda f: f["depth_m"] / FT).to_csv(gap, index=False)
    nope = tmp_path / "o4"
    assert cli.main(["identify", str(gap), "--model", str(MODEL), "--delay", "auto",
                     "--out", str(nope)]) == 2
    err = capsys.readouterr().err
    assert "delay: needs one row every Dt = 1 s" in err and "resample" in err
    assert not nope.exists()


def test_the_shipped_glider_example() -> None:
    """The tutorial on real data (docs/identifier.md): the Slocum glider's heading."""
    res = identify("glider_comet", "glider_heading", format="glider_comet", trim="mean",
                   gate_sigma=None)
    assert res.log.n_segments >= 10  # one per dive/climb between surfacings
    assert np.isnan(res.log.channels["yaw_rate"].values).all()  # not logged by the glider
    # A stable yaw mode and a fin and a bank that both turn the glider the same way.
    assert res.estimate["A11"] < 0 and res.estimate["B11"] > 0 and res.estimate["B12"] > 0
    assert res.fit["prediction"]["holdout"]["heading"] > 0.0
    assert "provenance" in (Path(logs.__file__).parent / "data" / "logs" /
                            "glider_comet.LICENSE").read_text()


def test_validate_takes_the_import_options(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """``ufss validate`` reads a log in its own shape like ``identify`` (shared options), and
    the same fixed model scores the same through the strict reader and through ufss.logs."""
    log = tmp_path / "log.csv"
    simulate_log(model_path("ufss_depth"), log, duration_s=300.0, seed=3)
    strict, imported = tmp_path / "strict", tmp_path / "imported"
    assert cli.main(["validate", str(log), "--model", "ufss_depth", "--no-plot",
                     "--out", str(strict)]) == 0
    assert cli.main(["validate", str(log), "--model", "ufss_depth", "--no-plot", "--resample",
                     "--out", str(imported)]) == 0
    out = capsys.readouterr().out
    assert "inputs held (zero-order" in out  # the import says what it did
    a = json.loads((strict / "estimate.json").read_text())["fit"]
    b = json.loads((imported / "estimate.json").read_text())["fit"]
    assert a["simulation"]["used"] == pytest.approx(b["simulation"]["used"], rel=1e-9)
    bad = tmp_path / "bad"
    assert cli.main(["validate", str(log), "--model", "ufss_depth", "--resample",
                     "--column", "elevator_deg=elevator_deg", "--out", str(bad)]) == 2
    assert not bad.exists()


def test_linear_input_hold_averages_the_interpolated_command(tmp_path: Path) -> None:
    # A ramp u = t (deg) logged every 0.7 s, onto ufss_depth's 1 s grid: held, the grid row
    # at g takes the last logged value; linear, the mean of the ramp over [g, g + 1) = g + 0.5.
    t = np.round(np.arange(0.0, 60.0, 0.7), 6)
    f = tmp_path / "ramp.csv"
    pd.DataFrame({"t_s": t, "elevator_deg": t, "depth_ft": 0.0, "pitch_deg": 0.0,
                  "pitch_rate_dps": 0.0}).to_csv(f, index=False)
    zero = logs.load(f, "ufss_depth")
    lin = logs.load(f, "ufss_depth", input_hold="linear")
    g = lin.time_s
    held = t[np.searchsorted(t, g + 1e-9, side="right") - 1]
    assert zero.channels["elevator"].values == pytest.approx(held)
    inside = g + 1.0 <= t[-1]
    assert lin.channels["elevator"].values[inside] == pytest.approx(g[inside] + 0.5)
    assert "first-order hold" in lin.summary and "held (zero-order" in zero.summary
    assert lin.channels["depth"].values == pytest.approx(zero.channels["depth"].values,
                                                         nan_ok=True)
    fmt = tmp_path / "f.toml"
    fmt.write_text('input_hold = "linear"\n')
    assert logs.read_format(fmt).input_hold == "linear"
    assert logs.load(f, "ufss_depth", format=fmt).channels["elevator"].values == pytest.approx(
        lin.channels["elevator"].values)
    fmt.write_text('input_hold = "cubic"\n')
    with pytest.raises(UfssError, match=r"f.toml: input_hold: 'cubic': allowed zero, linear"):
        logs.read_format(fmt)
    with pytest.raises(UfssError, match="input_hold: 'cubic': allowed zero, linear"):
        logs.load(f, "ufss_depth", input_hold="cubic")
