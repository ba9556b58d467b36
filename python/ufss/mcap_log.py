"""A run as an MCAP file for Foxglove and Rerun.

The Foxglove channels (positions, mission, events) are **protobuf**: messages serialised with
Foxglove's precompiled classes (``foxglove_schemas_protobuf``), each schema a
``FileDescriptorSet`` (schema encoding ``protobuf``, names ``foxglove.LocationFix``,
``foxglove.GeoJSON``, ``foxglove.Log``), registered by ``mcap_protobuf.schema``. Foxglove
shows them on its Map and Log panels; Rerun's MCAP importer (0.41 checked, ``rerun mcap
convert``) turns Foxglove *protobuf* schemas into archetypes: the LocationFix channels become
``GeoPoints`` (it leaves JSON-encoded Foxglove messages raw). ``/telemetry``, a flat object of
our own, stays JSON (``jsonschema``/``json``) in the same file.

Log and publish times are the mission time on a fixed epoch, **2000-01-01T00:00:00 UTC plus
the mission time** (launch, t = 0, is 946684800 s Unix time), in nanoseconds; the same instant
is in each message's ``timestamp`` (a ``google.protobuf.Timestamp``).

Channels
--------
``/truth/position``, ``/nav/position`` : ``foxglove.LocationFix``, one per CCS cycle
    The vehicle (truth) and the CCS's estimate; altitude is minus the depth (m), heading
    (rad, clockwise from north, in [0, 2 pi)) omitted where unknown. The
    estimate carries ``position_covariance`` from ``est_sd_north``/``est_sd_east`` as the ENU
    diagonal (type 2, diagonal known; Up 0: depth is measured); a cycle without both sigmas
    has type 0 (unknown) and nine zeros. Cycles without a position are left out.
``/fix/accepted``, ``/fix/rejected`` : ``foxglove.LocationFix``, one per fix
    The receiver's fixes, as accepted or rejected by navigation's residual gate. Covariance
    ``summary["fix_sigma_m"]`` squared on the east and north diagonal (type 2) when the summary
    gives a finite sigma, else type 0 (unknown) and zeros.
``/mission`` : ``foxglove.GeoJSON``, one message at t = 0
    A FeatureCollection: the waypoints as Points (properties ``index``, ``name``,
    ``depth_m``, ``depth_ft``, ``capture_radius_m``), their capture circles as Polygons and
    the planned route (launch, then the waypoints) as a LineString.
``/telemetry`` : ``ufss.Telemetry``, one per CCS cycle
    A flat object of every signal in the files' units (the ``telemetry.csv`` columns:
    ``depth_ft``, ``heading_deg``, ``speed_kn``..., flags as ``true``/``false``, codes by
    name: ``"mode": "mission"``; see :mod:`ufss.telemetry`); ``null`` where the value is
    missing (NaN) or not finite. JSON: schema ``ufss.Telemetry`` (``jsonschema``), encoding ``json``.
    A Phase II run's regulator channels are among them: estimates and sigmas
    (``stc_est_0_model``...), the schedule cell, the gains in use, ``stc_mode`` and
    ``stc_reason`` by name, the innovation statistics (``stc_nis_fraction``,
    ``stc_rejected_fraction``) and the unsafe count (docs/phase2.md). A row's input is the
    command at that time, held until the next row (zero-order hold).
``/events`` : ``foxglove.Log``, one per event
    Level INFO, WARNING (severity ``"warning"`` in ``ufss.telemetry.EVENT_SEVERITY``) for aborts, rejected fixes, screened sensors,
    pop-up timeouts and lost or refused acoustic words; message ``kind: detail``, name
    ``ufss.ccs``.

A metadata record ``ufss.run`` holds mission, vehicle, seed, fix, controller, scenario and
the flight CCS's word (``f64``, ``f32``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from .telemetry import FT, WARNING_KINDS, RunResult, capture_ring, code_of, file_columns

__all__ = ["write_mcap", "mission_geojson", "EPOCH_UNIX_S", "WARNING_KINDS"]

#: Mission time 0 in Unix seconds: 2000-01-01T00:00:00 UTC.
EPOCH_UNIX_S: int = 946_684_800


_COLORS = {
    "truth": {"r": 0.12, "g": 0.47, "b": 0.71, "a": 1.0},
    "nav": {"r": 1.0, "g": 0.5, "b": 0.05, "a": 1.0},
    "accepted": {"r": 0.17, "g": 0.63, "b": 0.17, "a": 1.0},
    "rejected": {"r": 0.84, "g": 0.15, "b": 0.16, "a": 1.0},
}


def _ns(t_s: float) -> int:
    """Mission time (s) -> nanoseconds since the Unix epoch."""
    return EPOCH_UNIX_S * 1_000_000_000 + int(round(float(t_s) * 1e9))


def _stamp(ns: int) -> Any:
    """Unix nanoseconds -> ``google.protobuf.Timestamp``."""
    from google.protobuf.timestamp_pb2 import Timestamp

    sec, nsec = divmod(ns, 1_000_000_000)
    return Timestamp(seconds=sec, nanos=nsec)


def _lonlat_ring(lat: float, lon: float, radius_m: float) -> list[list[float]]:
    """A capture circle as a closed GeoJSON ring of [lon, lat] pairs (36 segments)."""
    x, y = capture_ring(lat, lon, radius_m, n=36)
    return [[float(a), float(b)] for a, b in zip(x, y)]


def mission_geojson(res: RunResult) -> dict[str, Any]:
    """The mission plan as a GeoJSON FeatureCollection.

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    dict
        Features: one Point per waypoint (``index``, ``name``, ``depth_m``, ``depth_ft``,
        ``capture_radius_m``), one Polygon per capture circle, and the planned route
        (launch at the first cycle's position, then the waypoints) as a LineString.
        Coordinates are [longitude, latitude] (GeoJSON order).
    """
    feats: list[dict[str, Any]] = []
    route: list[list[float]] = []
    lat, lon = res.signals.get("lat"), res.signals.get("lon")
    if lat is not None and lon is not None and len(lat) and np.isfinite([lat[0], lon[0]]).all():
        route.append([float(lon[0]), float(lat[0])])
    for i, w in enumerate(res.waypoints):
        la, lo = float(w["lat_deg"]), float(w["lon_deg"])
        props = {"index": i, "name": str(w["name"]), "depth_m": float(w["depth_m"]),
                 "depth_ft": float(w["depth_m"]) / FT,
                 "capture_radius_m": float(w["capture_radius_m"])}
        feats.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": [lo, la]},
                      "properties": props})
        feats.append({"type": "Feature",
                      "geometry": {"type": "Polygon",
                                   "coordinates": [_lonlat_ring(la, lo, float(w["capture_radius_m"]))]},
                      "properties": {"index": i, "name": f"{w['name']} capture radius",
                                     "style": {"color": "#7f7f7f", "opacity": 0.5}}})
        route.append([lo, la])
    if len(route) >= 2:
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": route},
                      "properties": {"name": f"{res.mission} planned route",
                                     "style": {"color": "#000000", "dashArray": "4 4"}}})
    return {"type": "FeatureCollection", "features": feats}


def _positions(res: RunResult, lat: str, lon: str, frame: str, color: str,
               var_en: tuple[np.ndarray, np.ndarray] | None,
               rows: np.ndarray | None = None) -> Iterator[tuple[int, bytes]]:
    """(log time ns, protobuf bytes) of ``foxglove.LocationFix`` messages.

    ``var_en``: east and north variances (m^2) per row for a diagonal-known covariance;
    rows where either is not finite, or ``None``, get the unknown type (0) and zeros. Rows
    without a finite latitude and longitude are skipped; a missing depth gives altitude 0, a
    missing heading no ``heading``.
    """
    from foxglove_schemas_protobuf.Color_pb2 import Color
    from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
    from google.protobuf.timestamp_pb2 import Timestamp

    s = res.signals
    idx = np.arange(len(res.time)) if rows is None else rows
    la, lo = s[lat][idx].tolist(), s[lon][idx].tolist()
    alt = np.where(np.isfinite(s["depth"][idx]), -s["depth"][idx], 0.0).tolist()
    hd = np.mod(s["heading"][idx], 2.0 * np.pi).tolist()
    if var_en is None:
        ve = vn = [math.nan] * len(idx)
    else:
        ve, vn = np.asarray(var_en[0])[idx].tolist(), np.asarray(var_en[1])[idx].tolist()
    col = Color(**_COLORS[color])
    zero = [0.0] * 9
    t = res.time[idx].tolist()
    isf = math.isfinite
    for k in range(len(idx)):
        if not (isf(la[k]) and isf(lo[k])):
            continue
        ns = _ns(t[k])
        sec, nsec = divmod(ns, 1_000_000_000)
        if isf(ve[k]) and isf(vn[k]):
            cov, typ = [ve[k], 0.0, 0.0, 0.0, vn[k], 0.0, 0.0, 0.0, 0.0], LocationFix.DIAGONAL_KNOWN
        else:
            cov, typ = zero, LocationFix.UNKNOWN
        m = LocationFix(timestamp=Timestamp(seconds=sec, nanos=nsec), frame_id=frame,
                        latitude=la[k], longitude=lo[k], altitude=alt[k],
                        position_covariance=cov, position_covariance_type=typ, color=col)
        if isf(hd[k]):
            m.heading = hd[k]
        yield ns, m.SerializeToString()


def _json_values(v: np.ndarray) -> list[str]:
    """One file column as JSON texts: numbers (``null`` where not finite), ``true``/``false``
    for the flags, names for the codes (``null`` where missing)."""
    if v.dtype == object:
        return [json.dumps(x) for x in v.tolist()]
    if v.dtype == bool:
        return ["true" if x else "false" for x in v.tolist()]
    f = np.asarray(v, dtype=np.float64)
    r = [repr(x) for x in f.tolist()]
    for i in np.flatnonzero(~np.isfinite(f)).tolist():
        r[i] = "null"
    return r


def _json_type(v: np.ndarray) -> list[str]:
    """The JSON schema types of one file column."""
    if v.dtype == object:
        return ["string", "null"]
    if v.dtype == bool:
        return ["boolean"]
    return ["number", "null"]


def _telemetry(res: RunResult) -> tuple[dict[str, list[str]], Iterator[tuple[int, bytes]]]:
    """The ``/telemetry`` field types by name and (log time ns, JSON bytes) per cycle."""

    cols = file_columns(res)
    keys = list(cols)
    strs = [_json_values(cols[k]) for k in keys]
    tmpl = "{" + ",".join(json.dumps(k) + ":%s" for k in keys) + "}"
    t = res.time.tolist()
    types = {k: _json_type(cols[k]) for k in keys}
    return types, ((_ns(t[i]), (tmpl % row).encode()) for i, row in enumerate(zip(*strs)))


def _telemetry_schema(types: dict[str, list[str]]) -> dict[str, Any]:
    return {
        "title": "ufss.Telemetry",
        "description": "One UFSS CCS cycle: every telemetry signal in the file units "
                       "(the column names carry the unit; flags boolean, codes by name); "
                       "null where missing",
        "type": "object",
        "properties": {n: {"type": t} for n, t in types.items()},
    }


def write_mcap(res: RunResult, path: str | Path) -> None:
    """Write the run as an MCAP file (see the module docstring for the channels).

    One ``mcap.writer.Writer`` (zstd chunks, CRCs) for both encodings: the Foxglove channels
    protobuf (each schema the ``FileDescriptorSet`` of Foxglove's class), ``/telemetry``
    JSON. Times are mission time on the epoch 2000-01-01T00:00:00 UTC (``EPOCH_UNIX_S``), in
    nanoseconds, for log time, publish time and each message's ``timestamp``. The bytes depend
    only on the run (and the installed schema packages): no wall clock inside.

    Parameters
    ----------
    res
        The run.
    path
        MCAP file to write (overwritten).
    """
    from foxglove_schemas_protobuf.GeoJSON_pb2 import GeoJSON
    from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
    from foxglove_schemas_protobuf.Log_pb2 import Log
    from mcap.writer import Writer
    from mcap_protobuf.schema import register_schema

    s = res.signals
    n = len(res.time)
    tel_types, tel_msgs = _telemetry(res)
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="ufss (mcap-python, mcap-protobuf-support)")
        w.add_metadata("ufss.run", {"mission": res.mission, "vehicle": res.vehicle,
                                    "seed": str(res.seed), "fix": res.fix,
                                    "controller": res.controller, "scenario": res.scenario,
                                    "word": res.word,
                                    "epoch": "2000-01-01T00:00:00Z + mission time"})

        loc, geo, log = (register_schema(w, c) for c in (LocationFix, GeoJSON, Log))
        tel_schema = _telemetry_schema(tel_types)
        tel = w.register_schema(name=tel_schema["title"], encoding="jsonschema",
                                data=json.dumps(tel_schema).encode())
        chan = {topic: w.register_channel(topic=topic, message_encoding=enc, schema_id=sid)
                for topic, sid, enc in (("/mission", geo, "protobuf"),
                                        ("/truth/position", loc, "protobuf"),
                                        ("/nav/position", loc, "protobuf"),
                                        ("/fix/accepted", loc, "protobuf"),
                                        ("/fix/rejected", loc, "protobuf"),
                                        ("/telemetry", tel, "json"),
                                        ("/events", log, "protobuf"))}
        seq = dict.fromkeys(chan, 0)

        def put(topic: str, ns: int, data: bytes) -> None:
            w.add_message(channel_id=chan[topic], log_time=ns, data=data, publish_time=ns,
                          sequence=seq[topic])
            seq[topic] += 1

        t0 = _ns(res.time[0]) if n else _ns(0.0)
        put("/mission", t0, GeoJSON(geojson=json.dumps(mission_geojson(res))).SerializeToString())

        # All channels in time order (readers do not need it; players stream better).
        msgs: list[tuple[int, int, str, bytes]] = []

        def add(topic: str, items: Iterator[tuple[int, bytes]]) -> None:
            for ns, data in items:
                msgs.append((ns, len(msgs), topic, data))

        add("/truth/position", _positions(res, "lat", "lon", "truth", "truth", None))
        add("/nav/position", _positions(res, "est_lat", "est_lon", "nav", "nav",
                                        (s["est_sd_east"] ** 2, s["est_sd_north"] ** 2)))
        sigma = res.summary.get("fix_sigma_m")
        var = None
        if sigma is not None and math.isfinite(float(sigma)):
            v = np.full(n, float(sigma) ** 2)
            var = (v, v)
        for outcome in ("accepted", "rejected"):
            add(f"/fix/{outcome}", _positions(res, "fix_lat", "fix_lon", "receiver", outcome, var,
                                              np.flatnonzero(s["fix"] == code_of("fix", outcome))))
        add("/telemetry", tel_msgs)

        def logs() -> Iterator[tuple[int, bytes]]:
            for e in res.events:
                ns = _ns(e["t_s"])
                kind, detail = str(e["kind"]), str(e.get("detail", ""))
                yield ns, Log(timestamp=_stamp(ns),
                              level=Log.WARNING if kind in WARNING_KINDS else Log.INFO,
                              message=f"{kind}: {detail}" if detail else kind,
                              name="ufss.ccs", file="", line=0).SerializeToString()

        add("/events", logs())
        msgs.sort(key=lambda m: (m[0], m[1]))
        for ns, _, topic, data in msgs:
            put(topic, ns, data)
        w.finish()
