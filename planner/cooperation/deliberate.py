"""The offline planner's simulated team: the sweep's help decisions are taken by running the
deliberation protocol (`planner.deliberation`) among one agent per drone on the in-memory
network. Every message goes to the log written as `deliberation.jsonl`, with a summary."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from planner.cooperation.sweep import RECONTAMINATION_M2, Bid, HelpRequest
from planner.cooperation.synchronise import drone_ids
from planner.deliberation import (
    Agent,
    AssistanceRequest,
    Cost,
    DroneNeeded,
    GaveUp,
    GiveUpCall,
    HelpFound,
    HelpType,
    Network,
    Role,
    TeamState,
)


@dataclass
class _Planned:
    """A drone's capability as the planner computed it for this request. A guard that cannot
    leave its post without recontaminating is stuck: it only helps by giving its task up."""

    bid: Bid | None
    role: Role

    def offer(self, request: AssistanceRequest, role: Role) -> Cost | None:
        if self.bid is None:
            return None
        return Cost(round(self.bid.distance_m, 3), recontaminated=self.bid.recontaminated_points)

    def released(self) -> bool:
        return self.bid is not None and self.bid.recontaminated_m2 <= RECONTAMINATION_M2

    @property
    def stuck(self) -> bool:
        return self.role is Role.GUARD and not self.released()

    def give_up(self, call: GiveUpCall):
        if not self.stuck or self.bid is None:  # no route of its own: nothing to give up for
            return None
        cost = Cost(round(self.bid.distance_m, 3), recontaminated=self.bid.recontaminated_points)
        return cost, frozenset(str(n) for n in self.bid.lost)


@dataclass
class ProtocolDeliberation:
    """A `Deliberation` for the sweep that asks the protocol; keeps the log across rounds."""

    drones: int
    log: list[dict] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)
    now_s: float = 0.0
    record: list = field(default_factory=list)  # the explorer's (cleared, recontaminated) per give-up

    def __post_init__(self):
        self.ids = drone_ids(self.drones)
        self.log.append({"event": "team", "drones": self.drones, "t_s": round(self.now_s, 6)})
        self.summary.append(f"team of {self.drones}:")

    def __call__(self, request: HelpRequest, roles: dict[int, Role], offers: list[Bid]) -> Bid | None:
        by_drone = {o.drone: o for o in offers}
        planned = {k: _Planned(by_drone.get(k), roles[k]) for k in range(self.drones)}
        agents = [
            Agent(self.ids[k], self.ids, planned[k], role=Role.STUCK if planned[k].stuck else roles[k])
            for k in range(self.drones)
        ]
        net = Network(agents, now=self.now_s)
        me = self.ids[request.explorer]
        net.agents[me].record = self.record
        state = TeamState(
            cleared=frozenset(str(n) for n in request.cleared),
            contaminated=frozenset({f"{request.contaminated_m2:.2f} m2"}),
        )
        kind = HelpType.CLEAR_PART if request.clear_part else HelpType.WATCH
        net.agents[me].request_help(kind, (request.point,), state, net.now)
        net.run()
        self.log.extend(net.log)
        self.now_s = net.now + 1.0
        outcome = next(
            (d for _, who, d in net.decisions if who == me and isinstance(d, (HelpFound, DroneNeeded))), None
        )
        gave_up = {who for _, who, d in net.decisions if isinstance(d, GaveUp)}
        x, y = request.point
        if isinstance(outcome, HelpFound):
            helper = self.ids.index(outcome.helper)
            chosen = by_drone[helper]
            how = (
                f"gives up its post ({chosen.recontaminated_m2:.1f} m2 recontaminated), flies"
                if outcome.helper in gave_up
                else "flies"
            )
            self.summary.append(
                f"round {request.round}: {me} (explorer) needs help at ({x:.2f}, {y:.2f}), "
                f"{request.contaminated_m2:.1f} m2 contaminated; {outcome.helper} ({roles[helper].value}) "
                f"{how} {chosen.distance_m:.1f} m and "
                + ("clears the part from there" if request.clear_part else "holds it")
            )
            self.log.append({"event": "help", "t_s": round(net.now, 6), "explorer": me, "helper": outcome.helper})
            return chosen
        reason = outcome.reason if isinstance(outcome, DroneNeeded) else "no decision"
        self.summary.append(
            f"round {request.round}: {me} stuck at ({x:.2f}, {y:.2f}) and no teammate can help "
            f"({reason}): one more drone is needed"
        )
        self.log.append({"event": "drone needed", "t_s": round(net.now, 6), "reason": reason})
        return None


def write_deliberation(log: list[dict], summary: list[str], outdir: Path) -> list[Path]:
    """`deliberation.jsonl` (every protocol message in order, team changes) and a summary."""
    outdir.mkdir(parents=True, exist_ok=True)
    jsonl = outdir / "deliberation.jsonl"
    jsonl.write_text("".join(json.dumps(e) + "\n" for e in log))
    text = outdir / "deliberation.txt"
    text.write_text("\n".join(summary) + "\n")
    return [jsonl, text]
