"""`fleet tracks OUTDIR/run.jsonl -o tracks.json`: what a live run flew, as pursuit-tracks/1."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fleet.commands.arguments import add_output
from fleet.errors import FleetInputError
from fleet.manager.journal import flown_tracks, read_journal
from planner.verifier import tracks_to_json

DESCRIPTION = (
    "Read OUTDIR/run.jsonl and write every drone's flown positions in the plan's local "
    "metres, time in seconds from the start of the search, from the start to the end of the "
    "search (a lost drone's until it was last heard), as a pursuit-tracks/1 file that "
    "`fleet verify` and other tools can check."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("journal", metavar="RUN.jsonl", help="the journal of a `fleet run`")
    add_output(p, required=True, metavar="TRACKS.json", old=("--output",), help="file to write")


def run(args: argparse.Namespace) -> int:
    flown = flown_tracks(read_journal(args.journal))
    try:
        Path(args.out).write_text(json.dumps(tracks_to_json(flown.tracks), indent=1) + "\n")
    except OSError as exc:
        raise FleetInputError(f"{args.out}: cannot write: {exc.strerror}") from None
    points = sum(len(t.t_s) for t in flown.tracks.tracks)
    span = max(t.t_s[-1] for t in flown.tracks.tracks)
    lost = "".join(f"; {d} lost at {t:.1f} s" for d, t in flown.lost.items())
    print(f"{len(flown.tracks.tracks)} drones, {points} points over {span:.1f} s written to {args.out}{lost}")
    return 0
