"""Seeded random floors: the validator accepts exactly the valid polygons with non-touching rings."""

import copy
import json
import random
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon

from planner.errors import FloorPlanError
from planner.floors.catalogue import STANDARD_FLOORS
from planner.floors.floorplan import load_floor


def disjoint_valid(outer, holes) -> bool:
    """Independent oracle: a valid polygon whose rings neither touch nor cross, holes inside."""
    shell = Polygon(outer)
    if not shell.is_valid or shell.area <= 0:
        return False
    polys = [Polygon(h) for h in holes]
    if not all(p.is_valid and p.area > 0 and shell.contains(p) for p in polys):
        return False
    rings = [shell.exterior] + [p.exterior for p in polys]
    return all(not a.intersects(b) for k, a in enumerate(rings) for b in rings[k + 1 :])


@pytest.mark.parametrize("grid", [False, True], ids=["real", "grid"])
@pytest.mark.parametrize("seed", range(4))
def test_random_rings(seed, grid, tmp_path):
    """On a 1 m grid, vertices often coincide, touch other edges or line up."""
    rng = np.random.default_rng(seed)
    accepted = rejected = 0
    for k in range(60):
        n = int(rng.integers(3, 9))
        if k % 2:  # star-shaped rings around a centre are usually simple
            angles = np.sort(rng.uniform(0, 2 * np.pi, n))
            radius = rng.uniform(2, 5, n)
            outer = np.c_[5 + radius * np.cos(angles), 5 + radius * np.sin(angles)]
        else:
            outer = rng.uniform(0, 10, (n, 2))
        holes = [rng.uniform(3, 7, (int(rng.integers(3, 5)), 2)) for _ in range(k % 3)]
        digits = 0 if grid else 2
        outer, holes = np.round(outer, digits).tolist(), [np.round(h, digits).tolist() for h in holes]
        path = tmp_path / f"r{k}.json"
        path.write_text(json.dumps({"units": "m", "outer": outer, "holes": holes}))
        try:
            floor = load_floor(path, simplify_m=0)
        except FloorPlanError as exc:
            msg = str(exc)
            assert "\n" not in msg and msg.startswith(f"{path}: ")
            assert not disjoint_valid(outer, holes), msg
            rejected += 1
        else:
            assert disjoint_valid(outer, holes)
            assert floor.polygon.is_valid
            assert floor.polygon.area == pytest.approx(Polygon(outer, holes).area, rel=1e-9)
            accepted += 1
    assert accepted > 10 and rejected > 10


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_redundant_vertices_are_cleaned(name, tmp_path):
    """Duplicates, collinear midpoints and reversed orientation give back the same floor."""
    floor = STANDARD_FLOORS[name]()
    rng = np.random.default_rng(len(name))

    def noisy(ring):
        out = []
        for a, b in zip(ring, ring[1:] + ring[:1]):
            out.append(list(a))
            if rng.random() < 0.5:
                out.append(list(a))  # duplicate
            if rng.random() < 0.5:
                t = rng.uniform(0.1, 0.9)
                out.append([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])  # collinear
        return out[::-1] + [out[-1]]  # reversed and closed

    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"outer": noisy(list(floor.outer)), "holes": [noisy(list(h)) for h in floor.holes]}))
    again = load_floor(path, simplify_m=0)
    assert again.polygon.equals(floor.polygon)
    assert len(again.outer) == len(floor.outer)
    assert sorted(map(len, again.holes)) == sorted(map(len, floor.holes))


REPO = Path(__file__).resolve().parents[3]
_ATOMS = [
    None,
    True,
    0,
    1.5,
    -3,
    "m",
    "cm",
    [],
    {},
    [0, 0],
    [[0, 0], [1, 0], [1, 1]],
    float("nan"),
    1e308,
    "Polygon",
    "MultiPolygon",
    "Feature",
    [5.7, 45.1],
    5.72451,
    45.18851,
    12.0,
]


def _paths(value, path=()):
    yield path
    children = enumerate(value) if isinstance(value, list) else value.items() if isinstance(value, dict) else ()
    for key, child in children:
        yield from _paths(child, path + (key,))


@pytest.mark.parametrize("example", ["generated/office-1-04.geojson", "generated/warehouse-1-07.json"])
def test_mutated_documents_fail_cleanly(example, tmp_path):
    """Random parts of a real document replaced or deleted: a valid floor or one FloorPlanError line."""
    original = json.loads((REPO / "examples" / example).read_text())
    paths = [p for p in _paths(original) if p]
    rng = random.Random(example)
    path = tmp_path / Path(example).name
    outcomes = {"loaded": 0, "rejected": 0}
    for _ in range(400):
        doc = copy.deepcopy(original)
        for _ in range(rng.randint(1, 3)):
            *parents, last = rng.choice(paths)
            try:
                target = doc
                for key in parents:
                    target = target[key]
                if isinstance(target, list) and rng.random() < 0.3:
                    del target[last]
                else:
                    target[last] = copy.deepcopy(rng.choice(_ATOMS))
            except (KeyError, IndexError, TypeError):
                pass  # an earlier mutation removed this path
        path.write_text(json.dumps(doc))
        try:
            floor = load_floor(path)
        except FloorPlanError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(f"{path}: ")
            outcomes["rejected"] += 1
        else:
            assert floor.polygon.is_valid
            outcomes["loaded"] += 1
    assert outcomes["rejected"] > 100 and outcomes["loaded"] > 10
