"""A building flown live, one team per level on mock ArduCopters, and the flown journals
checked together through the stairs, each team on the journals' own clock."""

import contextlib
from pathlib import Path

import pytest
from fleet_helpers import targets, vehicles_on_starts

from fleet.cli import main
from fleet.manager.building_run import run_building
from fleet.manager.gate import StartGate
from fleet.manager.journal import read_checkable, teams_on_one_clock
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from missions.outdir import Outdir
from planner.building_plan import read_building_plan
from planner.verifier.building import verify_building_tracks

IMDF = Path(__file__).resolve().parents[1] / "planner" / "floors" / "data" / "imdf-two-level"
OPTIONS = RunOptions(end=End.LAND, cell_m=0.1, timeout_s=90.0, accept_radius_m=0.2)


@pytest.fixture
def venue(tmp_path, capsys):
    out = Outdir(tmp_path / "venue")
    assert main(["plan", str(IMDF), "-o", str(out.root), "--position-error", "0", "--quiet"]) == 0
    capsys.readouterr()
    return out, read_building_plan(out.building_plan)


def test_levels_flown_together_clear_the_building(venue, capsys):
    out, plan = venue
    assert plan.origin is not None
    with contextlib.ExitStack() as stack:
        sims = {
            lv.id: stack.enter_context(Simulation(vehicles_on_starts(lv.plan, plan.origin), speedup=10.0))
            for lv in plan.levels
        }
        every = [t for lv in plan.levels for t in targets(sims[lv.id], [d.id for d in lv.plan.drones])]
        vehicles = [a for t in every for a in ("--vehicle", f"{t.drone}={t.connection}")]
        status = main(["run", str(out.root), *vehicles, "--accept-radius", "0.2", "--cell", "0.1", "--timeout", "90"])
    lines = capsys.readouterr().out.splitlines()
    assert status == 0, lines
    assert "VERIFIED" in lines[-1] or any(line.startswith("VERIFIED") for line in lines)
    # both teams waited for each other at their waypoints 0, then started at the same moment
    assert sum("team ready" in line for line in lines) == len(plan.levels)
    assert sum("search complete" in line and line.startswith("[") for line in lines) >= len(plan.levels)
    flown = teams_on_one_clock({lv.id: out.level(lv.ordinal).journal for lv in plan.levels})
    firsts = [min(t.t_s[0] for t in tracks) for tracks in flown.values()]
    assert max(firsts) - min(firsts) < 1.0
    assert main(["verify", str(out.root), "--flown"]) == 0
    assert "VERIFIED" in capsys.readouterr().out


def test_levels_flown_one_after_the_other_are_judged_as_flown(venue, capsys):
    """Each level's own journal clears its level, but the first level's team landed before the
    second's guards held their landings: the intruder came down the stairs meanwhile."""
    out, plan = venue
    for lv in plan.levels:
        folder = out.level(lv.ordinal)
        drones = [d.id for d in lv.plan.drones]
        with Simulation(vehicles_on_starts(lv.plan, plan.origin), speedup=10.0) as sim:
            outcome = run_search(folder.root, targets(sim, drones), OPTIONS, show=lambda line: None)
        assert outcome.phase is RunPhase.DONE and outcome.verification.cleared
        assert sorted(t.drone for t in read_checkable(folder.journal).tracks) == sorted(drones)
    journals = {lv.id: out.level(lv.ordinal).journal for lv in plan.levels}
    report = verify_building_tracks(plan, teams_on_one_clock(journals), cell_m=0.1)
    assert not report.cleared
    assert plan.levels[0].id in report.region_levels[0]  # the level flown first, recontaminated
    # one level's flights alone leave the other level contaminated, and then their own
    first = plan.levels[0].id
    alone = verify_building_tracks(plan, teams_on_one_clock({first: journals[first]}), cell_m=0.1)
    assert not alone.cleared and set(alone.region_levels[0]) == {lv.id for lv in plan.levels}
    assert "nobody watches there" in alone.report.notes[0]
    assert main(["verify", str(out.root), "--flown"]) == 1
    assert "NOT VERIFIED" in capsys.readouterr().out


def test_a_team_that_cannot_start_keeps_the_others_on_the_ground(venue):
    """One level's vehicle is missing: that team is refused, and the other team, staged at its
    waypoints 0, aborts rather than search its level alone."""
    out, plan = venue
    lv0, lv1 = plan.levels[:2]
    gate = StartGate([lv0.id, lv1.id])
    gate.leave(lv1.id, "no heartbeat")
    with Simulation(vehicles_on_starts(lv0.plan, plan.origin), speedup=10.0) as sim:
        outcome = run_search(
            out.level(lv0.ordinal).root,
            targets(sim, [d.id for d in lv0.plan.drones]),
            OPTIONS,
            show=lambda line: None,
            gate=(gate, lv0.id),
        )
    assert outcome.phase is RunPhase.ABORTED and outcome.search_s is None
    assert outcome.verification is None  # it never started


