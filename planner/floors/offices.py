"""Seeded office floors of families nobody tuned the planner on (issue 23), for property tests
and benchmarks/layouts.py: 8 to 12 rooms off corridors, each family varying one thing.

    office_floor("suites", 3)       # the same floor for the same family and seed

Families: L-, U- and S-shaped rooms; a partition hiding a nook; pillared rooms (holes); a closet
inside a room; suites (a room reached through another, up to three deep); rooms with two doors
(both to the corridor, or one to a neighbour); rooms between two corridors; a dog-leg corridor
with dead-end stubs; a corridor loop round a block of rooms; doors 0.9 to 1.7 m wide (elsewhere
0.9 m). Walls are 0.2 m, lengths multiples of 5 cm; each room is built in its own frame (u along
its door wall, v into the room, the door wall at v = 0) and placed along a corridor edge.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon, box

from planner.floors.floorplan import Floor, checked_floor

FAMILIES = (
    "l_rooms",
    "u_rooms",
    "s_rooms",
    "nook_rooms",
    "pillar_rooms",
    "closet_rooms",
    "suites",
    "two_doors",
    "two_corridors",
    "dogleg_stubs",
    "corridor_loop",
    "door_widths",
)
WALL_M = 0.2
DOOR_M = 0.9
GRID_M = 0.05
OVERLAP_M = 0.01
"""Doors reach this far into the spaces they join, so the union merges them."""
EDGE_M = 0.15
"""A door keeps this far from the corners of its wall."""


def office_floor(family: str, seed: int) -> Floor:
    """One floor of `family`, the same for the same seed (ValueError: the parts fell apart)."""
    rng = np.random.default_rng(seed)
    area = shapely.set_precision(shapely.union_all(_BUILDERS[family](rng)), 0.01)
    if area.geom_type != "Polygon" or not area.is_valid:
        raise ValueError(f"{family} seed {seed}: the rooms are not one connected floor")
    return checked_floor(area.exterior.coords[:-1], [r.coords[:-1] for r in area.interiors], name=f"{family}-{seed}")


@dataclass(frozen=True)
class _Room:
    """A room (or suite, or stub) in its own frame: its free area and its doors' spans on v = 0."""

    area: Polygon
    doors: tuple[tuple[float, float], ...]
    rooms: int = 1

    @property
    def width_m(self) -> float:
        return self.area.bounds[2]

    @property
    def depth_m(self) -> float:
        return self.area.bounds[3]


RoomFn = Callable[[np.random.Generator], _Room]


def _m(rng, lo: float, hi: float) -> float:
    """A length in [lo, hi] on the 5 cm grid."""
    return round(float(rng.uniform(lo, max(lo, hi))) / GRID_M) * GRID_M


def _span(rng, u0: float, u1: float, door_m: float = DOOR_M) -> tuple[float, float]:
    """A door of `door_m` on the wall from u0 to u1, away from its corners."""
    start = _m(rng, u0 + EDGE_M, u1 - EDGE_M - door_m)
    return (start, start + door_m)


def _mirrored(rng, room: _Room) -> _Room:
    """The room, or its mirror image across u = width / 2 (at random)."""
    if rng.random() < 0.5:
        return room
    w = room.width_m
    area = affinity.scale(room.area, -1.0, 1.0, origin=(w / 2, 0.0))
    return _Room(area, tuple((w - b, w - a) for a, b in room.doors), room.rooms)


def _plain(rng, door_m: float = DOOR_M) -> _Room:
    w = _m(rng, max(3.0, door_m + 0.8), 4.5)
    d = _m(rng, 3.5, 5.0)
    return _Room(box(0, 0, w, d), (_span(rng, 0, w, door_m),))


