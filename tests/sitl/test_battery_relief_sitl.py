"""Issue 25's relief on real ArduCopter SITL (speed-up 5): the rack hall searched by a team whose
guard cannot last the search, one spare on the ground. Live: the guard's battery (a 1000 mAh
BATT_CAPACITY, about 0.8 %/s in hover) reaches the run's reserve mid-search, the spare flies to
a stand-off, and only then the guard leaves and lands; planned: `--endurance` shorter than the
search. Each run ends cleared with no re-plan, `fleet verify run.jsonl` accepts the swap, and the
gap between the relief's arrival and the guard's departure is printed."""

from __future__ import annotations

import json
import math
from pathlib import Path

from sitl_site import ORIGIN, SPEEDUP

from fleet.cli import main
from fleet.manager.journal import read_flown, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from missions.mission import End
from planner.floors.catalogue import rack_hall
from planner.floors.geodesy import GeoOrigin, LocalFrame
from planner.plan_file import read_plan

RUN_TIMEOUT_S = 240.0
SPARE_AT = (3.5, 3.0)  # the spare's pad, plan-local metres: beside the guard's post (1, 1)
# The run's reserve: 80 % (with 1000 mAh, about 25 s of hover after arming: the search has started,
# and 70 % are left for the relief and the guard's landing, far more than they take).
LOW_BATTERY_PCT = 80


def _rack_hall(tmp_path: Path) -> Path:
    path = tmp_path / "rack_hall.json"
    path.write_text(json.dumps({"units": "m", **rack_hall().to_json()}))
    return path


def _plan(tmp_path: Path, *options: str) -> Path:
    out = tmp_path / "out"
    args = ["plan", str(_rack_hall(tmp_path)), "-o", str(out), "--origin", ORIGIN, "--start", "1,1", *options]
    assert main(args) == 0
    return out


def _home(xy: tuple[float, float]) -> str:
    lat, lon, alt = (float(v) for v in ORIGIN.split(","))
    lon_deg, lat_deg = LocalFrame(GeoOrigin(lat, lon, alt)).to_geo(*xy)
    return f"{float(lat_deg):.7f},{float(lon_deg):.7f},{alt:g},0"


def _notes(records, what, drone=None):
    return [
        r
        for r in records
        if r["kind"] == "note" and r["note"].get("what") == what and (drone is None or r["note"]["drone"] == drone)
    ]


def _gap(records, relief: str, guard: str, arrived_t: float, post: tuple[float, float], away_m: float) -> str:
    """The guard's departure (its first position farther than `away_m` from `post`) after the
    relief's arrival, in wall seconds and on the guard's own clock."""
    guard_at = [(r["t"], r["event"]) for r in records if r["kind"] == "event" and r["event"]["type"] == "Position"]
    guard_at = [(t, e) for t, e in guard_at if e["drone"] == guard]
    before = [e for t, e in guard_at if t <= arrived_t]
    left_t, left = next((t, e) for t, e in guard_at if t > arrived_t and math.dist((e["x_m"], e["y_m"]), post) > away_m)
    clock = left["time_s"] - before[-1]["time_s"]
    return (
        f"{guard} left its post {left_t - arrived_t:.2f} s (wall) after {relief} stood by; "
        f"{clock:.2f} s on its own clock at speed-up {SPEEDUP:g}"
    )


def _check_swap(out: Path, relief: str, guard: str, capsys) -> str:
    assert main(["verify", str(out / "run.jsonl")]) == 0
    printed = capsys.readouterr().out
    assert f"swap {guard} -> {relief}" in printed and "make-before-break" in printed, printed
    (swap,) = read_flown(out / "run.jsonl").swaps
    assert swap.held and swap.nominal_gap_s >= 0
    return printed


def test_rack_hall_guard_low_on_battery_relieved_live_make_before_break(tmp_path, sitl, capsys):
    out = _plan(tmp_path)
    plan = read_plan(out / "plan.json")
    (guard,) = [d.id for d in plan.drones if len(d.waypoints) == 1]  # d2 holds (1, 1) to the end
    team = [d.id for d in plan.drones if d.id != guard]
    batt = tmp_path / "small-battery.parm"
    batt.write_text("BATT_CAPACITY 1000\n")
    fleets = [
        sitl(team, homes_dir=out / "missions"),
        sitl([guard], homes_dir=out / "missions", params=batt),
        sitl(["spare1"], home=_home(SPARE_AT)),
    ]
    targets = {t.drone: t for f in fleets[:2] for t in f.targets}
    lines: list[str] = []
    options = RunOptions(end=End.LAND, timeout_s=RUN_TIMEOUT_S, low_battery_pct=LOW_BATTERY_PCT)

    def show(line: str) -> None:
        lines.append(line)
        print(line)

    outcome = run_search(out, [targets[d.id] for d in plan.drones], options, show=show, spares=fleets[2].targets)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared, lines[-30:]
    records = read_journal(out / "run.jsonl")
    troubles = [r["note"] for r in records if r["kind"] == "note" and r["note"].get("type") == "Trouble"]
    assert not troubles and not _notes(records, "replanning"), lines
    (taking_off,) = _notes(records, "relief taking off", "spare1")
    (started,) = _notes(records, "relief started", "spare1")
    (relieved,) = _notes(records, "relieved", guard)
    assert _notes(records, "search started")[0]["t"] < taking_off["t"] < started["t"] <= relieved["t"]
    assert relieved["t"] < _notes(records, "search complete")[0]["t"]
    post = (plan.drone(guard).waypoints[0].x, plan.drone(guard).waypoints[0].y)
    printed = _check_swap(out, "spare1", guard, capsys)
    print(printed)
    print("live relief:", taking_off["note"]["detail"])
    print("live relief:", _gap(records, "spare1", guard, started["t"], post, plan.position_error_m))


def test_rack_hall_planned_reliefs_endurance_shorter_than_the_search(tmp_path, sitl, capsys):
    """`--endurance 40 --reserve 0` on the rack hall (a 43.8 s search): the explorer is relieved on
    its leg and the guard at its post, each spare taking off late from its spot by the pad."""
    out = _plan(tmp_path, "--endurance", "40", "--reserve", "0", "--spares-at", ",".join(map(str, SPARE_AT)))
    plan = read_plan(out / "plan.json")
    guard = next(r for r in plan.reliefs if r.kind.value == "guard")
    fleet = sitl([d.id for d in plan.drones], homes_dir=out / "missions")
    status = main(
        [
            "run",
            str(out),
            *(a for t in fleet.targets for a in ("--vehicle", f"{t.drone}={t.connection}")),
            "--end",
            "land",
            "--timeout",
            f"{RUN_TIMEOUT_S:g}",
        ]
    )
    printed = capsys.readouterr().out
    assert status == 0, printed
    records = read_journal(out / "run.jsonl")
    assert not _notes(records, "replanning"), printed
    assert main(["verify", str(out / "run.jsonl")]) == 0
    verified = capsys.readouterr().out
    assert verified.count("make-before-break") == len(plan.reliefs), verified
    print(verified)
    arrived = next(
        r["t"]
        for r in _notes(records, "reached", guard.relief)
        if r["note"]["detail"].startswith(f"waypoint {guard.approach_waypoint} ")
    )
    post = (
        plan.drone(guard.relieved).waypoints[guard.waypoint].x,
        plan.drone(guard.relieved).waypoints[guard.waypoint].y,
    )
    print("planned relief:", _gap(records, guard.relief, guard.relieved, arrived, post, plan.position_error_m))
