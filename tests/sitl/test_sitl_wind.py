"""A search flown on real ArduCopter SITL that wanders (wind 3 m/s, turbulence 1.5 m/s, a GPS
bias of ~0.2 m: `sitl_configs/ardupilot/wind-gps-noise.parm`) with the default robust plan,
judged where the drones really flew: the simulator's true positions (SIMSTATE)."""

from __future__ import annotations

import bisect
import json
import math
import statistics

from sitl_site import ORIGIN

from fleet.cli import main
from fleet.manager.journal import TrackKind, flown_tracks, read_journal
from fleet.sitl import WIND_GPS_NOISE
from planner.floors.catalogue import rack_hall
from planner.plan_file import read_plan


def _apart_m(records: list[dict]) -> list[float]:
    """For every true position of the checked search, its distance from the reported one last
    journaled before it."""
    reported = {t.drone: t for t in flown_tracks(records).tracks.tracks}
    out = []
    for track in flown_tracks(records, track=TrackKind.TRUE).tracks.tracks:
        r = reported[track.drone]
        for t, p in zip(track.t_s, track.xy):
            out.append(math.dist(p, r.xy[max(bisect.bisect_right(r.t_s, t) - 1, 0)]))
    return out


def test_team_in_wind_and_gps_error_clears_on_the_true_track(tmp_path, sitl, capsys):
    floor = tmp_path / "rack_hall.json"
    floor.write_text(json.dumps({"units": "m", **rack_hall().to_json()}))
    out = tmp_path / "out"
    assert main(["plan", str(floor), "-o", str(out), "--origin", ORIGIN, "--start", "1,1"]) == 0
    plan = read_plan(out / "plan.json")
    assert plan.position_error_m == 0.3 and len(plan.drones) == 2
    fleet = sitl([d.id for d in plan.drones], homes_dir=out / "missions", params=WIND_GPS_NOISE)
    vehicles = [a for t in fleet.targets for a in ("--vehicle", f"{t.drone}={t.connection}")]
    status = main(["run", str(out), *vehicles, "--end", "land", "--timeout", "240"])
    printed = capsys.readouterr().out
    assert status == 0 and "journal check: CLEARED" in printed, printed
    records = read_journal(out / "run.jsonl")
    apart = _apart_m(records)
    # the SIMSTATE stream was journaled all the search long, and the truth is not the estimate
    assert len(apart) > 100 and statistics.median(apart) > 0.1, (len(apart), statistics.median(apart or [0]))
    assert main(["verify", str(out / "run.jsonl"), "--track", "true"]) == 0, capsys.readouterr().out
