"""`StartGate`: teams flown at once (a building's levels, one run each) start their searches together."""

from __future__ import annotations

import threading
from collections.abc import Collection


class StartGate:
    """Each team `arrive`s once every drone of it is at its waypoint 0; the gate is open when
    all have. A team that `leave`s before then (refused, failed, aborted) breaks it: the others
    must not start alone. Thread-safe: each team's run drives its own thread."""

    def __init__(self, teams: Collection[str]):
        self._teams = frozenset(teams)
        self._ready: set[str] = set()
        self._broken: str | None = None
        self._lock = threading.Lock()

    def arrive(self, team: str) -> None:
        with self._lock:
            self._ready.add(team)

    def leave(self, team: str, why: str) -> None:
        with self._lock:
            if self._ready < self._teams and self._broken is None:
                self._broken = f"{team}: {why}"

    @property
    def is_open(self) -> bool:
        with self._lock:
            return self._broken is None and self._ready >= self._teams

    @property
    def broken(self) -> str | None:
        with self._lock:
            return self._broken
