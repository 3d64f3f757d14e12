"""A building flown live, one team per level on mock ArduCopters, and the flown journals
checked together through the stairs (`verify_building_tracks`)."""

from pathlib import Path

from fleet_helpers import targets, vehicles_on_starts

from fleet.cli import main
from fleet.manager.journal import read_checkable
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from missions.outdir import Outdir
from planner.building_plan import read_building_plan
from planner.verifier.building import verify_building_tracks

IMDF = Path(__file__).resolve().parents[1] / "planner" / "floors" / "data" / "imdf-two-level"


def test_each_level_flown_by_its_own_team_clears_the_building(tmp_path, capsys):
    out = Outdir(tmp_path / "venue")
    assert main(["plan", str(IMDF), "-o", str(out.root), "--position-error", "0", "--quiet"]) == 0
    capsys.readouterr()
    plan = read_building_plan(out.building_plan)
    assert plan.origin is not None
    flown = {}
    for lv in plan.levels:
        folder = out.level(lv.ordinal)
        drones = [d.id for d in lv.plan.drones]
        options = RunOptions(end=End.LAND, cell_m=0.1, timeout_s=90.0, accept_radius_m=0.2)
        with Simulation(vehicles_on_starts(lv.plan, plan.origin), speedup=10.0) as sim:
            outcome = run_search(folder.root, targets(sim, drones), options, show=lambda line: None)
        assert outcome.phase is RunPhase.DONE and outcome.verification.cleared
        tracks = read_checkable(folder.journal)
        assert sorted(t.drone for t in tracks.tracks) == sorted(drones)
        flown[lv.id] = tracks.tracks
    report = verify_building_tracks(plan, flown, cell_m=0.1)
    assert report.cleared, report
    # one level's flights alone leave the other level contaminated, stairs and all
    first = plan.levels[0].id
    alone = verify_building_tracks(plan, {first: flown[first]}, cell_m=0.1)
    assert not alone.cleared and set(alone.region_levels[0]) == {plan.levels[1].id}
    assert "nobody watches there" in alone.report.notes[0]
    assert main(["verify", str(out.root), "--flown"]) == 0
    text = capsys.readouterr().out
    assert "tracks    cleared at" in text and "VERIFIED" in text
