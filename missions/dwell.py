"""How long a drone holds at each waypoint after the first (MAV_CMD_NAV_WAYPOINT param1): the
guarantee needs it really there (`missions.build`). A module of its own, so that the commands'
help reads it without loading the mission builders."""

DWELL_S = 1.0
