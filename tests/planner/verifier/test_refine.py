"""A check that leaves only slivers is run again on finer cells, and the finest decides
(`planner.verifier.refine`): a false alarm of the raster goes, a real hiding place stays."""

import shapely
from shapely.geometry import box

from planner.floors.floorplan import floor_from_rings
from planner.verifier import Track, format_report, verify_tracks

RANGE_M = 3.0
# A 40 x 2 m corridor; a 1 m passage D up from its west end into a 2 x 1 m closet L, and from L
# a closet C2 to the west; a guard in a box K east of D sees across D only through a slit 4 cm
# high, a beam a few centimetres wide that is all that keeps the corridor's contamination out
# of L.
PARTS = (
    box(0, 0, 40, 2),
    box(1.0, 2.0, 2.0, 3.0),
    box(0.5, 3.0, 2.5, 4.0),
    box(0.3, 3.2, 0.5, 3.8),
    box(-1.0, 3.2, 0.3, 3.8),
    box(2.0, 2.48, 2.6, 2.52),
    box(2.6, 2.3, 3.6, 3.0),
)
GUARD = Track("g", (0.0,), ((3.4, 2.5),))
# e1 sees L, then goes into C2; e2 sweeps the corridor from its east end to below D
E1 = Track("e1", (0.0, 1.1, 2.2), ((1.5, 3.5), (0.4, 3.5), (-0.7, 3.5)))
E2 = Track("e2", (0.0, 3.0, 40.5), ((39.0, 1.0), (39.0, 1.0), (1.5, 1.0)))


def _floor():
    poly = shapely.set_precision(shapely.union_all(PARTS), 0.001)
    return floor_from_rings(list(poly.exterior.coords)[:-1], [], name="beam")


def test_a_leak_through_a_thin_seen_beam_is_checked_again_finer_and_clears():
    report = verify_tracks(_floor(), (GUARD, E1, E2), cell_m=0.1, sensor_range_m=RANGE_M)
    assert report.cleared
    # on 0.1 and 0.05 m cells the raster leaked through the beam into L's corner
    assert [cell for cell, _ in report.refined_from] == [0.1, 0.05] and report.cell_m == 0.025
    assert all(0 < m2 < 0.2 for _, m2 in report.refined_from)
    text = "\n".join(format_report(report, "beam"))
    assert "only slivers were left (0.07 m2)" in text and "decided on cells of 0.025 m" in text


def test_without_the_beam_the_closet_stays_contaminated_on_the_finest_cells_too():
    report = verify_tracks(_floor(), (E1, E2), cell_m=0.1, sensor_range_m=RANGE_M)
    assert not report.cleared and report.cell_m == 0.025  # checked again, and still not cleared
    (timing,) = report.timings
    in_l = [r for r in timing.regions if r.bbox[2] <= 2.5 and r.bbox[1] >= 2.9]
    assert in_l  # the corridor's contamination came up D into L (and K, which nobody watches)


def test_a_large_remainder_is_not_checked_again():
    report = verify_tracks(_floor(), (GUARD, E1), cell_m=0.1, sensor_range_m=RANGE_M)  # nobody sweeps the corridor
    assert not report.cleared and report.refined_from == () and report.cell_m == 0.1
