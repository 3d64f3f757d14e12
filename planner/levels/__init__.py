"""Buildings of several levels, searched as one: the search that plans every level and holds
the portals between them (`search`), written as a `planner.building_plan` file.

The model. An intruder may go from one level to another through a connector (stairs, a lift):
a portal whose footprint on each level it joins is part of that level's free space. Being on
the connector between levels, out of every drone's sight, takes no time: whatever is unseen
of one landing is joined to whatever is unseen of every other landing of the same connector.
Drones fly on their own level and see only it.
"""
