"""`fleet inspect`: the summary of a valid floor."""

import json
from pathlib import Path

from fleet.cli import main
from planner.floors.catalogue import narrow_door

REPO = Path(__file__).resolve().parents[3]


def inspect(capsys, *argv):
    assert main(["inspect", *map(str, argv)]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    return out


def test_summary_lines(capsys):
    out = inspect(capsys, REPO / "examples/houseexpo/0a1b29dba355df2ab02630133187bfab.json")
    lines = dict(line.split(None, 1) for line in out.splitlines() if not line.startswith(" "))
    assert lines["vertices"].startswith("58 (434 before --simplify 0.03 m)")
    assert lines["reflex"].startswith("27 (227 before")
    assert lines["holes"] == "0"
    assert lines["area"].startswith("116.")
    assert lines["origin"] == "none (local metres)"
    assert "closed" in lines


def test_json_summary_geojson_origin(capsys):
    out = inspect(capsys, REPO / "examples/generated/office-1-04.geojson", "--origin", "45.1885,5.7245", "--json")
    s = json.loads(out)
    assert s["origin"] == {"lat": 45.1885, "lon": 5.7245, "alt": 0.0}
    assert s["holes"] == 5
    local = json.loads(inspect(capsys, REPO / "examples/generated/office-1-04.json", "--json"))
    assert abs(s["area_m2"] - local["area_m2"]) < 0.05
    assert [round(v, 2) for v in s["bbox_m"]] == [round(v, 2) for v in local["bbox_m"]]


def test_doors_closed_by_clearance(capsys, tmp_path):
    path = tmp_path / "two_rooms.json"
    path.write_text(json.dumps({"units": "m", **narrow_door(door_m=0.5).to_json()}))
    s = json.loads(inspect(capsys, path, "--json"))
    assert s["flyable_components"] == 2 and len(s["closed"]) == 1
    assert s["closed"][0].startswith("door near (4.10, 2.00), about 0.50 m wide (narrower than 0.60 m)")
    assert json.loads(inspect(capsys, path, "--json", "--clearance", "0.2"))["closed"] == []
    text = inspect(capsys, path, "--clearance", "0.3")
    assert "closed     1\n  door near (4.10, 2.00)" in text
