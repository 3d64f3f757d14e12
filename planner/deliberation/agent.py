"""One drone's side of the deliberation protocol: a sans-IO state machine.

Requester phases (the drone needing help): QUERY (role query sent, collecting replies),
ASK (assistance request sent to the drones of one role, collecting offers), WAIT (an explorer
is still busy: a new round starts at its end of task), GIVE_UP (all stuck: give-up call sent).
Any drone answers queries, requests and give-up calls from its role and its `Capability`.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from planner.deliberation.errors import LocalProtocolError
from planner.deliberation.messages import (
    BROADCAST,
    Accept,
    AssistanceRequest,
    Cost,
    EndOfTask,
    Envelope,
    GiveUpCall,
    HelpType,
    Message,
    Offer,
    Point,
    Refusal,
    Reject,
    Role,
    RoleQuery,
    RoleReply,
    TeamState,
)

REPLY_TIMEOUT_S = 2.0
ASK_ORDER = (Role.IDLE, Role.GUARD)  # then busy explorers (wait), then stuck (give up)


class Capability(Protocol):
    """What this drone can do, computed by its planner (offline) or the fleet manager (live)."""

    def offer(self, request: AssistanceRequest, role: Role) -> Cost | None: ...

    def released(self) -> bool:
        """A guard whose view is all clear (it may leave its post without loss)."""
        ...

    def give_up(self, call: GiveUpCall) -> tuple[Cost, frozenset[str]] | None:
        """Cost of giving up the current task and the areas that would be recontaminated."""
        ...


# Decisions, read by the owner with `next_decision()`.
@dataclass(frozen=True)
class HelpFound:
    request_id: str
    helper: str
    cost: Cost


@dataclass(frozen=True)
class Assigned:
    """This drone's offer was accepted: it takes `role` for the requester."""

    request_id: str
    requester: str
    role: Role


@dataclass(frozen=True)
class Waiting:
    """No help now, but explorers are busy: a new round follows an end of task."""

    explorers: tuple[str, ...]


@dataclass(frozen=True)
class GaveUp:
    request_id: str


@dataclass(frozen=True)
class DroneNeeded:
    reason: str


Decision = HelpFound | Assigned | Waiting | GaveUp | DroneNeeded


class Phase(enum.Enum):
    NONE = "none"
    QUERY = "query"
    ASK = "ask"
    WAIT = "wait"
    GIVE_UP = "give-up"


