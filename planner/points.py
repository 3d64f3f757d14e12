"""The planner's point: (x_m, y_m) in a floor's local east-north frame, in metres."""

Point = tuple[float, float]
