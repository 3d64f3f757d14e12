"""Errors of the deliberation protocol."""

from planner.errors import PlannerError


class DeliberationError(PlannerError):
    """Root of the deliberation protocol's errors."""

    exit_code = 4


class LocalProtocolError(DeliberationError):
    """Our own side used the protocol wrongly (e.g. asked for help while idle)."""
