"""`Link`: drives sans-IO machines over a real transport and a clock; the one place where
MAVLink time passes and sockets are read.

Each peer (origin) gets its own decoder, so interleaved TCP clients never corrupt each other.
`loss` drops incoming messages and outgoing packets at random; `cut` drops everything."""

from __future__ import annotations

import random
import time
from collections.abc import Callable, Hashable

from mavlink_io.codec import Codec, Message
from mavlink_io.memory import Machine


class Link:
    """`clock()` gives machine time; machine time runs `speedup` times faster than real time."""

    def __init__(
        self,
        transport,
        codec: Codec,
        *,
        clock: Callable[[], float] = time.monotonic,
        speedup: float = 1.0,
        loss: float = 0.0,
        rng: random.Random | None = None,
    ):
        self.transport = transport
        self.codec = codec
        self.clock = clock
        self.speedup = speedup
        self.loss = loss
        self.rng = rng or random.Random()
        self.cut = False
        self.machines: list[Machine] = []
        self._decoders: dict[Hashable, Codec] = {}
        self._wants_origin: set[int] = set()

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

    def _drop(self) -> bool:
        return self.cut or (self.loss > 0 and self.rng.random() < self.loss)

    def send(self, msgs: list[Message]) -> None:
        for msg in msgs:
            data = self.codec.encode(msg)
            if not self._drop():
                self.transport.send(data)

    def flush(self, now: float) -> None:
        for m in list(self.machines):
            out = m.poll(now)
            if out:
                self.send(out)

    def dispatch(self, data: bytes, origin: Hashable, now: float) -> None:
        decoder = self._decoders.get(origin)
        if decoder is None:
            decoder = self._decoders[origin] = self.codec.fork()
        for msg in decoder.decode(data):
            if self._drop():
                continue
            for m in list(self.machines):
                if id(m) in self._wants_origin:
                    m.handle(msg, now, origin)
                else:
                    m.handle(msg, now)

    def next_deadline(self) -> float | None:
        times = [t for t in (m.next_deadline() for m in self.machines) if t is not None]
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
