"""JSON text from users' files with bounded nesting: `loads` refuses a document nested deeper
than any of our formats needs (a floor, a plan, a journal line, a mission) as invalid JSON,
before the parser or the code reading the result runs out of stack."""

from __future__ import annotations

import json
import re
from typing import Any

import numpy as np

MAX_DEPTH = 64
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
_OPEN = np.array([ord("["), ord("{")], dtype=np.uint32)
_CLOSE = np.array([ord("]"), ord("}")], dtype=np.uint32)


def loads(text: str) -> Any:
    """`json.loads`; json.JSONDecodeError (a ValueError) also for nesting deeper than MAX_DEPTH."""
    _check_depth(text)
    try:
        return json.loads(text)
    except RecursionError:
        raise json.JSONDecodeError(f"nested more than {MAX_DEPTH} levels deep", text, 0) from None


def _check_depth(text: str) -> None:
    if text.count("[") + text.count("{") <= MAX_DEPTH:
        return
    # Brackets inside strings do not nest: blank the strings out, keeping every position.
    blank = _STRING.sub(lambda m: '"' + " " * (len(m.group()) - 2) + '"', text)
    codes = np.frombuffer(blank.encode("utf-32-le"), dtype=np.uint32)
    depth = np.cumsum(np.isin(codes, _OPEN).astype(np.int64) - np.isin(codes, _CLOSE))
    deep = np.flatnonzero(depth > MAX_DEPTH)
    if len(deep):
        raise json.JSONDecodeError(f"nested more than {MAX_DEPTH} levels deep", text, int(deep[0]))
