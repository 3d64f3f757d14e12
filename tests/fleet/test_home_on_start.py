"""A vehicle whose home is exactly on its waypoint 0: it climbs, is already at its start, and
no position change follows (the manager hears positions only when they change). Once the run
stalled in STARTING waiting for one more position report; now the climb's last report makes
the drone ready."""

from __future__ import annotations

import dataclasses
import math

from fleet_helpers import CELL_M, mission_map, ring_plan, targets, vehicles_on_starts, waypoints, write_outdir

from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import CommandDone, GoTo, Position, SetCurrent
from fleet.manager.journal import flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import DronePhase, RunConfig, RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.verifier import verify_tracks

ALT_M = 1.5  # the plans' default altitude: the climb's report at 90 % of it is already within 0.5 m


def _answer(coord, cmds, now):
    for c in cmds:
        if not isinstance(c, GoTo):
            coord.handle(CommandDone(c.drone, c.command_id, True, ""), now)


def test_one_report_over_waypoint_zero_at_altitude_ends_the_climb_and_the_staging():
    plan = ring_plan()
    coord = RunCoordinator(mission_map(plan), waypoints(plan), RunConfig(altitude_m=ALT_M))
    now = 0.0
    for _ in range(3):  # GUIDED, arm, take-off
        now += 0.1
        _answer(coord, coord.poll(now), now)
    for d in plan.drones:  # climbing right over waypoint 0; the last report there, nothing after
        coord.handle(Position(d.id, d.waypoints[0].x, d.waypoints[0].y, 0.5), now)
        coord.handle(Position(d.id, d.waypoints[0].x, d.waypoints[0].y, ALT_M), now)
    assert {v.drone: v.phase for v in coord.view()} == {"d1": DronePhase.READY, "d2": DronePhase.READY}
    now += 0.1
    starts = [c for c in coord.poll(now) if not isinstance(c, GoTo)]
    assert coord.phase is RunPhase.SEARCHING
    assert [(type(c), c.drone) for c in starts] == [(SetCurrent, "d1"), (SetCurrent, "d2")]


def test_mocks_homed_exactly_on_waypoint_zero_fly_the_search_over_loopback(tmp_path):
    plan = dataclasses.replace(ring_plan(), altitude_m=ALT_M)
    out = tmp_path / "out"
    write_outdir(out, plan)
    vehicles = vehicles_on_starts(plan)
    lines = []
    options = RunOptions(end=End.LAND, cell_m=CELL_M, timeout_s=30.0)
    with Simulation(vehicles, speedup=20.0) as sim:
        outcome = run_search(out, targets(sim), options, show=lines.append)
    assert outcome.phase is RunPhase.DONE, lines
    records = read_journal(out / "run.jsonl")
    for d in plan.drones:  # the mock really started on its waypoint 0
        first = next(
            r["event"]
            for r in records
            if r["kind"] == "event" and r["event"]["type"] == "Position" and r["event"]["drone"] == d.id
        )
        assert math.dist((first["x_m"], first["y_m"]), (d.waypoints[0].x, d.waypoints[0].y)) < 0.05
    ready = [r["note"]["drone"] for r in records if r["kind"] == "note" and r["note"]["what"] == "ready"]
    assert sorted(ready) == ["d1", "d2"]
    flown = flown_tracks(records)
    assert verify_tracks(flown.tracks.environment, flown.tracks.tracks, cell_m=CELL_M).cleared
