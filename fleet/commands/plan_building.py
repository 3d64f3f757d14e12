"""`fleet plan VENUE -o OUTDIR` without `--level`: every level of a building planned, the portals
held, the whole verified through the stairs and lifts; OUTDIR/building_plan.json and one
folder per level (OUTDIR/levels/ORDINAL: plan.json, plan.png, missions when georeferenced), and
OUTDIR/building.png, a panel per level."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fleet.errors import FleetError
from missions.outdir import Outdir
from planner.building_plan import write_building_plan
from planner.floors.building import Building
from planner.levels.search import plan_building, summary_line
from planner.plan_file import write_plan
from planner.planning import PlanOptions
from planner.verifier.building import format_building_report, verify_building


class BuildingVerificationFailed(FleetError):
    """Our own building plan failed the independent check: a planner bug."""

    exit_code = 4


def run_building(args: argparse.Namespace, building: Building, options: PlanOptions, mapper) -> int:
    out = Outdir(Path(args.out))
    plan = plan_building(building, options, mapper=mapper)
    report = None
    if not args.no_verify:
        report = verify_building(plan, mapper=mapper)
        plan = plan.with_stats(verified=report.cleared)
    out.root.mkdir(parents=True, exist_ok=True)
    write_building_plan(plan, out.building_plan)
    written = [out.building_plan]
    from planner.render import render_panels, render_plan  # Pillow: only when a picture is drawn

    for lv in plan.levels:
        files = out.level(lv.ordinal)
        files.root.mkdir(parents=True, exist_ok=True)
        write_plan(lv.plan, files.plan)
        landings = [(p.id, a.footprint) for p in plan.portals for a in p.landings if a.level == lv.id]
        render_plan(
            lv.plan,
            files.picture,
            parts=tuple(f for _, f in landings),
            part_labels=tuple(name for name, _ in landings),
            part_name="stair or lift landing",
            title=f"{building.name} level {lv.name}: {len(lv.plan.drones)} drones "
            f"({lv.plan.stats['landing_guards']} at stair and lift landings)",
        )
        written += [files.plan, files.picture]
        if lv.plan.origin is not None:
            from missions.export import write_missions

            written += write_missions(lv.plan, files.root, firmware=args.firmware, dwell_s=args.dwell)
    render_panels(
        [out.level(lv.ordinal).picture for lv in plan.levels],
        out.building_picture,
        title=f"{building.name}: {len(plan.levels)} levels, {summary_line(plan)}",
    )
    written.append(out.building_picture)
    s = plan.stats
    print(
        f"planned {building.name}: {len(plan.levels)} levels, {len(plan.portals)} portals (stairs, lifts), "
        f"{summary_line(plan)}, planning {s['planning_time_s']:.2f} s, verified {s['verified']}"
    )
    for path in written:
        print(f"wrote {path}")
    if report is not None:
        lines = format_building_report(report, str(out.building_plan))
        if not report.cleared:
            for line in lines:
                print(line, file=sys.stderr)
            raise BuildingVerificationFailed("BUG: the building plan failed its own verification (kept in OUTDIR)")
        print(lines[0])
        print(lines[-1])
    return 0
