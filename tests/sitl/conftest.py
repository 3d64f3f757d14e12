"""Real ArduCopter SITL for the tests: the binary from $ARDUPILOT_HOME or ../shared/sitl/ardupilot
(skipped with the reason otherwise), started through the project's launcher at speed-up 5 into
the test's own (writable) directory, on SITL instance numbers whose ports are free, and always
stopped at the end."""

import pytest
from sitl_site import HOME, SPEEDUP

from fleet.sitl import SitlFleet, SitlUnavailable, find_ardupilot


@pytest.fixture(scope="session")
def ardupilot():
    try:
        return find_ardupilot()
    except SitlUnavailable as exc:
        pytest.skip(str(exc))


@pytest.fixture
def sitl(ardupilot, tmp_path):
    """`launch(drones, homes_dir=None, home=HOME, params=None)` starts one SITL copter per drone
    (at most 3 at once in these tests; `params`: a parameter file more, e.g. wind); every one
    started is stopped when the test ends."""
    started: list[SitlFleet] = []

    def launch(drones, *, homes_dir=None, home=HOME, params=None):
        fleet = SitlFleet.launch(
            ardupilot,
            drones,
            tmp_path / f"sitl-{len(started)}",
            home=home,
            homes_dir=homes_dir,
            speedup=SPEEDUP,
            params=params,
        )
        started.append(fleet)
        return fleet

    yield launch
    for fleet in started:
        fleet.stop()
