"""What one run of a campaign is: the protocol between the campaign engine and the run kinds.

A campaign (``ufss campaign SPEC``) expands its factors into a list of runs; each run is one
*kind* (a mission flown software-in-the-loop, an identification from the 6-DOF vehicle, ...)
given a configuration (one level of every factor the kind takes) and a seed. The engine
(expansion, seeds, execution, storage, resumption) knows nothing of what a run does; a kind
knows nothing of campaigns. This module is the contract between them.

A kind declares its factors (name, type, unit, bounds or choices) so that a campaign file is
checked before anything runs, and the figures its runs return (name and unit) so that the
results table has the same columns whatever happened. ``execute`` must be deterministic in
``(config, seed)`` (the same figures, bit for bit, in any process, any order) and must release
the GIL around long native work (every ``ufss._core`` run does). ``replay`` is the exact
``ufss ...`` command line that reproduces the run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Protocol, Sequence

__all__ = ["Factor", "Figure", "RunKind", "KINDS", "register", "perturbation_factors",
           "perturbation_of", "SCALE_MIN"]


@dataclass(frozen=True)
class Factor:
    """One factor a run kind takes.

    Parameters
    ----------
    name
        The key in the campaign file and the column in ``runs.parquet``.
    type
        ``"number"`` (a float, SI in the configuration; ``dimension`` says which),
        ``"integer"``, ``"choice"`` (one of ``choices``), ``"bool"`` or ``"text"`` (a name,
        e.g. a shipped mission or a file path).
    help
        One line for ``ufss check --campaign`` and the docs.
    dimension
        For numbers with a unit: a dimension of :data:`ufss.units.UNITS` (``"speed"``,
        ``"angle"``, ``"length"``, ...). Levels in the file then carry their unit
        (``"0.5kn"``), parsed by :func:`ufss.units.parse_quantity`; the configuration holds SI.
        ``None``: a dimensionless number (a scale factor, a probability).
    low, high
        Inclusive bounds of a number or integer (SI), ``None``: unbounded.
    choices
        The allowed levels of a ``"choice"`` factor.
    default
        The level used when the campaign does not set the factor (``None``: the factor is
        required, unless ``optional``).
    optional
        The factor may be left unset: the configuration then holds ``None`` (a null in
        ``runs.parquet``) and the kind does what it does without it (e.g. keeps the
        scenario's current).
    """

    name: str
    type: str
    help: str
    dimension: str | None = None
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    default: Any = None
    optional: bool = False


@dataclass(frozen=True)
class Figure:
    """One summary figure a run returns (a column of ``runs.parquet``).

    Parameters
    ----------
    name
        Column name, with its unit as the suffix where it has one (``nav_error_final_m``).
    help
        One line: what it measures.
    kind
        ``"float"``, ``"int"``, ``"bool"`` or ``"text"``; a failed run stores a null.
    """

    name: str
    help: str
    kind: str = "float"


class RunKind(Protocol):
    """A kind of run: what the engine needs of it."""

    #: The name used in campaign files (``kind = "mission"``).
    name: str
    #: The factors this kind takes, by name.
    factors: Mapping[str, Factor]
    #: The figures every run of this kind returns, in column order.
    figures: Sequence[Figure]

    def execute(self, config: Mapping[str, Any], seed: int) -> dict[str, Any]:
        """Run once; return one value per :attr:`figures` name.

        ``config`` holds one validated level per factor (SI numbers). Raises
        :class:`ufss.errors.UfssError` for a configuration that cannot run; any other
        exception is a failure of the run, recorded by the engine with its message.

        A kind that can save the run's telemetry also takes a keyword ``telemetry`` (a
        ``pathlib.Path`` to write one Parquet file to); the engine passes it only when the
        campaign asks for telemetry (``ufss campaign --telemetry``).
        """
        ...

    def replay(self, config: Mapping[str, Any], seed: int) -> list[str]:
        """The ``ufss ...`` argument vector that reproduces this run bit for bit."""
        ...

    # Optional: ``check(configs: Sequence[Mapping[str, Any]]) -> None``, called with every
    # configuration when the campaign file is read (``ufss check --campaign``): raises
    # UfssError for what would fail every run (a missing file, factors that need each other).


#: Every run kind, by name. Kinds add themselves with :func:`register` when their module is
#: imported by :mod:`ufss.campaign`.
KINDS: dict[str, RunKind] = {}


def register(kind: RunKind) -> RunKind:
    """Add a run kind to :data:`KINDS` (one name, one kind)."""
    if kind.name in KINDS and KINDS[kind.name] is not kind:
        raise ValueError(f"run kind {kind.name!r} registered twice")
    KINDS[kind.name] = kind
    return kind


#: Smallest scale factor a campaign may give a perturbable vehicle term.
SCALE_MIN = 1e-3


def word_factor() -> Factor:
    """The ``word`` factor of the kinds that fly the CCS (``ufss run --word``): the flight
    computer's word, f64 or f32 (docs/phase2.md, "The f32 flight computer").

    Returns
    -------
    Factor
    """
    from ..run import WORDS

    return Factor("word", "choice", "the flight CCS's word: f64, or f32 (a 32-bit flight "
                  "computer flying the configuration validated in f64)", choices=WORDS,
                  default="f64")


def perturbation_factors(whose: str = "vehicle's") -> dict[str, Factor]:
    """One factor per perturbable vehicle term (:data:`ufss.vehicle.PERTURBATION_TERMS`, the
    Rust table): scale factors default 1, offsets (mass, buoyancy) 0 (SI): shared by the
    kinds that fly or identify a perturbed vehicle."""
    from ..vehicle import PERTURBATION_TERMS

    out: dict[str, Factor] = {}
    for name, (dim, text) in PERTURBATION_TERMS.items():
        if dim is None:
            out[name] = Factor(name, "number", f"scale factor on the {whose} {text}",
                               low=SCALE_MIN, high=100.0, default=1.0)
        else:
            out[name] = Factor(name, "number", f"offset of the {whose} {text}",
                               dimension=dim, default=0.0)
    return out


def perturbation_of(config: Mapping[str, Any]) -> dict[str, float]:
    """The perturbation a configuration sets: the terms away from identity, in table order
    (``ufss run --perturb``, ``ufss.run(perturb=...)``)."""
    from ..vehicle import PERTURBATION_TERMS

    out: dict[str, float] = {}
    for name, (dim, _) in PERTURBATION_TERMS.items():
        v = float(config.get(name, 0.0 if dim else 1.0))
        if v != (0.0 if dim else 1.0):
            out[name] = v
    return out
