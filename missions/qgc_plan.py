"""QGroundControl `.plan` JSON: the mission as SimpleItems, an inclusion geofence, rally points.

Follows QGC's documented Plan file format (file version 1, mission version 2, geoFence and
rallyPoints version 2). Items exclude home, which is `plannedHomePosition` [lat, lon, AMSL alt].
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

from mavlink_io.enums import MavType
from mavlink_io.mission_item import MissionItem
from missions.errors import MissionInputError
from missions.items import Home, Item, ItemError, Position, file_frame, int_frame, item_from_wire
from missions.json_lines import Path as JsonPath
from missions.json_lines import line_of, read_json, value_lines
from missions.mission import Firmware, Mission

GROUND_STATION = "Labyrinth"
ALTITUDE_MODE_RELATIVE = 1  # QGC AltitudeMode: relative to home

Ring = tuple[tuple[float, float], ...]  # (lat_deg, lon_deg), clockwise, not closed


@dataclass(frozen=True)
class QgcPlan:
    mission: Mission
    cruise_speed_m_s: float
    hover_speed_m_s: float
    inclusion_fences: tuple[Ring, ...] = ()


def _json_number(v: float):
    return None if math.isnan(v) else v


def _simple_item(typed: Item, jump_id: int) -> dict:
    wire = typed.to_wire(jump_id)
    item = {
        "autoContinue": bool(wire.autocontinue),
        "command": wire.command,
        "doJumpId": jump_id,
        "frame": file_frame(wire.frame),
        "params": [_json_number(p) for p in (wire.param1, wire.param2, wire.param3, wire.param4)]
        + [wire.x / 1e7, wire.y / 1e7, wire.z],
        "type": "SimpleItem",
    }
    if hasattr(typed, "position"):
        item.update({"AMSLAltAboveTerrain": None, "Altitude": wire.z, "AltitudeMode": ALTITUDE_MODE_RELATIVE})
    return dict(sorted(item.items()))


def plan_document(plan: QgcPlan) -> dict:
    mission = plan.mission
    home = mission.home.position
    return {
        "fileType": "Plan",
        "geoFence": {
            "circles": [],
            "polygons": [
                {"inclusion": True, "polygon": [[lat, lon] for lat, lon in ring], "version": 1}
                for ring in plan.inclusion_fences
            ],
            "version": 2,
        },
        "groundStation": GROUND_STATION,
        "mission": {
            "cruiseSpeed": plan.cruise_speed_m_s,
            "firmwareType": int(mission.firmware.autopilot),
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": plan.hover_speed_m_s,
            "items": [_simple_item(item, i) for i, item in enumerate(mission.items, start=1)],
            "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m],
            "vehicleType": int(MavType.QUADROTOR),
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def write_qgc_plan(plan: QgcPlan, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(plan_document(plan), indent=4) + "\n")
    return path


class _Reader:
    """Walks a decoded document, naming the JSON path of whatever is wrong."""

    def __init__(self, source: str, lines: dict[JsonPath, int]):
        self.source = source
        self.lines = lines

    def fail(self, field: str, message: str) -> NoReturn:
        raise MissionInputError(message, source=self.source, line=line_of(self.lines, field), field=field)

    def get(self, obj, key, field: str, kind):
        if not isinstance(obj, dict) or key not in obj:
            self.fail(field, "missing")
        value = obj[key]
        ok = (
            (isinstance(value, (int, float)) and not isinstance(value, bool))
            if kind is float
            else (isinstance(value, int) and not isinstance(value, bool))
            if kind is int
            else isinstance(value, kind)
        )
        if not ok:
            self.fail(field, f"expected {kind.__name__}, got {type(value).__name__}")
        return float(value) if kind is float else value

    def number_list(self, values, field: str, n: int, allow_null: bool = False) -> list[float]:
        if not isinstance(values, list) or len(values) != n:
            self.fail(field, f"expected a list of {n} numbers")
        out = []
        for i, v in enumerate(values):
            if v is None and allow_null:
                out.append(math.nan)
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                out.append(float(v))
            else:
                self.fail(f"{field}[{i}]", f"expected a number, got {v!r}")
        return out


def plan_from_document(doc, *, source: str, drone: str, lines: dict[JsonPath, int] | None = None) -> QgcPlan:
    """Parse a decoded `.plan` document; MissionInputError names the JSON path of the fault
    (and its line, given the `value_lines` of the text)."""
    r = _Reader(source, lines or {})
    if r.get(doc, "fileType", "fileType", str) != "Plan":
        r.fail("fileType", f"expected 'Plan', got {doc['fileType']!r}")
    if r.get(doc, "version", "version", int) != 1:
        r.fail("version", f"unsupported version {doc['version']}")
    m = r.get(doc, "mission", "mission", dict)
    if r.get(m, "version", "mission.version", int) != 2:
        r.fail("mission.version", f"unsupported version {m['version']}")
    autopilot = r.get(m, "firmwareType", "mission.firmwareType", int)
    firmware = Firmware.from_autopilot(autopilot)
    if firmware is None:
        r.fail("mission.firmwareType", f"expected 3 (ArduPilot) or 12 (PX4), got {autopilot}")
    lat, lon, alt = r.number_list(
        r.get(m, "plannedHomePosition", "mission.plannedHomePosition", list), "mission.plannedHomePosition", 3
    )
    home = Home(Position.from_deg(lat, lon, alt))
    items = []
    for i, raw in enumerate(r.get(m, "items", "mission.items", list)):
        field = f"mission.items[{i}]"
        if r.get(raw, "type", f"{field}.type", str) != "SimpleItem":
            r.fail(f"{field}.type", f"only SimpleItem is supported, got {raw['type']!r}")
        params = r.number_list(r.get(raw, "params", f"{field}.params", list), f"{field}.params", 7, allow_null=True)
        if math.isnan(params[4]) or math.isnan(params[5]) or math.isnan(params[6]):
            r.fail(f"{field}.params", "latitude, longitude and altitude must be numbers")
        wire = MissionItem(
            i + 1,
            int_frame(r.get(raw, "frame", f"{field}.frame", int)),
            r.get(raw, "command", f"{field}.command", int),
            0,
            int(r.get(raw, "autoContinue", f"{field}.autoContinue", bool)),
            params[0],
            params[1],
            params[2],
            params[3],
            round(params[4] * 1e7),
            round(params[5] * 1e7),
            params[6],
        )
        try:
            items.append(item_from_wire(wire))
        except ItemError as exc:
            name = exc.field if exc.field in ("command", "frame") else f"params[{int(exc.field[-1]) - 1}]"
            r.fail(f"{field}.{name}", str(exc))
    fences: list[Ring] = []
    fence = doc.get("geoFence", {"polygons": []})
    for i, poly in enumerate(r.get(fence, "polygons", "geoFence.polygons", list)):
        field = f"geoFence.polygons[{i}]"
        if not r.get(poly, "inclusion", f"{field}.inclusion", bool):
            continue
        points = r.get(poly, "polygon", f"{field}.polygon", list)
        fences.append(tuple(_xy(r.number_list(p, f"{field}.polygon[{j}]", 2)) for j, p in enumerate(points)))
    return QgcPlan(
        Mission(drone, firmware, home, tuple(items)),
        r.get(m, "cruiseSpeed", "mission.cruiseSpeed", float),
        r.get(m, "hoverSpeed", "mission.hoverSpeed", float),
        tuple(fences),
    )


def _xy(values: list[float]) -> tuple[float, float]:
    return (values[0], values[1])


def read_qgc_plan(path: str | Path, *, drone: str | None = None) -> QgcPlan:
    """Read a `.plan` file; the drone id defaults to the file's stem."""
    path = Path(path)
    doc, text = read_json(path)
    return plan_from_document(doc, source=str(path), drone=drone or path.stem, lines=value_lines(text))
