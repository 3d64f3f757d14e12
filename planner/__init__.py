"""Floor plans, critical points, visibility and surveillance graphs, search plans."""
