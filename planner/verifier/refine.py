"""Checking again on finer cells when a check leaves only slivers.

A cell counts as seen when its centre is seen, so a seen wedge thinner than a cell can let
the raster's contamination through where no evader can pass, and a staircase notch along a
wall can stay unseen while the wall beside it is watched: slivers that are artefacts of the
resolution. When every failing timing leaves at most `SLIVER_SHARE` of the free area (and at
most `SLIVER_M2`), the whole check is run again on cells half as wide, at most `ROUNDS`
times and while the raster stays under `MAX_FINE_CELLS`, until one clears. The finest check
run decides, and the report names every coarser one (`refined_from`). (A leak through a
wedge a few centimetres wide can leave the same sliver on cells of 0.1 and 0.05 m and none on
0.025 m: the remainder need not shrink on the way.)

This stays conservative: a finer raster follows the free space and each view more closely,
so it misses fewer passages an evader could use, not more; a plan it accepts is one the
default check would accept had the floor been drawn at that resolution. A contamination still
there on the finest cells is reported as it is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from planner.verifier.report import VerificationReport

SLIVER_SHARE = 0.01  # of the free area, per failing timing
SLIVER_M2 = 2.0
ROUNDS = 2
MIN_FINE_CELL_M = 0.02
MAX_FINE_CELLS = 1_000_000


def slivers_only(report: VerificationReport) -> bool:
    """Not cleared only by small contaminated remainders: no problem, every swap held, the
    drones kept their separation."""
    if report.cleared or report.problems or not report.timings or not all(s.held for s in report.swaps):
        return False
    if not report.separated:
        return False
    small = min(SLIVER_M2, SLIVER_SHARE * report.free_area_m2)
    return all(t.cleared or t.contaminated_area_m2 <= small for t in report.timings)


def left_m2(report: VerificationReport) -> float:
    """The largest contaminated area any timing leaves."""
    return max((t.contaminated_area_m2 for t in report.timings), default=0.0)


def refined(report: VerificationReport, check: Callable[[float], VerificationReport]) -> VerificationReport:
    """`report`, or, when it leaves only slivers, the finest of the checks `check(cell_m)` run
    on ever finer cells (see the module doc), with the coarser ones in `refined_from`."""
    tried: list[tuple[float, float]] = []
    while slivers_only(report) and len(tried) < ROUNDS:
        cell_m = round(report.cell_m / 2, 4)
        if cell_m < MIN_FINE_CELL_M or report.free_area_m2 / cell_m**2 > MAX_FINE_CELLS:
            break
        tried.append((report.cell_m, left_m2(report)))
        report = check(cell_m)
    return replace(report, refined_from=tuple(tried)) if tried else report
