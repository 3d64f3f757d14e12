"""`fleet run` against mock ArduCopters over loopback TCP: the rack hall's guard, whose battery
drains to its reserve mid-search, is relieved live by the spare, make-before-break; the run
clears with no re-plan and `fleet verify run.jsonl` accepts the swap. Without the spare the
low battery is trouble and the team re-plans, as before."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from fleet_helpers import ORIGIN, WARMUP_S, targets, vehicles_on_starts

from fleet.cli import main
from fleet.manager.events import Operator, OperatorAction
from fleet.manager.journal import read_flown, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import Simulation, SimVehicle
from missions.mission import End
from planner.floors.catalogue import rack_hall
from planner.floors.geodesy import LocalFrame
from planner.plan_file import read_plan

SPEEDUP = 10.0
SPARE_AT = (3.5, 3.0)
# Pre-flight wants 50 % at least; the guard's pack starts at 51 % and drains 15 %/min (an
# ArduCopter with BATT_CAPACITY above its pack's): its reserve (45 %) comes 24 s after arming.
# A link silent 10 s is lost (3.5 s by default: on a host loaded far past its cores the idle
# spare's heartbeats were that late once, and a lost spare relieves nobody).
OPTIONS = RunOptions(low_battery_pct=45, end=End.LAND, timeout_s=90.0, heartbeat_timeout_s=10.0, link_timeout_s=10.0)


@pytest.fixture(scope="module")
def hall(tmp_path_factory):
    """The rack hall planned from (1, 1): d1 explores the aisles, d2 guards from its start."""
    root = tmp_path_factory.mktemp("hall")
    floor = root / "rack_hall.json"
    floor.write_text(json.dumps({"units": "m", **rack_hall().to_json()}))
    origin = f"{ORIGIN.lat_deg},{ORIGIN.lon_deg},{ORIGIN.alt_m}"
    assert main(["plan", str(floor), "-o", str(root / "plan"), "--origin", origin, "--start", "1,1"]) == 0
    plan = read_plan(root / "plan" / "plan.json")
    (guard,) = [d.id for d in plan.drones if len(d.waypoints) == 1]
    return root / "plan", plan, guard


def _vehicles(plan, guard: str, *, spare: bool):
    out = vehicles_on_starts(plan)
    i = [d.id for d in plan.drones].index(guard)
    out[i] = SimVehicle(replace(out[i].config, battery_start_pct=51.0, battery_drain_pct_per_min=15.0), 0)
    if spare:
        lon, lat = LocalFrame(ORIGIN).to_geo(*SPARE_AT)
        home = dict(home_lat_deg=float(lat), home_lon_deg=float(lon), home_alt_msl_m=ORIGIN.alt_m)
        out.append(SimVehicle(CopterConfig(sysid=len(out) + 1, position_ready_after_s=WARMUP_S, **home), 0))
    return out


def _notes(records, what, drone=None):
    return [
        r
        for r in records
        if r["kind"] == "note" and r["note"].get("what") == what and (drone is None or r["note"]["drone"] == drone)
    ]


def _outdir(planned, tmp_path):
    """A fresh OUTDIR holding the planned hall's plan and missions."""
    out = tmp_path / "out"
    out.mkdir()
    for name in ("plan.json", "missions"):
        (out / name).symlink_to(planned / name)
    return out


def test_a_guard_low_on_battery_is_relieved_live_and_the_swap_verifies(hall, tmp_path, capsys):
    planned, plan, guard = hall
    out = _outdir(planned, tmp_path)
    lines: list[str] = []
    with Simulation(_vehicles(plan, guard, spare=True), speedup=SPEEDUP, seed=3) as sim:
        t = targets(sim, [*(d.id for d in plan.drones), "spare1"])
        outcome = run_search(out, t[:-1], OPTIONS, show=lines.append, spares=t[-1:])
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared, lines[-20:]
    records = read_journal(out / "run.jsonl")
    assert not [r for r in records if r["kind"] == "note" and r["note"].get("type") == "Trouble"], lines
    assert not _notes(records, "replanning")
    (started,) = _notes(records, "relief started", "spare1")
    (relieved,) = _notes(records, "relieved", guard)
    (landed,) = _notes(records, "landed", guard)
    (holds,) = [r for r in _notes(records, "reached", "spare1") if f"{guard}'s waypoint 0" in r["note"]["detail"]]
    assert started["t"] <= relieved["t"] < landed["t"] <= holds["t"]  # make-before-break, out of the way
    assert _notes(records, "search started")[0]["t"] < started["t"] < _notes(records, "search complete")[0]["t"]
    (swap,) = read_flown(out / "run.jsonl").swaps
    assert (swap.relieved, swap.relief, swap.held) == (guard, "spare1", True)
    assert main(["verify", str(out / "run.jsonl")]) == 0
    printed = capsys.readouterr().out
    assert f"swap {guard} -> spare1 at (1.00, 1.00): make-before-break" in printed and "VERIFIED" in printed


def test_a_guard_low_on_battery_without_a_spare_replans(hall, tmp_path):
    planned, plan, guard = hall
    out = _outdir(planned, tmp_path)
    lines: list[str] = []
    # the hall needs two drones: the re-plan finds none for the one left, and the run halts
    with Simulation(_vehicles(plan, guard, spare=False), speedup=SPEEDUP, seed=3) as sim:
        operator = lambda: [Operator(OperatorAction.ABORT)] if any("halted" in x for x in lines) else []  # noqa: E731
        run_search(out, targets(sim, [d.id for d in plan.drones]), OPTIONS, show=lines.append, operator=operator)
    assert any(f"{guard}: TROUBLE low_battery" in x for x in lines), lines
    assert any(f"{guard}: replanning: low_battery" in x for x in lines), lines
    assert not any("relief" in x for x in lines)
