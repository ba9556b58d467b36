"""``ufss check``: the mission-file validator through Python and the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ufss.cli import main
from ufss.commands.check import check_mission
from ufss.errors import UfssError

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "missions" / "survey.toml"


def test_survey_is_valid(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(SURVEY)]) == 0
    out = capsys.readouterr().out
    assert "valid mission \"survey\"" in out and "waypoints" in out
    assert main(["check", str(SURVEY), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["waypoints"] == 7 and s["timed_segments"] == 1 and s["commands"] == 3
    assert s["waypoint_names"][-1] == "recovery"
    assert s["max_depth_m"] == pytest.approx(500 * 0.3048)


def _bad(tmp_path: Path, old: str, new: str) -> Path:
    text = SURVEY.read_text()
    assert old in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    ("old", "new", "expect"),
    [
        ("lat_deg = 36.7020", "lat_deg = 91.0", "waypoint[1].lat_deg: 91 is not a latitude; allowed -90..90"),
        ("depth_ft = 200", "depth_ft = 1700", "allowed 0..1500 ft"),
        ("depth_ft = 200", "depth_ft = 600", "deeper than this mission's safety.max_depth_ft = 500"),
        ("speed_kn = 5", "speed_kn = -2", "waypoint[1].speed_kn"),
        ("capture_radius_ft = 150", "capture_radius_ft = 0", "allowed > 0"),
        ("depth_ft = 200", "depth_m = 60", "unknown field `depth_m`"),
        ("speed_kn = 5", "speed_kn = \"five\"", "expected a number"),
        ("duration_s = 300", "end_s = 2000", "timed[1].end_s: ends at 2000 s, not after its start"),
        ("duration_s = 300", "duration_s = 300\nend_s = 2600", "both end_s and duration_s given; give one"),
        ("t_s = 2900", "t_s = 1000", "time order"),
    ],
)
def test_bad_files_name_file_line_key_and_allowed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, expect: str
) -> None:
    p = _bad(tmp_path, old, new)
    with pytest.raises(UfssError) as e:
        check_mission(str(p))
    msg = str(e.value)
    assert msg.startswith(f"{p}:") and expect in msg, msg
    # The command line prints it and exits 2, no traceback.
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ufss check: error: ") and "Traceback" not in err and expect in err


def test_empty_and_missing(tmp_path: Path) -> None:
    text = SURVEY.read_text()
    empty = text[: text.index("[[waypoint]]")]
    p = tmp_path / "empty.toml"
    p.write_text(empty)
    with pytest.raises(UfssError, match="the mission is empty"):
        check_mission(str(p))
    with pytest.raises(UfssError, match="no such mission file"):
        check_mission(str(tmp_path / "nope.toml"))
