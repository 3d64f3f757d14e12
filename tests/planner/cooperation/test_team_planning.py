"""Team planning: static-cover bound, fewest drones on the oracle floors, every plan verified."""

import math
import time

import pytest
import shapely

from planner.budget import Budget
from planner.composed.structures import floor_structures
from planner.cooperation import team_planning
from planner.cooperation.static_cover import static_cover
from planner.cooperation.sweep import SweepFailed, sweep
from planner.cooperation.synchronise import synchronised_drones
from planner.cooperation.take_offs import take_offs
from planner.cooperation.team_planning import plan_team
from planner.cooperation.team_search import TeamGraph
from planner.cooperation.team_shadows import team_move_labels, team_shadow
from planner.deliberation import Role
from planner.errors import NoPlanError, PlanningTimeout
from planner.floors import catalogue
from planner.floors.floorplan import floor_from_rings
from planner.floors.flyable import flyable_space
from planner.geometry.visibility import visibility_polygon
from planner.plan_file import Plan
from planner.planning import PlanOptions, make_plan
from planner.starts import min_gap
from planner.verifier import verify_plan
from planner.verifier.schedule import moving_drones, plan_tracks, timings

SEEDS = (0, 1, 2, 3)
FLOORS = [
    catalogue.convex_room,
    catalogue.l_corridor,
    catalogue.pillar_room,
    catalogue.pinwheel,
    catalogue.rack_hall,
    catalogue.comb,
]


def verified(plan) -> bool:
    report = verify_plan(plan, seeds=SEEDS)
    return report.cleared and len(report.timings) == (1 + len(SEEDS) if moving_drones(plan) > 1 else 1)


def one_mover_at_a_time(plan) -> bool:
    """Under the nominal and seeded timings, no two drones are ever in flight together."""
    for timing in timings(SEEDS):
        flights = []
        for track in plan_tracks(plan, timing):
            for (t0, p0), (t1, p1) in zip(zip(track.t_s, track.xy), zip(track.t_s[1:], track.xy[1:])):
                if p0 != p1:
                    flights.append((t0, t1, track.drone))
        flights.sort()
        if any(b[0] < a[1] - 1e-9 and a[2] != b[2] for a, b in zip(flights, flights[1:])):
            return False
    return True


@pytest.mark.parametrize("make_floor", FLOORS)
def test_static_cover_sees_everything(make_floor):
    fs = floor_structures(make_floor(), 0.3)
    cover = static_cover(fs)
    seen = shapely.union_all([visibility_polygon(fs.space.walls, p) for p in cover])
    assert fs.space.free.difference(seen).area < 1e-3
    assert len(set(cover)) == len(cover)


def test_cover_posts_closer_than_the_start_gap_are_flown_to_from_take_off_points_that_far_apart():
    # issue 23: a cover's posts 0.7 m apart, each a drone's waypoint 0, were refused by the start rule
    flyable = flyable_space(floor_from_rings([(0, 0), (6, 0), (6, 6), (0, 6)]), 0.3).reachable
    cover = ((3.0, 3.0), (3.7, 3.0), (3.0, 3.5))
    routes = take_offs([(p,) for p in cover], flyable, min_gap(0.3))
    assert [r[-1] for r in routes] == list(cover) and routes[0] == (cover[0],)
    starts = [r[0] for r in routes]
    assert min(math.dist(p, q) for i, p in enumerate(starts) for q in starts[:i]) >= min_gap(0.3)
    assert all(flyable.covers(shapely.LineString(r)) for r in routes if len(r) > 1)


@pytest.mark.parametrize("make_floor", [catalogue.pillar_room, catalogue.rack_hall, catalogue.pinwheel])
def test_static_cover_plan_verifies(make_floor, monkeypatch):
    """Time running out once the static cover is known: the cover itself is the plan."""
    floor = make_floor()
    fs = floor_structures(floor, 0.3)
    n = len(static_cover(fs, min_gap_m=min_gap(0.3)))
    now = [0.0]

    def cover_then_out_of_time(fs, **kw):
        posts = static_cover(fs, **kw)
        now[0] = 1e9
        return posts

    monkeypatch.setattr(team_planning, "static_cover", cover_then_out_of_time)
    outcome = make_plan(floor, PlanOptions(drones=None, time_limit_s=60.0), clock=lambda: now[0])
    assert outcome.plan.stats["method"] == "static cover" and len(outcome.plan.drones) == n
    assert verify_plan(outcome.plan, seeds=SEEDS).cleared


def test_no_time_at_all_is_a_timeout():
    with pytest.raises(PlanningTimeout, match=r"time limit \(0 s\)"):
        make_plan(catalogue.pillar_room(), PlanOptions(drones=None, time_limit_s=0.0))


def test_pillar_room_needs_two():
    floor = catalogue.pillar_room()
    with pytest.raises(NoPlanError, match="hole"):
        make_plan(floor, PlanOptions(drones=1))
    with pytest.raises(NoPlanError, match="at least 2"):
        plan_team(floor, max_drones=1, budget=Budget(time.perf_counter, time.perf_counter() + 60))
    outcome = make_plan(floor, PlanOptions(drones=None))
    assert outcome.plan.stats["drones"] == 2 == outcome.plan.stats["drones_lower_bound"]
    assert verified(outcome.plan)


