"""The verifier at a position error M: a cell counts as seen only from every flyable position
within M of the planned one (planner.verifier.robust_views)."""

import dataclasses
import json

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box
from shapely.ops import unary_union
from verifier_helpers import convex_room, floor, plan, write

from fleet.cli import main
from planner.verifier import format_report, verify_plan
from planner.verifier.checker import space_of
from planner.verifier.robust_views import Sight, error_polygon, robust_block
from planner.verifier.visibility import visible_block

CELL_M = 0.05


def door_room():
    """A 6 m corridor (y 0..1.5) and a 3 x 3 m room above it (y 1.9..4.9) behind a 0.4 m
    wall, entered through a 0.8 m door at x = 3: the room's corners by that wall are seen
    only from inside the room, past the wall's inner face (y = 1.9)."""
    return floor(unary_union([box(0, 0, 6, 1.5), box(1.5, 1.9, 4.5, 4.9), box(2.6, 1.4, 3.4, 2.0)]))


def peek_plan(peek_y: float):
    """Along the corridor to below the door, then up to (3, peek_y), where the drone stays."""
    return plan(door_room(), [(0.75, 0.75), (3.0, 0.75), (3.0, peek_y)])


def test_a_peek_from_the_exact_corner_line_fails_within_its_error():
    exact = peek_plan(1.95)  # 5 cm past the inner face: the room's bottom corners in view
    assert verify_plan(exact, cell_m=CELL_M).cleared
    report = verify_plan(exact, cell_m=CELL_M, position_error_m=0.2)
    assert not report.cleared and report.position_error_m == 0.2
    (timing,) = report.timings
    assert timing.contaminated_area_m2 > 0.1
    assert all(y > 1.9 for _, y in timing.contaminated_points)  # in the room, by its bottom wall


def test_a_peek_that_keeps_back_from_the_corner_holds_within_its_error():
    assert verify_plan(peek_plan(2.4), cell_m=CELL_M, position_error_m=0.2).cleared


def test_the_plan_says_its_own_error_and_the_argument_overrides_it():
    robust = dataclasses.replace(peek_plan(1.95), position_error_m=0.2)
    assert not verify_plan(robust, cell_m=CELL_M).cleared
    assert verify_plan(robust, cell_m=CELL_M, position_error_m=0).cleared


def test_reports_say_the_error_they_used():
    report = verify_plan(peek_plan(2.4), cell_m=CELL_M, position_error_m=0.2)
    assert report.to_json()["position_error_m"] == 0.2
    assert "position error 0.2 m" in format_report(report, "p")[0]


def _pillar_space():
    """A 10 x 4 m room with a 5 cm pillar 1 m east of q = (1, 2), just above the line y = 2:
    between the sight lines to (6, 2) from the vertices of the polygon round q at M = 0.3."""
    pillar = box(2.0, 2.065, 2.05, 2.115)
    return space_of(floor(Polygon(box(0, 0, 10, 4).exterior.coords, [pillar.exterior.coords])), CELL_M), pillar


def _seen_from_every_vertex(space, poly, range_m=None):
    grid = np.ones(space.raster.index.shape, dtype=bool)
    for v in poly:
        block, _ = visible_block(space.raster, space.walls, (float(v[0]), float(v[1])), range_m)
        one = np.zeros_like(grid)
        h, w = block.mask.shape
        one[block.row : block.row + h, block.col : block.col + w] = block.mask
        grid &= one
    return grid


def _grid(space, block):
    grid = np.zeros(space.raster.index.shape, dtype=bool)
    h, w = block.mask.shape
    grid[block.row : block.row + h, block.col : block.col + w] = block.mask
    return grid


def _centres(space, grid):
    r, c = np.nonzero(grid)
    return space.raster.x0 + (c + 0.5) * space.raster.cell_m, space.raster.y0 + (r + 0.5) * space.raster.cell_m


def test_a_pillar_inside_the_hull_hides_what_every_vertex_sees():
    space, pillar = _pillar_space()
    q, error_m = (1.0, 2.0), 0.3
    poly = error_polygon(space.walls, q, error_m)
    by_vertices = _seen_from_every_vertex(space, poly)
    robust = _grid(space, robust_block(space.raster, space.walls, q, Sight(error_m=error_m))[0])
    assert not (robust & ~by_vertices).any()
    dropped = by_vertices & ~robust
    x, y = _centres(space, dropped)
    assert len(x) > 10 and (x > 2.05).all()  # behind the pillar
    # and each is hidden from some point of P: sample P at about 1 cm
    gx, gy = np.meshgrid(np.arange(0.6, 1.4, 0.01), np.arange(1.6, 2.4, 0.01))
    inside = shapely.contains_xy(Polygon(poly), gx, gy)
    ks = np.column_stack((gx[inside], gy[inside]))
    for cx, cy in zip(x[::7], y[::7]):
        lines = shapely.linestrings(np.stack([ks, np.broadcast_to((cx, cy), ks.shape)], 1))
        assert shapely.intersects(lines, pillar).any()


