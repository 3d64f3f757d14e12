"""The live terminal view: a table with a row per vehicle, the event log, operator commands.

`render(title, rows, log)` is pure (text in, text out); `Console` redraws it on a terminal at
most `fps` times a second; `parse_command` reads an operator line (pause, resume, abort,
release DRONE). Used inside `fleet run --console` and alone by `fleet console`.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from fleet.errors import FleetInputError
from fleet.manager.events import Operator, OperatorAction
from fleet.manager.run_state import DronePhase
from mavlink_io.firmware import firmware_for
from mavlink_io.telemetry import VehicleState
from planner.floors.geodesy import LocalFrame


@dataclass(frozen=True)
class Row:
    drone: str
    sysid: int | None
    role: str
    mode: str
    armed: bool | None
    battery_pct: int | None
    position: str
    item: str
    hold: str
    heartbeat_age_s: float | None


COLUMNS = ("id", "sysid", "role", "mode", "armed", "batt", "position", "item", "hold", "hb age")


def parse_command(line: str) -> Operator:
    """`pause`, `resume`, `abort` or `release DRONE` (FleetInputError otherwise)."""
    words = line.split()
    try:
        action = OperatorAction(words[0].lower()) if words else None
    except ValueError:
        action = None
    if action is None or (action is OperatorAction.RELEASE) != (len(words) == 2) or len(words) > 2:
        raise FleetInputError(f"{line.strip()!r}: expected pause, resume, abort or release DRONE")
    return Operator(action, words[1] if len(words) == 2 else None)


def _cells(r: Row) -> tuple[str, ...]:
    return (
        r.drone,
        "-" if r.sysid is None else str(r.sysid),
        r.role,
        r.mode,
        "-" if r.armed is None else ("yes" if r.armed else "no"),
        "-" if r.battery_pct is None else f"{r.battery_pct}%",
        r.position,
        r.item,
        r.hold,
        "-" if r.heartbeat_age_s is None else f"{r.heartbeat_age_s:.1f} s",
    )


def render(title: str, rows: Sequence[Row], log: Sequence[str], *, width: int = 100) -> str:
    table = [COLUMNS] + [_cells(r) for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(COLUMNS))]
    lines = [title[:width], ""]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip()[:width] for row in table]
    lines += ["", "events:"] + [f"  {e}"[:width] for e in log]
    lines += ["", "commands: pause | resume | abort | release DRONE"]
    return "\n".join(lines)


def local_position(x_m: float, y_m: float, alt_m: float | None) -> str:
    """A position in the plan's local metres, as every table shows it."""
    x, y = (round(v, 1) + 0.0 for v in (x_m, y_m))  # + 0.0: no "-0.0"
    return f"({x:.1f}, {y:.1f})" + ("" if alt_m is None else f" {alt_m:.1f} m")


def mission_item(seq: int | None, items: int | None, first_seq: int) -> str:
    """`k/n`: the vehicle flies the k-th of its mission's n items (home excluded, so n/n is the
    last; 0: before the first, or the vehicle's reset after landing); `first_seq`: the seq of the
    first of them (1 when item 0 is home, as on ArduPilot)."""
    if seq is None or items == 0:  # no mission
        return "-"
    return f"{max(0, seq - first_seq + 1)}/{items or '?'}"


def row_from_state(
    drone: str,
    state: VehicleState | None,
    *,
    role: str = "-",
    position: str | None = None,
    hold: str = "-",
    now: float | None = None,
    frame: LocalFrame | None = None,
    item: str | None = None,
) -> Row:
    """A row from telemetry alone (what any MAVLink vehicle gives); positions in `frame`'s
    metres when given, else latitude and longitude."""
    if state is None:
        return Row(drone, None, role, "-", None, None, position or "-", "-", hold, None)
    if position is None and state.lat_deg is not None and state.lon_deg is not None and frame is not None:
        x, y = frame.to_local(state.lon_deg, state.lat_deg)
        position = local_position(float(x), float(y), state.alt_rel_m)
    elif position is None:
        position = "-" if state.lat_deg is None else f"{state.lat_deg:.6f}, {state.lon_deg:.6f}"
        if state.alt_rel_m is not None:
            position += f" {state.alt_rel_m:.1f} m"
    if item is None:
        # MISSION_CURRENT's total excludes home (MAVLink): the mission's own items
        first = 1 if firmware_for(state.autopilot).item0_is_home else 0
        item = mission_item(state.mission_seq, state.mission_total, first)
    age = None if now is None or state.last_heartbeat_s is None else max(0.0, now - state.last_heartbeat_s)
    return Row(
        drone,
        state.sysid,
        role,
        state.mode if state.link_ok else f"{state.mode} (LOST)",
        state.armed,
        state.battery_remaining_pct,
        position,
        item,
        hold,
        age,
    )


def rows_from_run(coord, fleet) -> list[Row]:
    """Rows of a live run: the coordinator's view joined with each vehicle's telemetry."""
    rows = []
    for v in coord.view():
        state = fleet.state(v.drone)
        gcs = fleet.session(v.drone)
        p = v.position
        pos = "-" if p is None else local_position(p.x_m, p.y_m, p.alt_m)
        first = coord.config.first_seq
        items = coord.drones[v.drone].map.mission_count - first  # home excluded
        seq = v.current_seq if state is None or state.mission_seq is None else state.mission_seq
        if v.phase in (DronePhase.ENDING, DronePhase.LANDED) and v.reached == v.waypoints:
            seq = first + items - 1  # flown to its end (the vehicle resets it on landing)
        role = "lost" if v.lost else ("guard" if v.holding else v.phase.value)
        hold = (
            "-"
            if v.holding is None
            else "waits for " + ", ".join(f"{w.drone}#{w.waypoint}" for w in v.holding.wait_for)
        )
        rows.append(
            row_from_state(
                v.drone,
                state,
                role=f"{role} {v.reached}/{v.waypoints}",
                position=pos,
                hold=hold,
                now=gcs.link.clock(),
                item=mission_item(seq, items, first),
            )
        )
    return rows


class Console:
    """Redraws the table on `stream` (a terminal) at most `fps` times a second."""

    def __init__(self, stream, *, fps: float = 5.0, log_lines: int = 12, clock=time.monotonic):
        self.stream = stream
        self.period_s = 1.0 / fps
        self.log_lines: deque[str] = deque(maxlen=log_lines)
        self.clock = clock
        self.title = "Labyrinth fleet"
        self._rows: list[Row] = []
        self._drawn_at: float | None = None

    def log(self, line: str) -> None:
        self.log_lines.append(line)
        self._drawn_at = None  # show news at once

    def _due(self) -> bool:
        return self._drawn_at is None or self.clock() - self._drawn_at >= self.period_s

    def draw(self, coord, fleet, now: float) -> None:
        title = f"Labyrinth fleet run: {coord.phase.value}"
        if self._due() or title != self.title:
            self.title = title
            self._drawn_at = None
            self.draw_rows(rows_from_run(coord, fleet))

    def draw_rows(self, rows: list[Row]) -> None:
        self._rows = rows
        if not self._due():
            return
        self._drawn_at = self.clock()
        self.stream.write("\x1b[H\x1b[2J" + render(self.title, rows, list(self.log_lines)) + "\n")
        self.stream.flush()

    def close(self) -> None:
        self._drawn_at = None
        self.draw_rows(self._rows)
