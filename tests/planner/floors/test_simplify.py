"""Simplification: valid, within tolerance (Hausdorff), fewer fake reflex corners."""

from pathlib import Path

import pytest

from planner.floors.floorplan import load_floor, reflex_vertices

REPO = Path(__file__).resolve().parents[3]
SHARED = REPO.parent / "shared" / "floorplans" / "houseexpo"
EXAMPLES = sorted((REPO / "examples" / "houseexpo").glob("*.json"))


def check(path, simplify_m):
    raw = load_floor(path, simplify_m=0)
    simple = load_floor(path, simplify_m=simplify_m)
    assert simple.polygon.is_valid
    assert simple.polygon.hausdorff_distance(raw.polygon) <= simplify_m + 1e-9
    assert simple.polygon.boundary.hausdorff_distance(raw.polygon.boundary) <= simplify_m + 1e-9
    assert len(simple.outer) <= len(raw.outer)
    return len(reflex_vertices(raw)), len(reflex_vertices(simple))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name[:8])
def test_examples_simplify(path):
    before, after = check(path, 0.03)
    assert after < before


def test_large_example_loses_its_staircases():
    before, after = check(REPO / "examples/houseexpo/0a1b29dba355df2ab02630133187bfab.json", 0.03)
    assert before == 227  # the dataset's own count for this house
    assert after <= 30


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/floorplans not present")
def test_houseexpo_reflex_counts_drop():
    before = after = 0
    for path in sorted(SHARED.glob("*.json")):
        b, a = check(path, 0.03)
        assert a <= b
        before, after = before + b, after + a
    assert after < before / 3


def test_zero_tolerance_keeps_vertices():
    path = REPO / "examples/houseexpo/1f99717550c31ae321ca2313edceedcc.json"
    assert len(load_floor(path, simplify_m=0).outer) == 31  # every vertex of the file is a corner
