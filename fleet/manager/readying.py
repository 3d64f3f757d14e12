"""The pre-flight stage's thin I/O: waits until every vehicle is ready to fly, or refuses.

    await_ready(fleet, starts, firmware=..., frame=..., timeout_s=90, limits=..., show=print,
                altitude_m=..., accept_radius_m=..., position_error_m=..., set_failsafes=False)

Every vehicle (spares too) is checked with `preflight.preflight_problems` until all pass, and
its parameters that the firmware strategy names are read once (PARAM_REQUEST_READ) and judged
by `preflight.parameter_problems` (PX4: NAV_ACC_RAD, MIS_TAKEOFF_ALT, RTL_RETURN_ALT against
the flight altitude and waypoint radius; ArduCopter: WP_RADIUS_M, or WPNAV_RADIUS in cm before
4.7; either autopilot's waypoint radius no wider than the plan's position error M when M > 0)
and its failsafe actions (`mavlink_io.failsafes`: refused when one flies home, through the
walls; with `set_failsafes` each such one is set to land by PARAM_SET, then read back).
While one is not ready, it is asked for what the
checks read: HOME_POSITION while home is unknown,
its arming mode (ArduPilot: GUIDED, whose pre-arm checks are the ones that matter) and its
failing checks (MAV_CMD_RUN_PREARM_CHECKS, answered with "PreArm: ..." STATUSTEXTs). A vehicle
that keeps a mistake for `settle_s` is refused at once; otherwise the refusal comes when
`timeout_s` runs out, each vehicle with our reasons and the autopilot's own.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from fleet.errors import PreflightRefused
from fleet.manager.preflight import (
    PreflightLimits,
    Problem,
    autopilot_reasons,
    format_refusal,
    parameter_problems,
    point_plan_note,
    preflight_problems,
)
from fleet.manager.vehicles import Fleet
from fleet.manager.warmup import WarmupLines, check_names
from mavlink_io.command import CommandSender
from mavlink_io.failsafes import Failsafe
from mavlink_io.firmware import Autopilot, firmware_for
from mavlink_io.mission_item import MavCmd
from mavlink_io.params import ParamRead, ParamWrite
from mavlink_io.telemetry import VehicleState
from missions.mission import Firmware
from planner.floors.geodesy import LocalFrame

HOME_POSITION = 242
_ASK_HOME_S = 1.0
_ASK_MODE_S = 2.0
_ASK_CHECKS_S = 5.0


@dataclass(frozen=True)
class Readiness:
    """One vehicle in the pre-flight stage, as `await_ready` last saw it (its `watch` hook)."""

    drone: str
    position_xy: tuple[float, float] | None  # plan-local metres, None until its first fix
    alt_m: float | None  # above home
    problems: tuple[str, ...]  # our reasons it may not start yet (empty: ready)
    autopilot: tuple[str, ...]  # the checks its own pre-arm texts name ("EKF", "position estimate")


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
    position_error_m: float = 0.0,
    set_failsafes: bool = False,
    settle_s: float = 5.0,
    watch: Callable[[Mapping[str, Readiness]], None] | None = None,
) -> None:
    """Returns once every drone of `starts` (drone -> the plan point it must be near) passes,
    its parameters fit for a flight at `altitude_m` with waypoints reached within
    `accept_radius_m` and a plan at `position_error_m`, its failsafes landing rather than
    flying home (`set_failsafes`: set so, then read back); `PreflightRefused` with the report
    otherwise. A warming-up vehicle's pre-arm texts are told as one line each time what it
    waits for changes; `watch` is given every vehicle's `Readiness` at each check."""
    end = time.monotonic() + timeout_s
    asked: dict[tuple[str, str], float] = {}
    warmup = WarmupLines(show)
    reads: dict[str, _Reads] = {}
    mistaken_since: dict[str, float] = {}
    while True:
        problems: dict[str, list[Problem]] = {}
        for drone, start_xy in starts.items():
            state = fleet.state(drone)
            problems[drone] = preflight_problems(
                state, firmware=firmware, start_xy=start_xy, position_xy=_local(state, frame), limits=limits
            ) + _parameters(fleet, drone, reads, altitude_m, accept_radius_m, position_error_m, set_failsafes, show)
            if problems[drone] and state is not None and state.link_ok:
                _ask(fleet, drone, state, asked)
                warmup.tell(drone, autopilot_reasons(state, fleet.session(drone).link.clock()))
        if watch is not None:
            watch({d: _readiness(fleet, d, found, frame) for d, found in problems.items()})
        now = time.monotonic()
        for drone, found in problems.items():
            if any(not p.waiting for p in found):
                mistaken_since.setdefault(drone, now)
            else:
                mistaken_since.pop(drone, None)
        if not any(problems.values()):
            if position_error_m <= 0:
                notes = {n for r in reads.values() if (n := point_plan_note(r.firmware, r.values)) is not None}
                for note in sorted(notes):
                    show(note)
            show(f"pre-flight checks passed for all {len(problems)} vehicles")
            return
        if now >= end or any(now - t >= settle_s for t in mistaken_since.values()):
            reasons = {d: autopilot_reasons(fleet.state(d), fleet.session(d).link.clock()) for d in problems}
            raise PreflightRefused("\n".join(format_refusal(problems, reasons)))
        fleet.step(0.05)
        for gcs in fleet.sessions.values():
            for m in [m for m in gcs.link.machines if isinstance(m, CommandSender) and m.done]:
                gcs.link.remove(m)


