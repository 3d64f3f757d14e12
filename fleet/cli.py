"""`fleet`: the command line. Each subcommand lives in `fleet/commands/<name>.py`."""

from __future__ import annotations

import argparse
import importlib
import sys

from fleet.errors import FleetError
from mavlink_io.errors import MavlinkIOError
from missions.errors import MissionError
from planner.errors import PlannerError

# Each module defines `register(subparsers)`, adding a parser whose default `run(args) -> int`.
# Each package's root error carries the exit status `exit_code`.
COMMANDS = (
    "fleet.commands.plan",
    "fleet.commands.missions",
    "fleet.commands.upload",
    "fleet.commands.inspect",
    "fleet.commands.verify",
    "fleet.commands.sim",
    "fleet.commands.run",
    "fleet.commands.tracks",
    "fleet.commands.console",
    "fleet.commands.demo",
    "fleet.commands.view",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fleet",
        description="Labyrinth: plan, verify, upload and fly guaranteed drone searches of buildings.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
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


if __name__ == "__main__":
    sys.exit(main())
