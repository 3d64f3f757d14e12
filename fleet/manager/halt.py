"""What a halted run leaves: the contamination the journal's flown tracks cannot rule out."""

from __future__ import annotations

from collections.abc import Sequence

from fleet.manager.journal import flown_tracks
from planner.verifier import VerificationReport, verify_tracks


def halt_report(records: Sequence[dict], *, cell_m: float | None = None) -> tuple[VerificationReport, float]:
    """What the journal says is still contaminated (`flown_tracks` checked: the last plan's
    segment, up to the moment its first lost drone was last heard, if any), and that moment in
    s from that segment's start."""
    flown = flown_tracks(records)
    end = min(flown.lost.values(), default=max(t.t_s[-1] for t in flown.tracks.tracks))
    report = verify_tracks(
        flown.tracks.environment, flown.tracks.tracks, cell_m=cell_m, sensor_range_m=flown.tracks.sensor_range_m
    )
    return report, end


def describe_contamination(report: VerificationReport, at_s: float) -> list[str]:
    """What the check of the flown tracks found, for the terminal: when they cleared the floor,
    or what may still hide the intruder; `at_s`: where the tracks checked end, both in s from
    the start (of the search, or of the re-plan being flown)."""
    if report.problems:
        return [f"the flown tracks cannot be checked: {p}" for p in report.problems]
    t = report.timings[0]
    if t.cleared:
        return [f"the floor was cleared {t.cleared_at_s:.1f} s after the start (flown tracks checked to {at_s:.1f} s)"]
    lines = [
        f"{t.contaminated_area_m2:.1f} m2 may hold the intruder, in {t.region_count} region(s), where the "
        f"flown tracks end ({at_s:.1f} s after the start):"
    ]
    for r in t.regions[:8]:
        x0, y0, x1, y1 = r.bbox
        lines.append(
            f"  {r.area_m2:.1f} m2 around ({r.point[0]:.1f}, {r.point[1]:.1f}), "
            f"box ({x0:.1f}, {y0:.1f})-({x1:.1f}, {y1:.1f})"
        )
    return lines
