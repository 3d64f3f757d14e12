"""MAVLink layer figures: telemetry ingest rate against pymavlink's raw decode, and mission
upload time over loopback.

    python benchmarks/mavlink_throughput.py [--vehicles 50] [--seconds 60] [--items 200]

1. Records `--seconds` of virtual flight of `--vehicles` mock copters (every packet they send,
   in time order, mission upload and arming included), then decodes the same packets (one per datagram, as on a
   UDP port) with pymavlink's `parse_buffer` alone, and with our Codec + Tracker (vehicle state of all of them).
2. Uploads `--items` waypoints to a mock vehicle on TCP loopback, at 0 % and 20 % loss.
"""

from __future__ import annotations

import argparse
import time

from pymavlink.dialects.v20 import ardupilotmega

from mavlink_io.client import GroundSession
from mavlink_io.codec import Codec
from mavlink_io.command import CommandSender
from mavlink_io.enums import CopterMode
from mavlink_io.memory import MemoryLink, Node
from mavlink_io.mission import MissionTimeouts, MissionUpload
from mavlink_io.mission_item import MavCmd, MissionItem
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.mock.flight import Geo
from mavlink_io.mock.runner import Simulation, SimVehicle
from mavlink_io.telemetry import Tracker


class Recorder(Node):
    """A vehicle node that keeps every packet it sends, with its virtual send time."""

    def __init__(self, codec, machines, log):
        super().__init__(codec, machines)
        self.log = log

    def poll(self, now):
        out = super().poll(now)
        self.log += [(now, self.codec.sysid, p) for p in out]
        return out


def record(vehicles: int, seconds: float) -> list[bytes]:
    """Each vehicle gets a mission, AUTO and arm from a ground node in memory, then flies."""
    log: list[tuple[float, int, bytes]] = []
    for sysid in range(1, vehicles + 1):
        cfg = CopterConfig.fast(sysid, home_lat_deg=-35.3632 + sysid * 1e-4)
        geo = Geo(cfg.home_lat_deg, cfg.home_lon_deg)
        items = [MissionItem.at(0, MavCmd.NAV_TAKEOFF, 0, 0, 10)]
        items += [MissionItem.at(0, MavCmd.NAV_WAYPOINT, *geo.to_latlon(20 * (k % 2), 10 * k), 10) for k in range(20)]
        ground = Node(Codec(255, 190))
        link = MemoryLink(ground, Recorder(Codec(sysid, 1), [MockCopter(cfg, 0.0)], log))
        for op in (
            MissionUpload((sysid, 1), items),
            CommandSender((sysid, 1), MavCmd.DO_SET_MODE, (1, CopterMode.AUTO)),
            CommandSender((sysid, 1), MavCmd.COMPONENT_ARM_DISARM, (1,)),
        ):
            ground.add(op)
            link.run_until(lambda op=op: op.done, until_s=seconds)
        link.run_until(lambda: False, until_s=seconds)
    log.sort(key=lambda entry: (entry[0], entry[1]))
    return [packet for _, _, packet in log]


def best_of(n: int, fn) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def ingest(packets: list[bytes], vehicles: int) -> None:
    def raw():
        mav = ardupilotmega.MAVLink(None, 255, 190)
        n = 0
        for p in packets:
            msgs = mav.parse_buffer(p)
            n += len(msgs) if msgs else 0
        raw.count = n

    def ours():
        codec, tracker = Codec(255, 190), Tracker()
        n = 0
        for k, p in enumerate(packets):
            for msg in codec.decode(p):
                tracker.handle(msg, k * 1e-3)
                n += 1
        ours.count = n
        ours.tracked = len(tracker.systems())

    t_raw = best_of(3, raw)
    t_ours = best_of(3, ours)
    assert raw.count == ours.count == len(packets)
    print(f"telemetry: {len(packets)} packets from {ours.tracked} of {vehicles} vehicles")
    print(f"  pymavlink parse_buffer      {raw.count / t_raw:10.0f} msg/s")
    print(f"  Codec.decode + Tracker      {ours.count / t_ours:10.0f} msg/s")
    print(f"  overhead                    {t_ours / t_raw:10.2f} x raw decode (target < 1.5)")


def upload(items: int) -> None:
    mission = [MissionItem.at(i, MavCmd.NAV_WAYPOINT, -35.36 + i * 1e-5, 149.16, 10) for i in range(items)]
    for loss, timeouts in (
        (0.0, MissionTimeouts()),
        (0.2, MissionTimeouts()),
        (0.2, MissionTimeouts(item_s=0.05, retries=10)),
    ):
        vehicle = SimVehicle(CopterConfig.fast(1), 0)
        with Simulation([vehicle], loss=loss, seed=7) as sim:
            with GroundSession(f"tcp:127.0.0.1:{sim.runners[0].tcp_address[1]}") as gcs:
                gcs.wait_heartbeat(1, 10)
                t0 = time.perf_counter()
                try:
                    gcs.upload_mission(1, mission, timeouts=timeouts)
                    outcome = f"{time.perf_counter() - t0:7.2f} s"
                except Exception as e:  # a figure, not a test: report the failure
                    outcome = f"failed after {time.perf_counter() - t0:.2f} s: {e}"
                ok = sim.runners[0].copter.mission == mission
        print(
            f"upload {items} items, loss {loss:.0%} each way, item timeout {timeouts.item_s * 1000:.0f} ms,"
            f" retries {timeouts.retries}: {outcome}"
            f"{'' if ok or 'failed' in outcome else ' (MISMATCH)'}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=50)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--items", type=int, default=200)
    args = ap.parse_args()
    ingest(record(args.vehicles, args.seconds), args.vehicles)
    upload(args.items)


if __name__ == "__main__":
    main()