def test_a_building_run_names_drones_it_has_not(venue):
    out, plan = venue
    from fleet.errors import FleetInputError
    from missions.upload import Target

    with pytest.raises(FleetInputError, match="no vehicle for"):
        run_building(out.root, [Target(plan.levels[0].plan.drones[0].id, "tcp:127.0.0.1:1")])
    with pytest.raises(FleetInputError, match="has no drone x9"):
        run_building(out.root, [Target("x9", "tcp:127.0.0.1:1")])


def test_fleet_sim_on_starts_homes_every_drone_of_every_level_on_its_waypoint_zero(venue, capsys):
    from fleet.cli import build_parser
    from fleet.commands import sim
    from mavlink_io.errors import MavlinkInputError
    from planner.floors.geodesy import LocalFrame

    out, plan = venue
    parser = build_parser("sim")
    args = parser.parse_args(["sim", "--on-starts", str(out.root)])
    vehicles = sim.vehicles_from_args(args)
    drones = [(lv, d) for lv in plan.levels for d in lv.plan.drones]
    assert [v.config.sysid for v in vehicles] == list(range(1, len(drones) + 1))
    for v, (lv, d) in zip(vehicles, drones):
        x, y = LocalFrame(lv.plan.origin).to_local(v.config.home_lon_deg, v.config.home_lat_deg)
        assert abs(x - d.waypoints[0].x) < 0.01 and abs(y - d.waypoints[0].y) < 0.01
        assert v.config.home_alt_msl_m == pytest.approx(plan.origin.alt_m + lv.elevation_m)
    with pytest.raises(MavlinkInputError, match="places every vehicle"):
        sim.vehicles_from_args(parser.parse_args(["sim", "--on-starts", str(out.root), "--drones", "3"]))
    with pytest.raises(MavlinkInputError, match="no plan.json or building_plan.json"):
        sim.vehicles_from_args(parser.parse_args(["sim", "--on-starts", str(out.root / "levels")]))


def test_the_building_picture_has_a_panel_per_level(venue):
    from PIL import Image

    out, plan = venue
    sheet = Image.open(out.building_picture)
    panels = [Image.open(out.level(lv.ordinal).picture) for lv in plan.levels]
    width = min(p.width for p in panels)
    assert sheet.width >= len(panels) * width and sheet.height >= max(p.height for p in panels)
    # each panel is its level's picture, pasted whole
    for k, panel in enumerate(panels):
        box = (30 + k * (width + 30), 34, 30 + k * (width + 30) + width, 34 + panel.height)
        assert sheet.crop(box).tobytes() == panel.convert("RGB").tobytes()


def test_fleet_missions_and_upload_take_a_building(venue, tmp_path, capsys):
    """`fleet missions building_plan.json -o DIR` writes every level's plan and missions, its
    drones' homes at the level's height; `fleet upload DIR` puts each on its vehicle."""
    from missions.mission_map import read_mission_map

    out, plan = venue
    moved = Outdir(tmp_path / "moved")
    origin = "48.4,9.95,500"
    assert main(["missions", str(out.building_plan), "-o", str(moved.root), "--origin", origin]) == 0
    again = read_building_plan(moved.building_plan)
    assert again.origin.lat_deg == 48.4 and again.origin.alt_m == 500.0
    for lv in again.levels:
        assert lv.plan.origin.alt_m == pytest.approx(500.0 + lv.elevation_m)
        mission_map = read_mission_map(moved.level(lv.ordinal).root / "missions" / "mission_map.json")
        assert sorted(d.drone for d in mission_map.drones) == sorted(d.id for d in lv.plan.drones)
    with contextlib.ExitStack() as stack:
        sims = [stack.enter_context(Simulation(vehicles_on_starts(lv.plan, again.origin))) for lv in again.levels]
        every = [t for lv, sim in zip(again.levels, sims) for t in targets(sim, [d.id for d in lv.plan.drones])]
        vehicles = [a for t in every for a in ("--vehicle", f"{t.drone}={t.connection}")]
        assert main(["upload", str(moved.root), *vehicles]) == 0
        text = capsys.readouterr().out
        assert f"all {len(every)} vehicles hold their missions" in text
        assert main(["upload", str(moved.root), *vehicles[:2]]) == 2  # a level's drone without a vehicle
    assert "no vehicle for" in capsys.readouterr().err
