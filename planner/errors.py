"""The planner's exceptions; each carries the CLI exit status it maps to."""


class PlannerError(Exception):
    """Root of the planner's errors."""

    exit_code = 1


class FloorPlanError(PlannerError):
    """The user's floor plan file is unreadable or invalid (one line: what and where)."""

    exit_code = 2


class OriginError(PlannerError):
    """A geodetic origin given by the user (`LAT,LON[,ALT]`) is malformed or out of range."""

    exit_code = 2

    def __init__(self, message: str, *, field: str | None = None):
        super().__init__(f"field {field}: {message}" if field else message)
        self.field = field


class PlanFileError(PlannerError):
    """A pursuit-plan/1 file is unreadable or malformed."""

    exit_code = 2


class NoPlanError(PlannerError):
    """No plan exists with the drones allowed."""

    exit_code = 1


class EnduranceError(NoPlanError):
    """Flights cannot fit the endurance given, even with spares (`planner.endurance`)."""


class PositionErrorError(PlannerError):
    """A nominal position lies too close to a wall for its position error (`planner.geometry.robust`)."""

    exit_code = 1


class PlanningTimeout(PlannerError):
    """Planning did not finish within the time limit."""

    exit_code = 3


class GeometryError(PlannerError):
    """The geometry library (shapely/GEOS) failed on this floor: a defect of ours to report,
    not a fault of the floor."""

    exit_code = 4


class VenueError(FloorPlanError):
    """A building's data (IMDF or OSM indoor) is inconsistent: one line naming the feature id."""