def _l_room(rng) -> _Room:
    """A rectangle less a back corner."""
    w, d = _m(rng, 3.2, 5.0), _m(rng, 3.8, 5.5)
    cut_w, cut_d = _m(rng, 1.2, w - 1.5), _m(rng, 1.2, d - 1.6)
    area = box(0, 0, w, d).difference(box(w - cut_w, d - cut_d, w, d))
    return _mirrored(rng, _Room(area, (_span(rng, 0, w),)))


def _u_room(rng) -> _Room:
    """A rectangle less a middle block on its back wall, or on its door wall (the door in one arm)."""
    w, d = _m(rng, 4.0, 5.5), _m(rng, 4.0, 5.5)
    arm = _m(rng, 1.3, (w - 1.2) / 2)
    deep = _m(rng, 1.5, d - 1.5)
    if rng.random() < 0.5:
        area = box(0, 0, w, d).difference(box(arm, d - deep, w - arm, d))
        return _Room(area, (_span(rng, 0, w),))
    area = box(0, 0, w, d).difference(box(arm, 0, w - arm, deep))
    return _mirrored(rng, _Room(area, (_span(rng, 0, arm),)))


def _s_room(rng) -> _Room:
    """Three strips joined by gaps at alternate ends: two partitions from alternate side walls."""
    w = _m(rng, 3.5, 5.0)
    s1, s2, s3 = (_m(rng, 1.4, 2.0) for _ in range(3))
    g1, g2 = _m(rng, 1.0, 1.4), _m(rng, 1.0, 1.4)
    v1, v2 = s1, s1 + WALL_M + s2
    area = box(0, 0, w, v2 + WALL_M + s3).difference(box(0, v1, w - g1, v1 + WALL_M))
    area = area.difference(box(g2, v2, w, v2 + WALL_M))
    return _mirrored(rng, _Room(area, (_span(rng, 0, w),)))


def _nook_room(rng) -> _Room:
    """A partition from the back wall along a side wall (the door away from the nook it makes),
    or from a side wall across the room (a strip behind it)."""
    w, d = _m(rng, 3.5, 5.0), _m(rng, 3.8, 5.0)
    if rng.random() < 0.5:
        nook_w, gap = _m(rng, 0.9, 1.5), _m(rng, 1.0, 1.6)
        area = box(0, 0, w, d).difference(box(nook_w, gap, nook_w + WALL_M, d))
        room = _Room(area, (_span(rng, nook_w + WALL_M, w),))
    else:
        at, gap = _m(rng, 2.0, d - WALL_M - 1.0), _m(rng, 1.0, 1.4)
        area = box(0, 0, w, d).difference(box(0, at, w - gap, at + WALL_M))
        room = _Room(area, (_span(rng, 0, w),))
    return _mirrored(rng, room)


def _pillar_room(rng) -> _Room:
    """A large room with one to three pillars (holes) at least 0.9 m from the walls and each other."""
    w, d = _m(rng, 4.0, 6.0), _m(rng, 4.0, 6.0)
    pillars: list[Polygon] = []
    wanted = int(rng.integers(1, 4))
    for _ in range(60):
        if len(pillars) == wanted:
            break
        s = _m(rng, 0.3, 0.6)
        u, v = _m(rng, 0.9, w - 0.9 - s), _m(rng, 0.9, d - 0.9 - s)
        p = box(u, v, u + s, v + s)
        if all(p.distance(q) >= 0.9 for q in pillars):
            pillars.append(p)
    return _Room(box(0, 0, w, d).difference(shapely.union_all(pillars)), (_span(rng, 0, w),))


def _closet_room(rng) -> _Room:
    """A closet in a back corner, its door on its front or its side."""
    w, d = _m(rng, 3.5, 5.0), _m(rng, 4.0, 5.5)
    cw, cd = _m(rng, 1.4, 1.9), _m(rng, 1.4, 1.9)
    u0, v0 = w - cw, d - cd
    parts = [box(0, 0, w, d).difference(box(u0, v0, w, d)), box(u0 + WALL_M, v0 + WALL_M, w, d)]
    if rng.random() < 0.5:
        a, b = _span(rng, u0 + WALL_M, w)
        parts.append(box(a, v0 - OVERLAP_M, b, v0 + WALL_M + OVERLAP_M))
    else:
        a, b = _span(rng, v0 + WALL_M, d)
        parts.append(box(u0 - OVERLAP_M, a, u0 + WALL_M + OVERLAP_M, b))
    return _mirrored(rng, _Room(shapely.union_all(parts), (_span(rng, 0, w),)))


