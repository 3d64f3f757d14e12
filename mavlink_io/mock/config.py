"""`CopterConfig`: one mock vehicle's settings. The realism switches default to what ArduCopter
4.8 SITL does (see `mock.copter`); `fast()` turns them off for quick tests, `px4()` speaks PX4."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from mavlink_io.mock.warmup import SITL_READY_S

# What `CopterConfig.fast()` streams unasked on the first port (message id -> Hz).
UNASKED_RATES_HZ = {33: 4.0, 32: 4.0, 1: 1.0, 42: 1.0}
# What PX4's ground-station link streams unasked of what the mock builds (ATTITUDE and
# LOCAL_POSITION_NED are 50 Hz on PX4: fewer here, to spare the CPU; 242 HOME_POSITION).
PX4_RATES_HZ = {33: 50.0, 32: 4.0, 30: 4.0, 1: 1.0, 24: 1.0, 42: 10.0, 74: 4.0, 147: 0.5, 242: 0.5}
# What sitl_configs/px4/px4-rc.params sets (a test keeps the two equal).
PX4_LAUNCHER_PARAMS = {
    "NAV_ACC_RAD": 0.3,
    "MIS_TAKEOFF_ALT": 1.0,
    "RTL_RETURN_ALT": 1.5,
    "RTL_DESCEND_ALT": 1.5,
    "MPC_XY_CRUISE": 1.0,
    "MPC_ACC_HOR": 2.0,
    "MPC_ACC_HOR_MAX": 2.0,
    "MPC_JERK_AUTO": 8.0,
    "SIM_BAT_DRAIN": 1200.0,
    "COM_LOW_BAT_ACT": 2.0,
    "NAV_RCL_ACT": 3.0,
}
# What sitl_configs/ardupilot/labyrinth-copter.parm sets of the parameters the mock models
# (a test keeps the two equal); WP_RADIUS_M is `CopterConfig.accept_radius_m`.
ARDUPILOT_LAUNCHER_PARAMS = {
    "BATT_FS_LOW_ACT": 1.0,
    "BATT_FS_CRT_ACT": 1.0,
    "FS_THR_ENABLE": 3.0,
    "FS_DR_ENABLE": 1.0,
}


@dataclass(frozen=True)
class CopterConfig:
    """One mock vehicle. The realism switches default to ArduCopter's behaviour; `fast()` turns
    them off for quick tests."""

    sysid: int = 1
    compid: int = 1
    firmware: str = "ardupilot"  # or "px4": PX4 modes on the wire
    home_lat_deg: float = -35.363262
    home_lon_deg: float = 149.165237
    home_alt_msl_m: float = 584.0
    speed_m_s: float = 5.0
    climb_m_s: float = 2.5
    descent_m_s: float = 1.5
    land_speed_m_s: float = 0.5
    accept_radius_m: float = 0.3  # like sitl_configs (WP_RADIUS_M 0.3): indoor plans need it
    rtl_alt_m: float = 15.0
    tick_s: float = 0.1
    unasked_rates_hz: dict[int, float] = field(default_factory=dict)  # streamed on port 0 unasked
    battery_drain_pct_per_min: float = 2.0  # while armed (ArduCopter: the current drawn over BATT_CAPACITY)
    battery_start_pct: float = 100.0  # at boot (a pack not full: ArduCopter counts from BATT_CAPACITY)
    battery_failsafe_pct: int = 15
    # realism switches
    legacy_mission_requests: bool = True
    item0_is_home: bool = True
    drop_waypoint_param2: bool = True
    refuse_upload_after_boot_s: float = 1.0
    write_through_uploads: bool = True  # ArduPilot uploads are not atomic
    position_ready_after_s: float = SITL_READY_S  # the boot warm-up (`mock.warmup`); tests shorten it
    prearm_report_s: float = 30.0  # "PreArm: ..." while a check fails (0: only when asked)
    loiter_needs_rc: bool = True  # LOITER without RC descends (throttle low), as ArduCopter's does
    reached_on_arrival: bool = False  # MISSION_ITEM_REACHED for NAV_TAKEOFF and NAV_LOITER_UNLIM (PX4)
    auto_disarm_s: float = 10.0  # 0 disables
    allow_arming_in_auto: bool = True  # as with AUTO_OPTIONS bits 0 and 1 set
    set_current_command: bool = True  # False: DO_SET_MISSION_CURRENT answers UNSUPPORTED
    # over the firmware's defaults (`mock.flavours`): by default what sitl_configs sets ({}: stock)
    params: dict[str, float] = field(default_factory=lambda: dict(ARDUPILOT_LAUNCHER_PARAMS))
    # where the copter really is (SIMSTATE, as SITL sends it) relative to its own estimate, which
    # it flies onto the targets and reports (GLOBAL_POSITION_INT): metres north, east
    true_offset_m: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def fast(cls, sysid: int = 1, **changes) -> CopterConfig:
        base: dict[str, Any] = dict(
            legacy_mission_requests=False,
            item0_is_home=False,
            drop_waypoint_param2=False,
            refuse_upload_after_boot_s=0.0,
            write_through_uploads=False,
            position_ready_after_s=0.0,
            prearm_report_s=0.0,
            loiter_needs_rc=False,
            reached_on_arrival=True,
            unasked_rates_hz=dict(UNASKED_RATES_HZ),
            auto_disarm_s=0.0,
        )
        base.update(changes)
        return cls(sysid=sysid, **base)

    @classmethod
    def px4(cls, sysid: int = 1, **changes) -> CopterConfig:
        """PX4 v1.12 SIH as `sitl_configs/px4/launch_px4.sh` starts it (`mock.px4.Px4Copter`
        flies it): item 0 a real item, requested with MISSION_REQUEST until the uploader sends
        MISSION_ITEM_INT, atomic uploads, a position 7 s after boot, disarmed 10 s after arming
        on the ground (COM_DISARM_PRFLT), no MISSION_ITEM_REACHED for NAV_LOITER_UNLIM, PX4's
        streams unasked, the launcher's parameters (`params={}`: PX4's own defaults)."""
        base: dict[str, Any] = dict(
            firmware="px4",
            legacy_mission_requests=True,
            position_ready_after_s=7.0,
            auto_disarm_s=10.0,
            reached_on_arrival=False,
            climb_m_s=0.6,  # SIH: 1.4 m about 8 s after the take-off command
            unasked_rates_hz=dict(PX4_RATES_HZ),
            params=dict(PX4_LAUNCHER_PARAMS),
        )
        return cls.fast(sysid, **{**base, **changes})
