"""Searches flown on real ArduCopter SITL that wanders (wind, turbulence, GPS noise), judged on
the reported and on the true tracks.

    python benchmarks/sitl_wind.py [--floor FLOOR] [--errors M ...] [--runs team fault]
        [--speedup K] [--kill-after S] [--replan-time-limit S] [--params FILE] [-o OUTDIR]

Needs the SITL binary ($ARDUPILOT_HOME, or ../shared/sitl/ardupilot). FLOOR defaults to the
rack hall the SITL tests fly (`planner.floors.catalogue.rack_hall`), started from (1, 1). For
each M of --errors (default 0.3, the default robust plan, and 0, a point plan) and each run:
`team` flies the plan; `fault` kills the explorer's SITL (SIGKILL) --kill-after seconds of
wall time into the search (default 3) with a spare on the ground that may join (the re-plan
within `fleet run --replan-time-limit`, default 60 s as there). Every copter
loads --params (default sitl_configs/ardupilot/wind-gps-noise.parm: SIM_WIND_SPD 3,
SIM_WIND_TURB 1.5, SIM_GPS1_NOISE 0.3) after Labyrinth's own defaults.

Per run: whether `fleet run` ended cleared (its exit status and journal check), `fleet verify
run.jsonl --track reported` and `--track true`, and over the checked segment of the journal
(the last plan flown, from its start): the largest distance of a true position from the planned
route (the drone's waypoints as a polyline), the worst of the closest true approaches to each
waypoint (when the search was complete), and the largest distance between the true and the
reported position (the autopilot's estimate error, at each true sample, the reported track
interpolated).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from shapely.geometry import LineString, Point

from fleet.manager.journal import TrackKind, flown_tracks, read_journal
from fleet.sitl import WIND_GPS_NOISE, SitlFleet, find_ardupilot
from missions.outdir import Outdir
from planner.floors.catalogue import rack_hall
from planner.plan_file import read_plan
from planner.verifier.tracks import Track

ORIGIN = "45.1885,5.7245,200"
SPARE_HOME = "45.1885225,5.7245127,200,0"  # 2.5 m north and 1 m east of the origin, as the SITL tests
START = "1,1"


@dataclass(frozen=True)
class Deviation:
    """How far the truth strayed, in metres, over a journal's checked segment."""

    from_route_m: float  # largest distance of a true position from the drone's planned route
    from_waypoint_m: float | None  # worst over the waypoints of the true track's closest approach (None: not all flown)
    true_vs_reported_m: float  # largest distance between the true and the reported position


