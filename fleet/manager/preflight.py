"""Pre-flight checks: what must hold of each vehicle before the search may start.

`preflight_problems(state, ...)` is a pure function of a telemetry snapshot. Each `Problem` is
either one to wait for (`waiting`: the vehicle is still booting, its estimator warming up, a
report not yet heard) or a mistake waiting will not mend (wrong firmware, far from its start,
battery low). The driver keeps checking until every vehicle passes, refuses at once when a
vehicle keeps a mistake, and refuses when its time runs out, with `format_refusal`: our
reasons and the autopilot's own (its recent "PreArm:" STATUSTEXTs, `autopilot_reasons`).

Readiness is what the firmware strategy (`mavlink_io.firmware`) says the vehicle reports:
for ArduPilot, SYS_STATUS's pre-arm check bit (asked in GUIDED: its checks depend on the mode),
a 3D GPS fix (GPS_RAW_INT) and an EKF with an absolute position (EKF_STATUS_REPORT). A cold
SITL boot takes about 40 s of simulated time to get there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mavlink_io.enums import MavState
from mavlink_io.failsafes import returning_problems
from mavlink_io.firmware import Autopilot, firmware_for
from mavlink_io.telemetry import VehicleState
from missions.mission import Firmware

GPS_FIX_3D = 3
# "PreArm: ..." texts older than this are stale (ArduCopter repeats its report every 30 s)
REASONS_FRESH_S = 35.0
# the texts of one report (every failing check, sent together) arrive within this of each other
REPORT_SPREAD_S = 1.0


@dataclass(frozen=True)
class PreflightLimits:
    min_battery_pct: int = 50
    max_distance_to_start_m: float = 100.0  # vehicle to its waypoint 0 (wrong vehicle or origin)


@dataclass(frozen=True)
class Problem:
    text: str
    waiting: bool  # True: it may pass by itself (booting, warming up); False: a mistake


def preflight_problems(
    state: VehicleState | None,
    *,
    firmware: Firmware,
    start_xy: tuple[float, float],
    position_xy: tuple[float, float] | None,
    limits: PreflightLimits = PreflightLimits(),
) -> list[Problem]:
    """Why this vehicle may not start (empty: it may). `position_xy` is its position in the
    plan's local metres, None when unknown."""
    if state is None or not state.link_ok:
        return [Problem("no heartbeat", True)]
    problems = []
    if Firmware.from_autopilot(state.autopilot) is not firmware:
        problems.append(Problem(f"runs autopilot {state.autopilot}, the missions are for {firmware.value}", False))
    if state.armed:
        problems.append(Problem("already armed", False))
    if state.system_status in (MavState.CRITICAL, MavState.EMERGENCY):
        problems.append(Problem(f"system status {MavState(state.system_status).name}", False))
    elif state.system_status in (MavState.UNINIT, MavState.BOOT, MavState.CALIBRATING):
        problems.append(Problem(f"still booting (system status {MavState(state.system_status).name})", True))
    if state.battery_remaining_pct is None:
        problems.append(Problem("battery level unknown", True))
    elif state.battery_remaining_pct < limits.min_battery_pct:
        problems.append(Problem(f"battery {state.battery_remaining_pct}% < {limits.min_battery_pct}%", False))
    if state.home_lat_deg is None or position_xy is None:
        problems.append(Problem("no position estimate or home yet", True))
    else:
        far = math.dist(position_xy, start_xy)
        if far > limits.max_distance_to_start_m:
            problems.append(
                Problem(
                    f"{far:.0f} m from its start waypoint (limit {limits.max_distance_to_start_m:g} m): "
                    "wrong vehicle or wrong origin?",
                    False,
                )
            )
    if state.mode.startswith(("UNKNOWN", "CUSTOM")):
        problems.append(Problem(f"mode {state.mode} not understood", False))
    return problems + readiness_problems(state)


