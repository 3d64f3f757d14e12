"""`fleet run` flies a plan fitted to an endurance against mock ArduCopters: the spares take off
late from their pad, each relieved drone leaves only once its relief holds its point, and the
journal verifies, reliefs included."""

from __future__ import annotations

from dataclasses import replace

import pytest
from fleet_helpers import CELL_M, ORIGIN, targets, vehicles_on_starts, write_outdir

from fleet.cli import main
from fleet.manager.journal import flown_swaps, flown_tracks, read_flown, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.endurance import fit_endurance
from planner.floors.floorplan import floor_from_rings
from planner.floors.flyable import flyable_space
from planner.plan_file import DronePlan, Endurance, Plan, Waypoint
from planner.verifier import verify_plan, verify_tracks

SPEEDUP = 8.0


def _relief_plan() -> Plan:
    """The 40 m ring corridor: d1 sweeps the bottom and right legs (12.8 s at 5 m/s) while d2
    guards the left leg from (4, 20); fitted to 10 s flights, spares from (20, 4) relieve both, 1.1 m apart."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 40), (0, 40)], [[(8, 8), (32, 8), (32, 32), (8, 32)]])
    d1 = DronePlan("d1", (Waypoint(4, 4), Waypoint(36, 4), Waypoint(36, 36)))
    d2 = DronePlan("d2", (Waypoint(4, 20),))
    plan = Plan(floor, (d1, d2), origin=ORIGIN, speed_m_s=5.0, altitude_m=3.0)
    fitted = fit_endurance(plan, Endurance(10.0, 0.0), flyable_space(floor, 0.3).reachable, pad=(20.0, 4.0))
    return replace(fitted, stats={**fitted.stats, "verified": True})


def _t(records, what, drone):
    return next(
        r["t"] for r in records if r["kind"] == "note" and r["note"]["what"] == what and r["note"]["drone"] == drone
    )


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The fitted ring flown on mocks: (plan, OUTDIR, the log's lines)."""
    plan = _relief_plan()
    outdir = tmp_path_factory.mktemp("relief") / "out"
    write_outdir(outdir, plan)
    lines: list[str] = []
    options = RunOptions(end=End.LAND, cell_m=CELL_M, timeout_s=90.0, heartbeat_timeout_s=10.0)
    with Simulation(vehicles_on_starts(plan), speedup=SPEEDUP, seed=3) as sim:
        outcome = run_search(outdir, targets(sim, [d.id for d in plan.drones]), options, show=lines.append)
    assert outcome.phase is RunPhase.DONE, lines[-20:]
    assert outcome.verification.cleared, lines[-20:]
    return plan, outdir, lines


def test_spares_relieve_a_guard_and_an_explorer_make_before_break(flown, capsys):
    plan, outdir, _ = flown
    assert {r.relieved: r.relief for r in plan.reliefs} == {"d1": "s1", "d2": "s2"}
    assert verify_plan(plan, cell_m=CELL_M).cleared
    records = read_journal(outdir / "run.jsonl")
    started = _t(records, "search started", None)
    for r in plan.reliefs:
        assert _t(records, "relief taking off", r.relief) > started  # on the ground at first
    assert not [r for r in records if r["kind"] == "note" and r["note"].get("kind")]  # no trouble: no re-plan
    tracks = flown_tracks(records).tracks
    windows = {t.drone: (t.takeoff_s, t.landing_s) for t in tracks.tracks}
    assert windows["d1"][1] is not None and windows["d2"][1] is not None
    assert windows["s1"][0] is not None and windows["s2"][0] is not None
    swaps = read_flown(outdir / "run.jsonl").swaps
    assert [(s.relieved, s.relief) for s in swaps] == [("d1", "s1"), ("d2", "s2")]
    assert all(s.held and s.nominal_gap_s >= 0 for s in swaps)  # each left only after its relief arrived
    assert main(["verify", str(outdir / "run.jsonl"), "--cell", str(CELL_M)]) == 0
    out = capsys.readouterr().out
    assert "swap d2 -> s2 at (4.00, 20.00): make-before-break, d2 left" in out and "VERIFIED" in out