class _Reads:
    """One vehicle's parameter reads: its firmware's names and failsafes, then the older names
    of those it did not answer for; with `set_failsafes`, then PARAM_SET of each failsafe that
    flies home to its indoor value, and a read back of those (`set_problems`: what did not take)."""

    def __init__(
        self,
        fleet: Fleet,
        drone: str,
        firmware: Autopilot,
        sysid: int,
        *,
        set_failsafes: bool,
        show: Callable[[str], None],
    ):
        self.fleet, self.drone, self.firmware, self.sysid = fleet, drone, firmware, sysid
        self.values: dict[str, float] = {}
        self.missing: list[str] = []
        self.set_problems: list[str] = []
        self._show = show
        self._set_failsafes = set_failsafes
        self._older: dict[str, str] = {}  # older name -> the name it stands for
        self._optional = {f.name for f in firmware.failsafes}  # not answered for: not judged
        self._write: ParamWrite | None = None
        self._set: dict[str, Failsafe] = {}  # written, being read back
        names = (*firmware.checked_parameters, *(f.name for f in firmware.failsafes))
        self._read: ParamRead | None = self._start(names)

    def _start(self, names) -> ParamRead:
        read = ParamRead((self.sysid, 1), names, bytewise=self.firmware.param_bytewise)
        self.fleet.session(self.drone).link.add(read)
        return read

    @property
    def done(self) -> bool:
        """Steps the reads and writes; True once every name was answered under one of its
        names, or not at all, and the failsafes to set were set and read back."""
        if self._write is not None:
            if not self._write.done:
                return False
            self.fleet.session(self.drone).link.remove(self._write)
            self._write, self._read = None, self._start(tuple(self._set))
        read = self._read
        if read is None:
            return True
        if not read.done:
            return False
        self.fleet.session(self.drone).link.remove(read)
        if self._set:
            self._read = None
            self._check_set(read)
            return True
        for name, value in read.values.items():
            new = self._older.get(name)
            if new is None:
                self.values[name] = value
            else:  # in the new name's units
                self.values[new] = value * self.firmware.older_names[new][1]
        older = {self.firmware.older_names[n][0]: n for n in read.missing if n in self.firmware.older_names}
        unanswered = [n for n in read.missing if n not in self.firmware.older_names and n not in self._optional]
        self.missing += [self._older.get(n, n) for n in unanswered]
        self._older, self._read = older, (self._start(tuple(older)) if older else None)
        if self._read is None and self._set_failsafes:
            self._set_returning()
        return self._read is None and self._write is None

    def _set_returning(self) -> None:
        """PARAM_SET of each failsafe that flies home, to its indoor value."""
        read = self.values
        self._set = {f.name: f for f in self.firmware.failsafes if f.name in read and int(read[f.name]) in f.returns}
        if self._set:
            wanted = {n: (float(f.indoor), f.param_type) for n, f in self._set.items()}
            self._write = ParamWrite((self.sysid, 1), wanted, bytewise=self.firmware.param_bytewise)
            self.fleet.session(self.drone).link.add(self._write)

    def _check_set(self, read: ParamRead) -> None:
        """Compares the read back with what was set."""
        for name, f in self._set.items():
            was, now = self.values[name], read.values.get(name)
            if now is not None and int(now) == f.indoor:
                self._show(f"{self.drone}: set {name} {was:g} ({f.meaning(was)}) -> {f.indoor} ({f.meaning(f.indoor)})")
                self.values[name] = now
            else:
                said = "no answer" if now is None else f"{now:g}"
                self.set_problems.append(f"{name}: set to {f.indoor} ({f.meaning(f.indoor)}), reads back {said}")
        self._set = {}


def _parameters(
    fleet: Fleet,
    drone: str,
    reads: dict[str, _Reads],
    altitude_m: float,
    accept_radius_m: float,
    position_error_m: float,
    set_failsafes: bool,
    show: Callable[[str], None],
) -> list[Problem]:
    """Reads the parameters the vehicle's firmware wants checked (once, from its first
    heartbeat on; with `set_failsafes` sets those that would fly home), then judges them."""
    state = fleet.state(drone)
    if state is None or not state.link_ok:
        return []
    read = reads.get(drone)
    if read is None:
        read = reads[drone] = _Reads(
            fleet, drone, firmware_for(state.autopilot), state.sysid, set_failsafes=set_failsafes, show=show
        )
    if not read.done:
        return [Problem("parameters not read yet", True)]
    return [Problem(text, False) for text in read.set_problems] + parameter_problems(
        read.firmware,
        read.values,
        read.missing,
        altitude_m=altitude_m,
        accept_radius_m=accept_radius_m,
        position_error_m=position_error_m,
    )


def _readiness(fleet: Fleet, drone: str, problems: list[Problem], frame: LocalFrame) -> Readiness:
    state = fleet.state(drone)
    reasons = autopilot_reasons(state, fleet.session(drone).link.clock()) if problems else []
    alt_m = None if state is None else state.alt_rel_m
    texts = tuple(p.text for p in problems)
    return Readiness(drone, _local(state, frame), alt_m, texts, check_names(reasons))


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
