"""Mission items, geodesy and ground-station file formats.

- `geodesy`: local east-north metres <-> WGS84 (`LocalFrame`), `parse_origin("LAT,LON[,ALT]")`.
- `items`, `mission`: typed mission items, `Mission` per drone and firmware, wire conversion.
- `build`: plan -> missions and `mission_map` (plan waypoints -> vehicle seq, guard holds).
- `wpl`, `qgc_plan`: QGC WPL 110 `.waypoints` and QGroundControl `.plan`, written and read.
- `export.write_missions(plan, outdir, ...)`: all of it into OUTDIR/missions/.
- `upload`, `compare`: upload to vehicles through `mavlink_io.client` and verify by read-back.
"""
