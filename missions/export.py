"""Write every drone's mission files and the mission map for a plan."""

from __future__ import annotations

import re
from pathlib import Path

from missions.build import build_missions
from missions.dwell import DWELL_S
from missions.errors import MissionInputError
from missions.mission import End, Firmware
from missions.mission_map import FILENAME as MAP_FILENAME
from missions.mission_map import write_mission_map
from missions.outdir import Outdir
from missions.qgc_plan import QgcPlan, Ring, write_qgc_plan
from missions.wpl import write_wpl
from planner.floors.geodesy import GeoOrigin, LocalFrame
from planner.plan_file import Plan

_SAFE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _enum(cls, value, field: str):
    try:
        return cls(value)
    except ValueError:
        choices = ", ".join(v.value for v in cls)
        raise MissionInputError(f"expected one of {choices}, got {value!r}", field=field) from None


def building_fence(plan: Plan, frame: LocalFrame) -> Ring:
    """The floor's outer ring in (lat_deg, lon_deg), clockwise as QGC wants fences."""
    xs, ys = zip(*reversed(plan.environment.outer))
    lons, lats = frame.to_geo(list(xs), list(ys))
    return tuple((float(lat), float(lon)) for lat, lon in zip(lats, lons))


def write_missions(
    plan: Plan,
    outdir: str | Path,
    *,
    origin: GeoOrigin | None = None,
    firmware: Firmware | str = Firmware.ARDUPILOT,
    end: End | str = End.HOLD,
    dwell_s: float = DWELL_S,
) -> list[Path]:
    """Write `OUTDIR/missions/<drone>.waypoints` and `<drone>.plan` for every drone, and
    `OUTDIR/missions/mission_map.json`; return the written paths (map last).

    `origin` (if given) anchors the plan's local metres, else `plan.origin`; neither is a
    MissionInputError. `firmware`: "ardupilot" | "px4"; `end`: "hold" | "land" | "rtl";
    `dwell_s`: hold time at each waypoint after the first (see `missions.build`).
    """
    firmware_ = _enum(Firmware, firmware, "firmware")
    end_ = _enum(End, end, "end")
    origin = origin or plan.origin
    if origin is None:
        raise MissionInputError("the plan has no origin: give --origin LAT,LON[,ALT]", field="origin")
    for d in plan.drones:
        if not _SAFE_ID.match(d.id):
            raise MissionInputError(
                f"drone id {d.id!r} cannot name a file (letters, digits, '_', '.', '-')", field="drones.id"
            )
    missions, mission_map = build_missions(plan, origin, firmware=firmware_, end=end_, dwell_s=dwell_s)
    fence = building_fence(plan, LocalFrame(origin))
    out = Outdir(Path(outdir)).missions
    try:
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for mission, entry in zip(missions, mission_map.drones):
            written.append(write_wpl(mission, out / entry.waypoints_file))
            qgc = QgcPlan(mission, plan.speed_m_s, plan.speed_m_s, (fence,))
            written.append(write_qgc_plan(qgc, out / entry.plan_file))
        write_mission_map(mission_map, out / MAP_FILENAME)
    except OSError as exc:
        raise MissionInputError(f"cannot write: {exc.strerror or exc}", source=str(out)) from None
    return written + [out / MAP_FILENAME]
