"""`fcctl drive` against `fcctl robot-sim`: the software-in-the-loop tests of issue 10.

Two real processes (three with the answering process) on loopback UDP, real sockets, real
time. The runs are short (2-3 s); the 12 s acceptance runs with their timing figures are
benchmarks/bench_drive.py's. Nothing here asserts a timing figure: what these tests hold is
what must be true on any machine (the stage completes, the force is held, every packet is
counted, a fault stops the robot the way it should).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from fcctl.config.drive import RsiConfig
from fcctl.drivers.rsi import RsiCodec
from fcctl.logs import read_stage
from fcctl.sil import SilRun, fcctl_command, free_udp_port, run_sil
from tests.drivers.lossy_proxy import LossyProxy

DESIRED = 100.0  # N: the paper's point-surface experiment (configs/paper/point_surface.yaml)


def held_force(run: SilRun, stage: str) -> float:
    """The mean normal force over the last 2 s, as summary.json has it [N]."""
    metrics = run.stage(stage)
    return float(metrics["normal_force_final_mean_N"])


def test_rsi_at_12_ms_holds_the_force_and_logs_the_measured_state(tmp_path: Path) -> None:
    run = run_sil(tmp_path / "run", "rsi", 12, "4.3", 3.0)
    assert run.drive_code == 0, run.drive_stderr
    assert run.robot_code == 0, run.robot_stderr
    assert run.summary is not None and run.summary["status"] == "complete"
    metrics = run.stage("4.3")
    assert metrics["status"] == "complete"
    assert abs(held_force(run, "4.3") - DESIRED) < 0.05 * DESIRED
    timing = metrics["drive"]
    assert timing["robot_cycle_ms"] == 12.0
    # The run's drive block: what was driven, and how it went (saved after the stage).
    facts = run.summary["drive"]
    assert facts["robot"].startswith("rsi://127.0.0.1:") and facts["sensor"].startswith(
        "ati-netft://127.0.0.1:"
    )
    assert facts["robot_cycle_ms"] == 12.0 and facts["ended"] is None
    assert facts["realtime"] == (facts["realtime_refused"] is None)
    # Every packet the robot sent was answered or counted: robot-sim ran its cycles and took
    # every answer that came; none carried a stale IPOC.
    assert run.robot is not None
    assert "stale ipoc" not in run.robot["dropped"]
    assert timing["robot_counted_late"] == run.robot["late"]  # RSI's Delay, as the robot counts
    assert timing["packets_answered"] + timing["packets_missed"] >= 3.0 / 0.012
    assert timing["packets_answered"] <= run.robot["cycles"]
    assert timing["controller_cycles"] == 300
    # The log has the measured state and the timing, and reads back through rosbags.
    record = read_stage(run.directory / "4.3")
    assert record.has("drive") and not record.has("interface")
    n = timing["packets_answered"]
    assert len(record.plant_time) == n and len(record.answer_latency) == n
    assert np.all(np.diff(record.plant_time) > 0.0)
    assert np.all(record.answer_latency > 0.0)
    assert np.all(record.execution_time[1:] > record.plant_time[1:])  # sampled ahead
    assert np.all(record.cycle_duration > 0.0)
    assert record.commanded_position.shape == (n, 6)


def test_egm_at_4_ms_on_a_virtual_wall(tmp_path: Path) -> None:
    """EGM position guidance at 250 Hz, the sensor virtual: the config's sensor, tool and
    contact moved by the robot's measured joints."""
    run = run_sil(tmp_path / "run", "egm", 4, "4.3", 3.0, sensor="virtual")
    assert run.drive_code == 0, run.drive_stderr
    assert run.robot_code == 0, run.robot_stderr
    metrics = run.stage("4.3")
    assert metrics["drive"]["robot_cycle_ms"] == 4.0
    assert metrics["contact_time_s"] is not None
    assert abs(held_force(run, "4.3") - DESIRED) < 0.05 * DESIRED
    # Every packet answered is in the log, those of the hold at the end included.
    record = read_stage(run.directory / "4.3")
    assert len(record.plant_time) == metrics["drive"]["packets_answered"]
    assert record.plant_time[-1] > 3.0  # held after the controller's 3 s


