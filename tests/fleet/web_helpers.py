"""HTTP helpers for the web view's tests (stdlib only: the server under test is the real one)."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request


def get(url: str, headers: dict | None = None) -> tuple[int, dict]:
    req = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def download(url: str, headers: dict | None = None) -> tuple[int, bytes, str]:
    """A GET's status, body and Content-Disposition."""
    req = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, resp.read(), resp.headers.get("Content-Disposition", "")
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read(), ""


def post(base: str, command: str, token: str | None, headers: dict | None = None) -> tuple[int, dict]:
    h = {"Content-Type": "application/json", **(headers or {})}
    if token is not None:
        h["X-Labyrinth-Token"] = token
    req = urllib.request.Request(base + "api/command", data=json.dumps({"command": command}).encode(), headers=h)
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def wait_for(predicate, timeout_s: float = 20.0, what: str = "the condition"):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def sse_messages(url: str, count: int, timeout_s: float = 10.0) -> list[tuple[str, dict]]:
    """The first `count` Server-Sent Events of `url` as (event, data)."""
    out: list[tuple[str, dict]] = []
    with urllib.request.urlopen(url, timeout=timeout_s) as resp:
        assert resp.headers["Content-Type"].startswith("text/event-stream")
        event = None
        for raw in resp:
            line = raw.decode().rstrip("\n")
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: "):
                out.append((event, json.loads(line[6:])))
                if len(out) >= count:
                    return out
    return out
