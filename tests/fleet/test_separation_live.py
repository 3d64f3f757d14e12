"""Live separation on mock ArduCopters: drones fly on their own clocks (a waypoint's dwell, left
out of the nominal timing, makes the drone ahead late), and a drone closing on a teammate ahead
within the plan's separation holds until it is apart (`RunCoordinator._keep_apart`)."""

from __future__ import annotations

import pytest
from fleet_helpers import CELL_M, ORIGIN, targets, vehicles_on_starts, write_outdir

from fleet.commands.run import print_outcome
from fleet.manager.journal import read_flown, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.floors.floorplan import floor_from_rings
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.verifier.separation import closest_approach

SPEEDUP = 4.0
SEPARATION_M = 1.1
SPEED_M_S = 2.0
# Positions come at 10 Hz of the vehicle's clock (`RunOptions.position_hz`): the gap a report
# is old when it arrives, at the closing speed (the drone ahead stopped), 0.1 s x 2 m/s. The
# poll and the hold command take more, which the coordinator's 1 s look-ahead covers.
TOLERANCE_M = 0.1 * SPEED_M_S


def _follow_plan() -> Plan:
    """A 40 m x 8 m corridor: d1 flies (10, 4) to (36, 4) through three waypoints, dwelling 1 s
    at each (2 m of d2's flight), and d2 follows 3 m behind, to (33, 4), without a stop:
    3 m apart in the nominal timing, but d2 catches up live."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 8), (0, 8)])
    d1 = DronePlan("d1", tuple(Waypoint(x, 4) for x in (10, 14, 18, 22, 36)))
    d2 = DronePlan("d2", (Waypoint(7, 4), Waypoint(33, 4)))
    return Plan(floor, (d1, d2), origin=ORIGIN, speed_m_s=SPEED_M_S, altitude_m=3.0, separation_m=SEPARATION_M)


def test_a_follower_catching_up_waits_and_the_drones_keep_the_separation(tmp_path):
    """Without the waits d2 flew through d1 (closest approach 0.00 m, measured with
    `RunConfig.separation_m` 0); with them it holds behind d1 while d1 dwells."""
    plan = _follow_plan()
    outdir = tmp_path / "out"
    write_outdir(outdir, plan)
    lines: list[str] = []
    options = RunOptions(end=End.LAND, cell_m=CELL_M, timeout_s=90.0, heartbeat_timeout_s=10.0)
    with Simulation(vehicles_on_starts(plan), speedup=SPEEDUP, seed=5) as sim:
        outcome = run_search(outdir, targets(sim), options, show=lines.append)
    assert outcome.phase is RunPhase.DONE, lines[-20:]
    records = read_journal(outdir / "run.jsonl")
    waits = [r["note"] for r in records if r["kind"] == "note" and r["note"].get("what") == "separation wait"]
    assert waits and {n["drone"] for n in waits} == {"d2"}, lines[-30:]
    flown = read_flown(outdir / "run.jsonl")
    sep = closest_approach(flown.tracks)
    assert sep is not None and sep.distance_m >= SEPARATION_M - TOLERANCE_M, (sep, lines[-30:])
    end: list[str] = []
    print_outcome(outcome, show=end.append)
    assert any(line.startswith("closest approach: d1 and d2 ") for line in end), end
    assert sep.distance_m == pytest.approx(outcome.verification.separation.distance_m, abs=0.01)
    assert _replayed_notes(records, plan) == [
        (r["note"]["what"], r["note"]["drone"], r["note"]["detail"])
        for r in records
        if r["kind"] == "note" and r["note"]["what"].startswith("separation")
    ]


def _replayed_notes(records, plan):
    """The separation notes a fresh coordinator decides, fed the journal's events and polls."""
    from fleet_helpers import mission_map, waypoints

    from fleet.manager.coordinator import RunCoordinator
    from fleet.manager.events import Note, event_from_json
    from fleet.manager.run_state import RunConfig

    head = records[0]
    config = RunConfig(
        altitude_m=head["altitude_m"],
        accept_radius_m=head["config"]["accept_radius_m"],
        end=End(head["config"]["end"]),
        separation_m=SEPARATION_M,
    )
    coord = RunCoordinator(mission_map(plan), waypoints(plan), config)
    notes = []
    for rec in records:
        if rec["kind"] == "event":
            coord.handle(event_from_json(rec["event"]), rec["t"])
        elif rec["kind"] == "poll":
            coord.poll(rec["t"])
        notes += [n for n in coord.notes() if isinstance(n, Note) and n.what.startswith("separation")]
    return [(n.what.value, n.drone, n.detail) for n in notes]
