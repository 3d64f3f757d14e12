"""QGC WPL 110 text missions (`.waypoints`, as written by Mission Planner, MAVProxy, QGC).

One header line, then one row per item with 12 tab-separated columns; row 0 is the home
position (for PX4 missions too: ground stations drop it on upload). Latitude and longitude are
written with 7 decimals, exactly the wire's degrees * 1e7 (pymavlink's writer keeps 6).
"""

from __future__ import annotations

from pathlib import Path

from mavlink_io.mission_item import MissionItem
from missions.errors import MissionInputError
from missions.items import Home, Item, ItemError, file_frame, int_frame, item_from_wire
from missions.mission import Firmware, Mission

HEADER = "QGC WPL 110"
COLUMNS = (
    "INDEX",
    "CURRENT_WP",
    "COORD_FRAME",
    "COMMAND",
    "PARAM1",
    "PARAM2",
    "PARAM3",
    "PARAM4",
    "LATITUDE",
    "LONGITUDE",
    "ALTITUDE",
    "AUTOCONTINUE",
)


def _e7(value: int) -> str:
    """Degrees * 1e7 as an exact decimal string with 7 decimals."""
    sign = "-" if value < 0 else ""
    whole, frac = divmod(abs(int(value)), 10_000_000)
    return f"{sign}{whole}.{frac:07d}"


def _num(value: float) -> str:
    """Shortest text that reads back to the same float."""
    v = float(value)
    return str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)


def format_row(item: MissionItem) -> str:
    return "\t".join(
        (
            str(item.seq),
            str(item.current),
            str(file_frame(item.frame)),
            str(item.command),
            _num(item.param1),
            _num(item.param2),
            _num(item.param3),
            _num(item.param4),
            _e7(item.x),
            _e7(item.y),
            _num(item.z),
            str(item.autocontinue),
        )
    )


def format_wpl(mission: Mission) -> str:
    """The `.waypoints` text of a mission: home row 0, then the items."""
    rows = [mission.home.to_wire(0)] + [item.to_wire(i) for i, item in enumerate(mission.items, start=1)]
    return "\n".join([HEADER] + [format_row(r) for r in rows]) + "\n"


def _parse_row(fields: list[str], source: str, line: int) -> MissionItem:
    def parsed(i: int, kind: type[int] | type[float], what: str):
        try:
            return kind(fields[i])
        except ValueError:
            raise MissionInputError(f"not {what}: {fields[i]!r}", source=source, line=line, field=COLUMNS[i]) from None

    def integer(i: int) -> int:
        return parsed(i, int, "an integer")

    def number(i: int) -> float:
        return parsed(i, float, "a number")

    def degrees_e7(i: int, limit: float) -> int:
        v = number(i)
        if not -limit <= v <= limit:
            raise MissionInputError(
                f"{v!r} is outside [-{limit:g}, {limit:g}]", source=source, line=line, field=COLUMNS[i]
            )
        return round(v * 1e7)

    for i in (1, 11):
        if fields[i] not in ("0", "1"):
            raise MissionInputError(f"must be 0 or 1, got {fields[i]!r}", source=source, line=line, field=COLUMNS[i])
    return MissionItem(
        integer(0),
        int_frame(integer(2)),
        integer(3),
        integer(1),
        integer(11),
        number(4),
        number(5),
        number(6),
        number(7),
        degrees_e7(8, 90),
        degrees_e7(9, 180),
        number(10),
    )


def parse_wpl(text: str, *, source: str, drone: str, firmware: Firmware) -> Mission:
    """A mission from `.waypoints` text; MissionInputError names the line and column."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != HEADER:
        got = lines[0].strip() if lines else ""
        raise MissionInputError(f"expected header {HEADER!r}, got {got!r}", source=source, line=1)
    home: Home | None = None
    items: list[Item] = []
    for line_no, raw in enumerate(lines[1:], start=2):
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        fields = raw.strip().split("\t") if "\t" in raw else raw.split()
        fields = [f.strip() for f in fields]
        if len(fields) != len(COLUMNS):
            raise MissionInputError(
                f"expected {len(COLUMNS)} tab-separated columns, got {len(fields)}", source=source, line=line_no
            )
        wire = _parse_row(fields, source, line_no)
        expected_seq = 0 if home is None else len(items) + 1
        if wire.seq != expected_seq:
            raise MissionInputError(
                f"expected {expected_seq}, got {wire.seq}", source=source, line=line_no, field="INDEX"
            )
        try:
            typed = item_from_wire(wire, home=home is None)
        except ItemError as exc:
            raise MissionInputError(
                str(exc), source=source, line=line_no, field=COLUMNS[_WIRE_COLUMN[exc.field]]
            ) from None
        if home is None and isinstance(typed, Home):  # row 0 is read as home
            home = typed
        else:
            items.append(typed)
    if home is None:
        raise MissionInputError("no home row (row 0)", source=source, line=len(lines))
    return Mission(drone, firmware, home, tuple(items))


_WIRE_COLUMN = {"command": 3, "frame": 2, "param1": 4, "param2": 5, "param3": 6, "param4": 7}


def write_wpl(mission: Mission, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(format_wpl(mission))
    return path


def read_wpl(path: str | Path, *, firmware: Firmware, drone: str | None = None) -> Mission:
    """Read a `.waypoints` file; the drone id defaults to the file's stem."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionInputError(f"cannot read: {exc}", source=str(path)) from None
    return parse_wpl(text, source=str(path), drone=drone or path.stem, firmware=firmware)