def test_pinwheel_needs_two():
    floor = catalogue.pinwheel()
    with pytest.raises(NoPlanError):
        make_plan(floor, PlanOptions(drones=1))
    outcome = make_plan(floor, PlanOptions(drones=None))
    stats = outcome.plan.stats
    assert stats["drones"] == 2 < stats["drones_static_cover"]
    assert outcome.debug["attempts"][0]["drones"] == 1 and outcome.debug["attempts"][0]["outcome"] == "no-plan"
    assert verified(outcome.plan)
    assert one_mover_at_a_time(outcome.plan)


def test_rack_hall_cleared_by_two():
    """A guard cuts the loops around the racks; the explorer clears the parts (the sweep with
    synchronised holds, the other way to 2, is the next test)."""
    floor = catalogue.rack_hall()
    outcome = make_plan(floor, PlanOptions(drones=2))
    plan = outcome.plan
    assert len(plan.drones) == 2 and plan.stats["method"] == "division by guards"
    assert plan.stats["drones_static_cover"] > 2
    assert verified(plan)


def test_sweep_helper_holds_the_delegation_point():
    """From a corner of the rack hall the explorer gets stuck; the idle drone flies to the
    delegation point and holds it (a synchronised hold), and the plan verifies."""
    floor = catalogue.rack_hall()
    fs = floor_structures(floor, 0.3)
    swept = sweep(TeamGraph(fs, strategy="sampled"), 2, 0)
    assert len(swept.help) == 1
    event = swept.help[0]
    assert event.chosen is not None and event.chosen.role is Role.IDLE and event.chosen.drone == 1
    assert event.chosen.route[-1] == event.request.node
    plan = Plan(environment=floor, drones=synchronised_drones(fs, swept.starts, swept.moves))
    assert all(len(d.waypoints) > 1 for d in plan.drones), "both drones fly"
    assert any(w.wait_for for d in plan.drones for w in d.waypoints), "holds are synchronised"
    assert one_mover_at_a_time(plan)
    assert verified(plan)


def test_sweep_without_teammates_needs_another_drone():
    fs = floor_structures(catalogue.rack_hall(), 0.3)
    with pytest.raises(SweepFailed, match="not enough"):
        sweep(TeamGraph(fs), 1, 0)


def test_a_drone_limit_below_the_fewest_reached_is_refused_without_claiming_a_proof():
    """One drone finds no plan of the pinwheel; the refusal says so, and that only the lower
    bound (1 here: no hole) is proved, not that one drone is too few."""
    with pytest.raises(NoPlanError, match="found no plan") as refused:
        plan_team(catalogue.pinwheel(), max_drones=1, budget=Budget(time.perf_counter, time.perf_counter() + 60))
    assert "does not prove 1 too few" in str(refused.value) and "lower bound 1 is proved" in str(refused.value)
    assert "not enough" not in str(refused.value)


def test_guards_must_not_move_in_a_team_move():
    fs = floor_structures(catalogue.pillar_room(), 0.3)
    a = team_shadow(fs.space, (fs.xy(0), fs.xy(1)))
    b = team_shadow(fs.space, (fs.xy(2), fs.xy(3)))
    with pytest.raises(ValueError):
        team_move_labels(fs.space, a, b, 0, a.all_mask)


def test_a_guard_only_removes_contamination():
    """With a guard watching, a move never leaves more area contaminated than without it,
    by either team map (sampled labels, factored relation)."""
    fs = floor_structures(catalogue.pinwheel(), 0.3)
    u, v = next(iter(fs.gv.edges))
    g = next(n for n in fs.gv.nodes if n not in (u, v))
    alone0, alone1 = team_shadow(fs.space, (fs.xy(u),)), team_shadow(fs.space, (fs.xy(v),))

    def area(shadow, mask):
        return sum(c.area for i, c in enumerate(shadow.components) if mask >> i & 1)

    baseline = area(alone1, team_move_labels(fs.space, alone0, alone1, 0, alone0.all_mask))
    for strategy in ("sampled", "factored"):
        tg = TeamGraph(fs, strategy=strategy)
        mask = tg.move((u, g), 0, v, tg.shadow((u, g)).all_mask)
        assert area(tg.shadow((v, g)), mask) <= baseline + 1e-6


@pytest.mark.parametrize("make_floor", [catalogue.rack_hall, catalogue.pinwheel, catalogue.comb])
def test_sparse_moves_keep_flyable_edges_and_connectivity(make_floor):
    import networkx as nx

    from planner.composed.structures import sparse_moves

    fs = floor_structures(make_floor(), 0.3)
    thin = sparse_moves(fs)
    assert set(thin.gv.nodes) == set(fs.gv.nodes) and nx.is_connected(thin.gv)
    assert all(fs.gv.has_edge(a, b) for a, b in thin.gv.edges)
    assert thin.gv.number_of_edges() <= fs.gv.number_of_edges()
