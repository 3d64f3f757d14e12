"""A drone's guard holds and the rule that releases them (the coordinator's, in one place).

A guard hold (`missions.mission_map.Hold`, built by `missions.build`) is the LOITER_UNLIMITED
item after a plan waypoint that waits for teammates: the drone loiters there until it is
released by making `resume_seq` its current item (SetCurrent). A hold is due for release when
the drone's current item is the hold, it is at its post (as the plan needs it: the
coordinator's `_at`), no release is in flight or waiting out a refusal (`retry_s`), and every
`wait_for` waypoint has been reached. A relieved drone's last hold is its post: released, it
lands (make-before-break). The operator's `release DRONE` skips the rule, not the bookkeeping.

    holds = GuardHolds(entry)               # one drone's, from its mission map entry
    hold = holds.at(current_seq)            # the unreleased hold it is at, if any
    if hold and holds.due(hold, at_post, reached):  # the rule
        send(holds.release(drone, hold))    # SetCurrent(drone, hold.resume_seq)
    holds.accepted() / holds.refused(now, retry_s) / holds.abandon()
"""

from __future__ import annotations

from collections.abc import Container, Mapping

from fleet.manager.events import SetCurrent
from missions.mission_map import DroneMap, Hold

NEVER = float("-inf")

# drone -> the plan waypoints it has reached
Reached = Mapping[str, Container[int]]


def waits_met(hold: Hold, reached: Reached) -> bool:
    """Every waypoint `hold` waits for reached (one of a drone not in the run counts as met)."""
    return all(w.waypoint in reached[w.drone] for w in hold.wait_for if w.drone in reached)


def waits_for(hold: Hold, drone: str) -> bool:
    """Whether `hold` waits for `drone` (the guard leaves only once it is there)."""
    return any(w.drone == drone for w in hold.wait_for)


class GuardHolds:
    """One drone's guard holds (mutable, the coordinator's own): those released, the release
    in flight, and from when a refused release is decided again."""

    def __init__(self, entry: DroneMap):
        self.entry = entry
        self.released: set[int] = set()  # hold waypoints released
        self.releasing: int | None = None  # hold waypoint whose release is in flight
        self.retry_after = NEVER  # a refused release is decided again from then

    def at(self, current_seq: int | None) -> Hold | None:
        """The unreleased hold at the vehicle's current item, if any."""
        for h in self.entry.holds:
            if h.seq == current_seq and h.waypoint not in self.released:
                return h
        return None

    def post(self, waypoint: int) -> bool:
        """Whether plan waypoint `waypoint` is a guard post (a hold follows it)."""
        return self.entry.hold_at(waypoint) is not None

    def due(self, hold: Hold, at_post: bool, reached: Reached) -> bool:
        """The release rule (see the module doc); `at_post`: at the hold's waypoint as the plan needs."""
        return self.releasing is None and self.retry_after == NEVER and at_post and waits_met(hold, reached)

    def release(self, drone: str, hold: Hold) -> SetCurrent:
        """The command that releases `hold`, its release now in flight."""
        self.releasing = hold.waypoint
        return SetCurrent(drone, hold.resume_seq)

    def accepted(self) -> tuple[int, bool]:
        """The release in flight carried out: its hold waypoint, and whether that was the post of
        a relieved drone (it now lands)."""
        assert self.releasing is not None
        k, self.releasing = self.releasing, None
        self.released.add(k)
        last = max((h.waypoint for h in self.entry.holds), default=-1)
        return k, self.entry.lands and k == last

    def refused(self, now: float, retry_s: float) -> None:
        """The vehicle refused the release: decided again `retry_s` from now."""
        self.releasing = None
        self.retry_after = now + retry_s

    def abandon(self) -> None:
        """The release in flight no longer counts (every vehicle holds while the team re-plans)."""
        self.releasing = None

    def tick(self, now: float) -> None:
        """A refusal's wait over at `now`: decisions read the same as before it."""
        if now >= self.retry_after:
            self.retry_after = NEVER

    def deadline(self) -> float | None:
        """When a refused release is decided again, if one waits."""
        return None if self.retry_after == NEVER else self.retry_after
