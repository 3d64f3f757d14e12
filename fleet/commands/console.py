"""`fleet console --connect CONNECTION ...`: the live vehicle table for any MAVLink vehicles."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Mapping

from fleet.commands.arguments import add_outdir
from fleet.commands.run import stdin_operator
from fleet.commands.upload import id_pairs
from fleet.console import Console, row_from_state
from fleet.errors import FleetInputError
from fleet.manager.events import Operator, OperatorAction
from fleet.manager.vehicles import Fleet
from mavlink_io.command import CommandSender
from mavlink_io.errors import MavlinkIOError
from mavlink_io.firmware import Intent
from mavlink_io.mission import SetCurrent
from mavlink_io.mission_item import MavCmd
from missions.upload import Target, load_missions
from planner.floors.geodesy import LocalFrame

# What each operator action asks of every vehicle (flight intents, `mavlink_io.firmware`).
_MODES = {OperatorAction.PAUSE: Intent.HOLD, OperatorAction.RESUME: Intent.AUTO, OperatorAction.ABORT: Intent.RTL}


DESCRIPTION = (
    "Show every vehicle heard on the links (id, sysid, mode, armed, battery, position, "
    "current item of its mission, home excluded, heartbeat age) and the event log. Named as "
    "fleet run names them (--vehicle ID=CONNECTION, or --sysid ID=N on a --connect link) and, "
    "given the OUTDIR being flown, placed in its plan's metres, the table reads as fleet run's. "
    "Commands on standard input: pause (all hold where they are: ArduCopter BRAKE, PX4 Hold), "
    "resume (all AUTO), abort (all RTL), release ID or SYSID (move that vehicle's current "
    "mission item one past its hold)."
)


def arguments(p: argparse.ArgumentParser) -> None:
    add_outdir(
        p, "the plan being flown (missions/mission_map.json): positions in its local metres, not lat/lon", nargs="?"
    )
    p.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="CONNECTION",
        help="a link, e.g. tcp:127.0.0.1:5760 or udpin:0.0.0.0:14550 (repeat for more)",
    )
    p.add_argument(
        "--vehicle",
        action="append",
        default=[],
        metavar="ID=CONNECTION",
        help="a drone and its own link, as fleet run takes it (repeat per drone)",
    )
    p.add_argument(
        "--sysid",
        action="append",
        default=[],
        metavar="ID=N[,ID=N...]",
        help="the drone ids of the vehicles heard on --connect links, as fleet run takes them",
    )
    p.add_argument("--duration", type=float, metavar="S", help="stop after this many seconds")


class _Operations:
    """Operator actions as MAVLink operations on every vehicle of a `Fleet`."""

    def __init__(self, fleet: Fleet, log, names: Mapping[tuple[str, int], str]):
        self.fleet = fleet
        self.log = log
        self.names = names  # (connection, sysid) -> drone id
        self._running: list = []

    def name(self, gcs, sysid: int) -> str | None:
        """The vehicle's drone id (None when it has none)."""
        conn = next((c for c, s in self.fleet.sessions.items() if s is gcs), "")
        return self.names.get((conn, sysid), self.names.get(("", sysid)))

    def label(self, gcs, sysid: int) -> str:
        name = self.name(gcs, sysid)
        return f"sysid {sysid}" if name is None else f"{name} (sysid {sysid})"

    def vehicles(self):
        for gcs in self.fleet.sessions.values():
            for sysid, compid in gcs.vehicles():
                if compid == 1:
                    yield gcs, sysid

    def act(self, op: Operator) -> None:
        if op.action is OperatorAction.RELEASE:
            for gcs, sysid in self.vehicles():
                state = gcs.state(sysid)
                if (
                    op.drone in (str(sysid), self.name(gcs, sysid))
                    and state is not None
                    and state.mission_seq is not None
                ):
                    self._start(
                        gcs,
                        sysid,
                        f"release: item {state.mission_seq + 1}",
                        SetCurrent((sysid, 1), state.mission_seq + 1, own_sysid=gcs.sysid),
                    )
                    return
            self.log(f"release {op.drone}: no vehicle with that id or sysid and a current item")
            return
        mode = _MODES[op.action]
        for gcs, sysid in self.vehicles():
            firmware = gcs.firmware(sysid)
            try:
                args = firmware.mode_args(firmware.mode_for(mode))
            except MavlinkIOError as exc:
                self.log(f"{self.label(gcs, sysid)}: {exc}")
                continue
            self._start(
                gcs,
                sysid,
                f"{op.action.value}: {mode}",
                CommandSender((sysid, 1), MavCmd.DO_SET_MODE, args, own_sysid=gcs.sysid),
            )

    def _start(self, gcs, sysid: int, what: str, machine) -> None:
        gcs.link.add(machine)
        self._running.append((gcs, sysid, what, machine))
        self.log(f"{self.label(gcs, sysid)}: {what} sent")

    def collect(self) -> None:
        for entry in [e for e in self._running if e[3].done]:
            gcs, sysid, what, m = entry
            gcs.link.remove(m)
            self._running.remove(entry)
            self.log(f"{self.label(gcs, sysid)}: {what} {'accepted' if m.error is None else f'failed: {m.error}'}")


def names_from_args(args: argparse.Namespace) -> tuple[list[str], dict[tuple[str, int], str], dict[str, str]]:
    """The links to open, the drone ids of vehicles by (link, sysid) (link "": any --connect
    link), and of the vehicle alone on a --vehicle link."""
    if not args.connect and not args.vehicle:
        raise FleetInputError("give --connect CONNECTION or --vehicle ID=CONNECTION (repeat for more)")
    by_sysid: dict[tuple[str, int], str] = {}
    for drone, text in id_pairs(args.sysid, "--sysid"):
        if not text.isdigit() or not 1 <= int(text) <= 255:
            raise FleetInputError(f"--sysid {drone}={text}: sysid must be 1..255")
        by_sysid[("", int(text))] = drone
    by_link = {conn: drone for drone, conn in id_pairs(args.vehicle, "--vehicle")}
    return [*args.connect, *by_link], by_sysid, by_link


def run(args: argparse.Namespace) -> int:
    if args.duration is not None and not args.duration > 0:
        raise FleetInputError("--duration must be positive")
    links, names, by_link = names_from_args(args)
    frame = LocalFrame(load_missions(args.outdir)[0].origin) if args.outdir else None
    console = Console(sys.stdout)
    console.title = "Labyrinth fleet console: " + ", ".join(links)
    fleet = Fleet([Target(f"link{i}", conn) for i, conn in enumerate(links)])
    ops = _Operations(fleet, console.log, names)
    operator = stdin_operator(show=console.log)
    seen: set[tuple[int, int]] = set()  # (id of the session, sysid)
    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        while end is None or time.monotonic() < end:
            fleet.step(0.05)
            for op in operator():
                ops.act(op)
            ops.collect()
            rows = []
            for gcs, sysid in ops.vehicles():
                conn = next(c for c, s in fleet.sessions.items() if s is gcs)
                if conn in by_link and (conn, sysid) not in names:
                    names[(conn, sysid)] = by_link[conn]  # the vehicle on a --vehicle link
                if (id(gcs), sysid) not in seen:
                    seen.add((id(gcs), sysid))
                    console.log(f"{ops.label(gcs, sysid)}: heard")
                name = ops.name(gcs, sysid) or str(sysid)
                rows.append(row_from_state(name, gcs.state(sysid), now=gcs.link.clock(), frame=frame))
            console.draw_rows(rows)
    finally:
        console.close()
        fleet.close()
    return 0
