"""Floor geometry, below the search: floor plans in (`floorplan`, `formats`, `checks`), the
flyable space a drone's centre may use (`flyable`), local east-north frames anchored in WGS84
(`geodesy`), buildings of several levels (`building`, read by `imdf`, `osm_indoor` and
`venues`, with `doors` for data without openings), the catalogue of standard test floors
(`catalogue`), and generated corridor offices and warehouses of any size (`generated`). Imports
only `planner.errors`."""
