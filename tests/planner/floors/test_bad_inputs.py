"""Every class of bad floor input: one FloorPlanError line naming file, ring and vertex; CLI exit 2."""

import subprocess
import sys

import pytest

from fleet.cli import main
from planner.errors import FloorPlanError
from planner.floors.catalogue import BAD_INPUTS
from planner.floors.floorplan import load_floor


@pytest.mark.parametrize("case", BAD_INPUTS, ids=lambda c: c.name)
def test_load_floor_names_problem_and_place(case, tmp_path):
    path = case.write(tmp_path)
    with pytest.raises(FloorPlanError) as err:
        load_floor(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: ")
    assert case.problem in msg
    assert case.where in msg


@pytest.mark.parametrize("case", BAD_INPUTS, ids=lambda c: c.name)
def test_cli_exit_2_one_line(case, tmp_path, capsys):
    path = case.write(tmp_path)
    assert main(["inspect", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1
    assert err.startswith(f"fleet inspect: error: {path}: ")
    assert case.problem in err


def test_unreadable_files(tmp_path):
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    cases = {
        tmp_path / "missing.json": "No such file",
        tmp_path: "Is a directory",
        binary: "not UTF-8",
    }
    for path, problem in cases.items():
        with pytest.raises(FloorPlanError, match=problem) as err:
            load_floor(path)
        assert str(err.value).startswith(f"{path}: cannot read floor plan")


@pytest.mark.parametrize("name", ["bow_tie", "hole_overlaps_outer", "geo_two_parts"])
def test_console_no_traceback(name, tmp_path):
    """The real process: exit status 2 and exactly one stderr line, no traceback."""
    case = next(c for c in BAD_INPUTS if c.name == name)
    path = case.write(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "fleet.cli", "inspect", str(path)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert case.problem in proc.stderr


def test_bad_clearance_is_input_error(tmp_path, capsys):
    import json

    from planner.floors.catalogue import convex_room

    path = tmp_path / "room.json"
    path.write_text(json.dumps(convex_room().to_json()))
    assert main(["inspect", str(path), "--clearance", "0"]) == 2
    assert "clearance must be positive" in capsys.readouterr().err
