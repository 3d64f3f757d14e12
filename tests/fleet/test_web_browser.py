"""The web view in a real browser: headless Debian Chromium driven by Playwright, against a real
`fleet demo --web` (mock copters on loopback) and `fleet view`. The page must draw the floor
and the drones, update at 5 Hz or more, show the contaminated area shrink as the demo flies and
vanish at the end; its buttons must work with the token and be refused without it; the replay
must scrub and play, served or exported as one file."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from web_helpers import wait_for

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
if not os.path.exists(CHROMIUM):
    pytest.skip(
        "no browser: the browser tests need Debian's chromium (apt-get install -y chromium)", allow_module_level=True
    )
sync_api = pytest.importorskip(
    "playwright.sync_api", reason="the browser tests need playwright (pip install playwright)"
)
pytest.importorskip("aiohttp")

from fleet.cli import main  # noqa: E402
from fleet.manager.journal import read_journal  # noqa: E402

# what works on these machines (no network but loopback; Playwright gives a fresh profile)
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SPEEDUP = "3"  # slow enough to press buttons while the demo flies


class Fleet:
    """A CLI command in a subprocess, its output collected as it comes."""

    def __init__(self, *argv: str):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "fleet.cli", *argv], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def find(self, pattern: str, timeout_s: float = 60.0) -> re.Match:
        def found():
            if self.proc.poll() is not None and not any(re.search(pattern, x) for x in self.lines):
                raise AssertionError(f"fleet exited {self.proc.returncode}:\n" + "\n".join(self.lines))
            return next((m for x in self.lines if (m := re.search(pattern, x))), None)

        return wait_for(found, timeout_s, f"{pattern!r} in the output")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "demo"
    fleet = Fleet(
        "demo", "--no-console", "--speedup", SPEEDUP, "--web", "127.0.0.1:0", "--web-linger", "300", "-o", str(out)
    )
    url = fleet.find(r"web view: (http://\S+)#token=(\S+)")
    fleet.url, fleet.token, fleet.out = url.group(1), url.group(2), out
    yield fleet
    fleet.stop()


@pytest.fixture(scope="module")
def page(browser, demo):
    page = browser.new_page(viewport={"width": 1400, "height": 800})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(demo.url)  # no token in the URL: the buttons' tests type it
    yield page
    assert not errors, errors
    page.close()


def _phase(page) -> str:
    return page.inner_text("#phase")


def test_page_draws_the_floor_and_the_drones_live(page, demo):
    plan = json.loads((demo.out / "plan.json").read_text())
    page.wait_for_selector("#floor path")
    assert len(page.get_attribute("#floor path", "d")) > 50
    page.wait_for_function(f"document.querySelectorAll('#drones g.drone').length === {len(plan['drones'])}")
    boxes = page.evaluate(
        """() => {
        const f = document.querySelector('#floor path').getBBox();
        return [...document.querySelectorAll('#drones g.drone circle')].map((c) => {
            const b = c.getBBox(), x = b.x + b.width / 2, y = b.y + b.height / 2;
            return x >= f.x && x <= f.x + f.width && y >= f.y && y <= f.y + f.height;
        });
    }"""
    )
    assert boxes == [True] * len(plan["drones"])  # every drone drawn on the floor
    ids = page.eval_on_selector_all("#drones g.drone", "gs => gs.map(g => g.dataset.id)")
    assert sorted(ids) == sorted(d["id"] for d in plan["drones"])
    roles = page.eval_on_selector_all("#drones-table tbody td:nth-child(2)", "tds => tds.map(t => t.textContent)")
    assert set(roles) <= {"explorer", "guard", "idle", "stuck", "spare"}
    page.wait_for_function("document.querySelector('#phase').textContent !== 'preflight'")  # the run's own updates
    before = page.evaluate("labyrinth.updates")
    time.sleep(2.0)
    rate_hz = (page.evaluate("labyrinth.updates") - before) / 2.0
    assert rate_hz >= 5, f"{rate_hz} updates a second"


def test_chart_starts_at_the_journal_start_and_has_axes(browser, demo):
    """A page opened mid-run charts the area from the journal's start, with labelled axes."""
    late = browser.new_page(viewport={"width": 1400, "height": 800})
    try:
        late.goto(demo.url)
        # the journal's frames reach the chart once fetched; live states may come first
        late.wait_for_function(
            "labyrinth.seeded && labyrinth.state && labyrinth.history.length >= 2 && labyrinth.state.t_s > 1.5"
        )
        assert late.evaluate("labyrinth.history[0][0]") < 0.6  # the first frame, not the page's opening
        labels = late.eval_on_selector_all("#chart text", "ts => ts.map(t => t.textContent)")
        assert "0 m²" in labels and any(x.endswith(" s") for x in labels) and len(labels) >= 4
    finally:
        late.close()


