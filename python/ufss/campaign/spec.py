"""Campaign files: the factors of a campaign, their levels or distributions, and the design
that expands them into runs (issue #11, item 1).

A campaign file is TOML, read strictly like mission files: an unknown key, a factor its kind
does not take, a level of the wrong type or unit, a distribution with impossible bounds or
an empty campaign is refused with one message naming the file and the key.

.. code-block:: toml

    name = "qualification"
    kind = "mission"              # one run kind (ufss.campaign.kinds.KINDS)
    seed = 2026                   # the campaign seed: every run's seed derives from it
    design = "lhs"                # "factorial", "list" or "lhs" (Latin hypercube)
    size = 1000                   # lhs: how many configurations
    seeds = 1                     # runs (seeds) per configuration

    [factors]
    mission = "survey"                          # one level: fixed
    fix = ["omega", "gps"]                      # levels: crossed (factorial), or sampled (lhs)
    current_speed = { uniform = ["0kn", "1kn"] }            # lhs only
    noise_scale = { normal = [1.0, 0.2], low = 0.5, high = 1.5 }
    fault = { choice = ["none", "faults"] }

    [[run]]                       # design = "list": one table per configuration
    current_speed = "0.5kn"

Expansion (:func:`expand`): configuration ``c`` (in design order) with seed number ``k``
(``0 <= k < seeds``) is run ``c * seeds + k``. ``--limit K`` takes runs ``0 .. K-1``.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import UfssError
from ..units import parse_quantity
from .kinds import KINDS, Factor, RunKind

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Campaign", "load_campaign", "parse_campaign", "expand", "run_seed",
           "DESIGNS", "DESIGN_KEY", "MAX_RUNS"]

#: The ways a campaign's factors are expanded into configurations.
DESIGNS: tuple[str, ...] = ("factorial", "list", "lhs")
#: The spawn key of the Latin-hypercube sampler's generator: ``SeedSequence(seed,
#: spawn_key=(DESIGN_KEY,))``, apart from every run's ``(index,)`` (indices are below it).
DESIGN_KEY = 2**32
#: Most runs one campaign expands to (run indices stay below :data:`DESIGN_KEY`).
MAX_RUNS = 2**32 - 1
_TOP = {"name", "description", "kind", "seed", "design", "size", "seeds", "factors", "run"}
_DISTRIBUTIONS = {"uniform", "normal", "choice"}


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: its configurations expanded, each holding one SI level per factor
    of the kind (``None`` for an optional factor left unset).

    Attributes
    ----------
    name, description
        From the file (the name defaults to the file stem).
    kind
        The run kind.
    seed
        The campaign seed (0 <= seed < 2**64).
    seeds
        Runs per configuration.
    configs
        The configurations in design order.
    text, source
        The file's text and path (``spec_sha256`` is the hash of the text).
    """

    name: str
    description: str
    kind: RunKind
    seed: int
    seeds: int
    configs: tuple[Mapping[str, Any], ...]
    text: str
    source: str
    design: str = "factorial"
    set_factors: tuple[str, ...] = field(default=())

    @property
    def runs(self) -> int:
        """How many runs the campaign expands to."""
        return len(self.configs) * self.seeds

    @property
    def spec_sha256(self) -> str:
        """SHA-256 of the campaign file's text: what identifies the campaign in an output
        folder."""
        return hashlib.sha256(self.text.encode()).hexdigest()

    def run(self, index: int) -> tuple[Mapping[str, Any], int]:
        """The configuration and seed of run ``index``."""
        return self.configs[index // self.seeds], run_seed(self.seed, index)


def run_seed(campaign_seed: int, index: int) -> int:
    """The seed of run ``index``: the first 64-bit word of
    ``numpy.random.SeedSequence(campaign_seed, spawn_key=(index,))``, the same whatever the
    order, the number of workers or the machine."""
    ss = np.random.SeedSequence(campaign_seed, spawn_key=(index,))
    return int(ss.generate_state(1, dtype=np.uint64)[0])


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file (a path, or a shipped campaign name).

    Raises
    ------
    UfssError
        Naming the file and the key.
    """
    from .. import data

    p = data.resolve("campaigns", path)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise UfssError(f"{p}: cannot read: {exc}") from None
    return parse_campaign(text, p)


def parse_campaign(text: str, source: str | Path) -> Campaign:
    """Parse and validate campaign TOML text; ``source`` names the file in messages (and
    relative mission, vehicle and scenario paths are taken from its folder).

    Phases: the TOML, the top-level keys, the kind, the seeds, the factors, the design.
    """
    where = str(source)

    def fail(key: str, message: str) -> UfssError:
        return UfssError(f"{where}: {key}: {message}" if key else f"{where}: {message}")

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail("", f"not TOML: {exc}") from None
    unknown = sorted(set(doc) - _TOP)
    if unknown:
        raise fail(unknown[0], f"unknown key; allowed: {', '.join(sorted(_TOP))}")
    kind = _kind(doc, fail)
    seed = _integer(doc, "seed", 0, 2**64 - 1, fail, default=0)
    seeds = _integer(doc, "seeds", 1, MAX_RUNS, fail, default=1)
    design = doc.get("design", "factorial")
    if design not in DESIGNS:
        raise fail("design", f"{design!r} is not a design; allowed: {', '.join(DESIGNS)}")
    factors = doc.get("factors", {})
    if not isinstance(factors, dict):
        raise fail("factors", "must be a table of factor = level(s)")
    for k in factors:
        _factor(kind, k, "factors", fail)
    base = Path(source).parent
    if design == "list":
        configs = _list_design(doc, kind, factors, base, fail)
    else:
        if "run" in doc:
            raise fail("run", f'[[run]] tables are for design = "list", not {design!r}')
        if design == "factorial":
            if "size" in doc:
                raise fail("size", 'only design = "lhs" takes a size')
            configs = _factorial(kind, factors, base, fail)
        else:
            size = _integer(doc, "size", 1, MAX_RUNS, fail, default=None)
            configs = _lhs(kind, factors, size, seed, base, fail)
    if not configs:
        raise fail("", "the campaign is empty: no run to make")
    if len(configs) * seeds > MAX_RUNS:
        raise fail("seeds", f"{len(configs)} configurations x {seeds} seeds is over "
                            f"{MAX_RUNS} runs")
    name = doc.get("name", Path(source).stem)
    if not isinstance(name, str) or not name.strip():
        raise fail("name", "must be non-empty text")
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise fail("description", "must be text")
    check = getattr(kind, "check", None)
    if check is not None:
        try:
            check(configs)
        except UfssError as exc:
            raise fail("", str(exc)) from None
    set_factors = tuple(sorted(set(factors) | {k for r in doc.get("run", []) for k in r}))
    return Campaign(name=name, description=description, kind=kind, seed=seed, seeds=seeds,
                    configs=tuple(configs), text=text, source=where, design=design,
                    set_factors=set_factors)


def _kind(doc: dict[str, Any], fail: Any) -> RunKind:
    from . import load_kinds

    load_kinds()
    name = doc.get("kind")
    if name is None:
        raise fail("kind", f"missing; give one run kind: {', '.join(sorted(KINDS))}")
    if not isinstance(name, str) or name not in KINDS:
        raise fail("kind", f"{name!r} is not a run kind; allowed: {', '.join(sorted(KINDS))}")
    return KINDS[name]


def _integer(doc: dict[str, Any], key: str, low: int, high: int, fail: Any,
             default: int | None) -> int:
    v = doc.get(key, default)
    if v is None:
        raise fail(key, f"missing; give an integer {low} to {high}")
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise fail(key, f"{v!r} is not an integer {low} to {high}")
    return v


def _factor(kind: RunKind, name: str, where: str, fail: Any) -> Factor:
    try:
        return kind.factors[name]
    except KeyError:
        raise fail(f"{where}.{name}", f"not a factor of kind {kind.name!r}; allowed: "
                                      f"{', '.join(kind.factors)}") from None


def level(f: Factor, value: Any, key: str, base: Path, fail: Any) -> Any:
    """One level of a factor, checked and in SI (numbers with a dimension carry their unit,
    ``"0.5kn"``); a relative path level of a ``text`` factor is taken from ``base`` when the
    file exists there."""
    if f.type == "number":
        if f.dimension is not None:
            if not isinstance(value, str):
                raise fail(key, f"{value!r} has no unit; {f.name} is a {f.dimension} "
                                f"with its unit, e.g. \"1{_unit_example(f.dimension)}\"")
            try:
                x = parse_quantity(value, f.dimension)
            except UfssError as exc:
                raise fail(key, str(exc)) from None
        else:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise fail(key, f"{value!r} is not a number")
            x = float(value)
            if not math.isfinite(x):
                raise fail(key, f"{value!r} is not finite")
        _bounds(f, x, key, fail)
        return x
    if f.type == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail(key, f"{value!r} is not an integer")
        _bounds(f, value, key, fail)
        return value
    if f.type == "bool":
        if not isinstance(value, bool):
            raise fail(key, f"{value!r} is not true or false")
        return value
    if not isinstance(value, str) or not value.strip():
        raise fail(key, f"{value!r} is not text" + (f"; allowed: {', '.join(f.choices)}"
                                                    if f.choices else ""))
    if f.type == "choice" and value not in f.choices:
        raise fail(key, f"{value!r} is not allowed; allowed: {', '.join(f.choices)}")
    if f.type == "text" and ("/" in value or value.endswith(".toml")):
        p = base / value
        if p.is_file():
            return str(p)
    return value


def _unit_example(dimension: str) -> str:
    from ..units import UNITS

    return list(UNITS[dimension])[-1]


def _bounds(f: Factor, x: float, key: str, fail: Any) -> None:
    if (f.low is not None and x < f.low) or (f.high is not None and x > f.high):
        lo = "-inf" if f.low is None else f"{f.low:g}"
        hi = "inf" if f.high is None else f"{f.high:g}"
        unit = f" (SI, {_si(f)})" if f.dimension else ""
        raise fail(key, f"{x:g} is out of range; {f.name} is {lo} to {hi}{unit}")


def _si(f: Factor) -> str:
    from ..units import si_unit

    return si_unit(f.dimension or "")


def _defaults(kind: RunKind, fail: Any, given: set[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, f in kind.factors.items():
        if name in given:
            continue
        if f.default is None and not f.optional:
            raise fail(f"factors.{name}", f"missing: kind {kind.name!r} needs it ({f.help})")
        out[name] = f.default
    return out


def _levels(f: Factor, value: Any, key: str, base: Path, fail: Any) -> list[Any]:
    if isinstance(value, dict):
        raise fail(key, 'a distribution needs design = "lhs"')
    values = value if isinstance(value, list) else [value]
    if not values:
        raise fail(key, "no level given")
    return [level(f, v, f"{key}[{i + 1}]" if isinstance(value, list) else key, base, fail)
            for i, v in enumerate(values)]


def _factorial(kind: RunKind, factors: dict[str, Any], base: Path,
               fail: Any) -> list[dict[str, Any]]:
    fixed = _defaults(kind, fail, set(factors))
    names = list(factors)
    axes = [_levels(kind.factors[n], factors[n], f"factors.{n}", base, fail) for n in names]
    count = math.prod(len(a) for a in axes)
    if count > MAX_RUNS:
        raise fail("factors", f"the full factorial has {count} configurations, over {MAX_RUNS}")
    return [{**fixed, **dict(zip(names, combo))} for combo in itertools.product(*axes)]


def _list_design(doc: dict[str, Any], kind: RunKind, factors: dict[str, Any], base: Path,
                 fail: Any) -> list[dict[str, Any]]:
    if "size" in doc:
        raise fail("size", 'only design = "lhs" takes a size')
    runs = doc.get("run", [])
    if not isinstance(runs, list) or not all(isinstance(r, dict) for r in runs):
        raise fail("run", "must be [[run]] tables of factor = level")
    common = {}
    for n, v in factors.items():
        if isinstance(v, (list, dict)):
            raise fail(f"factors.{n}", 'design = "list" takes one level per factor here; '
                                       "give the runs' levels in [[run]] tables")
        common[n] = level(kind.factors[n], v, f"factors.{n}", base, fail)
    out = []
    for i, r in enumerate(runs):
        cfg = {}
        for n, v in r.items():
            key = f"run[{i + 1}].{n}"
            f = _factor(kind, n, f"run[{i + 1}]", fail)
            if isinstance(v, (list, dict)):
                raise fail(key, "one level per run")
            cfg[n] = level(f, v, key, base, fail)
        out.append({**_defaults(kind, fail, set(common) | set(cfg)), **common, **cfg})
    return out


def _lhs(kind: RunKind, factors: dict[str, Any], size: int, seed: int, base: Path,
         fail: Any) -> list[dict[str, Any]]:
    """Latin hypercube: each sampled factor's range cut into ``size`` equal-probability
    strata, one point drawn in each, the strata of different factors paired by independent
    random permutations (McKay, Beckman & Conover 1979), all from one generator seeded
    ``SeedSequence(seed, spawn_key=(DESIGN_KEY,))``, factors in file order."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(DESIGN_KEY,)))
    fixed = _defaults(kind, fail, set(factors))
    columns: dict[str, list[Any]] = {}
    for n, v in factors.items():
        f, key = kind.factors[n], f"factors.{n}"
        if not isinstance(v, (list, dict)):
            fixed[n] = level(f, v, key, base, fail)
            continue
        sampler = _sampler(f, v, key, base, fail)
        u = (rng.permutation(size) + rng.random(size)) / size
        columns[n] = [sampler(float(x)) for x in u]
    return [{**fixed, **{n: c[i] for n, c in columns.items()}} for i in range(size)]


def _sampler(f: Factor, v: Any, key: str, base: Path, fail: Any) -> Any:
    """The inverse CDF of a factor's distribution: ``u`` in (0, 1) -> a level (SI)."""
    if isinstance(v, list):
        v = {"choice": v}
    extra = sorted(set(v) - _DISTRIBUTIONS - {"low", "high"})
    given = sorted(set(v) & _DISTRIBUTIONS)
    if extra or len(given) != 1:
        raise fail(key, "give one distribution: { uniform = [low, high] }, "
                        "{ normal = [mean, sd], low = .., high = .. } or { choice = [...] }")
    dist = given[0]
    args = v[dist]
    if dist == "choice":
        if set(v) != {"choice"}:
            raise fail(key, "a choice takes no low or high")
        if not isinstance(args, list) or not args:
            raise fail(f"{key}.choice", "give a non-empty list of levels")
        levels = [level(f, a, f"{key}.choice[{i + 1}]", base, fail) for i, a in enumerate(args)]
        return lambda u: levels[min(int(u * len(levels)), len(levels) - 1)]
    if f.type not in ("number", "integer"):
        raise fail(key, f"{dist} needs a number factor; {f.name} is {f.type}: use choice")
    if not isinstance(args, list) or len(args) != 2:
        raise fail(f"{key}.{dist}", "give two values: " +
                   ("[low, high]" if dist == "uniform" else "[mean, sd]"))
    if dist == "uniform":
        if "low" in v or "high" in v:
            raise fail(key, "uniform takes its bounds in [low, high]")
        lo = level(f, args[0], f"{key}.uniform[1]", base, fail)
        hi = level(f, args[1], f"{key}.uniform[2]", base, fail)
        if not lo < hi:
            raise fail(f"{key}.uniform", f"low {lo:g} is not below high {hi:g} (SI)")
        if f.type == "integer":
            return lambda u: min(int(lo + math.floor(u * (hi - lo + 1))), int(hi))
        return lambda u: lo + u * (hi - lo)
    if f.type == "integer":
        raise fail(key, "an integer factor takes uniform or choice")
    mean = level(f, args[0], f"{key}.normal[1]", base, fail)
    sd_f = Factor(f.name, f.type, f.help, f.dimension)
    sd = level(sd_f, args[1], f"{key}.normal[2]", base, fail)
    if not sd > 0:
        raise fail(f"{key}.normal[2]", f"the standard deviation {sd:g} is not positive")
    lo = level(f, v["low"], f"{key}.low", base, fail) if "low" in v else f.low
    hi = level(f, v["high"], f"{key}.high", base, fail) if "high" in v else f.high
    lo = -math.inf if lo is None else lo
    hi = math.inf if hi is None else hi
    nd = statistics.NormalDist(mean, sd)
    c_lo, c_hi = nd.cdf(lo), nd.cdf(hi)
    if not lo < hi or c_hi - c_lo < 1e-9:
        raise fail(key, f"the bounds {lo:g} to {hi:g} (SI) leave no probability to the normal "
                        f"of mean {mean:g} and sd {sd:g}")
    # Truncated normal: the inverse CDF over [cdf(low), cdf(high)].
    return lambda u: min(max(nd.inv_cdf(c_lo + u * (c_hi - c_lo)), lo), hi)


def expand(c: Campaign, limit: int | None = None) -> list[int]:
    """The run indices of a campaign, in order (the first ``limit`` with ``--limit``)."""
    n = c.runs if limit is None else min(limit, c.runs)
    return list(range(n))
