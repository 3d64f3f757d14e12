"""`Link`: drives sans-IO machines over a real transport and a clock; the one place where
MAVLink time passes and sockets are read.

Each peer (origin) gets its own decoder, so interleaved TCP clients never corrupt each other.
`faults` (mutable, per direction) drops or delays messages: `loss_in` / `loss_out`,
`latency_in_s` / `latency_out_s` in machine time, and `cut` drops everything."""

from __future__ import annotations

import heapq
import random
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass

from mavlink_io.codec import Codec, Message
from mavlink_io.memory import Machine


@dataclass
class LinkFaults:
    loss_in: float = 0.0
    loss_out: float = 0.0
    latency_in_s: float = 0.0
    latency_out_s: float = 0.0
    cut: bool = False


class Link:
    """`clock()` gives machine time; machine time runs `speedup` times faster than real time."""

    def __init__(
        self,
        transport,
        codec: Codec,
        *,
        clock: Callable[[], float] = time.monotonic,
        speedup: float = 1.0,
        faults: LinkFaults | None = None,
        rng: random.Random | None = None,
    ):
        self.transport = transport
        self.codec = codec
        self.clock = clock
        self.speedup = speedup
        self.faults = faults or LinkFaults()
        self.rng = rng or random.Random()
        self.machines: list[Machine] = []
        self._decoders: dict[Hashable, Codec] = {}
        self._wants_origin: set[int] = set()
        self._delayed_out: list[tuple[float, int, bytes]] = []
        self._delayed_in: list[tuple[float, int, Message]] = []
        self._n = 0

    def add(self, machine: Machine, *, with_origin: bool = False) -> Machine:
        """`with_origin`: call `machine.handle(msg, now, origin)` (e.g. a `Tracker`)."""
        self.machines.append(machine)
        if with_origin:
            self._wants_origin.add(id(machine))
        return machine

    def remove(self, machine: Machine) -> None:
        if machine in self.machines:
            self.machines.remove(machine)
            self._wants_origin.discard(id(machine))

    def _drop(self, loss: float) -> bool:
        return self.faults.cut or (loss > 0 and self.rng.random() < loss)

    def send(self, msgs: list[Message], now: float) -> None:
        f = self.faults
        for msg in msgs:
            data = self.codec.encode(msg)
            if self._drop(f.loss_out):
                continue
            if f.latency_out_s > 0:
                self._n += 1
                heapq.heappush(self._delayed_out, (now + f.latency_out_s, self._n, data))
            else:
                self.transport.send(data)

    def flush(self, now: float) -> None:
        while self._delayed_out and self._delayed_out[0][0] <= now:
            self.transport.send(heapq.heappop(self._delayed_out)[2])
        while self._delayed_in and self._delayed_in[0][0] <= now:
            _, _, (msg, origin) = heapq.heappop(self._delayed_in)
            self._deliver(msg, origin, now)
        for m in list(self.machines):
            out = m.poll(now)
            if out:
                self.send(out, now)

    def _deliver(self, msg: Message, origin: Hashable, now: float) -> None:
        for m in list(self.machines):
            if id(m) in self._wants_origin:
                m.handle(msg, now, origin)  # type: ignore[call-arg]  # registered with wants_origin
            else:
                m.handle(msg, now)

    def dispatch(self, data: bytes, origin: Hashable, now: float) -> None:
        decoder = self._decoders.get(origin)
        if decoder is None:
            decoder = self._decoders[origin] = self.codec.fork()
        f = self.faults
        for msg in decoder.decode(data):
            if self._drop(f.loss_in):
                continue
            if f.latency_in_s > 0:
                self._n += 1
                heapq.heappush(self._delayed_in, (now + f.latency_in_s, self._n, (msg, origin)))
            else:
                self._deliver(msg, origin, now)

    def next_deadline(self) -> float | None:
        times = [t for t in (m.next_deadline() for m in self.machines) if t is not None]
        for q in (self._delayed_out, self._delayed_in):
            if q:
                times.append(q[0][0])
        return min(times, default=None)

    def step(self, max_wait_s: float) -> None:
        """Polls every machine, then waits for bytes until the next deadline (at most
        `max_wait_s` of machine time) and hands them to the machines."""
        now = self.clock()
        self.flush(now)
        deadline = self.next_deadline()
        wait = max_wait_s if deadline is None else min(max_wait_s, deadline - now)
        for data, origin in self.transport.receive(max(0.0, wait) / self.speedup):
            self.dispatch(data, origin, self.clock())
        self.flush(self.clock())

    def run_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Steps until `done()` or `timeout_s` of machine time pass; returns `done()`."""
        end = self.clock() + timeout_s
        while not done():
            left = end - self.clock()
            if left <= 0:
                break
            self.step(left)
        return done()


def scaled_clock(speedup: float, clock: Callable[[], float] = time.monotonic) -> Callable[[], float]:
    """Machine time starting now at 0 and running `speedup` times faster than `clock`."""
    t0 = clock()
    return lambda: (clock() - t0) * speedup