def _suite(rng, deep: int) -> _Room:
    """`deep` rooms one behind another, each reached through the one in front."""
    w = _m(rng, 3.0, 4.5)
    parts, v = [], 0.0
    for k in range(deep):
        d = _m(rng, 3.0, 4.0)
        if k:
            a, b = _span(rng, 0, w)
            parts.append(box(a, v - WALL_M - OVERLAP_M, b, v + OVERLAP_M))
        parts.append(box(0, v, w, v + d))
        v += d + WALL_M
    return _Room(shapely.union_all(parts), (_span(rng, 0, w),), rooms=deep)


def _two_front_doors(rng) -> _Room:
    w, d = _m(rng, 3.4, 4.5), _m(rng, 3.5, 5.0)
    return _Room(box(0, 0, w, d), (_span(rng, 0, w / 2 - 0.4), _span(rng, w / 2 + 0.4, w)))


def _stub(rng, corridor_m: float) -> _Room:
    """A dead-end corridor stub, open to the corridor over its whole width."""
    return _Room(box(0, -WALL_M - OVERLAP_M, _m(rng, 1.2, corridor_m), _m(rng, 1.5, 3.5)), (), rooms=0)


@dataclass
class _Row:
    """Rooms placed side by side along a corridor edge at y = `edge_y`, on its upper side (up)."""

    edge_y: float
    up: bool
    x_m: float
    """Where the next room starts."""
    placed: list[tuple[float, _Room]]

    def world(self, x0: float, geom: Polygon) -> Polygon:
        if self.up:
            return affinity.translate(geom, x0, self.edge_y + WALL_M)
        return affinity.translate(affinity.scale(geom, 1.0, -1.0, origin=(0, 0)), x0, self.edge_y - WALL_M)

    def footprint(self, room: _Room, x0: float) -> Polygon:
        return self.world(x0, room.area)

    def parts(self) -> list[Polygon]:
        """The rooms and their doors, in floor coordinates."""
        out = []
        for x0, room in self.placed:
            out.append(self.footprint(room, x0))
            out += [self.world(x0, box(a, -WALL_M - OVERLAP_M, b, OVERLAP_M)) for a, b in room.doors]
        return out


def _fill(rng, row: _Row, make: RoomFn, rooms: int, *, end_m: float | None = None, others=()) -> int:
    """Rooms from `make` along `row` until `rooms` are placed or the next passes `end_m` or comes
    within a wall of a part in `others` (then the row ends); the rooms placed."""
    count = 0
    while count < rooms:
        room = make(rng)
        x1 = row.x_m + room.width_m
        foot = row.footprint(room, row.x_m)
        if (end_m is not None and x1 > end_m) or any(foot.distance(o) < WALL_M - 1e-6 for o in others):
            break
        row.placed.append((row.x_m, room))
        row.x_m = x1 + WALL_M
        count += room.rooms
    return count


