"""Every option of every command, driven with hostile values: never a traceback or a panic;
either a one-line refusal naming the option (exit 2) or, for the few values that are
legitimately valid (the allow-list below, each justified), a normal run (exit 0).

The commands and options are enumerated from :func:`ufss.cli.build_parser`, so a new option is
covered as soon as it is added; an option whose ``type`` the test does not know fails
:func:`test_every_option_has_a_known_kind`.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import pytest

from ufss import cli
from ufss.commands.options import SEED_MAX
from ufss.identify import model_path, simulate_log
from ufss.units import Quantity

ROOT = Path(__file__).resolve().parents[2]
SURVEY = str(ROOT / "missions" / "survey.toml")

#: Values every option is given (numbers, specials, empty), then per kind a few more.
HOSTILE = ("0", "-1", "1e300", "nan", "inf", "-inf", "", "x")


def subcommands() -> dict[str, argparse.ArgumentParser]:
    """Sub-command name -> its parser, from the real parser."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def kind(action: argparse.Action) -> str:
    """How an option takes its value: flag, choice, quantity, number, name."""
    if action.nargs == 0:
        return "flag"
    if action.choices is not None:
        return "choice"
    t = action.type
    if isinstance(t, Quantity) or isinstance(getattr(t, "quantity", None), Quantity):
        return "quantity"  # a quantity, or one word besides (options.quantity_or)
    name = getattr(t, "__qualname__", "")
    if name.startswith("number."):
        return "number"
    if name.startswith("name."):
        return "name"
    if name.startswith("path."):
        return "path"
    if name.startswith("assignment."):
        return "assignment"
    if name.startswith("perturbation."):
        return "perturbation"
    if name.startswith("choice_list."):
        return "choice_list"
    if t is not None and getattr(t, "__name__", "") == "parse_current":
        return "quantity_pair"
    return f"unknown ({t!r})"


def values(action: argparse.Action) -> list[str]:
    """The hostile values for one option."""
    k = kind(action)
    if k == "flag":
        return ["=1"]  # a value given to a flag
    if k == "quantity":
        q = getattr(action.type, "quantity", action.type)
        u = q.unit
        return [*HOSTILE, "5", "5furlong", f"0{u}", f"-1{u}", f"1e300{u}", f"nan{u}", f"inf{u}"]
    if k == "quantity_pair":
        return [*HOSTILE, "1,2", "nankn,0kn", "1e300kn,0kn", "0kn", "1kn,2kn,3kn", "50kn,0kn"]
    if k == "name":
        return ["", " ", "nosuch/file"]
    if k == "assignment":
        return ["", " ", "x", "=x", " =x"]
    if k == "path":
        return ["", " ", SURVEY]  # an existing file is no output directory
    if k == "choice_list":
        return [*HOSTILE, " ", ",", "nosuch", "depth,", "depth,depth", "depth;heading"]
    if k == "perturbation":
        return [*HOSTILE, " ", ",", "Mq=1.1", "damping.linear[4]", "damping.linear[4]=0",
                "damping.linear[4]=-1", "damping.linear[4]=nan", "damping.linear[4]=1kg",
                "mass=5", "mass=5furlong", "mass=infkg", "buoyancy=1e300lbf",
                "damping.linear[4]=1.1,damping.linear[4]=1.2",
                "elevators.deflection_effectiveness=9", "mass=-4000kg"]
    return list(HOSTILE)


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory: pytest.TempPathFactory) -> str:
    p = tmp_path_factory.mktemp("hostile") / "log.csv"
    simulate_log(model_path("ufss_depth"), p, duration_s=60.0, seed=1)
    return str(p)


def base_args(command: str, out: Path, log: str) -> list[str]:
    """Positionals and cheap settings, so that a valid value runs a short job into ``out``."""
    o = ["--out", str(out)]
    return {
        "demo": o,
        "run": [SURVEY, *o],
        "check": [SURVEY],
        "campaign": ["qualification", "--limit", "1", *o],
        "trim": ["ufss"],
        "linearize": ["ufss"],
        "maneuver": ["ufss", "pitch-step", "--duration", "20s"],
        "fig10": [*o, "--duration", "60s"],
        "identify": [log, "--model", "ufss_depth", "--no-plot", *o],
        "validate": [log, "--model", "ufss_depth", "--no-plot", *o],
        "identify-study": [*o, "--seeds", "1", "--wild-seeds", "1", "--fig10-seeds", "1",
                           "--hours", "0.02"],
        "wordlength": [*o, "--steps", "20", "--check-every", "10"],
        "design": ["ufss_heading", "--controller", "ufss_heading"],
        "schedule": ["ufss_heading", "--controller", "ufss_heading", *o],
        "identify-vehicle": ["--duration", "1min"],
        "adapt-study": ["adapt_study", "--limit", "1", "--no-progress", *o],
    }[command]


