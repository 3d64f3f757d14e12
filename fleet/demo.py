"""`fleet demo`'s built-in defaults and mock fleet: a bundled floor that needs a team, planned
with a fixed origin, flown live against in-process mock copters on loopback TCP.

    choice = plan_demo(outdir, floor=None, drones=None, show=print)   # DemoPlan
    with demo_fleet(choice.outcome.plan, outdir, speedup=20, ardupilot=None, show=print) as targets:
        run_search(outdir, targets, ...)       # mock copters; with `ardupilot` (find_sitl()) real SITL
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

from fleet.plan_first import plan_outdir
from fleet.sitl import SitlFleet, find_ardupilot, find_launcher
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import Simulation, SimVehicle
from missions.outdir import Outdir
from missions.upload import Target
from planner.errors import EnduranceError, NoPlanError, PlanningTimeout
from planner.floors.geodesy import GeoOrigin, LocalFrame
from planner.plan_file import Endurance, Plan
from planner.planning import PlanOptions, PlanOutcome

# the bundled floors, package data (fleet/data/README.md): found the same from a checkout and an install
DATA = Path(str(resources.files("fleet") / "data"))
# a 24.6 x 16.5 m hall with 4 racks (holes: one drone never clears it) and an office wing
DEFAULT_FLOOR = DATA / "warehouse-1-07.json"
# a HouseExpo kitchen and living room without holes (MIT notice beside it): one drone clears it
# for drones anywhere within 0.3 m of their points, the fallback when no team plan comes in time
FALLBACK_FLOOR = DATA / "houseexpo" / "1f99717550c31ae321ca2313edceedcc.json"
# fleet sim's default home (ArduPilot SITL's CMAC)
DEMO_ORIGIN = GeoOrigin(-35.363262, 149.165237, 584.0)
TEAM_TIME_LIMIT_S = 30.0
FALLBACK_TIME_LIMIT_S = 30.0  # the fallback floor plans in about 2 s at 0.3 m
# the waypoint radius of the mocks and of the manager: within the default position error
# (0.3 m), as the pre-flight check asks of a plan at that error
ACCEPT_RADIUS_M = 0.2
# on SITL: the copters' WP_RADIUS_M (sitl_configs/ardupilot/labyrinth-copter.parm)
SITL_ACCEPT_RADIUS_M = 0.3


@dataclass(frozen=True)
class DemoPlan:
    floor: Path
    outcome: PlanOutcome
    written: tuple[Path, ...]
    fallback_reason: str | None  # why the single-drone fallback floor was planned instead


def plan_demo(
    outdir: Path,
    *,
    floor: Path | None = None,
    drones: int | None = None,
    time_limit_s: float = TEAM_TIME_LIMIT_S,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
    endurance: Endurance | None = None,
    spares_at: tuple[float, float] | None = None,
    separation_m: float | None = None,
    show: Callable[[str], None] = print,
) -> DemoPlan:
    """Plans `floor` (default DEFAULT_FLOOR) for `drones` (None: auto) seeing within
    `sensor_range_m` (None: unlimited), robust to `position_error_m`, into `outdir`. Only for
    the default floor, no plan with these drones within `time_limit_s` (NoPlanError,
    PlanningTimeout) gives way to FALLBACK_FLOOR with one drone (and the same range and error).
    With an `endurance`, spares from `spares_at` relieve the drones `separation_m` apart (`planner.endurance`)."""
    path = Path(floor) if floor is not None else DEFAULT_FLOOR
    options = PlanOptions(
        drones=drones,
        origin=DEMO_ORIGIN,
        time_limit_s=time_limit_s,
        sensor_range_m=sensor_range_m,
        position_error_m=position_error_m,
        endurance=endurance,
        spares_at=spares_at,
        separation_m=separation_m,
    )
    sensing = "" if sensor_range_m is None else f", sensor range {sensor_range_m:g} m"
    show(f"planning {path} ({'auto' if drones is None else drones} drones{sensing}, limit {time_limit_s:g} s)")
    try:
        outcome, written = plan_outdir(path, outdir, options)
        return DemoPlan(path, outcome, tuple(written), None)
    except (NoPlanError, PlanningTimeout) as exc:
        if floor is not None or isinstance(exc, EnduranceError):  # the endurance asked for: no fallback
            raise
        reason = f"no team plan for {path.name}: {exc}"
    show(f"{reason}; falling back to the single-drone floor {FALLBACK_FLOOR}")
    options = replace(options, drones=1, time_limit_s=FALLBACK_TIME_LIMIT_S)
    outcome, written = plan_outdir(FALLBACK_FLOOR, outdir, options)
    return DemoPlan(FALLBACK_FLOOR, outcome, tuple(written), reason)


def demo_vehicles(plan: Plan, origin: GeoOrigin = DEMO_ORIGIN) -> list[SimVehicle]:
    """One ArduCopter-like mock per plan drone, sysids 1..N in plan order, each at home on its
    waypoint 0 (the plan's start), on an ephemeral loopback TCP port."""
    frame = LocalFrame(origin)
    out = []
    for i, d in enumerate(plan.drones):
        lon, lat = frame.to_geo(d.waypoints[0].x, d.waypoints[0].y)
        cfg = CopterConfig(
            sysid=i + 1,
            home_lat_deg=float(lat),
            home_lon_deg=float(lon),
            home_alt_msl_m=origin.alt_m,
            accept_radius_m=ACCEPT_RADIUS_M,
        )
        out.append(SimVehicle(cfg, 0))
    return out


def demo_targets(plan: Plan, sim: Simulation) -> list[Target]:
    """The manager's link to each plan drone's mock (as `demo_vehicles` ordered them)."""
    return [Target(d.id, f"tcp:127.0.0.1:{_tcp_port(r)}") for d, r in zip(plan.drones, sim.runners)]


def _tcp_port(runner) -> int:
    address = runner.tcp_address
    if address is None:
        raise ValueError("a demo mock serves TCP")
    return address[1]


def find_sitl() -> Path:
    """The ArduPilot folder with a built SITL copter, after checking the launcher is here too;
    `fleet.sitl.SitlUnavailable` (one line: what is missing and where it looked) otherwise."""
    ardupilot = find_ardupilot()
    find_launcher()
    return ardupilot


@contextmanager
def demo_fleet(
    plan: Plan, outdir: Path, *, speedup: float, ardupilot: Path | None, show: Callable[[str], None]
) -> Iterator[list[Target]]:
    """The demo's copters, one per plan drone, each at home on its waypoint 0, for as long as
    the block runs: mock ArduCopters in this process, or (`ardupilot`) real SITL copters started
    by the project's launcher into OUTDIR/sitl, stopped at the end."""
    if ardupilot is None:
        vehicles = demo_vehicles(plan)
        with Simulation(vehicles, speedup=speedup) as sim:
            targets = demo_targets(plan, sim)
            for t, v in zip(targets, vehicles):
                show(f"{t.drone}: mock copter sysid {v.config.sysid} on {t.connection}")
            yield targets
        return
    o = DEMO_ORIGIN
    drones = [d.id for d in plan.drones]
    home = f"{o.lat_deg},{o.lon_deg},{o.alt_m},0"
    with SitlFleet.launch(
        ardupilot, drones, Outdir(outdir).sitl, home=home, homes_dir=Outdir(outdir).missions, speedup=speedup
    ) as sitl:
        for t in sitl.targets:
            show(f"{t.drone}: ArduCopter SITL on {t.connection} (speed-up {speedup:g}, log in {outdir / 'sitl'})")
        yield sitl.targets
