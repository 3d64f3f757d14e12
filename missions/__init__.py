"""Missions (layer 4 of 5; README, Layout): mission items and ground-station file formats,
from a plan (`planner.plan_file`) to the vehicles (`mavlink_io`). Local frames come from
`planner.floors.geodesy`. Imports only downward: `planner`, `mavlink_io`.

- `items`, `mission`: typed mission items, `Mission` per drone and firmware, wire conversion.
- `dwell`: how long a drone holds at each waypoint after the first (`DWELL_S`).
- `build`: plan -> missions and `mission_map` (plan waypoints -> vehicle seq, guard holds).
- `wpl`, `qgc_plan`: QGC WPL 110 `.waypoints` and QGroundControl `.plan`, written and read.
- `export.write_missions(plan, outdir, ...)`: all of it into OUTDIR/missions/.
- `upload`, `compare`: upload to vehicles through `mavlink_io.client` and verify by read-back.
"""
