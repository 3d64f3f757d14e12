"""A geofence breach on the mock ArduCopter, in memory (real MAVLink bytes through the codec):
pushed out of the building it reacts as FENCE_ACTION says, as ArduCopter 4.8 SITL did, and the
fleet manager's Observer turns it into one `FenceBreached`."""

from __future__ import annotations

import pytest
from mavlink_io_helpers import Once

from fleet.manager.bridge import Observer
from fleet.manager.events import FenceBreached
from mavlink_io.codec import Codec, mavlink
from mavlink_io.command import CommandSender
from mavlink_io.enums import CopterMode, MavMissionResult, MavParamType
from mavlink_io.errors import MissionAckError
from mavlink_io.memory import MemoryLink, Node
from mavlink_io.mission import MissionDownload, MissionUpload
from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem, MissionType
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.params import ParamWrite
from mavlink_io.streams import StreamRequester
from planner.floors.geodesy import GeoOrigin, LocalFrame

VEHICLE = (1, 1)
INT8 = MavParamType.INT8


class Recorder:
    """Keeps the vehicle's messages of some types."""

    def __init__(self, *types: str):
        self.types, self.seen = types, []

    def handle(self, msg, now):
        if msg.get_type() in self.types:
            self.seen.append(msg)

    def poll(self, now):
        return []

    def next_deadline(self):
        return None


def _polygon(copter, command, ring_ne, start=0):
    items = []
    for k, (n, e) in enumerate(ring_ne):
        lat, lon = copter.geo.to_latlon(n, e)
        items.append(
            MissionItem(
                start + k,
                MavFrame.GLOBAL,
                command,
                0,
                0,
                len(ring_ne),
                0,
                0,
                0,
                round(lat * 1e7),
                round(lon * 1e7),
                0.0,
                MissionType.FENCE,
            )
        )
    return items


def _room(copter):
    """A 12 x 20 m room round home (north -2..10, east -2..18) with a 2 m pillar."""
    room = _polygon(copter, MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, [(-2, -2), (-2, 18), (10, 18), (10, -2)])
    return room + _polygon(copter, MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION, [(4, 8), (4, 10), (6, 10), (6, 8)], 4)


def _setup():
    cfg = CopterConfig.fast()
    copter = MockCopter(cfg, 0.0)
    ground, vehicle = Node(Codec(255, 190), [StreamRequester()]), Node(Codec(*VEHICLE), [copter])
    link = MemoryLink(ground, vehicle)
    return copter, ground, link


def _run(ground, link, op, until=30):
    ground.add(op)
    assert link.run_until(lambda: op.done, until_s=link.now + until)
    return op


@pytest.mark.parametrize(("action", "mode"), [(4, CopterMode.BRAKE), (2, CopterMode.LAND), (0, CopterMode.GUIDED)])
def test_pushed_out_of_the_fence_it_reacts_and_the_observer_says_so_once(action, mode):
    copter, ground, link = _setup()
    fence = _room(copter)
    assert _run(ground, link, MissionUpload(VEHICLE, fence, MissionType.FENCE)).error is None
    back = _run(ground, link, MissionDownload(VEHICLE, MissionType.FENCE)).result
    assert [(it.command, it.param1, it.x, it.y) for it in back] == [(it.command, it.param1, it.x, it.y) for it in fence]
    observer = ground.add(Observer({1: "d1"}, LocalFrame(GeoOrigin(copter.geo.lat0_deg, copter.geo.lon0_deg))))
    seen = ground.add(Recorder("STATUSTEXT", "FENCE_STATUS"))
    # the guided flight out of the room happens with the fence off (ArduCopter refuses a guided
    # target outside an enabled fence), then the fence is enabled: the vehicle is outside it
    setting = {"FENCE_TYPE": (4, INT8), "FENCE_ACTION": (action, INT8)}
    assert not _run(ground, link, ParamWrite(VEHICLE, setting, bytewise=False)).unconfirmed
    for cmd, params in [
        (MavCmd.DO_SET_MODE, (1, CopterMode.GUIDED)),
        (MavCmd.COMPONENT_ARM_DISARM, (1,)),
        (MavCmd.NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 3)),
    ]:
        assert _run(ground, link, CommandSender(VEHICLE, cmd, params)).error is None
    link.run_for(3)
    lat, lon = copter.geo.to_latlon(0.0, 30.0)
    ground.add(
        Once(
            mavlink.MAVLink_set_position_target_global_int_message(
                0, 1, 1, 6, 0b110111111000, round(lat * 1e7), round(lon * 1e7), 3.0, 0, 0, 0, 0, 0, 0, 0, 0
            )
        )
    )
    link.run_for(10)
    assert copter.body.east_m > 25 and not _events(observer).count(FenceBreached("d1"))
    assert not _run(ground, link, ParamWrite(VEHICLE, {"FENCE_ENABLE": (1, INT8)}, bytewise=False)).unconfirmed
    link.run_for(3)
    assert copter.mode == mode
    texts = [m.text for m in seen.seen if m.get_type() == "STATUSTEXT"]
    assert texts.count("Polygon fence breached") == 1
    (status,) = [m for m in seen.seen if m.get_type() == "FENCE_STATUS"]
    assert (status.breach_status, status.breach_count, status.breach_type) == (1, 1, 3)
    assert _events(observer).count(FenceBreached("d1")) == 1


