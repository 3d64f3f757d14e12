"""Upload the missions of an output directory to the fleet and verify them by reading back.

For each vehicle: wait for its heartbeat, check its firmware matches the missions' flavour,
upload (retrying while ArduPilot answers NO_SPACE just after boot), download and compare item
by item, and give an autopilot that checks missions after accepting them (PX4) the time to
say it rejects them; then, on ArduPilot, the same for the building's fence (`missions.fence`),
which is then enabled. A transfer lost to timeouts (ours, or the vehicle's: it cancels) starts
again from the beginning, `tries` times in all, and the result says how many it took; one whose
first message went unanswered through its retries is not (the vehicle stopped answering: a
vehicle that asks for item 0 and then never again fails in 10.5 s with the default timeouts).
A vehicle that failed after the upload began gets its mission cleared, so that no vehicle is
left holding a partial or wrong mission that looks like ours, unless it stopped answering.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, ExitStack
from dataclasses import dataclass
from pathlib import Path

from mavlink_io.client import GroundSession
from mavlink_io.enums import MavAutopilot, MavMissionResult, MavParamType
from mavlink_io.errors import LinkTimeout, MavlinkIOError, MissionAckError, MissionTimeout, MissionTransferError
from mavlink_io.mission import MissionTimeouts
from mavlink_io.mission_item import MissionItem, MissionType
from mavlink_io.params import ParamWrite
from mavlink_io.transports import parse_connection
from missions.compare import mission_differences
from missions.errors import MissionInputError
from missions.fence import fence_differences, read_fence
from missions.items import Land, LoiterUnlimited, ReturnToLaunch, Waypoint
from missions.mission import Firmware, Mission
from missions.mission_map import FILENAME as MAP_FILENAME
from missions.mission_map import DroneMap, MissionMap, read_mission_map
from missions.outdir import Outdir
from missions.qgc_plan import read_qgc_plan
from missions.wpl import read_wpl

# A vehicle whose turn comes after the common heartbeat deadline still gets this long (its
# heartbeats may be waiting in the socket; a live vehicle sends one every second).
_HEARTBEAT_FLOOR_S = 2.0
TRANSFER_TRIES = 3  # each transfer lost to timeouts or the vehicle's cancel is started again, this many in all


@dataclass(frozen=True)
class Target:
    """Where a drone's vehicle is: `sysid` None means the one autopilot heard on `connection`."""

    drone: str
    connection: str
    sysid: int | None = None


@dataclass(frozen=True)
class VehicleResult:
    drone: str
    ok: bool
    detail: str
    sysid: int | None = None


def load_missions(outdir: str | Path) -> tuple[MissionMap, dict[str, Mission]]:
    """The mission map of OUTDIR/missions and every drone's `.waypoints`, checked against the
    map and against the drone's `.plan` when there is one (the file an operator may have
    reviewed in QGroundControl must be the mission that flies)."""
    mdir = Outdir(Path(outdir)).missions
    mission_map = read_mission_map(mdir / MAP_FILENAME)
    missions = {}
    for entry in mission_map.drones:
        path = mdir / entry.waypoints_file
        mission = read_wpl(path, firmware=mission_map.firmware, drone=entry.drone)
        if len(mission.to_wire()) != entry.mission_count:
            raise MissionInputError(
                f"holds {len(mission.to_wire())} vehicle items but {MAP_FILENAME} says "
                f"{entry.mission_count}: rewrite both with `fleet missions`",
                source=str(path),
            )
        _check_structure(mission, entry, str(path))
        plan_path = mdir / entry.plan_file
        if plan_path.exists():
            checked = read_qgc_plan(plan_path, drone=entry.drone).mission
            if checked != mission:
                raise MissionInputError(
                    f"differs from {entry.waypoints_file}, which is what would be uploaded: edit one, "
                    "then rewrite both with `fleet missions` (or remove the .plan)",
                    source=str(plan_path),
                )
        missions[entry.drone] = mission
    return mission_map, missions


