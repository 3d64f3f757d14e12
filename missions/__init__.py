"""Mission items, geodesy and ground-station file formats."""
