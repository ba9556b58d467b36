"""Units at the edge: the one table of units per dimension, and option parsing built on it.

SI inside (m, m/s, rad, s, rad/s, kg, N, rpm). Text from a user -- a command-line option,
a ``parse_quantity`` call -- carries its unit: ``5kn``, ``100ft``, ``15deg``, ``10min``.

The rule (every option, every command): **a number of a dimension with more than one unit
must carry its unit**; a bare ``15`` for an angle is refused rather than guessed (it used to
be read as 15 rad = 859 deg). A dimension with a single unit (shaft speed: rpm) takes a bare
number. NaN and infinities are refused everywhere.

Examples
--------
>>> from ufss.units import parse_quantity, KN
>>> parse_quantity("5kn", "speed") == 5 * KN
True
>>> parse_quantity("1.5 m/s", "speed")
1.5
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass
from .errors import UfssError

__all__ = [
    "FT", "NMI", "KN", "LB", "LBF", "INCH", "G0", "DEG",
    "UNITS", "si_unit", "parse_quantity", "format_quantity", "Quantity", "quantity",
]

#: International foot (m).
FT = 0.3048
#: International nautical mile (m).
NMI = 1852.0
#: Knot (m/s).
KN = NMI / 3600.0
#: Avoirdupois pound (kg).
LB = 0.45359237
#: Inch (m).
INCH = 0.0254
#: Standard gravity (m/s^2), for the pound-force.
G0 = 9.80665
#: Pound-force (N).
LBF = LB * G0
#: Degree (rad).
DEG = math.pi / 180.0

#: Dimension -> unit -> factor to SI. The first unit of each is the SI one.
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "ft": FT, "nmi": NMI},
    "speed": {"m/s": 1.0, "kn": KN, "kt": KN, "ft/s": FT},
    "angle": {"rad": 1.0, "deg": DEG},
    "time": {"ms": 1e-3, "s": 1.0, "min": 60.0, "h": 3600.0},
    "rate": {"rad/s": 1.0, "deg/s": DEG},
    "mass": {"kg": 1.0, "lb": LB},
    "force": {"N": 1.0, "lbf": LBF},
    "rpm": {"rpm": 1.0},
}

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_QUANTITY = re.compile(rf"\s*({_NUMBER}|[-+]?(?:nan|inf|infinity))\s*([A-Za-z/]*)\s*",
                       re.IGNORECASE)


def _units(dimension: str) -> dict[str, float]:
    try:
        return UNITS[dimension]
    except KeyError:
        raise ValueError(f"unknown dimension {dimension!r}; known: {', '.join(UNITS)}") from None


def si_unit(dimension: str) -> str:
    """The SI unit of a dimension of :data:`UNITS`: the one whose factor is 1 (``"s"``,
    ``"m"``, ``"rad"``...), whatever its place in the table.

    Parameters
    ----------
    dimension
        A key of :data:`UNITS`.

    Returns
    -------
    str
        The unit's name.
    """
    return next(u for u, k in _units(dimension).items() if k == 1.0)


def parse_quantity(text: str | float, dimension: str, example_unit: str | None = None) -> float:
    """Read a number with its unit and return it in SI.

    Parameters
    ----------
    text
        E.g. ``"5kn"``, ``"100ft"``, ``"2.5 m/s"``, ``"15deg"``. A ``float`` or ``int`` is
        taken as SI already. A string must carry a unit of ``dimension`` unless the dimension
        has only one (``"1500"`` rpm).
    dimension
        A key of :data:`UNITS`: ``"length"``, ``"speed"``, ``"angle"``, ``"time"``,
        ``"rate"``, ``"mass"``, ``"force"``, ``"rpm"``.
    example_unit
        The unit messages suggest (default: the dimension's last).

    Returns
    -------
    float
        The value in SI units (m, m/s, rad, s, rad/s, kg, N, rpm); always finite.

    Raises
    ------
    UfssError
        If the text is not a finite number with one of the allowed units.
    """
    units = _units(dimension)
    allowed = ", ".join(units)
    suggest = example_unit or (list(units)[-1] if len(units) > 1 else "")
    example = f"5{suggest}"
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
        if not math.isfinite(value):
            raise UfssError(f"{value} is not a finite {dimension}")
        return value
    m = _QUANTITY.fullmatch(str(text))
    if not m:
        raise UfssError(f'"{text}" is not a {dimension}; write e.g. {example} '
                        f"(units: {allowed})")
    value, unit = float(m.group(1)), m.group(2)
    if not math.isfinite(value):
        raise UfssError(f'"{text}" is not a finite {dimension}')
    if not unit:
        if len(units) > 1:
            raise UfssError(f'"{text}" has no unit; write e.g. {m.group(1)}{suggest} '
                            f"(units: {allowed})")
        unit = next(iter(units))
    if unit not in units:
        raise UfssError(f'"{text}": "{unit}" is not a {dimension} unit; allowed: {allowed}')
    return value * units[unit]


def format_quantity(value: float, dimension: str, unit: str) -> str:
    """``value`` (SI) written in ``unit`` with up to 6 significant digits, e.g. ``1500 ft``."""
    return f"{value / _units(dimension)[unit]:.6g} {unit}"


@dataclass(frozen=True)
class Quantity:
    """An argparse ``type=`` for a quantity of one dimension in a range.

    Calling it with the option's text returns the SI value or raises
    :class:`argparse.ArgumentTypeError` with a message such as ``"-100ft" is negative; a
    depth is 0 to 1500 ft``.

    Attributes
    ----------
    dimension
        Key of :data:`UNITS`.
    what
        The noun for messages (``"a depth"``).
    unit
        The unit ranges are quoted in.
    low, high
        The allowed range (SI), inclusive unless ``low_open``/``high_open``.
    """

    dimension: str
    what: str
    unit: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    @property
    def __name__(self) -> str:  # argparse names the type in some messages
        return self.what

    def range_text(self) -> str:
        """``a depth is 0 to 1500 ft`` (the allowed range in words)."""
        lo = None if self.low == -math.inf else format_quantity(self.low, self.dimension, self.unit)
        hi = None if self.high == math.inf else format_quantity(self.high, self.dimension, self.unit)
        if lo is not None and hi is not None:
            rng = (f"{lo.split()[0]} to {hi}" if not (self.low_open or self.high_open) else
                   f"{'over' if self.low_open else 'from'} {lo} "
                   f"{'and under' if self.high_open else 'up to'} {hi}")
        elif lo is not None:
            rng = f"{'over' if self.low_open else 'at least'} {lo}"
        elif hi is not None:
            rng = f"{'under' if self.high_open else 'at most'} {hi}"
        else:
            return f"{self.what} is any finite value"
        return f"{self.what} is {rng}"

    def check(self, value: float, text: str) -> float:
        """Return ``value`` (SI) if inside the range, else raise with the range in words."""
        below = value < self.low or (self.low_open and value == self.low)
        above = value > self.high or (self.high_open and value == self.high)
        if below or above:
            how = ("negative" if value < 0 <= self.low else "zero" if value == 0 and below
                   else "too small" if below else "too large")
            raise UfssError(f'"{text}" is {how}; {self.range_text()}')
        return value

    def __call__(self, text: str) -> float:
        try:
            return self.check(parse_quantity(text, self.dimension, self.unit), text)
        except UfssError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None


def quantity(dimension: str, what: str, unit: str, low: float = -math.inf,
             high: float = math.inf, *, low_open: bool = False,
             high_open: bool = False) -> Quantity:
    """An argparse ``type=`` reading a quantity with its unit, in ``[low, high]`` (SI).

    Parameters
    ----------
    dimension
        Key of :data:`UNITS`.
    what
        Noun for messages, with its article (``"a depth"``).
    unit
        Unit in which messages quote the range (``"ft"``).
    low, high
        Range in SI units.
    low_open, high_open
        Exclude the bound itself (``low=0, low_open=True``: strictly positive).

    Returns
    -------
    Quantity
    """
    return Quantity(dimension, what, unit, low, high, low_open, high_open)
