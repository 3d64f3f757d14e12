"""The live run's state types: run and drone phases, the run's configuration, the per-drone
record the coordinator keeps, the snapshot displays read, and what a re-plan must plan for."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum

from fleet.manager.events import Command, Position, Status, Trouble, TroubleKind
from fleet.manager.holds import GuardHolds
from missions.mission import End
from missions.mission_map import DroneMap, Hold


class RunPhase(str, Enum):
    STARTING = "starting"
    SEARCHING = "searching"
    REPLANNING = "replanning"
    RESTAGING = "restaging"
    PAUSED = "paused"
    HALTED = "halted"
    FINISHING = "finishing"
    DONE = "done"
    ABORTED = "aborted"


class DronePhase(str, Enum):
    IDLE = "idle"
    GUIDED = "guided"
    ARMING = "arming"
    CLIMBING = "climbing"
    STAGING = "staging"
    READY = "ready"
    STARTING = "starting"
    FLYING = "flying"
    FINISHED = "finished"
    HOMING = "homing"  # --end home: flying its route back to where it took off
    ENDING = "ending"
    LANDED = "landed"


@dataclass(frozen=True)
class RunConfig:
    altitude_m: float
    accept_radius_m: float = 0.3  # the autopilot's waypoint radius (ArduPilot WP_RADIUS_M, as in sitl_configs)
    end: End = End.LAND  # indoors, RTL flies straight home through walls
    retry_s: float = 1.0  # wait before resending a refused or unanswered command
    max_start_retries: int = 3  # refusals of one start-up command before the run aborts
    goto_resend_s: float = 2.0
    stuck_after_s: float = 30.0  # flying, not holding, and not 0.5 m further for this long
    disarm_grace_s: float = 3.0  # a disarm in flight is told apart from a reboot for this long
    ground_alt_m: float = 0.3  # disarmed below this above home: on the ground (landed), else in the air
    low_battery_pct: int = 20  # a battery's reserve: below it a guard is relieved live, or the team re-plans
    battery_floor_pct: int = 10  # a relieved guard must be down before its charge falls this low
    first_seq: int = 1  # the mission's first flown item (1: ArduPilot, item 0 is home)
    # The plan holds for drones anywhere within this of their points (0: a point plan). When it
    # is positive, a drone is ready at its waypoint 0, or holding its guard post, only within it
    # and settled: slower than `settle_speed_m_s` for `settle_s` of its own clock.
    position_error_m: float = 0.0
    settle_speed_m_s: float = 0.1
    settle_s: float = 1.0
    # One team of several started together (a building's levels): once every drone is at its
    # waypoint 0 the coordinator notes TEAM_READY and starts only on a `Go` event.
    gated: bool = False
    # Live separation (`RunCoordinator._keep_apart`): a flying drone closer than `separation_m`
    # (0: no waits), plus what it flies at plan speed in `separation_lookahead_s` (a position
    # report's age and the hold command's way), to a teammate ahead holds until it is
    # `separation_margin_m` farther, or the teammate is no longer ahead, or it waited
    # `separation_wait_s` of the vehicles' clock.
    separation_m: float = 0.0
    separation_lookahead_s: float = 1.0
    separation_margin_m: float = 0.2
    separation_wait_s: float = 15.0


@dataclass(frozen=True)
class ReplanNeed:
    """What re-planning number `serial` must plan for: plan `index`, the drones able to go on
    (`team`, airborne, no trouble) and the `spares` (on the ground, no trouble: the spares not
    needed yet, or one that joined and had not taken off), each with its position."""

    serial: int
    index: int
    troubles: tuple[Trouble, ...]
    team: Mapping[str, tuple[float, float]]
    spares: Mapping[str, tuple[float, float]]


class DroneRecord:
    """What the coordinator knows of one drone (mutable, the coordinator's own)."""

    def __init__(self, entry: DroneMap, waypoints: Sequence[tuple[float, float]], *, spare: bool = False):
        self.id = entry.drone
        self.map = entry
        self.waypoints = tuple(waypoints)
        self.spare = spare  # on the ground, no mission yet
        self.active = not spare  # in the plan being flown
        self.route: list[tuple[float, float]] = []  # transit corners still to fly (to waypoint 0, or home)
        self.home: tuple[float, float] | None = None  # where it took off (its first position heard)
        self.phase = DronePhase.IDLE
        self.position: Position | None = None
        self.status: Status | None = None
        self.current_seq: int | None = None
        self.reached: dict[int, float] = {}  # plan waypoint -> when the evidence came
        self.holds = GuardHolds(entry)  # its guard holds and their release
        self.following = False  # saw the mission restart at its first items
        self.lost = False
        self.failures = 0
        self.retry: tuple[float, Command] | None = None
        self.goto_due: float | None = None
        self.moved_at: float | None = None
        self.anchor: tuple[float, float] | None = None
        # vehicle time since when, and where, it has been slow and still (settling)
        self.slow_since: tuple[float, tuple[float, float]] | None = None
        self.troubles: set[TroubleKind] = set()
        self.seen_armed = False  # a heartbeat said armed (older ones may still come)
        self.disarmed_at: float | None = None  # disarmed in flight: a landing or crash unless a reboot shows
        # holding for a teammate too close ahead: (teammate, search seconds when it began)
        self.waiting: tuple[str, float] | None = None
        self.waived: str | None = None  # waited for this teammate as long as allowed: not again until apart

    @property
    def airborne(self) -> bool:
        return self.position is not None and self.position.alt_m > 0.2

    @property
    def hold(self) -> Hold | None:
        """The unreleased hold the vehicle is at (its current item), if any."""
        return self.holds.at(self.current_seq)


@dataclass(frozen=True)
class DroneView:
    """A snapshot of one drone for displays."""

    drone: str
    phase: DronePhase
    lost: bool
    position: Position | None
    status: Status | None
    current_seq: int | None
    reached: int  # plan waypoints reached
    waypoints: int
    holding: Hold | None
