"""A search's output folder: the one place that names what `fleet plan`, `fleet missions` and
`fleet run` write in it, and where."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from missions.fence import FILENAME as FENCE_FILE
from missions.mission_map import FILENAME as MISSION_MAP_FILE

PLAN_FILE = "plan.json"
BUILDING_PLAN_FILE = "building_plan.json"
JOURNAL_FILE = "run.jsonl"
MISSIONS_DIR = "missions"


@dataclass(frozen=True)
class Outdir:
    root: Path

    @property
    def plan(self) -> Path:
        return self.root / PLAN_FILE

    @property
    def building_plan(self) -> Path:
        """A building's plan: every level's, and the portals between them."""
        return self.root / BUILDING_PLAN_FILE

    @property
    def building_picture(self) -> Path:
        """A building plan's picture: a panel per level."""
        return self.root / "building.png"

    def level(self, ordinal: int) -> Outdir:
        """A building plan's folder for one level (its plan.json, plan.png, missions/)."""
        return Outdir(self.root / "levels" / str(ordinal))

    @property
    def picture(self) -> Path:
        return self.root / "plan.png"

    @property
    def debug(self) -> Path:
        """What the planner tried (`planner_debug.json`)."""
        return self.root / "planner_debug.json"

    @property
    def missions(self) -> Path:
        """The autopilot missions (.waypoints, .plan), the mission map and the fence."""
        return self.root / MISSIONS_DIR

    @property
    def mission_map(self) -> Path:
        return self.missions / MISSION_MAP_FILE

    @property
    def fence(self) -> Path:
        """The vehicles' geofence (`missions.fence`)."""
        return self.missions / FENCE_FILE

    @property
    def journal(self) -> Path:
        return self.root / JOURNAL_FILE

    @property
    def sitl(self) -> Path:
        """SITL run directories, one per drone."""
        return self.root / "sitl"
