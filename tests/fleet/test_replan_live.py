"""Re-planning live, end to end over loopback TCP against mock ArduCopters running faster than
real time: a drone killed mid-search, the team deliberates (journaled), uploads a fresh plan of
the floor and finishes; with a spare joining when the team is too small; and without one the
run halts and names what may be contaminated."""

from __future__ import annotations

import threading
import time

import pytest
from fleet_helpers import CELL_M, ORIGIN, abort_when_halted, ring_plan, sim_vehicles, targets, write_outdir

from fleet.cli import main
from fleet.manager.events import TroubleKind
from fleet.manager.journal import flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.verifier import verify_tracks

SPEEDUP = 20.0
# --end rtl flies home straight through the ring's block: the building's fence would brake it
# (test_live_run.py::test_rtl_through_the_block_breaches_the_fence), so these fly without it
OPTIONS = RunOptions(end=End.RTL, cell_m=CELL_M, timeout_s=90.0, heartbeat_timeout_s=10.0, fence=False)


def three_drone_ring() -> Plan:
    """ring_plan's two drones and a third (d3) that flies up the left leg."""
    two = ring_plan()
    d3 = DronePlan("d3", (Waypoint(4, 12), Waypoint(4, 36)))
    return Plan(two.environment, (*two.drones, d3), origin=ORIGIN, speed_m_s=5.0, altitude_m=3.0)


def _kill_on(sim, index, line_start, how="lost"):
    """A `show` that, on the first line containing `line_start`, stops vehicle `index` (lost)
    or power-cycles it (rebooted: back on the ground, disarmed, still talking)."""

    def show(line):
        show.lines.append(line)
        if line_start in line and not show.killed:
            show.killed = True
            if how == "lost":
                sim.runners[index].stop()
            else:
                sim.runners[index].inject(lambda copter, now: copter.reboot(now))

    show.lines, show.killed = [], False
    return show


def _deliberation(records):
    return [r["message"] for r in records if r["kind"] == "deliberation"]


