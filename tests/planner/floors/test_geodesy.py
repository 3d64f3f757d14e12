import numpy as np
import pyproj
import pytest

from planner.errors import OriginError
from planner.floors.geodesy import GeoOrigin, LocalFrame, parse_origin

ORIGINS = [
    GeoOrigin(47.3977419, 8.545594, 488.0),
    GeoOrigin(-35.363262, 149.165237, 584.0),  # ArduPilot SITL default (CMAC)
    GeoOrigin(69.68, 18.87),  # high latitude
    GeoOrigin(0.0001, 179.9995),  # equator, next to the antimeridian
]


@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"{o.lat_deg:g},{o.lon_deg:g}")
def test_round_trip_under_1cm_within_2km(origin):
    frame = LocalFrame(origin)
    r = np.linspace(-2000.0, 2000.0, 81)
    x, y = np.meshgrid(r, r)
    keep = np.hypot(x, y) <= 2000.0
    x, y = x[keep], y[keep]
    lon, lat = frame.to_geo(x, y)
    x2, y2 = frame.to_local(lon, lat)
    assert np.max(np.hypot(x2 - x, y2 - y)) < 0.01


@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"{o.lat_deg:g},{o.lon_deg:g}")
def test_local_metres_are_true_ground_distances(origin):
    """Distances and bearings from the origin agree with the WGS84 geodesic (azimuthal equidistant)."""
    frame = LocalFrame(origin)
    geod = pyproj.Geod(ellps="WGS84")
    for x, y in [(1500.0, 0.0), (0.0, -1999.0), (-700.0, 1200.0), (0.35, 0.2)]:
        lon, lat = frame.to_geo(x, y)
        az, _, dist = geod.inv(origin.lon_deg, origin.lat_deg, float(lon), float(lat))
        assert dist == pytest.approx(np.hypot(x, y), abs=1e-6)
        assert np.sin(np.radians(az)) * dist == pytest.approx(x, abs=1e-5)
        assert np.cos(np.radians(az)) * dist == pytest.approx(y, abs=1e-5)


def test_origin_maps_to_zero():
    o = ORIGINS[0]
    x, y = LocalFrame(o).to_local(o.lon_deg, o.lat_deg)
    assert abs(float(x)) < 1e-9 and abs(float(y)) < 1e-9


def test_parse_origin():
    assert parse_origin("47.5,8.25") == GeoOrigin(47.5, 8.25, 0.0)
    assert parse_origin(" -35.36,149.16, 584.5") == GeoOrigin(-35.36, 149.16, 584.5)


@pytest.mark.parametrize("text", ["47.5", "47.5,8,1,2", "north,8", "95,8", "47,181", "nan,8"])
def test_parse_origin_rejects(text):
    with pytest.raises(OriginError) as err:
        parse_origin(text)
    assert err.value.exit_code == 2
    assert "--origin" in str(err.value)
