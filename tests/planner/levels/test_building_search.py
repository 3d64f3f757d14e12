"""Buildings searched as one: contamination flows through the stairs, the building plan holds
their landings, the verifier checks the levels together."""

from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from planner.building_plan import BuildingPlan, Landing, LevelPlan, Portal, building_plan_from_json
from planner.errors import PlanFileError
from planner.floors.building import Building, Connector, Level, Unit
from planner.floors.floorplan import floor_from_rings
from planner.levels.search import plan_building
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.planning import PlanOptions
from planner.verifier import verify_plan
from planner.verifier.building import building_space, verify_building, verify_building_tracks
from planner.verifier.portals import with_portals
from planner.verifier.raster import build_raster
from planner.verifier.tracks import Track

# Two 5 x 5 m rooms joined by a 1 m door; the stairs land in the west room's south-west corner.
TWO_ROOMS = [(0, 0), (5, 0), (5, 2), (6, 2), (6, 0), (11, 0), (11, 5), (6, 5), (6, 3), (5, 3), (5, 5), (0, 5)]
STAIRS = box(0, 0, 1.5, 1.5)


def _floor(name):
    return floor_from_rings(TWO_ROOMS, [], name=name)


def _route(*points):
    return tuple(Waypoint(x, y) for x, y in points)


# A: west room, then on into the east room, where it stays. B: the east room first, a detour, then west.
ON_A = DronePlan("a1", _route((2.5, 2.5), (5.5, 2.5), (8.5, 2.5)))
ON_B = DronePlan("b1", _route((8.5, 2.5), (10, 4.5), (10, 0.5), (8.5, 2.5), (5.5, 2.5), (2.5, 2.5)))


def _building_plan(a, b):
    levels = (
        LevelPlan("A", 0, "0", 0.0, Plan(_floor("A"), tuple(a))),
        LevelPlan("B", 1, "1", 3.5, Plan(_floor("B"), tuple(b))),
    )
    return BuildingPlan("two", levels, (Portal("s1", "stairs", (Landing("A", STAIRS), Landing("B", STAIRS))),))


def test_a_plan_that_ignores_the_stairs_is_rejected_though_each_level_alone_clears():
    plan = _building_plan([ON_A], [ON_B])
    assert all(verify_plan(lv.plan, cell_m=0.1).cleared for lv in plan.levels)
    report = verify_building(plan, cell_m=0.1)
    assert not report.cleared
    # B's stairs stay contaminated until b1 gets there; by then a1 has left A's west room
    for t, levels in zip(report.report.timings, report.region_levels):
        assert not t.cleared and levels == ("A",)
        (region,) = t.regions
        x0, y0, x1, y1 = region.bbox
        assert x1 <= 5.0 and y0 <= 1.5  # in A's west room, the stairs' landing included


def test_holding_the_landings_makes_the_same_routes_clear_the_building():
    guards = [DronePlan("a2", _route((2, 2)))], [DronePlan("b2", _route((2, 2)))]
    report = verify_building(_building_plan([ON_A, *guards[0]], [ON_B, *guards[1]]), cell_m=0.1)
    assert report.cleared and len(report.report.timings) == 6
    assert all(t.cleared_at_s is not None for t in report.report.timings)  # the portal cells hold nothing


def test_flown_tracks_keep_their_landing_time_in_the_building():
    """A team that landed sees nothing: B's contamination then comes down the stairs into A."""
    plan = _building_plan([ON_A, DronePlan("a2", _route((2, 2)))], [ON_B])
    still = {"A": tuple(Track(d, (0.0, 10.0), ((x, y), (x, y))) for d, (x, y) in (("a1", (2.5, 2.5)), ("a2", (2, 2))))}
    watching = dict(verify_building_tracks(plan, still, cell_m=0.1).level_area_m2)
    assert watching["A"] < 25.0  # a2 holds the landing, a1 sees A's west room (not all the east one)...
    landed = {"A": tuple(replace(t, landing_s=5.0) for t in still["A"])}
    report = dict(verify_building_tracks(plan, landed, cell_m=0.1).level_area_m2)
    assert report["A"] > 49.0  # ...until they land: then all of A, through the stairs


def test_the_levels_are_joined_by_channels_that_hold_no_cell_and_see_nothing_of_each_other():
    plan = _building_plan([DronePlan("a1", _route((2.5, 2.5)))], [DronePlan("b1", _route((8.5, 2.5)))])
    bs = building_space(plan, cell_m=0.1)
    real = np.flatnonzero(~bs.portals[:-1])
    laid = shapely.union_all(
        [Polygon([(x + bs.layout.shift[lv][0], y + bs.layout.shift[lv][1]) for x, y in TWO_ROOMS]) for lv in ("A", "B")]
    )
    assert shapely.contains_xy(laid, bs.space.raster.x[real], bs.space.raster.y[real]).all()
    assert isinstance(bs.space.polygon, Polygon)  # one space: the channels join the levels
    # each drone sees only its own level: both levels keep what their one stop leaves unseen
    report = verify_building(plan, cell_m=0.1)
    assert not report.cleared and set(report.region_levels[0]) == {"A", "B"}


