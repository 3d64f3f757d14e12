"""The CLI's options read alike across commands: names, defaults shown, one-line errors."""

import json

import pytest

from fleet.cli import build_parser, main
from fleet.manager.live import RunOptions
from fleet.manager.run_state import RunConfig
from missions.errors import MissionInputError
from missions.mission import End
from planner.floors.catalogue import convex_room


def _sub(name: str):
    parser = build_parser(name)
    return next(a for a in parser._actions if a.dest == "command").choices[name]


def _help(name: str) -> str:
    return " ".join(_sub(name).format_help().split())


def _room(tmp_path, *, units: bool = True):
    path = tmp_path / "room.json"
    path.write_text(json.dumps({**({"units": "m"} if units else {}), **convex_room().to_json()}))
    return path


def test_fleet_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == "fleet 0.1.0"


@pytest.mark.parametrize("command", ["plan", "missions", "tracks", "run", "demo", "view"])
def test_every_command_that_writes_takes_dash_o_out(command):
    out = next(a for a in _sub(command)._actions if a.dest == "out")
    assert out.option_strings == ["-o", "--out"]


@pytest.mark.parametrize(
    ("command", "old", "first"),
    [
        ("missions", "--outdir", ["plan.json"]),
        ("tracks", "--output", ["run.jsonl"]),
        ("view", "--export", ["out"]),
        ("sim", "--out", []),
    ],
)
def test_old_output_spellings_still_parse_but_are_hidden(command, old, first, capsys):
    args = build_parser(command).parse_args([command, *first, old, "udp:127.0.0.1:14550"])
    assert str(args.udp_out if command == "sim" else args.out) == "udp:127.0.0.1:14550"
    assert f"note: {old} is now" in capsys.readouterr().err
    assert old + " " not in _help(command)


def test_sim_stream_option_is_udp_out_not_an_output_folder():
    assert "--udp-out udp:HOST:PORT" in _help("sim")


def test_end_defaults_are_safe_indoors_and_shown():
    # the run's end: land where each drone is (rtl flies straight home, through walls indoors)
    assert build_parser("run").parse_args(["run", "out"]).end == "land"
    assert RunOptions().end is End.LAND and RunConfig(altitude_m=2.0).end is End.LAND
    assert "(default land)" in _help("run")
    # a mission's end: hold where the plan leaves the drone (a guard stays put) until the run ends
    assert build_parser("missions").parse_args(["missions", "p.json", "-o", "x"]).end == "hold"
    assert "hold (default:" in _help("missions")
    assert "(as fleet missions --end hold, its default)" in _help("plan")  # plan --origin writes them so


def test_plan_firmware_default_is_shown():
    assert "(default ardupilot;" in _help("plan")


def test_option_errors_name_the_option_without_field():
    assert str(MissionInputError("give one", field="--vehicle")) == "--vehicle: give one"
    assert str(MissionInputError("bad", field="units", source="f.json", line=3)) == "f.json:3: field units: bad"
    assert str(MissionInputError("--sysid needs --connect", field="--sysid")) == "--sysid needs --connect"
    assert str(MissionInputError("give --vehicle ID=CONN", field="--vehicle")) == "give --vehicle ID=CONN"


def test_upload_without_vehicles_is_one_line_naming_the_options(tmp_path, capsys):
    assert main(["upload", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == "fleet upload: error: give --vehicle ID=CONNECTION per drone, or --connect with --sysid\n"


def test_bad_origin_is_one_line_naming_the_option(tmp_path, capsys):
    assert main(["inspect", str(_room(tmp_path)), "--origin", "47.39"]) == 2
    err = capsys.readouterr().err
    assert err == "fleet inspect: error: --origin: expected LAT,LON[,ALT] in degrees and metres, got '47.39'\n"


def test_a_floor_without_units_is_said_to_be_read_as_metres(tmp_path, capsys):
    assert main(["inspect", str(_room(tmp_path, units=False))]) == 0
    assert 'no "units": coordinates read as metres' in capsys.readouterr().err
    assert main(["inspect", str(_room(tmp_path))]) == 0
    assert "units" not in capsys.readouterr().err


def test_verify_an_outdir_checks_its_plan(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", str(_room(tmp_path)), "-o", str(out), "--drones", "1", "-q"]) == 0
    capsys.readouterr()
    assert main(["verify", str(out), "--seeds", "0"]) == 0
    captured = capsys.readouterr()
    assert "VERIFIED" in captured.out and f"verifying its plan, {out / 'plan.json'}" in captured.err


def test_verify_a_folder_without_a_plan_is_one_line(tmp_path, capsys):
    assert main(["verify", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Errno" not in err and "a folder without plan.json" in err


def test_run_takes_the_replan_time_limit(tmp_path, capsys):
    from fleet.commands.run import options_from_args

    args = _sub("run").parse_args([str(tmp_path), "--vehicle", "d1=tcp:127.0.0.1:5760", "--replan-time-limit", "120"])
    assert options_from_args(args).replan_time_limit_s == 120.0
    default = _sub("run").parse_args([str(tmp_path), "--vehicle", "d1=tcp:127.0.0.1:5760"])
    assert options_from_args(default).replan_time_limit_s == RunOptions().replan_time_limit_s
    assert "re-plan may take" in _help("run") and "(default 60)" in _help("run")
    assert main(["run", str(tmp_path), "--vehicle", "d1=tcp:127.0.0.1:5760", "--replan-time-limit", "0"]) == 2
    assert capsys.readouterr().err.strip().endswith("--replan-time-limit must be positive")
