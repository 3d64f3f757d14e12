"""`fleet console --connect CONNECTION ...`: the live vehicle table for any MAVLink vehicles."""

from __future__ import annotations

import argparse
import sys
import time

from fleet.commands.run import stdin_operator
from fleet.console import Console, row_from_state
from fleet.errors import FleetInputError
from fleet.manager.events import Operator, OperatorAction
from fleet.manager.vehicles import Fleet
from mavlink_io.command import CommandSender
from mavlink_io.errors import MavlinkIOError
from mavlink_io.mission import SetCurrent
from mavlink_io.mission_item import MavCmd
from missions.upload import Target

# What each operator action asks of every vehicle (flight intents, `mavlink_io.firmware`).
_MODES = {OperatorAction.PAUSE: "HOLD", OperatorAction.RESUME: "AUTO", OperatorAction.ABORT: "RTL"}


def register(subparsers, help_text: str) -> None:
    p = subparsers.add_parser(
        "console",
        help=help_text,
        description="Show every vehicle heard on the links (sysid, mode, armed, battery, position, "
        "current item, heartbeat age) and the event log. Commands on standard input: pause (all "
        "hold where they are: ArduCopter BRAKE, PX4 Hold), resume (all AUTO), abort (all RTL), "
        "release SYSID (move that vehicle's current mission item one past its hold).",
    )
    p.add_argument(
        "--connect",
        action="append",
        required=True,
        metavar="CONNECTION",
        help="a link, e.g. tcp:127.0.0.1:5760 or udpin:0.0.0.0:14550 (repeat for more)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="stop after this many seconds")
    p.set_defaults(run=run)


class _Operations:
    """Operator actions as MAVLink operations on every vehicle of a `Fleet`."""

    def __init__(self, fleet: Fleet, log):
        self.fleet = fleet
        self.log = log
        self._running: list = []

    def vehicles(self):
        for gcs in self.fleet.sessions.values():
            for sysid, compid in gcs.vehicles():
                if compid == 1:
                    yield gcs, sysid

    def act(self, op: Operator) -> None:
        if op.action is OperatorAction.RELEASE:
            for gcs, sysid in self.vehicles():
                state = gcs.state(sysid)
                if str(sysid) == op.drone and state is not None and state.mission_seq is not None:
                    self._start(
                        gcs,
                        sysid,
                        f"release: item {state.mission_seq + 1}",
                        SetCurrent((sysid, 1), state.mission_seq + 1, own_sysid=gcs.sysid),
                    )
                    return
            self.log(f"release {op.drone}: no vehicle with that sysid and a current item")
            return
        mode = _MODES[op.action]
        for gcs, sysid in self.vehicles():
            firmware = gcs.firmware(sysid)
            try:
                args = firmware.mode_args(firmware.mode_for(mode))
            except MavlinkIOError as exc:
                self.log(f"sysid {sysid}: {exc}")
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
        self.log(f"sysid {sysid}: {what} sent")

    def collect(self) -> None:
        for entry in [e for e in self._running if e[3].done]:
            gcs, sysid, what, m = entry
            gcs.link.remove(m)
            self._running.remove(entry)
            self.log(f"sysid {sysid}: {what} {'accepted' if m.error is None else f'failed: {m.error}'}")


def run(args: argparse.Namespace) -> int:
    if args.duration is not None and not args.duration > 0:
        raise FleetInputError("--duration must be positive")
    console = Console(sys.stdout)
    console.title = "Labyrinth fleet console: " + ", ".join(args.connect)
    fleet = Fleet([Target(f"link{i}", conn) for i, conn in enumerate(args.connect)])
    ops = _Operations(fleet, console.log)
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
                if (id(gcs), sysid) not in seen:
                    seen.add((id(gcs), sysid))
                    console.log(f"sysid {sysid}: heard")
                rows.append(row_from_state(str(sysid), gcs.state(sysid), now=gcs.link.clock()))
            console.draw_rows(rows)
    finally:
        console.close()
        fleet.close()
    return 0
