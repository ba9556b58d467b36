"""The run's MCAP file (``ufss.mcap_log``) and self-contained HTML report (``ufss.report``),
and ``ufss run`` writing both."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
import pytest
from foxglove_schemas_protobuf.GeoJSON_pb2 import GeoJSON
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.Log_pb2 import Log
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
from mcap_protobuf.schema import build_file_descriptor_set

import ufss
from ufss.commands.run import write_outputs
from ufss.telemetry import CATEGORIES, file_columns
from ufss.mcap_log import EPOCH_UNIX_S, WARNING_KINDS, write_mcap
from ufss.report import FIGURES, OPEN_EVENTS, write_report

FT = 0.3048

#: The two-waypoint mission of test_run.py, renamed.
MISSION = (Path(__file__).parent / "data" / "small.toml").read_text().replace(
    'name = "small"', 'name = "short"')

TOPICS = {"/truth/position", "/nav/position", "/fix/accepted", "/fix/rejected", "/mission",
          "/telemetry", "/events"}
POSITIONS = ("/truth/position", "/nav/position", "/fix/accepted", "/fix/rejected")


@pytest.fixture(scope="module")
def res(tmp_path_factory: pytest.TempPathFactory) -> ufss.RunResult:
    """A 2-waypoint mission with one OMEGA pop-up fix (about 1,300 cycles, 0.03 s)."""
    p = tmp_path_factory.mktemp("mission") / "short.toml"
    p.write_text(MISSION)
    r = ufss.run(p, seed=0, current=(0.1, 0.15))
    assert (r.signals["fix"] == 1.0).sum() >= 1  # the test below needs a fix
    return r


def _strict(data: bytes) -> Any:
    """JSON decode refusing NaN/Infinity (not JSON, though Python's json accepts them)."""
    def bad(c: str) -> Any:
        raise ValueError(f"non-JSON constant {c}")
    return json.loads(data, parse_constant=bad)


def _check(value: Any, schema: dict[str, Any], where: str = "$") -> None:
    """Validate against the JSON Schema subset the ``/telemetry`` schema uses."""
    t = schema.get("type")
    if isinstance(t, list):  # a union such as ["number", "null"]
        assert any(_ok(value, {**schema, "type": x}) for x in t), (where, value)
        return
    if t == "object":
        assert isinstance(value, dict), where
        for r in schema.get("required", []):
            assert r in value, f"{where}: missing {r}"
        for k, v in value.items():
            if k in schema.get("properties", {}):
                _check(v, schema["properties"][k], f"{where}.{k}")
    elif t == "array":
        assert isinstance(value, list), where
        assert schema.get("minItems", 0) <= len(value) <= schema.get("maxItems", 10**9), where
        for i, v in enumerate(value):
            _check(v, schema["items"], f"{where}[{i}]")
    elif t == "number":
        assert isinstance(value, (int, float)) and not isinstance(value, bool), where
    elif t == "integer":
        assert isinstance(value, int) and not isinstance(value, bool), where
        assert schema.get("minimum", -np.inf) <= value <= schema.get("maximum", np.inf), where
    elif t == "string":
        assert isinstance(value, str), where
    elif t == "null":
        assert value is None, where


def _ok(value: Any, schema: dict[str, Any]) -> bool:
    try:
        _check(value, schema)
    except AssertionError:
        return False
    return True


class _JsonDecoderFactory(McapDecoderFactory):
    """``json`` messages with a ``jsonschema`` schema: strict JSON, validated by ``_check``."""

    def decoder_for(self, message_encoding: str,
                    schema: Optional[Schema]) -> Optional[Callable[[bytes], Any]]:
        if message_encoding != "json" or schema is None or schema.encoding != "jsonschema":
            return None
        sch = json.loads(schema.data)

        def decode(data: bytes) -> Any:
            body = _strict(data)
            _check(body, sch)
            return body
        return decode


def _finite_position(m: Any, where: str) -> None:
    """Every float of a decoded LocationFix is finite (protobuf would carry NaN; readers
    would not like it)."""
    vals = [m.latitude, m.longitude, m.altitude, *m.position_covariance]
    if m.HasField("heading"):
        vals.append(m.heading)
    assert all(math.isfinite(v) for v in vals), where
    assert len(m.position_covariance) == 9, where


def _read(path: Path) -> tuple[dict[str, tuple[str, str, str, int]], dict[str, list[Any]]]:
    """Channels by topic (schema name, schema encoding, message encoding, count) and the
    decoded messages (log time, publish time, decoded protobuf message or JSON) by topic."""
    msgs: dict[str, list[Any]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(),
                                                   _JsonDecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        counts = summary.statistics.channel_message_counts
        chans = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding,
                           c.message_encoding, counts.get(c.id, 0))
                 for c in summary.channels.values()}
        for _, channel, m, body in reader.iter_decoded_messages():
            if channel.topic in POSITIONS:
                _finite_position(body, f"{channel.topic} @ {m.log_time}")
            msgs.setdefault(channel.topic, []).append((m.log_time, m.publish_time, body))
    return chans, msgs


