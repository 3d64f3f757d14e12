"""The live fleet manager: a sans-IO `RunCoordinator` (events in, vehicle commands out) and the
thin driver that feeds it MAVLink telemetry and executes its commands (`live`)."""
