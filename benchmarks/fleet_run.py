"""Fleet manager figures.

1. Overhead of a live run: `fleet run` (the library call) against mock ArduCopters on loopback
   TCP at speedup K; the search's wall time (every drone at waypoint 0 to every drone at its
   last waypoint) divided by the plan's nominal makespan / K (missions written without waypoint
   holds, `--dwell 0`, which the nominal timing does not have). Wall times of the whole run
   (pre-flight, upload, take-off, staging, search, landing) are printed beside it.
   With `--sitl`, the same on real ArduCopter SITL (`fleet.sitl`: $ARDUPILOT_HOME or
   ../shared/sitl/ardupilot, speed-up `--sitl-speedup`, 5 by default) for 1 and 2 drones, next to
   the mock figure at the same speed-up: what real copter dynamics (acceleration, braking at
   each waypoint) and boot cost against the kinematic mock.
2. Manager CPU per vehicle at 10 Hz telemetry: N vehicles' real MAVLink bytes (10 Hz
   GLOBAL_POSITION_INT, 1 Hz HEARTBEAT, SYS_STATUS, MISSION_CURRENT) fed through the ground
   Link (decoders, Tracker, liveness), the telemetry Observer, the journal (a real file,
   flushed per event) and the coordinator, for N = 10, 50, 100. Sockets are left out: the
   figure is the manager's own work, in % of one core per vehicle.

    python benchmarks/fleet_run.py [--speedups 10,20,50] [--vehicles 10,50,100] [--seconds 10] [--sitl]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fleet.manager.bridge import Observer
from fleet.manager.coordinator import RunCoordinator
from fleet.manager.journal import FORMAT, Journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunConfig
from fleet.sitl import SitlFleet, find_ardupilot
from mavlink_io.client import GroundSession
from mavlink_io.codec import Codec, mavlink
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import Simulation, SimVehicle
from missions.build import build_missions
from missions.export import write_missions
from missions.mission import End
from missions.outdir import Outdir
from missions.upload import Target
from planner.floors.floorplan import floor_from_rings
from planner.floors.geodesy import GeoOrigin, LocalFrame
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint, write_plan
from planner.verifier.schedule import Timing, plan_tracks

ORIGIN = GeoOrigin(-35.363262, 149.165237, 584.0)


def ring_plan() -> Plan:
    """Two drones round a 40 m ring corridor; the guard holds until the explorer is round. The
    guard starts 1.5 m north of the explorer (real copters may not share a spot), from where it
    sees the same two legs."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 40), (0, 40)], [[(8, 8), (32, 8), (32, 32), (8, 32)]])
    d1 = DronePlan("d1", (Waypoint(4, 4), Waypoint(36, 4), Waypoint(36, 36)))
    d2 = DronePlan("d2", (Waypoint(4, 5.5, (WaitFor("d1", 2),)), Waypoint(20, 4)))
    return Plan(floor, (d1, d2), origin=ORIGIN, speed_m_s=5.0, altitude_m=3.0)