def _check_structure(mission: Mission, entry: DroneMap, source: str) -> None:
    """The map's seq numbers still point at the items they name (the fleet manager relies on it)."""
    items = mission.vehicle_items
    expect: list[tuple[int, type | tuple[type, ...], str]]
    expect = [(seq, Waypoint, f"reach_seq[{k}]") for k, seq in enumerate(entry.reach_seq)]
    expect += [(h.seq, LoiterUnlimited, f"holds[{i}].seq") for i, h in enumerate(entry.holds)]
    expect.append((entry.end_seq, (LoiterUnlimited, Land, ReturnToLaunch), "end_seq"))
    for seq, kind, name in expect:
        if not (0 <= seq < len(items) and isinstance(items[seq], kind)):
            found = type(items[seq]).__name__ if 0 <= seq < len(items) else "nothing"
            raise MissionInputError(
                f"item {seq} is {found}, but {MAP_FILENAME} {entry.drone}.{name} "
                "says otherwise: rewrite both with `fleet missions`",
                source=source,
            )


def check_targets(mission_map: MissionMap, targets: Sequence[Target]) -> None:
    """Every drone of the map has exactly one vehicle, connections parse, shared links name sysids."""
    known = [d.drone for d in mission_map.drones]
    seen: set[str] = set()
    for t in targets:
        if t.drone not in known:
            raise MissionInputError(
                f"drone {t.drone!r} has no mission (drones: {', '.join(known)})", field="--vehicle/--sysid"
            )
        if t.drone in seen:
            raise MissionInputError(f"drone {t.drone!r} is given twice", field="--vehicle/--sysid")
        seen.add(t.drone)
        parse_connection(t.connection)
    missing = [d for d in known if d not in seen]
    if missing:
        raise MissionInputError(
            f"no vehicle for {', '.join(missing)}: every drone of the plan needs one "
            "(a partial fleet cannot fly the plan)",
            field="--vehicle/--sysid",
        )
    by_connection: dict[str, list[Target]] = {}
    for t in targets:
        by_connection.setdefault(t.connection, []).append(t)
    for conn, group in by_connection.items():
        if len(group) > 1 and any(t.sysid is None for t in group):
            raise MissionInputError(
                f"{len(group)} drones share {conn}: give each a sysid (--sysid ID=N)", field="--sysid"
            )
        sysids = [t.sysid for t in group]
        if len(set(sysids)) != len(sysids):
            raise MissionInputError(f"two drones share sysid on {conn}", field="--sysid")


def _autopilot_on_link(gcs: GroundSession, timeout_s: float) -> int:
    def find() -> int | None:
        for sysid, compid in gcs.vehicles():
            s = gcs.state(sysid, compid)
            if s is not None and s.link_ok and s.autopilot != MavAutopilot.INVALID:
                return sysid
        return None

    if not gcs.link.run_until(lambda: find() is not None, timeout_s):
        raise LinkTimeout("heartbeat", 0, timeout_s)
    sysid = find()
    assert sysid is not None  # run_until just saw it
    return sysid


class _Failed(Exception):
    """`mute`: the vehicle stopped answering the mission protocol (a clear would go unanswered too)."""

    def __init__(self, reason: str, touched: bool, mute: bool = False):
        super().__init__(reason)
        self.touched = touched
        self.mute = mute


def _mute(exc: MavlinkIOError) -> bool:
    """The transfer's first message went unanswered through all its retries."""
    return isinstance(exc, MissionTimeout) and not exc.answered


def _lost(exc: MavlinkIOError) -> bool:
    """A transfer that died of lost messages (our timeout, or the vehicle's: it cancels), worth
    starting again from the beginning; not one whose first message went unanswered through all
    its retries: starting again sends that message again, to a vehicle that stopped answering."""
    if isinstance(exc, MissionAckError):
        return exc.code == MavMissionResult.OPERATION_CANCELLED
    return isinstance(exc, (MissionTimeout, MissionTransferError)) and not _mute(exc)


