"""The exceptions of `missions`; each carries the CLI exit status it maps to."""

from __future__ import annotations


class MissionError(Exception):
    """Root of the missions package's errors."""

    exit_code = 1


class MissionInputError(MissionError):
    """Bad user input: a file, line and field (any of them may be unknown) and what is wrong."""

    exit_code = 2

    def __init__(self, message: str, *, source: str | None = None, line: int | None = None, field: str | None = None):
        where = ":".join(str(p) for p in (source, line) if p is not None)
        what = f"field {field}: " if field else ""
        super().__init__(f"{where}: {what}{message}" if where else f"{what}{message}")
        self.source = source
        self.line = line
        self.field = field
