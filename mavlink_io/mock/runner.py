"""Serving mock vehicles on real sockets, as SITL does: vehicle i (from 0) listens on TCP
127.0.0.1:(5760 + 10*i) and may also send UDP to a ground-station port; `SimVehicle.extra_ports`
serves further ports (SITL's SERIAL1 and SERIAL2 are 5762 + 10*i and 5763 + 10*i), each a
port of its own for stream requests, like ArduPilot's.

`VehicleRunner` drives one `MockCopter` in its own thread with a clock `speedup` times real
time; `Simulation` starts and stops several. Faults are injected through `runner.inject(fn)`,
which runs `fn(copter, now)` in the vehicle's thread, and `runner.link.faults` (loss and
latency per direction, link cut)."""

from __future__ import annotations

import queue
import random
import selectors
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from mavlink_io.codec import Codec, Message
from mavlink_io.link import Link, LinkFaults, scaled_clock
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.mock.px4 import make_copter
from mavlink_io.signing import Signing
from mavlink_io.transports import Endpoint, Fanout, TcpServer, UdpOut

SITL_BASE_PORT = 5760


def sitl_port(instance: int) -> int:
    return SITL_BASE_PORT + 10 * instance


def sitl_extra_ports(instance: int) -> tuple[int, int]:
    """SITL's SERIAL1 and SERIAL2 of instance `instance`."""
    return (sitl_port(instance) + 2, sitl_port(instance) + 3)


@dataclass(frozen=True)
class SimVehicle:
    config: CopterConfig
    tcp_port: int | None  # None: no TCP server
    udp_out: Endpoint | None = None
    host: str = "127.0.0.1"
    extra_ports: tuple[int, ...] = ()  # more TCP ports, each its own MAVLink channel

    def connection_strings(self) -> list[str]:
        out = [f"tcp:{self.host}:{self.tcp_port}"] if self.tcp_port is not None else []
        if self.udp_out is not None:
            out.append(f"udpin:{self.udp_out.host}:{self.udp_out.port}")
        return out


class _Port:
    """The machine serving one more port of a vehicle: channel `k` of its copter."""

    def __init__(self, copter: MockCopter, k: int):
        self.copter, self.k = copter, k

    def handle(self, msg: Message, now: float) -> None:
        self.copter.handle(msg, now, self.k)

    def poll(self, now: float) -> list[Message]:
        return self.copter.poll(now, self.k)

    def next_deadline(self) -> float | None:
        return self.copter.next_deadline(self.k)


class VehicleRunner:
    def __init__(
        self,
        vehicle: SimVehicle,
        *,
        speedup: float = 1.0,
        loss: float = 0.0,
        signing: Signing | None = None,
        seed: int | None = None,
    ):
        self.vehicle = vehicle
        transports: list[TcpServer | UdpOut] = []
        if vehicle.tcp_port is not None:
            transports.append(TcpServer(vehicle.host, vehicle.tcp_port))
        if vehicle.udp_out is not None:
            transports.append(UdpOut(vehicle.udp_out.host, vehicle.udp_out.port))
        self.transport = Fanout(transports)
        cfg = vehicle.config
        clock = scaled_clock(speedup)
        codec = Codec(cfg.sysid, cfg.compid, signing=signing, signing_time_unix_s=time.time())
        self.link = Link(
            self.transport,
            codec,
            clock=clock,
            speedup=speedup,
            faults=LinkFaults(loss_in=loss, loss_out=loss),
            rng=random.Random(seed),
        )
        self.copter = make_copter(cfg, clock(), channels=1 + len(vehicle.extra_ports), speedup=speedup)
        self.link.add(self.copter)
        self.ports: list[Link] = []
        try:
            for k, port in enumerate(vehicle.extra_ports, start=1):
                extra = Link(TcpServer(vehicle.host, port), codec.fork(), clock=clock, speedup=speedup)
                extra.add(_Port(self.copter, k))
                self.ports.append(extra)
        except BaseException:
            self._close()
            raise
        self._stop = threading.Event()
        self._calls: queue.SimpleQueue = queue.SimpleQueue()
        self._thread: threading.Thread | None = None

    @property
    def tcp_address(self) -> tuple[str, int] | None:
        for t in self.transport.transports:
            if isinstance(t, TcpServer):
                return t.address
        return None

    def inject(self, fn: Callable[[MockCopter, float], None]) -> None:
        """Runs `fn(copter, now)` in the vehicle's thread at its next step."""
        self._calls.put(fn)

    def run(self) -> None:
        """Serves until `stop()`."""
        try:
            while not self._stop.is_set():
                while not self._calls.empty():
                    self._calls.get()(self.copter, self.link.clock())
                if self.ports:
                    self._step_all(0.05)
                else:
                    self.link.step(0.05 * self.link.speedup)
        finally:
            self._close()

    def _step_all(self, max_wait_s: float) -> None:
        """Every port's link: flushed, then waited on together (real seconds), then stepped."""
        links = [self.link, *self.ports]
        wait = max_wait_s
        for link in links:
            link.flush(link.clock())
            deadline = link.next_deadline()
            if deadline is not None:
                wait = min(wait, (deadline - link.clock()) / link.speedup)
        if wait > 0:
            with selectors.DefaultSelector() as sel:
                for link in links:
                    for f in link.transport.fileobjs():
                        sel.register(f, selectors.EVENT_READ)
                sel.select(wait)
        for link in links:
            link.step(0.0)

    def _close(self) -> None:
        self.transport.close()
        for link in self.ports:
            link.transport.close()

    def start(self) -> VehicleRunner:
        self._thread = threading.Thread(target=self.run, name=f"mock-vehicle-{self.vehicle.config.sysid}", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)


class Simulation:
    """Several vehicles in one process, each in its own thread."""

    def __init__(self, vehicles: list[SimVehicle], **runner_options):
        self.runners: list[VehicleRunner] = []
        try:
            for v in vehicles:
                self.runners.append(VehicleRunner(v, **runner_options))
        except BaseException:
            for r in self.runners:
                r._close()
            raise

    def start(self) -> Simulation:
        for r in self.runners:
            r.start()
        return self

    def stop(self) -> None:
        for r in self.runners:
            r._stop.set()
        for r in self.runners:
            r.stop()

    def __enter__(self) -> Simulation:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
