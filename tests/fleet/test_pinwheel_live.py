"""The catalogue pinwheel's two-drone plan flown live against mock copters whose threads fall
behind real time (a loaded machine, mocks faster than real time): the journal check must clear, as the
plan does offline. It once reported 14.7 m2 contaminated, the far leg of the east arm: the
mocks sent one position for each late poll, so the journal's track turned back short of the
peek point round the arm's second corner, although the copter had flown there."""

from __future__ import annotations

import math
import threading
import time
from contextlib import contextmanager

from fleet_helpers import ORIGIN, targets, vehicles_on_starts, write_outdir

from fleet.manager.journal import flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.floors.catalogue import pinwheel
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.verifier import verify_plan, verify_tracks

# the team planner's plan for the pinwheel (division by guards): d2 holds the junction while d1
# peeks round the second corner of each arm in turn (6: the east arm's, 11: the north arm's)
SWEEP = (
    (-5.753, -4.497),
    (-4.747, -0.503),
    (-0.753, 0.503),
    (-0.753, -0.503),
    (0.753, -0.503),
    (4.747, 0.503),
    (5.753, 4.497),
    (4.747, 0.503),
    (0.753, -0.503),
    (0.503, 0.753),
    (-0.503, 4.747),
    (-4.497, 5.753),
)
GUARD = (0.753, -0.503)


def _plan() -> Plan:
    drones = (DronePlan("d1", tuple(Waypoint(x, y) for x, y in SWEEP)), DronePlan("d2", (Waypoint(*GUARD),)))
    return Plan(pinwheel(), drones, origin=ORIGIN, speed_m_s=1.0, altitude_m=1.5)


@contextmanager
def _starved(runners, *, stall_s: float, every_s: float, max_stalls: int = 10_000):
    """Each mock's thread stalls `stall_s` real seconds every `every_s` (a loaded machine: at 20 x
    real time, 20 ms are 0.4 s of flight, four ticks the thread then catches up at once)."""
    stop = threading.Event()

    def stall() -> None:
        for _ in range(max_stalls):
            if stop.wait(every_s):
                return
            for r in runners:
                r.inject(lambda copter, now: time.sleep(stall_s))

    thread = threading.Thread(target=stall, name="starve-mocks", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=5)


def test_pinwheel_flown_by_lagging_mocks_verifies_like_the_plan(tmp_path):
    plan = _plan()
    assert verify_plan(plan).cleared
    out = tmp_path / "out"
    write_outdir(out, plan)
    vehicles = vehicles_on_starts(plan)
    lines = []
    with Simulation(vehicles, speedup=20.0) as sim, _starved(sim.runners, stall_s=0.04, every_s=0.05):
        outcome = run_search(out, targets(sim), RunOptions(end=End.LAND, timeout_s=60.0), show=lines.append)
    assert outcome.phase is RunPhase.DONE, lines
    flown = flown_tracks(read_journal(out / "run.jsonl"))
    track = next(t for t in flown.tracks.tracks if t.drone == "d1")
    flight_s = sum(math.dist(a, b) for a, b in zip(SWEEP, SWEEP[1:])) / plan.speed_m_s
    assert len(track.xy) >= 0.8 * 10 * flight_s  # the 10 Hz positions fleet run asks for, all of them
    for k in (0, 6):  # the journal has the copter at its peek points (within its 0.3 m radius)
        assert min(math.dist(p, SWEEP[k]) for p in track.xy) < 0.3, k
    report = verify_tracks(flown.tracks.environment, flown.tracks.tracks)
    assert report.cleared, [(r.area_m2, r.point) for t in report.timings for r in t.regions]