def _straight(rng, make: RoomFn) -> tuple[list[Polygon], list[_Row]]:
    """A straight corridor with `make`'s rooms on both sides, 8 to 12 rooms in all."""
    corridor_m = _m(rng, 1.8, 2.4)
    rooms = int(rng.integers(8, 13))
    north = _Row(corridor_m, True, WALL_M, [])
    south = _Row(0.0, False, WALL_M, [])
    done = _fill(rng, north, make, (rooms + 1) // 2)
    _fill(rng, south, make, rooms - done)
    length = max(north.x_m, south.x_m)
    return [box(0, 0, length, corridor_m), *north.parts(), *south.parts()], [north, south]


def _straight_of(make: RoomFn) -> Callable[[np.random.Generator], list[Polygon]]:
    return lambda rng: _straight(rng, make)[0]


def _suites(rng) -> list[Polygon]:
    force = iter([3])  # the first suite is three deep

    def make(rng) -> _Room:
        return _suite(rng, next(force, int(rng.integers(1, 4))))

    return _straight(rng, make)[0]


def _door_widths(rng) -> list[Polygon]:
    return _straight(rng, lambda rng: _plain(rng, _m(rng, 0.9, 1.7)))[0]


def _neighbour_doors(row: _Row, rng, share: float) -> list[Polygon]:
    """Doors in the walls between neighbouring rooms of `row`, each pair with chance `share`."""
    out = []
    for (xa, a), (xb, b) in zip(row.placed, row.placed[1:]):
        if rng.random() >= share:
            continue
        lo, hi = _span(rng, 0.0, min(a.depth_m, b.depth_m))
        out.append(row.world(0.0, box(xa + a.width_m - OVERLAP_M, lo, xb + OVERLAP_M, hi)))
    return out


def _two_doors(rng) -> list[Polygon]:
    """Half the rooms have two doors to the corridor; neighbours share a door with chance 0.4."""
    parts, rows = _straight(rng, lambda rng: _two_front_doors(rng) if rng.random() < 0.5 else _plain(rng))
    for row in rows:
        parts += _neighbour_doors(row, rng, 0.4)
    return parts


def _two_corridors(rng) -> list[Polygon]:
    """A row of rooms between two corridors joined at the west end, each room opening on the
    south corridor, the north one or both; more rooms outside each corridor."""
    corridor_m = _m(rng, 1.8, 2.4)
    depth = _m(rng, 3.5, 5.0)
    top = corridor_m + 2 * WALL_M + depth  # the north corridor's south edge
    middle = _Row(corridor_m, True, corridor_m + WALL_M, [])
    n_mid = int(rng.integers(4, 8))
    for k in range(n_mid):
        w = _m(rng, 3.0, 4.5)
        side = ("south", "north", "both")[int(rng.integers(0, 3))] if k else "both"
        doors = [_span(rng, 0, w)] if side != "north" else []
        room = _Room(box(0, 0, w, depth), tuple(doors))
        middle.placed.append((middle.x_m, room))
        if side != "south":  # a door in the north wall, at v = depth .. depth + wall
            a, b = _span(rng, 0, w)
            middle.placed.append((middle.x_m, _Room(box(a, depth - OVERLAP_M, b, depth + WALL_M + OVERLAP_M), (), 0)))
        middle.x_m += w + WALL_M
    rest = int(rng.integers(8, 13)) - n_mid
    outer_s = _Row(0.0, False, corridor_m + WALL_M, [])
    outer_n = _Row(top + corridor_m, True, corridor_m + WALL_M, [])
    done = _fill(rng, outer_s, _plain, (rest + 1) // 2)
    _fill(rng, outer_n, _plain, max(0, rest - done))
    length = max(middle.x_m, outer_s.x_m, outer_n.x_m)
    corridors = [box(0, 0, length, corridor_m), box(0, top, length, top + corridor_m), box(0, 0, corridor_m, top)]
    return corridors + middle.parts() + outer_s.parts() + outer_n.parts()


def _dogleg_stubs(rng) -> list[Polygon]:
    """Two corridor legs joined by a jog, rooms along both and one to three dead-end stubs
    in the rows' place now and then."""
    corridor_m = _m(rng, 1.8, 2.4)
    rooms = int(rng.integers(8, 13))
    stubs = iter(sorted(rng.choice(rooms, size=int(rng.integers(1, 4)), replace=False)))
    stub_at = [next(stubs, None)]
    seen = [0]

    def make(rng) -> _Room:
        seen[0] += 1
        if stub_at[0] is not None and seen[0] - 1 == stub_at[0]:
            stub_at[0] = next(stubs, None)
            return _stub(rng, corridor_m)
        return _plain(rng)

    jog = _m(rng, 5.5, 8.0)  # the second leg's south edge
    south_a = _Row(0.0, False, WALL_M, [])
    placed = _fill(rng, south_a, make, rooms // 3 + 1)
    leg_a = south_a.x_m + _m(rng, 0.0, 2.0) + corridor_m
    shaft = box(leg_a - corridor_m, 0, leg_a, jog + corridor_m)
    north_a = _Row(corridor_m, True, WALL_M, [])
    placed += _fill(
        rng, north_a, make, rooms // 3, end_m=leg_a - corridor_m - WALL_M, others=[box(0, jog, 1e3, jog + 1)]
    )
    north_b = _Row(jog + corridor_m, True, leg_a - corridor_m + WALL_M, [])
    placed += _fill(rng, north_b, make, max(1, rooms - placed) // 2 + 1)
    south_b = _Row(jog, False, leg_a + WALL_M, [])
    _fill(rng, south_b, make, max(1, rooms - placed), end_m=north_b.x_m + 4.0, others=[box(0, -1e3, 1e3, -1e-3)])
    length_b = max(north_b.x_m, south_b.x_m)
    legs = [box(0, 0, leg_a, corridor_m), shaft, box(leg_a - corridor_m, jog, length_b, jog + corridor_m)]
    return legs + south_a.parts() + north_a.parts() + north_b.parts() + south_b.parts()


def _corridor_loop(rng) -> list[Polygon]:
    """A ring corridor round a block of rooms back to back (opening on the ring's two long legs),
    more rooms outside the ring."""
    corridor_m = _m(rng, 1.8, 2.0)
    d_low, d_high = _m(rng, 3.0, 4.5), _m(rng, 3.0, 4.5)
    block = d_low + d_high + 3 * WALL_M
    inner = int(rng.integers(4, 7))
    low = _Row(corridor_m, True, corridor_m + WALL_M, [])
    high = _Row(corridor_m + block, False, corridor_m + WALL_M, [])
    for k in range(inner):
        row, d = (low, d_low) if k % 2 == 0 else (high, d_high)
        w = _m(rng, 3.0, 4.5)
        row.placed.append((row.x_m, _Room(box(0, 0, w, d), (_span(rng, 0, w),))))
        row.x_m += w + WALL_M
    length = max(low.x_m, high.x_m) + corridor_m
    outer = int(rng.integers(8, 13)) - inner
    south = _Row(0.0, False, WALL_M, [])
    north = _Row(2 * corridor_m + block, True, WALL_M, [])
    done = _fill(rng, south, _plain, (outer + 1) // 2, end_m=length - WALL_M)
    _fill(rng, north, _plain, max(1, outer - done), end_m=length - WALL_M)
    y_top = 2 * corridor_m + block
    ring = [
        box(0, 0, length, corridor_m),
        box(0, y_top - corridor_m, length, y_top),
        box(0, 0, corridor_m, y_top),
        box(length - corridor_m, 0, length, y_top),
    ]
    return ring + low.parts() + high.parts() + south.parts() + north.parts()


_BUILDERS: dict[str, Callable[[np.random.Generator], list[Polygon]]] = {
    "l_rooms": _straight_of(_l_room),
    "u_rooms": _straight_of(_u_room),
    "s_rooms": _straight_of(_s_room),
    "nook_rooms": _straight_of(_nook_room),
    "pillar_rooms": _straight_of(_pillar_room),
    "closet_rooms": _straight_of(_closet_room),
    "suites": _suites,
    "two_doors": _two_doors,
    "two_corridors": _two_corridors,
    "dogleg_stubs": _dogleg_stubs,
    "corridor_loop": _corridor_loop,
    "door_widths": _door_widths,
}
