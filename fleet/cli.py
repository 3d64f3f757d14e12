"""`fleet`: the command line. Each subcommand lives in `fleet/commands/<name>.py`."""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import os
import re
import sys

from fleet.errors import FleetError
from mavlink_io.errors import MavlinkIOError
from missions.errors import MissionError
from planner.errors import PlannerError

# Each command lives in `fleet/commands/<name>.py`: its `DESCRIPTION`, `arguments(parser)` adding
# its options and `run(args) -> int`. Only the command given is imported, so `fleet --help`
# and short commands start fast. Each package's root error carries the exit status `exit_code`.
COMMANDS = {
    "plan": "plan a guaranteed search of a floor and verify it",
    "missions": "write autopilot missions (.waypoints, .plan) and mission_map.json for a plan",
    "upload": "upload OUTDIR/missions to the vehicles and verify them by reading back",
    "inspect": "validate a floor plan and summarise it",
    "verify": "check that a plan (or flown tracks) clears the floor against a worst-case evader",
    "sim": "run mock ArduCopter vehicles on TCP 127.0.0.1:5760+10*i like SITL",
    "run": "fly the planned search of OUTDIR live: checks, upload, take-off, holds released on arrival",
    "tracks": "export the trajectories a live run flew (from its journal) as pursuit-tracks/1",
    "console": "live table of every MAVLink vehicle heard, with pause / resume / abort / release",
    "demo": "plan a bundled floor, fly it live against mock drones, verify the journal",
    "view": "replay a search from OUTDIR/run.jsonl in a browser (--web), or write it as one HTML file (-o)",
}


def _version() -> str:
    """The installed package's version (pyproject.toml's, from the package metadata)."""
    try:
        return importlib.metadata.version("labyrinth")
    except importlib.metadata.PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The CLI parser; only `command`'s module is imported (None: every one, for tests)."""
    parser = argparse.ArgumentParser(
        prog="fleet",
        description="Labyrinth: plan, verify, upload and fly guaranteed drone searches of buildings.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_text in COMMANDS.items():
        if command is None or name == command:
            module = importlib.import_module(f"fleet.commands.{name}")
            p = sub.add_parser(name, help=help_text, description=module.DESCRIPTION)
            module.arguments(p)
            p.set_defaults(run=module.run)
        else:
            sub.add_parser(name, help=help_text, add_help=False)
    return parser


def _command(argv: list[str]) -> str:
    """The command named in `argv` ("" when none is: the top-level help or a usage error)."""
    for arg in argv:
        if not arg.startswith("-"):
            return arg if arg in COMMANDS else ""
    return ""


def _negative_values(argv: list[str]) -> list[str]:
    """`--origin -35.36,149.16` as `--origin=-35.36,149.16`: argparse takes a value that starts
    with "-" and is not a plain number for an option (southern latitudes, western longitudes)."""
    out: list[str] = []
    for tok in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and re.match(r"-\d", tok):
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def main(argv: list[str] | None = None) -> int:
    argv = _negative_values(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(_command(argv))
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (PlannerError, MavlinkIOError, MissionError, FleetError) as exc:
        # the user's input, a vehicle's refusal or an unsolvable problem: one line, no traceback
        print(f"fleet {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"fleet {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`fleet plan ... | head`): stop quietly, as the Unix tools do
        _quiet_stdout()
        return 141


def _quiet_stdout() -> None:
    """Points stdout at /dev/null, so that the interpreter's final flush raises nothing more."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no real stdout (tests capture it): nothing to flush
        pass


if __name__ == "__main__":
    sys.exit(main())
