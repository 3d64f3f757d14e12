"""The deliberation protocol engine alone: scripted capabilities, real agents on the in-memory
network; message sequences for each rule and the rule order."""

from dataclasses import dataclass, field

import pytest

from planner.deliberation import (
    Agent,
    Assigned,
    AssistanceRequest,
    Cost,
    DroneNeeded,
    GaveUp,
    GiveUpCall,
    HelpFound,
    HelpType,
    LocalProtocolError,
    Network,
    Role,
    TeamState,
    Waiting,
)

STATE = TeamState(cleared=frozenset({"cp1"}), contaminated=frozenset({"cp2"}))


@dataclass
class Script:
    """A drone's answers: cost of helping (None: refuse), released guard, give-up answer."""

    cost_m: float | None = None
    released_guard: bool = False
    give_up_cost_m: float | None = None
    lost: frozenset = frozenset()
    asked: list = field(default_factory=list)

    def offer(self, request: AssistanceRequest, role: Role) -> Cost | None:
        self.asked.append((request.request_id, role))
        return None if self.cost_m is None else Cost(self.cost_m)

    def released(self) -> bool:
        return self.released_guard

    def give_up(self, call: GiveUpCall):
        return (
            None
            if self.give_up_cost_m is None
            else (Cost(self.give_up_cost_m, recontaminated=len(self.lost)), self.lost)
        )


def team(*members: tuple[str, Role, Script], **kw) -> Network:
    ids = tuple(m[0] for m in members)
    return Network([Agent(d, ids, s, role=r) for d, r, s in members], **kw)


def ask(net: Network, requester: str = "d1", state: TeamState = STATE):
    net.agents[requester].request_help(HelpType.WATCH, ((1.0, 2.0),), state, net.now)
    net.run()
    return [d for _, who, d in net.decisions if who == requester]


def requests_to(net: Network) -> list[str]:
    return [e["at"] for e in net.log if e["type"] == "AssistanceRequest"]


def test_idle_drones_are_asked_before_guards():
    net = team(
        ("d1", Role.EXPLORER, Script()), ("d2", Role.GUARD, Script(cost_m=1.0)), ("d3", Role.IDLE, Script(cost_m=9.0))
    )
    decisions = ask(net)
    assert requests_to(net) == ["d3"], "the guard is not even asked while an idle drone helps"
    assert decisions == [HelpFound("d1/1/idle", "d3", Cost(9.0))]
    assert net.agents["d3"].role is Role.GUARD
    assert [d for _, who, d in net.decisions if who == "d3"] == [Assigned("d1/1/idle", "d1", Role.GUARD)]
    types = [e["type"] for e in net.log]
    assert types == ["RoleQuery", "RoleQuery", "RoleReply", "RoleReply", "AssistanceRequest", "Offer", "Accept"]


def test_guards_are_asked_when_no_idle_drone_can_help_and_the_cheapest_wins():
    net = team(
        ("d1", Role.EXPLORER, Script()),
        ("d2", Role.IDLE, Script(cost_m=None)),
        ("d3", Role.GUARD, Script(cost_m=7.0)),
        ("d4", Role.GUARD, Script(cost_m=3.0)),
    )
    decisions = ask(net)
    assert requests_to(net) == ["d2", "d3", "d4"]
    assert decisions == [HelpFound("d1/1/guard", "d4", Cost(3.0))]
    rejected = [e["at"] for e in net.log if e["type"] == "Reject"]
    assert rejected == ["d3"]


def test_a_guard_whose_view_is_clear_answers_idle():
    guard = Script(cost_m=2.0, released_guard=True)
    net = team(("d1", Role.EXPLORER, Script()), ("d2", Role.GUARD, guard))
    ask(net)
    assert [e["content"]["role"] for e in net.log if e["type"] == "RoleReply"] == ["idle"]
    assert guard.asked == [("d1/1/idle", Role.IDLE)]


def test_a_busy_explorer_makes_the_failure_not_final():
    busy = Script(cost_m=None)
    net = team(("d1", Role.EXPLORER, Script()), ("d2", Role.EXPLORER, busy))
    assert ask(net) == [Waiting(("d2",))]
    busy.cost_m = 4.0
    net.agents["d2"].finish_task(frozenset({"cp7"}), net.now)
    net.run()
    assert [d for _, who, d in net.decisions if who == "d1"][-1] == HelpFound("d1/2/idle", "d2", Cost(4.0))
    assert [e["type"] for e in net.log].count("RoleQuery") == 2, "a second round followed the end of task"


def test_all_stuck_one_gives_up_at_the_least_cost_then_helps():
    d2 = Script(give_up_cost_m=5.0, lost=frozenset({"cp3"}))
    d3 = Script(give_up_cost_m=3.0, lost=frozenset({"cp4"}))
    net = team(("d1", Role.EXPLORER, Script()), ("d2", Role.STUCK, d2), ("d3", Role.STUCK, d3))
    d3.cost_m = 6.0  # once idle, d3 can help
    decisions = ask(net)
    assert [e["type"] for e in net.log if e["type"] == "GiveUpCall"] == ["GiveUpCall", "GiveUpCall"]
    assert [d for _, who, d in net.decisions if who == "d3"][0] == GaveUp("d1/1/give-up")
    assert decisions == [HelpFound("d1/2/idle", "d3", Cost(6.0))]
    assert net.agents["d1"].record == [(STATE.cleared, frozenset({"cp4"}))]


def test_a_loop_of_recontamination_asks_for_one_more_drone():
    a, b = frozenset({"A"}), frozenset({"B"})
    d2 = Script(give_up_cost_m=1.0, lost=b)
    net = team(("d1", Role.EXPLORER, Script()), ("d2", Role.STUCK, d2))
    net.agents["d1"].record.append((b, a))  # earlier: clearing B recontaminated A
    decisions = ask(net, state=TeamState(cleared=a))  # now clearing A would recontaminate B
    assert decisions == [DroneNeeded("loop: clearing one area recontaminates another and back")]
    assert [e["type"] for e in net.log][-1] == "Reject"


def test_alone_or_nobody_able_means_one_more_drone():
    net = team(("d1", Role.EXPLORER, Script()))
    assert isinstance(ask(net)[0], DroneNeeded)
    net = team(("d1", Role.EXPLORER, Script()), ("d2", Role.STUCK, Script()))
    assert ask(net) == [DroneNeeded("every drone is stuck and none can give up its task")]


def test_a_lost_drone_does_not_block_the_team():
    net = team(
        ("d1", Role.EXPLORER, Script()),
        ("d2", Role.IDLE, Script(cost_m=1.0)),
        ("d3", Role.GUARD, Script(cost_m=2.0)),
        drop=lambda env, to: to == "d2",
    )
    decisions = ask(net)
    assert decisions == [HelpFound("d1/1/guard", "d3", Cost(2.0))]
    assert net.now >= 2.0, "waited for the reply timeout"


def test_only_an_explorer_asks_for_help():
    agent = Agent("d1", ("d1", "d2"), Script(), role=Role.IDLE)
    with pytest.raises(LocalProtocolError):
        agent.request_help(HelpType.WATCH, (), STATE, 0.0)


def test_log_lines_are_plain_json():
    import json

    net = team(("d1", Role.EXPLORER, Script()), ("d2", Role.IDLE, Script(cost_m=1.5)))
    ask(net)
    lines = [json.dumps(e) for e in net.log]
    request = json.loads(next(x for x in lines if "AssistanceRequest" in x))
    assert request["from"] == "d1" and request["to"] == "d2"
    assert request["content"]["help"] == "II" and request["content"]["state"]["cleared"] == ["cp1"]