def _tries(n: int) -> str:
    return f" after {n} tries" if n > 1 else ""


def _upload_verified(
    gcs: GroundSession,
    sysid: int,
    mission: Mission,
    *,
    timeouts: MissionTimeouts,
    no_space_retries: int,
    retry_wait_s: float,
    tries: int,
) -> tuple[int, int, int]:
    """Upload, read back and compare; each transfer lost to timeouts is started again, up to
    `tries` times in all. Returns the item count and the upload and read-back transfers started."""
    items = mission.to_wire()
    started = gcs.link.clock()
    transfers = no_space = lost = reads = 0
    while True:
        transfers += 1
        try:
            gcs.upload_mission(sysid, items, timeouts=timeouts)
            break
        except MissionAckError as exc:
            if exc.code == MavMissionResult.NO_SPACE and no_space < no_space_retries:
                no_space += 1
                gcs.pump(retry_wait_s)
                continue
            if not (_lost(exc) and lost + 1 < tries):
                raise _Failed(
                    f"vehicle refused the mission with {_result_name(exc.code)}{_tries(transfers)}", True
                ) from None
            lost += 1
        except MavlinkIOError as exc:
            if not (_lost(exc) and lost + 1 < tries):
                raise _Failed(f"upload failed{_tries(transfers)}: {exc}", True, _mute(exc)) from None
            lost += 1
    accepted = gcs.link.clock()
    while True:
        reads += 1
        try:
            back = gcs.download_mission(sysid, timeouts=timeouts)
            break
        except MavlinkIOError as exc:
            if not (_lost(exc) and reads < tries):
                raise _Failed(f"uploaded but the read-back failed{_tries(reads)}: {exc}", True, _mute(exc)) from None
    diffs = mission_differences(
        items,
        back,
        item0_is_home=mission.firmware.has_home_item,
        land_yaw_as_direction=mission.firmware.quirks.land_yaw_as_direction,
    )
    if diffs:
        more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
        raise _Failed(f"read-back differs: {diffs[0]}{more}", True)
    _check_not_rejected(gcs, sysid, started, accepted)
    return len(items), transfers, reads


def _check_not_rejected(gcs: GroundSession, sysid: int, started: float, accepted: float) -> None:
    """Some autopilots accept the transfer and only then check the mission, saying so in a
    STATUSTEXT (PX4: "Mission rejected: Takeoff altitude too low!"): wait for that check."""
    firmware = gcs.firmware(sysid)
    gcs.pump(max(0.0, accepted + firmware.mission_check_s - gcs.link.clock()))
    texts = state.statustexts if (state := gcs.state(sysid)) is not None else ()
    said = [t.text for t in texts if t.at_s >= started and firmware.rejects_mission(t.text)]
    if said:
        raise _Failed(f"the autopilot rejected the mission after the upload: {said[-1]!r}", True)


# ArduCopter (AC_Fence.cpp): FENCE_TYPE bit 2 is the polygon fences, FENCE_ACTION 4 "Brake or Land".
# Not PX4 yet: v1.12 SIH with the building's fence and GF_ACTION 2 refused to arm at the mission's
# start ("Arming denied, vehicle outside geofence") with PX4's default accelerations: it checks a
# point its braking distance ahead (sitl_configs/px4/px4-rc.params, which now sets indoor ones;
# tests/fleet/test_px4_sitl.py shows the fence taken, armed inside it, and a breach landing).
ARDUPILOT_FENCE_PARAMS = {
    "FENCE_TYPE": (4.0, MavParamType.INT8),
    "FENCE_ACTION": (4.0, MavParamType.INT8),
    "FENCE_ENABLE": (1.0, MavParamType.INT8),
}


