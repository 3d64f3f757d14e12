"""Floor plan file formats, one module each, parsed into `RawFloor` rings in local metres:
WKT (`wkt`), RFC 7946 GeoJSON (`geojson`) and local JSON in metres (`local_json`). A file is
read by the first format in `FORMATS` that claims it (local JSON claims every file, last); a
new format is a module with a `FloorFormat` and a line in `FORMATS`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from planner.errors import FloorPlanError
from planner.floors.checks import RawFloor
from planner.floors.formats.document import Document, FloorFormat
from planner.floors.formats.geojson import GEOJSON
from planner.floors.formats.local_json import LOCAL_JSON
from planner.floors.formats.wkt import WKT
from planner.floors.geodesy import GeoOrigin

FORMATS: tuple[FloorFormat, ...] = (WKT, GEOJSON, LOCAL_JSON)


def read_floor_document(
    path: str | Path, *, origin: GeoOrigin | None = None, formats: Sequence[FloorFormat] = FORMATS
) -> tuple[RawFloor, GeoOrigin | None]:
    """Parse the file at `path` (by the first of `formats` that claims it) into raw rings and its origin."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise FloorPlanError(f"{path}: cannot read floor plan: not UTF-8 text") from None
    except OSError as exc:
        raise FloorPlanError(f"{path}: cannot read floor plan: {exc.strerror or exc}") from None
    document = Document(path, text)
    for fmt in formats:
        if fmt.claims(document):
            return fmt.parse(document, origin)
    raise FloorPlanError(f"{path}: not a floor plan ({', '.join(f.name for f in formats)})")
