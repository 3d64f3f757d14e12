"""Plans built in code for the fleet manager's tests (the planner makes no guard holds yet)."""

from __future__ import annotations

from missions.build import build_missions
from missions.mission_map import MissionMap
from planner.floors.floorplan import floor_from_rings
from planner.floors.geodesy import GeoOrigin
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint

# fleet sim's default home (vehicle 1); vehicle i is 3 m further east
ORIGIN = GeoOrigin(-35.363262, 149.165237, 584.0)
CELL_M = 0.5


def ring_plan(guard_waits_for: int = 2, speed_m_s: float = 5.0) -> Plan:
    """A 40 m square ring corridor, 8 m wide, round a 24 m block. d1 sweeps (4,4) -> (36,4) ->
    (36,36); d2 guards the left and bottom legs from (4,4) until d1 has reached its waypoint
    `guard_waits_for`, then flies to (20,4)."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 40), (0, 40)], [[(8, 8), (32, 8), (32, 32), (8, 32)]])
    d1 = DronePlan("d1", (Waypoint(4, 4), Waypoint(36, 4), Waypoint(36, 36)))
    d2 = DronePlan("d2", (Waypoint(4, 4, (WaitFor("d1", guard_waits_for),)), Waypoint(20, 4)))
    return Plan(floor, (d1, d2), origin=ORIGIN, speed_m_s=speed_m_s, altitude_m=3.0)


def mission_map(plan: Plan) -> MissionMap:
    return build_missions(plan, plan.origin)[1]


def waypoints(plan: Plan) -> dict[str, list[tuple[float, float]]]:
    return {d.id: [(w.x, w.y) for w in d.waypoints] for d in plan.drones}


def write_outdir(outdir, plan: Plan, firmware: str = "ardupilot") -> None:
    """plan.json and missions/ as `fleet plan --origin` writes them."""
    from missions.export import write_missions
    from planner.plan_file import write_plan

    outdir.mkdir(parents=True, exist_ok=True)
    write_plan(plan, outdir / "plan.json")
    write_missions(plan, outdir, origin=plan.origin, firmware=firmware)


# the mocks' boot warm-up in the tests (SITL's, fleet sim's default, is 41.5 s)
WARMUP_S = 3.0


def sim_vehicles(n: int, *, east_m: float = 0.0, north_m: float = 0.0, px4: bool = False, **changes):
    """`n` realistic mock ArduCopters (fleet sim's defaults but a warm-up of WARMUP_S; `px4`:
    PX4's) on ephemeral TCP ports, homes 3 m apart eastward from the plan origin (plus
    `east_m`, and `north_m` north of it); `changes` go to their `CopterConfig`."""
    from mavlink_io.mock.copter import CopterConfig
    from mavlink_io.mock.flight import Geo
    from mavlink_io.mock.runner import SimVehicle

    geo = Geo(ORIGIN.lat_deg, ORIGIN.lon_deg)
    out = []
    for i in range(n):
        lat, lon = geo.to_latlon(north_m, east_m + 3.0 * i)
        make = CopterConfig.px4 if px4 else (lambda sysid, **kw: CopterConfig(sysid=sysid, **kw))
        if not px4:
            changes.setdefault("position_ready_after_s", WARMUP_S)
        out.append(
            SimVehicle(make(i + 1, home_lat_deg=lat, home_lon_deg=lon, home_alt_msl_m=ORIGIN.alt_m, **changes), 0)
        )
    return out


def vehicles_on_starts(plan: Plan, origin: GeoOrigin = ORIGIN):
    """One mock ArduCopter per drone of `plan`, homed exactly on its waypoint 0 (of a plan
    whose local frame is round `origin`)."""
    from mavlink_io.mock.copter import CopterConfig
    from mavlink_io.mock.runner import SimVehicle
    from planner.floors.geodesy import LocalFrame

    frame = LocalFrame(origin)
    out = []
    for i, d in enumerate(plan.drones):
        lon, lat = frame.to_geo(d.waypoints[0].x, d.waypoints[0].y)
        out.append(
            SimVehicle(
                CopterConfig(
                    sysid=i + 1,
                    home_lat_deg=float(lat),
                    home_lon_deg=float(lon),
                    home_alt_msl_m=origin.alt_m,
                    position_ready_after_s=WARMUP_S,
                ),
                0,
            )
        )
    return out


def targets(sim, drones=("d1", "d2")):
    from missions.upload import Target

    return [Target(d, f"tcp:127.0.0.1:{r.tcp_address[1]}") for d, r in zip(drones, sim.runners)]


def abort_when_halted(outdir, sim, options, show=lambda line: None):
    """`run_search` on `sim`'s d1 and d2, the operator aborting as soon as the run halts and
    waits for them; `show` sees every printed line first."""
    import threading

    from fleet.manager.events import Operator, OperatorAction
    from fleet.manager.live import run_search

    halted = threading.Event()

    def watch(line: str) -> None:
        show(line)
        if line.startswith("waiting for the operator"):
            halted.set()

    abort = [Operator(OperatorAction.ABORT)]
    return run_search(outdir, targets(sim), options, show=watch, operator=lambda: abort if halted.is_set() else [])
