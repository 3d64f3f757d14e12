"""The `pursuit-plan/1` file: per-drone waypoints with `wait_for` synchronisation, and the
reliefs of plans fitted to an endurance (`planner.endurance`): a spare that takes off at
`takeoff_s`, and a relieved drone that lands once the waits of its last waypoint are met."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path

from planner.errors import PlanFileError
from planner.floors import json_text
from planner.floors.floorplan import Floor, floor_from_rings
from planner.floors.geodesy import GeoOrigin

FORMAT = "pursuit-plan/1"


@dataclass(frozen=True)
class WaitFor:
    """Do not leave this waypoint before `drone` has reached its waypoint index `waypoint`."""

    drone: str
    waypoint: int


@dataclass(frozen=True)
class Waypoint:
    x: float
    y: float
    wait_for: tuple[WaitFor, ...] = ()


@dataclass(frozen=True)
class DronePlan:
    """A drone's route. It is on the ground at waypoint 0, seeing nothing, until `takeoff_s`
    (nominal seconds from the search's start); with `lands` it lands on leaving its last
    waypoint (once that waypoint's waits are met) and sees nothing after."""

    id: str
    waypoints: tuple[Waypoint, ...]
    takeoff_s: float = 0.0
    lands: bool = False

    @property
    def path_length_m(self) -> float:
        w = self.waypoints
        return sum(math.dist((a.x, a.y), (b.x, b.y)) for a, b in zip(w, w[1:]))


class ReliefKind(StrEnum):
    GUARD = "guard"  # the relief holds the post to the end of the search
    LEG = "leg"  # the relief flies the rest of the route


@dataclass(frozen=True)
class Relief:
    """Make-before-break, kept apart: `relief` reaches its waypoint `approach_waypoint` (a
    stand-off point, the separation away from the post), and only then may `relieved` leave
    its waypoint `waypoint` (the post) for its last one, where it lands; the relief leaves
    its stand-off only once `relieved` got there, and takes the post as its own waypoint
    `relief_waypoint` (the same point). `takeoff_s` and `handover_s` are the nominal times of
    the relief's take-off and its arrival at the stand-off. A stand-off at the post itself
    (`approach_waypoint` = `relief_waypoint`, the post `relieved`'s last waypoint) is the
    hand-over of plans written before stand-offs: no separation at all."""

    relief: str
    relieved: str
    waypoint: int
    relief_waypoint: int
    kind: ReliefKind
    takeoff_s: float
    handover_s: float
    approach_waypoint: int

    def to_json(self, at: Waypoint) -> dict:
        return {
            "relief": self.relief,
            "relieves": self.relieved,
            "kind": self.kind.value,
            "waypoint": self.waypoint,
            "relief_waypoint": self.relief_waypoint,
            "approach_waypoint": self.approach_waypoint,
            "x": at.x,
            "y": at.y,
            "takeoff_s": self.takeoff_s,
            "handover_s": self.handover_s,
        }


@dataclass(frozen=True)
class Endurance:
    """Seconds of flight per battery, `reserve_s` of them kept back: a flight lasts at most
    `budget_s`."""

    endurance_s: float
    reserve_s: float

    @property
    def budget_s(self) -> float:
        return self.endurance_s - self.reserve_s


@dataclass(frozen=True)
class Plan:
    environment: Floor
    drones: tuple[DronePlan, ...]
    origin: GeoOrigin | None = None
    clearance_m: float = 0.3
    sensor_range_m: float | None = None
    # how far a drone may be from where the plan puts it (0: a point plan; see planner.geometry.robust)
    position_error_m: float = 0.0
    speed_m_s: float = 1.0
    altitude_m: float = 1.5
    stats: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    endurance: Endurance | None = None  # None: unlimited flights, no reliefs
    reliefs: tuple[Relief, ...] = ()
    # the least distance between two airborne drones the plan keeps (nominal timing; None: none promised)
    separation_m: float | None = None

    def drone(self, drone_id: str) -> DronePlan:
        for d in self.drones:
            if d.id == drone_id:
                return d
        raise KeyError(drone_id)

    def with_stats(self, **changes) -> Plan:
        """This plan with `changes` in its stats (a plan is never changed in place)."""
        return replace(self, stats={**self.stats, **changes})

    def to_json(self) -> dict:
        out = {
            "format": FORMAT,
            "units": "m",
            "origin": self.origin.to_json() if self.origin else None,
            "environment": self.environment.to_json(),
            "clearance_m": self.clearance_m,
            "sensor_range_m": self.sensor_range_m,
            "position_error_m": self.position_error_m,
            "speed_m_s": self.speed_m_s,
            "altitude_m": self.altitude_m,
            "drones": [
                {
                    "id": d.id,
                    "waypoints": [
                        {
                            "x": w.x,
                            "y": w.y,
                            "wait_for": [{"drone": c.drone, "waypoint": c.waypoint} for c in w.wait_for],
                        }
                        for w in d.waypoints
                    ],
                    **({"takeoff_s": d.takeoff_s} if d.takeoff_s else {}),
                    **({"lands": True} if d.lands else {}),
                }
                for d in self.drones
            ],
            "stats": self.stats,
        }
        if self.separation_m is not None:
            out["separation_m"] = self.separation_m
        if self.endurance is not None:
            out["endurance_s"] = self.endurance.endurance_s
            out["reserve_s"] = self.endurance.reserve_s
            out["reliefs"] = [r.to_json(self.drone(r.relieved).waypoints[r.waypoint]) for r in self.reliefs]
        out.update(self.extra)
        return out


_KNOWN_KEYS = {
    "format",
    "units",
    "origin",
    "environment",
    "clearance_m",
    "sensor_range_m",
    "position_error_m",
    "speed_m_s",
    "altitude_m",
    "drones",
    "stats",
    "endurance_s",
    "reserve_s",
    "reliefs",
    "separation_m",
}


def plan_from_json(data: dict, source: str = "plan") -> Plan:
    """Parse a decoded pursuit-plan/1 document; PlanFileError names the bad field."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PlanFileError(
            f"{source}: not a {FORMAT} file (format = {data.get('format') if isinstance(data, dict) else None!r})"
        )
    try:
        env = data["environment"]
        origin = GeoOrigin.from_json(data["origin"]) if data.get("origin") else None
        floor = floor_from_rings(env["outer"], env.get("holes", []), origin=origin, name=source)
        drones = []
        ids = set()
        for i, d in enumerate(data["drones"]):
            wps = []
            for k, w in enumerate(d["waypoints"]):
                x, y = float(w["x"]), float(w["y"])
                if not (math.isfinite(x) and math.isfinite(y)):
                    raise PlanFileError(f"{source}: drones[{i}].waypoints[{k}]: coordinates not finite")
                deps = tuple(WaitFor(str(c["drone"]), int(c["waypoint"])) for c in w.get("wait_for", []))
                wps.append(Waypoint(x, y, deps))
            if not wps:
                raise PlanFileError(f"{source}: drones[{i}] has no waypoints")
            if d["id"] in ids:
                raise PlanFileError(f"{source}: drone id {d['id']!r} appears twice")
            ids.add(str(d["id"]))
            takeoff_s = float(d.get("takeoff_s", 0.0))
            if not (math.isfinite(takeoff_s) and takeoff_s >= 0.0):
                raise PlanFileError(f"{source}: drones[{i}].takeoff_s must be a finite number >= 0, not {takeoff_s}")
            drones.append(DronePlan(str(d["id"]), tuple(wps), takeoff_s, bool(d.get("lands", False))))
        by_id = {d.id: d for d in drones}
        for d in drones:
            for k, w in enumerate(d.waypoints):
                for c in w.wait_for:
                    if c.drone not in by_id or not 0 <= c.waypoint < len(by_id[c.drone].waypoints):
                        raise PlanFileError(
                            f"{source}: drone {d.id} waypoint {k} waits for unknown ({c.drone}, {c.waypoint})"
                        )
        position_error_m = float(data.get("position_error_m", 0.0))
        if not (math.isfinite(position_error_m) and position_error_m >= 0.0):
            raise PlanFileError(f"{source}: position_error_m must be a finite number >= 0, not {position_error_m}")
        return Plan(
            environment=floor,
            drones=tuple(drones),
            origin=origin,
            clearance_m=float(data.get("clearance_m", 0.3)),
            sensor_range_m=None if data.get("sensor_range_m") is None else float(data["sensor_range_m"]),
            position_error_m=position_error_m,
            speed_m_s=float(data.get("speed_m_s", 1.0)),
            altitude_m=float(data.get("altitude_m", 1.5)),
            stats=dict(data.get("stats", {})),
            extra={k: v for k, v in data.items() if k not in _KNOWN_KEYS},
            endurance=_endurance_from_json(data, source),
            reliefs=tuple(_relief_from_json(r, i, by_id, source) for i, r in enumerate(data.get("reliefs", []))),
            separation_m=_separation_from_json(data, source),
        )
    except PlanFileError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise PlanFileError(f"{source}: malformed {FORMAT} file: {type(exc).__name__} {exc}") from None


def _endurance_from_json(data: dict, source: str) -> Endurance | None:
    if data.get("endurance_s") is None:
        return None
    endurance = Endurance(float(data["endurance_s"]), float(data.get("reserve_s", 0.0)))
    if not (math.isfinite(endurance.endurance_s) and math.isfinite(endurance.reserve_s)) or not (
        0.0 <= endurance.reserve_s < endurance.endurance_s
    ):
        raise PlanFileError(f"{source}: need 0 <= reserve_s < endurance_s, not {endurance}")
    return endurance


def _separation_from_json(data: dict, source: str) -> float | None:
    if data.get("separation_m") is None:
        return None
    separation_m = float(data["separation_m"])
    if not (math.isfinite(separation_m) and separation_m >= 0.0):
        raise PlanFileError(f"{source}: separation_m must be a finite number >= 0, not {separation_m}")
    return separation_m


def _relief_from_json(r: dict, i: int, by_id: dict[str, DronePlan], source: str) -> Relief:
    relief = Relief(
        relief=str(r["relief"]),
        relieved=str(r["relieves"]),
        waypoint=int(r["waypoint"]),
        relief_waypoint=int(r["relief_waypoint"]),
        kind=ReliefKind(r["kind"]),
        takeoff_s=float(r["takeoff_s"]),
        handover_s=float(r["handover_s"]),
        approach_waypoint=int(r.get("approach_waypoint", r["relief_waypoint"])),
    )
    for who, k in (
        (relief.relieved, relief.waypoint),
        (relief.relief, relief.relief_waypoint),
        (relief.relief, relief.approach_waypoint),
    ):
        if who not in by_id or not 0 <= k < len(by_id[who].waypoints):
            raise PlanFileError(f"{source}: reliefs[{i}] names unknown ({who}, {k})")
    if not by_id[relief.relieved].lands:
        raise PlanFileError(f"{source}: reliefs[{i}]: {relief.relieved} must land after its last waypoint")
    if relief.approach_waypoint > relief.relief_waypoint:
        raise PlanFileError(f"{source}: reliefs[{i}]: {relief.relief} reaches its stand-off after the post")
    return relief


def read_plan(path: str | Path) -> Plan:
    path = Path(path)
    try:
        data = json_text.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise PlanFileError(f"{path}: cannot read plan: {exc}") from None
    return plan_from_json(data, str(path))


def write_plan(plan: Plan, path: str | Path) -> None:
    Path(path).write_text(json.dumps(plan.to_json(), indent=1) + "\n")
