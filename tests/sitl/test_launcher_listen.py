"""The SITL launcher says where the copters really listen, with a stand-in binary that binds
its SERIAL0 port (5760 + 10 * instance) on 127.0.0.1 or on every interface."""

import os
import socket
import subprocess
from pathlib import Path

import pytest

LAUNCHER = Path(__file__).resolve().parents[2] / "sitl_configs" / "ardupilot" / "launch_copters.sh"

FAKE = """
import os, socket, sys, time
instance = int(sys.argv[sys.argv.index("-I") + 1])
s = socket.socket()
s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
s.bind((os.environ["FAKE_SITL_BIND"], 5760 + 10 * instance))
s.listen()
time.sleep(60)
"""


def _free_instance() -> int:
    for instance in range(3000, 5000, 7):
        with socket.socket() as s:
            try:
                s.bind(("0.0.0.0", 5760 + 10 * instance))
            except OSError:
                continue
            return instance
    pytest.skip("no free TCP port for a stand-in SITL")


@pytest.mark.parametrize(
    ("bind", "said"),
    [("127.0.0.1", "note: SITL listens on 127.0.0.1 only"), ("0.0.0.0", "note: SITL listens on all interfaces")],
)
def test_launcher_says_where_sitl_listens(tmp_path, bind, said):
    fake = tmp_path / "fake_arducopter.py"
    fake.write_text(FAKE)
    env = {k: v for k, v in os.environ.items() if k != "ARDUPILOT_HOME"} | {"FAKE_SITL_BIND": bind}
    run_dir = tmp_path / "run"
    args = ["--home", "-35.36,149.16,584,0", "--binary", str(fake), "--run-dir", str(run_dir)]
    try:
        done = subprocess.run(
            [str(LAUNCHER), "1", *args, "--instance", str(_free_instance())],
            capture_output=True,
            text=True,
            env=env,
            timeout=30,
        )
    finally:
        subprocess.run([str(LAUNCHER), "stop", "--run-dir", str(run_dir)], capture_output=True, env=env, timeout=30)
    assert done.returncode == 0, done.stderr
    notes = [line for line in done.stderr.splitlines() if line.startswith("note: SITL listens")]
    assert len(notes) == 1 and notes[0].startswith(said)
