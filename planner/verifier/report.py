"""Verification results (frozen dataclasses) and their text and JSON forms."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from planner.verifier.contamination import SweepOutcome, components
from planner.verifier.raster import Raster
from planner.verifier.separation import Separation
from planner.verifier.swaps import SwapCheck

# Regions listed per timing, largest first.
MAX_REGIONS = 5
SEPARATION_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class ContaminatedRegion:
    """A connected contaminated area: its size, a cell centre inside it, its bounding box."""

    area_m2: float
    point: tuple[float, float]
    bbox: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax (m)


@dataclass(frozen=True)
class TimingResult:
    """One timing's outcome: `samples` followed (up to the clearing one), `end_s` the tracks'
    last time. Not cleared: what stays at the end, `regions` its largest parts."""

    name: str
    seed: int | None
    cleared: bool
    cleared_at_s: float | None
    end_s: float
    samples: int
    contaminated_area_m2: float
    region_count: int = 0
    regions: tuple[ContaminatedRegion, ...] = ()

    @property
    def contaminated_points(self) -> tuple[tuple[float, float], ...]:
        return tuple(r.point for r in self.regions)


@dataclass(frozen=True)
class VerificationReport:
    """`cleared` iff nothing blocks the plan, every timing clears the floor and every swap
    (relief) holds make-before-break."""

    cleared: bool
    timings: tuple[TimingResult, ...]
    cell_m: float
    cells: int
    free_area_m2: float
    drones: int
    sensor_range_m: float | None
    position_error_m: float = 0.0  # each drone anywhere flyable within this of its plan (0: on it)
    problems: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    deadlock: tuple[tuple[str, int], ...] | None = None
    separation: Separation | None = None  # the drones' closest approach (plans: nominal timing)
    swaps: tuple[SwapCheck, ...] = ()  # the plan's reliefs, each checked
    separation_m: float | None = None  # the least distance the drones must keep (None: none asked)
    # coarser checks that left only slivers, run again finer (`refine`): (cell_m, m2 left)
    refined_from: tuple[tuple[float, float], ...] = ()

    @property
    def separated(self) -> bool:
        """The drones kept `separation_m` (to a micrometre: the plan's points are rounded)."""
        sep, least = self.separation, self.separation_m
        return sep is None or least is None or sep.distance_m >= least - SEPARATION_TOLERANCE_M

    def to_json(self) -> dict:
        out = asdict(self)
        for t, src in zip(out["timings"], self.timings):
            t["contaminated_points"] = [list(p) for p in src.contaminated_points]
        return out


def timing_result(name: str, seed: int | None, outcome: SweepOutcome, raster: Raster) -> TimingResult:
    mask = outcome.contaminated
    if outcome.cleared_at_s is not None:
        return TimingResult(name, seed, True, outcome.cleared_at_s, outcome.end_s, outcome.samples, 0.0)
    comps = sorted(components(mask, raster.neighbours), key=len, reverse=True)
    regions = tuple(_region(c, raster) for c in comps[:MAX_REGIONS])
    area = float(mask.sum()) * raster.cell_area_m2
    return TimingResult(name, seed, False, None, outcome.end_s, outcome.samples, area, len(comps), regions)


def _region(cells: np.ndarray, raster: Raster) -> ContaminatedRegion:
    x, y = raster.x[cells], raster.y[cells]
    centre = np.argmin((x - x.mean()) ** 2 + (y - y.mean()) ** 2)
    h = raster.cell_m / 2
    return ContaminatedRegion(
        area_m2=len(cells) * raster.cell_area_m2,
        point=(_mm(x[centre]), _mm(y[centre])),
        bbox=(_mm(x.min() - h), _mm(y.min() - h), _mm(x.max() + h), _mm(y.max() + h)),
    )


def _mm(v: float) -> float:
    return round(float(v), 3) + 0.0  # + 0.0: no "-0.0"


def format_report(report: VerificationReport, source: str) -> list[str]:
    """Human-readable lines: the setting, one line per timing, the verdict."""
    rng = "unlimited" if report.sensor_range_m is None else f"{report.sensor_range_m:g} m"
    lines = [
        (
            f"{source}: {report.free_area_m2:.1f} m2 free space, {report.cells} cells of {report.cell_m:g} m, "
            f"{report.drones} drone(s), sensor range {rng}, position error {report.position_error_m:g} m"
        )
    ]
    lines += [f"  note: {n}" for n in report.notes]
    lines += [
        f"  note: on cells of {cell:g} m only slivers were left ({m2:.2f} m2): checked again on finer cells"
        for cell, m2 in report.refined_from
    ]
    if report.refined_from:
        lines.append(f"  note: decided on cells of {report.cell_m:g} m")
    lines += [f"  problem: {p}" for p in report.problems]
    for t in report.timings:
        head = f"  {t.name:<9}"
        if t.cleared:
            lines.append(f"{head} cleared at t = {t.cleared_at_s:.2f} s ({t.samples} samples)")
            continue
        lines.append(
            f"{head} NOT cleared: {t.contaminated_area_m2:.2f} m2 in {t.region_count} region(s) "
            f"still contaminated at the end (t = {t.end_s:.2f} s, {t.samples} samples)"
        )
        for r in t.regions:
            x0, y0, x1, y1 = r.bbox
            lines.append(
                f"      {r.area_m2:.2f} m2 around ({r.point[0]:.2f}, {r.point[1]:.2f}), "
                f"box x {x0:.2f}..{x1:.2f}, y {y0:.2f}..{y1:.2f}"
            )
    flown = bool(report.timings) and report.timings[0].name == "tracks"
    for s in report.swaps:
        if s.held:
            lines.append(
                f"  swap {s.relieved} -> {s.relief} at ({s.point[0]:.2f}, {s.point[1]:.2f}): make-before-break, "
                f"{s.relieved} {'left' if flown else 'leaves'} {s.nominal_gap_s:.2f} s after {s.relief} "
                + ("arrived" if flown else "arrives (nominal)")
            )
        else:
            lines.append(f"  problem: {s.problem()}")
    if report.separation is not None:
        sep = report.separation
        timing = "" if flown else " (nominal timing)"
        least = "" if report.separation_m is None else f", separation {report.separation_m:g} m"
        line = (
            f"closest approach: {sep.drones[0]} and {sep.drones[1]} {sep.distance_m:.2f} m apart "
            f"at t = {sep.t_s:.2f} s{timing}{least}"
        )
        if report.separated:
            lines.append(f"  {line}")
        else:
            lines.append(f"  {'warning' if flown else 'problem'}: {line}: closer than the separation")
    if report.cleared:
        lines.append(f"VERIFIED: every timing ({len(report.timings)}) clears the floor")
    else:
        failed = sum(not t.cleared for t in report.timings)
        why = f"{failed} of {len(report.timings)} timings leave contamination" if report.timings else "see problems"
        broken = sum(not s.held for s in report.swaps)
        why += f", {broken} swap(s) break before make" if broken else ""
        why += "" if report.separated else ", drones closer than the separation"
        lines.append(f"NOT VERIFIED: {why}")
    return lines
