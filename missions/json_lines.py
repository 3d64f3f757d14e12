"""Our JSON files read (`read_json`) with the line numbers of their values, so errors in a
decoded document can name a line."""

from __future__ import annotations

import bisect
import json
import pathlib
import re
from typing import Any

from missions.errors import MissionInputError
from planner.floors import json_text

Path = tuple[str | int, ...]
_WS = " \t\r\n"
_decoder = json.JSONDecoder()


def read_json(path: pathlib.Path) -> tuple[Any, str]:
    """A JSON file's document and its text; MissionInputError naming the file (and the line)
    when it cannot be read, is not text or is not JSON."""
    try:
        text = path.read_text()
        return json_text.loads(text), text
    except OSError as exc:
        raise MissionInputError(f"cannot read: {exc.strerror}", source=str(path)) from None
    except UnicodeDecodeError as exc:
        raise MissionInputError(f"not text: {exc}", source=str(path)) from None
    except json.JSONDecodeError as exc:
        raise MissionInputError(
            f"not JSON: {exc.msg} (column {exc.colno})", source=str(path), line=exc.lineno
        ) from None


def value_lines(text: str) -> dict[Path, int]:
    """For valid JSON `text`: the 1-based line where each value starts, keyed by its path
    (object keys and array indexes from the root, which is `()`)."""
    newlines = [i for i, c in enumerate(text) if c == "\n"]
    out: dict[Path, int] = {}

    def skip(i: int) -> int:
        while text[i] in _WS:
            i += 1
        return i

    def value(i: int, path: Path) -> int:
        i = skip(i)
        out[path] = bisect.bisect_left(newlines, i) + 1
        opener = text[i]
        if opener not in "{[":
            return _decoder.raw_decode(text, i)[1]
        closer = "}" if opener == "{" else "]"
        i = skip(i + 1)
        n = 0
        while text[i] != closer:
            if opener == "{":
                key, i = json.decoder.scanstring(text, i + 1)  # type: ignore[attr-defined]  # public, not in typeshed
                i = value(skip(i) + 1, path + (key,))  # after the ':'
            else:
                i = value(i, path + (n,))
            n += 1
            i = skip(i)
            if text[i] == ",":
                i = skip(i + 1)
        return i + 1

    value(0, ())
    return out


def parse_path(field: str) -> Path:
    """'mission.items[2].params[4]' -> ('mission', 'items', 2, 'params', 4)."""
    return tuple(int(p[1:-1]) if p.startswith("[") else p for p in re.findall(r"\[\d+\]|[^.\[\]]+", field))


def line_of(lines: dict[Path, int], field: str) -> int | None:
    """The line of `field`, or of its nearest enclosing value that exists."""
    path = parse_path(field)
    while path not in lines and path:
        path = path[:-1]
    return lines.get(path)
