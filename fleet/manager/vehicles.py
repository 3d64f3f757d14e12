"""The live run's links: one `GroundSession` per connection, each drone a sysid on one of them."""

from __future__ import annotations

import selectors
import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack

from mavlink_io.client import GroundSession
from mavlink_io.enums import MavAutopilot
from mavlink_io.errors import MavlinkIOError, TransportError
from missions.upload import Target


class Fleet:
    """One `GroundSession` per distinct connection; each drone a sysid on one of them. The
    drones in `optional` (lost before a restart) may have a link that no longer opens: they
    are left out (never heard, never sent to)."""

    def __init__(
        self,
        targets: Sequence[Target],
        *,
        link_timeout_s: float = 3.5,
        session: Callable[..., GroundSession] = GroundSession,
        optional: frozenset[str] = frozenset(),
    ):
        self.targets = list(targets)
        self.sessions: dict[str, GroundSession] = {}
        self._stack = ExitStack()
        try:
            for t in self.targets:
                if t.connection not in self.sessions:
                    try:
                        self.sessions[t.connection] = self._stack.enter_context(
                            session(t.connection, link_timeout_s=link_timeout_s)
                        )
                    except MavlinkIOError:
                        if not all(u.drone in optional for u in self.targets if u.connection == t.connection):
                            raise
            self.targets = [t for t in self.targets if t.connection in self.sessions]
        except BaseException:
            self._stack.close()
            raise
        self.sysids: dict[str, int] = {t.drone: t.sysid for t in self.targets if t.sysid is not None}
        self.broken: dict[str, str] = {}  # connection -> why it can no longer send

    def close(self) -> None:
        self._stack.close()

    def session(self, drone: str) -> GroundSession:
        return self.sessions[next(t.connection for t in self.targets if t.drone == drone)]

    def state(self, drone: str):
        sysid = self.sysids.get(drone)
        return None if sysid is None else self.session(drone).state(sysid)

    def step(self, max_wait_s: float) -> None:
        """Waits up to `max_wait_s` (less if a machine is due) for bytes on any link, then
        steps every link."""
        wait = max_wait_s
        live = {c: s for c, s in self.sessions.items() if c not in self.broken}
        for c, s in live.items():
            self._guard(c, s.link.flush, s.link.clock())
            deadline = s.link.next_deadline()
            if deadline is not None:
                wait = min(wait, deadline - s.link.clock())
        if wait > 0:
            with selectors.DefaultSelector() as sel:
                for s in live.values():
                    for f in s.link.transport.fileobjs():
                        sel.register(f, selectors.EVENT_READ)
                if sel.get_map():
                    sel.select(wait)
                else:
                    time.sleep(wait)
        for c, s in self.sessions.items():
            if c in self.broken:  # nothing to read or send: only the heartbeat monitor's time runs
                s.tracker.poll(s.link.clock())
            else:
                self._guard(c, s.link.step, 0.0)

    def _guard(self, connection: str, fn, arg) -> None:
        try:
            fn(arg)
        except TransportError as exc:
            self.broken[connection] = str(exc)

    def discover(self, timeout_s: float, *, optional: frozenset[str] = frozenset()) -> list[str]:
        """Finds every drone's heartbeat (a drone without a sysid: the one autopilot on its link);
        returns the drones not heard, waiting for none of the `optional` ones."""
        end = time.monotonic() + timeout_s
        while True:
            for t in self.targets:
                if t.drone not in self.sysids:
                    found = self.autopilots(t.connection)
                    if len(found) == 1:
                        self.sysids[t.drone] = found[0]
            missing = [t.drone for t in self.targets if not self.alive(t.drone) and t.drone not in optional]
            if not missing or time.monotonic() >= end:
                return missing
            self.step(0.05)

    def autopilots(self, connection: str) -> list[int]:
        """The sysids of the live autopilots heard on `connection`."""
        gcs = self.sessions[connection]
        return [
            sysid
            for sysid, compid in gcs.vehicles()
            if (s := gcs.state(sysid, compid)) is not None and s.link_ok and s.autopilot != MavAutopilot.INVALID
        ]

    def alive(self, drone: str) -> bool:
        s = self.state(drone)
        return s is not None and s.link_ok


class Borrowed:
    """Lends an open session to `upload_missions` without letting it close it."""

    def __init__(self, gcs: GroundSession):
        self.gcs = gcs

    def __enter__(self) -> GroundSession:
        return self.gcs

    def __exit__(self, *exc) -> None:
        pass
