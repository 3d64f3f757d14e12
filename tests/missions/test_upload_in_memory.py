"""`upload_missions` against the mock ArduCopter in memory, in virtual time (real MAVLink bytes
through the codec): the fence round trip, and a vehicle that stops asking."""

from __future__ import annotations

import math

import pytest

from mavlink_io.client import GroundSession
from mavlink_io.codec import Codec
from mavlink_io.memory import Node, VirtualTransport
from mavlink_io.mission import MissionServer
from mavlink_io.mission_item import MissionType
from mavlink_io.mock.copter import CopterConfig, MockCopter
from missions.export import write_missions
from missions.fence import FILENAME, read_fence
from missions.upload import Target, upload_missions


class AsksOnce(MissionServer):
    """Requests item 0 of the first upload, then never answers a mission message again."""

    asked = False

    def handle(self, msg, now):
        if not self.asked:
            super().handle(msg, now)

    def _request(self, rx, seq, now):
        super()._request(rx, seq, now)
        self.asked, rx.deadline = True, math.inf


def _copter(origin, server=None):
    cfg = CopterConfig(
        home_lat_deg=origin.lat_deg,
        home_lon_deg=origin.lon_deg,
        home_alt_msl_m=origin.alt_m,
        position_ready_after_s=0.0,
        refuse_upload_after_boot_s=0.0,
    )
    copter = MockCopter(cfg, 0.0)
    if server is not None:
        old = copter.missions
        copter.missions = server(cfg.sysid, cfg.compid, quirks=old.quirks, home=old._home, on_change=old._on_change)
    return copter


def _upload(outdir, copter, **options):
    transport = VirtualTransport(Node(Codec(1, 1), [copter]))
    (result,) = upload_missions(
        outdir,
        [Target("d1", "tcp:127.0.0.1:5760")],
        session=lambda conn: GroundSession(conn, transport=transport, clock=transport.clock),
        **options,
    )
    return result, transport.now


@pytest.fixture
def outdir(plan, tmp_path, monkeypatch):
    from missions import upload

    monkeypatch.setattr(upload, "check_targets", lambda mission_map, targets: None)  # d1 alone
    write_missions(plan, tmp_path)
    return tmp_path


def test_the_fence_is_uploaded_read_back_equal_and_enabled(outdir, origin):
    copter = _copter(origin)
    result, _ = _upload(outdir, copter)
    assert result.ok, result.detail
    assert "fence of 8 vertices uploaded, verified and enabled" in result.detail
    sent = read_fence(outdir / "missions" / FILENAME).items()
    held = copter.missions.items(MissionType.FENCE)
    assert [(it.command, it.param1, it.x, it.y) for it in held] == [(it.command, it.param1, it.x, it.y) for it in sent]
    assert {n: copter.params.get(n) for n in ("FENCE_ENABLE", "FENCE_TYPE", "FENCE_ACTION")} == {
        "FENCE_ENABLE": 1.0,
        "FENCE_TYPE": 4.0,
        "FENCE_ACTION": 4.0,
    }


def test_without_the_fence_nothing_is_fenced(outdir, origin):
    copter = _copter(origin)
    result, _ = _upload(outdir, copter, fence=False)
    assert result.ok and "fence" not in result.detail
    assert copter.missions.items(MissionType.FENCE) == [] and copter.params.get("FENCE_ENABLE") == 0


def test_a_vehicle_that_stops_asking_fails_within_20_s_in_one_line(outdir, origin):
    """Default timeouts and tries: item 0 requested, then silence. It took 46.5 s (three tries,
    the last two of 9 s each for an unanswered MISSION_COUNT, then three unanswered clears);
    now 10.5 s: a transfer whose first message went unanswered is not started again, and a
    vehicle that stopped answering is not sent a clear."""
    result, took_s = _upload(outdir, _copter(origin, AsksOnce))
    assert not result.ok and "\n" not in result.detail
    assert result.detail.startswith("upload failed after 2 tries: mission upload: no MISSION_REQUEST")
    assert result.detail.endswith(
        "the vehicle stopped answering, so nothing was cleared: it may hold a partial mission"
    )
    assert took_s < 20.0, f"{took_s:.1f} s: {result.detail}"


def test_missions_written_before_fences_are_refused_in_one_line(outdir, origin):
    from missions.errors import MissionInputError

    (outdir / "missions" / FILENAME).unlink()
    with pytest.raises(MissionInputError, match=r"no fence.json: rewrite the missions with `fleet missions`, or"):
        _upload(outdir, _copter(origin))
    result, _ = _upload(outdir, _copter(origin), fence=False)
    assert result.ok


def test_px4_vehicles_get_no_fence_yet(plan, origin, tmp_path, monkeypatch):
    """PX4 v1.12 SIH refused to arm inside the building's fence: PX4 missions go up without it."""
    from mavlink_io.mock.px4 import make_copter
    from missions import upload

    monkeypatch.setattr(upload, "check_targets", lambda mission_map, targets: None)
    write_missions(plan, tmp_path, firmware="px4")
    home = dict(home_lat_deg=origin.lat_deg, home_lon_deg=origin.lon_deg, home_alt_msl_m=origin.alt_m)
    copter = make_copter(CopterConfig.px4(**home), 0.0)
    result, _ = _upload(tmp_path, copter)
    assert result.ok and "fence" not in result.detail, result.detail
    assert copter.missions.items(MissionType.FENCE) == []
