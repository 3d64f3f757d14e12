"""The fleet manager's exceptions; each carries the CLI exit status it maps to."""


class FleetError(Exception):
    """Root of the fleet manager's errors."""

    exit_code = 1


class FleetInputError(FleetError):
    """Bad user input (options, an OUTDIR or journal that cannot be used): one line, what and where."""

    exit_code = 2


class PreflightRefused(FleetError):
    """A vehicle failed its pre-flight checks; nothing was flown."""

    exit_code = 3


class RunFailed(FleetError):
    """The run could not go on (a vehicle refused a command it must accept, a transfer failed)."""

    exit_code = 4
