"""In-memory links for tests and benchmarks: nodes exchange real MAVLink bytes through wires
that drop, delay, duplicate and reorder, in virtual time.

    rng = random.Random(1)
    ground, vehicle = Node(Codec(255, 190)), Node(Codec(1, 1), [MockCopter(CopterConfig(), 0.0)])
    link = MemoryLink(ground, vehicle, wire=lambda i, j: LossyWire(rng, loss=0.2, jitter_s=0.05))
    upload = ground.add(MissionUpload((1, 1), items))
    link.run_until(lambda: upload.done, until_s=60)
"""

from __future__ import annotations

import heapq
import random
from collections.abc import Callable
from typing import Protocol

from mavlink_io.codec import Codec, Message


class Machine(Protocol):
    def handle(self, msg: Message, now: float) -> None: ...
    def poll(self, now: float) -> list[Message]: ...
    def next_deadline(self) -> float | None: ...


class LossyWire:
    """One direction of a link: each packet is lost with `loss`, duplicated with `duplicate`,
    and delivered after `latency_s` plus a uniform jitter in [0, jitter_s) (which reorders)."""

    def __init__(
        self,
        rng: random.Random | None = None,
        *,
        loss: float = 0.0,
        duplicate: float = 0.0,
        latency_s: float = 0.0,
        jitter_s: float = 0.0,
    ):
        self.rng = rng or random.Random(0)
        self.loss, self.duplicate = loss, duplicate
        self.latency_s, self.jitter_s = latency_s, jitter_s
        self.cut = False
        self.sent = self.lost = 0
        self._queue: list[tuple[float, int, bytes]] = []
        self._n = 0

    def send(self, data: bytes, now: float) -> None:
        self.sent += 1
        copies = 2 if self.duplicate and self.rng.random() < self.duplicate else 1
        for _ in range(copies):
            if self.cut or (self.loss and self.rng.random() < self.loss):
                self.lost += 1
                continue
            delay = self.latency_s + (self.rng.random() * self.jitter_s if self.jitter_s else 0.0)
            self._n += 1
            heapq.heappush(self._queue, (now + delay, self._n, data))

    def deliver(self, now: float) -> list[bytes]:
        out = []
        while self._queue and self._queue[0][0] <= now:
            out.append(heapq.heappop(self._queue)[2])
        return out

    def next_deadline(self) -> float | None:
        return self._queue[0][0] if self._queue else None


class Node:
    """A codec and the machines behind it; every decoded message goes to every machine."""

    def __init__(self, codec: Codec, machines: list[Machine] | None = None):
        self.codec = codec
        self.machines: list[Machine] = list(machines or [])
        self.received: list[Message] = []
        self.keep_received = False

    def add(self, machine: Machine) -> Machine:
        self.machines.append(machine)
        return machine

    def receive(self, data: bytes, now: float) -> None:
        for msg in self.codec.decode(data):
            if self.keep_received:
                self.received.append(msg)
            for m in self.machines:
                m.handle(msg, now)

    def poll(self, now: float) -> list[bytes]:
        return [self.codec.encode(msg) for m in self.machines for msg in m.poll(now)]

    def next_deadline(self) -> float | None:
        times = [t for t in (m.next_deadline() for m in self.machines) if t is not None]
        return min(times, default=None)


class MemoryLink:
    """Nodes on one shared medium (every node hears every other) in virtual time from `now`.

    `wire()` makes the wire for each ordered pair (sender, receiver)."""

    def __init__(self, *nodes: Node, wire: Callable[[int, int], LossyWire] | None = None, now: float = 0.0):
        self.nodes = list(nodes)
        self.now = now
        make = wire or (lambda i, j: LossyWire())
        self.wires = {(i, j): make(i, j) for i in range(len(nodes)) for j in range(len(nodes)) if i != j}

    def step(self) -> bool:
        """Polls, sends and delivers at `now`, then advances to the next event. False if idle."""
        now = self.now
        for i, node in enumerate(self.nodes):
            for data in node.poll(now):
                for (a, _), w in self.wires.items():
                    if a == i:
                        w.send(data, now)
        delivered = False
        for (_, b), w in self.wires.items():
            for data in w.deliver(now):
                self.nodes[b].receive(data, now)
                delivered = True
        if delivered:
            return True
        times = [t for t in (n.next_deadline() for n in self.nodes) if t is not None]
        times += [t for t in (w.next_deadline() for w in self.wires.values()) if t is not None]
        if not times:
            return False
        nxt = min(times)
        if nxt > now:
            self.now = nxt
        return True

    def run_until(self, done: Callable[[], bool], *, until_s: float, max_steps: int = 5_000_000) -> bool:
        """Runs until `done()` or virtual time passes `until_s`; returns `done()`."""
        steps = 0
        while not done() and self.now <= until_s and steps < max_steps:
            steps += 1
            if not self.step():
                break
        return done()

    def run_for(self, seconds: float) -> None:
        end = self.now + seconds
        self.run_until(lambda: self.now >= end, until_s=end)
        self.now = max(self.now, end)


class VirtualTransport:
    """A ground link's transport (`GroundSession(..., transport=t, clock=t.clock)`) to `vehicle`
    in virtual time: waiting for bytes advances the clock to the vehicle's next deadline."""

    def __init__(self, vehicle: Node, now: float = 0.0):
        self.vehicle = vehicle
        self.now = now

    def clock(self) -> float:
        return self.now

    def send(self, data: bytes) -> None:
        self.vehicle.receive(data, self.now)

    def receive(self, timeout_s: float) -> list[tuple[bytes, str]]:
        end = self.now + max(0.0, timeout_s)
        while True:
            out = self.vehicle.poll(self.now)
            if out:
                return [(data, "vehicle") for data in out]
            nxt = self.vehicle.next_deadline()
            if nxt is None or nxt > end:
                self.now = end
                return []
            self.now = nxt if nxt > self.now else min(end, self.now + 1e-3)  # a deadline past and nothing out

    def close(self) -> None:
        pass
