"""Blocking ground-station API: a thin driver loop over the sans-IO machines, one transport
and the real clock.

    with GroundSession("tcp:127.0.0.1:5760") as gcs:
        state = gcs.wait_heartbeat(1, timeout_s=10)            # -> VehicleState
        gcs.upload_mission(1, items)                            # items: list[MissionItem]
        items_back = gcs.download_mission(1)                    # -> list[MissionItem]
        errors = gcs.upload_missions({1: items, 2: other})      # concurrent -> {sysid: error|None}
        gcs.set_mode(1, "GUIDED"); gcs.arm(1); gcs.set_current(1, 3)

One-shot helpers (open, wait for the heartbeat, transfer, close):

    upload_mission(connection, sysid, items, *, mission_type=MissionType.MISSION,
                   heartbeat_timeout_s=10.0, timeouts=MissionTimeouts(), signing_key=None) -> None
    download_mission(connection, sysid, *, mission_type=..., heartbeat_timeout_s=10.0,
                     timeouts=MissionTimeouts(), signing_key=None) -> list[MissionItem]

Items go to the vehicle exactly as given (renumbered 0..n-1): for ArduPilot, item 0 must be
the home item (`firmware.item0_is_home`), and a download returns it as the vehicle's home.
Errors: `LinkTimeout` (no heartbeat), `MissionAckError` (.code: MAV_MISSION_RESULT),
`MissionTimeout`, `CommandRejected` (.result: MAV_RESULT), `CommandTimeout`,
`OperationTimeout`, `ConnectionStringError` / `TransportError`; all are `MavlinkIOError`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

from mavlink_io.codec import Codec, Message
from mavlink_io.command import CommandSender
from mavlink_io.enums import MavComponent
from mavlink_io.errors import LinkTimeout, MavlinkIOError, OperationTimeout
from mavlink_io.firmware import Autopilot
from mavlink_io.heartbeat import HeartbeatEmitter, LinkEvent, gcs_heartbeat
from mavlink_io.link import Link
from mavlink_io.mission import MissionClear, MissionDownload, MissionTimeouts, MissionUpload, SetCurrent
from mavlink_io.mission_item import MavCmd, MissionItem, MissionType
from mavlink_io.signing import Signing, ground_signing
from mavlink_io.streams import DEFAULT_RATES_HZ, StreamRequester
from mavlink_io.telemetry import Tracker, VehicleState
from mavlink_io.transports import open_transport


class GroundSession:
    """A ground station (sysid 255 by default) on one link; many vehicles told apart by sysid.
    It asks every vehicle heard for `streams` (`mavlink_io.streams`): ArduPilot sends none
    unasked."""

    def __init__(
        self,
        connection: str,
        *,
        sysid: int = 255,
        compid: int = MavComponent.MISSIONPLANNER,
        signing: Signing | None = None,
        link_timeout_s: float = 3.5,
        clock: Callable[[], float] = time.monotonic,
        streams: Mapping[int, float] | None = DEFAULT_RATES_HZ,
        transport=None,
    ):
        """`transport`: an open one instead of `connection`'s (e.g. `memory.VirtualTransport`)."""
        self.sysid = sysid
        self.tracker = Tracker(link_timeout_s)
        transport = open_transport(connection) if transport is None else transport
        codec = Codec(sysid, compid, signing=signing, signing_time_unix_s=time.time())
        self.link = Link(transport, codec, clock=clock)
        self.link.add(HeartbeatEmitter(gcs_heartbeat))
        self.link.add(self.tracker, with_origin=True)
        # every vehicle heard is asked for its telemetry (`streams`: message id -> Hz; None: never)
        self.streams = None if streams is None else StreamRequester(streams, own_sysid=sysid, own_compid=compid)
        if self.streams is not None:
            self.link.add(self.streams)

    def close(self) -> None:
        self.link.transport.close()

    def __enter__(self) -> GroundSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- driving ----------------------------------------------------------------------------

    def pump(self, seconds: float) -> None:
        """Handles traffic for `seconds`."""
        end = self.link.clock() + seconds
        while (left := end - self.link.clock()) > 0:
            self.link.step(left)

    def run(self, machine, timeout_s: float):
        """Drives one operation machine until it is done; raises its error."""
        (error,) = self.run_all([machine], timeout_s)
        if error is not None:
            raise error
        return machine.result

    def run_all(self, machines: Sequence, timeout_s: float) -> list[MavlinkIOError | None]:
        """Drives several operations at once (e.g. one per vehicle); their errors, in order."""
        for m in machines:
            self.link.add(m)
        try:
            self.link.run_until(lambda: all(m.done for m in machines), timeout_s)
        finally:
            for m in machines:
                self.link.remove(m)
        return [m.error if m.done else OperationTimeout(type(m).__name__, timeout_s) for m in machines]

    def wait_for(
        self,
        sysid: int,
        predicate: Callable[[VehicleState], bool],
        timeout_s: float,
        what: str = "expected state",
        compid: int = 1,
    ) -> VehicleState:
        def ok() -> bool:
            s = self.tracker.state(sysid, compid)
            return s is not None and predicate(s)

        if not self.link.run_until(ok, timeout_s):
            raise LinkTimeout(what, sysid, timeout_s)
        state = self.state(sysid, compid)
        assert state is not None  # run_until just saw it
        return state

    def wait_heartbeat(self, sysid: int, timeout_s: float = 10.0, compid: int = 1) -> VehicleState:
        return self.wait_for(sysid, lambda s: s.link_ok, timeout_s, "heartbeat", compid)

    # --- state ------------------------------------------------------------------------------

    def state(self, sysid: int, compid: int = 1) -> VehicleState | None:
        return self.tracker.state(sysid, compid, self.link.clock())

    def vehicles(self) -> list[tuple[int, int]]:
        return self.tracker.systems()

    def events(self) -> list[LinkEvent]:
        return self.tracker.events()

    def firmware(self, sysid: int, compid: int = 1) -> Autopilot:
        return self.tracker.firmware(sysid, compid)

    # --- mission ----------------------------------------------------------------------------

    def _op_timeout(self, timeouts: MissionTimeouts, n: int) -> float:
        return (timeouts.default_s + (n + 1) * timeouts.item_s) * (timeouts.retries + 1) + 5.0

    def upload_mission(
        self,
        sysid: int,
        items: Sequence[MissionItem],
        *,
        compid: int = 1,
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
    ) -> None:
        op = MissionUpload((sysid, compid), items, mission_type, timeouts, own_sysid=self.sysid)
        self.run(op, self._op_timeout(timeouts, len(items)))

    def upload_missions(
        self,
        missions: Mapping[int, Sequence[MissionItem]],
        *,
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
    ) -> dict[int, MavlinkIOError | None]:
        """Uploads to several vehicles at once: {sysid: items} -> {sysid: error or None}."""
        ops = {
            sysid: MissionUpload((sysid, 1), items, mission_type, timeouts, own_sysid=self.sysid)
            for sysid, items in missions.items()
        }
        longest = max((len(items) for items in missions.values()), default=0)
        errors = self.run_all(list(ops.values()), self._op_timeout(timeouts, longest))
        return dict(zip(ops, errors))

    def download_mission(
        self,
        sysid: int,
        *,
        compid: int = 1,
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
    ) -> list[MissionItem]:
        op = MissionDownload((sysid, compid), mission_type, timeouts, own_sysid=self.sysid)
        return self.run(op, self._op_timeout(timeouts, 2000))

    def clear_mission(
        self,
        sysid: int,
        *,
        compid: int = 1,
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
    ) -> None:
        self.run(
            MissionClear((sysid, compid), mission_type, timeouts, own_sysid=self.sysid), self._op_timeout(timeouts, 0)
        )

    def set_current(
        self, sysid: int, seq: int, *, compid: int = 1, timeouts: MissionTimeouts = MissionTimeouts()
    ) -> None:
        self.run(SetCurrent((sysid, compid), seq, timeouts, own_sysid=self.sysid), 2 * self._op_timeout(timeouts, 0))

    # --- commands ---------------------------------------------------------------------------

    def command(
        self,
        sysid: int,
        command: int,
        params: Sequence[float] = (),
        *,
        compid: int = 1,
        timeout_s: float = 1.5,
        retries: int = 5,
    ) -> Message:
        """Sends a COMMAND_LONG until acknowledged; returns the ACCEPTED COMMAND_ACK."""
        op = CommandSender((sysid, compid), command, params, timeout_s=timeout_s, retries=retries, own_sysid=self.sysid)
        return self.run(op, timeout_s * (retries + 1) + op.in_progress_timeout_s + 1.0)

    def set_mode(self, sysid: int, mode: str, *, compid: int = 1) -> None:
        self.command(sysid, MavCmd.DO_SET_MODE, self.firmware(sysid, compid).mode_args(mode), compid=compid)

    def arm(self, sysid: int, *, compid: int = 1) -> None:
        self.command(sysid, MavCmd.COMPONENT_ARM_DISARM, (1,), compid=compid)

    def disarm(self, sysid: int, *, compid: int = 1, force: bool = False) -> None:
        self.command(sysid, MavCmd.COMPONENT_ARM_DISARM, (0, 21196 if force else 0), compid=compid)