def _upload_fence(
    gcs: GroundSession, sysid: int, items: list[MissionItem], *, timeouts: MissionTimeouts, tries: int
) -> None:
    """Upload the fence, read it back, compare, and enable it (ArduPilot parameters)."""
    for attempt in range(1, tries + 1):
        try:
            gcs.upload_mission(sysid, items, mission_type=MissionType.FENCE, timeouts=timeouts)
            back = gcs.download_mission(sysid, mission_type=MissionType.FENCE, timeouts=timeouts)
            break
        except MissionAckError as exc:
            if not (_lost(exc) and attempt < tries):
                raise _Failed(
                    f"vehicle refused the fence with {_result_name(exc.code)}{_tries(attempt)}", True
                ) from None
        except MavlinkIOError as exc:
            if not (_lost(exc) and attempt < tries):
                raise _Failed(f"fence upload failed{_tries(attempt)}: {exc}", True, _mute(exc)) from None
    diffs = fence_differences(items, back)
    if diffs:
        more = f" (+{len(diffs) - 1} more)" if len(diffs) > 1 else ""
        raise _Failed(f"fence read-back differs: {diffs[0]}{more}", True)
    write = ParamWrite(
        (sysid, 1),
        ARDUPILOT_FENCE_PARAMS,
        bytewise=gcs.firmware(sysid).param_bytewise,
        retries=timeouts.retries * tries,  # as many resends as a lost transfer gets in all
    )
    gcs.link.add(write)
    try:
        gcs.link.run_until(lambda: write.done, (write.retries + 2) * write.timeout_s)
    finally:
        gcs.link.remove(write)
    if write.unconfirmed:
        raise _Failed(f"fence uploaded but not enabled: no echo of {', '.join(write.unconfirmed)}", True)


def _result_name(code: int) -> str:
    try:
        return MavMissionResult(code).name
    except ValueError:
        return f"result {code}"


def _one(
    gcs: GroundSession,
    target: Target,
    mission: Mission,
    *,
    heartbeat_wait_s: float,
    heartbeat_timeout_s: float,
    timeouts: MissionTimeouts,
    no_space_retries: int,
    retry_wait_s: float,
    tries: int,
    fence: list[MissionItem] | None = None,
) -> VehicleResult:
    where = target.connection + (f" sysid {target.sysid}" if target.sysid is not None else "")
    sysid = target.sysid
    try:
        if sysid is None:
            sysid = _autopilot_on_link(gcs, heartbeat_wait_s)
        state = gcs.wait_heartbeat(sysid, heartbeat_wait_s)
        where = f"{target.connection} sysid {sysid}"
        firmware = Firmware.from_autopilot(state.autopilot)
        if firmware is not mission.firmware:
            found = firmware.value if firmware else f"autopilot {state.autopilot}"
            raise _Failed(
                f"vehicle runs {found} but the missions were written for "
                f"{mission.firmware.value} (rewrite them with `fleet missions --firmware`)",
                False,
            )
        n, uploads, reads = _upload_verified(
            gcs,
            sysid,
            mission,
            timeouts=timeouts,
            no_space_retries=no_space_retries,
            retry_wait_s=retry_wait_s,
            tries=tries,
        )
        fenced = ""
        if fence is not None and mission.firmware is Firmware.ARDUPILOT:
            _upload_fence(gcs, sysid, fence, timeouts=timeouts, tries=tries)
            fenced = f", fence of {len(fence)} vertices uploaded, verified and enabled"
        took = "".join(f"; {what} took {k} tries" for what, k in (("upload", uploads), ("read-back", reads)) if k > 1)
        items = f"{n - 1} mission items and home" if mission.firmware.has_home_item else f"{n} mission items"
        return VehicleResult(target.drone, True, f"{items} uploaded and verified{fenced} ({where}){took}", sysid)
    except LinkTimeout:
        return VehicleResult(
            target.drone, False, f"no heartbeat within {heartbeat_timeout_s:g} s ({where}); nothing uploaded", sysid
        )
    except _Failed as exc:
        reason = f"{exc} ({where})"
        if exc.mute:
            reason += "; the vehicle stopped answering, so nothing was cleared: it may hold a partial mission"
        elif exc.touched and sysid is not None:
            reason += _clear(gcs, sysid, timeouts, tries)
        else:
            reason += "; nothing uploaded"
        return VehicleResult(target.drone, False, reason, sysid)


