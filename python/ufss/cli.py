"""The ``ufss`` command line.

Each sub-command lives in a module of :mod:`ufss.commands` exposing ``register(subparsers)``,
which adds its parser and sets ``func`` to a callable taking the parsed arguments and returning
the exit status.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

from .errors import UfssError

#: Sub-command modules, in the order ``ufss --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "demo", "run", "check",                           # Phase I: the CCS flying the vehicle
    "trim", "linearize", "maneuver",                  # the vehicle
    "fig10", "identify", "identify_study",            # Phase II: the identifier
    "wordlength",                                     # the U-D library's word-length study
)


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every sub-command registered.

    Returns
    -------
    argparse.ArgumentParser
        The top-level parser.
    """
    parser = argparse.ArgumentParser(
        prog="ufss",
        description="UFSS guidance, navigation, control and parameter identification.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"ufss.commands.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv
        Arguments without the program name; ``sys.argv[1:]`` when ``None``.

    Returns
    -------
    int
        Exit status: 0 on success, 2 on bad input (with a message on stderr).
    """
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UfssError as exc:
        print(f"ufss {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ufss {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
