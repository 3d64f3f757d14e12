"""From a `pursuit-plan/1` to one mission per drone, and the map of its seq numbers.

Each drone's items: (ArduPilot: home at seq 0,) NAV_TAKEOFF at its first waypoint to the plan
altitude, DO_CHANGE_SPEED to the plan speed, then a NAV_WAYPOINT for every plan waypoint
(waypoint 0 included, so every plan waypoint has exactly one item that reaches it), followed by
NAV_LOITER_UNLIM at every waypoint with a non-empty `wait_for` (a guard hold), and finally the
end: LOITER_UNLIM (hold), NAV_LAND or NAV_RETURN_TO_LAUNCH; a drone relieved by a spare
(`DronePlan.lands`) holds its post until its relief stands by, then lands at its last waypoint
whatever the end (a spare's mission is like any other: take-off at the spares' pad, its
transit, its hold or its legs; the map gives its `launch`). Waypoints after the first carry a
hold time (`DWELL_S` by default): the guarantee needs each drone really at its waypoints, and
an autopilot that turns as soon as it is inside its acceptance radius may stop short of a
point that peeks round a corner.
"""

from __future__ import annotations

from missions.dwell import DWELL_S
from missions.errors import MissionInputError
from missions.items import (
    ChangeSpeed,
    Home,
    Item,
    Land,
    LoiterUnlimited,
    Position,
    ReturnToLaunch,
    Takeoff,
    Waypoint,
)
from missions.mission import End, Firmware, Mission
from missions.mission_map import DroneMap, Hold, Launch, MissionMap
from planner.floors.geodesy import GeoOrigin, LocalFrame
from planner.plan_file import DronePlan, Plan


def _positions(frame: LocalFrame, drone: DronePlan, alt_m: float) -> list[Position]:
    xs = [w.x for w in drone.waypoints]
    ys = [w.y for w in drone.waypoints]
    lons, lats = frame.to_geo(xs, ys)
    return [Position.from_deg(float(lat), float(lon), alt_m) for lat, lon in zip(lats, lons)]


def build_mission(
    drone: DronePlan,
    frame: LocalFrame,
    *,
    altitude_m: float,
    speed_m_s: float,
    firmware: Firmware,
    end: End,
    dwell_s: float = 0.0,
    launch: Launch | None = None,
) -> tuple[Mission, DroneMap]:
    """One drone's mission and its map entry (file names `<drone>.waypoints` / `.plan`); every
    waypoint after the first that is not a guard hold gets a hold of `dwell_s`."""
    points = _positions(frame, drone, altitude_m)
    start = points[0]
    home = Home(Position(start.lat_e7, start.lon_e7, frame.origin.alt_m))
    items: list[Item] = [Takeoff(start), ChangeSpeed(speed_m_s)]
    base = 1 if firmware.has_home_item else 0
    reach: list[int] = []
    holds: list[Hold] = []
    for k, (wp, pos) in enumerate(zip(drone.waypoints, points)):
        reach.append(base + len(items))
        items.append(Waypoint(pos, dwell_s if k > 0 and not wp.wait_for else 0.0))
        if wp.wait_for:
            seq = base + len(items)
            holds.append(Hold(k, seq, seq + 1, wp.wait_for))
            items.append(LoiterUnlimited(pos))
    end_seq = base + len(items)
    last = points[-1]
    if drone.lands:
        items.append(Land(Position(last.lat_e7, last.lon_e7, 0.0)))
    elif end is End.HOLD:
        items.append(LoiterUnlimited(last))
    elif end is End.LAND:
        items.append(Land(Position(last.lat_e7, last.lon_e7, 0.0)))
    elif end is End.RTL:
        items.append(ReturnToLaunch())
    else:
        raise MissionInputError(f"end {end.value}: flown by fleet run, not a mission's own end (hold, land or rtl)")
    mission = Mission(drone.id, firmware, home, tuple(items))
    entry = DroneMap(
        drone.id,
        base + len(items),
        tuple(reach),
        tuple(holds),
        end_seq,
        f"{drone.id}.waypoints",
        f"{drone.id}.plan",
        launch,
        drone.lands,
    )
    return mission, entry


def build_missions(
    plan: Plan,
    origin: GeoOrigin,
    *,
    firmware: Firmware = Firmware.ARDUPILOT,
    end: End = End.HOLD,
    dwell_s: float = DWELL_S,
) -> tuple[tuple[Mission, ...], MissionMap]:
    """Every drone's mission, in plan order, and the mission map; `origin` anchors plan metres."""
    if not dwell_s >= 0:
        raise MissionInputError(f"dwell must be 0 or more seconds, got {dwell_s:g}", field="dwell_s")
    if not plan.altitude_m > 0:
        raise MissionInputError(f"altitude must be positive, got {plan.altitude_m:g}", field="altitude_m")
    if not plan.speed_m_s > 0:
        raise MissionInputError(f"speed must be positive, got {plan.speed_m_s:g}", field="speed_m_s")
    frame = LocalFrame(origin)
    launches = {r.relief: Launch(r.takeoff_s, r.relieved, r.waypoint, r.handover_s - r.takeoff_s) for r in plan.reliefs}
    built = [
        build_mission(
            d,
            frame,
            altitude_m=plan.altitude_m,
            speed_m_s=plan.speed_m_s,
            firmware=firmware,
            end=end,
            dwell_s=dwell_s,
            launch=launches.get(d.id),
        )
        for d in plan.drones
    ]
    mission_map = MissionMap(firmware, end, origin, plan.altitude_m, plan.speed_m_s, tuple(e for _, e in built))
    return tuple(m for m, _ in built), mission_map
