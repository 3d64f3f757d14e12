"""`mission_map.json`: plan waypoints -> vehicle mission seq numbers, and the guard holds.

The fleet manager follows progress with it (MISSION_ITEM_REACHED / MISSION_CURRENT carry the
vehicle seq) and releases a hold by setting the current item to `Hold.resume_seq` once every
`wait_for` event happened. All seq numbers are the vehicle's (ArduPilot counts home as seq 0).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from missions.errors import MissionInputError
from missions.json_lines import Path as JsonPath
from missions.json_lines import line_of, read_json, value_lines
from missions.mission import End, Firmware
from planner.floors.geodesy import GeoOrigin
from planner.plan_file import WaitFor

FORMAT = "labyrinth-mission-map/1"
FILENAME = "mission_map.json"


@dataclass(frozen=True)
class Hold:
    """At plan waypoint `waypoint` the drone loiters at item `seq` until released."""

    waypoint: int
    seq: int
    resume_seq: int
    wait_for: tuple[WaitFor, ...]


@dataclass(frozen=True)
class Launch:
    """A spare relieving `relieves` at its waypoint `waypoint`: it takes off once the search has
    run `after_s` (nominal) and `relieves` is no more than `transit_s` (its flight there) from
    that point along its route, so that a relieved drone running late does not keep its relief
    waiting on its battery."""

    after_s: float
    relieves: str
    waypoint: int
    transit_s: float


@dataclass(frozen=True)
class DroneMap:
    """`reach_seq[k]`: the NAV_WAYPOINT item that reaches plan waypoint k; a spare relieving
    a teammate takes off as its `launch` says; a drone relieved (`lands`) lands once its last
    hold is released."""

    drone: str
    mission_count: int
    reach_seq: tuple[int, ...]
    holds: tuple[Hold, ...]
    end_seq: int
    waypoints_file: str
    plan_file: str
    launch: Launch | None = None
    lands: bool = False

    def hold_at(self, waypoint: int) -> Hold | None:
        return next((h for h in self.holds if h.waypoint == waypoint), None)

    def waypoint_of_seq(self, seq: int) -> int | None:
        """The plan waypoint reached at vehicle item `seq`, None if `seq` reaches none."""
        try:
            return self.reach_seq.index(seq)
        except ValueError:
            return None


@dataclass(frozen=True)
class MissionMap:
    firmware: Firmware
    end: End
    origin: GeoOrigin
    altitude_m: float
    speed_m_s: float
    drones: tuple[DroneMap, ...]

    def drone(self, drone_id: str) -> DroneMap:
        for d in self.drones:
            if d.drone == drone_id:
                return d
        raise KeyError(drone_id)

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "firmware": self.firmware.value,
            "end": self.end.value,
            "origin": self.origin.to_json(),
            "altitude_m": self.altitude_m,
            "speed_m_s": self.speed_m_s,
            "drones": [
                {
                    "id": d.drone,
                    "mission_count": d.mission_count,
                    "reach_seq": list(d.reach_seq),
                    "holds": [
                        {
                            "waypoint": h.waypoint,
                            "seq": h.seq,
                            "resume_seq": h.resume_seq,
                            "wait_for": [{"drone": w.drone, "waypoint": w.waypoint} for w in h.wait_for],
                        }
                        for h in d.holds
                    ],
                    "end_seq": d.end_seq,
                    "files": {"waypoints": d.waypoints_file, "plan": d.plan_file},
                    **({"launch": vars(d.launch)} if d.launch else {}),
                    **({"lands": True} if d.lands else {}),
                }
                for d in self.drones
            ],
        }


def mission_map_from_json(data: dict, source: str = FILENAME, lines: dict[JsonPath, int] | None = None) -> MissionMap:
    """Parse a decoded mission map; MissionInputError names the bad field (and its line, given
    the `value_lines` of the text)."""
    lines = lines or {}
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise MissionInputError(f"not a {FORMAT} file", source=source, line=line_of(lines, "format"), field="format")
    field = "format"
    try:
        field = "firmware"
        firmware = Firmware(data["firmware"])
        field = "end"
        end = End(data["end"])
        field = "origin"
        origin = GeoOrigin.from_json(data["origin"])
        field = "altitude_m"
        altitude_m = float(data["altitude_m"])
        field = "speed_m_s"
        speed_m_s = float(data["speed_m_s"])
        drones = []
        for i, d in enumerate(data["drones"]):
            field = f"drones[{i}]"
            holds = tuple(
                Hold(
                    int(h["waypoint"]),
                    int(h["seq"]),
                    int(h["resume_seq"]),
                    tuple(WaitFor(str(w["drone"]), int(w["waypoint"])) for w in h["wait_for"]),
                )
                for h in d["holds"]
            )
            drones.append(
                DroneMap(
                    str(d["id"]),
                    int(d["mission_count"]),
                    tuple(int(s) for s in d["reach_seq"]),
                    holds,
                    int(d["end_seq"]),
                    str(d["files"]["waypoints"]),
                    str(d["files"]["plan"]),
                    _launch(d.get("launch")),
                    bool(d.get("lands", False)),
                )
            )
    except (KeyError, TypeError, ValueError) as exc:
        raise MissionInputError(
            f"malformed: {type(exc).__name__} {exc}", source=source, line=line_of(lines, field), field=field
        ) from None
    return MissionMap(firmware, end, origin, altitude_m, speed_m_s, tuple(drones))


def _launch(data: dict | None) -> Launch | None:
    if data is None:
        return None
    return Launch(float(data["after_s"]), str(data["relieves"]), int(data["waypoint"]), float(data["transit_s"]))


def write_mission_map(mission_map: MissionMap, path: str | Path) -> None:
    Path(path).write_text(json.dumps(mission_map.to_json(), indent=1) + "\n")


def read_mission_map(path: str | Path) -> MissionMap:
    path = Path(path)
    data, text = read_json(path)
    return mission_map_from_json(data, str(path), value_lines(text))
