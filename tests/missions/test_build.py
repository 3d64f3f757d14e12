import math

import pytest

from mavlink_io.mission_item import MavCmd, MavFrame
from missions.build import build_missions
from missions.errors import MissionInputError
from missions.items import Home
from missions.mission import End, Firmware
from planner.floors.geodesy import LocalFrame


def _local(frame, item):
    x, y = frame.to_local(item.y / 1e7, item.x / 1e7)
    return float(x), float(y)


@pytest.mark.parametrize("firmware", list(Firmware))
@pytest.mark.parametrize("end", [e for e in End if e is not End.HOME])
def test_missions_follow_the_plan_and_the_map(plan, origin, firmware, end):
    missions, mmap = build_missions(plan, origin, firmware=firmware, end=end)
    frame = LocalFrame(origin)
    assert [m.drone for m in missions] == [d.id for d in plan.drones]
    for drone, mission, entry in zip(plan.drones, missions, mmap.drones):
        wire = mission.to_wire()
        assert [w.seq for w in wire] == list(range(len(wire)))
        assert entry.mission_count == len(wire)
        cmds = [w.command for w in wire]
        base = 1 if firmware is Firmware.ARDUPILOT else 0
        if base:
            assert isinstance(mission.vehicle_items[0], Home)
            assert wire[0].frame == MavFrame.GLOBAL_INT and wire[0].z == origin.alt_m
        assert cmds[base : base + 2] == [MavCmd.NAV_TAKEOFF, MavCmd.DO_CHANGE_SPEED]
        assert wire[base].z == plan.altitude_m
        assert wire[base + 1].param2 == plan.speed_m_s
        # every plan waypoint is reached by exactly one NAV_WAYPOINT, in order, at its position
        nav_wp = [w.seq for w in wire[base:] if w.command == MavCmd.NAV_WAYPOINT]
        assert list(entry.reach_seq) == nav_wp
        assert len(nav_wp) == len(drone.waypoints)
        for k, wp in enumerate(drone.waypoints):
            item = wire[entry.reach_seq[k]]
            assert item.frame == MavFrame.GLOBAL_RELATIVE_ALT_INT and item.z == plan.altitude_m
            assert math.dist(_local(frame, item), (wp.x, wp.y)) < 0.012  # 1e-7 deg quantisation
            hold = entry.hold_at(k)
            assert (hold is not None) == bool(wp.wait_for)
            if hold:
                assert hold.wait_for == wp.wait_for
                assert hold.seq == entry.reach_seq[k] + 1
                loiter = wire[hold.seq]
                assert loiter.command == MavCmd.NAV_LOITER_UNLIM
                assert (loiter.x, loiter.y, loiter.z) == (item.x, item.y, item.z)
                assert hold.resume_seq == hold.seq + 1 < len(wire)
        # takeoff where the drone starts
        assert (wire[base].x, wire[base].y) == (wire[entry.reach_seq[0]].x, wire[entry.reach_seq[0]].y)
        last = wire[entry.end_seq]
        assert entry.end_seq == len(wire) - 1
        expected = {End.HOLD: MavCmd.NAV_LOITER_UNLIM, End.LAND: MavCmd.NAV_LAND, End.RTL: MavCmd.NAV_RETURN_TO_LAUNCH}[
            end
        ]
        assert last.command == expected
        if end is not End.RTL:
            final = wire[entry.reach_seq[-1]]
            assert (last.x, last.y) == (final.x, final.y)


def test_px4_is_the_ardupilot_mission_without_home(plan, origin):
    ap, ap_map = build_missions(plan, origin, firmware=Firmware.ARDUPILOT)
    px, px_map = build_missions(plan, origin, firmware=Firmware.PX4)
    for a, p, am, pm in zip(ap, px, ap_map.drones, px_map.drones):
        assert a.items == p.items
        assert [w.seq for w in p.to_wire()] == [w.seq - 1 for w in a.to_wire()[1:]]
        assert [s - 1 for s in am.reach_seq] == list(pm.reach_seq)
        assert [(h.seq - 1, h.resume_seq - 1) for h in am.holds] == [(h.seq, h.resume_seq) for h in pm.holds]


def test_holds_of_the_fixture(plan, origin):
    _, mmap = build_missions(plan, origin)
    assert [h.waypoint for h in mmap.drone("d1").holds] == [1]
    assert [h.waypoint for h in mmap.drone("d2").holds] == [3]
    # d1: home, takeoff, speed, wp0, wp1, hold, wp2, wp3, end
    assert mmap.drone("d1").reach_seq == (3, 4, 6, 7)
    assert mmap.drone("d1").waypoint_of_seq(6) == 2
    assert mmap.drone("d1").waypoint_of_seq(5) is None


def test_home_is_no_missions_own_end(plan, origin):
    with pytest.raises(MissionInputError, match="flown by fleet run"):
        build_missions(plan, origin, end=End.HOME)


@pytest.mark.parametrize("kw", [{"altitude_m": 0.0}, {"speed_m_s": -1.0}])
def test_bad_plan_parameters(make_plan, origin, kw):
    with pytest.raises(MissionInputError):
        build_missions(make_plan(**kw), origin)


def test_relieved_drone_holds_its_hand_over_then_lands_and_the_spare_takes_off_late(origin):
    from missions.mission_map import Launch, mission_map_from_json
    from planner.floors.catalogue import convex_room
    from planner.plan_file import DronePlan, Endurance, Plan, Relief, ReliefKind, WaitFor, Waypoint

    guard = DronePlan("d1", (Waypoint(1, 1), Waypoint(3, 2, (WaitFor("s1", 1),))), lands=True)
    spare = DronePlan("s1", (Waypoint(1, 3), Waypoint(3, 2, (WaitFor("d1", 1),))), takeoff_s=40.0)
    plan = Plan(
        convex_room(),
        (guard, spare),
        endurance=Endurance(100.0, 10.0),
        reliefs=(Relief("s1", "d1", 1, 1, ReliefKind.GUARD, 40.0, 42.2, 1),),
    )
    for end in (End.HOLD, End.LAND, End.RTL):
        missions, mmap = build_missions(plan, origin, end=end)
        g, s = (m.to_wire() for m in missions)
        gmap, smap = mmap.drones
        # d1 waits at its hand-over point for s1 (a hold the run releases), then lands there, whatever the end
        (hold,) = gmap.holds
        assert hold.wait_for == (WaitFor("s1", 1),) and g[hold.seq].command == MavCmd.NAV_LOITER_UNLIM
        assert g[hold.resume_seq].command == MavCmd.NAV_LAND == g[-1].command
        assert s[-1].command == {End.HOLD: MavCmd.NAV_LOITER_UNLIM, End.LAND: MavCmd.NAV_LAND}.get(
            end, MavCmd.NAV_RETURN_TO_LAUNCH
        )
        assert (gmap.launch, gmap.lands, smap.lands) == (None, True, False)
        assert smap.launch == Launch(40.0, "d1", 1, pytest.approx(2.2))
        assert mission_map_from_json(mmap.to_json()).drones == mmap.drones
