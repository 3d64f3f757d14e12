"""Damaged journals: a torn last line (the manager killed mid-write), a garbage line or a
missing header get one clear line from `fleet verify`, `fleet tracks` and a resuming
`fleet run`; a run resumed after a torn last line appends on a line of its own."""

from __future__ import annotations

import re

import pytest
from test_tracks_cli import D1, D2, write_run

from fleet.cli import main
from fleet.errors import FleetInputError
from fleet.manager.journal import Journal, read_checkable, read_journal


def _torn(run):
    text = run.read_text()
    run.write_text(text + text.splitlines()[-1][:17])  # half a record, no newline


def test_torn_last_line_is_dropped_by_verify_and_tracks(tmp_path, capsys):
    run = tmp_path / "run.jsonl"
    write_run(run, D1, D2)
    _torn(run)
    assert main(["verify", str(run), "--cell", "0.5"]) == 0
    assert main(["tracks", str(run), "-o", str(tmp_path / "tracks.json")]) == 0


def test_appending_after_a_torn_line_starts_a_line_of_its_own(tmp_path):
    run = tmp_path / "run.jsonl"
    write_run(run, D1, D2)
    whole = read_journal(run)
    _torn(run)
    with Journal(run) as j:  # what a resuming fleet run opens
        j.write("info", 999.0, what="resumed")
    records = read_journal(run)
    assert records[:-1] == whole and records[-1]["what"] == "resumed"
    assert read_checkable(run).tracks  # and it still reads as what was flown


@pytest.mark.parametrize(
    ("damage", "problem"),
    [
        (lambda lines: lines[:3] + ["garbage {"] + lines[3:], "run.jsonl:4: bad journal line"),
        (lambda lines: lines[1:], "not a labyrinth-run-journal/1 file (its first line must be the run record)"),
        (lambda lines: lines[:2] + ['{"t": 5}'] + lines[2:], "run.jsonl:3: bad journal line: not a journal record"),
    ],
    ids=["garbage line", "missing header", "record without kind"],
)
def test_damaged_journal_one_line_exit_2(tmp_path, capsys, damage, problem):
    run = tmp_path / "run.jsonl"
    write_run(run, D1, D2)
    run.write_text("\n".join(damage(run.read_text().splitlines())) + "\n")
    for args in (["verify", str(run)], ["tracks", str(run), "-o", str(tmp_path / "t.json")]):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and problem in err, err
    with pytest.raises(FleetInputError, match=re.escape(problem.split(":")[-1].strip())):
        read_journal(run)  # what a resuming fleet run reads first
