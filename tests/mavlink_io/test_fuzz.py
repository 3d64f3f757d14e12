"""Seeded fuzzing: corrupted bytes never raise out of the codec, and random well-formed
messages never crash a machine."""

import random

from mavlink_io_helpers import VEHICLE, waypoints

from mavlink_io.codec import Codec, mavlink
from mavlink_io.command import CommandSender
from mavlink_io.mission import MissionDownload, MissionServer, MissionUpload, SetCurrent
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.telemetry import Tracker


def random_message(rng):
    seq = rng.choice([0, 1, 2, 5, 65535, rng.randrange(0, 65536)])
    mtype = rng.choice([0, 1, 2, 7, 255])
    target = rng.choice([(1, 1), (255, 190), (0, 0), (2, 1)])
    item = waypoints(3)[rng.randrange(3)]
    makers = [
        lambda: mavlink.MAVLink_mission_count_message(*target, rng.choice([0, 1, 3, 5000, 65535]), mtype),
        lambda: mavlink.MAVLink_mission_request_int_message(*target, seq, mtype),
        lambda: mavlink.MAVLink_mission_request_message(*target, seq, mtype),
        lambda: mavlink.MAVLink_mission_request_list_message(*target, mtype),
        lambda: mavlink.MAVLink_mission_ack_message(*target, rng.randrange(0, 16), mtype),
        lambda: mavlink.MAVLink_mission_clear_all_message(*target, mtype),
        lambda: mavlink.MAVLink_mission_set_current_message(*target, seq),
        lambda: mavlink.MAVLink_mission_current_message(seq),
        lambda: mavlink.MAVLink_mission_item_int_message(
            *target,
            seq,
            item.frame,
            rng.choice([16, 17, 19, 20, 21, 22, 178, 9999]),
            0,
            1,
            rng.uniform(-10, 10),
            0,
            0,
            0,
            item.x,
            item.y,
            rng.uniform(-5, 50),
            mtype,
        ),
        lambda: mavlink.MAVLink_mission_item_message(*target, seq, 3, 16, 0, 1, 0, 0, 0, 0, 47.0, 8.0, 10.0, mtype),
        lambda: mavlink.MAVLink_command_long_message(
            *target,
            rng.choice([176, 400, 22, 224, 300, 511, 512, 246, 1]),
            rng.randrange(0, 3),
            *[rng.choice([0.0, 1.0, 3.0, -1.0, 1e9]) for _ in range(7)],
        ),
        lambda: mavlink.MAVLink_command_ack_message(rng.choice([176, 400, 224]), rng.randrange(0, 7), 0, 0, *target),
        lambda: mavlink.MAVLink_heartbeat_message(
            rng.choice([2, 6]), rng.choice([3, 12, 8]), rng.randrange(256), rng.randrange(20), 3, 3
        ),
        lambda: mavlink.MAVLink_set_mode_message(target[0], 1, rng.randrange(30)),
        lambda: mavlink.MAVLink_request_data_stream_message(
            *target, rng.randrange(13), rng.randrange(50), rng.randrange(2)
        ),
    ]
    return rng.choice(makers)()


def test_codec_survives_corruption():
    rng = random.Random(11)
    tx = Codec(1, 1)
    stream = b"".join(tx.encode(random_message(rng)) for _ in range(300))
    rx = Codec(255, 190)
    decoded = 0
    for _ in range(300):
        data = bytearray(stream[rng.randrange(len(stream)) :][: rng.randrange(1, 200)])
        for _ in range(rng.randrange(4)):
            if data:
                data[rng.randrange(len(data))] = rng.randrange(256)
        decoded += len(rx.decode(bytes(data)))
    assert decoded > 0 and rx.dropped > 0
    assert len(Codec(255, 190).decode(stream)) == 300


def test_machines_survive_random_messages():
    rng = random.Random(12)
    codec_v, codec_g = Codec(1, 1), Codec(255, 190)
    for _ in range(20):
        machines = [
            MissionServer(1, 1),
            MockCopter(CopterConfig(), 0.0),
            Tracker(),
            MissionUpload(VEHICLE, waypoints(4), own_sysid=255),
            MissionDownload(VEHICLE, own_sysid=255),
            SetCurrent(VEHICLE, 2, own_sysid=255),
            CommandSender(VEHICLE, 400, (1,), own_sysid=255),
        ]
        now = 0.0
        for _ in range(200):
            now += rng.uniform(0, 0.5)
            src = rng.choice([codec_v, codec_g])
            (msg,) = Codec(9, 9).decode(src.encode(random_message(rng)))
            for m in machines:
                m.handle(msg, now)
                out = m.poll(now)
                assert isinstance(out, list)
                deadline = m.next_deadline()
                assert deadline is None or isinstance(deadline, float)
