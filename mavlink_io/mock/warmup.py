"""The mock's boot: what ArduCopter SITL reports while its estimator warms up, scaled to the
configured warm-up time `ready_s` (SITL's, measured on a wiped eeprom: arming accepted about
41.5 s of simulated time after boot; see sitl_configs/README.md).

    fraction of ready_s   SITL (s)  what changes
    0                     0         HEARTBEAT STANDBY (BOOT for the first ~0.5 s)
    0.10                  4.4       EKF initialised (EKF_STATUS_REPORT flags 0x400 -> 0)
    0.15                  6.1       attitude aligned, constant-position mode (flags 0xa7)
    0.24                  10.1      GPS fix (GPS_RAW_INT fix_type 6), GLOBAL_POSITION_INT non-zero
    0.48                  19.9      EKF origin and home set (HOME_POSITION)
    1                     41.5      EKF uses GPS (flags 0x33f): position estimate, arming accepted

Until then arming is refused with the check that fails ("Arm: ...", and "PreArm: ..." in the
periodic report). Like ArduCopter's, the checks depend on the mode: STABILIZE needs no
position estimate, so its pre-arm check bit in SYS_STATUS is set once home is known.
"""

from __future__ import annotations

from dataclasses import dataclass

from mavlink_io.enums import CopterMode

SITL_READY_S = 41.5  # ArduCopter 4.8 SITL, wiped eeprom: first accepted arm (sim seconds after boot)
BOOT_S = 0.5
_EKF_INIT, _EKF_ALIGNED, _GPS_FIX, _HOME = 0.10, 0.15, 0.24, 0.48
# EKF_STATUS_REPORT flags: attitude, horizontal/vertical velocity, relative and absolute horizontal
# position, absolute vertical position, and their predicted twins (what SITL reports when ready)
EKF_READY = 0x33F
EKF_CONST_POS = 0xA7  # attitude and velocities only, constant-position mode
EKF_UNINITIALISED = 0x400
GPS_RTK_FIXED = 6  # what SITL's simulated GPS reports
# modes that need a position estimate to arm (the others: STABILIZE, ALT_HOLD, ACRO ...)
_NEEDS_POSITION = (
    CopterMode.GUIDED,
    CopterMode.AUTO,
    CopterMode.LOITER,
    CopterMode.RTL,
    CopterMode.POSHOLD,
    CopterMode.BRAKE,
    CopterMode.SMART_RTL,
    CopterMode.CIRCLE,
)


@dataclass(frozen=True)
class Warmup:
    """Readiness as a function of the time since boot `t` (sim seconds)."""

    ready_s: float = SITL_READY_S

    def booting(self, t: float) -> bool:
        return t < min(BOOT_S, self.ready_s)

    def gps_fix_type(self, t: float) -> int:
        return GPS_RTK_FIXED if t >= _GPS_FIX * self.ready_s else 0

    def has_position(self, t: float) -> bool:
        """GLOBAL_POSITION_INT carries a position (before the first fix SITL sends 0, 0)."""
        return t >= _GPS_FIX * self.ready_s

    def home_set(self, t: float) -> bool:
        return t >= _HOME * self.ready_s

    def position_ok(self, t: float) -> bool:
        return t >= self.ready_s

    def ekf_flags(self, t: float) -> int:
        if t >= self.ready_s:
            return EKF_READY
        if t >= _EKF_ALIGNED * self.ready_s:
            return EKF_CONST_POS
        return 0 if t >= _EKF_INIT * self.ready_s else EKF_UNINITIALISED

    def failing_check(self, t: float, mode: CopterMode) -> str | None:
        """The pre-arm check that fails in `mode` (None: it may arm), as ArduCopter words it."""
        if t < _EKF_ALIGNED * self.ready_s:
            return "EKF attitude is bad"
        if not self.home_set(t):
            return "AHRS: waiting for home"
        if not self.position_ok(t) and mode in _NEEDS_POSITION:
            return "Need Position Estimate"
        return None
