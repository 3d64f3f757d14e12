"""The building's geofence on real ArduCopter SITL (speed-up 5): `upload_missions` puts it on the
vehicle, it reads back equal to fence.json and is enabled (FENCE_ENABLE 1, FENCE_TYPE 4 polygons,
FENCE_ACTION 4 brake); the copter arms and takes off inside it, and pushed out of the building
(flown out with the fence off: ArduCopter refuses a guided target outside an enabled fence, then
the fence enabled) it brakes at once, says "Polygon fence breached", and the fleet manager's
Observer turns SYS_STATUS's unhealthy geofence bit into one `FenceBreached`."""

from __future__ import annotations

import time
from contextlib import closing

from sitl_site import ORIGIN
from test_ardupilot_sitl import FLAT, _plan

from fleet.manager.bridge import Observer
from fleet.manager.events import FenceBreached
from mavlink_io.client import GroundSession
from mavlink_io.codec import mavlink
from mavlink_io.enums import MavParamType
from mavlink_io.errors import MavlinkIOError
from mavlink_io.mission_item import MavCmd, MissionType
from mavlink_io.params import ParamRead, ParamWrite
from missions.fence import FILENAME, read_fence
from missions.upload import upload_missions
from planner.floors.geodesy import LocalFrame, parse_origin

FRAME = LocalFrame(parse_origin(ORIGIN))
BRAKE = 17  # ArduCopter's custom mode


def _session(connection: str) -> GroundSession:
    deadline = time.monotonic() + 20
    while True:  # the TCP port opens a moment after the process starts
        try:
            return GroundSession(connection)
        except Exception:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)


def _params(gcs, sysid, values):
    write = ParamWrite((sysid, 1), {n: (v, MavParamType.INT8) for n, v in values.items()}, bytewise=False)
    gcs.link.add(write)
    gcs.link.run_until(lambda: write.done, 10)
    gcs.link.remove(write)
    assert not write.unconfirmed


def test_fence_uploaded_read_back_equal_enabled_and_a_breach_brakes(tmp_path, sitl):
    out = _plan(tmp_path, FLAT, "--drones", "1")
    fleet = sitl(["d1"], homes_dir=out / "missions")
    (result,) = upload_missions(out, fleet.targets, heartbeat_timeout_s=60)
    fence = read_fence(out / "missions" / FILENAME)
    assert result.ok, result.detail
    assert f"fence of {len(fence.items())} vertices uploaded, verified and enabled" in result.detail
    with closing(_session(fleet.targets[0].connection)) as gcs:
        sysid = result.sysid
        back = gcs.download_mission(sysid, mission_type=MissionType.FENCE)
        key = lambda it: (int(it.command), it.param1, it.x, it.y, int(it.frame))  # noqa: E731
        assert [key(it) for it in back] == [key(it) for it in fence.items()]
        read = ParamRead((sysid, 1), ("FENCE_ENABLE", "FENCE_TYPE", "FENCE_ACTION"), bytewise=False)
        gcs.link.add(read)
        gcs.link.run_until(lambda: read.done, 10)
        assert read.values == {"FENCE_ENABLE": 1.0, "FENCE_TYPE": 4.0, "FENCE_ACTION": 4.0}

        observer = gcs.link.add(Observer({sysid: "d1"}, FRAME))
        deadline = time.monotonic() + 90  # the EKF's warm-up: arming is refused until it has a position
        while True:
            try:
                gcs.set_mode(sysid, "GUIDED")
                gcs.arm(sysid)  # inside the enabled fence
                break
            except MavlinkIOError:
                if time.monotonic() > deadline:
                    raise
                gcs.pump(1.0)
        gcs.command(sysid, MavCmd.NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 2.0))
        gcs.pump(6.0)
        assert FenceBreached("d1") not in _events(observer)

        _params(gcs, sysid, {"FENCE_ENABLE": 0})
        xs, ys = zip(*fence_local(fence))
        lon, lat = FRAME.to_geo(max(xs) + 8.0, (min(ys) + max(ys)) / 2)  # 8 m east of the building
        target = mavlink.MAVLink_set_position_target_global_int_message(
            0,
            sysid,
            1,
            6,
            0b110111111000,
            round(float(lat) * 1e7),
            round(float(lon) * 1e7),
            2.0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
        )
        for _ in range(30):  # sent again each second until it flies off
            gcs.link.send([target], gcs.link.clock())
            if gcs.link.run_until(lambda: _x(gcs, sysid) > max(xs) + 6.0, 1.0):
                break
        state = gcs.state(sysid)
        assert _x(gcs, sysid) > max(xs) + 6.0, (state.mode, [t.text for t in state.statustexts][-8:])
        observer.drain()
        enabled = gcs.link.clock()
        _params(gcs, sysid, {"FENCE_ENABLE": 1})
        gcs.link.run_until(lambda: gcs.state(sysid).custom_mode == BRAKE, 10)
        braked = gcs.link.clock()
        gcs.pump(2.0)
        state = gcs.state(sysid)
        assert state.custom_mode == BRAKE, state.mode
        assert "Polygon fence breached" in [t.text for t in state.statustexts]
        assert _events(observer).count(FenceBreached("d1")) == 1
        assert braked - enabled < 3.0


def fence_local(fence):
    xs, ys = FRAME.to_local([lon / 1e7 for _, lon in fence.inclusion], [lat / 1e7 for lat, _ in fence.inclusion])
    return list(zip(xs, ys))


def _x(gcs, sysid) -> float:
    s = gcs.state(sysid)
    if s is None or s.lat_deg is None:
        return float("-inf")
    x, _ = FRAME.to_local(s.lon_deg, s.lat_deg)
    return float(x)


def _events(observer):
    """What the observer heard since it was last asked, without when."""
    return [e for _, e in observer.drain()]
