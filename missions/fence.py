"""The building as a vehicle geofence: the floor's outline as an inclusion polygon, its holes and
pillars as exclusion polygons, in MAV_MISSION_TYPE_FENCE items.

ArduPilot (AC_PolyFence_loader / MissionItemProtocol_Fence) takes a polygon's vertex count in
param1 of each of its vertices as a uint8 (3 to 255; a count that disagrees is MAV_MISSION_ERROR),
70 items in all on ArduCopter 4.8 SITL (more is NO_SPACE), and reads items back in frame GLOBAL
with altitude 0, so a fence is compared on command, param1, latitude and longitude only. A
polygon over its budget is simplified one step at a time, the smallest change of area first:
the outline only grows (a concave vertex dropped, or two convex ones replaced by the point where
their outer edges meet) and a hole only shrinks (a convex vertex dropped), so the fence still
holds all the free space; every planned leg is checked inside the fence as the vehicle holds it
(1e-7 degrees).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from shapely.geometry import LineString, Point, Polygon

from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem, MissionType
from missions.errors import MissionInputError
from missions.mission import Firmware
from planner.floors.geodesy import LocalFrame
from planner.plan_file import Plan

FILENAME = "fence.json"
FORMAT = "labyrinth-fence/1"
MAX_POLYGON_VERTICES = 255  # param1 is stored as a uint8; fewer than 3 is refused
# fence items a vehicle takes: ArduCopter 4.8 SITL said "Only 70 items are supported" (its fence
# storage, 8 bytes an item); PX4 v1.12 SIH took 60 and answered 64 with NO_SPACE
MAX_FENCE_ITEMS = {Firmware.ARDUPILOT: 70, Firmware.PX4: 60}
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
    dropped: int = 0  # holes left out: the vehicle holds no more items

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
            "dropped": self.dropped,
        }


def _cross(p: XY, v: XY, n: XY) -> float:
    return (v[0] - p[0]) * (n[1] - v[1]) - (v[1] - p[1]) * (n[0] - v[0])


def _signed_area(ring: Sequence[XY]) -> float:
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, list(ring[1:]) + [ring[0]]))


def _candidates(pts: list[XY], grow: bool) -> list[tuple[float, list[XY]]]:
    """The rings one step simpler, each with the area it changes: a vertex dropped where that
    only grows (`grow`) or only shrinks the polygon; growing, also two convex vertices replaced
    by the point where their outer edges meet."""
    n = len(pts)
    sign = 1.0 if _signed_area(pts) > 0 else -1.0
    out = []
    for i in range(n):
        a, b, c, d = pts[i - 1], pts[i], pts[(i + 1) % n], pts[(i + 2) % n]
        turn = sign * _cross(a, b, c)  # > 0: b is convex, dropping it shrinks the polygon
        if (turn < 0) == grow and n > MIN_POLYGON_VERTICES:
            out.append((abs(turn) / 2, pts[:i] + pts[i + 1 :]))
        if grow and n > MIN_POLYGON_VERTICES and turn > 0 and sign * _cross(b, c, d) > 0:
            r, q = (b[0] - a[0], b[1] - a[1]), (c[0] - d[0], c[1] - d[1])
            den = r[0] * q[1] - r[1] * q[0]
            if abs(den) < 1e-12:
                continue
            t = ((d[0] - a[0]) * q[1] - (d[1] - a[1]) * q[0]) / den
            u = ((d[0] - a[0]) * r[1] - (d[1] - a[1]) * r[0]) / den
            if t >= 1 and u >= 1:  # the edges a-b and d-c, extended past b and c, meet at x
                x = (a[0] + t * r[0], a[1] + t * r[1])
                area = abs((b[0] - x[0]) * (c[1] - x[1]) - (b[1] - x[1]) * (c[0] - x[0])) / 2
                ring = [x if k == i else p for k, p in enumerate(pts) if k != (i + 1) % n]
                out.append((area, ring))
    return out


def simplify_ring(ring: Sequence[XY], max_vertices: int, *, grow: bool) -> tuple[XY, ...]:
    """`ring` with at most `max_vertices` vertices, only growing (`grow`: the outline) or only
    shrinking (a hole) the polygon, the smallest change of area first; () for a hole that
    cannot be (it is left out)."""
    pts = list(ring)
    while len(pts) > max_vertices:
        simpler = sorted(_candidates(pts, grow), key=lambda c: c[0])
        step = next((r for _, r in simpler if Polygon(r).is_valid), None)
        if step is None:
            if not grow:
                return ()
            raise MissionInputError(
                f"the outline of {len(ring)} vertices cannot be fenced in {max_vertices} vertices", field="fence"
            )
        pts = step
    return tuple(pts)


def check_legs(inclusion: Sequence[XY], exclusions: Sequence[Sequence[XY]], plan: Plan) -> None:
    """MissionInputError naming the first planned leg the fence would cut."""
    inside = Polygon(inclusion).buffer(1e-6)
    holes = [Polygon(r).buffer(-1e-6) for r in exclusions]
    for d in plan.drones:
        pts = [(w.x, w.y) for w in d.waypoints]
        legs = [(k, LineString([a, b]) if a != b else Point(a)) for k, (a, b) in enumerate(zip(pts, pts[1:]))]
        for k, leg in legs or [(0, Point(pts[0]))]:
            if not inside.covers(leg) or any(leg.intersects(h) for h in holes):
                raise MissionInputError(
                    f"the fence would cut drone {d.id}'s leg {k} (from waypoint {k}): refusing to upload it",
                    field="fence",
                )


def build_fence(
    plan: Plan,
    frame: LocalFrame,
    *,
    max_vertices: int = MAX_POLYGON_VERTICES,
    max_items: int = MAX_FENCE_ITEMS[Firmware.ARDUPILOT],
) -> Fence:
    """The plan's floor as a fence within `max_vertices` per polygon and `max_items` in all:
    the outline keeps its vertices if the holes fit beside it, else gets half the items; the
    holes, largest first, share the rest (3 vertices each at least; those left over are
    `dropped`). Every planned leg is checked inside the fence as the vehicle will hold it."""
    env = plan.environment
    budget = max(max_items // 2, max_items - sum(len(h) for h in env.holes))
    outline = simplify_ring(env.outer, min(max_vertices, budget), grow=True)
    left = max_items - len(outline)
    kept: dict[int, tuple[XY, ...]] = {}
    order = sorted(range(len(env.holes)), key=lambda k: -abs(_signed_area(env.holes[k])))
    for m, k in enumerate(order):
        share = max(MIN_POLYGON_VERTICES, left // (len(order) - m))
        if share > left:
            break
        hole = simplify_ring(env.holes[k], min(max_vertices, share), grow=False)
        if hole:
            kept[k] = hole
            left -= len(hole)
    fence = Fence(_geo(frame, outline), tuple(_geo(frame, kept[k]) for k in sorted(kept)), len(env.holes) - len(kept))
    # the vertices as the vehicle holds them (1e-7 degrees: within 6 mm) must not cut a leg
    check_legs(_local(frame, fence.inclusion), [_local(frame, r) for r in fence.exclusions], plan)
    return fence


def _geo(frame: LocalFrame, ring: Sequence[XY]) -> tuple[LatLonE7, ...]:
    lons, lats = frame.to_geo([p[0] for p in ring], [p[1] for p in ring])
    return tuple((round(float(la) * 1e7), round(float(lo) * 1e7)) for la, lo in zip(lats, lons))


def _local(frame: LocalFrame, ring: Sequence[LatLonE7]) -> list[XY]:
    xs, ys = frame.to_local([lon / 1e7 for _, lon in ring], [lat / 1e7 for lat, _ in ring])
    return [(float(x), float(y)) for x, y in zip(xs, ys)]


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
        return Fence(ring(doc["inclusion"]), tuple(ring(r) for r in doc["exclusions"]), int(doc.get("dropped", 0)))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise MissionInputError(f"cannot read the fence: {exc}", source=str(path)) from None