def planned_routes(records: Sequence[dict], outdir: Path, plan_index: int) -> dict[str, list[tuple[float, float]]]:
    """Each drone's waypoints in the plan of the checked segment (1: plan.json, N: replan N)."""
    if plan_index == 1:
        return {d.id: [(w.x, w.y) for w in d.waypoints] for d in read_plan(Outdir(outdir).plan).drones}
    replanned = [r["event"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Replanned"]
    last = [e for e in replanned if e["index"] == plan_index][-1]
    return {d: [(float(x), float(y)) for x, y in pts] for d, pts in last["waypoints"].items()}


def _at(track: Track, t_s: float) -> tuple[float, float]:
    xs, ys = zip(*track.xy)
    return float(np.interp(t_s, track.t_s, xs)), float(np.interp(t_s, track.t_s, ys))


def deviation(records: Sequence[dict], outdir: Path) -> Deviation:
    """The figures of `Deviation` for the journal `records` of the run in `outdir`."""
    true = flown_tracks(records, track=TrackKind.TRUE)
    reported = {t.drone: t for t in flown_tracks(records).tracks.tracks}
    routes = planned_routes(records, outdir, true.plan_index)
    from_route = from_waypoint = estimate = 0.0
    for track in true.tracks.tracks:
        waypoints = routes[track.drone]
        route = LineString(waypoints) if len(waypoints) > 1 else Point(waypoints[0])
        from_route = max(from_route, max(route.distance(Point(p)) for p in track.xy))
        flown = LineString(track.xy) if len(track.xy) > 1 else Point(track.xy[0])
        from_waypoint = max(from_waypoint, max(flown.distance(Point(w)) for w in waypoints))
        if track.drone in reported:
            r = reported[track.drone]
            estimate = max(estimate, max(math.dist(p, _at(r, t)) for t, p in zip(track.t_s, track.xy)))
    flown_all = true.search_complete_s is not None
    return Deviation(round(from_route, 2), round(from_waypoint, 2) if flown_all else None, round(estimate, 2))


def _fleet(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fleet.cli", *args], capture_output=True, text=True)


def _verdict(done: subprocess.CompletedProcess) -> str:
    said = [line for line in done.stdout.splitlines() if "VERIFIED" in line]
    return f"exit {done.returncode}: " + (said[0] if said else (done.stdout + done.stderr).strip().splitlines()[-1])


def fly(
    ardupilot: Path,
    floor: Path,
    m: float,
    run: str,
    out: Path,
    *,
    speedup: float,
    kill_after_s: float,
    replan_s: float,
    params: Path,
) -> dict:
    """Plans `floor` at position error `m`, flies it on SITL (`run`: team or fault) and judges it."""
    shutil.rmtree(out, ignore_errors=True)  # a journal left there would be resumed
    planned = _fleet(
        "plan", str(floor), "-o", str(out), "--origin", ORIGIN, "--start", START, "--position-error", f"{m:g}"
    )
    if planned.returncode != 0:
        return {"run": run, "m": m, "plan": (planned.stdout + planned.stderr).strip().splitlines()[-1:]}
    plan = read_plan(Outdir(out).plan)
    drones = [d.id for d in plan.drones]
    team = SitlFleet.launch(
        ardupilot,
        drones,
        Outdir(out).sitl,
        home=ORIGIN + ",0",
        homes_dir=Outdir(out).missions,
        speedup=speedup,
        params=params,
    )
    fleets = [team]
    try:
        args = ["run", str(out), "--end", "land", "--timeout", "400", "--replan-time-limit", f"{replan_s:g}"]
        args += [a for t in team.targets for a in ("--vehicle", f"{t.drone}={t.connection}")]
        killed = ""
        if run == "fault":
            spare = SitlFleet.launch(
                ardupilot, ["spare1"], out / "sitl-spare", home=SPARE_HOME, speedup=speedup, params=params
            )
            fleets.append(spare)
            args += ["--spare", f"spare1={spare.targets[0].connection}"]
            killed = max(plan.drones, key=lambda d: d.path_length_m).id
        started = time.time()
        proc = subprocess.Popen(
            [sys.executable, "-m", "fleet.cli", *args],
            stdout=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            text=True,
        )
        lines: list[str] = []
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line.rstrip())
            if killed and "search started" in line and len([x for x in lines if "search started" in x]) == 1:
                threading.Timer(kill_after_s, team.kill, (killed,)).start()
        status = proc.wait()
        wall_s = time.time() - started
    finally:
        for f in fleets:
            f.stop()
    (out / "run.log").write_text("\n".join(lines) + "\n")
    journal = Outdir(out).journal
    result = {
        "run": run,
        "m": m,
        "drones": len(drones),
        "killed": killed or None,
        "run_exit": status,
        "run_says": next((x.strip() for x in lines if "journal check:" in x), lines[-1:] and lines[-1]),
        "wall_s": round(wall_s, 1),
    }
    if journal.exists():
        records = read_journal(journal)
        result["replans"] = sum(r["kind"] == "event" and r["event"]["type"] == "Replanned" for r in records)
        result["true_samples"] = sum(r["kind"] == "event" and r["event"]["type"] == "TruePosition" for r in records)
        for track in ("reported", "true"):
            result[f"verify_{track}"] = _verdict(_fleet("verify", str(journal), "--track", track))
        try:
            result["deviation"] = deviation(records, out).__dict__
        except Exception as exc:  # a journal without true positions: say so, do not stop the other runs
            result["deviation"] = str(exc)
    return result


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--floor", type=Path)
    p.add_argument("--errors", type=float, nargs="+", default=[0.3, 0.0])
    p.add_argument("--runs", nargs="+", choices=["team", "fault"], default=["team", "fault"])
    p.add_argument("--speedup", type=float, default=5.0)
    p.add_argument("--kill-after", type=float, default=3.0)
    p.add_argument("--replan-time-limit", type=float, default=60.0)
    p.add_argument("--params", type=Path, default=WIND_GPS_NOISE)
    p.add_argument("-o", "--out", type=Path, default=Path("sitl-wind"))
    args = p.parse_args(argv)
    ardupilot = find_ardupilot()
    args.out.mkdir(parents=True, exist_ok=True)
    floor = args.floor
    if floor is None:
        floor = args.out / "rack_hall.json"
        floor.write_text(json.dumps({"units": "m", **rack_hall().to_json()}))
    results = []
    for run in args.runs:
        for m in args.errors:
            out = args.out / f"{run}-m{m:g}"
            r = fly(
                ardupilot,
                floor,
                m,
                run,
                out,
                speedup=args.speedup,
                kill_after_s=args.kill_after,
                replan_s=args.replan_time_limit,
                params=args.params,
            )
            print(json.dumps(r), flush=True)
            results.append(r)
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
