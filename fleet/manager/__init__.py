"""The live fleet manager.

events       frozen dataclasses: what the coordinator consumes (Position in plan metres,
             Status, ItemReached, MissionCurrent, LinkLost/Regained, CommandDone, Operator,
             Replanned / ReplanFailed) and emits (SetMode, Arm, Takeoff, GoTo, SetCurrent;
             Note, Trouble)
coordinator  `RunCoordinator(mission_map, waypoints, RunConfig, spares=(), replan=False)`:
             the run as a sans-IO machine, `handle(event, now)`, `poll(now) -> commands`,
             `next_deadline()`, `notes()`, `view()`, `pending()`; on a trouble in the
             search with `replan`, every vehicle holds and `replan_need()` says what to
             plan for until a `Replanned` (new missions on the vehicles) or `ReplanFailed`
relief       `LiveReliefs`: a guard low on battery relieved by a spare, make-before-break, with no
             re-plan (the coordinator's hooks call it; `planner.endurance.StandOffs` routes it)
replan       pure re-planning: `plan_floor` (a fresh team plan of the floor),
             `transit_costs` (flyable routes to the new first waypoints, `planner.floors.transit`),
             `assign` (slots to vehicles, wait_for renamed)
takeover     `Takeover`: the team's live deliberation (planner.deliberation agents, one per
             vehicle of the team, spares joining one at a time) over who takes over
replanning   `ReplanJob`: the driver's side of one re-plan (worker thread, deliberation,
             OUTDIR/replan-N/, upload)
preflight    `preflight_problems(state, ...)`: pure pre-flight checks
run_state    the run's and drones' phases, `RunConfig`, the coordinator's per-drone record
journal      OUTDIR/run.jsonl: written as the run goes, replayed on a restart, read as tracks
vehicles     `Fleet`: one `GroundSession` per connection, each drone a sysid on one
bridge       `Observer` (telemetry into events), `Executor` (commands into MAVLink operations)
halt         `halt_report`: what the journal says may still be contaminated
live         `run_search(outdir, targets, RunOptions, spares=...) -> Outcome`: the thin
             driver (links, pre-flight, upload, the coordinator on real clocks, the journal)

Layers, from the bottom: events < run_state < relief < coordinator < journal < (replan, takeover) <
replanning < (vehicles, bridge, halt) < live.
"""