def _session(connection: str, signing_key: bytes | None) -> GroundSession:
    return GroundSession(connection, signing=None if signing_key is None else ground_signing(signing_key))


def upload_mission(
    connection: str,
    sysid: int,
    items: Sequence[MissionItem],
    *,
    mission_type: int = MissionType.MISSION,
    heartbeat_timeout_s: float = 10.0,
    timeouts: MissionTimeouts = MissionTimeouts(),
    signing_key: bytes | None = None,
) -> None:
    """Opens `connection`, waits for `sysid`'s heartbeat, uploads `items`, closes."""
    with _session(connection, signing_key) as gcs:
        gcs.wait_heartbeat(sysid, heartbeat_timeout_s)
        gcs.upload_mission(sysid, items, mission_type=mission_type, timeouts=timeouts)


def download_mission(
    connection: str,
    sysid: int,
    *,
    mission_type: int = MissionType.MISSION,
    heartbeat_timeout_s: float = 10.0,
    timeouts: MissionTimeouts = MissionTimeouts(),
    signing_key: bytes | None = None,
) -> list[MissionItem]:
    """Opens `connection`, waits for `sysid`'s heartbeat, downloads its items, closes."""
    with _session(connection, signing_key) as gcs:
        gcs.wait_heartbeat(sysid, heartbeat_timeout_s)
        return gcs.download_mission(sysid, mission_type=mission_type, timeouts=timeouts)
