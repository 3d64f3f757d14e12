"""MAVLink (layer 1 of 5, the bottom; README, Layout): sans-IO microservices (heartbeat, mission,
command, telemetry), thin transports, a blocking ground-station client (`mavlink_io.client`) and
a mock autopilot (`mavlink_io.mock`). pymavlink is used as the codec only. Imports nothing else
of ours."""
