"""The deliberation protocol: how a team of drones decides who helps whom (sans-IO).

Layer 2 of 5 (README, Layout), below the planner's search and the live manager that both use it;
it imports only `planner.errors` (no MAVLink, no floors, no fleet).

One `Agent` per drone: `handle(envelope, now)`, `poll(now) -> [Envelope]`, `next_deadline()`,
`next_decision()`; the owner calls `request_help(...)` when its drone is stuck at a delegation
point and `finish_task(...)` when its exploration is done. What a drone can offer comes from an
injected `Capability`. `Network` is a deterministic in-memory event loop over agents (the
offline planner's simulated team); live, the same agents run over MAVLink.

Rules (paper order, least commitment): idle drones are asked first, then guards (a guard whose
view is all clear replies idle); while an explorer is busy the failure is not final (a new round
starts when it reports end of task); when every drone is stuck the last one broadcasts a
give-up call and the least-cost volunteer gives up its task (its areas count as recontaminated);
a loop (clearing A recontaminated B, now clearing B would recontaminate A) or no volunteer
means one more drone is needed.
"""

from planner.deliberation.agent import (
    Agent,
    Assigned,
    Capability,
    DroneNeeded,
    GaveUp,
    HelpFound,
    Waiting,
)
from planner.deliberation.errors import DeliberationError, LocalProtocolError
from planner.deliberation.messages import (
    Accept,
    AssistanceRequest,
    Cost,
    EndOfTask,
    Envelope,
    GiveUpCall,
    HelpType,
    Offer,
    Refusal,
    Reject,
    Role,
    RoleQuery,
    RoleReply,
    TeamState,
)
from planner.deliberation.network import Network

__all__ = [
    "Accept",
    "Agent",
    "Assigned",
    "AssistanceRequest",
    "Capability",
    "Cost",
    "DeliberationError",
    "DroneNeeded",
    "EndOfTask",
    "Envelope",
    "GaveUp",
    "GiveUpCall",
    "HelpFound",
    "HelpType",
    "LocalProtocolError",
    "Network",
    "Offer",
    "Refusal",
    "Reject",
    "Role",
    "RoleQuery",
    "RoleReply",
    "TeamState",
    "Waiting",
]
