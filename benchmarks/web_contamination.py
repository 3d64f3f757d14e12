"""The web view's live cost: the contamination followed at 10 Hz for 4 drones, in % of one core.

Four drones fly the bundled warehouse (fleet demo's floor) at 1 m/s, all of them moving all
the time: each goes round the demo plan's explorer route (there and back), a quarter of a lap
apart. Each reports its position at 10 Hz, at its own instants (the drones' reports are not in
step), rounded to the centimetre and journaled only when it changed, as the bridge does. The
journal is read as the web view reads it, once every 0.1 s of flight, and the CPU time spent
(time.process_time) is divided by the flight time. Three figures:

1. the contamination alone (`LiveContamination`: feed the new records, follow);
2. the same and its regions as polygons (what /api/state carries), whenever they changed;
3. the whole refresh of the web server (`RunView`: the journal file read, the coordinator
   replayed, the contamination, the frames) and the state document encoded as JSON.

    python benchmarks/web_contamination.py [--seconds 60] [--drones 4] [--hz 10]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from fleet.demo import DEFAULT_FLOOR, DEMO_ORIGIN
from fleet.manager.journal import FORMAT
from fleet.web.contamination import LiveContamination
from fleet.web.regions import mask_polygons, polygon_json
from fleet.web.view import RunView
from missions.export import write_missions
from missions.outdir import PLAN_FILE, Outdir
from planner.floors.floorplan import load_floor
from planner.plan_file import DronePlan, Plan, Waypoint, write_plan
from planner.planning import PlanOptions, make_plan

SPEED_M_S = 1.0
T0 = 1_000_000.0  # journal time of the search's start


def loop_route() -> np.ndarray:
    """The demo plan's longest route, there and back: a closed path through the warehouse."""
    plan = make_plan(load_floor(DEFAULT_FLOOR), PlanOptions(drones=None, origin=DEMO_ORIGIN)).plan
    longest = max(plan.drones, key=lambda d: d.path_length_m)
    pts = np.array([(w.x, w.y) for w in longest.waypoints])
    return np.concatenate([pts, pts[-2::-1]])


