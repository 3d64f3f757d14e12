"""`run_building`: a building plan flown live, one team per level, all levels at once.

Each level's team is one `run_search` of that level's folder (OUTDIR/levels/N: plan.json,
missions/, run.jsonl), in a thread of its own. The building plan's soundness needs every
level's plan to start at the same moment (`planner.levels.search`: a level's landing guards
hold its stair and lift landings from its t = 0 until its search ends, and no landing may
go unseen while another level is still contaminated), so the teams pass a `StartGate`: each
stages at its waypoints 0, then all start together; a team that cannot start (refused,
failed, aborted) makes the others abort before they start. A level whose search is complete
lands: the other levels' guards still hold their landings. Re-planning is per floor and
would drop a level's landing guards, so a building run does not re-plan: a drone in trouble
halts its level (every vehicle of it holds) for the operator. What was flown is checked over
the whole building, each team on the journals' clock (`journal.teams_on_one_clock`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from fleet.errors import FleetError, FleetInputError
from fleet.manager.events import Operator
from fleet.manager.gate import StartGate
from fleet.manager.journal import teams_on_one_clock
from fleet.manager.live import Outcome, RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.client import GroundSession
from missions.outdir import Outdir
from missions.upload import Target
from planner.building_plan import BuildingPlan, read_building_plan
from planner.verifier.building import BuildingReport, verify_building_tracks


@dataclass(frozen=True)
class BuildingOutcome:
    levels: dict[str, Outcome]  # level id -> its team's run
    report: BuildingReport | None  # the flown tracks checked through the stairs and lifts

    @property
    def cleared(self) -> bool:
        done = all(o.phase is RunPhase.DONE for o in self.levels.values())
        return done and self.report is not None and self.report.cleared


def level_targets(plan: BuildingPlan, targets: Sequence[Target]) -> dict[str, list[Target]]:
    """Each level's vehicles, by the drone ids of its plan (unique over the building)."""
    level_of = {d.id: lv.id for lv in plan.levels for d in lv.plan.drones}
    unknown = [t.drone for t in targets if t.drone not in level_of]
    if unknown:
        raise FleetInputError(
            f"the building plan has no drone {', '.join(unknown)} (its drones: {', '.join(level_of)})"
        )
    given = {t.drone for t in targets}
    missing = [d for d in level_of if d not in given]
    if missing:
        raise FleetInputError(f"no vehicle for {', '.join(missing)}: give --vehicle ID=CONNECTION for each drone")
    return {lv.id: [t for t in targets if level_of[t.drone] == lv.id] for lv in plan.levels}


def run_building(
    outdir: str | Path,
    targets: Sequence[Target],
    options: RunOptions | None = None,
    *,
    operator: Callable[[], list[Operator]] = lambda: [],
    show: Callable[[str], None] = print,
    clock: Callable[[], float] = time.time,
    session: Callable[..., GroundSession] = GroundSession,
) -> BuildingOutcome:
    """Flies the building plan in OUTDIR (fleet plan VENUE's output) with `targets`, every
    drone of every level; see the module doc."""
    folder = Outdir(Path(outdir))
    plan = read_building_plan(folder.building_plan)
    teams = level_targets(plan, targets)
    gate = StartGate([lv.id for lv in plan.levels])
    options = replace(options or RunOptions(), replan=False)
    said = _Broadcast(operator, [lv.id for lv in plan.levels])
    outcomes: dict[str, Outcome] = {}
    errors: dict[str, BaseException] = {}
    lock = threading.Lock()

    def fly(level: str, ordinal: int) -> None:
        def say(line: str) -> None:
            with lock:
                show(f"[{level}] {line}")

        try:
            outcomes[level] = run_search(
                folder.level(ordinal).root,
                teams[level],
                options,
                operator=lambda: said.take(level),
                show=say,
                clock=clock,
                session=session,
                gate=(gate, level),
            )
        except Exception as exc:  # reported once every team has stopped
            errors[level] = exc

    threads = [
        threading.Thread(target=fly, args=(lv.id, lv.ordinal), name=f"level-{lv.id}", daemon=True) for lv in plan.levels
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        level, exc = next(iter(errors.items()))
        raise type(exc)(f"level {level}: {exc}") if isinstance(exc, FleetError) else exc
    journals = {lv.id: folder.level(lv.ordinal).journal for lv in plan.levels}
    started = {lv: j for lv, j in journals.items() if outcomes[lv].verification is not None}
    report = verify_building_tracks(plan, teams_on_one_clock(started), cell_m=options.cell_m) if started else None
    return BuildingOutcome(outcomes, report)


class _Broadcast:
    """Operator commands heard once, handed to every team."""

    def __init__(self, source: Callable[[], list[Operator]], teams: Sequence[str]):
        self._source = source
        self._queues: dict[str, list[Operator]] = {t: [] for t in teams}
        self._lock = threading.Lock()

    def take(self, team: str) -> list[Operator]:
        with self._lock:
            heard = self._source()
            for q in self._queues.values():
                q.extend(heard)
            out, self._queues[team] = self._queues[team], []
            return out
