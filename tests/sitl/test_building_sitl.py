"""A building flown on real ArduCopter SITL: the two-level test venue, a team per level, each
copter homed on its drone's start at its level's height, both teams started together; the
flown journals checked together through the stairs."""

from __future__ import annotations

from pathlib import Path

from sitl_site import ORIGIN

from fleet.cli import main
from missions.outdir import Outdir
from planner.building_plan import read_building_plan

VENUE = Path(__file__).resolve().parents[1] / "planner" / "floors" / "data" / "imdf-two-level"


def test_two_level_building_flown_by_a_team_per_level(tmp_path, sitl, capsys):
    out = Outdir(tmp_path / "venue")
    assert main(["plan", str(VENUE), "-o", str(out.root), "--origin", ORIGIN, "--quiet"]) == 0
    plan = read_building_plan(out.building_plan)
    fleets = [
        sitl([d.id for d in lv.plan.drones], homes_dir=out.level(lv.ordinal).root / "missions") for lv in plan.levels
    ]
    vehicles = [a for fleet in fleets for t in fleet.targets for a in ("--vehicle", f"{t.drone}={t.connection}")]
    capsys.readouterr()
    status = main(["run", str(out.root), *vehicles, "--timeout", "300"])
    lines = capsys.readouterr().out.splitlines()
    assert status == 0, "\n".join(lines)
    assert sum("team ready" in line for line in lines) == len(plan.levels)
    assert not any("TROUBLE" in line for line in lines)
    assert main(["verify", str(out.root), "--flown"]) == 0
    assert main(["verify", str(out.root), "--flown", "--track", "true"]) == 0  # where the copters really were
