"""The planner (layer 3 of 5; README, Layout): floor plans in, search plans out, and the
independent verifier.

From the top: `levels/` (whole buildings: every level planned, the portals between them
held) > `planning` (one drone or a team) > `cooperation/` (teams) and `starts` >
`single_drone` > `composed/` (large floors: regions, views, structures, route check,
composition) > `search/` (the exact search: shadows as information states, critical points,
G_v, G_s) > `geometry/` (visibility casts, robust views under position error) >
`building_plan` > `plan_file`.
Below them, independent of each other: `floors/` (floor geometry, buildings of levels,
geodesy) and `deliberation/` (the sans-IO protocol engine). Beside the search: `verifier/`
(shares no code with it) and `render`. Imports only downward (`mavlink_io`, never `missions`
or `fleet`); the contracts are in pyproject.toml.
"""
