"""Generated buildings for scale tests and benchmarks: double-loaded corridor offices (with or
without a corridor loop) and rack warehouses, any size.

    corridor_office(96)             # 48 rooms each side of one straight 2 m corridor, no hole
    corridor_office(48, loop=True)  # a ring corridor round a block of rooms: one hole
    warehouse()                     # a 60 x 40 m hall with 20 racks (holes)
    office_building(5, 48)          # 5 levels of office-48, two stairwells and a lift through all

Rooms are `room_w_m` wide along the corridor and `room_d_m` deep, behind `wall_m` walls, each
with one `door_m` door in the middle of its corridor wall.
"""

from __future__ import annotations

from dataclasses import replace

from shapely import box, unary_union

from planner.floors.building import LEVEL_HEIGHT_M, Building, Connector, Level, Unit
from planner.floors.floorplan import Floor, checked_floor

CORRIDOR_M = 2.0
ROOM_W_M = 3.5
ROOM_D_M = 4.0
DOOR_M = 0.9
WALL_M = 0.2


def corridor_office(
    rooms: int,
    *,
    loop: bool = False,
    corridor_m: float = CORRIDOR_M,
    room_w_m: float = ROOM_W_M,
    room_d_m: float = ROOM_D_M,
    door_m: float = DOOR_M,
    wall_m: float = WALL_M,
) -> Floor:
    """`rooms` rooms on both sides of a straight corridor (an even number, at least 2), or with
    `loop` on both sides of the two long legs of a ring corridor (a multiple of 4, at least 4),
    the inner rooms back to back in the block the ring goes round (the floor's one hole)."""
    rows = 4 if loop else 2
    if rooms < rows or rooms % rows:
        raise ValueError(f"corridor_office: rooms must be a positive multiple of {rows}, not {rooms}")
    per_row = rooms // rows
    pitch = room_w_m + wall_m
    length = per_row * pitch + wall_m
    parts = []

    def row(y_corridor_edge: float, up: bool) -> None:
        """Rooms along the corridor edge at y, on its upper side (up) or lower side."""
        for k in range(per_row):
            x0 = wall_m + k * pitch
            xc = x0 + room_w_m / 2
            if up:
                parts.append(box(xc - door_m / 2, y_corridor_edge - 0.01, xc + door_m / 2, y_corridor_edge + wall_m))
                parts.append(box(x0, y_corridor_edge + wall_m, x0 + room_w_m, y_corridor_edge + wall_m + room_d_m))
            else:
                parts.append(box(xc - door_m / 2, y_corridor_edge - wall_m, xc + door_m / 2, y_corridor_edge + 0.01))
                parts.append(box(x0, y_corridor_edge - wall_m - room_d_m, x0 + room_w_m, y_corridor_edge - wall_m))

    if not loop:
        parts.append(box(0, 0, length, corridor_m))
        row(corridor_m, up=True)
        row(0.0, up=False)
        name = f"office-{rooms}"
    else:
        block = 2 * room_d_m + 3 * wall_m  # two rows of rooms back to back
        x_in = corridor_m  # the ring's inner edge on the west (a cross corridor of the same width)
        lower_top = corridor_m  # lower leg: y in [0, corridor_m]
        upper_bottom = corridor_m + block
        parts.append(box(0, 0, length + 2 * x_in, corridor_m))
        parts.append(box(0, upper_bottom, length + 2 * x_in, upper_bottom + corridor_m))
        parts.append(box(0, 0, x_in, upper_bottom + corridor_m))
        parts.append(box(length + x_in, 0, length + 2 * x_in, upper_bottom + corridor_m))
        shifted: list = []
        for y, up in ((0.0, False), (lower_top, True), (upper_bottom, False), (upper_bottom + corridor_m, True)):
            before = len(parts)
            row(y, up)
            shifted += [_shift(p, x_in) for p in parts[before:]]
            del parts[before:]
        parts += shifted
        name = f"office-{rooms}-loop"
    area = unary_union(parts)
    return checked_floor(area.exterior.coords[:-1], [r.coords[:-1] for r in area.interiors], name=name)


def warehouse(
    width_m: float = 60.0,
    depth_m: float = 40.0,
    *,
    columns: int = 2,
    rows: int = 10,
    rack_m: float = 1.2,
    aisle_m: float = 2.4,
    cross_aisle_m: float = 4.0,
) -> Floor:
    """A hall with `columns` x `rows` racks (holes) running east-west, `aisle_m` apart,
    the columns split by cross aisles of `cross_aisle_m` (also round the ends)."""
    span = rows * rack_m + (rows - 1) * aisle_m
    if span >= depth_m or columns * cross_aisle_m >= width_m:
        raise ValueError(f"warehouse: {rows} rows x {columns} columns of racks do not fit {width_m} x {depth_m} m")
    y0 = (depth_m - span) / 2
    rack_len = (width_m - (columns + 1) * cross_aisle_m) / columns
    racks = [
        box(
            cross_aisle_m + c * (rack_len + cross_aisle_m),
            y0 + r * (rack_m + aisle_m),
            cross_aisle_m + c * (rack_len + cross_aisle_m) + rack_len,
            y0 + r * (rack_m + aisle_m) + rack_m,
        )
        for c in range(columns)
        for r in range(rows)
    ]
    outer = box(0, 0, width_m, depth_m)
    return checked_floor(
        outer.exterior.coords[:-1],
        [h.exterior.coords[:-1] for h in racks],
        name=f"warehouse-{width_m:g}x{depth_m:g}-{len(racks)}",
    )


def _shift(poly, dx: float):
    from shapely import affinity

    return affinity.translate(poly, xoff=dx)


def office_building(levels: int, rooms: int, **office) -> Building:
    """`levels` storeys of `corridor_office(rooms, **office)` (straight corridor), joined through
    all of them by two stairwells, the first room north of the corridor and the last south of
    it, and a lift, the middle room north: their footprints are those rooms on every level."""
    if levels < 2:
        raise ValueError(f"office_building: at least 2 levels, not {levels}")
    floor = corridor_office(rooms, **office)
    corridor_m = office.get("corridor_m", CORRIDOR_M)
    room_w_m, room_d_m, wall_m = (
        office.get(k, v) for k, v in (("room_w_m", ROOM_W_M), ("room_d_m", ROOM_D_M), ("wall_m", WALL_M))
    )
    per_row = rooms // 2
    pitch = room_w_m + wall_m

    def room(k: int, north: bool):
        x0 = wall_m + k * pitch
        if north:
            return box(x0, corridor_m + wall_m, x0 + room_w_m, corridor_m + wall_m + room_d_m)
        return box(x0, -wall_m - room_d_m, x0 + room_w_m, -wall_m)

    cores = (
        ("stairs", "stairs-west", room(0, True)),
        ("stairs", "stairs-east", room(per_row - 1, False)),
        ("elevator", "lift", room(per_row // 2, True)),
    )
    ids = tuple(f"L{i}" for i in range(levels))
    built = tuple(
        Level(
            ids[i],
            i,
            str(i),
            i * LEVEL_HEIGHT_M,
            (Unit(f"{ids[i]}-floor", "walkway", ids[i], floor.polygon),),
            floor=replace(floor, name=f"{floor.name} level {i}"),
        )
        for i in range(levels)
    )
    connectors = tuple(
        Connector(name, category, ids, tuple(f"{lv}-{name}" for lv in ids), (foot,) * levels)
        for category, name, foot in cores
    )
    return Building(f"{floor.name} x {levels} levels", f"office_building({levels}, {rooms})", built, connectors)
