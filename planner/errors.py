"""The planner's exceptions; each carries the CLI exit status it maps to."""


class PlannerError(Exception):
    """Root of the planner's errors."""

    exit_code = 1


class FloorPlanError(PlannerError):
    """The user's floor plan file is unreadable or invalid (one line: what and where)."""

    exit_code = 2


class PlanFileError(PlannerError):
    """A pursuit-plan/1 file is unreadable or malformed."""

    exit_code = 2


class NoPlanError(PlannerError):
    """No plan exists with the drones allowed."""

    exit_code = 1


class PlanningTimeout(PlannerError):
    """Planning did not finish within the time limit."""

    exit_code = 3
