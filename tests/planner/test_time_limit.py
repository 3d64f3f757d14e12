"""`--time-limit` is kept by every phase of planning: a 48-room corridor office, whose critical
points, G_v and static cover alone take far longer than the limit, ends with PlanningTimeout
(exit 3) within the limit + 10 %; `fleet run FLOOR` plans under the same limit.

The office is built here: 24 rooms of 4 m on each side of a 2 m corridor, openings of 1.8 m in
0.2 m walls: wider than a door (`planner.composed.regions.MAX_DOOR_M`), so the floor is not composed
from its rooms (which plans `planner.floors.generated` offices in seconds) and the exact
search runs.
"""

from __future__ import annotations

import time

import pytest
from shapely import box, unary_union

from fleet.cli import main
from planner.errors import PlanningTimeout
from planner.floors.floorplan import Floor, checked_floor
from planner.planning import PlanOptions, make_plan

SLACK = 1.10  # the limit + 10 %


def corridor_office(rooms_per_side: int = 24, room_m: float = 4.0, corridor_m: float = 2.0) -> Floor:
    door_m, wall_m = 1.8, 0.2
    parts = [box(0, 0, rooms_per_side * room_m, corridor_m)]
    for k in range(rooms_per_side):
        x0, cx = k * room_m, k * room_m + room_m / 2
        for y0, y1, d0, d1 in (
            (corridor_m + wall_m, corridor_m + wall_m + room_m, corridor_m - 0.01, corridor_m + wall_m + 0.01),
            (-wall_m - room_m, -wall_m, -wall_m - 0.01, 0.01),
        ):
            parts.append(box(x0 + wall_m / 2, y0, x0 + room_m - wall_m / 2, y1))
            parts.append(box(cx - door_m / 2, d0, cx + door_m / 2, d1))
    area = unary_union(parts)
    return checked_floor(area.exterior.coords[:-1], [], name=f"office-{2 * rooms_per_side}")


@pytest.fixture(scope="module")
def office_wkt(tmp_path_factory):
    path = tmp_path_factory.mktemp("office") / "office48.wkt"
    path.write_text(corridor_office().polygon.wkt)
    return path


@pytest.mark.parametrize("drones", [1, None], ids=["one drone", "auto"])
def test_planning_stops_at_the_limit(drones):
    floor = corridor_office()
    limit = 4.0
    t0 = time.perf_counter()
    with pytest.raises(PlanningTimeout, match=r"time limit \(4 s\)"):
        make_plan(floor, PlanOptions(drones=drones, time_limit_s=limit))
    assert time.perf_counter() - t0 <= limit * SLACK


def test_fleet_plan_exit_3_one_line(office_wkt, tmp_path, capsys):
    assert main(["plan", str(office_wkt), "-o", str(tmp_path / "out"), "--time-limit", "3"]) == 3
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == "fleet plan: error: planning time limit (3 s) reached; allow more with --time-limit S"
    assert not (tmp_path / "out" / "plan.json").exists()


def test_fleet_run_floor_plans_under_the_limit(office_wkt, tmp_path, capsys):
    """`fleet run FLOOR` plans first, under --time-limit: exit 3 before any vehicle is contacted."""
    out = tmp_path / "run"
    args = ["run", str(office_wkt), "--origin", "45.0,5.0", "-o", str(out), "--time-limit", "3"]
    assert main([*args, "--vehicle", "d1=tcp:127.0.0.1:9"]) == 3
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == "fleet run: error: planning time limit (3 s) reached; allow more with --time-limit S"
    assert not (out / "run.jsonl").exists()
