"""Real ArduCopter SITL instances, started and stopped through the project's launcher
(`sitl_configs/ardupilot/launch_copters.sh`): for `fleet demo --sitl`, the SITL tests and
`benchmarks/fleet_run.py --sitl`.

    home = find_ardupilot()                       # ArduPilot checkout, or SitlUnavailable
    with SitlFleet.launch(home, outdir / "missions", ["d1", "d2"], run_dir, speedup=5) as sitl:
        sitl.targets                              # Target(drone, "tcp:127.0.0.1:PORT") each
        sitl.kill("d1")                           # the autopilot process dies (a lost drone)

The instances get the first free block of SITL instance numbers from `first_instance` on (each
uses TCP 5760+10*I..5763+10*I and UDP 5501+10*I), so runs on a shared host do not collide.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from fleet.errors import FleetError
from missions.upload import Target

LAUNCHER = Path("sitl_configs") / "ardupilot" / "launch_copters.sh"
# SITL that wanders: wind, turbulence and a GPS bias (a `launch(params=...)` file)
WIND_GPS_NOISE = Path(__file__).resolve().parents[1] / "sitl_configs" / "ardupilot" / "wind-gps-noise.parm"
BINARY = Path("build") / "sitl" / "bin" / "arducopter"
SHARED = Path("..") / "shared" / "sitl" / "ardupilot"  # next to a checkout (CI has it)
FIRST_INSTANCE = 100  # far above the instances people start by hand (0, 1, 2 ...)
_VEHICLE = re.compile(r"--vehicle (\S+)=(\S+)")
_TAKEN: set[int] = set()  # instances this process started (their ports may not be bound yet)


class SitlUnavailable(FleetError):
    """No ArduCopter SITL binary or no launcher here."""

    exit_code = 2


def _roots() -> list[Path]:
    """Where a checkout may be: the working directory, and the one this package sits in."""
    return [Path.cwd(), Path(__file__).resolve().parents[1]]


def find_ardupilot() -> Path:
    """The ArduPilot folder holding a built SITL copter: $ARDUPILOT_HOME, else ../shared/sitl/
    ardupilot next to a checkout; SitlUnavailable (one line, with where it looked) otherwise."""
    env = os.environ.get("ARDUPILOT_HOME")
    places = [Path(env)] if env else [(root / SHARED).resolve() for root in _roots()]
    for place in places:
        if (place / BINARY).is_file():
            return place.resolve()
    looked = ", ".join(str(p / BINARY) for p in places)
    raise SitlUnavailable(
        f"no ArduCopter SITL binary ({looked}): build one (./waf configure --board sitl && ./waf copter) "
        "and set ARDUPILOT_HOME"
    )


def find_launcher() -> Path:
    for root in _roots():
        if (root / LAUNCHER).is_file():
            return (root / LAUNCHER).resolve()
    raise SitlUnavailable(f"no {LAUNCHER} here: run from a Labyrinth checkout")


def _free(instance: int) -> bool:
    ports = [(socket.SOCK_STREAM, 5760 + 10 * instance + k) for k in (0, 2, 3)]
    ports.append((socket.SOCK_DGRAM, 5501 + 10 * instance))
    for kind, port in ports:
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                return False
    return True


def free_instances(count: int, first: int = FIRST_INSTANCE) -> int:
    """The first instance number from `first` on with `count` free instances in a row."""
    k = first
    while 5763 + 10 * (k + count) <= 65535:
        if all(k + i not in _TAKEN and _free(k + i) for i in range(count)):
            return k
        k += 1
    raise SitlUnavailable(f"no {count} free SITL instances from {first} on")


@dataclass
class SitlFleet:
    """SITL copters started by the launcher into `run_dir`, one per drone."""

    launcher: Path
    run_dir: Path
    targets: list[Target]
    output: str
    instances: range

    @classmethod
    def launch(
        cls,
        ardupilot: Path,
        drones: Sequence[str],
        run_dir: Path,
        *,
        home: str,
        homes_dir: Path | None = None,
        speedup: float = 5.0,
        first_instance: int = FIRST_INSTANCE,
        params: Path | None = None,
    ) -> SitlFleet:
        """Starts one copter per drone (homes: row 0 of `homes_dir/<drone>.waypoints`, else
        `home` "LAT,LON,ALT,HDG"; `params`: a parameter file loaded after Labyrinth's, e.g.
        `WIND_GPS_NOISE`), and returns at once: the copters boot meanwhile."""
        launcher = find_launcher()
        instance = free_instances(len(drones), first_instance)
        instances = range(instance, instance + len(drones))
        _TAKEN.update(instances)
        args = [str(len(drones)), "--home", home, "--ids", ",".join(drones), "--run-dir", str(run_dir)]
        args += ["--speedup", f"{speedup:g}", "--instance", str(instance)]
        if homes_dir is not None:
            args += ["--homes", str(homes_dir)]
        if params is not None:
            args += ["--params", str(params)]
        env = dict(os.environ, ARDUPILOT_HOME=str(ardupilot))
        done = subprocess.run(["bash", str(launcher), *args], capture_output=True, text=True, env=env, timeout=60)
        fleet = cls(launcher, Path(run_dir), [], done.stdout + done.stderr, instances)
        if done.returncode != 0:
            fleet.stop()
            raise SitlUnavailable(f"the SITL launcher failed: {done.stderr.strip().splitlines()[-1:]}")
        fleet.targets = [Target(d, c) for d, c in _VEHICLE.findall(done.stdout.splitlines()[-1])]
        return fleet

    def pid(self, drone: str) -> int:
        """The process id of `drone`'s copter."""
        i = [t.drone for t in self.targets].index(drone)
        return int((self.run_dir / f"copter-{i}" / "pid").read_text())

    def kill(self, drone: str) -> None:
        """`drone`'s autopilot process dies at once (SIGKILL), as a crashed flight controller."""
        pid = self.pid(drone)
        try:
            os.killpg(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def stop(self) -> None:
        """Stops every copter the launcher started (by the process ids it recorded)."""
        subprocess.run(
            ["bash", str(self.launcher), "stop", "--run-dir", str(self.run_dir)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        _TAKEN.difference_update(self.instances)

    def __enter__(self) -> SitlFleet:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