def _clear(gcs: GroundSession, sysid: int, timeouts: MissionTimeouts, tries: int) -> str:
    """Clears the vehicle's mission (started again when lost, `tries` times in all); what to add to the reason."""
    attempt = 1
    while True:
        try:
            gcs.clear_mission(sysid, timeouts=timeouts)
            return "; its mission was cleared"
        except MavlinkIOError as exc:
            if not (_lost(exc) and attempt < tries):
                return f"; clearing failed too ({exc}): the vehicle may hold a partial mission"
            attempt += 1


def upload_missions(
    outdir: str | Path,
    targets: Sequence[Target],
    *,
    heartbeat_timeout_s: float = 15.0,
    timeouts: MissionTimeouts = MissionTimeouts(),
    no_space_retries: int = 5,
    retry_wait_s: float = 1.0,
    tries: int = TRANSFER_TRIES,
    session: Callable[[str], AbstractContextManager[GroundSession]] = GroundSession,
    report: Callable[[VehicleResult], None] = lambda result: None,
    fence: bool = True,
) -> list[VehicleResult]:
    """Upload and verify every drone's mission; one result per target, in the targets' order.
    `report` is called with each result as soon as it is known.

    `fence`: also put OUTDIR/missions/fence.json on every ArduPilot vehicle, read it back and
    enable it (FENCE_TYPE polygon, FENCE_ACTION brake or land, FENCE_ENABLE).

    Input problems (files, ids, connection strings) raise before anything is sent."""
    mission_map, missions = load_missions(outdir)
    fence_items = None
    if fence and mission_map.firmware is Firmware.ARDUPILOT:  # not PX4 yet (`ARDUPILOT_FENCE_PARAMS`)
        fence_path = Outdir(Path(outdir)).fence
        if not fence_path.exists():
            raise MissionInputError(
                "no fence.json: rewrite the missions with `fleet missions`, or upload with --no-fence",
                source=str(fence_path),
            )
        fence_items = read_fence(fence_path).items()
    check_targets(mission_map, targets)
    results: dict[str, VehicleResult] = {}
    by_connection: dict[str, list[Target]] = {}
    for t in targets:
        by_connection.setdefault(t.connection, []).append(t)
    with ExitStack() as stack:
        # Open every link first, so that all vehicles' heartbeats arrive while others upload.
        sessions: dict[str, GroundSession] = {}
        for conn, group in by_connection.items():
            try:
                sessions[conn] = stack.enter_context(session(conn))
            except MavlinkIOError as exc:
                for t in group:
                    results[t.drone] = VehicleResult(
                        t.drone, False, f"cannot connect: {exc}; nothing uploaded", t.sysid
                    )
                    report(results[t.drone])
        deadline = time.monotonic() + heartbeat_timeout_s
        for conn, gcs in sessions.items():
            for t in by_connection[conn]:
                wait_s = max(deadline - time.monotonic(), _HEARTBEAT_FLOOR_S)
                results[t.drone] = _one(
                    gcs,
                    t,
                    missions[t.drone],
                    heartbeat_wait_s=wait_s,
                    heartbeat_timeout_s=heartbeat_timeout_s,
                    timeouts=timeouts,
                    no_space_retries=no_space_retries,
                    retry_wait_s=retry_wait_s,
                    tries=tries,
                    fence=fence_items,
                )
                report(results[t.drone])
    return [results[t.drone] for t in targets]
