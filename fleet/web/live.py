"""`--web [HOST:]PORT` of `fleet run` and `fleet demo`: the web view of the run being flown.

    web = LiveWeb(outdir, parse_address("8765"))
    print(web.start())                      # the page's URL, with the operator token
    run_search(outdir, ..., operator=web.operator, view=web.observe, preflight=web.preflight)
    web.linger(None)                        # keep showing the end of the run until Ctrl-C

The page's commands reach the run as the console's do: `Operator` events drained by the
run's `operator` hook. The run's `view` hook gives each vehicle's heartbeat age and its
`preflight` hook what each vehicle waits for before the journal starts; everything else the
page shows comes from OUTDIR/run.jsonl, read as it is written (`RunView`).
"""

from __future__ import annotations

import importlib.util
import queue
import secrets
import time
from collections.abc import Mapping
from pathlib import Path

from fleet.errors import FleetInputError
from fleet.manager.events import Operator
from fleet.manager.readying import Readiness
from fleet.web.view import RunView

DEFAULT_HOST = "127.0.0.1"
OBSERVE_S = 0.1  # how often the run's hook reads the heartbeat ages
INSTALL = "pip install 'labyrinth[web]' (or pip install aiohttp)"


def parse_address(text: str) -> tuple[str, int]:
    """`PORT`, `HOST:PORT` or `[IPV6]:PORT`; the host defaults to 127.0.0.1; port 0 picks a free one."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]") if sep else DEFAULT_HOST
    if not port.isdigit() or not 0 <= int(port) <= 65535 or (sep and not host):
        raise FleetInputError(f"--web {text!r}: expected [HOST:]PORT, e.g. 8765 or 0.0.0.0:8765")
    return host, int(port)


def have_aiohttp() -> bool:
    return importlib.util.find_spec("aiohttp") is not None


def require_aiohttp(option: str = "--web") -> None:
    if not have_aiohttp():
        raise FleetInputError(f"{option} needs aiohttp, which is not installed: {INSTALL}")


class LiveWeb:
    def __init__(self, outdir: str | Path, address: tuple[str, int], *, cell_m: float | None = None):
        require_aiohttp()
        from fleet.web.server import WebServer

        self.token = secrets.token_urlsafe(18)
        self._commands: queue.SimpleQueue[Operator] = queue.SimpleQueue()
        self._ages: dict[str, float] | None = None
        self._observed = float("-inf")
        self.view = RunView(outdir, frame_s=0.5, cell_m=cell_m)
        self.view.link_ages = lambda: self._ages
        self.view.readiness = {}  # the pre-flight stage, until the journal starts
        self.server = WebServer(self.view, address, token=self.token, command=self._commands.put)
        self.url = ""

    def start(self) -> str:
        """Serves; the page's URL with the token (after '#': never sent to the server)."""
        self.url = self.server.start()
        return f"{self.url}#token={self.token}"

    def operator(self) -> list[Operator]:
        """The commands given on the page since the last call (the run's `operator` hook)."""
        out = []
        while not self._commands.empty():
            out.append(self._commands.get())
        return out

    def preflight(self, readiness: Mapping[str, Readiness]) -> None:
        """The run's `preflight` hook: each vehicle's pre-flight state, for the page."""
        self.view.readiness = dict(readiness)

    def observe(self, coord, fleet, now: float) -> None:
        """The run's `view` hook: each vehicle's heartbeat age, at most every OBSERVE_S."""
        tick = time.monotonic()
        if tick - self._observed < OBSERVE_S:
            return
        self._observed = tick
        ages = {}
        for drone in coord.drones:
            state = fleet.state(drone)
            if state is not None and state.last_heartbeat_s is not None:
                ages[drone] = max(0.0, fleet.session(drone).link.clock() - state.last_heartbeat_s)
        self._ages = ages

    def linger(self, seconds: float | None, show=print) -> None:
        """Keeps serving the end of the run for `seconds` (None: until Ctrl-C), then stops."""
        self._ages = None
        if seconds is None:
            show(f"the web view keeps showing the run at {self.url}: Ctrl-C to stop")
        try:
            end = time.monotonic() + (seconds if seconds is not None else float("inf"))
            while time.monotonic() < end:
                time.sleep(min(0.2, max(0.0, end - time.monotonic())))
        except KeyboardInterrupt:
            pass
        finally:
            self.server.stop()
