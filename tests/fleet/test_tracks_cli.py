"""`fleet tracks` and `fleet verify` on a journal: a flown run written in code, through the
real journal writer, then read back by the CLI."""

from __future__ import annotations

import json

from fleet_helpers import ring_plan

from fleet.cli import main
from fleet.manager.events import LinkLost, Note, Position
from fleet.manager.journal import FORMAT, Journal, read_checkable


def write_run(path, d1_route, d2_route, *, lose_d1_at=None, start=100.0):
    """A journal as `fleet run` writes it, with the two drones' positions at 1 s steps."""
    plan = ring_plan()
    with Journal(path) as j:
        j.write(
            "run",
            start,
            format=FORMAT,
            environment=plan.environment.to_json(),
            sensor_range_m=None,
            vehicles={"d1": {}, "d2": {}},
        )
        j.write("event", start - 1, event=Position("d1", *d1_route[0], 3.0).to_json())
        j.write("event", start - 1, event=Position("d2", *d2_route[0], 3.0).to_json())
        j.write("note", start, note=Note("search started").to_json())
        for k in range(1, max(len(d1_route), len(d2_route))):
            t = start + k
            if lose_d1_at is not None and k == lose_d1_at:
                j.write("event", t, event=LinkLost("d1").to_json())
            for drone, route in (("d1", d1_route), ("d2", d2_route)):
                if k < len(route):
                    j.write("event", t, event=Position(drone, *route[k], 3.0).to_json())
        j.write("note", start + k, note=Note("search complete").to_json())


def line(a, b, n):
    return [(a[0] + (b[0] - a[0]) * i / n, a[1] + (b[1] - a[1]) * i / n) for i in range(n + 1)]


D1 = line((4, 4), (36, 4), 8) + line((36, 4), (36, 36), 8)[1:]
D2 = [(4, 4)] * len(D1) + line((4, 4), (20, 4), 4)[1:]


def test_tracks_export_is_pursuit_tracks_from_the_search_start(tmp_path, capsys):
    run = tmp_path / "run.jsonl"
    write_run(run, D1, D2)
    out = tmp_path / "tracks.json"
    assert main(["tracks", str(run), "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["format"] == "pursuit-tracks/1" and data["units"] == "m"
    d1 = next(d for d in data["drones"] if d["id"] == "d1")["track"]
    assert d1[0] == [0.0, 4, 4] and d1[-1] == [16.0, 36, 36]
    assert "2 drones" in capsys.readouterr().out
    assert main(["verify", str(out), "--cell", "0.5"]) == 0


def test_verify_reads_the_journal_itself(tmp_path, capsys):
    run = tmp_path / "run.jsonl"
    write_run(run, D1, D2)
    assert main(["verify", str(run), "--cell", "0.5"]) == 0
    assert "CLEARED" in capsys.readouterr().out.upper()


def test_a_drone_lost_midway_leaves_contamination(tmp_path):
    run = tmp_path / "run.jsonl"
    write_run(run, D1, D2, lose_d1_at=10)
    tracks = read_checkable(run)
    d1 = next(t for t in tracks.tracks if t.drone == "d1")
    assert d1.t_s[-1] == 9.0  # nothing after it was lost
    assert main(["verify", str(run), "--cell", "0.5"]) == 1


def test_bad_journal_is_one_line_exit_2(tmp_path, capsys):
    run = tmp_path / "run.jsonl"
    run.write_text('{"t": 1, "kind": "run", "format": "labyrinth-run-journal/1"}\nnot json\n{"t": 2}\n')
    assert main(["tracks", str(run), "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "run.jsonl:2" in err and len(err.strip().splitlines()) == 1