@pytest.mark.parametrize("how", ["lost", "rebooted"])
def test_drone_killed_the_others_replan_and_the_journal_verifies(tmp_path, how):
    out = tmp_path / "out"
    write_outdir(out, three_drone_ring())
    with Simulation(sim_vehicles(3), speedup=SPEEDUP) as sim:
        show = _kill_on(sim, 0, "d1: reached: waypoint 1", how)
        outcome = run_search(out, targets(sim, ("d1", "d2", "d3")), OPTIONS, show=show)
    assert outcome.phase is RunPhase.DONE, show.lines
    assert any(f"d1: TROUBLE {how}" in line for line in show.lines)
    assert outcome.verification.cleared
    records = read_journal(out / "run.jsonl")
    replanned = [r["event"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Replanned"]
    assert len(replanned) == 1 and replanned[0]["plan_file"] == "replan-2/plan.json"
    team = {d["id"] for d in replanned[0]["mission_map"]["drones"]}
    assert "d1" not in team and team <= {"d2", "d3"}
    # every vehicle held where it was while the team deliberated: BRAKE, which keeps its altitude
    # (LOITER, a pilot mode, would have brought it down with no RC)
    since = next(i for i, r in enumerate(records) if r["kind"] == "note" and r["note"].get("what") == "replanning")
    until = next(i for i, r in enumerate(records) if r["kind"] == "event" and r["event"]["type"] == "Replanned")
    held = [r["event"] for r in records[since:until] if r["kind"] == "event" and r["event"].get("drone") in team]
    assert {e["mode"] for e in held if e["type"] == "Status"} <= {"AUTO", "BRAKE"}
    last = {
        e["drone"]: e for e in (r["event"] for r in records[:until] if r["kind"] == "event") if e["type"] == "Position"
    }
    assert all(last[d]["alt_m"] > 2.5 for d in team)  # plan altitude 3 m
    assert (out / "replan-2" / "plan.json").exists() and (out / "replan-2" / "missions" / "mission_map.json").exists()
    messages = _deliberation(records)
    assert {m["type"] for m in messages} >= {"RoleQuery", "RoleReply", "AssistanceRequest", "Offer", "Accept"}
    assert all({"from", "to", "t_s", "content"} <= set(m) for m in messages)
    assert "d1" not in {m["from"] for m in messages} | {m["to"] for m in messages}
    # what is checked: the second plan's segment, by its team, and it clears on its own
    flown = flown_tracks(records)
    assert flown.plan_index == 2 and {t.drone for t in flown.tracks.tracks} == team
    assert verify_tracks(flown.tracks.environment, flown.tracks.tracks, cell_m=CELL_M).cleared
    assert main(["verify", str(out / "run.jsonl"), "--cell", str(CELL_M)]) == 0


def _kill_when_journaled(sim, index, journal, drone, waypoint):
    """A thread that stops vehicle `index` once the journal has `drone` at `waypoint`."""
    needle = f'"what": "reached", "drone": "{drone}", "detail": "waypoint {waypoint} '

    def watch():
        for _ in range(3000):  # 60 s at most
            if journal.exists() and needle in journal.read_text():
                sim.runners[index].stop()
                return
            time.sleep(0.02)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_spare_joins_when_the_team_is_too_small(tmp_path, capsys):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    with Simulation(sim_vehicles(3), speedup=SPEEDUP) as sim:
        t = targets(sim, ("d1", "d2", "spare"))
        watcher = _kill_when_journaled(sim, 0, out / "run.jsonl", "d1", 1)
        args = ["run", str(out), "--cell", str(CELL_M), "--timeout", "90", "--spare", t[2].connection]
        status = main(args + [f"--vehicle={x.drone}={x.connection}" for x in t[:2]])
        watcher.join(1.0)
    printed = capsys.readouterr().out
    assert status == 0, printed
    assert "spare1: landed" in printed and "journal check: CLEARED" in printed
    records = read_journal(out / "run.jsonl")
    assert records[0]["spares"]["spare1"]["connection"] == t[2].connection
    replan = next(r for r in records if r["kind"] == "info" and r["what"] == "replan")
    assert replan["joined"] == ["spare1"] and set(replan["team"]) == {"d2", "spare1"}
    # the lone d2 found no teammate; the spare joined and offered
    offers = [m for m in _deliberation(records) if m["type"] == "Offer"]
    assert [m["from"] for m in offers] == ["spare1"]
    assert {t.drone for t in flown_tracks(records).tracks.tracks} == {"d2", "spare1"}


def test_no_spare_and_too_few_drones_halts_and_reports_contamination(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:
        outcome = abort_when_halted(out, sim, OPTIONS, _kill_on(sim, 0, "d1: reached: waypoint 1"))
    assert outcome.halt is not None and outcome.halt.kind is TroubleKind.LOST and outcome.phase is RunPhase.ABORTED
    records = read_journal(out / "run.jsonl")
    failed = next(r["event"] for r in records if r["kind"] == "event" and r["event"]["type"] == "ReplanFailed")
    assert failed["reason"].startswith("no plan for the drones left and the spares: d2 has no teammate")
    assert not _deliberation(records)  # alone, d2 has nobody to ask
    report = next(r for r in records if r["kind"] == "info" and r["what"] == "contamination")
    assert "may hold the intruder" in report["lines"][0]
    assert not outcome.verification.cleared


@pytest.mark.parametrize("crash_on", ["d1: replanning", "replanned: plan 2"])
def test_manager_restarted_during_or_after_a_replan_resumes_it(tmp_path, crash_on):
    """Crashed while the team re-plans (the restarted manager re-plans from the journal), or
    right after the new plan was uploaded (it flies the new plan)."""

    class Crash(Exception):
        pass

    out = tmp_path / "out"
    write_outdir(out, three_drone_ring())
    with Simulation(sim_vehicles(3), speedup=SPEEDUP) as sim:
        kill = _kill_on(sim, 0, "d1: reached: waypoint 1")

        def show(line):
            kill(line)
            if crash_on in line:
                raise Crash

        t = targets(sim, ("d1", "d2", "d3"))
        try:
            run_search(out, t, OPTIONS, show=show)
        except Crash:
            pass
        lines = []
        outcome = run_search(out, t, OPTIONS, show=lines.append)  # d1's link no longer opens
    assert outcome.resumed and outcome.phase is RunPhase.DONE, lines
    assert outcome.verification.cleared
    records = read_journal(out / "run.jsonl")
    assert len([r for r in records if r["kind"] == "run"]) == 1
    assert len([r for r in records if r["kind"] == "event" and r["event"]["type"] == "Replanned"]) == 1
    assert flown_tracks(records).plan_index == 2


@pytest.mark.parametrize(
    "spare, message",
    [
        ("d2=tcp:127.0.0.1:9", "spare 'd2': that name is already a drone"),
        ("tcp:127.0.0.1:7", "a spare needs a link of its own"),
        ("bad name=tcp:127.0.0.1:9", "give [NAME=]CONNECTION"),
    ],
)
def test_cli_refuses_bad_spares_before_connecting(tmp_path, capsys, spare, message):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    args = ["run", str(out), "--vehicle", "d1=tcp:127.0.0.1:7", "--vehicle", "d2=tcp:127.0.0.1:8", "--spare", spare]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not (out / "run.jsonl").exists()