def test_a_journal_whose_guard_left_before_its_relief_arrived_is_rejected(flown):
    """The journal of that run, but d2 released a second before s2 reached its post: the swap
    is refused; and with d2 landed half a second into the search while s2 was still on the
    ground when the journal ends, the left leg, unguarded, and what it leaked into stay
    contaminated."""
    plan, outdir, _ = flown
    records = read_journal(outdir / "run.jsonl")
    arrived = next(
        r["t"]
        for r in records
        if r["kind"] == "note"
        and r["note"]["what"] == "reached"
        and r["note"]["drone"] == "s2"
        and r["note"]["detail"].startswith(f"waypoint {plan.reliefs[1].approach_waypoint} ")
    )
    early = [
        {**r, "t": arrived - 1.0}
        if r["kind"] == "note" and r["note"]["what"] == "relieved" and r["note"]["drone"] == "d2"
        else r
        for r in records
    ]
    swaps = flown_swaps(early, plan)
    assert [s.held for s in swaps] == [True, False]
    assert "d2 may leave 1.00 s before s2 arrives" in swaps[1].problem()
    tracks = flown_tracks(records).tracks
    assert not verify_tracks(tracks.environment, tracks.tracks, cell_m=CELL_M, swaps=swaps).cleared

    by_id = {t.drone: t for t in tracks.tracks}
    end_s = max(t.t_s[-1] for t in by_id.values())
    by_id["d2"] = replace(by_id["d2"], landing_s=0.5)
    by_id["s2"] = replace(by_id["s2"], takeoff_s=end_s + 1.0)
    report = verify_tracks(tracks.environment, list(by_id.values()), cell_m=CELL_M)
    assert not report.cleared
    (region,) = report.timings[0].regions
    x0, y0, x1, y1 = region.bbox
    assert region.area_m2 > 100.0 and x0 < 1.0 and y0 < 1.0 and y1 > 30.0  # the left leg and beyond


def test_tracks_file_keeps_take_offs_and_landings():
    from planner.verifier.tracks import Track, TrackSet, tracks_from_json, tracks_to_json

    plan = _relief_plan()
    tracks = TrackSet(
        plan.environment, (Track("d2", (0.0, 3.0), ((4, 20), (4, 20)), None, 3.0), Track("s2", (1.0,), ((20, 4),), 1.0))
    )
    assert tracks_from_json(tracks_to_json(tracks)).tracks == tracks.tracks


def test_a_relief_waits_for_a_late_explorer_but_not_for_a_guard():
    """Past their take-off times, s2 (relieving the guard d2, at its post) takes off, while s1
    stays on the ground until d1, running late, is within s1's transit time of the hand-over."""
    from coordinator_harness import Script

    from fleet.manager.events import ItemReached, SetMode

    plan = _relief_plan()
    s = Script(plan)
    coord, sent = s.coord, s.sent

    def poll(dt=0.1):
        out = s.poll(dt)
        s.answer(out)
        return out

    for _ in range(3):  # GUIDED, arm, take-off: d1 and d2 only
        poll()
    assert {c.drone for c in sent} == {"d1", "d2"}
    for d in ("d1", "d2"):
        start = plan.drone(d).waypoints[0]
        s.at(d, start.x, start.y)  # climbed, at waypoint 0: ready
    poll()
    poll()
    assert coord.phase is RunPhase.SEARCHING
    launches = {r.relief: r for r in plan.reliefs}
    poll(dt=max(r.takeoff_s for r in plan.reliefs) + 0.5)  # past both take-off times; d1 still at its start
    guided = {c.drone for c in sent if isinstance(c, SetMode) and c.mode == "GUIDED"}
    assert "s2" in guided and "s1" not in guided
    x, y = plan.drone("d1").waypoints[-1].x, plan.drone("d1").waypoints[-1].y  # d1's hand-over point
    s.send(ItemReached("d1", coord.mission_map.drone("d1").reach_seq[1]))  # round the corner
    s.at("d1", x, y - 2.0)  # and 2 m short of it: 0.4 s to go at 5 m/s
    poll()
    assert launches["s1"].handover_s - launches["s1"].takeoff_s > 0.4
    assert "s1" in {c.drone for c in sent if isinstance(c, SetMode) and c.mode == "GUIDED"}


def test_flown_hand_overs_keep_the_drones_apart(flown, capsys):
    """Main's reliefs flew onto the very point their drone held: the journal's closest approach
    was 0.00 m. Now each stands off 1.1 m away until the relieved drone left."""
    plan, outdir, _ = flown
    flown_set = read_flown(outdir / "run.jsonl")
    assert flown_set.separation_m == plan.separation_m == pytest.approx(1.1)
    report = verify_tracks(
        flown_set.environment,
        flown_set.tracks,
        cell_m=CELL_M,
        swaps=flown_set.swaps,
        separation_m=flown_set.separation_m,
    )
    assert report.cleared and report.separation.distance_m > 0.7, report.separation  # 1.07 m measured
    assert main(["verify", str(outdir / "run.jsonl"), "--cell", str(CELL_M)]) == 0
    out = capsys.readouterr().out
    assert "closest approach: " in out and ", separation 1.1 m" in out