def test_buttons_work_with_the_token_and_fail_without_it(page, demo):
    assert _phase(page) in ("starting", "searching"), "the demo flew too fast to command it"

    def press(button: str, token: str) -> dict:
        page.fill("#token", token)
        page.evaluate("labyrinth.lastStatus = null")
        page.click(f"#controls button[data-command={button}]")
        page.wait_for_function("labyrinth.lastStatus !== null")
        return page.evaluate("labyrinth.lastStatus")

    assert press("pause", "")["status"] == 403
    assert "refused (403)" in page.inner_text("#status")
    assert press("abort", "not-the-token")["status"] == 403
    time.sleep(0.5)
    assert _phase(page) in ("starting", "searching")  # neither paused nor aborted
    assert press("pause", demo.token)["status"] == 200
    page.wait_for_function("document.querySelector('#phase').textContent === 'paused'")
    assert press("resume", "wrong")["status"] == 403
    time.sleep(0.5)
    assert _phase(page) == "paused"
    assert press("resume", demo.token)["status"] == 200
    page.wait_for_function("document.querySelector('#phase').textContent !== 'paused'")
    events = page.inner_text("#events")
    assert "operator pause" in events and "operator resume" in events
    journal = read_journal(demo.out / "run.jsonl")
    ops = [r["event"]["action"] for r in journal if r["kind"] == "event" and r["event"]["type"] == "Operator"]
    assert ops == ["pause", "resume"]  # what was refused never reached the run


def test_timeline_scrubs_back_during_the_live_run_and_returns_to_live(page, demo):
    """Dragging the slider of a live run shows an earlier frame (map, table, chart, events up to
    then) while frames keep arriving; "live" follows the run again."""
    assert _phase(page) in ("starting", "searching"), "the demo flew too fast to scrub it live"
    page.wait_for_function("labyrinth.mode === 'live' && labyrinth.timeline.frames.length >= 4")
    assert page.is_visible("#slider") and page.inner_text("#live") == "● live"
    _slide(page, "1")
    frame = page.evaluate("labyrinth.timeline.frames[1]")
    shown = page.evaluate("labyrinth.state")
    assert not page.evaluate("labyrinth.following") and shown["t_s"] == frame["t_s"]
    assert page.get_attribute("#area", "data-area-m2") == str(frame["contaminated"]["area_m2"]).removesuffix(".0")
    assert page.locator("#events li").count() == frame["events"]
    assert page.evaluate("labyrinth.history.length") == 2  # the chart up to that frame
    assert "not live" in page.inner_text("#link") and page.inner_text("#live") == "go live"
    frames = page.evaluate("labyrinth.timeline.frames.length")
    page.wait_for_function(f"labyrinth.timeline.frames.length > {frames} && labyrinth.live.t_s > {frame['t_s'] + 1}")
    assert page.evaluate("labyrinth.state.t_s") == frame["t_s"]  # still showing frame 1
    assert page.locator("#drones-table button[data-command^=release]").count() == 0  # no commands on the past
    page.click("#live")
    assert page.evaluate("labyrinth.following") and page.inner_text("#live") == "● live"
    page.wait_for_function(f"labyrinth.state.t_s > {frame['t_s'] + 1} && labyrinth.state === labyrinth.live")
    assert page.inner_text("#link") == "live"
    assert page.evaluate("labyrinth.history[0][0]") < 0.6 and page.evaluate("labyrinth.history.length") > 3
    assert page.locator("#events li").count() > frame["events"]


