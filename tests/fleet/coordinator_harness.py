"""The RunCoordinator alone, fed scripted telemetry: the harness of the coordinator's tests.

    s = Script(ring_plan(), position_error_m=0.2)   # RunConfig fields as keywords
    s.to_search()                                   # GUIDED, arm, take-off, staging, AUTO
    s.at("d1", 4.0, 4.0)                            # a Position report
    s.answer(s.poll())                              # the commands of the next poll, accepted
    s.of(SetCurrent, "d2"), s.what()                # what it sent, what it noted

The clock starts at 1000 s and moves only in `poll`; `events` keeps every poll (None) and
event with its time, in order, as a journal would.
"""

from __future__ import annotations

from fleet_helpers import mission_map, ring_plan, waypoints

from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import CommandDone, GoTo, MissionCurrent, Position, Trouble
from fleet.manager.run_state import DronePhase, RunConfig
from planner.plan_file import Plan

ALT = 3.0


class Script:
    """A coordinator, a clock, and every command it sent; answers commands on request."""

    def __init__(self, plan: Plan | None = None, *, spares=(), replan: bool = False, **config):
        self.plan = plan or ring_plan()
        self.map = mission_map(self.plan)
        self.coord = RunCoordinator(
            self.map, waypoints(self.plan), RunConfig(**{"altitude_m": ALT, **config}), spares=spares, replan=replan
        )
        self.now = 1000.0
        self.sent: list = []
        self.notes: list = []
        self.events: list = []

    def poll(self, dt: float = 0.1):
        self.now += dt
        self.events.append((self.now, None))
        out = self.coord.poll(self.now)
        self.sent += out
        self.notes += self.coord.notes()
        return out

    def send(self, event):
        self.events.append((self.now, event))
        self.coord.handle(event, self.now)
        self.notes += self.coord.notes()

    def answer(self, cmds, ok: bool = True, detail: str = ""):
        for c in cmds:
            if not isinstance(c, GoTo):
                self.send(CommandDone(c.drone, c.command_id, ok, detail))

    def at(self, drone, x, y, alt=ALT):
        self.send(Position(drone, x, y, alt))

    def to_search(self, restart_seen: bool = True, *, over_home: bool = True):
        """Every drone through GUIDED, arm, take-off and staging to the search's start (climbed
        over home first, unless not `over_home`: right at waypoint 0), and, with `restart_seen`,
        the vehicles' MISSION_CURRENT of their first item. The staging's GoTo commands."""
        for _ in range(3):  # GUIDED, Arm, Takeoff
            self.answer(self.poll())
        goto = []
        if over_home:
            for d in self.plan.drones:
                self.at(d.id, 0.0, 0.0)  # climbed over home: off to waypoint 0
            goto = self.poll()
        for d in self.plan.drones:
            self.at(d.id, d.waypoints[0].x, d.waypoints[0].y)
        self.answer(self.poll())  # search started: SetCurrent(first item)
        self.answer(self.poll())  # AUTO
        if restart_seen:
            for d in self.plan.drones:
                self.send(MissionCurrent(d.id, 1))
        return goto

    def of(self, kind, drone=None):
        return [c for c in self.sent if isinstance(c, kind) and (drone is None or c.drone == drone)]

    def what(self):
        return [n.what for n in self.notes if not isinstance(n, Trouble)]

    def phase(self, drone) -> DronePhase:
        return {v.drone: v.phase for v in self.coord.view()}[drone]
