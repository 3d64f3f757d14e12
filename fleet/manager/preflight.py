"""Pre-flight checks: what must hold of each vehicle before the search may start.

`preflight_problems(state, ...)` is a pure function of a telemetry snapshot; the driver keeps
checking until every vehicle passes or its time runs out, then refuses with `format_refusal`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mavlink_io.enums import MavState
from mavlink_io.telemetry import VehicleState
from missions.mission import Firmware


@dataclass(frozen=True)
class PreflightLimits:
    min_battery_pct: int = 50
    max_distance_to_start_m: float = 100.0  # vehicle to its waypoint 0 (wrong vehicle or origin)


def preflight_problems(
    state: VehicleState | None,
    *,
    firmware: Firmware,
    start_xy: tuple[float, float],
    position_xy: tuple[float, float] | None,
    limits: PreflightLimits = PreflightLimits(),
) -> list[str]:
    """Why this vehicle may not start (empty: it may). `position_xy` is its position in the
    plan's local metres, None when unknown."""
    if state is None or not state.link_ok:
        return ["no heartbeat"]
    problems = []
    if Firmware.from_autopilot(state.autopilot) is not firmware:
        problems.append(f"runs autopilot {state.autopilot}, the missions are for {firmware.value}")
    if state.armed:
        problems.append("already armed")
    if state.system_status in (MavState.CRITICAL, MavState.EMERGENCY):
        problems.append(f"system status {MavState(state.system_status).name}")
    elif state.system_status in (MavState.UNINIT, MavState.BOOT, MavState.CALIBRATING):
        problems.append(f"still booting (system status {MavState(state.system_status).name})")
    if state.battery_remaining_pct is None:
        problems.append("battery level unknown")
    elif state.battery_remaining_pct < limits.min_battery_pct:
        problems.append(f"battery {state.battery_remaining_pct}% < {limits.min_battery_pct}%")
    if state.home_lat_deg is None or position_xy is None:
        problems.append("no position estimate or home yet")
    else:
        far = math.dist(position_xy, start_xy)
        if far > limits.max_distance_to_start_m:
            problems.append(
                f"{far:.0f} m from its start waypoint (limit {limits.max_distance_to_start_m:g} m): "
                "wrong vehicle or wrong origin?"
            )
    if state.mode.startswith(("UNKNOWN", "CUSTOM")):
        problems.append(f"mode {state.mode} not understood")
    return problems


def format_refusal(problems: Mapping[str, Sequence[str]]) -> list[str]:
    """The report printed when the run is refused: one line per failing vehicle."""
    bad = {d: p for d, p in problems.items() if p}
    lines = [f"pre-flight checks failed for {len(bad)} of {len(problems)} vehicles; nothing was flown:"]
    lines += [f"  {d}: {'; '.join(p)}" for d, p in bad.items()]
    return lines