def test_guard_posts_and_held_views_are_named_on_hover(page, demo):
    plan = json.loads((demo.out / "plan.json").read_text())
    ids = {d["id"] for d in plan["drones"]}
    page.wait_for_selector("#posts circle.post title", state="attached")
    titles = page.eval_on_selector_all("#posts circle.post title", "ts => ts.map(t => t.textContent)")
    assert titles and all(t.split("'s ")[0] in ids and "guard post at waypoint" in t for t in titles), titles


def test_contaminated_area_shrinks_as_the_demo_flies_and_is_empty_at_the_end(page, demo):
    page.wait_for_function("document.querySelector('#phase').textContent === 'done'", timeout=180_000)
    page.wait_for_function("labyrinth.mode === 'ended' && labyrinth.timeline !== null")
    history = page.evaluate("labyrinth.history")  # the whole run, frame by frame
    areas = [a for _, a in history]
    assert areas[0] > 100 and areas[-1] == 0
    falls = sum(b < a for a, b in zip(areas, areas[1:]))
    rises = sum(b > a for a, b in zip(areas, areas[1:]))
    assert falls >= 3 and falls > rises
    assert len([a for a in areas if 0 < a < areas[0]]) >= 3  # seen on its way down, not only at the ends
    assert page.get_attribute("#area", "data-area-m2") == "0"
    assert page.locator("#contaminated path").count() == 0
    assert page.inner_text("#cleared") == "CLEARED"
    demo.find(r"demo CLEARED")
    _check_downloads(page, demo.out)  # the live page's links, once the run is over


def _slide(page, where: str) -> None:
    page.evaluate(
        "(() => { const s = document.querySelector('#slider'); "
        f"s.value = {where}; s.dispatchEvent(new Event('input')); }})()"
    )


def _check_held_views_named(page, drones: set[str]) -> None:
    """Slid to a frame where a guard holds its post: its view and post say who holds them and
    what for."""
    held = page.evaluate(
        "labyrinth.timeline.frames.findIndex((f) => labyrinth.timeline.shared.posts[f.posts].some((p) => p.held))"
    )
    assert held >= 0, "no guard held a post in this run"
    _slide(page, str(held))
    views = page.eval_on_selector_all("#views path.view title", "ts => ts.map(t => t.textContent)")
    assert views and all(re.fullmatch(r"view held by (\S+) at its guard post at waypoint \d+, .+", t) for t in views)
    assert {re.match(r"view held by (\S+)", t).group(1) for t in views} <= drones
    posts = page.eval_on_selector_all("#posts circle.post title", "ts => ts.map(t => t.textContent)")
    assert any(t.endswith(", held now") for t in posts)
    assert any("waits there for " in t or "held for the whole search" in t for t in posts)


def _check_downloads(page, out: Path) -> None:
    """The journal and plan links give the files' own bytes."""
    for link, name in (("#get-journal", "run.jsonl"), ("#get-plan", "plan.json")):
        with page.expect_download() as got:
            page.click(link)
        download = got.value
        assert download.suggested_filename == name
        assert Path(download.path()).read_bytes() == (out / name).read_bytes(), name


def _check_replay(page, floor_area_m2: float) -> None:
    page.wait_for_function("document.querySelector('#slider').max > 10")
    # it opens at the end, the drones drawn and placed, not at an empty frame 0
    assert page.evaluate("+document.querySelector('#slider').value === +document.querySelector('#slider').max")
    assert page.locator("#drones g.drone").count() >= 2
    assert " m" in page.inner_text("#drones-table tbody td:nth-child(6)")
    labels_free = page.evaluate(
        """() => [...document.querySelectorAll('#drones text.label')].map((t) => {
            const b = t.getBBox(), m = (x, y) => [x + frame.minx - frame.pad, frame.maxy + frame.pad - y];
            return [[b.x, b.y], [b.x + b.width, b.y], [b.x, b.y + b.height], [b.x + b.width, b.y + b.height]]
                .every(([x, y]) => free(...m(x, y)));
        })"""
    )
    assert labels_free == [True] * len(labels_free) and labels_free  # no label over a rack or a wall
    _slide(page, "0")
    assert float(page.get_attribute("#area", "data-area-m2")) > 0.9 * floor_area_m2
    page.click("#play")
    page.wait_for_function("+document.querySelector('#slider').value >= 5")
    page.click("#play")  # pause
    held = page.evaluate("+document.querySelector('#slider').value")
    time.sleep(0.5)
    assert page.evaluate("+document.querySelector('#slider').value") == held
    _slide(page, "s.max")
    assert page.get_attribute("#area", "data-area-m2") == "0" and page.inner_text("#cleared") == "CLEARED"
    assert page.locator("#drones g.drone").count() >= 2 and len(page.get_attribute("#floor path", "d")) > 50


