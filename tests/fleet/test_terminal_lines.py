"""What the terminal says of a run: warm-up status lines, the journal check's times, the table's
mission item beside the waypoints reached."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from fleet.console import mission_item, row_from_state, rows_from_run
from fleet.manager.halt import describe_contamination
from fleet.manager.run_state import DronePhase, DroneView
from fleet.manager.warmup import WarmupLines, check_name
from mavlink_io.enums import MavAutopilot
from mavlink_io.telemetry import VehicleState

_FIELDS = {f.name: None for f in dataclasses.fields(VehicleState)}


def _state(**changes) -> VehicleState:
    base = dict(_FIELDS, sysid=1, compid=1, autopilot=MavAutopilot.ARDUPILOTMEGA, mode="LAND", statustexts=())
    return VehicleState(**{**base, **changes, "link_ok": True})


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


def test_mission_item_counts_the_missions_own_items():
    assert mission_item(1, 12, 1) == "1/12"  # ArduPilot: item 0 is home, seq 1 the first flown
    assert mission_item(12, 12, 1) == "12/12"
    assert mission_item(0, 12, 0) == "1/12"  # PX4: no home item
    assert mission_item(None, 12, 1) == "-" and mission_item(0, 0, 1) == "-"  # no mission
    # what MISSION_CURRENT says (its total excludes home), as fleet console shows it
    assert row_from_state("d1", _state(mission_seq=12, mission_total=12)).item == "12/12"


def test_a_landed_drone_that_flew_everything_shows_its_last_item():
    view = DroneView("d1", DronePhase.LANDED, False, None, None, 0, 9, 9, None)
    coord = SimpleNamespace(
        view=lambda: [view],
        config=SimpleNamespace(first_seq=1),
        drones={"d1": SimpleNamespace(map=SimpleNamespace(mission_count=14))},  # home and 13 items
    )
    # ArduCopter resets its current item to 0 on landing
    fleet = SimpleNamespace(
        state=lambda d: _state(mission_seq=0, mission_total=13),
        session=lambda d: SimpleNamespace(link=SimpleNamespace(clock=lambda: 0.0)),
    )
    (row,) = rows_from_run(coord, fleet)
    assert row.role == "landed 9/9" and row.item == "13/13"
