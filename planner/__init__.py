"""The planner (layer 3 of 5; README, Layout): floor plans in, search plans out, and the
independent verifier.

From the top: `planning` (one drone or a team) > `cooperation/` (teams) > `single_drone` >
`structures` (CP and G_v) > `surveillance` (G_s), `visibility_graph` > `critical_points` >
`shadows` (information states) > `visibility` > `plan_file`. Below them, independent of each
other: `floors/` (floor geometry and geodesy) and `deliberation/` (the sans-IO protocol engine).
Beside the search: `verifier/` (shares no code with it) and `render`. Imports only downward
(`mavlink_io`, never `missions` or `fleet`); the contracts are in pyproject.toml.
"""
