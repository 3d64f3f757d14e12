"""The exceptions of `mavlink_io`; each carries the CLI exit status it maps to."""

from __future__ import annotations


class MavlinkIOError(Exception):
    """Root of the MAVLink layer's errors."""

    exit_code = 1


class MavlinkInputError(MavlinkIOError):
    """Bad user input (connection string, key, option): one line naming what and where."""

    exit_code = 2


class ConnectionStringError(MavlinkInputError):
    """A connection string that is not one of the MAVProxy forms we accept."""


class SigningKeyError(MavlinkInputError):
    """A signing key that is not 32 bytes of hex."""


class TransportError(MavlinkIOError):
    """A socket or serial port could not be opened or failed."""


class LinkTimeout(MavlinkIOError):
    """Nothing heard from a vehicle within the allowed time."""

    def __init__(self, what: str, sysid: int, timeout_s: float):
        super().__init__(f"no {what} from system {sysid} within {timeout_s:g} s")
        self.what = what
        self.sysid = sysid
        self.timeout_s = timeout_s


class OperationTimeout(MavlinkIOError):
    """An operation did not finish within the time its driver allowed."""

    def __init__(self, operation: str, timeout_s: float):
        super().__init__(f"{operation} did not finish within {timeout_s:g} s")
        self.operation = operation
        self.timeout_s = timeout_s


class ProtocolError(MavlinkIOError):
    """The remote side broke the protocol (unexpected message or sequence)."""


class MissionTransferError(MavlinkIOError):
    """A mission transfer (upload, download, clear, set current) failed."""

    def __init__(self, operation: str, message: str):
        super().__init__(f"mission {operation}: {message}")
        self.operation = operation


class MissionAckError(MissionTransferError):
    """The vehicle answered with an error MISSION_ACK; `code` is the MAV_MISSION_RESULT."""

    def __init__(self, operation: str, code: int):
        from mavlink_io.enums import MavMissionResult

        try:
            name = MavMissionResult(code).name
        except ValueError:
            name = f"result {code}"
        super().__init__(operation, f"vehicle refused with {name}")
        self.code = code


class MissionTimeout(MissionTransferError):
    """A mission transfer step got no answer after all retries; `answered`: the vehicle had
    answered an earlier step of this transfer (False: its first message went unanswered)."""

    def __init__(self, operation: str, waiting_for: str, retries: int, *, answered: bool = True):
        super().__init__(operation, f"no {waiting_for} after {retries} retries")
        self.waiting_for = waiting_for
        self.retries = retries
        self.answered = answered


class CommandError(MavlinkIOError):
    """A COMMAND_LONG / COMMAND_INT failed."""

    def __init__(self, command: int, message: str):
        from mavlink_io.mission_item import MavCmd

        try:
            name = MavCmd(command).name
        except ValueError:
            name = str(command)
        super().__init__(f"command {name}: {message}")
        self.command = command


class CommandRejected(CommandError):
    """COMMAND_ACK with a result other than ACCEPTED; `result` is the MAV_RESULT."""

    def __init__(self, command: int, result: int):
        from mavlink_io.enums import MavResult

        try:
            name = MavResult(result).name
        except ValueError:
            name = f"result {result}"
        super().__init__(command, f"vehicle answered {name}")
        self.result = result


class CommandTimeout(CommandError):
    """No COMMAND_ACK after all retries."""

    def __init__(self, command: int, retries: int):
        super().__init__(command, f"no COMMAND_ACK after {retries} retries")
        self.retries = retries
