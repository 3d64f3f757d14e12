"""`fleet`: the command line. Each subcommand lives in `fleet/commands/<name>.py`."""

from __future__ import annotations

import argparse
import importlib
import sys

# Each module defines `register(subparsers)`, adding a parser whose default `run(args) -> int`.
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
)


def _errors() -> tuple[type[BaseException], ...]:
    """Each package's root error; they carry `exit_code`."""
    roots = []
    for mod, name in (
        ("planner.errors", "PlannerError"),
        ("mavlink_io.errors", "MavlinkIOError"),
        ("missions.errors", "MissionError"),
        ("fleet.errors", "FleetError"),
    ):
        try:
            roots.append(getattr(importlib.import_module(mod), name))
        except (ImportError, AttributeError):
            pass
    return tuple(roots)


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
    errors = _errors()
    try:
        return int(args.run(args) or 0)
    except (
        errors
    ) as exc:  # the user's input or an unsolvable problem: one line, no traceback
        print(f"fleet {args.command}: error: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 1)
    except KeyboardInterrupt:
        print(f"fleet {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
