"""Argument types shared by the sub-commands: dimensionless numbers in a range, non-empty
names and paths. Quantities with units are :func:`ufss.units.quantity`.

Each is an argparse ``type=``: it returns the parsed value or raises
:class:`argparse.ArgumentTypeError` with a message that says what is allowed, which the
command line prints as one line ``ufss CMD: error: --option: message``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any, Callable, Sequence

__all__ = ["number", "name", "path", "assignment", "perturbation", "quantity_or", "SEED_MAX"]

#: Largest seed (the native generators take a 64-bit unsigned seed).
SEED_MAX = 2**64 - 1

def number(kind: type, what: str, low: float = -math.inf, high: float = math.inf, *,
           low_open: bool = False, high_open: bool = False) -> Callable[[str], Any]:
    """An argparse ``type=`` for a dimensionless ``int`` or ``float`` in ``[low, high]``.

    Parameters
    ----------
    kind
        ``int`` or ``float``.
    what
        Noun for messages (``"a seed"``).
    low, high
        Inclusive range; ``low_open`` excludes ``low``, ``high_open`` excludes ``high``.

    Returns
    -------
    callable
        ``str -> int | float`` raising :class:`argparse.ArgumentTypeError`.
    """
    def fmt(v: float) -> str:
        return f"{int(v)}" if kind is int else f"{v:g}"

    if low != -math.inf and high != math.inf:
        rng = (f"{'over' if low_open else 'from'} {fmt(low)} "
               f"{'and under' if high_open else 'to'} {fmt(high)}")
    elif low != -math.inf:
        rng = f"{'over' if low_open else 'at least'} {fmt(low)}"
    else:
        rng = f"at most {fmt(high)}"
    noun = "an integer" if kind is int else "a number"

    def parse(text: str) -> float:
        try:
            value = kind(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(
                f'"{text}" is not {noun}; {what} is {noun} {rng}') from None
        if kind is not int and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f'"{text}" is not finite; {what} is {rng}')
        if (value < low or value > high or (low_open and value == low)
                or (high_open and value == high)):
            below = value < low or (low_open and value == low)
            how = ("negative" if value < 0 <= low else "zero" if value == 0 and below
                   else "too small" if below else "too large")
            raise argparse.ArgumentTypeError(f'"{text}" is {how}; {what} is {noun} {rng}')
        return value

    parse.__name__ = what
    return parse


def name(what: str) -> Callable[[str], str]:
    """An argparse ``type=`` refusing an empty (or blank) string, e.g. for paths and names."""

    def parse(value: str) -> str:
        if not value.strip():
            raise argparse.ArgumentTypeError(f"empty; give {what}")
        return value

    parse.__name__ = what
    return parse


def path(what: str) -> Callable[[str], Path]:
    """An argparse ``type=`` for a non-empty path (``--out ""`` would mean the current
    directory)."""
    check = name(what)

    def parse(value: str) -> Path:
        return Path(check(value))

    parse.__name__ = what
    return parse


def assignment(what: str, example: str) -> Callable[[str], tuple[str, str | None]]:
    """An argparse ``type=`` for ``NAME=VALUE`` (e.g. a column map ``elevator_deg=elevator_cmd_deg``).

    Returns ``(NAME, VALUE)``, VALUE ``None`` when empty (``NAME=``); refuses a missing ``=``
    or an empty NAME.
    """

    def parse(text: str) -> tuple[str, str | None]:
        key, eq, value = text.partition("=")
        if not eq or not key.strip():
            raise argparse.ArgumentTypeError(f'"{text}" is not NAME=VALUE; {what} is NAME=VALUE, '
                                             f"e.g. {example}")
        return key.strip(), value.strip() or None

    parse.__name__ = what
    return parse


def perturbation(what: str = "a vehicle perturbation") -> Callable[[str], dict[str, float]]:
    """An argparse ``type=`` for a vehicle perturbation ``TERM=VALUE,...``
    (``damping.linear[4]=1.1,mass=5kg,buoyancy=-2lbf``; :func:`ufss.vehicle.perturbation`).

    Returns term -> SI value; refuses an unknown term, a scale that is not a number > 0, an
    offset without its unit, in one line.
    """

    def parse(text: str) -> dict[str, float]:
        from ..errors import UfssError
        from ..vehicle import perturbation as read

        try:
            p = read(text)
        except UfssError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        if not p:
            raise argparse.ArgumentTypeError(f"empty; give {what} TERM=VALUE,..., e.g. "
                                             "damping.linear[4]=1.1,mass=5kg")
        return p

    parse.__name__ = what
    return parse


def choice_list(what: str, choices: Sequence[str]) -> Callable[[str], str]:
    """An argparse ``type=`` for one or more of ``choices``, comma-separated, each once (e.g.
    ``ufss run --loops depth,heading``); returns them comma-joined, blanks stripped."""

    def parse(text: str) -> str:
        items = [x.strip() for x in text.split(",")]
        if not text.strip() or any(x not in choices for x in items) or len(set(items)) != len(items):
            raise argparse.ArgumentTypeError(f'"{text}" is not a list of {what}; give one or more '
                                             f"of {', '.join(choices)}, comma-separated, each once")
        return ",".join(items)

    parse.__name__ = what
    return parse


def quantity_or(word: str, quantity: Callable[[str], Any]) -> Callable[[str], Any]:
    """An argparse ``type=`` taking either the literal ``word`` (e.g. ``"auto"``) or what
    ``quantity`` (a :func:`ufss.units.quantity`) takes, returned in SI as a float.

    Parameters
    ----------
    word
        The one word accepted besides a quantity; returned as it is.
    quantity
        The quantity type for every other value (its messages are the option's).

    Returns
    -------
    callable
        ``parse(text) -> str | float``; its ``quantity`` attribute is the quantity type (the
        hostile-input test attacks it like any quantity).
    """

    def parse(text: str) -> str | float:
        return word if text == word else float(quantity(text))

    parse.quantity = quantity  # type: ignore[attr-defined]
    return parse
