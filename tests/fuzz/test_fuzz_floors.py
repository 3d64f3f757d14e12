"""Floor fuzzing through the CLI: random polygons (holes, self-intersections, huge and tiny
coordinates), garbage JSON, GeoJSON and WKT go into `fleet inspect` and `fleet plan`; each
ends with exit 0, 1, 2 or 3 and one error line at most, never a traceback, and every plan
that comes out passes `fleet verify`."""

from __future__ import annotations

import json
import math

from hypothesis import event, example, given
from hypothesis import strategies as st

from fleet.cli import main

coord = st.one_of(
    st.floats(-20, 20, allow_nan=False),
    st.integers(-20, 20),
    st.sampled_from([0.0, 1e-9, -1e-9, 1e6, -1e6, 1e300, 5e-324, math.nan, math.inf]),
)
point = st.lists(coord, min_size=2, max_size=2) | st.lists(coord, min_size=0, max_size=4)
ring = st.lists(point, min_size=0, max_size=10)
grid_ring = st.lists(st.tuples(st.integers(0, 12), st.integers(0, 10)).map(list), min_size=3, max_size=9)
json_value = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=20,
)


def _number(v) -> str:
    return repr(float(v)) if isinstance(v, float) else str(v)


def _wkt(outer, holes) -> str:
    rings = ["(" + ", ".join(" ".join(_number(c) for c in p) for p in r + r[:1]) + ")" for r in [outer, *holes]]
    return "POLYGON (" + ", ".join(rings) + ")"


def _geojson(outer, holes) -> str:
    scale = lambda r: [[5.7245 + x * 1.3e-5, 45.1885 + y * 0.9e-5] for x, y, *_ in r + r[:1]]  # noqa: E731
    return json.dumps({"type": "Polygon", "coordinates": [scale(r) for r in [outer, *holes]]})


@st.composite
def floor_files(draw):
    kind = draw(st.sampled_from(["local", "grid", "geojson", "wkt", "garbage json", "garbage text", "bytes"]))
    if kind == "grid":  # vertices that coincide, touch edges, line up: near-valid floors
        outer, holes = draw(grid_ring), draw(st.lists(grid_ring, max_size=2))
        return kind, ".json", json.dumps({"units": "m", "outer": outer, "holes": holes}).encode()
    if kind == "local":
        outer, holes = draw(ring), draw(st.lists(ring, max_size=2))
        units = draw(st.sampled_from(["m", "cm", "mm", "ft", None]))
        doc = {"outer": outer, "holes": holes} | ({"units": units} if units else {})
        return kind, ".json", json.dumps(doc).encode()
    if kind == "geojson":
        outer, holes = draw(grid_ring), draw(st.lists(grid_ring, max_size=1))
        return kind, ".geojson", _geojson(outer, holes).encode()
    if kind == "wkt":
        outer = draw(st.one_of(grid_ring, ring.filter(lambda r: all(len(p) == 2 for p in r) and r)))
        return kind, ".wkt", _wkt(outer, draw(st.lists(grid_ring, max_size=1))).encode()
    if kind == "garbage json":
        return kind, ".json", json.dumps(draw(json_value)).encode()
    if kind == "garbage text":
        return kind, draw(st.sampled_from([".json", ".wkt", ".geojson"])), draw(st.text(max_size=200)).encode()
    return kind, ".json", draw(st.binary(max_size=200))


@given(floor_files())
# Found by this fuzzer: a triangle whose 45-degree wall ran through the verifier's cell
# centres (the grid was shifted alike in x and y), so its plan "failed" verification (exit 4).
@example(("wkt", ".wkt", b"POLYGON ((0 0, 5 1, 11 7, 0 0))"))
# Found by this fuzzer: a GeoJSON ring crossing itself into (nearly) zero area put its
# centroid, the default origin, hundreds of thousands of degrees away (pyproj CRSError).
@example(
    (
        "geojson",
        ".geojson",
        b'{"type": "Polygon", "coordinates": [[[5.724578, 45.18859], [5.724539, 45.188554], '
        b"[5.72463, 45.188536], [5.724565, 45.188527], [5.724578, 45.18859]]]}",
    )
)
def test_inspect_and_plan_any_floor_file(tmp_path_factory, capsys, case):
    kind, suffix, data = case
    tmp = tmp_path_factory.mktemp("floor")
    path = tmp / f"floor{suffix}"
    path.write_bytes(data)
    for args in (["inspect", str(path)], ["plan", str(path), "-o", str(tmp / "out"), "--time-limit", "3"]):
        code = main(args)
        err = capsys.readouterr().err
        assert code in (0, 1, 2, 3), (args, code, err)
        event(f"{kind} {args[0]}: exit {code}")
        assert "Traceback" not in err
        if code:
            assert err.count("\n") - err.count("note: ") == 1, err
    if code == 0:  # fleet plan verified its plan itself (else exit 4); verify it again, from the file
        assert main(["verify", str(tmp / "out" / "plan.json")]) == 0
