"""The fleet (layer 5 of 5, the top; README, Layout): the `fleet` command line
(`fleet/commands/`), the live fleet manager (`fleet/manager/`), the console and `fleet demo`.
May import every layer below: `missions`, `planner`, `mavlink_io`."""
