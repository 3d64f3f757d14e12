"""`fleet view OUTDIR -o replay.html`: one self-contained file, the page with its script,
its styles and the run's timeline inside, that opens in a browser with no server."""

from __future__ import annotations

import json
from importlib import resources

from fleet.web.view import RunView

STATIC = resources.files("fleet.web") / "static"
_STYLE = '<link rel="stylesheet" href="static/style.css">'
_SCRIPT = '<script src="static/app.js"></script>'


def replay_html(view: RunView) -> str:
    """The page, its script and styles inlined, the timeline embedded (`timeline-data`)."""
    page = (STATIC / "index.html").read_text(encoding="utf-8")
    style = (STATIC / "style.css").read_text(encoding="utf-8")
    script = (STATIC / "app.js").read_text(encoding="utf-8")
    # JSON inside a script element: "<" escaped, so no "</script>" or "<!--" can end or bend it
    data = json.dumps(view.timeline(), separators=(",", ":")).replace("<", "\\u003c")
    assert _STYLE in page and _SCRIPT in page, "fleet/web/static/index.html lost its style or script line"
    page = page.replace(_STYLE, f"<style>\n{style}</style>")
    return page.replace(
        _SCRIPT, f'<script id="timeline-data" type="application/json">{data}</script>\n<script>\n{script}</script>'
    )
