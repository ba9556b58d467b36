"""The package as users get it: a wheel built by maturin, installed into a fresh virtualenv,
run from a folder far from the checkout; and the source distribution it can be built from.

The wheel build reuses the checkout's cargo target folder (the release build ``scripts/setup``
made), so it costs seconds; installing the dependencies into the fresh virtualenv comes from
the configured package index (or pip's cache).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tarfile
from pathlib import Path, PurePosixPath

ROOT = Path(__file__).resolve().parents[2]


def _run(argv: list[str | Path], cwd: Path, env: dict[str, str] | None = None) -> str:
    p = subprocess.run([str(a) for a in argv], cwd=cwd, env=env, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(map(str, argv))} failed:\n{p.stdout}\n{p.stderr}"
    return p.stdout


def _clean_env() -> dict[str, str]:
    """The environment without this checkout's virtualenv, as a user's shell would have it."""
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    venv = os.environ.get("VIRTUAL_ENV")
    if venv:
        env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                      if not p.startswith(venv))
    return env


def test_wheel_in_a_fresh_virtualenv_runs_the_demo_and_identify(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "maturin", "build", "--release", "--interpreter",
          sys.executable, "--out", dist], cwd=ROOT)
    (wheel,) = dist.glob("ufss-*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], cwd=tmp_path)
    py = venv / "bin" / "python"
    _run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check", wheel], cwd=tmp_path,
         env=_clean_env())
    ufss = venv / "bin" / "ufss"
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = _clean_env()
    # The installed package, not the checkout, is what runs.
    where = _run([py, "-c", "import ufss; print(ufss.__file__)"], cwd=work, env=env)
    assert Path(where.strip()).is_relative_to(venv)
    out = _run([ufss, "demo", "--out", "demo"], cwd=work, env=env)
    assert "survey.toml on ufss, seed 0, scenario demo.toml" in out
    for name in ("telemetry.csv", "events.csv", "summary.json", "run.mcap", "report.html"):
        assert (work / "demo" / name).stat().st_size > 0, name
    summary = json.loads((work / "demo" / "summary.json").read_text())
    assert summary["completed"] and summary["waypoints_captured"] == 7
    _run([ufss, "identify", "example", "--model", "ufss_depth", "--no-plot", "--out", "id"],
         cwd=work, env=env)
    est = json.loads((work / "id" / "estimate.json").read_text())
    assert set(est["parameters"]) == {"A12", "A13"}
    help_text = _run([ufss, "run", "--help"], cwd=work, env=env)
    assert "probe_quiet, survey, survey_adaptive, survey_probe, timed" in " ".join(help_text.split())


def test_sdist_holds_every_file_the_rust_crates_embed(tmp_path: Path) -> None:
    _run([sys.executable, "-m", "maturin", "sdist", "--out", tmp_path], cwd=ROOT)
    (sdist,) = tmp_path.glob("ufss-*.tar.gz")
    with tarfile.open(sdist) as tar:
        members = {PurePosixPath(*PurePosixPath(n).parts[1:]) for n in tar.getnames()}
    embedded = []
    for src in sorted(ROOT.glob("crates/*/src/**/*.rs")):
        for target in re.findall(r'include_(?:str|bytes)!\(\s*"([^"]+)"', src.read_text()):
            rel = os.path.normpath(os.path.join(src.parent.relative_to(ROOT), target))
            embedded.append(PurePosixPath(rel))
    assert PurePosixPath("python/ufss/data/vehicles/ufss.toml") in embedded
    missing = [str(e) for e in embedded if e not in members]
    assert not missing, f"embedded by the Rust crates but not in {sdist.name}: {missing}"
    for kind in ("vehicles", "models", "missions", "scenarios", "logs"):
        assert any(m.parts[:4] == ("python", "ufss", "data", kind) for m in members), kind