class Agent:
    """The protocol engine for drone `drone_id` in `team` (every drone id, itself included)."""

    def __init__(
        self,
        drone_id: str,
        team: tuple[str, ...],
        capability: Capability,
        *,
        role: Role = Role.IDLE,
        reply_timeout_s: float = REPLY_TIMEOUT_S,
    ):
        self.id = drone_id
        self.mates = tuple(d for d in team if d != drone_id)
        self.capability = capability
        self.role = role
        self.timeout_s = reply_timeout_s
        self.phase = Phase.NONE
        self._out: list[Envelope] = []
        self._decisions: deque[Decision] = deque()
        self._deadline: float | None = None
        self._round = 0
        self._need: tuple[HelpType, tuple[Point, ...], TeamState] | None = None
        self._replies: dict[str, Role] = {}
        self._stage = 0
        self._request_id = ""
        self._pending: set[str] = set()
        self._offers: dict[str, Offer] = {}
        self._offered: dict[str, tuple[str, HelpType | None]] = {}  # request id -> (requester, help or give-up)
        self._requests: dict[str, AssistanceRequest] = {}
        self.record: list[tuple[frozenset[str], frozenset[str]]] = []  # (cleared, recontaminated) per give-up
        self._handlers: dict[type, Callable[[str, Any, float], None]] = {
            RoleQuery: self._on_role_query,
            RoleReply: self._on_role_reply,
            AssistanceRequest: self._on_request,
            GiveUpCall: self._on_give_up_call,
            Offer: self._on_answer,
            Refusal: self._on_answer,
            Accept: self._on_accept,
            Reject: self._on_reject,
            EndOfTask: self._on_end_of_task,
        }

    # --- owner API -------------------------------------------------------------------------
    def request_help(self, help: HelpType, watch: tuple[Point, ...], state: TeamState, now: float) -> None:
        """Our drone is stuck at a delegation point: start a deliberation round."""
        if self.role not in (Role.EXPLORER, Role.STUCK):
            raise LocalProtocolError(f"{self.id}: only an explorer asks for help, not a {self.role.value} drone")
        if self.phase is not Phase.NONE:
            raise LocalProtocolError(f"{self.id}: a deliberation is already running ({self.phase.value})")
        self._need = (help, tuple(watch), state)
        self._start_round(now)

    def finish_task(self, cleared: frozenset[str], now: float) -> None:
        """Our exploration ended: tell the team (a waiting requester starts a new round)."""
        self.role = Role.IDLE
        self._send(BROADCAST, EndOfTask(cleared), now)

    def handle(self, envelope: Envelope, now: float) -> None:
        if envelope.receiver not in (self.id, BROADCAST) or envelope.sender == self.id:
            return
        handler = self._handlers.get(type(envelope.message))
        if handler is None:
            raise LocalProtocolError(f"{self.id}: unknown message {type(envelope.message).__name__}")
        handler(envelope.sender, envelope.message, now)

    def poll(self, now: float) -> list[Envelope]:
        if self._deadline is not None and now >= self._deadline:
            self._deadline = None
            self._on_timeout(now)
        out, self._out = self._out, []
        return out

    def next_deadline(self) -> float | None:
        return self._deadline

    def next_decision(self) -> Decision | None:
        return self._decisions.popleft() if self._decisions else None

    # --- requester side --------------------------------------------------------------------
    def _start_round(self, now: float) -> None:
        self._round += 1
        self._replies = {}
        if not self.mates:
            self._conclude(DroneNeeded(f"{self.id} has no teammate to help"))
            return
        self.phase = Phase.QUERY
        self._pending = set(self.mates)
        for mate in self.mates:
            self._send(mate, RoleQuery(self._round), now)
        self._deadline = now + self.timeout_s

    def _on_role_reply(self, sender: str, msg: RoleReply, now: float) -> None:
        if self.phase is not Phase.QUERY or msg.round != self._round:
            return  # late reply to an earlier round: ignored
        self._replies[sender] = msg.role
        self._pending.discard(sender)
        if not self._pending:
            self._stage = 0
            self._ask_next(now)

    def _ask_next(self, now: float) -> None:
        """Ask the next role in least-commitment order that has drones; else wait or give up."""
        help, watch, state = self._needed()
        while self._stage < len(ASK_ORDER):
            role = ASK_ORDER[self._stage]
            self._stage += 1
            asked = tuple(sorted(d for d, r in self._replies.items() if r is role))
            if asked:
                self.phase = Phase.ASK
                self._request_id = f"{self.id}/{self._round}/{role.value}"
                self._pending, self._offers = set(asked), {}
                for mate in asked:
                    self._send(mate, AssistanceRequest(self._request_id, help, watch, state), now)
                self._deadline = now + self.timeout_s
                return
        explorers = tuple(sorted(d for d, r in self._replies.items() if r is Role.EXPLORER))
        if explorers:
            self.phase, self._deadline = Phase.WAIT, None
            self._decisions.append(Waiting(explorers))
            return
        self.role = Role.STUCK
        stuck = tuple(sorted(d for d, r in self._replies.items() if r is Role.STUCK))
        if stuck and len(stuck) == len(self.mates):  # we are the last one stuck
            self.phase = Phase.GIVE_UP
            self._request_id = f"{self.id}/{self._round}/give-up"
            self._pending, self._offers = set(stuck), {}
            self._send(BROADCAST, GiveUpCall(self._request_id, state), now)
            self._deadline = now + self.timeout_s
            return
        if len(self._replies) == len(self.mates):
            self._conclude(DroneNeeded("every teammate answered and none can help"))
        else:
            self._conclude(DroneNeeded("no teammate can help and not every drone is stuck (some did not answer)"))

    def _on_answer(self, sender: str, msg: Offer | Refusal, now: float) -> None:
        if self.phase not in (Phase.ASK, Phase.GIVE_UP) or msg.request_id != self._request_id:
            return
        if isinstance(msg, Offer):
            self._offers[sender] = msg
        self._pending.discard(sender)
        if not self._pending:
            self._choose(now)

    def _choose(self, now: float) -> None:
        if not self._offers:
            if self.phase is Phase.ASK:
                self._ask_next(now)
            else:
                self._conclude(DroneNeeded("every drone is stuck and none can give up its task"))
            return
        winner = min(sorted(self._offers), key=lambda d: self._offers[d].cost.key())
        offer = self._offers[winner]
        if self.phase is Phase.GIVE_UP:
            cleared = self._needed()[2].cleared
            if any(
                prev_lost & cleared and offer.recontaminates & prev_cleared for prev_cleared, prev_lost in self.record
            ):
                for mate in sorted(self._offers):
                    self._send(mate, Reject(self._request_id), now)
                self._conclude(DroneNeeded("loop: clearing one area recontaminates another and back"))
                return
            self.record.append((cleared, offer.recontaminates))
        for mate in sorted(self._offers):
            self._send(mate, Accept(self._request_id) if mate == winner else Reject(self._request_id), now)
        if self.phase is Phase.GIVE_UP:
            self.phase, self._deadline = Phase.NONE, None
            self.role = Role.EXPLORER
            self._start_round(now)  # the drone that gave up is idle now: it is asked first
            return
        self.role = Role.EXPLORER
        self._conclude(HelpFound(self._request_id, winner, offer.cost))

    def _on_end_of_task(self, sender: str, msg: EndOfTask, now: float) -> None:
        if self.phase is Phase.WAIT:
            self.phase = Phase.NONE
            self._start_round(now)
        # otherwise deliberately ignored: nobody is waiting for it

    def _on_timeout(self, now: float) -> None:
        """Missing answers count as refusals (a lost drone must not block the team)."""
        self._pending = set()
        if self.phase is Phase.QUERY:
            self._stage = 0
            self._ask_next(now)
        elif self.phase in (Phase.ASK, Phase.GIVE_UP):
            self._choose(now)

    def _needed(self) -> tuple[HelpType, tuple[Point, ...], TeamState]:
        if self._need is None:
            raise LocalProtocolError(f"{self.id}: no help request in progress")
        return self._need

    def _conclude(self, decision: Decision) -> None:
        self.phase, self._deadline, self._need = Phase.NONE, None, self._need
        self._decisions.append(decision)

    # --- helper side -----------------------------------------------------------------------
    def _on_role_query(self, sender: str, msg: RoleQuery, now: float) -> None:
        if self.role is Role.GUARD and self.capability.released():
            self.role = Role.IDLE
        self._send(sender, RoleReply(msg.round, self.role), now)

    def _on_request(self, sender: str, msg: AssistanceRequest, now: float) -> None:
        cost = self.capability.offer(msg, self.role)
        if cost is None:
            self._send(sender, Refusal(msg.request_id, f"{self.role.value}: cannot help"), now)
            return
        self._offered[msg.request_id] = (sender, msg.help)
        self._send(sender, Offer(msg.request_id, cost), now)

    def _on_give_up_call(self, sender: str, msg: GiveUpCall, now: float) -> None:
        answer = self.capability.give_up(msg) if self.role is Role.STUCK else None
        if answer is None:
            self._send(sender, Refusal(msg.request_id, f"{self.role.value}: no task to give up"), now)
            return
        cost, lost = answer
        self._offered[msg.request_id] = (sender, None)
        self._send(sender, Offer(msg.request_id, cost, lost), now)

    def _on_accept(self, sender: str, msg: Accept, now: float) -> None:
        requester, help = self._offered.pop(msg.request_id, (None, None))
        if requester != sender:
            return  # an accept for nothing we offered: ignored
        if help is None:
            self.role = Role.IDLE
            self._decisions.append(GaveUp(msg.request_id))
            return
        self.role = Role.GUARD if help is HelpType.WATCH else Role.EXPLORER
        self._decisions.append(Assigned(msg.request_id, sender, self.role))

    def _on_reject(self, sender: str, msg: Reject, now: float) -> None:
        self._offered.pop(msg.request_id, None)

    def _send(self, to: str, msg: Message, now: float) -> None:
        self._out.append(Envelope(self.id, to, now, msg))
