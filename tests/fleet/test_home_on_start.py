"""A vehicle whose home is exactly on its waypoint 0: it climbs, is already at its start, and
no position change follows (the manager hears positions only when they change). Once the run
stalled in STARTING waiting for one more position report; now the climb's last report makes
the drone ready."""

from __future__ import annotations

import dataclasses
import math

from coordinator_harness import Script
from fleet_helpers import CELL_M, ring_plan, targets, vehicles_on_starts, write_outdir

from fleet.manager.events import GoTo, SetCurrent
from fleet.manager.journal import flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import DronePhase, RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.verifier import verify_tracks

ALT_M = 1.5  # the plans' default altitude: the climb's report at 90 % of it is already within 0.5 m


def test_one_report_over_waypoint_zero_at_altitude_ends_the_climb_and_the_staging():
    plan = ring_plan()
    s = Script(plan, altitude_m=ALT_M)
    for _ in range(3):  # GUIDED, arm, take-off
        s.answer(s.poll())
    for d in plan.drones:  # climbing right over waypoint 0; the last report there, nothing after
        s.at(d.id, d.waypoints[0].x, d.waypoints[0].y, 0.5)
        s.at(d.id, d.waypoints[0].x, d.waypoints[0].y, ALT_M)
    assert {v.drone: v.phase for v in s.coord.view()} == {"d1": DronePhase.READY, "d2": DronePhase.READY}
    starts = [c for c in s.poll() if not isinstance(c, GoTo)]
    assert s.coord.phase is RunPhase.SEARCHING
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
