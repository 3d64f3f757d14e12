"""Argument types shared by the subcommands (argparse turns their errors into usage lines)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from fleet.errors import FleetInputError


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
