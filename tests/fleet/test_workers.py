"""Where independent tasks run: worker processes and a Dask cluster give the plans that this
process gives; `fleet --help` imports no command; progress bars only on a terminal."""

import io
import subprocess
import sys

import pytest

from fleet.cli import COMMANDS, build_parser, main
from fleet.progress import ProgressBars
from fleet.workers import Workers
from planner.errors import PlanningTimeout
from planner.floors.generated import corridor_office
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan


def _square(x: int) -> int:
    return x * x


def test_worker_processes_map_like_map():
    with Workers(2) as pool:
        assert pool.map(_square, range(7)) == [x * x for x in range(7)]


def test_plans_on_worker_processes_are_the_plans_made_here():
    floor = corridor_office(16)
    here = make_plan(floor, PlanOptions(time_limit_s=600))
    with Workers(2) as pool:
        there = make_plan(floor, PlanOptions(time_limit_s=600), mapper=pool.map)
        assert verify_plan(there.plan, mapper=pool.map).cleared
    assert there.plan.drones == here.plan.drones


def test_label_maps_computed_ahead_on_workers_are_the_lazy_ones():
    """From every start the search needs every G_v edge's map: worker processes compute them
    ahead, from the shadows they are sent, and give the maps (and plan) computed here."""
    from pathlib import Path

    from planner.budget import Budget
    from planner.composed.structures import floor_structures
    from planner.floors.floorplan import load_floor
    from planner.search.surveillance import SurveillanceGraph
    from planner.single_drone import plan_exact

    house = Path(__file__).resolve().parents[2] / "examples" / "houseexpo" / "1dfb7bd5d9a447175a9719096fbacea7.json"
    floor = load_floor(house)
    fs = floor_structures(floor, 0.3, None)
    here, ahead = SurveillanceGraph(fs.space, fs.gv), SurveillanceGraph(fs.space, fs.gv)
    with Workers(2) as pool:
        ahead.prefetch_relations(pool.map)
        assert len(ahead.relations) == 2 * fs.gv.number_of_edges() > 40
        assert all(ahead.relations[(u, v)] == here.relation(u, v) for u, v in ahead.relations)
        assert plan_exact(floor, mapper=pool.map).waypoints == plan_exact(floor).waypoints
        late = SurveillanceGraph(fs.space, fs.gv, shadows=dict(here.shadows), budget=Budget(lambda: 1.0, 0.5, 30.0))
        with pytest.raises(PlanningTimeout, match="30 s"):  # the workers keep to the time left
            late.prefetch_relations(pool.map)


def test_a_dask_cluster_on_loopback_plans_and_verifies():
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        floor = corridor_office(8)
        with Workers(scheduler=cluster.scheduler_address) as pool:
            assert pool.map(_square, [2, 3]) == [4, 9]
            outcome = make_plan(floor, PlanOptions(time_limit_s=600), mapper=pool.map)
            assert verify_plan(outcome.plan, mapper=pool.map).cleared
    assert outcome.plan.drones == make_plan(floor, PlanOptions(time_limit_s=600)).plan.drones


def test_an_unreachable_scheduler_is_one_line_exit_2(tmp_path, capsys):
    pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    floor = tmp_path / "f.json"
    floor.write_text('{"units": "m", "outer": [[0, 0], [4, 0], [4, 3], [0, 3]]}')
    code = main(["plan", str(floor), "-o", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Dask scheduler" in err[0]


def test_bad_worker_count_is_refused():
    with pytest.raises(Exception, match="--workers"):
        Workers(0)


def test_fleet_help_imports_no_command():
    code = (
        "import sys\nfrom fleet import cli\ntry:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in sys.modules if m.startswith(('fleet.commands.', 'matplotlib', 'planner.planning', "
        "'pymavlink', 'shapely'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_every_command_registers_with_its_summary():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert list(sub.choices) == list(COMMANDS)
    for name, summary in COMMANDS.items():
        assert sub._choices_actions[list(COMMANDS).index(name)].help == summary
    assert build_parser("plan").parse_args(["plan", "f.json", "-o", "x", "--workers", "2", "--quiet"]).workers == 2


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_shows_on_a_terminal_only_and_not_when_quiet():
    tty, pipe, quiet = _Terminal(), io.StringIO(), _Terminal()
    for stream, enabled in ((tty, True), (pipe, True), (quiet, False)):
        bars = ProgressBars(enabled, stream, delay_s=0.0)
        for done in range(0, 11, 5):
            bars("rooms cleared", done, 10)
        bars.close()
    assert "rooms cleared" in tty.getvalue() and "10/10" in tty.getvalue()
    assert pipe.getvalue() == "" and quiet.getvalue() == ""
