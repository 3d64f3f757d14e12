"""`fleet view OUTDIR -o replay.html`: one self-contained file, the page with its script,
its styles and the run's timeline inside, that opens in a browser with no server. For a
building's run, one page with a level selector, each level's replay in a frame of its own."""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from fleet.web.view import RunView
from missions.outdir import Outdir

STATIC = resources.files("fleet.web") / "static"
_STYLE = '<link rel="stylesheet" href="static/style.css">'
_SCRIPT = '<script src="static/app.js"></script>'


def replay_html(view: RunView) -> str:
    """The page, its script and styles inlined, the timeline embedded (`timeline-data`), and
    the journal and the plan for its download links (`files-data`)."""
    page = (STATIC / "index.html").read_text(encoding="utf-8")
    style = (STATIC / "style.css").read_text(encoding="utf-8")
    script = (STATIC / "app.js").read_text(encoding="utf-8")
    data = _script_json(view.timeline())
    folder = Outdir(view.outdir)
    files = _script_json({"journal": _text(folder.journal), "plan": _text(folder.plan)})
    assert _STYLE in page and _SCRIPT in page, "fleet/web/static/index.html lost its style or script line"
    page = page.replace(_STYLE, f"<style>\n{style}</style>")
    return page.replace(
        _SCRIPT,
        f'<script id="timeline-data" type="application/json">{data}</script>\n'
        f'<script id="files-data" type="application/json">{files}</script>\n<script>\n{script}</script>',
    )


def _script_json(value: object) -> str:
    """JSON inside a script element: "<" escaped, so no "</script>" or "<!--" can end or bend it."""
    return json.dumps(value, separators=(",", ":")).replace("<", "\\u003c")


def _text(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8")
    except OSError:
        return None


@dataclass(frozen=True)
class LevelReplay:
    """One level of a building's run: its name, what holds its stairs and lifts, its replay."""

    level: str
    portals: str  # e.g. "landings of stairs-0-1; held by L0d3"
    view: RunView


def building_html(title: str, levels: Sequence[LevelReplay]) -> str:
    """A page with a level selector over each level's self-contained replay (`replay_html`)."""
    options = "".join(f'<option value="{k}">{html.escape(lv.level)}</option>' for k, lv in enumerate(levels))
    frames = "".join(
        f'<iframe id="level-{k}" title="{html.escape(lv.level)}" data-portals="{html.escape(lv.portals)}"'
        f'{"" if k == 0 else " hidden"} srcdoc="{html.escape(replay_html(lv.view))}"></iframe>'
        for k, lv in enumerate(levels)
    )
    first = html.escape(levels[0].portals) if levels else ""
    return f"""<!doctype html>
<html lang="en">
<head><meta charset="utf-8"><title>Labyrinth: {html.escape(title)}</title><link rel="icon" href="data:,">
<style>body{{margin:0;font:14px system-ui,sans-serif}}
header{{padding:6px 10px;display:flex;gap:14px;align-items:center}}
iframe{{border:0;width:100%;height:calc(100vh - 40px)}}</style></head>
<body><header><strong>{html.escape(title)}</strong><label>level <select id="level">{options}</select></label>
<span id="portals">{first}</span></header>
{frames}
<script>
const select = document.getElementById("level");
select.addEventListener("change", () => {{
  document.querySelectorAll("iframe").forEach((f) => {{ f.hidden = f.id !== "level-" + select.value; }});
  document.getElementById("portals").textContent = document.getElementById("level-" + select.value).dataset.portals;
}});
</script>
</body></html>
"""
