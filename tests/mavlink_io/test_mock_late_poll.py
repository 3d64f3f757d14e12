"""A mock copter polled late (its runner thread behind real time, as under CPU load at a high
speedup) still sends every streamed sample that fell due meanwhile, each with the state and
time of its own tick, as a vehicle on time would have. It once sent one sample for the whole
gap: the journal's track then cut straight across the gap, and a flight that had peeked round
a corner was checked as if it had not (a pinwheel arm reported contaminated)."""

from __future__ import annotations

import math

from mavlink_io_helpers import from_ground

from mavlink_io.codec import Codec, mavlink
from mavlink_io.enums import CopterMode
from mavlink_io.mission_item import MavCmd, MavFrame
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.mock.flight import Geo

_POSITION_ONLY = 0b110111111000  # SET_POSITION_TARGET type_mask: x, y, z only


def _received(copter: MockCopter, now: float) -> list:
    """What the copter sends at `now`, as the ground decodes it (real bytes through the codec)."""
    vehicle, ground = Codec(1, 1), Codec(255, 190)
    return [m for out in copter.poll(now) for m in ground.decode(vehicle.encode(out))]


def _command(copter: MockCopter, now: float, number: int, *params: float) -> None:
    p = (list(params) + [0.0] * 7)[:7]
    copter.handle(from_ground(mavlink.MAVLink_command_long_message(1, 1, number, 0, *p)), now)


def _flying_north(speed_m_s: float) -> tuple[MockCopter, float]:
    """A fast-config copter hovering 5 m over home, just told to fly 100 m north."""
    cfg = CopterConfig.fast(speed_m_s=speed_m_s)
    copter = MockCopter(cfg, 0.0)
    now = 0.0
    _command(copter, now, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED)
    _command(copter, now, MavCmd.COMPONENT_ARM_DISARM, 1)
    _command(copter, now, MavCmd.NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 5.0)
    while now < 4.0:
        now = round(now + 0.05, 2)
        _received(copter, now)
    lat, lon = Geo(cfg.home_lat_deg, cfg.home_lon_deg).to_latlon(100.0, 0.0)
    copter.handle(
        from_ground(
            mavlink.MAVLink_set_position_target_global_int_message(
                0,
                1,
                1,
                MavFrame.GLOBAL_RELATIVE_ALT_INT,
                _POSITION_ONLY,
                round(lat * 1e7),
                round(lon * 1e7),
                5.0,
                0,
                0,
                0,
                0,
                0,
                0,
                0,
                0,
            )
        ),
        now,
    )
    _received(copter, now)
    return copter, now


def test_a_late_poll_sends_each_sample_due_meanwhile_with_its_own_tick_state():
    speed_m_s = 5.0
    copter, start = _flying_north(speed_m_s)
    north0 = copter.body.north_m
    late = _received(copter, start + 2.0)  # nothing polled for 2 s
    positions = [m for m in late if m.get_type() == "GLOBAL_POSITION_INT"]
    assert 7 <= len(positions) <= 9  # 4 Hz for 2 s, not one sample for the gap
    times_s = [m.time_boot_ms / 1000 for m in positions]
    assert times_s == sorted(times_s) and len(set(times_s)) == len(times_s)
    geo = Geo(copter.config.home_lat_deg, copter.config.home_lon_deg)
    for m in positions:  # each sample where the copter was at its own time
        north_m = geo.to_ne(m.lat / 1e7, m.lon / 1e7)[0]
        assert math.isclose(north_m - north0, speed_m_s * (m.time_boot_ms / 1000 - start), abs_tol=0.6)
    assert math.isclose(
        geo.to_ne(positions[-1].lat / 1e7, positions[-1].lon / 1e7)[0], copter.body.north_m, abs_tol=0.05
    )
    status = [m for m in late if m.get_type() == "SYS_STATUS"]
    assert 1 <= len(status) <= 3  # every stream catches up at its own rate


def test_polled_on_time_the_streams_keep_their_rates():
    copter, start = _flying_north(5.0)
    now, positions = start, []
    while now < start + 5.0:
        now = round(now + 0.05, 2)
        positions += [m for m in _received(copter, now) if m.get_type() == "GLOBAL_POSITION_INT"]
    assert 19 <= len(positions) <= 21
