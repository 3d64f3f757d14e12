"""A PX4-flavoured vehicle from mavlink_io's own parts, for the missions tests: PX4 heartbeat,
a mission server (default the spec one: no home item), served on a loopback TCP socket from a
thread; subclasses send more in `tick`, after each step of the link."""

from __future__ import annotations

import threading
import time

from mavlink_io.codec import Codec, mavlink
from mavlink_io.enums import MavAutopilot, MavState, MavType
from mavlink_io.heartbeat import HeartbeatEmitter
from mavlink_io.link import Link
from mavlink_io.mission import MissionServer, ServerQuirks
from mavlink_io.transports import TcpServer


class Px4Vehicle:
    step_s = 0.05

    def __init__(self, sysid: int = 1, server: MissionServer | None = None):
        self.transport = TcpServer("127.0.0.1", 0)
        self.link = Link(self.transport, Codec(sysid, 1), clock=time.monotonic)
        self.link.add(
            HeartbeatEmitter(
                lambda: mavlink.MAVLink_heartbeat_message(
                    MavType.QUADROTOR, MavAutopilot.PX4, 0, 0, MavState.STANDBY, 3
                )
            )
        )
        self.server = self.link.add(server or MissionServer(sysid, 1, quirks=ServerQuirks.none()))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def tick(self) -> None:
        """What the vehicle sends besides, after each step (nothing)."""

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self.link.step(self.step_s)
                self.tick()
        finally:
            self.transport.close()

    @property
    def connection(self) -> str:
        return f"tcp:127.0.0.1:{self.transport.address[1]}"

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(5)
