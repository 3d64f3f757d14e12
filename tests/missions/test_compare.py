from dataclasses import replace

import pytest

from mavlink_io.mission_item import MavCmd, MavFrame
from missions.build import build_missions
from missions.compare import item_differences, mission_differences


@pytest.fixture
def wire(plan, origin):
    return build_missions(plan, origin)[0][0].to_wire()


def test_identical_and_rounded_read_backs_match(wire):
    assert mission_differences(wire, wire, item0_is_home=True) == []
    # what ArduPilot gives back: its own home, file frames, cm altitudes, float32 params,
    # and zeros/any frame for items without a position
    back = [replace(wire[0], x=1, y=2, z=3.0)]
    for it in wire[1:]:
        frame = MavFrame.GLOBAL_RELATIVE_ALT if it.frame == MavFrame.GLOBAL_RELATIVE_ALT_INT else MavFrame.GLOBAL
        back.append(
            replace(it, frame=frame, z=round(it.z * 100) / 100 + 0.004, current=0, param2=it.param2 * (1 + 1e-7))
        )
    assert mission_differences(wire, back, item0_is_home=True) == []


@pytest.mark.parametrize(
    "change, expected",
    [
        (dict(x=+2), "position"),
        (dict(z=+0.02), "altitude"),
        (dict(frame=MavFrame.GLOBAL_INT), "frame"),
        (dict(param1=1.0), "param1 1"),
        (dict(command=MavCmd.NAV_LOITER_UNLIM), "command NAV_LOITER_UNLIM, expected NAV_WAYPOINT"),
        (dict(autocontinue=0), "autocontinue 0"),
    ],
)
def test_real_differences_are_named(wire, change, expected):
    k = 4  # a NAV_WAYPOINT
    assert wire[k].command == MavCmd.NAV_WAYPOINT
    delta = {f: (getattr(wire[k], f) + v if f in ("x", "z") else v) for f, v in change.items()}
    got = list(wire)
    got[k] = replace(wire[k], **delta)
    diffs = mission_differences(wire, got, item0_is_home=True)
    assert len(diffs) == 1 and diffs[0].startswith("item 4 (NAV_WAYPOINT): ") and expected in diffs[0]


def test_count_and_home(wire):
    assert mission_differences(wire, wire[:-1], item0_is_home=True) == [
        f"vehicle holds {len(wire) - 1} items, expected {len(wire)}"
    ]
    moved_home = [replace(wire[0], x=wire[0].x + 100)] + wire[1:]
    assert mission_differences(wire, moved_home, item0_is_home=True) == []
    assert mission_differences(wire, moved_home, item0_is_home=False)[0].startswith("item 0 (NAV_WAYPOINT): position")
    assert item_differences(wire[2], replace(wire[2], param2=2.5))[0] == "param2 2.5, expected 1.25"


def test_arducopter_reads_a_landing_yaw_back_as_a_direction(wire):
    """AP_Mission keeps NAV_LAND's param4 as loiter_ccw and reads back -1 or 1: a relieved
    drone's mission (it ends with NAV_LAND, param4 0) read back from ArduCopter 4.8 SITL has
    param4 1; that is the same mission there, and a real difference anywhere else."""
    land = replace(wire[-1], command=MavCmd.NAV_LAND, param4=0.0)
    sent, back = [*wire[:-1], land], [*wire[:-1], replace(land, param4=1.0)]
    assert mission_differences(sent, back, item0_is_home=True, land_yaw_as_direction=True) == []
    assert mission_differences(sent, back, item0_is_home=True) == [f"item {land.seq} (NAV_LAND): param4 1, expected 0"]
    backwards = [*wire[:-1], replace(land, param4=-1.0)]
    assert mission_differences(sent, backwards, item0_is_home=True, land_yaw_as_direction=True)
