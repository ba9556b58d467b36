"""The ``ufss`` command line.

Each sub-command lives in a module of :mod:`ufss.commands` exposing ``register(subparsers)``,
which adds its parser and sets ``func`` to a callable taking the parsed arguments and returning
the exit status.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from typing import NoReturn, Sequence

from .errors import UfssError

#: Sub-command modules, in the order ``ufss --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "demo", "run", "check",                           # Phase I: the CCS flying the vehicle
    "campaign",                                       # many runs over factors
    "trim", "linearize", "maneuver",                  # the vehicle
    "fig10", "identify", "identify_study",            # Phase II: the identifier
    "identify_vehicle",                               # one campaign identification
    "validate",                                       # a fixed model against a log
    "wordlength",                                     # the U-D library's word-length study
    "design", "schedule",                             # Phase II: LQG design and gain schedule
    "adapt_study",                                    # the adaptive-control study
)


#: A value that starts with a minus sign: ``-5kn``, ``-100ft``, ``-.5``, ``-inf``.
_NEGATIVE = re.compile(r"-(?:\d|\.\d|inf|nan)", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``ufss CMD: error: --option: what``."""

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line naming the command and exit with status 2."""
        message = re.sub(r"^argument (\S+?)(?:/\S+)?: ", r"\1: ", message)
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """Attach a value that starts with a minus sign to the option before it.

    argparse takes ``--speed -5kn`` for two options ("expected one argument"); no option of
    ``ufss`` starts with a digit, so ``-5kn`` after an option is its value: it becomes
    ``--speed=-5kn`` and reaches the option's validator, which says what is allowed.

    Parameters
    ----------
    argv
        Arguments without the program name.

    Returns
    -------
    list of str
        The arguments with such values joined.
    """
    out: list[str] = []
    for a in argv:
        prev = out[-1] if out else ""
        if (_NEGATIVE.match(a) and prev.startswith("--") and "=" not in prev
                and out.count("--") == 0):
            out[-1] = f"{prev}={a}"
        else:
            out.append(a)
    return out


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every sub-command registered.

    Returns
    -------
    argparse.ArgumentParser
        The top-level parser.
    """
    parser = Parser(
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
        Exit status: 0 on success, 2 on bad input (with a one-line message on stderr), 130
        when interrupted (SIGINT), 141 when standard output was closed early (``| head``).
    """
    argv = join_negative_values(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), "")
    try:
        return _dispatch(argv)
    except KeyboardInterrupt:
        print(f"ufss{' ' + command if command else ''}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``ufss ... | head``): nothing more to say to it. Point standard
        # output at /dev/null so that the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return 141


def _dispatch(argv: list[str]) -> int:
    """Parse ``argv`` and run the sub-command; a refusal is one line on standard error."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:  # reported by the sub-command's parser, which names the command
            sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:  # --help, or a bad argument (already reported)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return int(args.func(args) or 0)
    except UfssError as exc:
        print(f"ufss {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