#: (command, option, value) that are valid and run (exit 0), with why.
VALID: dict[tuple[str, str, str], str] = {
    **{(c, "--seed", "0"): "seed 0 is a seed"
       for c in ("run", "fig10", "wordlength", "schedule", "identify-vehicle")},
    ("schedule", "--random-points", "0"): "the cell centres alone are a certification",
    ("identify", "--holdout", "0"): "no held-out tail is allowed",
    ("identify", "--delay", "0s"): "no input delay is a delay",
    ("maneuver", "--rpm", "0"): "0 rpm (coasting) is in the motor's range; rpm has one unit",
    ("maneuver", "--rpm", "0rpm"): "the same with its unit",
    ("maneuver", "--rpm", "5"): "5 rpm is in the motor's range",
    **{(c, "--heading", v): "a heading of 0 or -1 deg is a heading"
       for c in ("trim", "linearize", "maneuver") for v in ("0deg", "-1deg")},
}


def cases() -> Iterator[tuple[str, str, str]]:
    for command, p in subcommands().items():
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            opt = a.option_strings[-1] if a.option_strings else a.dest
            for v in values(a):
                yield command, opt, v


def argv_for(command: str, opt: str, value: str, out: Path, log: str) -> list[str]:
    base = base_args(command, out, log)
    if opt.startswith("--"):
        return [command, *base, f"{opt}{value}" if value.startswith("=") else f"{opt}={value}"]
    # A positional: replace the first positional of the base arguments in its place.
    p = subcommands()[command]
    positionals = [a.dest for a in p._actions if not a.option_strings and a.nargs != 0
                   and not isinstance(a, argparse._HelpAction)]
    args = list(base)
    args[positionals.index(opt)] = value
    return [command, *args]


@contextlib.contextmanager
def captured() -> Iterator[tuple[io.StringIO, io.StringIO]]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        yield out, err


def test_every_option_has_a_known_kind() -> None:
    unknown = [(c, o, v) for c, p in subcommands().items() for a in p._actions
               if not isinstance(a, argparse._HelpAction)
               for o, v in [(a.dest, kind(a))] if v.startswith("unknown")]
    assert unknown == []


def test_seed_range_is_the_native_one() -> None:
    assert SEED_MAX == 2**64 - 1


@pytest.mark.parametrize("command, opt, value", list(cases()))
def test_hostile_value(command: str, opt: str, value: str, tmp_path: Path, log_csv: str,
                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # defaults that write (out/...) land in the temporary dir
    argv = argv_for(command, opt, value, tmp_path / "out", log_csv)
    with captured() as (_, err):
        status = cli.main(argv)
    text = err.getvalue()
    assert "Traceback" not in text and "Panic" not in text, text
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if (command, opt, value.lstrip("=")) in VALID:
        assert status == 0, text
        return
    assert status == 2, (argv, text)
    errors = [ln for ln in lines if ln.startswith(f"ufss {command}: error: ")]
    assert len(errors) == 1 and len(lines) == 1, lines
    shown = value.lstrip("=").strip()
    assert opt in errors[0] or (shown and shown in errors[0]), errors[0]


@pytest.mark.parametrize("argv", [
    ["fig10", "--duration", "0"], ["identify-study", "--hours", "0"],
    ["maneuver", "ufss", "turning-circle", "--duration", "10s"],
    ["trim", "ufss", "--speed", "-5kn"], ["fig10", "--seed=-3"],
])
def test_refusals_through_the_console_script(argv: list[str], tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-c", "import sys; from ufss.cli import main; "
                        "sys.exit(main())", *argv], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and r.stderr.startswith(f"ufss {argv[0]}: error: ")


def test_broken_pipe_is_quiet(tmp_path: Path) -> None:
    code = ("import sys; from ufss.cli import main; sys.exit(main())")
    p = subprocess.Popen([sys.executable, "-c", code, "linearize", "ufss"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert p.stdout is not None
    p.stdout.close()  # the reader is gone before the first line (like `| head -0`)
    err = p.communicate(timeout=120)[1].decode()
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert p.returncode == 141


@pytest.mark.parametrize("command", list(subcommands()))
def test_unknown_option_is_named_by_its_command(command: str, tmp_path: Path,
                                                log_csv: str) -> None:
    with captured() as (_, err):
        status = cli.main([command, *base_args(command, tmp_path / "out", log_csv), "--nosuch"])
    assert status == 2
    assert err.getvalue().splitlines() == [
        f"ufss {command}: error: unrecognized arguments: --nosuch (see ufss {command} --help)"]