def corridor_plan() -> Plan:
    """One drone down an L corridor 8 m wide (two legs of the ring, without its block): from the
    far end of one leg to the corner and along the other, which it sees whole from there."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 8), (8, 8), (8, 40), (0, 40)])
    d1 = DronePlan("d1", (Waypoint(4, 36), Waypoint(4, 4), Waypoint(36, 4)))
    return Plan(floor, (d1,), origin=ORIGIN, speed_m_s=5.0, altitude_m=3.0)


def makespan_s(plan: Plan) -> float:
    return max(t.t_s[-1] for t in plan_tracks(plan, Timing("nominal")))


def overhead(
    speedup: float, workdir: Path, plan: Plan | None = None, *, sitl: Path | None = None
) -> tuple[float, float, float]:
    """(search wall s, makespan / speedup, whole run wall s) for one live run of `plan` (the
    ring plan by default) on mock copters, or with `sitl` (an ArduPilot folder) on SITL."""
    plan = plan or ring_plan()
    out = workdir / f"{'sitl' if sitl else 'mock'}-{len(plan.drones)}-k{speedup:g}"
    out.mkdir()
    write_plan(plan, Outdir(out).plan)
    write_missions(plan, out, origin=ORIGIN, dwell_s=0.0)  # the nominal timing has no waypoint holds
    with _copters(plan, out, speedup, sitl) as targets:
        started = time.perf_counter()
        outcome = run_search(out, targets, RunOptions(end=End.RTL, cell_m=0.5, timeout_s=300), show=lambda line: None)
        whole = time.perf_counter() - started
    if outcome.search_s is None or not outcome.verification.cleared:
        raise SystemExit(f"speedup {speedup:g}: the run did not clear ({outcome.phase.value})")
    return outcome.search_s, makespan_s(plan) / speedup, whole


@contextmanager
def _copters(plan: Plan, out: Path, speedup: float, sitl: Path | None) -> Iterator[list[Target]]:
    """One copter per drone, at home on its waypoint 0: mocks (SITL's warm-up), or SITL."""
    if sitl is not None:
        home = f"{ORIGIN.lat_deg},{ORIGIN.lon_deg},{ORIGIN.alt_m},0"
        drones = [d.id for d in plan.drones]
        with SitlFleet.launch(
            sitl, drones, Outdir(out).sitl, home=home, homes_dir=Outdir(out).missions, speedup=speedup
        ) as f:
            yield f.targets
        return
    frame = LocalFrame(ORIGIN)
    vehicles = []
    for i, d in enumerate(plan.drones):
        lon, lat = frame.to_geo(d.waypoints[0].x, d.waypoints[0].y)
        cfg = CopterConfig(sysid=i + 1, home_lat_deg=float(lat), home_lon_deg=float(lon), home_alt_msl_m=ORIGIN.alt_m)
        vehicles.append(SimVehicle(cfg, 0))
    with Simulation(vehicles, speedup=speedup) as sim:
        yield [Target(d.id, f"tcp:127.0.0.1:{r.tcp_address[1]}") for d, r in zip(plan.drones, sim.runners)]


def telemetry_cpu(n: int, seconds: float, workdir: Path) -> float:
    """% of one core per vehicle to follow `n` vehicles' 10 Hz telemetry."""
    drones = tuple(DronePlan(f"d{i + 1}", (Waypoint(5.0 + i, 5.0), Waypoint(5.0 + i, 95.0))) for i in range(n))
    floor = floor_from_rings([(0, 0), (n + 10, 0), (n + 10, 100), (0, 100)])
    plan = Plan(floor, drones, origin=ORIGIN, speed_m_s=5.0, altitude_m=3.0)
    mission_map = build_missions(plan, ORIGIN)[1]
    coord = RunCoordinator(
        mission_map, {d.id: [(w.x, w.y) for w in d.waypoints] for d in drones}, RunConfig(altitude_m=3.0)
    )
    frame = LocalFrame(ORIGIN)
    codecs = [Codec(i + 1, 1) for i in range(n)]
    ticks = []  # per 0.1 s: the bytes of every vehicle
    for k in range(int(seconds * 10)):
        t = k / 10
        frame_bytes = []
        for i, codec in enumerate(codecs):
            x, y = 5.0 + i + math.cos(t), 50.0 + 40 * math.sin(t / 10)
            lon, lat = frame.to_geo(x, y)
            msgs = [
                mavlink.MAVLink_global_position_int_message(
                    int(t * 1000), round(float(lat) * 1e7), round(float(lon) * 1e7), 587000, 3000, 100, 0, 0, 9000
                )
            ]
            if k % 10 == 0:
                msgs += [
                    mavlink.MAVLink_heartbeat_message(2, 3, 217, 3, 4, 3),
                    mavlink.MAVLink_sys_status_message(0, 0, 0, 200, 12000, 1500, 90, 0, 0, 0, 0, 0, 0),
                    mavlink.MAVLink_mission_current_message(4, 7),
                ]
            frame_bytes.append(b"".join(codec.encode(m) for m in msgs))
        ticks.append(frame_bytes)
    with GroundSession("udpin:127.0.0.1:0") as gcs, Journal(workdir / f"cpu{n}.jsonl") as journal:
        journal.write("run", 0.0, format=FORMAT)
        observer = gcs.link.add(Observer({i + 1: f"d{i + 1}" for i in range(n)}, frame))
        cpu0 = time.process_time()
        for k, frame_bytes in enumerate(ticks):
            now = k / 10
            for i, data in enumerate(frame_bytes):
                gcs.link.dispatch(data, ("127.0.0.1", 20000 + i), now)
            gcs.link.flush(now)
            for ev in observer.drain():
                journal.write("event", now, event=ev.to_json())
                coord.handle(ev, now)
            for cmd in coord.poll(now):
                journal.write("command", now, command=cmd.to_json())
            coord.notes()
        cpu = time.process_time() - cpu0
    return 100.0 * cpu / seconds / n


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speedups", default="10,20,50")
    p.add_argument("--vehicles", default="10,50,100")
    p.add_argument("--seconds", type=float, default=10.0, help="telemetry seconds per CPU figure")
    p.add_argument("--sitl", action="store_true", help="also fly 1 and 2 drones on ArduCopter SITL")
    p.add_argument("--sitl-speedup", type=float, default=5.0, metavar="K", help="SITL's speed-up (default 5)")
    args = p.parse_args()
    ardupilot = find_ardupilot() if args.sitl else None
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if ardupilot is not None:
            k = args.sitl_speedup
            print(f"mock against SITL ({ardupilot}), speed-up {k:g}, search wall s / (makespan / K):")
            head = ("copters", "drones", "search wall s", "makespan/K s", "ratio", "whole run s")
            print(" ".join(f"{h:>{w}}" for h, w in zip(head, (8, 7, 14, 13, 6, 12))))
            for plan in (corridor_plan(), ring_plan()):
                for name, where in (("mock", None), ("SITL", ardupilot)):
                    search, ideal, whole = overhead(k, work, plan, sitl=where)
                    n = len(plan.drones)
                    print(f"{name:>8} {n:7d} {search:14.2f} {ideal:13.2f} {search / ideal:6.2f} {whole:12.2f}")
        print(f"live run overhead (ring plan, 2 drones, nominal makespan {makespan_s(ring_plan()):.1f} s):")
        print(f"{'speedup':>8} {'search wall s':>14} {'makespan/K s':>13} {'ratio':>6} {'whole run s':>12}")
        for k in (float(s) for s in args.speedups.split(",")):
            search, ideal, whole = overhead(k, work)
            print(f"{k:8g} {search:14.2f} {ideal:13.2f} {search / ideal:6.2f} {whole:12.2f}")
        print("manager CPU following 10 Hz telemetry (Link + Tracker + Observer + journal + coordinator):")
        print(f"{'vehicles':>8} {'% core / vehicle':>17} {'% core total':>13}")
        for n in (int(s) for s in args.vehicles.split(",")):
            per = telemetry_cpu(n, args.seconds, work)
            print(f"{n:8d} {per:17.3f} {per * n:13.1f}")


if __name__ == "__main__":
    main()
