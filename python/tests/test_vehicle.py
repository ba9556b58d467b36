"""Python surface of the vehicle simulator: load, trim, linearize, simulate, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import ufss
from ufss.cli import main
from ufss.errors import UfssError
from ufss.vehicle import parse_quantity

KN = 1852.0 / 3600.0
FT = 0.3048
ROOT = Path(__file__).resolve().parents[2]


def test_load_shipped_and_by_path() -> None:
    v = ufss.Vehicle.load("ufss")
    assert v.name == "UFSS"
    w = ufss.Vehicle.load(str(ROOT / "vehicles" / "remus100.toml"))
    assert w.summary()["length_m"] == pytest.approx(1.6)


def test_bad_vehicle_file_names_file_key_and_range(tmp_path: Path) -> None:
    text = (ROOT / "vehicles" / "ufss.toml").read_text().replace("mass_kg = 3616.756", "mass_kg = -1.0")
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(UfssError) as e:
        ufss.Vehicle.load(str(p))
    msg = str(e.value)
    assert "bad.toml" in msg and "mass.mass_kg" in msg and "allowed" in msg


def test_trim_is_equilibrium_and_in_paper_range() -> None:
    t = ufss.Vehicle.load("ufss").trim(5 * KN, 100 * FT)
    assert t.residual <= 1e-9
    assert 100 < t.rpm < 200
    assert t.alpha < 0  # negative angle of attack for the positive buoyancy
    assert t.x.shape == (12,) and t.fins.shape == (4,)


def test_linearize_shapes_and_stable_heading_plane() -> None:
    lin = ufss.Vehicle.load("ufss").linearize(5 * KN, 100 * FT)
    assert lin.A.shape == (12, 12) and lin.B.shape == (12, 5)
    A, B, names = lin.heading_plane()
    assert A.shape == (5, 5) and B.shape == (5,) and names[2] == "r"
    eig = np.linalg.eigvals(A[:4, :4])  # v, p, r, roll (yaw is a pure integrator)
    assert np.all(eig.real < 0)
    Ad, Bd, _ = lin.depth_plane()
    assert Ad.shape == (4, 4) and Bd[1] > 0  # up elevator pitches nose up


def test_simulate_returns_named_signals_with_units_and_pandas() -> None:
    v = ufss.Vehicle.load("ufss")
    res = ufss.simulate(v, {"t": [0.0, 5.0], "rudder": [0.0, np.radians(10.0)]}, duration=60.0,
                        speed=5 * KN, depth=100 * FT, record_every=10)
    assert res.time.shape == (61,)
    assert res.units["depth"] == "m" and res.units["rpm"] == "rpm"
    assert res.signals["yaw"][-1] > np.radians(20)  # positive rudder turns to starboard
    df = res.to_pandas()
    assert list(df.columns) == res.signal_labels and df.attrs["units"]["yaw"] == "rad"
    assert res.states.shape == (12, 61)
    assert res.trim is not None and res.trim.residual <= 1e-9


def test_simulate_hold_trim_stays_put_and_current_moves_it() -> None:
    v = ufss.Vehicle.load("ufss")
    still = ufss.simulate(v, None, duration=100.0, speed=5 * KN, depth=100 * FT, record_every=100)
    assert abs(still.signals["depth"][-1] - 100 * FT) < 1e-3
    drift = ufss.simulate(v, None, duration=100.0, speed=5 * KN, depth=100 * FT, record_every=100,
                          ocean={"current_ned": [0.0, 0.5, 0.0]})
    assert drift.signals["east"][-1] > 0.5 * 100 * 0.9


def test_saturation_is_visible() -> None:
    v = ufss.Vehicle.load("ufss")
    res = ufss.simulate(v, {"t": [0.0], "rudder": [np.radians(24.0)], "rpm": [200.0]},
                        duration=10.0, speed=5 * KN, depth=100 * FT)
    assert res.signals["sat_fin_rate"].max() == 2  # both rudders slewing at their rate limit
    assert res.signals["sat_fin_position"].max() == 0
    assert np.degrees(res.signals["upper_rudder"]).max() <= 25.0 + 1e-9


def test_commands_beyond_the_limits_are_refused() -> None:
    v = ufss.Vehicle.load("ufss")
    with pytest.raises(UfssError, match="upper_rudder 39.97.* beyond UFSS's fin limit of 25"):
        ufss.simulate(v, {"t": [0.0], "rudder": [np.radians(40.0)]}, duration=10.0)
    with pytest.raises(UfssError, match="500 rpm .* 0 to 200 rpm"):
        ufss.simulate(v, {"t": [0.0], "rpm": [500.0]}, duration=10.0)
    with pytest.raises(UfssError, match="finite"):
        ufss.simulate(v, {"t": [0.0], "elevator": [np.nan]}, duration=10.0)


def test_simulate_bad_arguments_are_named() -> None:
    v = ufss.Vehicle.load("ufss")
    with pytest.raises(UfssError, match="unknown key"):
        ufss.simulate(v, {"t": [0.0], "rudderr": [0.1]})
    with pytest.raises(UfssError, match="expected 2 values"):
        ufss.simulate(v, {"t": [0.0, 1.0], "rudder": [0.1, 0.2, 0.3]})
    with pytest.raises(UfssError, match="step must be positive"):
        ufss.simulate(v, None, duration=1.0, step=0.0)
    with pytest.raises(UfssError, match="ocean: unknown key"):
        ufss.simulate(v, None, duration=1.0, ocean={"curent": [1, 0, 0]})


def test_parse_quantity() -> None:
    assert parse_quantity("5kn", "speed") == pytest.approx(5 * KN)
    assert parse_quantity("100ft", "length") == pytest.approx(30.48)
    assert parse_quantity("15deg", "angle") == pytest.approx(np.radians(15))
    with pytest.raises(UfssError, match='"mph" is not a speed unit'):
        parse_quantity("5mph", "speed")
    with pytest.raises(UfssError, match="has no unit"):
        parse_quantity("15", "angle")
    with pytest.raises(UfssError, match="not a finite"):
        parse_quantity("nan kn", "speed")
    assert parse_quantity("1500", "rpm") == 1500.0  # one unit: a bare number is that unit


def test_cli_trim_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trim", "ufss", "--speed", "5kn", "--depth", "100ft", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["vehicle"] == "UFSS" and 100 < d["rpm"] < 200 and d["residual"] <= 1e-9


def test_cli_linearize_depth_plane_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["linearize", "remus100", "--speed", "1.5m/s", "--depth", "10m", "--plane", "depth", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert np.asarray(d["A"]).shape == (4, 4) and d["states"] == ["w", "q", "depth", "pitch"]


def test_cli_maneuver_writes_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maneuver", "ufss", "zigzag", "--amplitude", "20deg", "--duration", "120s",
                 "--json", "--out", str(tmp_path)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["numbers"]["first_overshoot"]["unit"] == "deg"
    assert (tmp_path / "ufss_zigzag.png").stat().st_size > 10_000


def test_cli_errors_exit_2_without_traceback(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trim", "no/such.toml"]) == 2
    err = capsys.readouterr().err
    assert "no/such.toml" in err and "Traceback" not in err
    assert main(["trim", "ufss", "--speed", "5furlongs"]) == 2
    assert main(["maneuver", "ufss", "speed-run"]) == 2
    assert "--rpm" in capsys.readouterr().err


def test_sensors_are_seeded_quantized_and_configurable() -> None:
    v = ufss.Vehicle.load("ufss")
    kw = dict(duration=30.0, speed=5 * KN, depth=100 * FT, record_every=50)
    a = ufss.simulate(v, None, sensors={"depth_gauge": {"dropout_prob": 0.3}}, seed=4, **kw)
    b = ufss.simulate(v, None, sensors={"depth_gauge": {"dropout_prob": 0.3}}, seed=4, **kw)
    dg = a.sensors["depth_gauge"]
    assert dg["unit"] == "m" and dg["t"].shape == (30,)
    assert np.isnan(dg["v"]).any()
    np.testing.assert_array_equal(np.isnan(dg["v"]), np.isnan(b.sensors["depth_gauge"]["v"]))
    assert set(a.sensors) >= {"speed_log", "compass", "pitch", "roll", "yaw_rate"}
    assert a.fixes["omega"]["t"].size == 0  # no OMEGA fix at 100 ft
    with pytest.raises(UfssError, match="unknown setting"):
        ufss.simulate(v, None, sensors={"compass": {"noise": 1.0}}, **kw)


def test_depth_model_structure_and_fit(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["linearize", "ufss", "--depth-model", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    A, B = np.asarray(d["A"]), np.asarray(d["B"])
    nz = {(0, 0), (0, 1), (0, 2), (1, 0), (2, 1), (3, 0), (3, 1), (3, 2), (3, 3), (4, 3)}
    assert all(A[i, j] == 0 for i in range(5) for j in range(5) if (i, j) not in nz)
    assert B[0, 0] > 0 and np.all(B[1:] == 0)
    assert min(d["fit_percent"].values()) > 85


def test_vehicle_pickles_by_name() -> None:
    import pickle

    v = pickle.loads(pickle.dumps(ufss.Vehicle.load("remus100")))
    assert v.name == "REMUS 100" and v.trim(1.5, 10.0).residual <= 1e-9


def test_npsauv_in_fresh_water_by_default() -> None:
    t = ufss.Vehicle.load("npsauv").trim(1.5, 20.0)
    assert abs(t.x[4]) < 1e-6  # neutral at its reference density (1000 kg/m^3)
