"""Plan a floor into an OUTDIR that `fleet run` flies: plan.json (checked by the verifier),
missions/ for an origin, and the team planner's deliberation log.

    outcome, written = plan_outdir(floor_path, outdir, PlanOptions(drones=None, origin=origin))
    outdir = outdir_for_run(floor_path, None, options)   # `fleet run FLOOR`: plan first
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from fleet.errors import FleetError, FleetInputError
from missions.export import write_missions
from missions.outdir import Outdir
from planner.floors.floorplan import load_floor
from planner.plan_file import write_plan
from planner.planning import PlanOptions, PlanOutcome, make_plan
from planner.verifier import verify_plan


class PlanRejected(FleetError):
    """The plan made for a run failed the independent check: nothing is flown (a planner bug)."""

    exit_code = 4


def plan_outdir(
    floor_path: str | Path, outdir: str | Path, options: PlanOptions, *, verify: bool = True
) -> tuple[PlanOutcome, list[Path]]:
    """Plans `floor_path` with `options` (which need an origin, or a GeoJSON floor that has
    one) and writes OUTDIR; returns the outcome and the written paths. Planner errors
    (no plan, time limit, bad floor) propagate; a plan the verifier rejects is `PlanRejected`."""
    floor = load_floor(floor_path, origin=options.origin)
    if options.origin is None and floor.origin is None:
        raise FleetInputError(f"{floor_path}: a local floor needs --origin LAT,LON[,ALT] to fly")
    outcome = make_plan(floor, options)
    plan = outcome.plan
    if verify:
        report = verify_plan(plan)
        plan = plan.with_stats(verified=report.cleared)
        outcome = replace(outcome, plan=plan)
        if not report.cleared:
            raise PlanRejected(f"{floor_path}: the plan failed its own verification; nothing was flown")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    write_plan(plan, Outdir(out).plan)
    written = [Outdir(out).plan]
    if outcome.deliberation:
        from planner.cooperation.deliberate import write_deliberation

        written += write_deliberation(list(outcome.deliberation), list(outcome.summary), out)
    written += write_missions(plan, out)
    return outcome, written


def describe_plan(outcome: PlanOutcome, name: str) -> str:
    s = outcome.plan.stats
    how = f" by {s['method']}" if s.get("method") else ""
    how += f" ({s['spares']} of them spares relieving the others)" if s.get("spares") else ""
    return (
        f"planned {name}: {s['drones']} drone(s){how}, path {s['path_length_m']:.1f} m, "
        f"makespan {s['makespan_s']:.1f} s, planning {s['planning_time_s']:.1f} s, verified {s['verified']}"
    )


def outdir_for_run(
    floor_path: str | Path, out: str | Path | None, options: PlanOptions, show: Callable[[str], None] = print
) -> Path:
    """`fleet run FLOOR`: plans into `out` (default FLOOR's folder / "<stem>-run") and returns
    it; an OUTDIR that already journals a run keeps its plan, so the run resumes."""
    floor_path = Path(floor_path)
    outdir = Path(out) if out is not None else floor_path.with_name(f"{floor_path.stem}-run")
    if Outdir(outdir).journal.exists():
        show(f"{outdir} already journals a run of its plan: not planning {floor_path} again")
        return outdir
    drones = "auto" if options.drones is None else options.drones
    show(f"planning {floor_path} for {drones} drone(s) into {outdir}")
    outcome, written = plan_outdir(floor_path, outdir, options)
    show(describe_plan(outcome, floor_path.name))
    for path in written:
        show(f"wrote {path}")
    return outdir
