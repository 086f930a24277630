"""Software in the loop: `fcctl drive` against `fcctl robot-sim`, two processes on loopback UDP.

The whole chain of a real cell on one machine (issue 10, requirements 8 and 9): robot-sim is
the robot controller (its packets every 4 or 12 ms, its interpolation and servo, the arm,
sensor, tool and contact of the plant) and, with `sensor="netft"`, the sensor too (an ATI Net
F/T streaming RDT); drive is fcctl's controller and its answering process. The drive starts
first and listens; once its port is bound the robot starts sending. The robot runs a little
longer than the drive (`ROBOT_EXTRA`), as a robot program outlives the correction it hosts,
and stops when the drive's answers stop.

Used by the acceptance benchmark (benchmarks/bench_drive.py), the tests
(tests/experiment/test_drive.py) and the CI smoke run. `via` and `sensor_via` put something
between the two (the lossy proxy of the fault tests): they get the address a stream goes to
and give the address to send it to instead.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fcctl.config.interface import InterfaceConfig
from fcctl.config.safety import SafetyConfig

#: The Net F/T calibration of the SIL runs (counts per N and per N m; any will do, both ends
#: read it from the same config).
CALIBRATION = (
    "drive.netft.counts_per_force=1000000",
    "drive.netft.counts_per_torque=1000000",
)

#: How much longer the robot runs than the drive's task.duration [s].
ROBOT_EXTRA = 0.5

#: Robot cycles of the sensor watchdog with robot-sim as the Net F/T. robot-sim streams one
#: record per robot cycle (83 Hz at 12 ms), where a real Net F/T streams at up to 7 kHz: the
#: default `safety.sensor_timeout` of 30 ms is 2.5 of its records at 12 ms, and one record
#: delayed by a stalled robot simulation on a loaded machine (seen in CI: 38 ms) stops the
#: drive. The SIL gives the watchdog at least this many records (48 ms at 12 ms; at 4 ms the
#: default stands). A virtual or replayed sensor is read by the controller, once a controller
#: cycle (T0, 10 ms by default), and its readings reach the answering process with the
#: segments: the default is three of them, and one controller cycle stalled by about 25 ms
#: (seen once in a full test run) stops the drive. The SIL gives those the same four (40 ms).
SENSOR_RECORDS = 4

Address = tuple[str, int]


@dataclass
class SilRun:
    """Both processes' results.

    Attributes:
        directory: the drive's run directory; summary: its summary.json (None if absent);
        drive_code, drive_stderr: the drive's exit code and stderr;
        robot: robot-sim's --json document (None if it printed none); robot_code,
        robot_stderr: its exit code and stderr.
    """

    directory: Path
    summary: dict[str, Any] | None
    drive_code: int
    drive_stderr: str
    robot: dict[str, Any] | None
    robot_code: int
    robot_stderr: str

    def stage(self, name: str) -> dict[str, Any]:
        """The summary's metrics of stage `name`."""
        assert self.summary is not None, self.drive_stderr
        stage: dict[str, Any] = self.summary["stages"][name]
        return stage


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port free on `host` right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def wait_bound(port: int, process: subprocess.Popen[str], timeout: float) -> bool:
    """Wait until `port` is taken on 127.0.0.1 (the process has bound it), at most
    `timeout` s or until the process ends."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                return True
        time.sleep(0.02)
    return False


def fcctl_command(*argv: str) -> list[str]:
    """`python -m fcctl ARGV` with this interpreter."""
    return [sys.executable, "-m", "fcctl", *argv]


def _sets(values: Sequence[str]) -> list[str]:
    return [part for value in values for part in ("--set", value)]


def run_sil(
    out: Path,
    protocol: str,
    cycle_ms: float,
    stage: str,
    duration: float,
    *,
    config: str | None = None,
    sensor: str = "netft",
    overrides: Sequence[str] = (),
    robot_overrides: Sequence[str] = (),
    via: Callable[[Address], Address] | None = None,
    sensor_via: Callable[[Address], Address] | None = None,
    during: Callable[[subprocess.Popen[str], subprocess.Popen[str]], None] | None = None,
    timeout: float = 120.0,
) -> SilRun:
    """One SIL stage: `fcctl drive` of `config` (default: the paper's point-surface
    experiment) with `stage` for `duration` s against `fcctl robot-sim PROTOCOL --cycle`.

    Args:
        sensor: "netft" (robot-sim serves its sensor as a Net F/T), "virtual" or "replay:…".
        overrides: --set values of both; robot_overrides: of robot-sim only.
        during: called with (drive, robot) processes once both run (a fault to inject).
    """
    drive_port = free_udp_port()
    sensor_port = free_udp_port()
    watchdog = []
    period = cycle_ms * 1e-3 if sensor == "netft" else InterfaceConfig().period
    records = SENSOR_RECORDS * period
    if records > SafetyConfig().sensor_timeout:
        watchdog = [f"safety.sensor_timeout={records:g}"]
    sets = [*CALIBRATION, *watchdog, *overrides]  # the caller's settings last: they win
    cfg = [] if config is None else [config]
    sensor_address: Address = ("127.0.0.1", sensor_port)
    sensor_at = sensor_via(sensor_address) if sensor_via is not None else sensor_address
    sensor_url = f"ati-netft://{sensor_at[0]}:{sensor_at[1]}" if sensor == "netft" else sensor
    drive = subprocess.Popen(
        fcctl_command(
            "drive", *cfg, "--robot", f"{protocol}://127.0.0.1:{drive_port}",
            "--sensor", sensor_url, "--stage", stage, "--out", str(out), "--overwrite",
            *_sets([*sets, f"task.duration={duration}"]),
        ),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    robot_code, robot_stderr, document = -1, "", None
    drive_stderr: str | None = None
    try:
        if not wait_bound(drive_port, drive, timeout=60.0):
            raise RuntimeError("fcctl drive did not bind its port within 60 s")
        target = ("127.0.0.1", drive_port)
        send_to = via(target) if via is not None else target
        netft = ["--netft", f"127.0.0.1:{sensor_port}"] if sensor == "netft" else []
        robot = subprocess.Popen(
            fcctl_command(
                "robot-sim", protocol, *cfg, "--send-to", f"{send_to[0]}:{send_to[1]}",
                "--cycle", f"{cycle_ms:g}", "--json", *netft,
                *_sets([*sets, *robot_overrides, f"task.duration={duration + ROBOT_EXTRA}"]),
            ),
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        if during is not None:
            during(drive, robot)
        stdout, robot_stderr = robot.communicate(timeout=timeout)
        robot_code = robot.returncode
        document = json.loads(stdout) if stdout.strip() else None
        _, drive_stderr = drive.communicate(timeout=timeout)
    finally:
        if drive_stderr is None:  # something failed on the way: the drive does not outlive it
            drive.kill()
            _, drive_stderr = drive.communicate()
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else None
    return SilRun(out, summary, drive.returncode, drive_stderr, document, robot_code, robot_stderr)
