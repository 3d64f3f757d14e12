"""The web view without a browser: the live contamination against the journal check, the
regions it draws, the HTTP API (state, timeline, events, token-checked commands) on real
loopback sockets, commands reaching a live run flown against mock copters, and the export."""

from __future__ import annotations

import json
import re
import shutil
import threading
from dataclasses import replace

import numpy as np
import pytest
import shapely
from fleet_helpers import CELL_M, abort_when_halted, ring_plan, sim_vehicles, targets, write_outdir
from web_helpers import download, get, post, sse_messages, wait_for

from fleet.cli import main
from fleet.errors import FleetInputError
from fleet.manager.events import Operator, OperatorAction
from fleet.manager.halt import halt_report
from fleet.manager.journal import flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from fleet.web.contamination import LiveContamination
from fleet.web.live import LiveWeb, parse_address
from fleet.web.regions import mask_polygons
from fleet.web.tracker import WARMING_UP, RunTracker
from fleet.web.view import RunView
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.verifier import verify_tracks

pytest.importorskip("aiohttp")
from fleet.web.server import WebServer  # noqa: E402

# --end rtl flies home straight through the ring's block: the building's fence would brake it
# (test_live_run.py::test_rtl_through_the_block_breaches_the_fence), so these fly without it
OPTIONS = RunOptions(end=End.RTL, cell_m=CELL_M, timeout_s=60.0, heartbeat_timeout_s=10.0, fence=False)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """A finished `fleet demo` (the bundled warehouse, two drones)."""
    out = tmp_path_factory.mktemp("web") / "demo"
    assert main(["demo", "--no-console", "-o", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def halted(tmp_path_factory):
    """The ring searched by two drones; d1 dies on its way to waypoint 2, the run halts (no
    re-planning) and the operator aborts."""
    out = tmp_path_factory.mktemp("web") / "halted"
    write_outdir(out, ring_plan())
    options = RunOptions(end=End.LAND, cell_m=CELL_M, timeout_s=60.0, heartbeat_timeout_s=10.0, replan=False)
    with Simulation(sim_vehicles(2), speedup=20.0) as sim:

        def kill(line):
            if "d1: reached: waypoint 1" in line:
                sim.runners[0].stop()

        outcome = abort_when_halted(out, sim, options, kill)
    assert outcome.phase is RunPhase.ABORTED and outcome.halt is not None
    return out


def _follow(records, cell_m=None):
    live = LiveContamination(records[0], cell_m=cell_m)
    for rec in records[1:]:
        live.feed(rec)
        live.update()
        yield rec, live


def test_live_contamination_follows_the_journal_check(demo):
    """Record by record, what the live view shows is what `fleet verify` says of the journal so
    far (a drone silent since its last report held there; see fleet.web.contamination)."""
    records = read_journal(demo / "run.jsonl")
    started = next(i for i, r in enumerate(records) if r["kind"] == "note" and r["note"]["what"] == "search started")
    compared = []
    every = (len(records) - started) // 8
    for k, (_, live) in enumerate(_follow(records), start=2):
        if k <= started or (k - started) % every:
            continue
        flown = flown_tracks(records[:k])
        report = verify_tracks(flown.tracks.environment, flown.tracks.tracks)
        state = live.state()
        assert state.cleared == report.cleared, k
        expected = report.timings[0].contaminated_area_m2
        assert state.area_m2 == pytest.approx(expected, abs=0.005 * report.free_area_m2), k
        compared.append(state.area_m2)
    live.finish()
    assert compared[0] > compared[len(compared) // 2] > 0 and live.state().cleared and live.state().area_m2 == 0
    full = report.free_area_m2
    assert compared[0] < full  # the first views already clear part of the floor


def test_a_lost_drone_leaves_what_the_halt_report_says(halted):
    records = read_journal(halted / "run.jsonl")
    *_, (_, live) = _follow(records, cell_m=CELL_M)
    state = live.state()
    report, at_s = halt_report(records, cell_m=CELL_M)
    assert not report.cleared and state.cut_s == pytest.approx(at_s)
    assert state.area_m2 == pytest.approx(report.timings[0].contaminated_area_m2)
    assert not state.cleared and state.area_m2 > 100  # most of the ring


def _note(t, what, drone, detail=""):
    return {"t": t, "kind": "note", "note": {"type": "Note", "what": what, "drone": drone, "detail": detail}}


def test_warmup_texts_are_folded_as_the_terminal_folds_them(demo):
    """18 "PreArm: ..." texts, as a cold autopilot repeats them, are a line per drone each time
    the checks it waits for grow (fleet.manager.warmup's names), each at its own journal time."""
    records = read_journal(demo / "run.jsonl")
    t0 = records[0]["t"]
    texts = ["PreArm: EKF attitude is bad", "PreArm: Need Position Estimate", "PreArm: Accels inconsistent"]
    warm = [_note(t0 + 0.1 + k, "autopilot", f"d{k % 2 + 1}", texts[(k // 2) % 2 + (k >= 12)]) for k in range(18)]
    tracker = RunTracker(demo)
    for rec in [records[0], *warm, _note(t0 + 20, "autopilot", "d1", "Crash: Disarming")]:
        tracker.feed(rec)
    lines = [(e["t_s"], e["drone"], e["what"], e["detail"]) for e in tracker.events]
    assert lines == [
        (0.1, "d1", WARMING_UP, "waits for: EKF"),
        (1.1, "d2", WARMING_UP, "waits for: EKF"),
        (2.1, "d1", WARMING_UP, "waits for: EKF, position estimate"),
        (3.1, "d2", WARMING_UP, "waits for: EKF, position estimate"),
        (14.1, "d1", WARMING_UP, "waits for: EKF, position estimate, accelerometers"),
        (15.1, "d2", WARMING_UP, "waits for: EKF, position estimate, accelerometers"),
        (20.0, "d1", "autopilot", "Crash: Disarming"),  # not a warm-up text: kept as it is
    ]


def test_what_the_vehicles_said_before_the_journal_is_stamped_when_heard(tmp_path, demo):
    """The pre-flight stage's telemetry is journaled once the run starts; each such event says
    when it was heard, and the event list stamps its notes then (before the start), not all at
    the journal's start."""
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    with Simulation(sim_vehicles(2), speedup=20.0) as sim:
        run_search(out, targets(sim), OPTIONS, show=lambda s: None)
    records = read_journal(out / "run.jsonl")
    late = [r for r in records if "heard" in r]
    assert late and all(r["heard"] < records[0]["t"] < r["t"] for r in late[:3])  # heard in pre-flight
    t0 = read_journal(demo / "run.jsonl")[0]["t"]
    tracker = RunTracker(demo)
    tracker.feed(read_journal(demo / "run.jsonl")[0])
    for k, text in enumerate(["PreArm: EKF attitude is bad", "Crash: Disarming"]):
        said = {"type": "AutopilotText", "drone": "d1", "severity": 2, "text": text, "mission_rejected": False}
        tracker.feed({"t": t0 + 0.01, "kind": "event", "event": said, "heard": t0 - 20 + k})
        tracker.feed(_note(t0 + 0.01, "autopilot", "d1", text))
    assert [e["t_s"] for e in tracker.events] == [-20.0, -19.0]


def test_link_age_is_since_the_vehicle_last_sent_anything(demo):
    """A guard standing still sends no new position, but its MISSION_CURRENT and the rest keep
    coming: its link is as young as the last of them."""
    records = read_journal(demo / "run.jsonl")
    tracker = RunTracker(demo)
    for rec in records:
        tracker.feed(rec)
    t = tracker.t_last
    tracker.feed({"t": t + 5.0, "kind": "event", "event": {"type": "MissionCurrent", "drone": "d2", "seq": 4}})
    tracker.feed({"t": t + 6.0, "kind": "poll"})
    ages = {d["id"]: d["link_age_s"] for d in tracker.state(t + 6.0)["drones"]}
    assert ages["d2"] == 1.0 and ages["d1"] >= 6.0


def test_regions_are_exactly_the_contaminated_cells(halted):
    records = read_journal(halted / "run.jsonl")
    space = LiveContamination(records[0], cell_m=0.4).space
    raster = space.raster
    rng = np.random.default_rng(3)
    for density in (0.02, 0.3, 0.9, 1.0):
        mask = np.append(rng.random(raster.n) < density, False)
        polygons = mask_polygons(raster, mask)
        union = shapely.union_all(polygons)
        assert union.area == pytest.approx(mask.sum() * raster.cell_area_m2)
        inside = shapely.contains_xy(union, raster.x, raster.y)
        assert np.array_equal(inside, mask[:-1])
    assert mask_polygons(raster, np.zeros(raster.n + 1, dtype=bool)) == []


def _serve(view, **kw):
    server = WebServer(view, ("127.0.0.1", 0), **kw)
    return server, server.start()


def test_state_api_and_replay_times(demo):
    view = RunView(demo, frame_s=0.1)
    server, base = _serve(view)
    try:
        wait_for(lambda: view.finished, what="the journal read")
        status, st = get(base + "api/state")
        assert status == 200 and st["phase"] == "done" and st["cleared"] and st["mode"] == "replay"
        assert st["contaminated"]["area_m2"] == 0 and st["contaminated"]["regions"] == []
        assert len(st["floor"]["outer"]) > 3 and len(st["floor"]["holes"]) == 4  # the warehouse's racks
        assert {"id", "x_m", "y_m", "alt_m", "role", "mode", "battery_pct", "link_age_s"} <= set(st["drones"][0])
        plan = json.loads((demo / "plan.json").read_text())
        assert [d["id"] for d in st["drones"]] == [d["id"] for d in plan["drones"]]
        _, first = get(base + "api/state?t=0")
        assert first["t_s"] == 0 and not first["cleared"]
        assert first["contaminated"]["area_m2"] > 0.9 * plan_area(st["floor"])
        times = [*np.arange(0, st["t_s"], 0.5), st["t_s"]]
        areas = [get(base + f"api/state?t={t}")[1]["contaminated"]["area_m2"] for t in times]
        assert areas[0] > min(areas) and areas[-1] == 0  # it shrinks as the search goes
        assert get(base + "api/state?t=soon")[0] == 400
        _, tl = get(base + "api/timeline")
        assert tl["finished"] and len(tl["frames"]) == len(view.frames) > 10
        assert set(tl["shared"]["regions"]) >= {f["contaminated"]["regions"] for f in tl["frames"]}
        messages = sse_messages(base + "api/events", 3)
        assert messages[0][0] == "state" and messages[0][1]["phase"] == "done"
        assert messages[1][0] == "note" and {"t_s", "what", "detail", "kind"} <= set(messages[1][1])
        # a replay commands nothing
        assert post(base, "pause", "anything")[0] == 403
    finally:
        server.stop()


def plan_area(floor: dict) -> float:
    return shapely.Polygon(floor["outer"], floor["holes"]).area


def test_commands_need_the_token_and_the_same_origin(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())  # a run about to be flown: no journal yet
    given: list[Operator] = []
    server, base = _serve(RunView(out), token="s3cret", command=given.append)
    try:
        assert get(base + "api/state")[1]["phase"] == "preflight"
        refused = [
            post(base, "pause", None),
            post(base, "pause", "wrong"),
            post(base, "pause", "s3cret", {"Origin": "http://evil.example"}),
            post(base, "pause", "s3cret", {"Sec-Fetch-Site": "cross-site"}),
        ]
        assert [s for s, _ in refused] == [403] * 4 and given == []
        assert "token" in refused[0][1]["error"] and "cross-origin" in refused[2][1]["error"]
        assert post(base, "jump", "s3cret")[0] == 400 and given == []
        assert post(base, "pause", "s3cret", {"Origin": base.rstrip("/")}) == (200, {"accepted": "pause"})
        assert post(base, "release d2", "s3cret")[0] == 200
        assert given == [Operator(OperatorAction.PAUSE), Operator(OperatorAction.RELEASE, "d2")]
        # another name for this machine is not served (a page cannot reach it through its own name)
        assert get(base + "api/state", {"Host": f"evil.example:{server.port}"})[0] == 403
    finally:
        server.stop()


def test_page_commands_reach_a_live_run(tmp_path):
    """`fleet run --web`'s hooks on a real run: pause and resume from the API, a bad token
    changes nothing, and releasing d2's hold by hand lets it go before d1 arrived."""
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    web = LiveWeb(out, ("127.0.0.1", 0), cell_m=CELL_M)
    url = web.start()
    base, token = url.split("#token=")
    answers = {}

    def phase():
        return get(base + "api/state")[1]["phase"]

    def holding(drone):
        return next(d["holding"] for d in get(base + "api/state")[1]["drones"] if d["id"] == drone)

    def operate():
        wait_for(lambda: phase() == "starting", what="the run to start")
        answers["bad"] = post(base, "pause", "not-the-token")
        answers["pause"] = post(base, "pause", token)
        answers["paused"] = wait_for(lambda: phase() == "paused", what="the run to pause")
        answers["resume"] = post(base, "resume", token)
        wait_for(lambda: holding("d2"), what="d2 at its hold")  # (the page shows its release button then)
        answers["release"] = post(base, "release d2", token)

    landing = replace(OPTIONS, end=End.LAND)
    helper = threading.Thread(target=operate, daemon=True)
    helper.start()
    try:
        with Simulation(sim_vehicles(2), speedup=3.0) as sim:  # slow enough to release d2 early
            outcome = run_search(
                out, targets(sim), landing, operator=web.operator, view=web.observe, show=lambda s: None
            )
        helper.join(timeout=10)
        assert answers["bad"][0] == 403 and answers["pause"][0] == answers["resume"][0] == answers["release"][0] == 200
        records = read_journal(out / "run.jsonl")
        ops = [r["event"]["action"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Operator"]
        assert ops == ["pause", "resume", "release"]  # the bad token's pause never reached the run
        notes = [
            f"{r['note'].get('drone')}: {r['note'].get('what')}: {r['note'].get('detail')}"
            for r in records
            if r["kind"] == "note"
        ]
        released = next(i for i, n in enumerate(notes) if n.startswith("d2: hold released: waypoint 0"))
        assert not [n for n in notes[:released] if n.startswith("d1: reached: waypoint 2")]
        assert outcome.phase is RunPhase.DONE and not outcome.verification.cleared  # released too early
        final = wait_for(lambda: web.view.finished and web.view.state(), what="the view to end")
        assert final["phase"] == "done" and not final["cleared"]
        drones = {d["id"]: d for d in final["drones"]}
        assert set(drones) == {"d1", "d2"} and all(d["link_age_s"] is not None for d in drones.values())
    finally:
        web.linger(0)


def test_preflight_shows_the_drones_where_they_stand_and_what_they_wait_for(tmp_path):
    """Before the journal starts (the pre-flight checks, tens of seconds with a cold SITL), the
    state has the drones at their positions and a line of what each vehicle waits for."""
    out = tmp_path / "out"
    plan = ring_plan()
    write_outdir(out, plan)
    view = RunView(out)
    view.readiness = {}
    assert "looking for the vehicles" in view.state()["waiting"]
    seen: list[dict] = []

    def watch(readiness):
        view.readiness = readiness
        seen.append(view.state())

    with Simulation(sim_vehicles(2), speedup=20.0) as sim:
        run_search(out, targets(sim), OPTIONS, show=lambda s: None, preflight=watch)
    assert {s["phase"] for s in seen} == {"preflight"}
    waiting = [s["waiting"] for s in seen]
    assert any(re.search(r"0/2 ready: waiting for d1\b.*\bd2\b", w) for w in waiting), waiting[:3]
    assert waiting[-1].endswith("2/2 ready: uploading the missions")
    placed = [s for s in seen if all(d["x_m"] is not None for d in s["drones"])]
    assert placed and [d["id"] for d in placed[-1]["drones"]] == ["d1", "d2"]
    assert [len(r["waypoints"]) for r in placed[-1]["routes"]] == [len(d.waypoints) for d in plan.drones]
    records = read_journal(out / "run.jsonl")
    for d in placed[-1]["drones"]:
        first = next(
            r["event"]
            for r in records
            if r["kind"] == "event" and r["event"] == {**r["event"], "type": "Position", "drone": d["id"]}
        )
        assert np.hypot(d["x_m"] - first["x_m"], d["y_m"] - first["y_m"]) < 0.5  # where it stands
    view.refresh()  # the journal has started: the run's own state
    assert "waiting" not in view.state() and view.state()["phase"] != "preflight"


def test_export_is_one_self_contained_file(demo, tmp_path, capsys):
    path = tmp_path / "replay.html"
    assert main(["view", str(demo), "--export", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().out
    html = path.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:|#)""", html)  # nothing to load from anywhere
    data = re.search(r'<script id="timeline-data" type="application/json">(.*?)</script>', html, re.S).group(1)
    timeline = json.loads(data)
    assert timeline["finished"] and timeline["frames"][-1]["cleared"] and len(timeline["frames"]) > 10
    assert "function draw(" in html and "#mapbox" in html


@pytest.mark.parametrize(
    "argv, message",
    [
        (["view", "{demo}"], "give --web"),
        (["view", "{demo}", "--web", "port"], "expected [HOST:]PORT"),
        (["view", "{tmp}", "--export", "x.html"], "no journal here"),
        (["demo", "--web-linger", "3"], "--web-linger goes with --web"),
        (["run", "{demo}", "--vehicle", "d1=tcp:127.0.0.1:1", "--web", "70000"], "expected [HOST:]PORT"),
    ],
)
def test_cli_refuses_bad_web_options(demo, tmp_path, capsys, argv, message):
    argv = [a.format(demo=demo, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_addresses():
    assert parse_address("8765") == ("127.0.0.1", 8765)
    assert parse_address("0.0.0.0:0") == ("0.0.0.0", 0)
    assert parse_address("[::1]:8765") == ("::1", 8765)
    for bad in ("", "x", ":80", "1.2.3.4:99999"):
        with pytest.raises(FleetInputError):
            parse_address(bad)


def test_web_without_aiohttp_says_how_to_install_it(monkeypatch, capsys):
    import fleet.web.live

    monkeypatch.setattr(fleet.web.live, "have_aiohttp", lambda: False)
    assert main(["demo", "--web", "8765"]) == 2
    assert "pip install 'labyrinth[web]'" in capsys.readouterr().err


def test_journal_and_plan_downloads_need_no_token_but_a_loopback_name(demo, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(demo, out)
    whole = (out / "run.jsonl").read_bytes()
    (out / "run.jsonl").write_bytes(whole + b'{"t": 1')  # a line being written
    server, base = _serve(RunView(out), token="s3cret", command=lambda op: None)
    try:
        assert download(base + "api/journal") == (200, whole, 'attachment; filename="run.jsonl"')
        plan = (out / "plan.json").read_bytes()
        assert download(base + "api/plan") == (200, plan, 'attachment; filename="plan.json"')
        assert download(base + "api/journal", {"Host": f"evil.example:{server.port}"})[0] == 403
        (out / "plan.json").unlink()
        assert download(base + "api/plan")[0] == 404
    finally:
        server.stop()
