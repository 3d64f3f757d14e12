"""What a floor plan format is: a `FloorFormat` (its name, which files it claims, how it
parses one) over a `Document` (the file's text, and its JSON once asked for); and what the
formats share: vertex lists, the span limits."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from planner.errors import FloorPlanError
from planner.floors import json_text
from planner.floors.checks import RawFloor
from planner.floors.geodesy import GeoOrigin

MAX_LOCAL_SPAN_M = 10_000.0
"""A local floor larger than this is not in metres."""

MIN_SPAN_M = 0.5
"""A floor smaller than this either side is not in metres (or is no room a drone fits in)."""


@dataclass(frozen=True, eq=False)
class Document:
    """A floor plan file read as text."""

    path: Path
    text: str

    @property
    def source(self) -> str:
        return str(self.path)

    @cached_property
    def json(self):
        """The text as JSON (FloorPlanError if it is not)."""
        try:
            return json_text.loads(self.text)
        except json.JSONDecodeError as exc:
            raise FloorPlanError(
                f"{self.source}: not JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
            ) from None


@dataclass(frozen=True)
class FloorFormat:
    """A floor plan format: `claims(document)` whether it reads the file, `parse(document,
    origin)` its raw rings in local metres and the origin they are around (None: local)."""

    name: str
    claims: Callable[[Document], bool]
    parse: Callable[[Document, GeoOrigin | None], tuple[RawFloor, GeoOrigin | None]]


def vertex_list(value, label: str, source: str, *, dims: tuple[int, ...] = (2,)) -> tuple[tuple[float, float], ...]:
    """A ring's [[x, y], ...] as floats; extra dimensions (GeoJSON altitude) are dropped."""
    if not isinstance(value, list):
        raise FloorPlanError(f"{source}: {label}: expected a list of [x, y] vertices, got {short(value)}")
    out = []
    for i, v in enumerate(value):
        if not (
            isinstance(v, list)
            and len(v) in dims
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)
        ):
            want = "[x, y]" if dims == (2,) else "[lon, lat] (or [lon, lat, alt])"
            raise FloorPlanError(f"{source}: {label}, vertex {i}: expected {want} numbers, got {short(v)}")
        out.append((float(v[0]), float(v[1])))
    return tuple(out)


def short(value) -> str:
    """`value` as JSON, cut to 40 characters, for a message."""
    text = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def small_hint(raw: RawFloor) -> str:
    """Why a local floor this small is not in metres."""
    pts = np.array(raw.outer.points)
    if (np.abs(pts[:, 0]) <= 180).all() and (np.abs(pts[:, 1]) <= 90).all() and np.abs(pts).max() > 1:
        return "these look like lon/lat degrees, not metres (save the floor as GeoJSON)"
    return "coordinates plainly not metres (or no room a drone fits in)"
