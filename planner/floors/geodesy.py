"""Local east-north metre frames anchored at a WGS84 origin (pyproj azimuthal equidistant)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from planner.errors import OriginError

if TYPE_CHECKING:
    import pyproj


@dataclass(frozen=True)
class GeoOrigin:
    """WGS84 anchor of a local frame; `alt_m` is the home altitude (AMSL) when known."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def to_json(self) -> dict:
        return {"lat": self.lat_deg, "lon": self.lon_deg, "alt": self.alt_m}

    @classmethod
    def from_json(cls, d: dict) -> GeoOrigin:
        return cls(float(d["lat"]), float(d["lon"]), float(d.get("alt", 0.0)))


@dataclass(frozen=True)
class LocalFrame:
    """x east, y north, metres, centred on `origin`."""

    origin: GeoOrigin

    @cached_property
    def _transformer(self) -> pyproj.Transformer:
        import pyproj  # only where a frame is used: a plan without an origin never loads it

        aeqd = pyproj.CRS.from_proj4(
            f"+proj=aeqd +lat_0={self.origin.lat_deg} +lon_0={self.origin.lon_deg} "
            "+x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
        )
        return pyproj.Transformer.from_crs("EPSG:4326", aeqd, always_xy=True)

    def to_local(self, lon_deg, lat_deg):
        """WGS84 lon/lat (scalars or arrays) to local (x_m, y_m)."""
        x, y = self._transformer.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
        return x, y

    def to_geo(self, x_m, y_m):
        """Local (x_m, y_m) to WGS84 (lon_deg, lat_deg)."""
        lon, lat = self._transformer.transform(np.asarray(x_m, float), np.asarray(y_m, float), direction="INVERSE")
        return lon, lat


def parse_origin(text: str, *, field: str = "--origin") -> GeoOrigin:
    """`LAT,LON[,ALT]` in degrees and metres AMSL (the command-line form) to a GeoOrigin."""
    parts = text.split(",")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        values = [float(p) for p in parts]
    except ValueError:
        raise OriginError(f"expected LAT,LON[,ALT] in degrees and metres, got {text!r}", field=field) from None
    if not all(math.isfinite(v) for v in values):
        raise OriginError(f"values must be finite, got {text!r}", field=field)
    lat, lon = values[0], values[1]
    if not (-90 < lat < 90 and -180 <= lon <= 180):
        raise OriginError(
            f"latitude must lie in (-90, 90) and longitude in [-180, 180], got {lat:g},{lon:g}", field=field
        )
    return GeoOrigin(lat, lon, values[2] if len(values) == 3 else 0.0)