def test_robust_views_are_seen_from_sampled_flyable_positions():
    space, _ = _pillar_space()
    q, error_m, range_m = (1.0, 2.0), 0.3, 4.0
    robust = _grid(space, robust_block(space.raster, space.walls, q, Sight(range_m, error_m))[0])
    x, y = _centres(space, robust)
    rng = np.random.default_rng(0)
    angle, radius = rng.uniform(0, 2 * np.pi, 40), error_m * np.sqrt(rng.uniform(0, 1, 40))
    pick = rng.choice(len(x), 300, replace=False)
    for px, py in zip(q[0] + radius * np.cos(angle), q[1] + radius * np.sin(angle)):
        lines = shapely.linestrings(np.stack([np.broadcast_to((px, py), (300, 2)), np.column_stack((x, y))[pick]], 1))
        assert shapely.covers(space.polygon, lines).all()
        assert (np.hypot(x[pick] - px, y[pick] - py) <= range_m).all()


def test_a_range_holds_only_within_range_of_every_position():
    space = space_of(convex_room(), CELL_M)
    q, range_m = (3.0, 2.0), 1.5
    robust = _grid(space, robust_block(space.raster, space.walls, q, Sight(range_m, 0.3))[0])
    point = _grid(space, robust_block(space.raster, space.walls, q, Sight(range_m))[0])
    x, y = _centres(space, robust)
    assert (np.hypot(x - q[0], y - q[1]) <= range_m - 0.3 + 1e-9).all()
    x, y = _centres(space, point & ~robust)
    assert len(x) and (np.hypot(x - q[0], y - q[1]) > range_m - 0.33).all()  # only a rim is lost


def test_a_position_too_close_to_a_wall_for_its_error_is_a_problem():
    # at M = 0.5 m, clearance 0.3 m and 0.1 m cells a position needs 0.458 m from the walls
    near = plan(convex_room(), [(0.35, 2.0), (3.0, 2.0)], [(3.0, 1.0), (5.0, 0.36), (5.5, 1.0)])
    report = verify_plan(near, cell_m=0.1, position_error_m=0.5)
    assert not report.cleared and report.timings == ()
    assert report.problems[0].startswith("d1: waypoint 0 (0.35, 2.00) is 0.350 m from a wall, less than the 0.458 m")
    assert report.problems[1].startswith("d2: waypoint 1 (5.00, 0.36) is 0.360 m")
    assert len(report.problems) == 2
    assert verify_plan(near, cell_m=0.1, position_error_m=0.2).problems == ()
    through_door = plan(door_room(), [(3.0, 1.0), (3.0, 2.5)])  # 0.4 m from the door's sides
    (problem,) = verify_plan(through_door, cell_m=0.1, position_error_m=0.5).problems
    assert problem.startswith("d1: leg 0 -> 1 passes 0.400 m from a wall at (3.00, ")


def test_a_negative_error_is_bad_input():
    with pytest.raises(Exception, match="position error must be"):
        verify_plan(peek_plan(2.4), position_error_m=-0.1)


def _cli(capsys, *argv):
    status = main(["verify", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_fleet_verify_position_error_option(tmp_path, capsys):
    path = write(tmp_path, peek_plan(1.95))
    assert _cli(capsys, path, "--cell", str(CELL_M))[0] == 0
    status, out, _ = _cli(capsys, path, "--cell", str(CELL_M), "--position-error", "0.2")
    assert status == 1 and "position error 0.2 m" in out and "NOT VERIFIED" in out
    status, out, _ = _cli(capsys, path, "--cell", str(CELL_M), "--position-error", "0.2", "--json")
    assert status == 1 and json.loads(out)["position_error_m"] == 0.2
    robust = write(tmp_path, dataclasses.replace(peek_plan(1.95), position_error_m=0.2), "robust.json")
    assert _cli(capsys, robust, "--cell", str(CELL_M))[0] == 1
    assert _cli(capsys, robust, "--cell", str(CELL_M), "--position-error", "0")[0] == 0


def test_fleet_verify_negative_position_error_exits_2_with_one_line(tmp_path, capsys):
    path = write(tmp_path, peek_plan(2.4))
    status, out, err = _cli(capsys, path, "--position-error", "-0.1")
    assert status == 2 and out == "" and err.count("\n") == 1 and "--position-error" in err
