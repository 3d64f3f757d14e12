"""Floor geometry, below the search: floor plans in (`floorplan`, `formats`, `checks`), the
flyable space a drone's centre may use (`flyable`), local east-north frames anchored in WGS84
(`geodesy`), and the catalogue of standard test floors (`catalogue`). Imports only
`planner.errors`."""
