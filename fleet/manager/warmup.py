"""The autopilot's warm-up, told in one line per vehicle.

A booting autopilot repeats its failing pre-arm checks as STATUSTEXTs ("PreArm: EKF attitude
is bad", "PreArm: Need Position Estimate", "PreArm: Accels inconsistent"): words of a vehicle
still warming up, not errors. `WarmupLines` folds them into "d1 warming up (not an error),
waits for: EKF, position estimate (12 s)"; `without_warmup` drops them from the events once
the vehicles are ready.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

from fleet.manager.events import AutopilotText, Event
from mavlink_io.firmware import Autopilot, firmware_for

# What each check a warm-up text names is called on the line (the first word found wins).
_CHECKS: tuple[tuple[str, str], ...] = (
    ("ekf", "EKF"),
    ("position estimate", "position estimate"),
    ("accel", "accelerometers"),
    ("gyro", "gyros"),
    ("gps", "GPS"),
    ("3d fix", "GPS"),
    ("compass", "compass"),
    ("mag ", "compass"),
    ("baro", "barometer"),
    ("ahrs", "AHRS"),
    ("home", "home"),
    ("battery", "battery"),
)


def without_warmup(events: Sequence[Event], firmwares: Mapping[str, Autopilot]) -> list[Event]:
    """`events` less the autopilots' pre-arm texts ("PreArm:", PX4's "Preflight"; `firmwares`:
    each drone's, from its heartbeat)."""
    return [
        e
        for e in events
        if not (isinstance(e, AutopilotText) and is_warmup(e.text, firmwares.get(e.drone, firmware_for(0))))
    ]


def is_warmup(text: str, firmware: Autopilot) -> bool:
    """A pre-arm text of the autopilot's warm-up ("PreArm: ...", PX4's "Preflight ...")."""
    return text.startswith(firmware.prearm_text_prefixes)


def check_name(text: str) -> str:
    """The check a warm-up text is about: "PreArm: EKF attitude is bad" -> "EKF"."""
    said = text.split(":", 1)[1].strip() if ":" in text else text
    low = said.lower()
    return next((name for word, name in _CHECKS if word in low), said)


def check_names(texts: Sequence[str]) -> tuple[str, ...]:
    """The distinct checks `texts` are about, in order: ("EKF", "position estimate")."""
    return tuple(dict.fromkeys(check_name(t) for t in texts))


def warmup_line(drone: str, texts: Sequence[str], waited_s: float) -> str:
    """One status line of a vehicle warming up, from its latest warm-up texts (not empty)."""
    return f"{drone} warming up (not an error), waits for: {', '.join(check_names(texts))} ({waited_s:.0f} s)"


class WarmupLines:
    """Shows a vehicle's warm-up line each time what it waits for changes."""

    def __init__(self, show: Callable[[str], None], *, clock=time.monotonic):
        self.show = show
        self.clock = clock
        self.started_s = clock()
        self._names: dict[str, tuple[str, ...]] = {}

    def tell(self, drone: str, texts: Sequence[str]) -> None:
        """`texts`: the vehicle's latest pre-arm reports (empty: none fresh, nothing to tell)."""
        names = check_names(texts)
        if names and self._names.get(drone) != names:
            self._names[drone] = names
            self.show(warmup_line(drone, texts, self.clock() - self.started_s))
