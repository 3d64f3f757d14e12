"""The live fleet manager.

    events       frozen dataclasses: what the coordinator consumes (Position in plan metres,
                 Status, ItemReached, MissionCurrent, LinkLost/Regained, CommandDone, Operator)
                 and emits (SetMode, Arm, Takeoff, GoTo, SetCurrent; Note, Trouble)
    coordinator  `RunCoordinator(mission_map, waypoints, RunConfig, replanner=None)`: the run
                 as a sans-IO machine, `handle(event, now)`, `poll(now) -> commands`,
                 `next_deadline()`, `notes()`, `view()`, `pending()`; `Replanner` is where
                 the deliberation protocol plugs in (called on every trouble in the search)
    preflight    `preflight_problems(state, ...)`: pure pre-flight checks
    live         `run_search(outdir, targets, RunOptions, ...) -> Outcome`: the thin driver
                 (links, telemetry `Observer`, command `Executor`, journal, halt reports)
"""
