"""Logs in their own shape, brought onto a model's grid: the one import path of the identifier.

A log is read as it was recorded (CSV with any delimiter or whitespace, Parquet, or this
project's telemetry files), its columns mapped to the model's signals with units, split into
segments at gaps, chosen by time range or condition, and resampled onto the model's fine grid
``Dt = batch_s / fine_steps``:

- inputs are held (zero-order): the command at a grid time is the last logged command at or
  before it, held until the next sample, as the identifier assumes (eq. (3b)); an empty input
  cell holds the previous command;
  ``input_hold="zero"`` (given, or in a log format such as the shipped ``telemetry``) says the
  same and declares it (the identifier's rate check then does not run: ``Log.input_hold_source``);
  ``input_hold="linear"`` instead interpolates the command linearly between rows and gives
  each grid step its mean over the step (first-order hold), for a log whose command was
  sampled from a faster one (a 10 Hz autopilot logged at 2 Hz: see ``docs/identifier.md``,
  "Realistic logs");
- outputs are interpolated linearly between samples, at a grid time within ``tolerance``
  (default ``Dt / 2``) of the nearest sample, and missing (NaN, not measured) elsewhere, so a
  sample feeds at most about one grid point and a slow log is not turned into many
  correlated pseudo-measurements;
- a model output with no channel is simply not measured (all missing);
- a gap (sample interval over ``gap``, default 5 median intervals but at least 2 Dt) ends a
  segment: the identifier re-initializes the state at each segment start and carries the
  parameters and their covariance over (``crates/ufss-sim/src/ident/runner.rs``).

Times are seconds from each log's first row. The column map is ``signal=EXPR:unit`` where EXPR
is a column name or arithmetic over columns (numbers, ``+ - * /``, unary minus, parentheses,
``abs``, ``min``, ``max``; a column name that is not an identifier goes in backticks); the
unit must have the model signal's dimension (:data:`ufss.units.UNITS`). Conditions
(``where``) add comparisons (``< <= > >= == !=``), ``and``, ``or``, ``not`` and quantities with
a unit compared to a signal or column (``depth > 2m``).

Examples
--------
>>> from ufss import logs
>>> log = logs.load("run.csv", "ufss_depth",                              # doctest: +SKIP
...                 map="depth=depth_m:m,pitch=pitch_deg:deg,elevator=0.5*(pe+se):deg")
>>> print(log.summary)                                                      # doctest: +SKIP
>>> log.channels["depth"].unit, log.channels["depth"].values                # doctest: +SKIP
"""

from __future__ import annotations

import ast
import csv
import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from . import data as data_files
from .errors import UfssError
from .units import UNITS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover (the tomli dependency on 3.10)
    import tomli as tomllib

__all__ = [
    "Channel", "Expression", "Log", "LogFormat", "MapEntry", "ModelSignals", "TIME_COLUMNS",
    "load", "model_signals", "parse_expression", "parse_map", "parse_segment", "read_format",
    "read_table",
]

#: Time columns looked for when the map does not name one (unit from the name's suffix).
TIME_COLUMNS: tuple[str, ...] = ("t_s", "time_s", "time", "t", "timestamp")

Array = NDArray[np.float64]


# --- units --------------------------------------------------------------------------------

def _dimension(unit: str) -> str | None:
    """The :data:`ufss.units.UNITS` dimension holding ``unit`` (``"dimensionless"`` for 1)."""
    if unit in ("1", ""):
        return "dimensionless"
    for dim, units in UNITS.items():
        if unit in units:
            return dim
    return None


def _factor(unit: str) -> float:
    """SI factor of ``unit`` (1 for dimensionless)."""
    dim = _dimension(unit)
    return 1.0 if dim is None or dim == "dimensionless" else UNITS[dim][unit]


def _suffix_unit(column: str) -> str | None:
    """The unit a column name's suffix states (``pitch_rate_deg_s`` -> ``deg/s``), if any.

    The telemetry's rule (``ufss.telemetry.column``): the unit word follows the last ``_`` and
    ``_s`` after a unit word means per second.
    """
    words = column.split("_")
    if len(words) >= 3 and words[-1] == "s" and _dimension(f"{words[-2]}/s"):
        return f"{words[-2]}/s"
    if len(words) >= 2 and _dimension(words[-1]) not in (None, "dimensionless"):
        return words[-1]
    return None


def _model_suffix(unit: str) -> str:
    """The column-name suffix the native reader expects for a model unit (``deg/s`` -> ``_deg_s``)."""
    if _dimension(unit) == "dimensionless":
        return ""
    return "_" + unit.replace("/", "_").replace("^", "")


# --- the model's signals ------------------------------------------------------------------

@dataclass(frozen=True)
class ModelSignals:
    """What a model file asks of a log: its inputs and outputs with units, and its grid.

    Attributes
    ----------
    file
        The model file.
    inputs, outputs
        ``(name, unit)`` pairs in model order.
    dt_s
        Fine step Dt = ``batch_s / fine_steps`` (s).
    batch_s
        Batch interval (s).
    """

    file: str
    inputs: tuple[tuple[str, str], ...]
    outputs: tuple[tuple[str, str], ...]
    dt_s: float
    batch_s: float

    def unit(self, signal: str) -> str:
        """The model's unit of ``signal``."""
        return dict(self.inputs + self.outputs)[signal]

    @property
    def names(self) -> list[str]:
        """Input and output names."""
        return [n for n, _ in self.inputs + self.outputs]


