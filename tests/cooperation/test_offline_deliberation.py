"""The offline planner's help decisions taken by the protocol among simulated drones."""

import json

import pytest

from planner import catalogue
from planner.cooperation.deliberate import ProtocolDeliberation, write_deliberation
from planner.structures import floor_structures
from planner.cooperation.sweep import SweepFailed, sweep
from planner.cooperation.synchronise import synchronised_drones
from planner.cooperation.team_search import TeamGraph
from planner.plan_file import Plan
from planner.verifier import verify_plan


def test_the_protocol_picks_the_helper_and_logs_every_message(tmp_path):
    floor = catalogue.rack_hall()
    fs = floor_structures(floor, 0.3)
    team = ProtocolDeliberation(2)
    swept = sweep(TeamGraph(fs, strategy="sampled"), 2, 0, deliberate=team)
    assert [h.chosen.drone for h in swept.help] == [1]
    messages = [e for e in team.log if "type" in e]
    assert [e["type"] for e in messages] == ["RoleQuery", "RoleReply", "AssistanceRequest", "Offer", "Accept"]
    offer = messages[3]["content"]["cost"]
    assert offer["distance_m"] == pytest.approx(swept.help[0].chosen.distance_m, abs=1e-3)
    assert [e["t_s"] for e in messages] == sorted(e["t_s"] for e in messages)
    assert team.summary[0] == "team of 2:" and "d2 (idle) flies" in team.summary[1]
    plan = Plan(environment=floor, drones=synchronised_drones(fs, swept.starts, swept.moves))
    assert verify_plan(plan, seeds=(0, 1, 2)).cleared
    jsonl, text = write_deliberation(team.log, team.summary, tmp_path)
    lines = [json.loads(x) for x in jsonl.read_text().splitlines()]
    assert lines == team.log and text.read_text().startswith("team of 2:\nround 0")


def test_a_lone_drone_is_told_one_more_is_needed():
    fs = floor_structures(catalogue.rack_hall(), 0.3)
    team = ProtocolDeliberation(1)
    with pytest.raises(SweepFailed):
        sweep(TeamGraph(fs), 1, 0, deliberate=team)
    assert team.log[-1]["event"] == "drone needed"
    assert "one more drone is needed" in team.summary[-1]
