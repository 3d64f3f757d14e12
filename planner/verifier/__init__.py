"""`fleet verify`: an independent worst-case check that a plan clears the floor.

Shares no visibility or contamination code with the planner. The free space is rasterised
(`raster`), an arbitrarily fast evader's contamination spreads through unseen cells along
wall-respecting links (`contamination`), each drone's view is an exact visibility test of
every cell centre (`visibility`), plans become timed tracks under the nominal and seeded
timings (`schedule`), and results are frozen dataclasses (`report`).

Library API (pure functions over immutable data):

    verify_plan(plan, *, floor=None, seeds=(0, 1, 2, 3, 4), cell_m=None, position_error_m=None)
        -> VerificationReport
        `plan` a `planner.plan_file.Plan`; `floor` a `planner.floors.floorplan.Floor` to check
        against instead of `plan.environment`; one seeded timing per seed besides the
        nominal one (only the nominal one when at most one drone moves); `cell_m` None
        picks the cell size from the floor's area (5-25 cm); `position_error_m` M (None: the
        plan's own): each drone anywhere flyable within M of where the plan puts it, a cell
        seen only when seen from every such position (`robust_views`, which proves it); a
        waypoint or leg too near a wall for that is a problem.
    verify_tracks(floor, tracks, *, cell_m=None, sensor_range_m=None) -> VerificationReport
        `tracks` a sequence of `Track(drone, t_s, xy)`: timed positions, straight between
        them, a drone waiting at its first point before its first time and staying at its
        last point after (e.g. a `pursuit-tracks/1` log read with `read_checkable`, which
        returns a `TrackSet(environment, tracks, sensor_range_m)` or a `Plan`;
        `verify_track_set(trackset, floor=None, cell_m=None)` checks one as it says;
        `tracks_to_json(TrackSet)` writes one). Tracks are checked on their own positions.

    VerificationReport: .cleared, .timings (TimingResult each), .cell_m, .cells, .refined_from,
        .free_area_m2, .drones, .sensor_range_m, .position_error_m, .problems (deadlock,
        waypoints or segments outside the free space or too near a wall for the position
        error; then no timing is run), .notes, .deadlock, .to_json()
    TimingResult: .name ("nominal", "seed S" or "tracks"), .seed, .cleared, .cleared_at_s,
        .end_s, .samples, .contaminated_area_m2, .region_count, .regions (largest first:
        ContaminatedRegion .area_m2, .point, .bbox), .contaminated_points

Whole buildings (`building`): `verify_building(building_plan, *, seeds, cell_m, mapper)` and
`verify_building_tracks(building_plan, {level id: tracks}, *, cell_m)` -> BuildingReport
(.cleared, .report: a VerificationReport with regions in their level's coordinates,
.region_levels, .level_area_m2): every level checked at once, the levels laid out as one space
and each portal's landings joined through pass-through cells (`portals`), so contamination
flows between levels through every stair and lift.

For live views: `checker.space_of(floor, cell_m)` is the space a check runs on, and
`contamination.Sweep` follows the same contamination as tracks grow, point by point (one
pass over whole tracks, `sweep`, is built on it, so both give the same result).

Seeded timings scale each segment's speed by U(0.5, 1.5) from `numpy.random.default_rng(seed)`;
they sample the timings a plan allows, they do not enumerate them. Bad input raises
`VerifierInputError` / `TracksFileError` (exit status 2) or the plan file's `PlanFileError`.

Sensor range (`sensor_range_m` of a plan or a tracks file; None: unlimited): a drone at q sees
a cell when the cell's centre is in its line of sight and within sensor_range_m of q (2D, at
flight altitude, the boundary included). The planner uses the same rule on the same geometry
with its range disk taken as an inscribed polygon (`planner.geometry.visibility`), so all the planner
calls seen is seen here, and here a rim of at most 2 % of the range is seen besides
(tests/planner/verifier/test_range_semantics.py).

Resolution caveat: a cell counts as seen when its centre is seen and as free when its
centre is in the free space, so hiding places or passages narrower than about a cell can
be missed, and slivers thinner than a cell (raster staircase notches, leaks through a seen
wedge a few centimetres wide) may or may not show up as contaminated. A check that leaves
only such slivers is run again on finer cells (`refine`: half, then a quarter of the cell)
and the finest decides; the cell size that decided, and the coarser ones, are in every report
(`.cell_m`, `.refined_from`).
"""

from planner.verifier.checker import DEFAULT_SEEDS, verify_plan, verify_track_set, verify_tracks
from planner.verifier.errors import TracksFileError, VerifierInputError
from planner.verifier.report import (
    ContaminatedRegion,
    TimingResult,
    VerificationReport,
    format_report,
)
from planner.verifier.tracks import Track, TrackSet, read_checkable, tracks_to_json

__all__ = [
    "DEFAULT_SEEDS",
    "ContaminatedRegion",
    "TimingResult",
    "Track",
    "TrackSet",
    "TracksFileError",
    "VerificationReport",
    "VerifierInputError",
    "format_report",
    "read_checkable",
    "tracks_to_json",
    "verify_plan",
    "verify_track_set",
    "verify_tracks",
]
