"""Serving mock vehicles on real sockets, as SITL does: vehicle i (from 0) listens on TCP
127.0.0.1:(5760 + 10*i) and may also send UDP to a ground-station port.

`VehicleRunner` drives one `MockCopter` in its own thread with a clock `speedup` times real
time; `Simulation` starts and stops several. Faults are injected through `runner.inject(fn)`,
which runs `fn(copter, now)` in the vehicle's thread, and `runner.link.faults` (loss and
latency per direction, link cut)."""

from __future__ import annotations

import queue
import random
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from mavlink_io.codec import Codec
from mavlink_io.link import Link, LinkFaults, scaled_clock
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.signing import Signing
from mavlink_io.transports import Endpoint, Fanout, TcpServer, UdpOut

SITL_BASE_PORT = 5760


def sitl_port(instance: int) -> int:
    return SITL_BASE_PORT + 10 * instance


@dataclass(frozen=True)
class SimVehicle:
    config: CopterConfig
    tcp_port: int | None  # None: no TCP server
    udp_out: Endpoint | None = None
    host: str = "127.0.0.1"

    def connection_strings(self) -> list[str]:
        out = [f"tcp:{self.host}:{self.tcp_port}"] if self.tcp_port is not None else []
        if self.udp_out is not None:
            out.append(f"udpin:{self.udp_out.host}:{self.udp_out.port}")
        return out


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
        self.copter = MockCopter(cfg, clock())
        self.link.add(self.copter)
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
                self.link.step(0.05 * self.link.speedup)
        finally:
            self.transport.close()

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
                r.transport.close()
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
