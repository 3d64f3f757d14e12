"""Floors built with shapely and plans built as Plan objects, for the verifier's tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import shapely
from hypothesis import strategies as st
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from planner.floors.floorplan import Floor, floor_from_rings
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint, write_plan

CELL_M = 0.1  # coarse enough to keep the suite fast, fine for these floors


def floor(poly: Polygon) -> Floor:
    return floor_from_rings(poly.exterior.coords[:-1], [r.coords[:-1] for r in poly.interiors], name="test")


def convex_room() -> Floor:
    return floor(box(0, 0, 6, 4))


def l_corridor() -> Floor:
    """Legs 1.5 m wide and 10 m long along x and along y, meeting at the origin."""
    return floor(unary_union([box(0, 0, 10, 1.5), box(0, 0, 1.5, 10)]))


def pillar_room() -> Floor:
    """An 8 m square room with a 2 m square pillar in the middle."""
    return floor(Polygon(box(0, 0, 8, 8).exterior.coords, [box(3, 3, 5, 5).exterior.coords]))


def ring_corridor() -> Floor:
    """A 2 m wide corridor around a 6 m square block: any corner sees its two legs."""
    return floor(Polygon(box(0, 0, 10, 10).exterior.coords, [box(2, 2, 8, 8).exterior.coords]))


def three_room_corridor() -> Floor:
    """A 14 m corridor (y 0..1.5) with three 3 x 3 m rooms above it behind a 0.4 m wall,
    each entered through a 0.8 m door at its middle (x = 2.5, 7 and 11.5): a room's corners
    by the wall are hidden from the corridor, so clearing a room means entering it."""
    parts = [box(0, 0, 14, 1.5)]
    for x in (2.5, 7.0, 11.5):
        parts += [box(x - 1.5, 1.9, x + 1.5, 4.9), box(x - 0.4, 1.4, x + 0.4, 2.0)]
    return floor(unary_union(parts))


def room_tour(*rooms_x: float) -> list[tuple[float, float]]:
    """From the corridor's west end into each room of three_room_corridor in turn, to a
    point beside its door, from where the room is seen but no sight line passes the door."""
    tour = [(0.75, 0.75)]
    for x in rooms_x:
        tour += [(x, 0.75), (x, 2.2), (x + 1.1, 2.2), (x, 2.2), (x, 0.75)]
    return tour[:-2]


def thin_wall_rooms(thickness_m: float = 0.1) -> Floor:
    """Two 10 x 5 m rooms split by a thin wall from x = 0 to 9; the only passage is at x > 9."""
    y0, y1 = 5 - thickness_m / 2, 5 + thickness_m / 2
    return floor(Polygon([(0, 0), (10, 0), (10, 10), (0, 10), (0, y1), (9, y1), (9, y0), (0, y0)]))


def plan(environment: Floor, *drones, sensor_range_m=None, speed_m_s=1.0) -> Plan:
    """Drones as lists of (x, y) or (x, y, [(drone, waypoint), ...]); ids d1, d2, ..."""
    return Plan(
        environment=environment,
        drones=tuple(
            DronePlan(
                f"d{i + 1}",
                tuple(
                    Waypoint(w[0], w[1], tuple(WaitFor(d, k) for d, k in (w[2] if len(w) > 2 else ())))
                    for w in waypoints
                ),
            )
            for i, waypoints in enumerate(drones)
        ),
        sensor_range_m=sensor_range_m,
        speed_m_s=speed_m_s,
    )


def write(tmp_path: Path, p: Plan, name: str = "plan.json") -> str:
    path = tmp_path / name
    write_plan(p, path)
    return str(path)


def write_floor(tmp_path: Path, f: Floor, name: str = "floor.json") -> str:
    path = tmp_path / name
    path.write_text(json.dumps({"units": "m", **f.to_json()}))
    return str(path)


# Plans used by several test modules.
def ring_two_drones(guard_waits_for: int) -> Plan:
    """d1 sweeps (1,1) -> (9,1) -> (9,9); d2 guards the left leg from (1,1), dawdles in the
    corner square for about 6.8 m, then leaves along the bottom leg. Waiting for d1's
    waypoint 2 is right; waiting for waypoint 1 is too early, which only a slow enough d1
    exposes (nominally d1 clears the top leg about 0.7 s before the left leg is exposed)."""
    return plan(
        ring_corridor(),
        [(1, 1), (9, 1), (9, 9)],
        [(1, 1, [("d1", guard_waits_for)]), (1.8, 1.8), (0.2, 0.2), (1.8, 1.8), (1, 1), (5, 1)],
    )


def every_wall(walls, qx, qy, dx, dy, tried=None, wall_angles=None):
    """The verifier's `_nearest_hit` by brute force: each ray against every wall (the first wall on a tie);
    the walls `tried` first by the verifier and the angles it knows are ignored."""
    ax, ay = walls.a[:, 0], walls.a[:, 1]
    ex, ey = walls.b[:, 0] - ax, walls.b[:, 1] - ay
    wx, wy = ax - qx, ay - qy
    denom = dx[:, None] * ey - dy[:, None] * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / denom
        u = (wx * dy[:, None] - wy * dx[:, None]) / denom
    return np.where((denom != 0) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf).argmin(axis=1)


# Near-valid floors from the floor fuzzer's grid (vertices that coincide, line up).
grid_rings = st.lists(st.tuples(st.integers(0, 12), st.integers(0, 10)), min_size=3, max_size=9)


def grid_floor(ring, min_area_m2: float) -> Polygon | None:
    """The largest valid part of the ring's polygon, counter-clockwise, if above min_area_m2
    and thicker than 0.1 m; else None."""
    polygon = shapely.make_valid(Polygon(ring))
    parts = [g for g in shapely.get_parts(polygon) if g.geom_type == "Polygon" and g.area > min_area_m2]
    if not parts:
        return None
    polygon = shapely.geometry.polygon.orient(max(parts, key=lambda g: g.area).simplify(0), 1.0)
    if not polygon.is_valid or polygon.buffer(-0.05).is_empty:
        return None
    return polygon
