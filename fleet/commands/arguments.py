"""Argument types shared by the subcommands (argparse turns their errors into usage lines)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path

from fleet.errors import FleetInputError
from planner.endurance import RESERVE_S
from planner.errors import OriginError
from planner.floors.geodesy import GeoOrigin, parse_origin
from planner.plan_file import Endurance


def number(kind: str, *, positive: bool = True) -> Callable[[str], float]:
    """A finite number, positive (or with `positive=False` non-negative); `kind` names it in errors."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind}, got {text!r}") from None
        if not math.isfinite(value) or value < 0 or (positive and value == 0):
            raise argparse.ArgumentTypeError(
                f"expected a {'positive' if positive else 'non-negative'} {kind}, got {text!r}"
            )
        return value

    return parse


def origin_option(text: str | None) -> GeoOrigin | None:
    """`--origin LAT,LON[,ALT]` (None: not given); a bad one is an `OriginError` "--origin: ..."."""
    if text is None:
        return None
    try:
        return parse_origin(text, field="")
    except OriginError as exc:
        raise OriginError(f"--origin: {exc}") from None


def note_floor_units(path: str | Path) -> None:
    """Says on stderr that a local JSON floor without "units" is read in metres (the rule of
    `planner.floors.formats`); nothing for other floors, or files the loader will refuse."""
    path = Path(path)
    if path.suffix.lower() == ".wkt":
        return
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return
    if isinstance(data, dict) and "outer" in data and "units" not in data:
        print(f'note: {path}: no "units": coordinates read as metres (add "units": "m", "cm" or "mm")', file=sys.stderr)


def add_worker_arguments(p: argparse.ArgumentParser) -> None:
    """--workers N and --scheduler ADDRESS: where independent planning and checking tasks run."""
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes for independent tasks (default: the number of cores; 1: none)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:8786",
        help="run independent tasks on this Dask distributed scheduler instead (needs labyrinth[dask])",
    )


def add_sensor_range(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """`--sensor-range M`: the planner's `sensor_range_m` (unset: a drone sees along its whole line of sight)."""
    p.add_argument(
        "--sensor-range",
        type=number("range in metres"),
        default=None,
        metavar="M",
        help="a drone recognises a person only within M metres of its centre, at flight altitude "
        "(default: along its whole line of sight)",
    )


DEFAULT_POSITION_ERROR_M = 0.3  # the missions' waypoint radius (WP_RADIUS_M 0.3 in sitl_configs)


def add_position_error(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """`--position-error M`: the planner's `position_error_m` (unset: `position_error`'s default)."""
    p.add_argument(
        "--position-error",
        type=float,
        default=None,
        metavar="M",
        help="plan for drones anywhere within M metres of their points, at waypoints, guard posts "
        f"and along every leg (default {DEFAULT_POSITION_ERROR_M:g}, the missions' waypoint radius; "
        "0: point plans)",
    )


def position_error(value: float | None) -> float:
    """`--position-error`'s value, its default when unset; a negative or non-finite one is
    FleetInputError (one line)."""
    if value is None:
        return DEFAULT_POSITION_ERROR_M
    if not (math.isfinite(value) and value >= 0):
        raise FleetInputError(f"--position-error must be 0 or more metres, got {value:g}")
    return value


def add_endurance(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """`--endurance S`, `--reserve S`, `--spares-at X,Y`, `--separation M`: the planner's
    `Endurance`, spares' pad and the least distance between airborne drones."""
    p.add_argument(
        "--endurance",
        type=number("time in seconds"),
        default=None,
        metavar="S",
        help="seconds of flight per battery: a drone whose flight outlasts it less the reserve is relieved "
        "make-before-break by a spare (default: unlimited)",
    )
    p.add_argument(
        "--reserve",
        type=number("time in seconds", positive=False),
        default=None,
        metavar="S",
        help=f"seconds of each battery kept back, with --endurance (default {RESERVE_S:g}: a late relief, "
        "the waypoint dwells nominal timing leaves out, the landing)",
    )
    p.add_argument(
        "--spares-at",
        type=xy_option,
        default=None,
        metavar="X,Y",
        help="where the spares take off, with --endurance (default: the first drone's start)",
    )
    p.add_argument(
        "--separation",
        type=number("distance in metres"),
        default=None,
        metavar="M",
        help="least distance, centre to centre, between two airborne drones: reliefs keep it and the plan's "
        "verification fails below it (default with --endurance: 2 x clearance + 0.5 m, the gap team starts keep; "
        "without: unchecked)",
    )


def endurance_option(args: argparse.Namespace) -> Endurance | None:
    """`--endurance` and `--reserve` as an `Endurance` (None: unlimited); FleetInputError (one
    line) for a reserve without an endurance or not below it."""
    if args.endurance is None:
        if args.reserve is not None or args.spares_at is not None:
            raise FleetInputError("--reserve and --spares-at need --endurance S")
        return None
    reserve_s = RESERVE_S if args.reserve is None else args.reserve
    if not reserve_s < args.endurance:
        raise FleetInputError(f"--reserve {reserve_s:g} s leaves no flight of --endurance {args.endurance:g} s")
    return Endurance(args.endurance, reserve_s)


def xy_option(text: str) -> tuple[float, float]:
    """`X,Y` in metres."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected finite X,Y, got {text!r}")
    return (x, y)


class _OldSpelling(argparse.Action):
    """Stores like the option it renames; said on stderr when the old spelling is the one typed."""

    def __init__(self, *args, hidden: tuple[str, ...] = (), **kwargs):
        super().__init__(*args, **kwargs)
        self.hidden = hidden

    def __call__(self, parser, namespace, values, option_string=None):
        if option_string in self.hidden:
            print(
                f"{parser.prog}: note: {option_string} is now {self.option_strings[-1]} "
                "(the old spelling goes in the next release)",
                file=sys.stderr,
            )
        setattr(namespace, self.dest, values)


def add_renamed(
    p: argparse.ArgumentParser | argparse._ArgumentGroup, *names: str, old: tuple[str, ...], **kwargs
) -> argparse.Action:
    """An option spelled `names`, still accepting its `old` spellings for one release: they parse,
    but --help and usage errors show `names` alone."""
    action = p.add_argument(*names, *old, action=_OldSpelling, hidden=old, **kwargs)
    action.option_strings = list(names)
    return action


def add_output(
    p: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    help: str,
    metavar: str = "OUTDIR",
    old: tuple[str, ...] = (),
    **kwargs,
) -> argparse.Action:
    """`-o/--out`: where a command writes (the same name in every command; `old` spellings hidden)."""
    return add_renamed(p, "-o", "--out", old=old, metavar=metavar, help=help, **kwargs)


def add_outdir(p: argparse.ArgumentParser, help: str, *, metavar: str = "OUTDIR", **kwargs) -> argparse.Action:
    """The OUTDIR a command reads (`missions.outdir.Outdir`): the first positional argument."""
    return p.add_argument("outdir", metavar=metavar, help=help, **kwargs)