@pytest.mark.parametrize(
    ("protocol", "cycle", "settings"),
    [
        ("rsi", 12, ["drive.rsi.correction=cartesian"]),
        ("rsi", 12, ["drive.rsi.correction=cartesian", "drive.rsi.reference=incremental"]),
        ("rsi", 4, ["drive.rsi.reference=incremental"]),
        ("egm", 4, ["drive.egm.guidance=joints"]),
    ],
)
def test_every_kind_of_correction_holds_the_force(
    tmp_path: Path, protocol: str, cycle: int, settings: list[str]
) -> None:
    """RSI's Cartesian RKorr and its axis AK, each absolute or incremental, and EGM's joint
    guidance, configured alike on both sides (the robot's configuration file and fcctl's)."""
    run = run_sil(tmp_path / "run", protocol, cycle, "4.3", 3.0, overrides=settings)
    assert run.drive_code == 0, run.drive_stderr
    assert run.robot_code == 0, run.robot_stderr
    assert abs(held_force(run, "4.3") - DESIRED) < 0.05 * DESIRED


def test_a_recorded_stage_replayed_as_the_sensor(tmp_path: Path) -> None:
    """--sensor replay:RUN/STAGE: the controller reads what the sensor read in a simulated
    stage, at its times, while robot-sim is the robot (its own sensor unused): the recorded
    contact is detected when it was recorded."""
    recorded = tmp_path / "recorded"
    done = subprocess.run(
        fcctl_command("simulate", "--stage", "4.3", "--out", str(recorded),
                      "--set", "task.duration=2.5"),
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    run = run_sil(tmp_path / "run", "rsi", 12, "4.3", 2.0, sensor=f"replay:{recorded}/4.3")
    assert run.drive_code == 0, run.drive_stderr
    metrics = run.stage("4.3")
    assert metrics["contact_declared_s"] == pytest.approx(0.62, abs=0.015)


def test_ctrl_c_ends_the_stage_as_interrupted_and_holds_the_robot(tmp_path: Path) -> None:
    def interrupt(drive: subprocess.Popen[str], robot: subprocess.Popen[str]) -> None:
        time.sleep(2.0)
        drive.send_signal(signal.SIGINT)

    run = run_sil(tmp_path / "run", "rsi", 12, "4.3", 4.0, during=interrupt)
    assert run.drive_code == 1
    assert "interrupted" in run.drive_stderr.splitlines()[-1].lower() or "SIGINT" in (
        run.drive_stderr
    )
    assert run.summary is not None and run.summary["status"] == "interrupted"
    assert (tmp_path / "run" / "4.3.interrupted").is_dir()
    assert not (tmp_path / "run" / "4.3").exists()
    record = read_stage(tmp_path / "run" / "4.3.interrupted")
    assert record.command_state[-1] == 2  # ramped to a hold, then held until the robot ended


def commanded_acceleration(run: SilRun, stage: str) -> np.ndarray:
    """The commanded joints' second difference over the execution times [rad/s²], per
    sample: what a jump or a kink in the commanded path shows as."""
    record = read_stage(run.directory / stage)
    t, q = record.execution_time[1:], record.commanded_position[1:]  # the first: a hold
    v = np.diff(q, axis=0) / np.diff(t)[:, None]
    return np.abs(np.diff(v, axis=0)) / np.diff(t)[1:, None]


def test_a_killed_controller_leaves_the_robot_held_without_a_jump(tmp_path: Path) -> None:
    """SIGKILL to the controller's process: its answering process ramps the robot to rest
    and stops answering; robot-sim holds its last target and stops after its timeout count.
    The run directory does not look complete."""

    def kill(drive: subprocess.Popen[str], robot: subprocess.Popen[str]) -> None:
        for _ in range(400):  # bounded: until the stage runs (contact at 0.6 s)
            summary = tmp_path / "run" / "summary.json"
            if summary.exists() or robot.poll() is not None:
                break
            time.sleep(0.01)
        time.sleep(1.5)
        os.kill(drive.pid, signal.SIGKILL)

    run = run_sil(tmp_path / "run", "rsi", 4, "4.3", 3.0, during=kill)
    assert run.drive_code == -signal.SIGKILL
    assert run.robot_code == 1 and run.robot is not None
    assert run.robot["status"] == "stopped"
    assert "answers missing in a row" in run.robot["message"]
    assert run.summary is not None and run.summary["status"] == "running"
    assert not (tmp_path / "run" / "4.3").exists()  # no log that looks complete
    # Held without a jump: the target's velocity changed by no more in one cycle than it
    # does while the controller runs (a clean run's largest change, with margin for the
    # ramp to rest: the supervisor's minimum-jerk ramp over 50 ms).
    clean = run_sil(tmp_path / "clean", "rsi", 4, "4.3", 3.0)
    assert clean.robot is not None
    assert (
        run.robot["largest_velocity_change_rad_s"]
        <= 2.0 * clean.robot["largest_velocity_change_rad_s"]
    )


def test_five_percent_loss_and_reordering_keep_the_commanded_path_smooth(
    tmp_path: Path,
) -> None:
    proxies: list[LossyProxy] = []

    def lossy(drive: tuple[str, int]) -> tuple[str, int]:
        proxies.append(LossyProxy(drive, loss=0.05, reorder=0.05, seed=3))
        return proxies[0].address

    # A missed answer makes the robot hold its last target (RSI's behaviour, robot-sim's):
    # a jolt that swings the 60 kg tool on the compliant sensor. At 5 % loss each way the
    # jolts load the sensor by up to 220 N in free space and trip the default force limit
    # (2 × f_d) before contact (docs/real-robots.md, "Packet loss"); the limit is raised here
    # so that the whole stage runs and its commanded path can be checked.
    raised = ["safety.max_force=2000"]
    try:
        run = run_sil(tmp_path / "run", "rsi", 12, "4.3", 3.0, via=lossy, overrides=raised)
    finally:
        for proxy in proxies:
            proxy.close()
    assert run.drive_code == 0, run.drive_stderr
    timing = run.stage("4.3")["drive"]
    proxy = proxies[0]
    assert proxy.lost > 0 and proxy.reordered > 0
    # Losses are counted on both sides: the packets that never reached the drive (the gaps
    # in their IPOCs), the answers that never reached the robot (its late count).
    assert timing["packets_missed"] > 0
    assert run.robot is not None and run.robot["late"] > 0
    # A packet that arrived after a newer one is never answered.
    assert timing["packets_older"] + timing["packets_superseded"] > 0
    assert "stale ipoc" not in run.robot["dropped"] or proxy.reordered > 0  # the network's
    # The commanded path is the segment's C¹ spline sampled at the execution times, however
    # irregular: its acceleration stays that of a clean run's path.
    clean = run_sil(tmp_path / "clean", "rsi", 12, "4.3", 3.0)
    assert (
        commanded_acceleration(run, "4.3").max() <= 2.0 * commanded_acceleration(clean, "4.3").max()
    )


def test_a_sensor_that_stops_streaming_trips_the_watchdog(tmp_path: Path) -> None:
    proxies: list[LossyProxy] = []

    def through(sensor: tuple[str, int]) -> tuple[str, int]:
        proxies.append(LossyProxy(sensor, loss=0.0, reorder=0.0))
        return proxies[0].address

    def cut(drive: subprocess.Popen[str], robot: subprocess.Popen[str]) -> None:
        time.sleep(2.5)  # in contact by then (about 1 s of start-up, contact at 0.6 s)
        proxies[0].loss = 1.0  # the sensor's records stop reaching the drive

    try:
        run = run_sil(tmp_path / "run", "rsi", 4, "4.3", 4.0, sensor_via=through, during=cut)
    finally:
        for proxy in proxies:
            proxy.close()
    assert run.drive_code == 1
    assert "safety.sensor_timeout exceeded" in run.drive_stderr
    metrics = run.stage("4.3")
    violation = metrics["violation"]
    assert violation["limit"] == "sensor_timeout" and violation["threshold"] == 0.03
    record = read_stage(run.directory / "4.3.failed")
    # Tripped at the first packet past the limit: the age exceeds it by at most the gap
    # between that packet and the one before.
    trip = int(np.searchsorted(record.plant_time, violation["time"] - 1e-9))
    gap = float(record.plant_time[trip] - record.plant_time[trip - 1])
    assert 0.03 < violation["value"] <= 0.03 + gap + 1e-3
    # Then the command ramps to a hold (stopping, then stopped), never a jump.
    states = record.command_state[trip:]
    assert states[0] == 1 and states[-1] == 2
    assert np.all(np.diff(states.astype(int)) >= 0)


class InjectingProxy(LossyProxy):
    """Forwards the robot's packets and, after every `every`-th, sends bad ones from the
    same address: truncated, oversized, not of the protocol, and a replay of an older
    packet (its IPOC or sequence number past)."""

    def __init__(self, driver: tuple[str, int], junk: list[bytes], every: int = 25) -> None:
        super().__init__(driver, loss=0.0, reorder=0.0)
        self.junk, self.every = junk, every
        self.count = self.injected = self.replayed = 0
        self._previous: bytes | None = None

    def _pass(self, sock: socket.socket, data: bytes, to: tuple[str, int]) -> None:
        super()._pass(sock, data, to)
        if sock is not self.driver_side:
            return
        self.count += 1
        if self.count % self.every == 0:
            for bad in (data[: len(data) // 2], data + b"x" * 5000, *self.junk):
                sock.sendto(bad, to)
                self.injected += 1
            if self._previous is not None:
                sock.sendto(self._previous, to)
                self.replayed += 1
        self._previous = data


@pytest.mark.parametrize("protocol", ["rsi", "egm"])
def test_malformed_and_foreign_packets_are_ignored_and_counted(
    tmp_path: Path, protocol: str
) -> None:
    junk = (
        [b"<Rob Type='KUKA'><IPOC>12</IPO", b"<Sen Type='ImFree'><IPOC>1</IPOC></Sen>"]
        if protocol == "rsi"
        else [b"\xff\xfe not a protobuf", bytes(range(40))]
    )
    proxies: list[InjectingProxy] = []

    def inject(drive: tuple[str, int]) -> tuple[str, int]:
        proxies.append(InjectingProxy(drive, junk))
        return proxies[0].address

    foreign_sent = 0

    def foreign(drive: subprocess.Popen[str], robot: subprocess.Popen[str]) -> None:
        nonlocal foreign_sent
        for _ in range(500):  # bounded: until the robot's packets flow (the drive has its peer)
            if proxies[0].count > 5 or robot.poll() is not None:
                break
            time.sleep(0.01)
        target = proxies[0].driver
        packet = RsiCodec(RsiConfig()).build_answer(1, np.zeros(6))  # any bytes will do
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other:
            for _ in range(50):  # another sender on the robot's port, bounded
                other.sendto(packet, target)
                foreign_sent += 1
                time.sleep(0.02)

    try:
        run = run_sil(tmp_path / "run", protocol, 12 if protocol == "rsi" else 4, "4.3", 2.5,
                      via=inject, during=foreign)  # fmt: skip
    finally:
        for proxy in proxies:
            proxy.close()
    assert run.drive_code == 0, run.drive_stderr
    assert run.robot_code == 0, run.robot_stderr
    timing = run.stage("4.3")["drive"]
    proxy = proxies[0]
    dropped = timing["packets_dropped"]
    assert proxy.injected > 0 and proxy.replayed > 0
    assert dropped.get("foreign sender", 0) == foreign_sent
    assert dropped.get("oversized", 0) >= proxy.injected // (2 + len(junk))
    assert sum(dropped.values()) >= proxy.injected + foreign_sent
    # A replay is older than the packet before it, unless that one was superseded.
    assert timing["packets_older"] + timing["packets_superseded"] >= proxy.replayed


def drive_cli(*argv: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        fcctl_command("drive", *argv), capture_output=True, text=True, timeout=timeout,
        check=False,
    )  # fmt: skip


def test_a_port_in_use_is_refused_with_one_line(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        done = drive_cli("--robot", f"rsi://127.0.0.1:{port}", "--out", str(tmp_path / "run"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert lines[-1] == (
        f"error: udp://127.0.0.1:{port}: the address is in use: another driver or fcctl "
        "drive listens there; stop it or choose another port"
    )
    assert not (tmp_path / "run").exists()


def test_a_robot_that_never_sends_ends_with_a_clear_timeout(tmp_path: Path) -> None:
    port = free_udp_port()
    done = drive_cli(
        "--robot", f"rsi://127.0.0.1:{port}", "--out", str(tmp_path / "run"),
        "--set", "drive.first_packet_timeout=0.5",
    )  # fmt: skip
    assert done.returncode == 1
    assert done.stderr.strip().splitlines()[-1] == (
        f"drive failed: t = 0.0000 s: robot: the robot sent nothing to "
        f"udp://127.0.0.1:{port} within 0.5 s (drive.first_packet_timeout): start the RSI or "
        "EGM program on the robot, and check that it sends to this address"
    )


@pytest.mark.parametrize(
    ("robot", "expected"),
    [
        ("kuka://127.0.0.1:49152", "--robot"),
        ("rsi://no-such-host.invalid:49152", "cannot resolve the host"),
    ],
)
def test_bad_robot_urls_exit_2_with_one_line(tmp_path: Path, robot: str, expected: str) -> None:
    done = drive_cli("--robot", robot, "--out", str(tmp_path / "run"))
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and expected in done.stderr
    assert not (tmp_path / "run").exists()
