"""The registered team methods, in the order `plan_team` tries them. A new method is a module
here (a `TeamMethod`) and a line in `METHODS`."""

from planner.cooperation.methods.cover import StaticCover
from planner.cooperation.methods.guards import FewerGuards, GuardDivision, RoomsDivision
from planner.cooperation.methods.joint import JointSearch
from planner.cooperation.methods.line import LineSweepMethod
from planner.cooperation.methods.one_drone import OneDrone
from planner.cooperation.methods.sweeps import TeamSweep
from planner.cooperation.team_method import TeamMethod

METHODS: tuple[TeamMethod, ...] = (
    RoomsDivision(),
    OneDrone(),
    LineSweepMethod(),
    GuardDivision(),
    FewerGuards(),
    # tried at each team size in turn: fast team move maps first, then finer, then the convoy
    TeamSweep("factored"),
    TeamSweep("sampled"),
    TeamSweep("factored", convoy=True),
    JointSearch(),
    StaticCover(),
)
