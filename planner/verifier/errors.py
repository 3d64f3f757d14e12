"""The verifier's input errors; they derive from the planner's root error."""

from planner.errors import PlannerError


class VerifierInputError(PlannerError):
    """Bad input to the verifier (a file or an option): one line naming what and where."""

    exit_code = 2


class TracksFileError(VerifierInputError):
    """A pursuit-tracks/1 file is unreadable or malformed."""
