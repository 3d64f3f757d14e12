"""`fleet view OUTDIR --web [HOST:]PORT | -o replay.html`: replay a search from its journal."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fleet.commands.arguments import add_outdir, add_output
from fleet.errors import FleetInputError
from fleet.manager.journal import read_journal
from fleet.web.live import parse_address, require_aiohttp
from fleet.web.regions import polygon_json
from fleet.web.view import RunView
from missions.outdir import Outdir
from planner.building_plan import read_building_plan

# A replay's frames: about this many over the run, each at least MIN and at most MAX apart.
FRAMES = 1500
MIN_FRAME_S, MAX_FRAME_S = 0.05, 2.0
LIVE_FRAME_S = 0.5  # for a search still being flown


DESCRIPTION = (
    "Replay the search journaled in OUTDIR/run.jsonl: the map with the drones, their "
    "routes and guard posts, and the area that may still hide the intruder (the journal check's), "
    "with a time slider and play/pause. --web serves it (a search still being flown keeps "
    "growing on the page); -o/--out writes one self-contained HTML file that opens with no server."
)


def arguments(p: argparse.ArgumentParser) -> None:
    add_outdir(p, "the folder of a run (plan.json, missions/, run.jsonl)", type=Path)
    p.add_argument(
        "--web", metavar="[HOST:]PORT", help="serve the replay on http://HOST:PORT/ (host 127.0.0.1 unless given)"
    )
    add_output(
        p, old=("--export",), type=Path, metavar="FILE.html", help="write the replay as one self-contained HTML file"
    )
    p.add_argument("--cell", type=float, metavar="M", help="raster cell of the contamination (default: from the floor)")


def _building(args: argparse.Namespace, address) -> int:
    """A building's run (`fleet run` of a building plan): one page, a level selector over the
    levels' replays."""
    from fleet.web.export import LevelReplay, building_html

    if address is not None or args.out is None:
        raise FleetInputError(
            f"{args.outdir}: a building's run is replayed with -o FILE.html (a level selector); "
            "to serve one level, fleet view OUTDIR/levels/N --web PORT"
        )
    folder = Outdir(args.outdir)
    plan = read_building_plan(folder.building_plan)
    levels = []
    for lv in plan.levels:
        journal = folder.level(lv.ordinal).journal
        if not journal.is_file():
            print(f"level {lv.name}: no journal ({journal}): not flown", file=sys.stderr)
            continue
        view = RunView(journal.parent, frame_s=frame_s(read_journal(journal)), cell_m=args.cell)
        view.refresh()
        if not view.finished:
            view.close()
        portals = sorted({p.id for p in plan.portals for a in p.landings if a.level == lv.id})
        guards = [d.id for d in lv.plan.drones[len(lv.plan.drones) - int(lv.plan.stats.get("landing_guards", 0)) :]]
        held = f"landings of {', '.join(portals)}; held by {', '.join(guards)}" if portals else "no stairs or lifts"
        view.portals = [
            {"id": p.id, "category": p.category, "landing": polygon_json(a.footprint), "held_by": guards}
            for p in plan.portals
            for a in p.landings
            if a.level == lv.id
        ]
        levels.append(LevelReplay(f"{lv.name} ({lv.id})", held, view))
    if not levels:
        raise FleetInputError(f"{args.outdir}: no level was flown (levels/N/run.jsonl)")
    try:
        args.out.write_text(building_html(plan.name, levels), encoding="utf-8")
    except OSError as exc:
        raise FleetInputError(f"{args.out}: cannot write: {exc.strerror}") from None
    print(f"wrote {args.out} ({len(levels)} level(s))")
    return 0


def frame_s(records: list[dict]) -> float:
    duration = records[-1]["t"] - records[0]["t"]
    return min(MAX_FRAME_S, max(MIN_FRAME_S, duration / FRAMES))


def run(args: argparse.Namespace) -> int:
    if args.web is None and args.out is None:
        raise FleetInputError("give --web [HOST:]PORT to serve the replay, or -o FILE.html to write it")
    address = parse_address(args.web) if args.web is not None else None
    if Outdir(args.outdir).building_plan.is_file() and not Outdir(args.outdir).plan.is_file():
        return _building(args, address)
    if address is not None:
        require_aiohttp()
    journal = Outdir(args.outdir).journal
    if not journal.is_file():
        raise FleetInputError(f"{journal}: no journal here (fleet run or fleet demo writes it)")
    view = RunView(args.outdir, frame_s=frame_s(read_journal(journal)), cell_m=args.cell)
    view.refresh()
    if not view.finished and address is not None and view.frame_s < LIVE_FRAME_S:
        view = RunView(args.outdir, frame_s=LIVE_FRAME_S, cell_m=args.cell)  # a search going on: it grows
        view.refresh()
    if args.out is not None:
        from fleet.web.export import replay_html

        if not view.finished:
            view.close()  # what the journal holds so far
        try:
            args.out.write_text(replay_html(view), encoding="utf-8")
        except OSError as exc:
            raise FleetInputError(f"{args.out}: cannot write: {exc.strerror}") from None
        print(f"wrote {args.out} ({len(view.frames)} frames, {view.frames[-1]['t_s']:.1f} s of the run)")
    if address is not None:
        from fleet.web.server import WebServer

        server = WebServer(view, address)
        print(f"replay of {journal}: {server.start()}" + ("" if view.finished else " (the run goes on: it grows)"))
        print("Ctrl-C to stop", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            server.stop()
    return 0
