"""The pre-flight stage's thin I/O: waits until every vehicle is ready to fly, or refuses.

    await_ready(fleet, starts, firmware=..., frame=..., timeout_s=90, limits=..., show=print,
                altitude_m=..., accept_radius_m=...)

Every vehicle (spares too) is checked with `preflight.preflight_problems` until all pass, and
its parameters that the firmware strategy names are read once (PARAM_REQUEST_READ) and judged
by `preflight.parameter_problems` (PX4: NAV_ACC_RAD, MIS_TAKEOFF_ALT, RTL_RETURN_ALT against
the flight altitude and waypoint radius). While one is not ready, it is asked for what the
checks read: HOME_POSITION while home is unknown,
its arming mode (ArduPilot: GUIDED, whose pre-arm checks are the ones that matter) and its
failing checks (MAV_CMD_RUN_PREARM_CHECKS, answered with "PreArm: ..." STATUSTEXTs). A vehicle
that keeps a mistake for `settle_s` is refused at once; otherwise the refusal comes when
`timeout_s` runs out, each vehicle with our reasons and the autopilot's own.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

from fleet.errors import PreflightRefused
from fleet.manager.preflight import (
    PreflightLimits,
    Problem,
    autopilot_reasons,
    format_refusal,
    parameter_problems,
    preflight_problems,
)
from fleet.manager.vehicles import Fleet
from fleet.manager.warmup import WarmupLines
from mavlink_io.command import CommandSender
from mavlink_io.firmware import firmware_for
from mavlink_io.mission_item import MavCmd
from mavlink_io.params import ParamRead
from mavlink_io.telemetry import VehicleState
from missions.mission import Firmware
from planner.floors.geodesy import LocalFrame

HOME_POSITION = 242
_ASK_HOME_S = 1.0
_ASK_MODE_S = 2.0
_ASK_CHECKS_S = 5.0


def await_ready(
    fleet: Fleet,
    starts: Mapping[str, tuple[float, float]],
    *,
    firmware: Firmware,
    frame: LocalFrame,
    timeout_s: float,
    limits: PreflightLimits,
    show: Callable[[str], None],
    altitude_m: float,
    accept_radius_m: float,
    settle_s: float = 5.0,
) -> None:
    """Returns once every drone of `starts` (drone -> the plan point it must be near) passes,
    its parameters fit for a flight at `altitude_m` with waypoints reached within
    `accept_radius_m`; `PreflightRefused` with the report otherwise. A warming-up vehicle's
    pre-arm texts are told as one line each time what it waits for changes."""
    end = time.monotonic() + timeout_s
    asked: dict[tuple[str, str], float] = {}
    warmup = WarmupLines(show)
    reads: dict[str, ParamRead] = {}
    mistaken_since: dict[str, float] = {}
    while True:
        problems: dict[str, list[Problem]] = {}
        for drone, start_xy in starts.items():
            state = fleet.state(drone)
            problems[drone] = preflight_problems(
                state, firmware=firmware, start_xy=start_xy, position_xy=_local(state, frame), limits=limits
            ) + _parameters(fleet, drone, reads, altitude_m, accept_radius_m)
            if problems[drone] and state is not None and state.link_ok:
                _ask(fleet, drone, state, asked)
                warmup.tell(drone, autopilot_reasons(state, fleet.session(drone).link.clock()))
        now = time.monotonic()
        for drone, found in problems.items():
            if any(not p.waiting for p in found):
                mistaken_since.setdefault(drone, now)
            else:
                mistaken_since.pop(drone, None)
        if not any(problems.values()):
            show(f"pre-flight checks passed for all {len(problems)} vehicles")
            return
        if now >= end or any(now - t >= settle_s for t in mistaken_since.values()):
            reasons = {d: autopilot_reasons(fleet.state(d), fleet.session(d).link.clock()) for d in problems}
            raise PreflightRefused("\n".join(format_refusal(problems, reasons)))
        fleet.step(0.05)
        for gcs in fleet.sessions.values():
            for m in [m for m in gcs.link.machines if isinstance(m, CommandSender) and m.done]:
                gcs.link.remove(m)


def _parameters(
    fleet: Fleet, drone: str, reads: dict[str, ParamRead], altitude_m: float, accept_radius_m: float
) -> list[Problem]:
    """Reads the parameters the vehicle's firmware wants checked (once, from its first
    heartbeat on), then judges them."""
    state = fleet.state(drone)
    if state is None or not state.link_ok:
        return []
    firmware = firmware_for(state.autopilot)
    read = reads.get(drone)
    if read is None:
        names = firmware.checked_parameters
        read = reads[drone] = ParamRead((state.sysid, 1), names, bytewise=firmware.param_bytewise)
        fleet.session(drone).link.add(read)
    if not read.done:
        return [Problem("parameters not read yet", True)]
    fleet.session(drone).link.remove(read)
    return parameter_problems(
        firmware, read.values, read.missing, altitude_m=altitude_m, accept_radius_m=accept_radius_m
    )


def _local(state: VehicleState | None, frame: LocalFrame) -> tuple[float, float] | None:
    if state is None or state.lat_deg is None or state.lon_deg is None:
        return None
    x, y = frame.to_local(state.lon_deg, state.lat_deg)
    return (float(x), float(y))


def _ask(fleet: Fleet, drone: str, state: VehicleState, asked: dict[tuple[str, str], float]) -> None:
    """Asks a vehicle that is not ready yet for what the checks read, each now and then."""
    gcs = fleet.session(drone)
    fw = gcs.firmware(state.sysid)
    now = time.monotonic()
    wanted: list[tuple[str, float, int, tuple[float, ...]]] = []
    if state.home_lat_deg is None:
        wanted.append(("home", _ASK_HOME_S, MavCmd.REQUEST_MESSAGE, (HOME_POSITION,)))
    if not state.armed and fw.arming_intent is not None and state.mode != fw.mode_for(fw.arming_intent):
        wanted.append(("mode", _ASK_MODE_S, MavCmd.DO_SET_MODE, fw.mode_args(fw.mode_for(fw.arming_intent))))
    elif fw.runs_prearm_checks and not state.armed:
        wanted.append(("checks", _ASK_CHECKS_S, MavCmd.RUN_PREARM_CHECKS, ()))
    for what, every_s, command, params in wanted:
        if now >= asked.get((drone, what), 0.0):
            asked[(drone, what)] = now + every_s
            gcs.link.add(CommandSender((state.sysid, 1), command, params, own_sysid=gcs.sysid, retries=0))
