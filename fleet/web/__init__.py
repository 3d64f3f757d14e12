"""The web view (in `fleet`, below the commands, above the console and the manager): a live map
of the search and its replay, served over HTTP (aiohttp) to a page that ships inside the package.

contamination  `LiveContamination`: the journal check's contamination, followed record by record
               on the verifier's own sweep
regions        raster cells as polygons in local metres
tracker        `RunTracker`: a run as its journal tells it (the coordinator replayed), as the
               `/api/state` document
view           `RunView`: the journal read as it grows, the state now, the replay's frames
server         `WebServer`: the HTTP API and the page, in a thread; token-checked commands
live           `LiveWeb`: `fleet run/demo --web`, the run's operator and view hooks
export         `replay_html`: one self-contained HTML file of a replay
static/        the page, its script and styles

Layers, from the bottom: regions < contamination < tracker < view < (server, export) < live.
"""