def along(route: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points at arc lengths `s` (wrapped round the closed route)."""
    seg = np.linalg.norm(np.diff(route, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.mod(s, cum[-1])
    return np.column_stack([np.interp(s, cum, route[:, 0]), np.interp(s, cum, route[:, 1])])


def journal(route: np.ndarray, drones: int, seconds: float, hz: float, plan: Plan) -> list[dict]:
    """The records of such a flight, in time order (header, search started, positions)."""
    ids = [d.id for d in plan.drones]
    env = plan.environment.to_json()
    records: list[dict] = [
        dict(
            t=T0 - 1.0,
            kind="run",
            format=FORMAT,
            plan=PLAN_FILE,
            environment=env,
            sensor_range_m=None,
            origin=DEMO_ORIGIN.to_json(),
            altitude_m=1.5,
            vehicles={d: {"connection": "-", "sysid": i + 1} for i, d in enumerate(ids)},
            spares={},
            config={"end": "land", "accept_radius_m": 0.2},
        )
    ]
    lap_m = float(np.sum(np.linalg.norm(np.diff(route, axis=0), axis=1)))
    events = []
    for i, drone in enumerate(ids):
        t = np.arange(0.0, seconds, 1.0 / hz) + i / (hz * drones)  # each drone's own report instants
        xy = np.round(along(route, SPEED_M_S * t + i * lap_m / drones), 2)
        last = None
        for ts, (x, y) in zip(t, xy):
            if last != (x, y):  # the bridge journals a position only when it changed
                events.append((T0 + ts, drone, float(x), float(y)))
                last = (x, y)
    events.sort()
    for d in ids:
        x, y = along(route, np.array([ids.index(d) * lap_m / drones]))[0]
        records.append(dict(t=T0 - 0.5, kind="event", event=dict(type="Position", drone=d, x_m=x, y_m=y, alt_m=1.5)))
    records.append(dict(t=T0, kind="note", note=dict(type="Note", what="search started", drone=None, detail="")))
    records += [
        dict(t=t, kind="event", event=dict(type="Position", drone=d, x_m=x, y_m=y, alt_m=1.5)) for t, d, x, y in events
    ]
    return records


def ticks(records: list[dict], hz: float):
    """The records in batches, one per refresh (every 1/hz s of journal time)."""
    k, now = 0, T0
    end = records[-1]["t"]
    while now <= end:
        now += 1.0 / hz
        start = k
        while k < len(records) and records[k]["t"] <= now:
            k += 1
        yield records[start:k]


def cost(records: list[dict], hz: float, *, polygons: bool) -> tuple[float, int, LiveContamination]:
    """CPU seconds to follow `records` refresh by refresh; the refreshes; the follower."""
    live = LiveContamination(records[0])
    cpu = time.process_time()
    n, version = 0, None
    for batch in ticks(records[1:], hz):
        for rec in batch:
            live.feed(rec)
        live.update()
        state = live.state()
        if polygons and state.version != version:
            version = state.version
            [polygon_json(p) for p in mask_polygons(live.space.raster, state.mask)]
        n += 1
    return time.process_time() - cpu, n, live


def server_cost(records: list[dict], hz: float, outdir: Path) -> tuple[float, int]:
    """CPU seconds of the web server's refreshes (journal appended as it would be written)."""
    view = RunView(outdir, frame_s=0.5)
    path = Outdir(outdir).journal
    n = 0
    cpu = time.process_time()
    with path.open("w") as f:
        for batch in ticks(records, hz):
            for rec in batch:
                f.write(json.dumps(rec) + "\n")
            f.flush()
            view.refresh()
            json.dumps(view.state(), separators=(",", ":"))
            n += 1
    return time.process_time() - cpu, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="flight time (default 60)")
    ap.add_argument("--drones", type=int, default=4)
    ap.add_argument("--hz", type=float, default=10.0, help="position reports and refreshes a second (default 10)")
    args = ap.parse_args()
    route = loop_route()
    ids = [f"d{i + 1}" for i in range(args.drones)]
    floor = load_floor(DEFAULT_FLOOR)
    waypoints = tuple(Waypoint(float(x), float(y)) for x, y in route)
    plan = Plan(floor, tuple(DronePlan(d, waypoints) for d in ids), origin=DEMO_ORIGIN, speed_m_s=SPEED_M_S)
    records = journal(route, args.drones, args.seconds, args.hz, plan)
    positions = sum(r["kind"] == "event" for r in records)
    space = LiveContamination(records[0]).space
    print(
        f"{DEFAULT_FLOOR.name}: {space.polygon.area:.0f} m2, {space.raster.n} cells of {space.raster.cell_m} m; "
        f"{args.drones} drones all moving at {SPEED_M_S:g} m/s, {args.hz:g} Hz reports ({positions} journaled) "
        f"over {args.seconds:g} s, followed {args.hz:g} times a second"
    )
    for name, polygons in (("contamination alone", False), ("and its regions as polygons", True)):
        cpu, n, live = cost(records, args.hz, polygons=polygons)
        print(f"  {name:<42} {100 * cpu / args.seconds:5.1f} % of one core ({1000 * cpu / n:.2f} ms a refresh)")
    end = live.state()
    print(
        f"  (at the end {end.area_m2:.0f} m2 may hide the intruder, cleared {end.cleared}: the sweep works throughout)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        write_plan(plan, Outdir(out).plan)
        write_missions(plan, out)
        cpu, n = server_cost(records, args.hz, out)
    print(
        f"  {'the web server refresh and its JSON state':<42} {100 * cpu / args.seconds:5.1f} % of one core "
        f"({1000 * cpu / n:.2f} ms a refresh)"
    )
    print("target: the live contamination at 10 Hz for 4 drones takes at most 20 % of one core")


if __name__ == "__main__":
    main()