def model_signals(model: str | os.PathLike[str]) -> ModelSignals:
    """The signals and grid of a model file (full validation is the native reader's).

    Parameters
    ----------
    model
        Model file or shipped model name.

    Returns
    -------
    ModelSignals
    """
    path = data_files.resolve("models", model)
    try:
        doc = tomllib.loads(path.read_text())
        ident = doc.get("identifier", {})
        batch = float(ident["batch_s"])
        fine = int(ident["fine_steps"])
        ins = tuple(zip(doc["inputs"], doc["input_units"], strict=True))
        outs = tuple(zip(doc["outputs"], doc["output_units"], strict=True))
    except (OSError, tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
        raise UfssError(f"{path}: not a readable model file ({exc}); `ufss check {path}` "
                        "says what is wrong") from None
    if not (math.isfinite(batch) and batch > 0 and fine >= 1):
        raise UfssError(f"{path}: [identifier] batch_s must be > 0 and fine_steps >= 1")
    for name, unit in ins + outs:
        if _dimension(unit) is None:
            raise UfssError(f"{path}: signal {name}: unit {unit!r} is not in ufss.units "
                            f"(dimensions: {', '.join(UNITS)})")
    return ModelSignals(str(path), ins, outs, batch / fine, batch)


# --- expressions --------------------------------------------------------------------------

_FUNCS: dict[str, Callable[..., Any]] = {"abs": np.abs, "min": np.minimum, "max": np.maximum}
_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
}
_CMPOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Lt: np.less, ast.LtE: np.less_equal, ast.Gt: np.greater, ast.GtE: np.greater_equal,
    ast.Eq: np.equal, ast.NotEq: np.not_equal,
}
_NUMBER = r"(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_QUANTITY = re.compile(rf"(?<![\w.`])({_NUMBER})\s*([A-Za-z][A-Za-z/]*)")
_BACKTICK = re.compile(r"`([^`]*)`")


@dataclass(frozen=True)
class Expression:
    """A parsed, checked expression over named columns (:func:`parse_expression`).

    Attributes
    ----------
    text
        As written.
    names
        The column (or signal) names it reads.
    condition
        Whether it is a condition (comparisons allowed) rather than arithmetic.
    """

    text: str
    names: tuple[str, ...]
    condition: bool
    _tree: ast.expr = field(repr=False, compare=False)
    _aliases: Mapping[str, str] = field(repr=False, compare=False)
    _quantities: Mapping[str, tuple[float, str]] = field(repr=False, compare=False)

    def evaluate(self, columns: Mapping[str, Any],
                 units: Mapping[str, str | None] | None = None) -> Array:
        """Evaluate over ``columns`` (arrays of one length).

        Parameters
        ----------
        columns
            Name -> values; must hold every name of :attr:`names`.
        units
            Name -> unit, for the quantities of a condition (``depth > 2m``).

        Returns
        -------
        ndarray
            Float values (conditions: 1.0 where true, 0.0 where false).
        """
        units = units or {}

        def fail(node: ast.AST, what: str) -> UfssError:
            return UfssError(f"expression {self.text!r}, column {getattr(node, 'col_offset', 0) + 1}"
                             f": {what}")

        def name_of(node: ast.Name) -> str:
            return self._aliases.get(node.id, node.id)

        def quantity(node: ast.AST, other: ast.AST) -> Any:
            """A quantity placeholder in the unit of the signal it is compared with."""
            value, unit = self._quantities[node.id]  # type: ignore[attr-defined]
            if not isinstance(other, ast.Name) or name_of(other) in self._quantities:
                raise fail(node, f"{value:g}{unit}: a quantity with a unit is only compared "
                                 "directly with a column or signal")
            target = units.get(name_of(other))
            if target is None:
                raise fail(node, f"{value:g}{unit} compared with {name_of(other)!r}, whose unit "
                                 "is not known (map it with a unit, or compare with a number)")
            dq, dt = _dimension(unit), _dimension(target)
            if dq != dt:
                raise fail(node, f"{value:g}{unit} is a {dq}, {name_of(other)} is in {target} "
                                 f"({dt})")
            return value * _factor(unit) / _factor(target)

        def ev(node: ast.AST) -> Any:
            if isinstance(node, ast.Constant):
                return float(node.value)  # type: ignore[arg-type]  # numbers only (checked)
            if isinstance(node, ast.Name):
                if node.id in self._quantities:
                    raise fail(node, "a quantity with a unit is only compared with a column")
                return np.asarray(columns[name_of(node)], dtype=float)
            if isinstance(node, ast.UnaryOp):
                v = ev(node.operand)
                if isinstance(node.op, ast.Not):
                    return np.logical_not(v)
                return -v if isinstance(node.op, ast.USub) else v
            if isinstance(node, ast.BinOp):
                with np.errstate(divide="ignore", invalid="ignore"):
                    return _BINOPS[type(node.op)](ev(node.left), ev(node.right))
            if isinstance(node, ast.Call):
                return _FUNCS[node.func.id](*[ev(a) for a in node.args])  # type: ignore[attr-defined]
            if isinstance(node, ast.BoolOp):
                vals = [ev(v) for v in node.values]
                f = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
                out = vals[0]
                for v in vals[1:]:
                    out = f(out, v)
                return out
            if isinstance(node, ast.Compare):
                res: Any = True
                left = node.left
                for op, right in zip(node.ops, node.comparators):
                    lq = isinstance(left, ast.Name) and left.id in self._quantities
                    rq = isinstance(right, ast.Name) and right.id in self._quantities
                    a = quantity(left, right) if lq else ev(left)
                    b = quantity(right, left) if rq else ev(right)
                    res = np.logical_and(res, _CMPOPS[type(op)](a, b))
                    left = right
                return res
            raise fail(node, "not allowed")  # pragma: no cover (refused at parse)

        n = len(next(iter(columns.values()))) if columns else 0
        v = ev(self._tree)
        return np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()


def parse_expression(text: str, *, condition: bool = False) -> Expression:
    """Parse and check an expression (arithmetic, or with ``condition`` a condition).

    Parameters
    ----------
    text
        E.g. ``0.5*(port_elevator+stbd_elevator)``, ``abs(`fin (rad)`)``, or with
        ``condition`` ``rpm > 100 and depth > 2m``.
    condition
        Allow comparisons, ``and``/``or``/``not`` and quantities with units.

    Returns
    -------
    Expression

    Raises
    ------
    UfssError
        Anything outside the small grammar (attribute access, subscripts, other calls,
        strings, ``**``...), naming the expression and the position.
    """
    aliases: dict[str, str] = {}
    quantities: dict[str, tuple[float, str]] = {}

    def alias(m: re.Match[str]) -> str:
        key = f"_c{len(aliases)}"
        aliases[key] = m.group(1)
        return key

    def qty(m: re.Match[str]) -> str:
        if _dimension(m.group(2)) in (None, "dimensionless"):
            return m.group(0)
        key = f"_q{len(quantities)}"
        quantities[key] = (float(m.group(1)), m.group(2))
        return key + " " * (len(m.group(0)) - len(key))  # keep the positions

    src = _BACKTICK.sub(alias, text)
    if condition:
        src = _QUANTITY.sub(qty, src)
    if not src.strip():
        raise UfssError(f"expression {text!r}: empty")
    try:
        tree = ast.parse(src.strip(), mode="eval").body
    except SyntaxError as exc:
        raise UfssError(f"expression {text!r}, column {max(exc.offset or 1, 1)}: does not parse "
                        f"({exc.msg})") from None
    names: list[str] = []

    def bad(node: ast.AST, what: str) -> UfssError:
        return UfssError(f"expression {text!r}, column {getattr(node, 'col_offset', 0) + 1}: "
                         f"{what} is not allowed (allowed: column names, numbers, + - * /, "
                         f"unary minus, parentheses, abs/min/max"
                         + (", comparisons, and/or/not, quantities like 2m)" if condition
                            else ")"))

    def check(node: ast.AST) -> None:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise bad(node, repr(node.value))
        elif isinstance(node, ast.Name):
            if node.id in quantities:
                return
            if node.id.startswith("_") and node.id not in aliases:
                raise bad(node, f"the name {node.id!r} (leading underscore)")
            names.append(aliases.get(node.id, node.id))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            check(node.operand)
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            check(node.left)
            check(node.right)
        elif isinstance(node, ast.Call):
            if (not isinstance(node.func, ast.Name) or node.func.id not in _FUNCS
                    or node.keywords):
                raise bad(node, "this call")
            want = 1 if node.func.id == "abs" else 2
            if len(node.args) != want:
                raise bad(node, f"{node.func.id} with {len(node.args)} arguments "
                                f"({want} required)")
            for a in node.args:
                check(a)
        elif condition and isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            check(node.operand)
        elif condition and isinstance(node, ast.BoolOp):
            for v in node.values:
                check(v)
        elif condition and isinstance(node, ast.Compare) and all(
                type(o) in _CMPOPS for o in node.ops):
            check(node.left)
            for c in node.comparators:
                check(c)
        else:
            raise bad(node, type(node).__name__.lower().replace("binop", "this operator"))

    check(tree)
    return Expression(text, tuple(dict.fromkeys(names)), condition, tree, aliases, quantities)


# --- the column map and the log-format file -------------------------------------------------

@dataclass(frozen=True)
class MapEntry:
    """One ``signal=EXPR:unit`` of a column map.

    Attributes
    ----------
    signal
        Model signal name, or ``time``.
    expression
        The parsed source expression; ``None`` for ``signal=`` (not logged: missing).
    unit
        The unit of EXPR's values, or ``None`` (taken from the column name's suffix).
    """

    signal: str
    expression: Expression | None
    unit: str | None

    @property
    def text(self) -> str:
        """As written."""
        e = self.expression.text if self.expression else ""
        return f"{self.signal}={e}" + (f":{self.unit}" if self.unit else "")


def _split_top(text: str) -> list[str]:
    """Split at commas outside parentheses and backticks."""
    parts: list[str] = []
    cur: list[str] = []
    depth, quoted = 0, False
    for ch in text:
        if ch == "`":
            quoted = not quoted
        elif not quoted and ch == "(":
            depth += 1
        elif not quoted and ch == ")":
            depth -= 1
        if ch == "," and depth == 0 and not quoted:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return [p.strip() for p in parts if p.strip()]


def _entry(item: str, where: str) -> MapEntry:
    signal, eq, rest = item.partition("=")
    signal = signal.strip()
    if not eq or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", signal):
        raise UfssError(f"{where}: {item!r}: write signal=EXPR:unit, e.g. "
                        "depth=depth_m:m or elevator=0.5*(port+stbd):deg")
    expr, unit = rest, None
    m = re.fullmatch(r"(.*?):\s*([A-Za-z/^0-9]+)\s*", rest.replace("`", "\0"))
    if m and "\0" not in m.group(2):
        expr, unit = m.group(1).replace("\0", "`"), m.group(2)
        if _dimension(unit) is None:
            raise UfssError(f"{where}: {item!r}: unit {unit!r} is not known; units: "
                            + "; ".join(f"{d}: {', '.join(u)}" for d, u in UNITS.items()))
    expr = expr.strip()
    try:
        parsed = parse_expression(expr) if expr else None
    except UfssError as exc:
        raise UfssError(f"{where}: {signal}: {exc}") from None
    return MapEntry(signal, parsed, unit)


def parse_map(text: str | Sequence[str], where: str = "--map") -> list[MapEntry]:
    """Parse a column map: ``signal=EXPR[:unit]`` entries separated by commas.

    Parameters
    ----------
    text
        ``"depth=depth_m:m,pitch=pitch_deg"`` or a list of such strings.
    where
        Where the map came from, for messages.

    Returns
    -------
    list of MapEntry
        In order; a signal named twice is an error.
    """
    items = [text] if isinstance(text, str) else list(text)
    out: list[MapEntry] = []
    for chunk in items:
        for item in _split_top(chunk):
            e = _entry(item, where)
            if any(o.signal == e.signal for o in out):
                raise UfssError(f"{where}: {e.signal} is mapped twice")
            out.append(e)
    return out


def parse_segment(text: str, where: str = "--segment") -> tuple[float, float]:
    """A time range ``START:END`` with units (``100s:900s``, ``2min:``, ``:15min``).

    Parameters
    ----------
    text
        The range; an empty side is open. Times are from the log's first row.
    where
        For messages.

    Returns
    -------
    (float, float)
        Start and end in seconds (``-inf``/``inf`` when open).
    """
    from .units import parse_quantity

    a, colon, b = text.partition(":")
    if not colon:
        raise UfssError(f"{where}: {text!r}: write START:END with units, e.g. 100s:900s, "
                        "2min: or :15min")
    try:
        lo = parse_quantity(a, "time") if a.strip() else -math.inf
        hi = parse_quantity(b, "time") if b.strip() else math.inf
    except UfssError as exc:
        raise UfssError(f"{where}: {text!r}: {exc}") from None
    if not lo < hi:
        raise UfssError(f"{where}: {text!r}: the start must be before the end")
    return lo, hi


#: Keys of a log-format file and what each holds.
FORMAT_KEYS: dict[str, str] = {
    "description": "text",
    "delimiter": "one character, \"tab\", \"space\" or \"whitespace\"",
    "time": "EXPR:unit of the time column, e.g. \"m_present_time:s\"",
    "map": "a table signal = \"EXPR:unit\"",
    "segments": "a list of \"START:END\" time ranges, e.g. [\"100s:900s\"]",
    "where": "a list of conditions, e.g. [\"depth > 2m\"]",
    "gap": "a time with unit, e.g. \"30s\" (a longer interval ends a segment)",
    "tolerance": "a time with unit (outputs interpolated within it of a sample)",
    "input_hold": "\"zero\" (the command held until the next row) or \"linear\" (interpolated "
                  "between rows, averaged over each fine step)",
}

#: How an input is taken between log rows: ``zero``, the command held until the next row
#: (zero-order hold, the default); ``linear``, the command interpolated linearly between rows
#: and averaged over each fine step (first-order hold, for a command sampled from a faster
#: one; MATLAB ``iddata`` ``InterSample = 'foh'``).
INPUT_HOLDS: tuple[str, ...] = ("zero", "linear")


@dataclass(frozen=True)
class LogFormat:
    """How a log is read (a log-format file, or the command line's equivalent options).

    Attributes
    ----------
    map
        Column map entries (``time`` included when given).
    delimiter
        CSV delimiter, ``"whitespace"``, or ``None`` (sniffed).
    segments
        Time ranges (s, from each log's first row); empty: the whole log.
    where
        Conditions rows must satisfy.
    gap_s
        Interval that ends a segment (s); ``None``: 5 median intervals, at least 2 Dt.
    tolerance_s
        Output interpolation tolerance (s); ``None``: Dt / 2.
    input_hold
        One of :data:`INPUT_HOLDS`; ``None``: ``"zero"``.
    source
        The file (for messages), or ``"command line"``.
    """

    map: tuple[MapEntry, ...] = ()
    delimiter: str | None = None
    segments: tuple[tuple[float, float], ...] = ()
    where: tuple[Expression, ...] = ()
    gap_s: float | None = None
    tolerance_s: float | None = None
    input_hold: str | None = None
    source: str = "command line"

    def merged(self, other: "LogFormat") -> "LogFormat":
        """This format with ``other``'s settings on top (command line over a file)."""
        signals = {e.signal for e in other.map}
        return LogFormat(
            map=tuple(e for e in self.map if e.signal not in signals) + other.map,
            delimiter=other.delimiter or self.delimiter,
            segments=other.segments or self.segments,
            where=self.where + other.where,
            gap_s=other.gap_s if other.gap_s is not None else self.gap_s,
            tolerance_s=other.tolerance_s if other.tolerance_s is not None else self.tolerance_s,
            input_hold=other.input_hold or self.input_hold,
            source=self.source if other.source == "command line" and not other.map
            else other.source,
        )


def read_format(path_or_name: str | os.PathLike[str]) -> LogFormat:
    """Read a log-format file (TOML, strict: unknown keys are errors).

    Parameters
    ----------
    path_or_name
        A file, or a shipped name (:func:`ufss.data.names` ``("logformats")``).

    Returns
    -------
    LogFormat
    """
    from .units import parse_quantity

    path = data_files.resolve("logformats", path_or_name)
    where = str(path)
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise UfssError(f"{where}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UfssError(f"{where}: not TOML: {exc}") from None
    unknown = sorted(set(doc) - set(FORMAT_KEYS))
    if unknown:
        raise UfssError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: "
                        + "; ".join(f"{k} ({v})" for k, v in FORMAT_KEYS.items()))

    def typed(key: str, kind: type, default: Any) -> Any:
        v = doc.get(key, default)
        if not isinstance(v, kind):
            raise UfssError(f"{where}: {key}: {FORMAT_KEYS[key]} is required, not {v!r}")
        return v

    entries: list[str] = []
    time = typed("time", str, "")
    if time:
        entries.append(f"time={time}")
    mp = typed("map", dict, {})
    for k, v in mp.items():
        if not isinstance(v, str):
            raise UfssError(f"{where}: map.{k}: a string \"EXPR:unit\" is required, not {v!r}")
        entries.append(f"{k}={v}")
    segs = typed("segments", list, [])
    conds = typed("where", list, [])
    for key, lst in (("segments", segs), ("where", conds)):
        if not all(isinstance(s, str) for s in lst):
            raise UfssError(f"{where}: {key}: {FORMAT_KEYS[key]} is required")
    delim = _delimiter(typed("delimiter", str, "") or None, f"{where}: delimiter")
    typed("description", str, "")

    def duration(key: str) -> float | None:
        v = typed(key, str, "")
        if not v:
            return None
        try:
            s = parse_quantity(v, "time")
        except UfssError as exc:
            raise UfssError(f"{where}: {key}: {exc}") from None
        if not s > 0:
            raise UfssError(f"{where}: {key}: must be > 0")
        return s

    hold = typed("input_hold", str, "") or None
    return LogFormat(
        input_hold=_input_hold(hold, f"{where}: input_hold"),
        map=tuple(parse_map(entries, where)),
        delimiter=delim,
        segments=tuple(parse_segment(s, f"{where}: segments") for s in segs),
        where=tuple(_condition(c, f"{where}: where") for c in conds),
        gap_s=duration("gap"),
        tolerance_s=duration("tolerance"),
        source=where,
    )


def _input_hold(v: str | None, where: str) -> str | None:
    """A checked :data:`INPUT_HOLDS` value (None stays None)."""
    if v is not None and v not in INPUT_HOLDS:
        raise UfssError(f"{where}: {v!r}: allowed {', '.join(INPUT_HOLDS)}")
    return v


_DELIMITER_NAMES = {"tab": "\t", "\\t": "\t", "space": " ", "whitespace": "whitespace"}


def _delimiter(text: str | None, where: str) -> str | None:
    """A delimiter option: one character, ``tab``, ``space`` or ``whitespace``."""
    if text is None:
        return None
    d = _DELIMITER_NAMES.get(text, text)
    if d != "whitespace" and len(d) != 1:
        raise UfssError(f"{where}: {text!r}: one character, tab, space or whitespace is "
                        "required")
    return d


def _condition(text: str, where: str) -> Expression:
    try:
        return parse_expression(text, condition=True)
    except UfssError as exc:
        raise UfssError(f"{where}: {exc}") from None


# --- reading tables -------------------------------------------------------------------------

def read_table(path: str | os.PathLike[str], delimiter: str | None = None) -> Any:
    """Read a log file as a :class:`pandas.DataFrame`.

    Parameters
    ----------
    path
        A CSV (any delimiter; ``.csv``, ``.txt``, ``.dat``, ``.tsv``...), a Parquet file
        (``.parquet``) or a telemetry file of ``ufss run`` (CSV or Parquet; its column names
        carry their units, ``depth_ft``, ``elevator_cmd_deg``).
    delimiter
        One character, ``"whitespace"``, or ``None`` to sniff it from the first lines.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise UfssError(f"{p}: no such log file")
    try:
        if p.suffix.lower() in (".parquet", ".pq"):
            return pd.read_parquet(p)
        if delimiter is None:
            delimiter = _sniff(p)
        if delimiter == "whitespace":
            frame = pd.read_csv(p, sep=r"\s+", comment="#")
        else:
            frame = pd.read_csv(p, sep=delimiter, skipinitialspace=True, comment="#")
        lines = _data_lines(p, len(frame))
        if lines is not None:
            frame.attrs[LINES_ATTR] = lines
        return frame
    except UfssError:
        raise
    except Exception as exc:  # pandas/pyarrow raise many kinds; all mean "cannot read"
        raise UfssError(f"{p}: cannot read as a table: {str(exc).splitlines()[0]}") from None


#: ``DataFrame.attrs`` key of the file line number (1-based) of each data row of a CSV read by
#: :func:`read_table` (comment and blank lines skipped by the reader are counted).
LINES_ATTR = "ufss_lines"


def _data_lines(p: Path, rows: int) -> NDArray[np.int64] | None:
    """The 1-based file line of each of the ``rows`` data rows of a CSV: lines that are
    blank once a ``#`` comment is removed are skipped, the first other line is the header.
    None when the count does not match (e.g. quoted fields spanning lines)."""
    try:
        with p.open(newline="") as f:
            kept = [i for i, ln in enumerate(f, start=1) if ln.split("#", 1)[0].strip()]
    except (OSError, UnicodeDecodeError):
        return None
    if len(kept) - 1 != rows:
        return None
    return np.asarray(kept[1:], dtype=np.int64)


def _row_lines(frame: Any) -> NDArray[np.int64]:
    """File line of each row of a frame (:data:`LINES_ATTR`), else row number + 2 (header =
    line 1)."""
    lines = frame.attrs.get(LINES_ATTR)
    if lines is not None and len(lines) == len(frame):
        return np.asarray(lines, dtype=np.int64)
    return np.arange(len(frame), dtype=np.int64) + 2


def _sniff(p: Path) -> str:
    try:
        with p.open(newline="") as f:
            head = [ln for ln in (f.readline() for _ in range(20))
                    if ln.strip() and not ln.startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise UfssError(f"{p}: cannot read: {exc}") from None
    if not head:
        raise UfssError(f"{p}: empty file: a header line of column names is required")
    sample = "".join(head)
    try:
        return csv.Sniffer().sniff(sample, delimiters=",;\t|").delimiter
    except csv.Error:
        return "whitespace" if len(head[0].split()) > 1 else ","


# --- the imported log -----------------------------------------------------------------------

@dataclass(frozen=True)
class Channel:
    """One signal of an imported log, on the model's grid.

    Attributes
    ----------
    name
        Model signal name.
    unit
        The model's unit (values are converted to it).
    role
        ``"input"`` (held) or ``"output"`` (interpolated; NaN = not measured).
    source
        The map entry it came from (``"depth=depth_m:m"``), or ``"not logged"``.
    values
        Values on the grid, one per row of :attr:`Log.time_s`.
    """

    name: str
    unit: str
    role: str
    source: str
    values: Array = field(repr=False)


@dataclass(frozen=True)
class Log:
    """A log brought onto a model's grid (:func:`load`).

    Attributes
    ----------
    sources
        The files read.
    time_s
        Grid times (s from each file's first row; they restart at each file).
    segment
        Segment number of each row (a new number starts a segment).
    channels
        Model signal name -> :class:`Channel`, inputs then outputs in model order.
    summary
        What was done, one line per file, for printing.
    input_hold
        How the inputs were taken between rows (:data:`INPUT_HOLDS`).
    input_hold_source
        Who said so: ``"default"`` (nobody: a row's command held until the next row, the
        identifier's assumption, which the identifier's rate check then tests), else where
        it was declared (``"command line"`` or the log-format file, e.g. ``telemetry``).
    """

    sources: tuple[str, ...]
    time_s: Array = field(repr=False)
    segment: NDArray[np.int64] = field(repr=False)
    channels: Mapping[str, Channel] = field(repr=False)
    summary: str = ""
    input_hold: str = "zero"
    input_hold_source: str = "default"

    @property
    def input_hold_declared(self) -> bool:
        """Whether the user or the log format said how the inputs are held."""
        return self.input_hold_source != "default"

    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return int(len(np.unique(self.segment)))

    def columns(self) -> dict[str, Array]:
        """The columns the native identifier reads: ``t_s``, ``segment`` and
        ``<signal>_<unit>`` in model units (NaN = missing output)."""
        out: dict[str, Array] = {"t_s": self.time_s, "segment": self.segment.astype(float)}
        for c in self.channels.values():
            out[c.name + _model_suffix(c.unit)] = c.values
        return out

    def to_pandas(self) -> Any:
        """:meth:`columns` as a :class:`pandas.DataFrame`."""
        import pandas as pd

        return pd.DataFrame(self.columns())


def _raw_time(frame: Any, entry: MapEntry | None, where: str, time_unit: str | None) -> Array:
    """The time column in seconds."""
    import pandas as pd

    if entry is None:
        name = next((c for c in TIME_COLUMNS if c in frame.columns), None)
        if name is None:
            raise UfssError(f"{where}: no time column ({', '.join(TIME_COLUMNS)}); name it "
                            "in the map: --map time=COLUMN:unit")
        entry = MapEntry("time", parse_expression(f"`{name}`"), None)
    assert entry.expression is not None
    cols = entry.expression.names
    if len(cols) == 1 and cols[0] in frame.columns and not (
            pd.api.types.is_numeric_dtype(frame[cols[0]])
            or pd.api.types.is_datetime64_any_dtype(frame[cols[0]])):
        try:  # date-time text (ISO 8601 and the like)
            frame = frame.assign(**{cols[0]: pd.to_datetime(frame[cols[0]], utc=True)})
        except (ValueError, TypeError):
            raise UfssError(f"{where}: time column {cols[0]!r} is neither numbers nor date-times"
                            ) from None
    if len(cols) == 1 and cols[0] in frame.columns and (
            pd.api.types.is_datetime64_any_dtype(frame[cols[0]])):
        t = frame[cols[0]]
        if t.isna().any():
            line = _row_lines(frame)[int(np.argmax(t.isna().to_numpy()))]
            raise UfssError(f"{where}: line {line}: time is missing")
        return ((t - t.iloc[0]).dt.total_seconds()).to_numpy(dtype=float)
    unit = time_unit or entry.unit or (_suffix_unit(cols[0]) if len(cols) == 1 else None)
    if unit is None and len(cols) == 1 and cols[0] in ("t", "time", "timestamp"):
        raise UfssError(f"{where}: time column {cols[0]!r} has no unit: give it "
                        f"(--time-unit s, or --map time={cols[0]}:s)")
    if unit is None or _dimension(unit) != "time":
        raise UfssError(f"{where}: time {entry.expression.text!r}: unit {unit!r} is not a time "
                        f"unit; allowed: {', '.join(UNITS['time'])}")
    return _evaluate(entry, frame, where) * _factor(unit)


def _evaluate(entry: MapEntry, frame: Any, where: str) -> Array:
    assert entry.expression is not None
    missing = [n for n in entry.expression.names if n not in frame.columns]
    if missing:
        raise UfssError(f"{where}: {entry.text}: no column {missing[0]!r}; the log has "
                        f"{', '.join(map(str, frame.columns))}")
    cols = {}
    for n in entry.expression.names:
        try:
            cols[n] = frame[n].to_numpy(dtype=float, na_value=np.nan)
        except (TypeError, ValueError):
            raise UfssError(f"{where}: {entry.text}: column {n!r} is not numeric") from None
    if not cols:
        cols = {"": np.zeros(len(frame))}
    return entry.expression.evaluate(cols)


def _auto_entry(frame: Any, signal: str, unit: str) -> MapEntry | None:
    """``<signal>_<suffix>`` columns of the signal's dimension (the native naming rule)."""
    dim = _dimension(unit)
    for c in map(str, frame.columns):
        if dim == "dimensionless" and c == signal:
            return MapEntry(signal, parse_expression(f"`{c}`"), "1")
        if c.startswith(signal + "_"):
            u = _suffix_unit(c)
            tail = c[len(signal) + 1:]
            if u is not None and _dimension(u) == dim and tail.replace("_", "/") == u:
                return MapEntry(signal, parse_expression(f"`{c}`"), u)
    legacy = {"dps": "deg/s", "fps": "ft/s", "mps": "m/s", "rps": "rad/s", "deg_s": "deg/s"}
    for suffix, u in legacy.items():
        c = f"{signal}_{suffix}"
        if c in frame.columns and _dimension(u) == dim:
            return MapEntry(signal, parse_expression(f"`{c}`"), u)
    return None


def _signal_values(entry: MapEntry, frame: Any, model: ModelSignals, where: str) -> Array:
    """A mapped signal's raw values in the model's unit."""
    unit = entry.unit
    assert entry.expression is not None
    if unit is None:
        units = {_suffix_unit(n) for n in entry.expression.names}
        unit = units.pop() if len(units) == 1 else None
    want = model.unit(entry.signal)
    dim = _dimension(want) or "dimensionless"  # model units were checked by model_signals
    if unit is None:
        if dim != "dimensionless":
            raise UfssError(f"{where}: {entry.text}: no unit; write {entry.text}:UNIT with a "
                            f"{dim} unit ({', '.join(UNITS[dim])})")
        unit = "1"
    if _dimension(unit) != dim:
        allowed = "none (dimensionless)" if dim == "dimensionless" else ", ".join(UNITS[dim])
        raise UfssError(f"{where}: {entry.text}: unit {unit} is a {_dimension(unit)}, but "
                        f"{entry.signal} is a {dim} (model unit {want}); allowed: {allowed}")
    return _evaluate(entry, frame, where) * (_factor(unit) / _factor(want))


@dataclass
class _Raw:
    """One file's raw rows, mapped: time (s from the first row) and model signals."""

    where: str
    t: Array
    lines: NDArray[np.int64]
    values: dict[str, Array]
    sources: dict[str, str]
    units: dict[str, str | None]
    columns: dict[str, Array]


def _frame_of(log: Any, delimiter: str | None) -> tuple[Any, str]:
    """A log argument as a data frame and the name messages use."""
    import pandas as pd

    if isinstance(log, (str, os.PathLike)):
        path = data_files.resolve("logs", log)
        return read_table(path, delimiter), str(path)
    if hasattr(log, "columns") and hasattr(log, "__getitem__"):
        return log, "<data>"
    if isinstance(log, Mapping):
        try:
            return pd.DataFrame(dict(log)), "<data>"
        except ValueError as exc:
            raise UfssError(f"<data>: not a table of columns: {exc}") from None
    raise UfssError("a log is a file path, a shipped log name, a pandas DataFrame or a "
                    f"mapping of named columns, not {type(log).__name__}")


def _read_raw(log: Any, model: ModelSignals, fmt: LogFormat, time_unit: str | None) -> _Raw:
    frame, where = _frame_of(log, fmt.delimiter)
    if len(frame) == 0:
        raise UfssError(f"{where}: no data rows")
    entries = {e.signal: e for e in fmt.map}
    allowed = ["time"] + model.names
    for s in entries:
        if s not in allowed:
            raise UfssError(f"{where}: map: {s!r} is not a signal of {model.file}; allowed: "
                            f"{', '.join(allowed)}")
    t = _raw_time(frame, entries.get("time"), where, time_unit)
    lines = _row_lines(frame)
    values: dict[str, Array] = {}
    sources: dict[str, str] = {}
    for name, unit in model.inputs + model.outputs:
        entry = entries.get(name) or _auto_entry(frame, name, unit)
        is_input = (name, unit) in model.inputs
        if entry is None or entry.expression is None:
            if is_input:
                raise UfssError(f"{where}: no column for input {name!r} (model unit {unit}); "
                                f"map it: --map {name}=COLUMN:UNIT (log columns: "
                                f"{', '.join(map(str, frame.columns))})")
            values[name] = np.full(len(frame), np.nan)
            sources[name] = "not logged"
            continue
        values[name] = _signal_values(entry, frame, model, where)
        sources[name] = entry.text
    bad = ~np.isfinite(t)
    if bad.any():
        raise UfssError(f"{where}: line {lines[bad][0]}: time is missing or not a number")
    dec = np.nonzero(np.diff(t) <= 0)[0]
    if len(dec):
        i = dec[0] + 1
        raise UfssError(f"{where}: line {lines[i]}: time {t[i]:g} s does not increase "
                        f"(previous row {t[i - 1]:g} s)")
    for name, v in values.items():
        inf = np.isinf(v)
        if inf.any():
            raise UfssError(f"{where}: line {lines[inf][0]}: {sources[name]}: infinite value")
    numeric: dict[str, Array] = {}
    units: dict[str, str | None] = {}
    for c in map(str, frame.columns):
        try:
            numeric[c] = frame[c].to_numpy(dtype=float, na_value=np.nan)
            units[c] = _suffix_unit(c)
        except (TypeError, ValueError):
            continue
    for name in values:
        numeric[name] = values[name]
        units[name] = model.unit(name)
    return _Raw(where, t - t[0], lines, values, sources, units, numeric)


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Index ranges [a, b) where ``mask`` is true."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.nonzero(d == 1)[0].tolist(), np.nonzero(d == -1)[0].tolist()))


def _step_means(t: Array, u: Array, grid: Array, dt: float) -> Array:
    """The mean over [g, g + Dt) of u interpolated linearly between its rows (held beyond
    the last row): exact integrals of the piecewise-linear command."""
    if len(t) < 2:
        return np.full(len(grid), u[0])
    area = np.r_[0.0, np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(t))]

    def integral(x: Array) -> Array:  # of u from t[0] to x
        xc = np.minimum(x, t[-1])
        j = np.clip(np.searchsorted(t, xc, side="right") - 1, 0, len(t) - 2)
        h = xc - t[j]
        slope = (u[j + 1] - u[j]) / (t[j + 1] - t[j])
        return area[j] + u[j] * h + 0.5 * slope * h * h + u[-1] * (x - xc)

    return (integral(grid + dt) - integral(grid)) / dt


def _resample(raw: _Raw, a: int, b: int, model: ModelSignals, tol: float,
              hold: str = "zero") -> dict[str, Array]:
    """Rows a..b of one segment onto t_a + k Dt: inputs held (or, ``hold="linear"``,
    interpolated and averaged over each step), outputs interpolated."""
    dt = model.dt_s
    t = raw.t[a:b]
    n = int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    grid = t[0] + dt * np.arange(n)
    out: dict[str, Array] = {"t": grid}
    held = np.searchsorted(t, grid + 1e-9 * dt, side="right") - 1
    for name, _ in model.inputs:
        u = raw.values[name][a:b]
        out[name] = _step_means(t, u, grid, dt) if hold == "linear" else u[held]
    for name, _ in model.outputs:
        y = raw.values[name][a:b]
        ok = ~np.isnan(y)
        if ok.sum() == 0:
            out[name] = np.full(n, np.nan)
            continue
        ts, ys = t[ok], y[ok]
        v = np.interp(grid, ts, ys)
        j = np.clip(np.searchsorted(ts, grid), 1, max(len(ts) - 1, 1))
        near = np.minimum(np.abs(grid - ts[j - 1]), np.abs(grid - ts[np.minimum(j, len(ts) - 1)]))
        v[near > tol] = np.nan
        out[name] = v
    return out


def _plural(n: int, word: str) -> str:
    return f"{n:,} {word}" + ("" if n == 1 else "s")


def _segments_of(raw: _Raw, fmt: LogFormat, model: ModelSignals,
                 gap: float) -> tuple[list[tuple[int, int]], list[str]]:
    """Row ranges of one file's segments after gaps, time ranges and conditions."""
    notes: list[str] = []
    n = len(raw.t)
    keep = np.ones(n, dtype=bool)
    # An empty input cell holds the last command (zero-order); rows before the first command
    # of any input are dropped (a command cannot be invented).
    for name, _ in model.inputs:
        v = raw.values[name]
        seen = ~np.isnan(v)
        last = np.maximum.accumulate(np.where(seen, np.arange(n), -1))
        keep &= last >= 0
        raw.values[name] = v[np.maximum(last, 0)]
    if fmt.segments:
        inside = np.zeros(n, dtype=bool)
        for lo, hi in fmt.segments:
            inside |= (raw.t >= lo) & (raw.t <= hi)
        if not inside.any():
            span = f"0 to {raw.t[-1]:g} s"
            raise UfssError(f"{raw.where}: no rows in the requested segment(s) "
                            + ", ".join(f"{lo:g}:{hi:g} s" for lo, hi in fmt.segments)
                            + f"; the log covers {span} (from its first row)")
    else:
        inside = np.ones(n, dtype=bool)
    for cond in fmt.where:
        missing = [m for m in cond.names if m not in raw.columns]
        if missing:
            raise UfssError(f"{raw.where}: where {cond.text!r}: no column or signal "
                            f"{missing[0]!r}; known: {', '.join(raw.columns)}")
        ok = cond.evaluate({m: raw.columns[m] for m in cond.names}, raw.units) != 0
        notes.append(f"where {cond.text}: {100 * ok.mean():.0f} % of rows")
        inside &= ok
    if fmt.segments or fmt.where:
        if not (inside & keep).any():
            raise UfssError(f"{raw.where}: no rows satisfy the requested segments/conditions")
    ranges: list[tuple[int, int]] = []
    n_gaps = 0
    for a, b in _runs(inside & keep):
        cuts = np.nonzero(np.diff(raw.t[a:b]) > gap)[0]
        n_gaps += len(cuts)
        starts = [a] + (cuts + a + 1).tolist()
        ends = (cuts + a + 1).tolist() + [b]
        ranges.extend(zip(starts, ends))
    short = [(a, b) for a, b in ranges if raw.t[b - 1] - raw.t[a] < model.batch_s]
    ranges = [r for r in ranges if r not in short]
    if n_gaps:
        notes.append(f"{_plural(n_gaps, 'gap')} > {gap:g} s")
    if short:
        notes.append(f"{_plural(len(short), 'piece')} shorter than batch_s "
                     f"{model.batch_s:g} s dropped ({sum(b - a for a, b in short)} rows)")
    if not ranges:
        raise UfssError(f"{raw.where}: nothing left to identify from: every piece between gaps "
                        f"(> {gap:g} s) is shorter than one batch ({model.batch_s:g} s)")
    return ranges, notes


def load(
    logs: Any,
    model: str | os.PathLike[str],
    *,
    map: str | Sequence[str] | None = None,
    format: str | os.PathLike[str] | LogFormat | None = None,
    delimiter: str | None = None,
    time_unit: str | None = None,
    segments: Iterable[str | tuple[float, float]] = (),
    where: Iterable[str] = (),
    gap: float | None = None,
    tolerance: float | None = None,
    input_hold: str | None = None,
) -> Log:
    """Read one or several logs and bring them onto the model's grid.

    Parameters
    ----------
    logs
        A log file, a shipped log name, a pandas DataFrame or mapping of columns, or a list
        of them (identified together: each log at least one segment).
    model
        Model file or shipped model name.
    map
        Column map ``signal=EXPR:unit,...`` (:func:`parse_map`); signals not mapped are
        looked up as ``<signal>_<unit>`` columns; an output found nowhere is not measured.
    format
        A log-format file or shipped name (:func:`read_format`), or a :class:`LogFormat`;
        the other arguments override it.
    delimiter
        CSV delimiter, ``"whitespace"``, or ``None`` (sniffed).
    time_unit
        Unit of the time column when its name does not say (``"s"``, ``"min"``, ``"h"``).
    segments
        Time ranges ``"100s:900s"`` (from each log's first row) or ``(start_s, end_s)``.
    where
        Conditions rows must satisfy (``"rpm > 100"``, ``"depth > 2m"``).
    gap
        Sample interval (s) that ends a segment; default 5 median intervals, at least 2 Dt.
    tolerance
        Outputs are interpolated at grid times within this (s) of a sample; default Dt / 2.
    input_hold
        :data:`INPUT_HOLDS`: ``"zero"`` (default: a row's command held until the next row)
        or ``"linear"`` (interpolated between rows and averaged over each fine step).

    Returns
    -------
    Log
        On the grid, with a :attr:`Log.summary` of what was done.
    """
    spec = model_signals(model)
    fmt = LogFormat()
    if isinstance(format, LogFormat):
        fmt = format
    elif format is not None:
        fmt = read_format(format)
    delimiter = _delimiter(delimiter, "--delimiter")
    if time_unit is not None and _dimension(time_unit) != "time":
        raise UfssError(f"time unit {time_unit!r}: allowed {', '.join(UNITS['time'])}")
    over = LogFormat(
        map=tuple(parse_map(map)) if map else (),
        delimiter=delimiter,
        segments=tuple(s if isinstance(s, tuple) else parse_segment(s) for s in segments),
        where=tuple(_condition(w, "--where") for w in where),
        gap_s=gap,
        tolerance_s=tolerance,
        input_hold=_input_hold(input_hold, "input_hold"),
    )
    hold_source = ("command line" if over.input_hold else
                   Path(fmt.source).stem if fmt.input_hold else "default")
    fmt = fmt.merged(over)
    hold = fmt.input_hold or "zero"
    paths = list(logs) if isinstance(logs, (list, tuple)) else [logs]
    if not paths:
        raise UfssError("no log given")
    tol = fmt.tolerance_s if fmt.tolerance_s is not None else spec.dt_s / 2
    parts: dict[str, list[Array]] = {k: [] for k in ["t", "segment"] + spec.names}
    lines: list[str] = []
    sources: list[str] = []
    seg_no = 0
    found: dict[str, str] = {}
    for p in paths:
        raw = _read_raw(p, spec, fmt, time_unit)
        iv = np.diff(raw.t)
        med = float(np.median(iv)) if len(iv) else spec.dt_s
        gap_s = fmt.gap_s if fmt.gap_s is not None else max(5 * med, 2 * spec.dt_s)
        ranges, notes = _segments_of(raw, fmt, spec, gap_s)
        n_meas = 0
        for a, b in ranges:
            r = _resample(raw, a, b, spec, tol, hold)
            for k in spec.names + ["t"]:
                parts[k].append(r[k])
            parts["segment"].append(np.full(len(r["t"]), seg_no, dtype=float))
            seg_no += 1
            n_meas += sum(int(np.sum(~np.isnan(r[o]))) for o, _ in spec.outputs)
        for name, src in raw.sources.items():
            found.setdefault(name, src) if src == "not logged" else found.__setitem__(name, src)
        rows = sum(len(x) for x in parts["t"][-len(ranges):])
        lo, hi = (float(np.min(iv)), float(np.max(iv))) if len(iv) else (0.0, 0.0)
        spread = ("one row" if not len(iv) else f"{lo:.3g} s" if f"{lo:.3g}" == f"{hi:.3g}"
                  else f"{lo:.3g}-{hi:.3g} s (median {med:.3g} s)")
        lines.append(
            f"{Path(raw.where).name}: {len(raw.t):,} rows at {spread} onto Dt = {spec.dt_s:g} s "
            f"({rows:,} grid rows): inputs "
            + _hold_text(hold, hold_source)
            + ", outputs interpolated within "
            f"{tol:g} s of a sample; {_plural(len(ranges), 'segment')}"
            + (f" ({'; '.join(notes)})" if notes else ""))
        sources.append(raw.where)
    not_measured = [o for o, _ in spec.outputs if found.get(o) == "not logged"]
    if not_measured and len(not_measured) == len(spec.outputs):
        raise UfssError(f"{', '.join(sources)}: no output of {spec.file} is in the log "
                        f"({', '.join(not_measured)}); map at least one: --map "
                        f"{not_measured[0]}=COLUMN:UNIT")
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    if all(np.isnan(cat[o]).all() for o, _ in spec.outputs):
        raise UfssError(f"{', '.join(sources)}: every output sample is missing after "
                        f"resampling (tolerance {tol:g} s); nothing to identify from")
    if not_measured:
        lines.append(f"not measured (no channel): {', '.join(not_measured)}")
    channels: dict[str, Channel] = {}
    for name, unit in spec.inputs + spec.outputs:
        role = "input" if (name, unit) in spec.inputs else "output"
        channels[name] = Channel(name, unit, role, found.get(name, "not logged"), cat[name])
    return Log(tuple(sources), cat["t"], cat["segment"].astype(np.int64), channels,
               "\n".join(lines), hold, hold_source)


def _hold_text(hold: str, source: str) -> str:
    """How the summary says the inputs were taken between rows, and on whose word."""
    if hold == "zero":
        what = "held (zero-order: a row's command until the next row"
    else:
        what = "interpolated between rows and averaged over each step (first-order hold"
    who = "the default, tested by the rate check" if source == "default" else f"as {source} says"
    return f"{what}; {who})"
