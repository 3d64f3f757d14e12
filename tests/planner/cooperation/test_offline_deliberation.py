"""The offline planner's help decisions taken by the protocol among simulated drones."""

import json
from pathlib import Path

import pytest

from planner.composed.structures import floor_structures
from planner.cooperation.deliberate import ProtocolDeliberation, write_deliberation
from planner.cooperation.methods.sweeps import widest_view
from planner.cooperation.sweep import SweepFailed, sweep
from planner.cooperation.synchronise import synchronised_drones
from planner.cooperation.team_search import TeamGraph
from planner.floors import catalogue
from planner.floors.floorplan import load_floor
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


OFFICE = Path(__file__).resolve().parent / "data" / "office-1-06.json"


def test_all_stuck_is_resolved_by_a_guard_giving_up_its_task():
    """The explorer's only teammate guards a post it cannot leave without recontaminating: it
    is stuck, so the explorer's request finds nobody; as the last one stuck it calls for a
    give-up, the guard gives its task up (its areas count as recontaminated), is idle, and is
    asked again. The sweep goes on and the plan still clears."""
    floor = load_floor(OFFICE)
    fs = floor_structures(floor, 0.3)
    team = ProtocolDeliberation(2)
    swept = sweep(TeamGraph(fs), 2, widest_view(fs), deliberate=team, convoy=False)
    types = [e.get("type") for e in team.log]
    call = types.index("GiveUpCall")
    assert types[call + 1 : call + 3] == ["Offer", "Accept"]  # the stuck guard offers to give up, accepted
    offer = team.log[call + 1]["content"]
    assert offer["recontaminates"], "giving up names the areas that become contaminated again"
    assert "RoleQuery" in types[call + 3 :] and "AssistanceRequest" in types[call + 3 :]  # asked again, now idle
    assert any("gives up its post" in line for line in team.summary)
    plan = Plan(environment=floor, drones=synchronised_drones(fs, swept.starts, swept.moves))
    assert verify_plan(plan, seeds=(0, 1, 2)).cleared


def test_a_loop_of_give_ups_is_detected_and_answered_with_one_more_drone():
    """On the rack hall with two drones the guard gives up one area to clear another, then would
    have to give that one up again: the protocol sees the loop, one more drone is needed, and
    three drones finish."""
    floor = catalogue.rack_hall()
    fs = floor_structures(floor, 0.3)
    team = ProtocolDeliberation(2)
    with pytest.raises(SweepFailed):
        sweep(TeamGraph(fs), 2, widest_view(fs), deliberate=team, convoy=True)
    reasons = [e.get("reason", "") for e in team.log if e.get("event") == "drone needed"]
    assert reasons and "loop" in reasons[-1]
    bigger = ProtocolDeliberation(3)
    swept = sweep(TeamGraph(fs), 3, widest_view(fs), deliberate=bigger, convoy=True)
    plan = Plan(environment=floor, drones=synchronised_drones(fs, swept.starts, swept.moves))
    assert verify_plan(plan, seeds=(0, 1, 2)).cleared
