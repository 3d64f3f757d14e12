"""Kinematics of the mock multicopter: a point moving toward a target at a horizontal speed and
a climb / descent rate, in metres north / east / up of home."""

from __future__ import annotations

import math
from dataclasses import dataclass

EARTH_RADIUS_M = 6378137.0


@dataclass(frozen=True)
class Geo:
    """A local tangent frame at (lat0_deg, lon0_deg), equirectangular (good to metres over km)."""

    lat0_deg: float
    lon0_deg: float

    def to_ne(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        k = math.pi / 180 * EARTH_RADIUS_M
        return ((lat_deg - self.lat0_deg) * k, (lon_deg - self.lon0_deg) * k * math.cos(math.radians(self.lat0_deg)))

    def to_latlon(self, north_m: float, east_m: float) -> tuple[float, float]:
        k = math.pi / 180 * EARTH_RADIUS_M
        return (self.lat0_deg + north_m / k, self.lon0_deg + east_m / (k * math.cos(math.radians(self.lat0_deg))))


@dataclass
class Body:
    north_m: float = 0.0
    east_m: float = 0.0
    up_m: float = 0.0
    vn_m_s: float = 0.0
    ve_m_s: float = 0.0
    vu_m_s: float = 0.0

    def move_toward(
        self, target: tuple[float, float, float], speed_m_s: float, climb_m_s: float, descent_m_s: float, dt_s: float
    ) -> None:
        """One step toward (north, east, up); lands exactly on the target when within a step."""
        dn, de, du = target[0] - self.north_m, target[1] - self.east_m, target[2] - self.up_m
        dist = math.hypot(dn, de)
        step = speed_m_s * dt_s
        if dist <= step or dist == 0:
            self.vn_m_s, self.ve_m_s = (dn / dt_s, de / dt_s) if dt_s else (0.0, 0.0)
            self.north_m, self.east_m = target[0], target[1]
        else:
            self.vn_m_s, self.ve_m_s = dn / dist * speed_m_s, de / dist * speed_m_s
            self.north_m += dn / dist * step
            self.east_m += de / dist * step
        rate = climb_m_s if du > 0 else descent_m_s
        vstep = rate * dt_s
        if abs(du) <= vstep:
            self.vu_m_s = du / dt_s if dt_s else 0.0
            self.up_m = target[2]
        else:
            self.vu_m_s = math.copysign(rate, du)
            self.up_m += math.copysign(vstep, du)

    def hold(self) -> None:
        self.vn_m_s = self.ve_m_s = self.vu_m_s = 0.0

    def distance_to(self, target: tuple[float, float, float]) -> float:
        return math.dist((self.north_m, self.east_m, self.up_m), target)

    def heading_deg(self) -> float:
        if self.vn_m_s == 0 and self.ve_m_s == 0:
            return 0.0
        return math.degrees(math.atan2(self.ve_m_s, self.vn_m_s)) % 360
