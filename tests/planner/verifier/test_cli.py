"""`fleet verify` end to end through fleet.cli.main: exit statuses, output, input errors."""

import json

import pytest
from verifier_helpers import (
    convex_room,
    l_corridor,
    plan,
    ring_two_drones,
    write,
    write_floor,
)

from fleet.cli import main
from planner.verifier import verify_plan
from planner.verifier.schedule import Timing, plan_tracks
from planner.verifier.tracks import TrackSet, tracks_to_json


def run(capsys, *argv):
    status = main(["verify", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_good_plan_exits_0_and_says_when(tmp_path, capsys):
    path = write(tmp_path, plan(l_corridor(), [(9.25, 0.75), (0.75, 0.75)]))
    status, out, _ = run(capsys, path, "--cell", "0.1")
    assert status == 0
    assert "VERIFIED" in out and "cleared at t = " in out and "only the nominal timing" in out


def test_default_cell_size_comes_from_the_floor(tmp_path, capsys):
    path = write(tmp_path, plan(l_corridor(), [(9.25, 0.75), (0.75, 0.75)]))
    status, out, _ = run(capsys, path)
    assert status == 0 and "cells of 0.05 m" in out


def test_bad_plan_exits_1_and_says_what_stays(tmp_path, capsys):
    path = write(tmp_path, plan(l_corridor(), [(9.25, 0.75), (3.0, 0.75)]))
    status, out, _ = run(capsys, path, "--cell", "0.1")
    assert status == 1
    assert "NOT cleared" in out and "m2 around (" in out and "NOT VERIFIED" in out


def test_seed_options_choose_the_timings(tmp_path, capsys):
    path = write(tmp_path, ring_two_drones(guard_waits_for=1))
    status, out, _ = run(capsys, path, "--cell", "0.1", "--seeds", "0")
    assert status == 0 and out.count("cleared at") == 1  # the nominal timing alone misses it
    status, out, _ = run(capsys, path, "--cell", "0.1", "--seeds", "2", "--seed", "3", "--json")
    report = json.loads(out)
    assert [t["name"] for t in report["timings"]] == ["nominal", "seed 3", "seed 4"]
    assert status == 1 and report["cleared"] is False
    assert report["timings"][1]["contaminated_area_m2"] > 0


def test_floor_option_checks_against_another_floor(tmp_path, capsys):
    path = write(tmp_path, plan(convex_room(), [(4.0, 1.0)]))
    bigger = write_floor(tmp_path, l_corridor())  # (4, 1) does not see its second leg
    assert run(capsys, path, "--cell", "0.1")[0] == 0
    status, out, _ = run(capsys, path, "--cell", "0.1", "--floor", bigger)
    assert status == 1 and "NOT cleared" in out


def test_deadlock_exits_1_and_names_the_cycle(tmp_path, capsys):
    p = plan(convex_room(), [(1, 1, [("d2", 1)]), (5, 1)], [(1, 3, [("d1", 1)]), (5, 3)])
    status, out, _ = run(capsys, write(tmp_path, p), "--cell", "0.1")
    assert status == 1
    assert "deadlock" in out and "(d1, 1)" in out and "(d2, 1)" in out


def _tracks_file(tmp_path, p, timing=None):
    flown = TrackSet(p.environment, plan_tracks(p, timing or Timing("nominal")))
    path = tmp_path / "tracks.json"
    path.write_text(json.dumps(tracks_to_json(flown)))
    return str(path)


def test_tracks_file_is_verified_as_flown(tmp_path, capsys):
    good = _tracks_file(tmp_path, plan(l_corridor(), [(9.25, 0.75), (0.75, 0.75)]))
    status, out, _ = run(capsys, good, "--cell", "0.1")
    assert status == 0 and "tracks" in out
    # Flying a seeded timing and verifying the log agrees with that timing's verdict.
    early = ring_two_drones(guard_waits_for=1)
    verdicts = {t.seed: t.cleared for t in verify_plan(early, cell_m=0.1).timings if t.seed is not None}
    assert set(verdicts.values()) == {True, False}
    for seed, cleared in verdicts.items():
        status, _, _ = run(capsys, _tracks_file(tmp_path, early, Timing("flown", seed)), "--cell", "0.1")
        assert status == (0 if cleared else 1)


def test_closest_approach_of_the_drones_is_reported_for_plans_and_tracks(tmp_path, capsys):
    """ring_two_drones: both start on (1, 1); as flown in the nominal timing they are 0 m
    apart at t = 0, which a team of real copters must never be."""
    p = ring_two_drones(guard_waits_for=2)
    status, out, _ = run(capsys, write(tmp_path, p), "--cell", "0.1")
    assert "closest approach: d1 and d2 0.00 m apart at t = 0.00 s (nominal timing)" in out
    status, out, _ = run(capsys, _tracks_file(tmp_path, p), "--cell", "0.1")
    assert "closest approach: d1 and d2 0.00 m apart at t = 0.00 s\n" in out


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "cannot read plan"),
        ("{not json", "cannot read plan"),
        ('{"format": "something/1"}', "not a pursuit-plan/1 file"),
        ('{"format": "pursuit-plan/1", "environment": {"outer": [[0, 0], [1, 0], [1, 1]]}}', "malformed"),
        (
            (
                '{"format": "pursuit-tracks/1", "environment": {"outer": [[0, 0], [4, 0], [4, 4], [0, 4]]},'
                ' "drones": [{"id": "d1", "track": [[1, 1, 1], [0, 2, 2]]}]}'
            ),
            "times must increase",
        ),
        (
            (
                '{"format": "pursuit-tracks/1", "environment": {"outer": [[0, 0], [4, 0], [4, 4], [0, 4]]},'
                ' "drones": [{"id": "d1", "track": [[0, 1]]}]}'
            ),
            "expected finite [t_s, x, y]",
        ),
        (
            (
                '{"format": "pursuit-tracks/1", "environment": {"outer": [[0, 0], [4, 4], [4, 0], [0, 4]]},'
                ' "drones": [{"id": "d1", "track": [[0, 1, 1]]}]}'
            ),
            "not a valid polygon",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "in.json"
    if content is not None:
        path.write_text(content)
    status, out, err = run(capsys, str(path))
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("fleet verify: error: ") and message in err


@pytest.mark.parametrize(
    "option", [["--cell", "-1"], ["--cell", "0.0001"], ["--seeds", "-1"], ["--floor", "/nonexistent/floor.json"]]
)
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, option):
    path = write(tmp_path, plan(convex_room(), [(1.0, 1.0)]))
    status, _, err = run(capsys, path, *option)
    assert status == 2 and err.count("\n") == 1 and "error" in err
