"""What the terminal says of a run: warm-up status lines, the journal check's times."""

from __future__ import annotations

from types import SimpleNamespace

from fleet.manager.halt import describe_contamination
from fleet.manager.warmup import WarmupLines, check_name


def test_warmup_texts_fold_into_one_line_per_change():
    lines: list[str] = []
    clock = iter([0.0, 3.0, 12.0]).__next__
    warmup = WarmupLines(lines.append, clock=clock)
    warmup.tell("d1", ["PreArm: EKF attitude is bad", "PreArm: Need Position Estimate"])
    warmup.tell("d1", ["PreArm: EKF attitude is bad", "PreArm: Need Position Estimate"])  # the same again
    warmup.tell("d1", ["PreArm: Accels inconsistent"])
    warmup.tell("d1", [])  # nothing fresh
    assert lines == [
        "d1 warming up (not an error), waits for: EKF, position estimate (3 s)",
        "d1 warming up (not an error), waits for: accelerometers (12 s)",
    ]
    assert check_name("Preflight Fail: Compass not calibrated") == "compass"


def _report(**timing):
    return SimpleNamespace(problems=[], timings=[SimpleNamespace(**timing)])


def test_journal_check_lines_say_what_each_time_is():
    lines = describe_contamination(_report(cleared=True, cleared_at_s=1.9), 2.0)
    assert lines == ["the floor was cleared 1.9 s after the start (flown tracks checked to 2.0 s)"]
    region = SimpleNamespace(area_m2=2.5, point=(1.0, 2.0), bbox=(0.0, 1.0, 2.0, 3.0))
    lines = describe_contamination(
        _report(cleared=False, contaminated_area_m2=2.5, region_count=1, regions=[region]), 7.25
    )
    assert (
        lines[0] == "2.5 m2 may hold the intruder, in 1 region(s), where the flown tracks end (7.2 s after the start):"
    )
