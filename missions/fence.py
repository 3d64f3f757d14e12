"""The building as a vehicle geofence: the floor's outline as an inclusion polygon, its holes and
pillars as exclusion polygons, in MAV_MISSION_TYPE_FENCE items.

ArduPilot (AC_PolyFence_loader / MissionItemProtocol_Fence) takes a polygon's vertex count in
param1 of each of its vertices as a uint8 (3 to 255) and reads items back in frame GLOBAL with
altitude 0, so a fence is compared on command, param1, latitude and longitude only. A polygon
over the vertex budget is simplified by dropping vertices: only those whose removal grows the
inclusion or shrinks an exclusion, so the simplified fence still holds all the free space, and
every planned leg is checked inside it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from shapely.geometry import LineString, Point, Polygon

from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem, MissionType
from missions.errors import MissionInputError
from planner.floors.geodesy import LocalFrame
from planner.plan_file import Plan

FILENAME = "fence.json"
FORMAT = "labyrinth-fence/1"
MAX_POLYGON_VERTICES = 255  # param1 is stored as a uint8; fewer than 3 is refused
MIN_POLYGON_VERTICES = 3
INCLUSION = MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION
EXCLUSION = MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION

XY = tuple[float, float]
LatLonE7 = tuple[int, int]


@dataclass(frozen=True)
class Fence:
    """An inclusion ring and exclusion rings, vertices as (lat_e7, lon_e7)."""

    inclusion: tuple[LatLonE7, ...]
    exclusions: tuple[tuple[LatLonE7, ...], ...] = ()

    def items(self) -> list[MissionItem]:
        """The fence as the mission protocol carries it (seq in order)."""
        out: list[MissionItem] = []
        for command, ring in [(INCLUSION, self.inclusion)] + [(EXCLUSION, r) for r in self.exclusions]:
            for lat, lon in ring:
                out.append(
                    MissionItem(
                        len(out),
                        MavFrame.GLOBAL,
                        command,
                        0,
                        0,
                        float(len(ring)),
                        0.0,
                        0.0,
                        0.0,
                        lat,
                        lon,
                        0.0,
                        MissionType.FENCE,
                    )
                )
        return out

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "inclusion": [list(v) for v in self.inclusion],
            "exclusions": [[list(v) for v in r] for r in self.exclusions],
        }


def _cross(p: XY, v: XY, n: XY) -> float:
    return (v[0] - p[0]) * (n[1] - v[1]) - (v[1] - p[1]) * (n[0] - v[0])


def _signed_area(ring: Sequence[XY]) -> float:
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, list(ring[1:]) + [ring[0]]))


def simplify_ring(ring: Sequence[XY], max_vertices: int, *, grow: bool) -> tuple[XY, ...]:
    """`ring` with at most `max_vertices` vertices, dropping the vertex that changes the area
    least each time, among those whose removal only grows (`grow`) or only shrinks the polygon
    and keeps it simple; MissionInputError when no such vertex is left."""
    pts = list(ring)
    ccw = _signed_area(pts) > 0
    while len(pts) > max_vertices:
        best: tuple[float, int] | None = None
        for i, v in enumerate(pts):
            p, n = pts[i - 1], pts[(i + 1) % len(pts)]
            turn = _cross(p, v, n) * (1 if ccw else -1)  # > 0: convex vertex, removing it shrinks
            if (turn > 1e-12 and grow) or (turn < -1e-12 and not grow):
                continue
            rest = pts[:i] + pts[i + 1 :]
            if len(rest) < MIN_POLYGON_VERTICES or not Polygon(rest).is_valid:
                continue
            if best is None or abs(turn) < best[0]:
                best = (abs(turn), i)
        if best is None:
            kind = "outline" if grow else "hole"
            raise MissionInputError(
                f"the {kind} of {len(ring)} vertices cannot be simplified to {max_vertices} without "
                f"{'cutting into' if grow else 'growing into'} the free space",
                field="fence",
            )
        del pts[best[1]]
    return tuple(pts)


def check_legs(inclusion: Sequence[XY], exclusions: Sequence[Sequence[XY]], plan: Plan) -> None:
    """MissionInputError naming the first planned leg the fence would cut."""
    inside = Polygon(inclusion).buffer(1e-6)
    holes = [Polygon(r).buffer(-1e-6) for r in exclusions]
    for d in plan.drones:
        pts = [(w.x, w.y) for w in d.waypoints]
        legs = [LineString([a, b]) for a, b in zip(pts, pts[1:]) if a != b] or [Point(pts[0])]
        for k, leg in enumerate(legs):
            if not inside.covers(leg) or any(leg.intersects(h) for h in holes):
                raise MissionInputError(
                    f"the fence would cut drone {d.id}'s leg {k} (from waypoint {k}): refusing to upload it",
                    field="fence",
                )


def build_fence(
    plan: Plan, frame: LocalFrame, *, max_vertices: int = MAX_POLYGON_VERTICES, max_items: int | None = None
) -> Fence:
    """The plan's floor as a fence within `max_vertices` per polygon and `max_items` in all
    (the outline gives way first); legs are checked inside the simplified fence."""
    env = plan.environment
    holes = [simplify_ring(h, max_vertices, grow=False) for h in env.holes]
    outline_budget = max_vertices
    if max_items is not None:
        outline_budget = min(max_vertices, max_items - sum(len(h) for h in holes))
        if outline_budget < MIN_POLYGON_VERTICES:
            raise MissionInputError(
                f"{len(holes)} holes leave no room for the outline in {max_items} fence items", field="fence"
            )
    outline = simplify_ring(env.outer, outline_budget, grow=True)
    check_legs(outline, holes, plan)

    def geo(ring: Sequence[XY]) -> tuple[LatLonE7, ...]:
        lons, lats = frame.to_geo([p[0] for p in ring], [p[1] for p in ring])
        return tuple((round(float(la) * 1e7), round(float(lo) * 1e7)) for la, lo in zip(lats, lons))

    return Fence(geo(outline), tuple(geo(h) for h in holes))


def fence_differences(sent: Sequence[MissionItem], back: Sequence[MissionItem]) -> list[str]:
    """How a read-back fence differs from the uploaded one (command, param1, lat, lon)."""
    if len(sent) != len(back):
        return [f"{len(back)} fence items read back, {len(sent)} uploaded"]
    key = lambda it: (int(it.command), float(it.param1), it.x, it.y)  # noqa: E731
    return [f"fence item {a.seq}: sent {key(a)}, read {key(b)}" for a, b in zip(sent, back) if key(a) != key(b)]


def write_fence(fence: Fence, path: Path) -> Path:
    path.write_text(json.dumps(fence.to_json()) + "\n")
    return path


def read_fence(path: Path) -> Fence:
    """The fence written by `write_fence`; MissionInputError names a bad file."""
    try:
        doc = json.loads(path.read_text())
        if doc.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT} file")
        ring = lambda r: tuple((int(a), int(b)) for a, b in r)  # noqa: E731
        return Fence(ring(doc["inclusion"]), tuple(ring(r) for r in doc["exclusions"]))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise MissionInputError(f"cannot read the fence: {exc}", source=str(path)) from None