def test_portal_trees_join_groups_that_share_a_cell():
    raster = build_raster(box(0, 0, 2, 1), 0.1)
    a, b, c = np.arange(0, 30), np.arange(25, 60), np.arange(150, 160)
    out, mask = with_portals(raster, [a, b, c])
    hubs = np.flatnonzero(mask[:-1])
    assert out.n == raster.n + len(hubs) and out.neighbours.shape[1] == 9

    def reach(start):
        seen, front = {start}, [start]
        while front:
            nxt = {int(v) for f in front for v in out.neighbours[f] if v < out.n and (v in hubs or f in hubs)}
            front = [v for v in nxt if v not in seen]
            seen |= set(front)
        return seen

    joined = reach(0)
    assert set(range(0, 60)) <= joined and not joined & set(range(150, 160))
    assert set(range(150, 160)) <= reach(150)


def _two_level_building():
    def level(i):
        f = floor_from_rings(TWO_ROOMS, [], name=f"L{i}")
        return Level(f"L{i}", i, str(i), 3.5 * i, (Unit(f"u{i}", "walkway", f"L{i}", f.polygon),), floor=f)

    stairs = Connector("s1", "stairs", ("L0", "L1"), ("u0", "u1"), (STAIRS, STAIRS))
    return Building("two", "test", (level(0), level(1)), (stairs,))


@pytest.mark.parametrize("error_m", [0.0, 0.3])
def test_the_building_plan_holds_every_landing_and_verifies(error_m):
    plan = plan_building(_two_level_building(), PlanOptions(position_error_m=error_m))
    assert [lv.plan.stats["landing_guards"] for lv in plan.levels] == [1, 1]
    assert len({d.id for lv in plan.levels for d in lv.plan.drones}) == plan.drones == 4
    assert len(plan.portals) == 1 and {a.level for a in plan.portals[0].landings} == {"L0", "L1"}
    report = verify_building(plan)
    assert report.cleared and report.report.position_error_m == error_m
    again = building_plan_from_json(plan.to_json())
    assert again.drones == plan.drones and again.portals[0].landings[0].footprint.equals(
        plan.portals[0].landings[0].footprint
    )


@pytest.mark.parametrize(
    "broken, message",
    [
        (lambda d: d["portals"][0]["landings"][0].update(level="nowhere"), "no level 'nowhere'"),
        (lambda d: d["portals"][0]["landings"].pop(), "joins fewer than two landings"),
        (lambda d: d["levels"][1]["plan"]["drones"][0].update(id="a1"), "a drone id appears on two levels"),
        (lambda d: d.update(format="pursuit-plan/1"), "not a pursuit-building-plan/1 file"),
    ],
)
def test_bad_building_plan_files_are_refused_in_one_line(broken, message):
    data = _building_plan([ON_A], [ON_B]).to_json()
    broken(data)
    with pytest.raises(PlanFileError, match=message):
        building_plan_from_json(data, "bp.json")


def test_landing_posts_bounded_by_nominal_views_are_those_of_every_robust_view(monkeypatch):
    """Landing guards at a position error: candidates' robust views are taken only where their
    nominal views (which hold them) could beat the best so far; the posts are those of taking
    every candidate's robust view in turn, with fewer robust views."""
    from planner.levels.search import landing_guards
    from planner.search.space import Space

    floor = floor_from_rings(TWO_ROOMS, [], name="A")
    landings = [STAIRS, box(3.5, 0.5, 7.5, 4.5)]  # the second round the door: no one post sees it all
    options = PlanOptions(position_error_m=0.3)
    robust = []
    monkeypatch.setattr(Space, "view", lambda self, p, _view=Space.view: robust.append(p) or _view(self, p))
    bounded = landing_guards(floor, landings, options)
    n_bounded, robust[:] = len(robust), []
    monkeypatch.setattr(Space, "nominal_view", lambda self, p: self.free)  # no bound: every robust view
    assert landing_guards(floor, landings, options) == bounded and len(bounded) >= 2
    assert n_bounded < len(robust)


def test_a_level_with_no_plan_is_named_in_the_refusal():
    from pathlib import Path

    from planner.errors import NoPlanError
    from planner.floors.venues import read_building

    venue = read_building(Path(__file__).resolve().parents[1] / "floors" / "data" / "imdf-two-level")
    with pytest.raises(NoPlanError, match=r"^Two-level test venue level L0: no single-drone plan"):
        plan_building(venue, PlanOptions(drones=1))