def test_fleet_view_replays_the_run_served_and_exported(browser, demo, tmp_path):
    demo.find(r"demo CLEARED", timeout_s=180)
    import shapely

    floor = json.loads((demo.out / "plan.json").read_text())["environment"]
    area = shapely.Polygon(floor["outer"], floor["holes"]).area
    drones = {d["id"] for d in json.loads((demo.out / "plan.json").read_text())["drones"]}
    view = Fleet("view", str(demo.out), "--web", "127.0.0.1:0")
    try:
        url = view.find(r"replay of .*: (http://\S+)").group(1)
        page = browser.new_page(viewport={"width": 1400, "height": 800})
        page.goto(url)
        _check_replay(page, area)
        _check_held_views_named(page, drones)
        _check_downloads(page, demo.out)
        page.close()
    finally:
        view.stop()
    export = tmp_path / "replay.html"
    assert main(["view", str(demo.out), "--export", str(export)]) == 0
    page = browser.new_page(viewport={"width": 1400, "height": 800})
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(Path(export).as_uri())
    _check_replay(page, area)
    _check_held_views_named(page, drones)
    _check_downloads(page, demo.out)
    assert all(u.startswith(("file:", "data:", "blob:")) for u in requests), requests  # opens with no server
    page.close()


def test_every_button_works_with_the_token_and_gets_403_without_it(browser, tmp_path):
    """Each command button of the page, the per-drone release buttons included: refused (403)
    and passed on to nothing without the token, accepted and passed on with it."""
    from fleet_helpers import ring_plan, write_outdir

    from fleet.manager.events import Operator, OperatorAction
    from fleet.manager.readying import Readiness
    from fleet.web.server import WebServer
    from fleet.web.view import RunView

    write_outdir(tmp_path, ring_plan())
    view = RunView(tmp_path)
    view.readiness = {d: Readiness(d, (1.0 + k, 1.0), 0.0, (), ()) for k, d in enumerate(("d1", "d2", "d3"))}
    state = view.state

    def holding(t_s=None):  # d1 and d3 hold their posts (the drawing of a live run's state)
        doc = state(t_s)
        for d in doc["drones"]:
            d["holding"] = None if d["id"] == "d2" else ["d2#1"]
        return doc

    view.state = holding  # type: ignore[method-assign]
    given: list[Operator] = []
    server = WebServer(view, ("127.0.0.1", 0), token="s3cret", command=given.append)
    page = browser.new_page(viewport={"width": 1400, "height": 800})
    try:
        page.goto(server.start())
        page.wait_for_selector("#drones-table button[data-command]")
        commands = page.eval_on_selector_all("button[data-command]", "bs => bs.map(b => b.dataset.command)")
        assert commands == ["pause", "resume", "abort", "release d1", "release d3"]
        for token, status in (("", 403), ("not-the-token", 403), ("s3cret", 200)):
            for command in commands:
                page.fill("#token", token)
                page.evaluate("labyrinth.lastStatus = null")
                page.click(f'button[data-command="{command}"]')
                page.wait_for_function("labyrinth.lastStatus !== null")
                assert page.evaluate("labyrinth.lastStatus.status") == status, (command, token)
            assert len(given) == (len(commands) if status == 200 else 0)
        assert given == [
            Operator(OperatorAction.PAUSE),
            Operator(OperatorAction.RESUME),
            Operator(OperatorAction.ABORT),
            Operator(OperatorAction.RELEASE, "d1"),
            Operator(OperatorAction.RELEASE, "d3"),
        ]
    finally:
        page.close()
        server.stop()


