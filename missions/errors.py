"""The exceptions of `missions`; each carries the CLI exit status it maps to."""

from __future__ import annotations


def with_field(message: str, field: str | None) -> str:
    """`message` about `field`: a command-line option reads "--vehicle: ..." (nothing added when
    the message names it), a file's field "field units: ..."."""
    if not field:
        return message
    if field.startswith("-"):
        return message if field in message else f"{field}: {message}"
    return f"field {field}: {message}"


class MissionError(Exception):
    """Root of the missions package's errors."""

    exit_code = 1


class MissionInputError(MissionError):
    """Bad user input: a file, line and field (any of them may be unknown) and what is wrong."""

    exit_code = 2

    def __init__(self, message: str, *, source: str | None = None, line: int | None = None, field: str | None = None):
        where = ":".join(str(p) for p in (source, line) if p is not None)
        what = with_field(message, field)
        super().__init__(f"{where}: {what}" if where else what)
        self.source = source
        self.line = line
        self.field = field
