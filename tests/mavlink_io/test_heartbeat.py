import pytest
from mavlink_io_helpers import from_vehicle, mavlink

from mavlink_io.heartbeat import HeartbeatEmitter, LinkEventKind, LinkMonitor, gcs_heartbeat

FOUND, LOST, REGAINED, DUPLICATE = (
    LinkEventKind.FOUND,
    LinkEventKind.LOST,
    LinkEventKind.REGAINED,
    LinkEventKind.DUPLICATE,
)


def hb(sysid=1, autopilot=3, mav_type=2):
    return from_vehicle(mavlink.MAVLink_heartbeat_message(mav_type, autopilot, 0, 0, 3, 3), sysid)


def test_emitter_period_and_switch_off():
    e = HeartbeatEmitter(gcs_heartbeat, period_s=1.0)
    assert len(e.poll(0.0)) == 1 and e.poll(0.5) == [] and e.next_deadline() == 1.0
    assert len(e.poll(1.0)) == 1 and len(e.poll(2.7)) == 1 and e.next_deadline() == pytest.approx(3.0)
    e.enabled = False
    assert e.poll(10.0) == [] and e.next_deadline() is None


# (time, message or None for a poll, origin) -> expected events
TABLE = [
    ("found then lost after 3.5 s", [(0.0, hb(), "a"), (3.4, None, None), (3.5, None, None)], [FOUND, LOST]),
    ("heartbeats keep it alive", [(0.0, hb(), "a"), (3.0, hb(), "a"), (6.0, hb(), "a"), (6.4, None, None)], [FOUND]),
    ("lost then regained", [(0.0, hb(), "a"), (4.0, None, None), (5.0, hb(), "a")], [FOUND, LOST, REGAINED]),
    ("same sysid from a second origin", [(0.0, hb(), "a"), (0.5, hb(), "b"), (0.7, hb(), "a")], [FOUND, DUPLICATE]),
    ("same sysid, other autopilot", [(0.0, hb(), None), (0.5, hb(autopilot=12), None)], [FOUND, DUPLICATE]),
    ("two vehicles are two systems", [(0.0, hb(1), "a"), (0.1, hb(2), "b")], [FOUND, FOUND]),
    ("ground stations are ignored", [(0.0, hb(255, 8, 6), "g")], []),
    (
        "moving to a new origin after a loss is no duplicate",
        [(0.0, hb(), "a"), (4.0, None, None), (4.5, hb(), "b")],
        [FOUND, LOST, REGAINED],
    ),
]


@pytest.mark.parametrize("name,steps,expected", TABLE, ids=[t[0] for t in TABLE])
def test_link_monitor_transitions(name, steps, expected):
    mon = LinkMonitor(3.5)
    for now, msg, origin in steps:
        if msg is None:
            mon.poll(now)
        else:
            mon.handle(msg, now, origin)
    assert [e.kind for e in mon.events()] == expected


def test_monitor_deadline_and_queries():
    mon = LinkMonitor(2.0)
    mon.handle(hb(), 1.0)
    assert mon.next_deadline() == 3.0 and mon.alive(1) and mon.last_heard_s(1) == 1.0
    mon.poll(3.0)
    assert not mon.alive(1) and mon.next_deadline() is None and mon.systems() == [(1, 1)]
