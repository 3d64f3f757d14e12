"""The fleet (layer 5 of 5, the top; README, Layout): the `fleet` command line
(`fleet/commands/`), the web view (`fleet/web/`), the console and `fleet demo`, the live fleet
manager (`fleet/manager/`): in that order, each importing only those after it.
May import every layer below: `missions`, `planner`, `mavlink_io`."""