def _l_room(copter):
    """The room with a 6-vertex outline (an L) round the same 4-vertex pillar: polygons of
    different vertex counts, as real buildings give."""
    outline = [(-2, -2), (-2, 18), (10, 18), (10, 12), (14, 12), (14, -2)]
    room = _polygon(copter, MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, outline)
    return room + _polygon(copter, MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION, [(4, 8), (4, 10), (6, 10), (6, 8)], 6)


@pytest.mark.parametrize("room", [_room, _l_room])
def test_inside_the_room_and_off_the_pillar_no_breach(room):
    copter, ground, link = _setup()
    _run(ground, link, MissionUpload(VEHICLE, room(copter), MissionType.FENCE))
    observer = ground.add(Observer({1: "d1"}, LocalFrame(GeoOrigin(copter.geo.lat0_deg, copter.geo.lon0_deg))))
    _run(ground, link, ParamWrite(VEHICLE, {"FENCE_TYPE": (4, INT8), "FENCE_ENABLE": (1, INT8)}, bytewise=False))
    for cmd, params in [
        (MavCmd.DO_SET_MODE, (1, CopterMode.GUIDED)),
        (MavCmd.COMPONENT_ARM_DISARM, (1,)),
        (MavCmd.NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 3)),
    ]:
        _run(ground, link, CommandSender(VEHICLE, cmd, params))
    link.run_for(5)
    assert copter.mode == CopterMode.GUIDED and not copter.fence_breached
    assert FenceBreached("d1") not in _events(observer)


@pytest.mark.parametrize(
    ("change", "code"),
    [("vertex count", MavMissionResult.ERROR), ("too many", MavMissionResult.NO_SPACE)],
)
def test_a_fence_the_firmware_refuses(change, code):
    copter, ground, link = _setup()
    fence = _room(copter)
    if change == "vertex count":  # a vertex saying its polygon has 5 (AC_PolyFence_loader: "Unexpected vertex count")
        fence[2] = MissionItem(
            *(getattr(fence[2], f) for f in ("seq", "frame", "command", "current", "autocontinue")),
            5.0,
            0,
            0,
            0,
            fence[2].x,
            fence[2].y,
            0.0,
            MissionType.FENCE,
        )
    else:  # SITL: "Only 70 items are supported"
        fence = [it for k in range(9) for it in _room(copter)][:72]
    up = _run(ground, link, MissionUpload(VEHICLE, fence, MissionType.FENCE))
    assert isinstance(up.error, MissionAckError) and up.error.code == code
    assert copter.missions.items(MissionType.FENCE) == []


def _events(observer):
    """What the observer heard since it was last asked, without when."""
    return [e for _, e in observer.drain()]
