"""Command protocol: COMMAND_LONG / COMMAND_INT answered by COMMAND_ACK.

Ground side, `CommandSender` (one command, one target):
    NEW      --poll-------------------------> WAITING  sends COMMAND_*, confirmation 0
    WAITING  --timeout, retries left--------> WAITING  resends, confirmation + 1
    WAITING  --timeout, none left-----------> FAILED   CommandTimeout
    WAITING  --ACK IN_PROGRESS--------------> WAITING  no resend; waits `in_progress_timeout_s`
    WAITING  --ACK ACCEPTED-----------------> DONE     `result` holds the ACK
    WAITING  --ACK any other result---------> FAILED   CommandRejected(result)

Vehicle side, `CommandServer`: passes each command addressed to it to a handler returning a
MAV_RESULT, and answers with COMMAND_ACK. A retransmission (confirmation > 0) of the command it
answered last from that sender (same id and parameters) is answered again without running the
handler twice. Only one command per id can be outstanding per target: ACKs carry only the id.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from mavlink_io.codec import Message, mavlink
from mavlink_io.enums import MavResult
from mavlink_io.errors import CommandRejected, CommandTimeout, MavlinkIOError
from mavlink_io.mission_item import MavFrame


@dataclass(frozen=True)
class Command:
    """A command as the vehicle handler sees it, from either COMMAND_LONG or COMMAND_INT."""

    command: int
    params: tuple[float, float, float, float, float, float, float]
    source: tuple[int, int]
    frame: int | None = None  # COMMAND_INT only; params[4:6] are then x, y as int * 1e7


def _command_from(msg: Message) -> Command:
    src = (msg._header.srcSystem, msg._header.srcComponent)
    if msg._type == "COMMAND_INT":
        return Command(
            msg.command,
            (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z),
            src,
            msg.frame,
        )
    return Command(
        msg.command, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7), src
    )


class CommandSender:
    """Sends one command to `target` until it is acknowledged."""

    def __init__(
        self,
        target: tuple[int, int],
        command: int,
        params: Sequence[float] = (),
        *,
        use_int: bool = False,
        frame: int = MavFrame.GLOBAL_RELATIVE_ALT_INT,
        timeout_s: float = 1.5,
        retries: int = 5,
        in_progress_timeout_s: float = 10.0,
        own_sysid: int | None = None,
    ):
        p = tuple(float(x) for x in params) + (0.0,) * (7 - len(params))
        if len(p) != 7:
            raise ValueError("a command has at most 7 parameters")
        self.target = target
        self.own_sysid = own_sysid
        self.command = int(command)
        self._params = p
        self._use_int = use_int
        self._frame = frame
        self.timeout_s = timeout_s
        self.retries = retries
        self.in_progress_timeout_s = in_progress_timeout_s
        self._confirmation = 0
        self._deadline: float | None = None
        self._send_now = True
        self.done = False
        self.error: MavlinkIOError | None = None
        self.result: Message | None = None
        self.progress: int | None = None

    def _message(self) -> Message:
        ts, tc = self.target
        p = self._params
        if self._use_int:
            return mavlink.MAVLink_command_int_message(
                ts, tc, self._frame, self.command, 0, 1, p[0], p[1], p[2], p[3], int(p[4]), int(p[5]), p[6]
            )
        return mavlink.MAVLink_command_long_message(ts, tc, self.command, self._confirmation, *p)

    def handle(self, msg: Message, now: float) -> None:
        if self.done or msg._type != "COMMAND_ACK" or msg.command != self.command:
            return
        if (msg._header.srcSystem, msg._header.srcComponent) != self.target:
            return
        if self.own_sysid is not None and msg.target_system not in (0, self.own_sysid):
            return
        if msg.result == MavResult.IN_PROGRESS:
            self.progress = msg.progress
            self._deadline = now + self.in_progress_timeout_s
            return
        self.done = True
        self._deadline = None
        if msg.result == MavResult.ACCEPTED:
            self.result = msg
        else:
            self.error = CommandRejected(self.command, msg.result)

    def poll(self, now: float) -> list[Message]:
        if self.done:
            return []
        if self._send_now:
            self._send_now = False
            self._deadline = now + self.timeout_s
            return [self._message()]
        if self._deadline is not None and now >= self._deadline:
            if self._confirmation >= self.retries:
                self.done = True
                self._deadline = None
                self.error = CommandTimeout(self.command, self.retries)
                return []
            self._confirmation += 1
            self._deadline = now + self.timeout_s
            return [self._message()]
        return []

    def next_deadline(self) -> float | None:
        if self.done:
            return None
        return float("-inf") if self._send_now else self._deadline


# handler(command, now) -> MAV_RESULT
CommandHandler = Callable[[Command, float], int]


class CommandServer:
    """Vehicle side: runs `handler` for each command addressed to (sysid, compid)."""

    def __init__(self, sysid: int, compid: int, handler: CommandHandler):
        self.sysid, self.compid = sysid, compid
        self._handler = handler
        self._out: list[Message] = []
        self._answered: dict[tuple[int, int], tuple[int, tuple, int]] = {}  # source -> (command, params, result)

    def handle(self, msg: Message, now: float) -> None:
        if msg._type not in ("COMMAND_LONG", "COMMAND_INT"):
            return
        if msg.target_system != self.sysid or msg.target_component not in (self.compid, 0):
            return
        cmd = _command_from(msg)
        previous = self._answered.get(cmd.source)
        if (
            msg._type == "COMMAND_LONG"
            and msg.confirmation > 0
            and previous is not None
            and previous[:2] == (cmd.command, cmd.params)
        ):
            result = previous[2]
        else:
            result = int(self._handler(cmd, now))
            self._answered[cmd.source] = (cmd.command, cmd.params, result)
        self._out.append(mavlink.MAVLink_command_ack_message(cmd.command, result, 0, 0, cmd.source[0], cmd.source[1]))

    def poll(self, now: float) -> list[Message]:
        out, self._out = self._out, []
        return out

    def next_deadline(self) -> float | None:
        return float("-inf") if self._out else None
