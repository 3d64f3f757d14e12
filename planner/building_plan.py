"""The `pursuit-building-plan/1` file: one `pursuit-plan/1` per level and the portals joining
the levels, all in the building's one local frame (east-north metres round `origin`).

```
{"format": "pursuit-building-plan/1", "units": "m", "name": "...", "origin": {...} | null,
 "levels": [{"id": "L1", "ordinal": 1, "name": "1", "elevation_m": 3.5,
             "plan": {"format": "pursuit-plan/1", ...}}],
 "portals": [{"id": "stairs-1", "category": "stairs",
              "landings": [{"level": "L1", "outer": [[x, y], ...]}, ...]}],
 "stats": {...}}
```
Every level's plan starts at the same moment (each drone at its first waypoint); drone ids are
unique over the building.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

from shapely.geometry import Polygon

from planner.errors import PlanFileError
from planner.floors import json_text
from planner.floors.geodesy import GeoOrigin
from planner.plan_file import Plan, plan_from_json

FORMAT = "pursuit-building-plan/1"


@dataclass(frozen=True)
class Landing:
    """Where a portal meets a level: its footprint there."""

    level: str
    footprint: Polygon


@dataclass(frozen=True)
class Portal:
    """A connector between levels (stairs, a lift) and its landings, two or more."""

    id: str
    category: str
    landings: tuple[Landing, ...]


@dataclass(frozen=True)
class LevelPlan:
    id: str
    ordinal: int
    name: str
    elevation_m: float
    plan: Plan


@dataclass(frozen=True)
class BuildingPlan:
    name: str
    levels: tuple[LevelPlan, ...]
    portals: tuple[Portal, ...] = ()
    origin: GeoOrigin | None = None
    stats: dict = field(default_factory=dict)

    def level(self, level_id: str) -> LevelPlan:
        for lv in self.levels:
            if lv.id == level_id:
                return lv
        raise KeyError(level_id)

    @property
    def drones(self) -> int:
        return sum(len(lv.plan.drones) for lv in self.levels)

    def with_stats(self, **changes) -> BuildingPlan:
        """This plan with `changes` in its stats (a plan is never changed in place)."""
        return replace(self, stats={**self.stats, **changes})

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "units": "m",
            "name": self.name,
            "origin": self.origin.to_json() if self.origin else None,
            "levels": [
                {
                    "id": lv.id,
                    "ordinal": lv.ordinal,
                    "name": lv.name,
                    "elevation_m": lv.elevation_m,
                    "plan": lv.plan.to_json(),
                }
                for lv in self.levels
            ],
            "portals": [
                {
                    "id": p.id,
                    "category": p.category,
                    "landings": [
                        {"level": a.level, "outer": [list(c) for c in a.footprint.exterior.coords[:-1]]}
                        for a in p.landings
                    ],
                }
                for p in self.portals
            ],
            "stats": self.stats,
        }


def building_plan_from_json(data: dict, source: str = "building plan") -> BuildingPlan:
    """Parse a decoded pursuit-building-plan/1 document; PlanFileError names the bad field."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PlanFileError(
            f"{source}: not a {FORMAT} file (format = {data.get('format') if isinstance(data, dict) else None!r})"
        )
    try:
        origin = GeoOrigin.from_json(data["origin"]) if data.get("origin") else None
        levels = []
        for i, lv in enumerate(data["levels"]):
            plan = plan_from_json(lv["plan"], f"{source}: levels[{i}].plan")
            levels.append(LevelPlan(str(lv["id"]), int(lv["ordinal"]), str(lv["name"]), float(lv["elevation_m"]), plan))
        ids = [lv.id for lv in levels]
        if len(set(ids)) != len(ids):
            raise PlanFileError(f"{source}: a level id appears twice")
        drones = [d.id for lv in levels for d in lv.plan.drones]
        if len(set(drones)) != len(drones):
            raise PlanFileError(f"{source}: a drone id appears on two levels")
        portals = []
        for i, p in enumerate(data.get("portals", [])):
            landings = []
            for k, a in enumerate(p["landings"]):
                if str(a["level"]) not in ids:
                    raise PlanFileError(f"{source}: portals[{i}].landings[{k}]: no level {a['level']!r}")
                footprint = Polygon([(float(x), float(y)) for x, y in a["outer"]])
                if not footprint.is_valid or footprint.area <= 0:
                    raise PlanFileError(f"{source}: portals[{i}].landings[{k}]: not a valid polygon")
                landings.append(Landing(str(a["level"]), footprint))
            if len(landings) < 2:
                raise PlanFileError(f"{source}: portals[{i}] ({p.get('id')}) joins fewer than two landings")
            portals.append(Portal(str(p["id"]), str(p.get("category", "stairs")), tuple(landings)))
        return BuildingPlan(
            str(data.get("name", source)), tuple(levels), tuple(portals), origin, dict(data.get("stats", {}))
        )
    except PlanFileError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise PlanFileError(f"{source}: malformed {FORMAT} file: {type(exc).__name__} {exc}") from None


def read_building_plan(path: str | Path) -> BuildingPlan:
    path = Path(path)
    try:
        data = json_text.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise PlanFileError(f"{path}: cannot read building plan: {exc}") from None
    return building_plan_from_json(data, str(path))


def write_building_plan(plan: BuildingPlan, path: str | Path) -> None:
    Path(path).write_text(json.dumps(plan.to_json(), indent=1) + "\n")
