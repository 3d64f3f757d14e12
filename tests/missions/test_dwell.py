"""Waypoint hold times: every waypoint after the first that is not a guard hold carries the
dwell in param1, which survives the wire and the ground-station files."""

import pytest

from mavlink_io.mission_item import MavCmd
from missions.build import build_missions
from missions.dwell import DWELL_S
from missions.errors import MissionInputError
from missions.items import Waypoint, item_from_wire
from missions.wpl import read_wpl, write_wpl


def test_waypoints_after_the_first_hold_for_the_dwell(plan, origin):
    missions, mmap = build_missions(plan, origin, dwell_s=2.5)
    for drone, mission, entry in zip(plan.drones, missions, mmap.drones):
        wire = mission.to_wire()
        holds = [wire[seq].param1 for seq in entry.reach_seq]
        expected = [0.0 if k == 0 or wp.wait_for else 2.5 for k, wp in enumerate(drone.waypoints)]
        assert holds == expected
        assert all(w.param1 == 0.0 for w in wire if w.command == MavCmd.NAV_LOITER_UNLIM)


def test_the_default_dwell_and_none(plan, origin):
    default = build_missions(plan, origin)[0][0].to_wire()
    none = build_missions(plan, origin, dwell_s=0.0)[0][0].to_wire()
    nav = [i for i, w in enumerate(default) if w.command == MavCmd.NAV_WAYPOINT]
    assert DWELL_S in {default[i].param1 for i in nav}
    assert {none[i].param1 for i in nav} == {0.0}


def test_a_hold_time_survives_the_wire_and_the_waypoints_file(plan, origin, tmp_path):
    mission = build_missions(plan, origin, dwell_s=1.5)[0][0]
    item = next(w for w in mission.to_wire() if w.command == MavCmd.NAV_WAYPOINT and w.param1 == 1.5)
    back = item_from_wire(item)
    assert isinstance(back, Waypoint) and back.hold_s == 1.5
    path = write_wpl(mission, tmp_path / "d1.waypoints")
    assert read_wpl(path, firmware=mission.firmware).to_wire() == mission.to_wire()


def test_a_negative_dwell_is_refused(plan, origin):
    with pytest.raises(MissionInputError, match="dwell"):
        build_missions(plan, origin, dwell_s=-1.0)
