import json

from missions.json_lines import line_of, parse_path, value_lines


def test_lines_of_every_value():
    doc = {"a": 1, "b": [True, {"c": "x,]}", "d": [None, 2.5e-3]}], "e": {}, "f": []}
    for indent in (None, 1, 4):
        text = json.dumps(doc, indent=indent)
        lines = value_lines(text)
        rows = text.splitlines()
        assert lines[()] == 1
        for path, value in [
            (("a",), 1),
            (("b", 1, "c"), "x,]}"),
            (("b", 1, "d", 1), 2.5e-3),
            (("b", 0), True),
            (("e",), {}),
            (("f",), []),
        ]:
            assert json.dumps(value) in rows[lines[path] - 1]
        assert len(lines) == 11


def test_paths_and_nearest_enclosing_line():
    assert parse_path("mission.items[12].params[4]") == ("mission", "items", 12, "params", 4)
    lines = value_lines('{\n "m": {\n  "items": [\n   1,\n   2\n  ]\n }\n}')
    assert line_of(lines, "m.items[1]") == 5
    assert line_of(lines, "m.items[7].params") == 3
    assert line_of(lines, "m.missing") == 2


def test_read_json_names_the_file_and_the_line(tmp_path):
    import pytest

    from missions.errors import MissionInputError
    from missions.json_lines import read_json

    good = tmp_path / "good.json"
    good.write_text('{"a": [1, 2]}\n')
    assert read_json(good) == ({"a": [1, 2]}, '{"a": [1, 2]}\n')
    bad = tmp_path / "bad.json"
    bad.write_text('{\n  "a": 1,\n  "b": }\n')
    with pytest.raises(MissionInputError, match=rf"^{bad}:3: not JSON: Expecting value \(column 8\)$"):
        read_json(bad)
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe{}")
    with pytest.raises(MissionInputError, match=rf"^{binary}: not text"):
        read_json(binary)
    with pytest.raises(MissionInputError, match=r"missing\.json: cannot read: No such file"):
        read_json(tmp_path / "missing.json")