def readiness_problems(state: VehicleState) -> list[Problem]:
    """What the vehicle itself says keeps it from arming, as its firmware reports it."""
    fw = firmware_for(state.autopilot)
    out = []
    if state.gps_fix_type is not None and state.gps_fix_type < GPS_FIX_3D:
        out.append(f"no 3D GPS fix (GPS_RAW_INT fix_type {state.gps_fix_type})")
    elif state.gps_fix_type is None and fw.reports_readiness:
        out.append("no GPS report yet (GPS_RAW_INT)")
    if fw.ekf_ready_flags is not None:
        flags = state.ekf_flags
        if flags is None:
            out.append("no estimator report yet (EKF_STATUS_REPORT)")
        elif flags & fw.ekf_ready_flags != fw.ekf_ready_flags or flags & fw.ekf_unready_flags:
            out.append(f"estimator has no absolute position yet (EKF_STATUS_REPORT flags {flags:#05x})")
    if state.prearm_ok is False:
        checked_in = f" in {state.mode}" if fw.arming_intent else ""
        out.append(f"pre-arm checks failing{checked_in} (SYS_STATUS)")
    elif state.prearm_ok is None and fw.reports_readiness:
        out.append("no pre-arm check report yet (SYS_STATUS)")
    return [Problem(text, True) for text in out]


def autopilot_reasons(state: VehicleState | None, now: float) -> list[str]:
    """The vehicle's own words about its failing pre-arm checks: the distinct "PreArm:" (and
    "Arm:") STATUSTEXTs of its latest report, if that is recent."""
    if state is None:
        return []
    prefixes = firmware_for(state.autopilot).prearm_text_prefixes
    said = [t for t in state.statustexts if t.text.startswith(prefixes)]
    if not said or now - said[-1].at_s > REASONS_FRESH_S:
        return []
    return list(dict.fromkeys(t.text for t in said if t.at_s >= said[-1].at_s - REPORT_SPREAD_S))


def parameter_problems(
    firmware: Autopilot,
    values: Mapping[str, float],
    missing: Sequence[str],
    *,
    altitude_m: float,
    accept_radius_m: float,
    position_error_m: float = 0.0,
) -> list[Problem]:
    """Why the parameters read from a vehicle (PARAM_REQUEST_READ) would make the mission fail,
    lose its guarantee for a plan at `position_error_m` or fly a failsafe home through the
    walls (empty: they would not); `missing` are those it did not answer for (under any of
    their names). Mistakes all: a parameter does not change by waiting."""
    texts = [f"no answer for parameter {name} (PARAM_REQUEST_READ)" for name in missing]
    texts += firmware.parameter_problems(
        values, altitude_m=altitude_m, accept_radius_m=accept_radius_m, position_error_m=position_error_m
    )
    texts += returning_problems(firmware.failsafes, values)
    return [Problem(text, False) for text in texts]


def point_plan_note(firmware: Autopilot, values: Mapping[str, float]) -> str | None:
    """For a point plan (position error 0): the line saying its waypoint radius is not judged."""
    name = firmware.waypoint_radius_parameter
    if name is None or name not in values:
        return None
    return (
        f"{name} {values[name]:g} m not checked: the plan is a point plan (position_error_m 0), "
        "which promises nothing for drones off its points"
    )


def format_refusal(problems: Mapping[str, Sequence[Problem]], reasons: Mapping[str, Sequence[str]]) -> list[str]:
    """The report printed when the run is refused: one line per failing vehicle, with what the
    autopilot itself said."""
    bad = {d: p for d, p in problems.items() if p}
    lines = [f"pre-flight checks failed for {len(bad)} of {len(problems)} vehicles; nothing was flown:"]
    for d, p in bad.items():
        said = reasons.get(d, ())
        lines.append(
            f"  {d}: {'; '.join(x.text for x in p)}" + (f"; the autopilot says: {' / '.join(said)}" if said else "")
        )
    return lines