def _ns(t: float) -> int:
    return EPOCH_UNIX_S * 10**9 + int(round(t * 1e9))


def test_mcap_channels_schemas_and_counts(res: ufss.RunResult, tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    res.write_mcap(path)
    chans, msgs = _read(path)
    assert set(chans) == TOPICS
    n, fix = len(res.time), res.signals["fix"]
    pb, js = ("protobuf", "protobuf"), ("jsonschema", "json")
    want = {
        "/truth/position": ("foxglove.LocationFix", pb, n),
        "/nav/position": ("foxglove.LocationFix", pb, n),
        "/fix/accepted": ("foxglove.LocationFix", pb, int((fix == 1.0).sum())),
        "/fix/rejected": ("foxglove.LocationFix", pb, int((fix == 2.0).sum())),
        "/mission": ("foxglove.GeoJSON", pb, 1),
        "/telemetry": ("ufss.Telemetry", js, n),
        "/events": ("foxglove.Log", pb, len(res.events)),
    }
    for topic, (schema, enc, count) in want.items():
        assert chans[topic] == (schema, *enc, count), topic
        assert len(msgs.get(topic, [])) == count, topic
    # The schemas written are Foxglove's own: the FileDescriptorSet of each precompiled class
    # (with its dependencies: Color, Vector3, KeyValuePair, google.protobuf.Timestamp).
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        schemas = {s.name: s.data for s in summary.schemas.values()}
        meta = list(make_reader(f).iter_metadata())
    assert len(schemas) == 4
    for cls in (LocationFix, GeoJSON, Log):
        assert schemas[cls.DESCRIPTOR.full_name] == build_file_descriptor_set(
            cls).SerializeToString()
    assert set(json.loads(schemas["ufss.Telemetry"])["properties"]) == set(file_columns(res))
    # The run's metadata record.
    (md,) = meta
    assert md.name == "ufss.run"
    assert md.metadata == {"mission": "short", "vehicle": res.vehicle, "seed": "0",
                           "fix": res.fix, "controller": res.controller,
                           "scenario": res.scenario, "word": "f64",
                           "epoch": "2000-01-01T00:00:00Z + mission time"}
    # The decoded messages are the Foxglove types.
    (_, _, m), = msgs["/mission"]
    assert m.DESCRIPTOR.full_name == "foxglove.GeoJSON"
    assert msgs["/truth/position"][0][2].DESCRIPTOR.full_name == "foxglove.LocationFix"
    assert msgs["/events"][0][2].DESCRIPTOR.full_name == "foxglove.Log"


def test_mcap_messages_match_the_telemetry(res: ufss.RunResult, tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_mcap(res, path)
    _, msgs = _read(path)
    s = res.signals
    k = int(np.flatnonzero(s["fix"] == 1.0)[0])  # the pop-up fix's cycle
    t = float(res.time[k])
    by_time = {topic: {lt: (pt, body) for lt, pt, body in m} for topic, m in msgs.items()}
    ns = _ns(t)
    pt, truth = by_time["/truth/position"][ns]
    assert pt == ns
    assert (truth.timestamp.seconds, truth.timestamp.nanos) == (ns // 10**9, ns % 10**9)
    assert truth.latitude == s["lat"][k] and truth.longitude == s["lon"][k]
    assert truth.altitude == -s["depth"][k]
    assert truth.heading == pytest.approx(np.mod(s["heading"][k], 2 * np.pi), rel=1e-12)
    assert truth.frame_id == "truth"
    assert truth.position_covariance_type == LocationFix.UNKNOWN == 0
    assert list(truth.position_covariance) == [0.0] * 9
    _, nav = by_time["/nav/position"][ns]
    assert nav.latitude == s["est_lat"][k] and nav.longitude == s["est_lon"][k]
    assert nav.position_covariance_type == LocationFix.DIAGONAL_KNOWN == 2
    cov = np.reshape(list(nav.position_covariance), (3, 3))
    assert cov[0, 0] == pytest.approx(s["est_sd_east"][k] ** 2, rel=1e-12)
    assert cov[1, 1] == pytest.approx(s["est_sd_north"][k] ** 2, rel=1e-12)
    assert cov[0, 0] > 0 and np.count_nonzero(cov - np.diag(np.diag(cov))) == 0
    _, fx = by_time["/fix/accepted"][ns]
    assert (fx.latitude, fx.longitude) == (s["fix_lat"][k], s["fix_lon"][k])
    assert abs(fx.latitude - s["lat"][k]) < 0.1  # an OMEGA fix: within a few nmi
    # The fixes' covariance: the receiver sigma (summary) on the east/north diagonal.
    sigma = res.summary.get("fix_sigma_m")
    fcov = np.reshape(list(fx.position_covariance), (3, 3))
    if sigma is not None and math.isfinite(float(sigma)):
        assert fx.position_covariance_type == 2
        assert np.array_equal(fcov, np.diag([float(sigma) ** 2] * 2 + [0.0]))
    else:
        assert fx.position_covariance_type == 0 and not fcov.any()
    _, tel = by_time["/telemetry"][ns]
    cols = file_columns(res)
    assert set(tel) == set(cols)
    assert tel["time_s"] == t and tel["depth_ft"] == cols["depth_ft"][k]
    assert tel["heading_deg"] == pytest.approx(np.degrees(s["heading"][k]), rel=1e-12)
    # Every message in time order, first at the epoch (launch).
    times = [lt for m in msgs.values() for lt, _, _ in m]
    assert min(times) == _ns(float(res.time[0])) == EPOCH_UNIX_S * 10**9
    # Events: one Log per event with its kind and time, INFO for these kinds.
    logs = msgs["/events"]
    assert [b.message.split(":")[0] for _, _, b in logs] == [e["kind"] for e in res.events]
    assert [lt for lt, _, _ in logs] == [_ns(e["t_s"]) for e in res.events]
    assert [(b.timestamp.seconds, b.timestamp.nanos) for _, _, b in logs] == [
        divmod(lt, 10**9) for lt, _, _ in logs]
    assert not WARNING_KINDS & {e["kind"] for e in res.events}
    assert {b.level for _, _, b in logs} == {Log.INFO} == {2}
    assert {b.name for _, _, b in logs} == {"ufss.ccs"}


def test_mcap_geojson_mission(res: ufss.RunResult, tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_mcap(res, path)
    _, msgs = _read(path)
    (lt, _, body), = msgs["/mission"]
    assert lt == EPOCH_UNIX_S * 10**9
    fc = json.loads(body.geojson)
    assert fc["type"] == "FeatureCollection"
    points = [f for f in fc["features"] if f["geometry"]["type"] == "Point"]
    assert len(points) == len(res.waypoints) == 2
    for p, w in zip(points, res.waypoints):
        assert p["geometry"]["coordinates"] == [w["lon_deg"], w["lat_deg"]]
        assert p["properties"]["name"] == w["name"]
        assert p["properties"]["capture_radius_m"] == pytest.approx(w["capture_radius_m"])
        assert p["properties"]["depth_ft"] == pytest.approx(w["depth_m"] / FT)
    route, = (f for f in fc["features"] if f["geometry"]["type"] == "LineString")
    coords = route["geometry"]["coordinates"]
    assert coords[0] == [res.signals["lon"][0], res.signals["lat"][0]]  # launch
    assert coords[1:] == [[w["lon_deg"], w["lat_deg"]] for w in res.waypoints]
    circles = [f for f in fc["features"] if f["geometry"]["type"] == "Polygon"]
    assert len(circles) == len(res.waypoints)
    ring = np.array(circles[0]["geometry"]["coordinates"][0])
    w = res.waypoints[0]
    dn = (ring[:, 1] - w["lat_deg"]) * 111_132.954
    de = (ring[:, 0] - w["lon_deg"]) * 111_132.954 * np.cos(np.radians(w["lat_deg"]))
    assert np.allclose(np.hypot(dn, de), w["capture_radius_m"], rtol=1e-9)
    assert (ring[0] == ring[-1]).all()


def _doctored(res: ufss.RunResult) -> ufss.RunResult:
    """The run with a rejected fix at cycle 100, a missing estimate sigma at cycle 50, and a
    rejected-fix event whose detail has markup characters."""
    s = {k: v.copy() for k, v in res.signals.items()}
    s["fix"][100], s["fix_lat"][100], s["fix_lon"][100] = 2.0, 36.75, -122.0
    s["est_sd_north"][50] = np.nan
    ev = list(res.events) + [{"t_s": float(res.time[100]), "kind": "fix_rejected", "index": -1,
                              "detail": "residual <gate> & 5 km"}]
    ev.sort(key=lambda e: e["t_s"])
    return dataclasses.replace(res, signals=s, events=ev)


def test_mcap_rejected_fixes_missing_values_and_warnings(res: ufss.RunResult,
                                                         tmp_path: Path) -> None:
    r = _doctored(res)
    path = tmp_path / "run.mcap"
    write_mcap(r, path)
    chans, msgs = _read(path)  # strict: NaN in the JSON or the positions would fail here
    assert chans["/fix/rejected"][3] == 1
    (lt, _, rej), = msgs["/fix/rejected"]
    assert lt == _ns(float(r.time[100])) and (rej.latitude, rej.longitude) == (36.75, -122.0)
    assert rej.frame_id == "receiver"
    assert chans["/fix/accepted"][3] == int((r.signals["fix"] == 1.0).sum())
    nav = {lt: b for lt, _, b in msgs["/nav/position"]}
    missing = nav[_ns(float(r.time[50]))]
    assert missing.position_covariance_type == 0
    assert list(missing.position_covariance) == [0.0] * 9
    assert nav[_ns(float(r.time[51]))].position_covariance_type == 2
    tel = {lt: b for lt, _, b in msgs["/telemetry"]}
    assert tel[_ns(float(r.time[50]))]["est_sd_north_m"] is None
    assert tel[_ns(float(r.time[0]))]["fix_lat_deg"] is None  # no fix at launch: NaN -> null
    warn = [b for _, _, b in msgs["/events"] if b.level == Log.WARNING]
    assert Log.WARNING == 3
    assert [b.message for b in warn] == ["fix_rejected: residual <gate> & 5 km"]


def _html(res: ufss.RunResult, path: Path, **kw: Any) -> str:
    write_report(res, path, **kw)
    return path.read_text(encoding="utf-8")


def test_report_is_self_contained_with_every_figure(res: ufss.RunResult, tmp_path: Path) -> None:
    path = tmp_path / "report.html"
    res.report(path)
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    low = text.lower()
    for ref in ('src="http', "src='http", 'href="http', "href='http", "url(", "<script",
                "<link", "@import", 'src="//', 'href="//'):
        assert ref not in low, ref
    srcs = re.findall(r'src="([^"]*)"', text)
    assert len(srcs) == len(FIGURES) == 7
    assert all(s.startswith("data:image/png;base64,") for s in srcs)
    assert text.count("data:image/png;base64,iVBORw0KGgo") == 7  # PNG signature, base64
    for fid, title in FIGURES:
        assert f'<h2 id="{fid}">' in text and title in text
    # The header and the summary numbers.
    s = res.summary
    for v in ("short", "ufss", "omega", "classical"):
        assert f"</b> {v}</span>" in text, v
    assert "2 of 2" in text
    assert f"{s['final_position_error_m']:.1f} m" in text
    assert f"{s['max_depth_m'] / FT:.1f} ft" in text
    assert f"{s['fixes_accepted']} accepted, {s['fixes_rejected']} rejected" in text
    assert "wall time" not in text  # no wall time given
    # The events table: every event, open (short list).
    assert f"<details open><summary>{len(res.events)} events" in text
    assert text.count("<tr><td class=\"num\">") == len(res.events)
    for e in res.events:
        assert f"<td>{e['kind']}</td>" in text


def test_report_escapes_text_and_collapses_long_event_lists(res: ufss.RunResult,
                                                            tmp_path: Path) -> None:
    r = dataclasses.replace(_doctored(res), mission="a<b & c")
    text = _html(r, tmp_path / "r.html", wall_s=1.25)
    assert "residual &lt;gate&gt; &amp; 5 km" in text and "<gate>" not in text
    assert "a&lt;b &amp; c" in text and "a<b" not in text
    assert '<tr class="warn"><td class="num">100</td><td>fix_rejected</td>' in text
    assert "wall time" in text and "1.25 s" in text
    many = dataclasses.replace(res, events=[
        {"t_s": float(i), "kind": "sensor_screened", "index": 1, "detail": f"depth {i}"}
        for i in range(OPEN_EVENTS + 5)])
    text = _html(many, tmp_path / "many.html")
    assert f"<details><summary>{OPEN_EVENTS + 5} events" in text
    assert text.count('<tr class="warn">') == OPEN_EVENTS + 5


def test_write_outputs_writes_all_seven_files(res: ufss.RunResult, tmp_path: Path) -> None:
    out = tmp_path / "o" / "run"
    files = write_outputs(res, out, 0.5)
    names = {"telemetry.csv", "telemetry.parquet", "events.csv", "summary.json", "run.png",
             "run.mcap", "report.html"}
    assert {p.name for p in files} == names == {p.name for p in out.iterdir()}
    chans, msgs = _read(out / "run.mcap")
    assert chans["/truth/position"][3] == len(res.time)
    text = (out / "report.html").read_text(encoding="utf-8")
    assert "0.50 s" in text and text.count("data:image/png;base64,") == 7
    # The method and the function write the same MCAP bytes (no wall clock inside).
    res.write_mcap(tmp_path / "again.mcap")
    assert (tmp_path / "again.mcap").read_bytes() == (out / "run.mcap").read_bytes()


def test_modules_import_the_leaf_not_each_other() -> None:
    # run, report and mcap_log share ufss.telemetry and import none of each other (at module
    # level or inside a function); the leaf imports none of them at module level.
    import ast

    import ufss.telemetry

    pkg = Path(ufss.telemetry.__file__).parent
    mods = {"run", "report", "mcap_log"}

    def imported(name: str, top_only: bool) -> set[str]:
        tree = ast.parse((pkg / f"{name}.py").read_text())
        nodes = tree.body if top_only else list(ast.walk(tree))
        out = set()
        for n in nodes:
            if isinstance(n, ast.ImportFrom) and n.level == 1:
                out |= {n.module} if n.module else {a.name for a in n.names}
        return out

    for m in mods:
        deps = imported(m, top_only=False)
        assert "telemetry" in deps, m
        assert not deps & (mods - {m}), f"{m} imports {deps & mods}"
    assert not imported("telemetry", top_only=True) & mods


def test_code_columns_are_named_categories(res: ufss.RunResult) -> None:
    from ufss.telemetry import CATEGORIES, column, file_frame

    df = file_frame(res)
    for name, cats in CATEGORIES.items():
        if name not in res.signals:
            # The Phase II regulator's columns are only in Phase II runs (this one is classical).
            assert name.startswith("stc_") and not any(c.startswith("stc_") for c in df), name
            continue
        assert df[name].dtype == "category", name
        assert list(df[name].cat.categories) == list(cats.values()), name
        codes = res.signals[name]
        assert [cats[int(c)] for c in codes] == list(df[name]), name
    # The mode names are the mode_change events' details (index: the new mode's code).
    for e in res.events:
        if e["kind"] == "mode_change":
            assert CATEGORIES["mode"][int(e["index"])] == e["detail"]
    assert df["integrator_held"].dtype == bool
    assert "rpm" in df and "rpm_rpm" not in df and "rpm_cmd" in df
    assert "battery_soc_fraction" in df
    assert column("rpm", "rpm").label == "rpm (rpm)"
    assert column("battery_soc", "1").unit == "fraction"
    assert not any(c.endswith(("_flag", "_code", "_frac", "_1")) for c in df.columns)


def test_event_severity_covers_every_kind(res: ufss.RunResult) -> None:
    from ufss.telemetry import EVENT_SEVERITY

    assert set(EVENT_SEVERITY.values()) == {"info", "warning"}
    assert {e["kind"] for e in res.events} <= set(EVENT_SEVERITY)
    assert WARNING_KINDS == {k for k, v in EVENT_SEVERITY.items() if v == "warning"}


def test_heading_unwrapped_for_plots() -> None:
    from ufss.telemetry import unwrap_deg

    h = np.radians([170.0, 179.0, -179.0, -170.0, np.nan, -160.0])
    out = unwrap_deg(h)
    assert out[:4] == pytest.approx([170.0, 179.0, 181.0, 190.0])
    assert np.isnan(out[4]) and out[5] == pytest.approx(200.0)


@pytest.fixture(scope="module")
def adaptive(tmp_path_factory: pytest.TempPathFactory) -> ufss.RunResult:
    """The short mission flown by the self-tuning regulator, named in the mission file, on the
    depth loop only (the tests add a second loop's columns themselves)."""
    p = tmp_path_factory.mktemp("adaptive") / "short.toml"
    p.write_text(MISSION + '\n[controller]\nlaw = "adaptive"\n')
    r = ufss.run(p, seed=0, loops="depth")
    assert r.controller == "adaptive" and r.controller_sources["law"] == "mission file"
    assert np.isfinite(r.signals["stc_est_0"]).any()  # the identifier ran
    return r


def test_mcap_carries_the_regulator_channels(adaptive: ufss.RunResult, tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_mcap(adaptive, path)
    _, msgs = _read(path)
    cols = file_columns(adaptive)
    stc = [c for c in cols if c.startswith("stc_")]
    # Estimates and sigmas, the schedule cell, the gains in use, mode and reason, the
    # innovation statistics and the unsafe count: every regulator column, by its file name.
    for want in ("stc_est_0_model", "stc_sigma_2_model", "stc_cell_1_index", "stc_k_depth_model",
                 "stc_mode", "stc_reason", "stc_nis_fraction", "stc_rejected_fraction",
                 "stc_excitation_fraction", "stc_unsafe_index", "stc_clamped_bits"):
        assert want in stc, (want, stc)
    tel = msgs["/telemetry"]
    assert len(tel) == len(adaptive.time)
    for k in (0, len(tel) // 2, len(tel) - 1):
        body = tel[k][2]
        for c in stc:
            v = cols[c][k]
            if isinstance(v, str) or v is None:
                assert body[c] == v, c
            elif isinstance(v, (bool, np.bool_)):
                assert body[c] is bool(v), c
            elif math.isfinite(v):
                assert body[c] == v, c  # the same float (repr round trip)
            else:
                assert body[c] is None, c
    # Modes by name, as in telemetry.csv; the mode changes as INFO logs.
    names = {m[2]["stc_mode"] for m in tel}
    assert names <= set(CATEGORIES["stc_mode"].values()) and len(names) >= 2
    logs = [m[2] for m in msgs["/events"] if m[2].message.startswith("controller_mode: ")]
    assert len(logs) == sum(e["kind"] == "controller_mode" for e in adaptive.events) > 0
    assert all(m.level == Log.INFO for m in logs)


def test_report_draws_parameter_convergence_against_the_truth(adaptive: ufss.RunResult,
                                                              tmp_path: Path) -> None:
    from ufss.report import stc_loops, truth_parameters
    from ufss.vehicle import Vehicle

    text = _html(adaptive, tmp_path / "a.html")
    assert '<h2 id="convergence_depth">' in text and '<h2 id="stc_mode_depth">' in text
    assert text.count("data:image/png;base64,iVBORw0KGgo") == len(FIGURES) + 2
    (lp,) = stc_loops(adaptive)
    assert (lp.loop, lp.prefix, lp.count) == ("depth", "stc", 3)
    truth = truth_parameters(adaptive, lp)
    assert truth.names == ("A12", "A13", "B11")
    # The truth is the exact reduction of the vehicle flown at the regulated flight's
    # median speed and commanded depth (one of the mission's depths, 100 or 50 ft).
    on = adaptive.signals["stc_mode"] != 0.0
    assert truth.depth_m == float(np.median(adaptive.signals["depth_cmd"][on]))
    assert round(truth.depth_m / FT) in (100, 50)
    assert truth.speed_m_s == pytest.approx(float(np.median(adaptive.signals["speed"][on])))
    m = Vehicle.load("ufss").reduced_depth_model(truth.speed_m_s, truth.depth_m)
    A, B = np.asarray(m["A"]), np.asarray(m["B"])
    assert truth.entries == {"A12": A[0, 1], "A13": A[0, 2], "B11": B[0, 0]}
    nominal = (Path(adaptive.phase2_files["model"]).read_text())
    assert "-0.822072" in nominal and truth.nominal["A12"] == -0.822072
    # B11 as the regulator parametrizes it: A11 and B21 at the design model's values.
    assert truth.values["B11"] == pytest.approx(B[0, 0] - A[0, 0] * B[1, 0]
                                                + -2.00664 * 0.310423)
    assert truth.values["A12"] == A[0, 1]
    for n in truth.names:
        assert f"<td class=\"num\">{truth.entries[n]:.6g}</td>" in text, n
        assert f"<td class=\"num\">{truth.values[n]:.6g}</td>" in text, n
    assert "ufss linearize ufss --speed" in text and "--depth-model --exact" in text


def test_report_figures_are_per_loop_and_only_for_adaptive_runs(
        res: ufss.RunResult, adaptive: ufss.RunResult, tmp_path: Path) -> None:
    from ufss.report import stc_loops

    # A classical run: no regulator sections.
    assert "convergence_" not in _html(res, tmp_path / "c.html") and stc_loops(res) == []
    # The same telemetry from a fixed LQG: none either.
    lqg = dataclasses.replace(adaptive, controller="lqg")
    assert "convergence_" not in _html(lqg, tmp_path / "l.html")
    # A second loop's columns (prefix stc_<loop>_) get their own sections, found from the
    # columns; its files under the loop's keys of phase2_files.
    from ufss import data
    from ufss.report import truth_parameters
    from ufss.vehicle import Vehicle

    s = dict(adaptive.signals)
    u = dict(adaptive.units)
    for k in ("est_0", "est_1", "sigma_0", "sigma_1", "mode", "reason", "nis", "rejected"):
        s[f"stc_heading_{k}"] = s[f"stc_{k}"].copy()
        u[f"stc_heading_{k}"] = u[f"stc_{k}"]
    depth_files = {k: v for k, v in adaptive.phase2_files.items()
                   if not k.startswith("heading_")}
    bare = dataclasses.replace(adaptive, signals=s, units=u, phase2_files=depth_files)
    assert [(lp.loop, lp.count) for lp in stc_loops(bare)] == [("depth", 3), ("heading", 2)]
    text = _html(bare, tmp_path / "b.html")
    assert '<h2 id="convergence_heading">' in text and '<h2 id="stc_mode_heading">' in text
    assert "No truth linearization: the run names no heading model" in text
    assert "parameter 0" in text
    files = {**adaptive.phase2_files,
             "heading_model": str(data.resolve("models", "ufss_heading")),
             "heading_controller_file": str(data.resolve("controllers", "ufss_heading"))}
    both = dataclasses.replace(bare, phase2_files=files)
    heading = stc_loops(both)[1]
    truth = truth_parameters(both, heading)
    assert truth.names == ("A22", "B21")  # the heading schedule's axes
    A, B, names = Vehicle.load("ufss").linearize(truth.speed_m_s, truth.depth_m).heading_plane()
    r = names.index("r")
    # Yaw rate on yaw rate and rudder: the same number in deg/s per deg/s as in SI.
    assert truth.entries == pytest.approx({"A22": A[r, r], "B21": B[r]}, rel=1e-12)
    assert truth.values == truth.entries
    assert truth.nominal == {"A22": -1.308792, "B21": 0.310424}
    text = _html(both, tmp_path / "h.html")
    assert "--plane heading" in text and f"<td class=\"num\">{A[r, r]:.6g}</td>" in text


def test_the_heading_truth_reproduces_the_shipped_heading_model() -> None:
    # models/ufss_heading.toml is the heading plane at 5 kn, 100 ft on (sway, yaw rate,
    # heading) in ft/s, deg/s, deg: the report's heading truth made the same way gives it.
    import tomllib

    from ufss import data
    from ufss.report import _heading_plane
    from ufss.vehicle import Vehicle

    doc = tomllib.loads(data.resolve("models", "ufss_heading").read_text())
    A, B = _heading_plane(Vehicle.load("ufss"), 5 * 1852 / 3600, 100 * FT, doc)
    assert np.allclose(A, doc["A"], atol=2e-6) and np.allclose(B, doc["B"], atol=2e-6)