def test_preflight_page_has_the_drones_and_what_they_wait_for(browser, tmp_path):
    """Before the journal starts (a cold SITL: tens of seconds), the page draws the drones
    where they stand and says what each vehicle waits for."""
    from fleet_helpers import ring_plan, write_outdir

    from fleet.manager.readying import Readiness
    from fleet.web.server import WebServer
    from fleet.web.view import RunView

    write_outdir(tmp_path, ring_plan())
    view = RunView(tmp_path)
    view.readiness = {
        "d1": Readiness("d1", (1.0, 1.0), 0.0, ("no position estimate or home yet",), ("EKF",)),
        "d2": Readiness("d2", (3.0, 1.0), 0.0, ("no position estimate or home yet",), ("EKF",)),
    }
    server = WebServer(view, ("127.0.0.1", 0), token="t", command=lambda op: None)
    page = browser.new_page(viewport={"width": 1400, "height": 800})
    try:
        page.goto(server.start())
        page.wait_for_function("document.querySelectorAll('#drones g.drone').length === 2")
        assert _phase(page) == "preflight"
        assert "0/2 ready: waiting for d1, d2: EKF" in page.inner_text("#waiting")
        assert "waits for EKF" in page.inner_text("#drones-table tbody")
        # a label leaves the corner a route crosses for the next one on the free floor
        box = page.evaluate("labelPlace(4, 4, 1.5, 0.8, 0.4, [], [[[4, 4], [8, 8]]])")
        assert box["x1"] < 4 and box["y0"] > 4
    finally:
        page.close()
        server.stop()


def test_a_buildings_replay_has_a_level_selector_with_the_landings_and_their_guards(browser, tmp_path, capsys):
    """`fleet view` of a building's run: one page, a level's replay at a time, each drawn whole."""
    import contextlib

    from fleet_helpers import targets, vehicles_on_starts

    from fleet.cli import main
    from fleet.manager.building_run import run_building
    from fleet.manager.live import RunOptions
    from mavlink_io.mock.runner import Simulation
    from missions.outdir import Outdir
    from planner.building_plan import read_building_plan

    venue = Path(__file__).resolve().parents[1] / "planner" / "floors" / "data" / "imdf-two-level"
    out = Outdir(tmp_path / "venue")
    assert main(["plan", str(venue), "-o", str(out.root), "--position-error", "0", "--quiet"]) == 0
    plan = read_building_plan(out.building_plan)
    with contextlib.ExitStack() as stack:
        sims = [
            stack.enter_context(Simulation(vehicles_on_starts(lv.plan, plan.origin), speedup=10.0))
            for lv in plan.levels
        ]
        every = [t for lv, sim in zip(plan.levels, sims) for t in targets(sim, [d.id for d in lv.plan.drones])]
        options = RunOptions(cell_m=0.1, timeout_s=90.0, accept_radius_m=0.2)
        assert run_building(out.root, every, options, show=lambda line: None).cleared
    export = tmp_path / "building.html"
    assert main(["view", str(out.root), "-o", str(export)]) == 0
    assert main(["view", str(out.root), "--web", "127.0.0.1:0"]) == 2  # one level at a time is served
    capsys.readouterr()
    page = browser.new_page(viewport={"width": 1400, "height": 800})
    page.goto(Path(export).as_uri())
    options = page.eval_on_selector_all("#level option", "os => os.map(o => o.textContent)")
    assert options == [f"{lv.name} ({lv.id})" for lv in plan.levels]
    for k, lv in enumerate(plan.levels):
        page.select_option("#level", str(k))
        shown = page.eval_on_selector_all("iframe", "fs => fs.filter(f => !f.hidden).map(f => f.id)")
        assert shown == [f"level-{k}"]
        guard = lv.plan.drones[-1].id  # each level's landing guard comes last
        assert page.inner_text("#portals") == f"landings of {plan.portals[0].id}; held by {guard}"
        level = page.frame_locator(f"#level-{k}")
        level.locator("#floor path").wait_for()
        assert level.locator("#drones g.drone").count() == len(lv.plan.drones)
        titles = level.locator("#portals path.portal title").all_text_contents()
        assert titles == [
            f"{plan.portals[0].id} (stairs): its landing here, held by {guard} until the whole building is searched"
        ]
    page.close()
