"""§2, the interface: the packet schedule, and the robot going on without a jump when packets
are lost or late."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fcctl.config import load_experiment
from fcctl.config.models import PacketConfig
from fcctl.experiment.run_dir import measure_stage
from fcctl.experiment.runner import run_stage
from fcctl.robot.inner_loop import InnerLoop
from fcctl.robot.interface import PACKET_LATE, PACKET_LOST, PACKET_ON_TIME, PacketSchedule

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _runs(lost: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True."""
    padded = np.concatenate(([0], lost.astype(int), [0]))
    edges = np.flatnonzero(np.diff(padded))
    return edges[1::2] - edges[::2]


@pytest.mark.parametrize("burst", [None, 1.5, 4.0])
def test_random_losses_have_the_configured_share_and_burst_length(burst) -> None:
    """Gilbert model: long-run share p, mean burst length L (independent: 1/(1 − p))."""
    p, cycles = 0.1, 400_000
    schedule = PacketSchedule.draw(
        PacketConfig(loss_probability=p, burst_length=burst), cycles, np.random.default_rng(3)
    )
    lost = schedule.status == PACKET_LOST
    # σ of the share ≈ √(p(1 − p) 2L / N) ≈ 1.3e-3 for bursts of L = 4: about 4σ.
    assert abs(lost.mean() - p) < 0.005
    expected_burst = burst if burst is not None else 1.0 / (1.0 - p)
    assert _runs(lost).mean() == pytest.approx(expected_burst, rel=0.03)


def test_late_packets_are_drawn_among_those_not_lost_and_the_pattern_wins() -> None:
    config = PacketConfig(
        loss_probability=0.2, late_probability=0.3, late_cycles=2, lost=(5, 6), late=(7,)
    )
    schedule = PacketSchedule.draw(config, 100_000, np.random.default_rng(0))
    status = schedule.status
    delivered = status != PACKET_LOST
    assert (status[delivered] == PACKET_LATE).mean() == pytest.approx(0.3, abs=0.01)
    assert list(status[5:8]) == [PACKET_LOST, PACKET_LOST, PACKET_LATE]
    assert schedule.delay_cycles(5) is None and schedule.delay_cycles(7) == 2
    on_time = int(np.flatnonzero(status == PACKET_ON_TIME)[0])
    assert schedule.delay_cycles(on_time) == 0


def test_the_same_seed_gives_the_same_schedule() -> None:
    config = PacketConfig(loss_probability=0.1, burst_length=2.0, late_probability=0.05)
    a = PacketSchedule.draw(config, 5000, np.random.default_rng(7)).status
    b = PacketSchedule.draw(config, 5000, np.random.default_rng(7)).status
    c = PacketSchedule.draw(config, 5000, np.random.default_rng(8)).status
    assert np.array_equal(a, b) and not np.array_equal(a, c)


OUTAGE = list(range(150, 156))  # 60 ms without a packet at 1.5 s


def _record_ticks(monkeypatch: pytest.MonkeyPatch) -> list[tuple]:
    """Wrap InnerLoop.tick: the command just before and just after each tick, where the new
    plan ends and the joint target of the knot it was planned to."""
    original = InnerLoop.tick
    ticks: list[tuple] = []

    def tick(self: InnerLoop, t: float, q: np.ndarray) -> None:
        before = self.command(t).copy() if self.t0 < t else None  # end of the last plan
        active = self.active
        original(self, t, q)
        end = (self.plan[-1, 0].copy(), self.q_last_target.copy())  # plan's end, its knot's IK
        ticks.append((t, before, self.command(t).copy(), end, active, self.active))

    monkeypatch.setattr(InnerLoop, "tick", tick)
    return ticks


def test_a_lost_packet_causes_no_jump_and_the_robot_runs_on_the_last_segment(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """With a 60 ms outage: the interpolated joint command is continuous in position and
    velocity at every tick (the plan starts where the last one ended), the robot keeps the
    segment it had during the outage and follows its knots (no hold: it does not run out,
    the segment reaches 80 ms ahead), and the run counts the six packets."""
    ticks = _record_ticks(monkeypatch)
    config = load_experiment(
        CONFIGS / "section2" / "pressing.yaml",
        ["task.duration=2.0", f"interface.packets.lost={OUTAGE}"],
    ).config
    outcome, metrics = measure_stage(config)
    for t, before, after, _, _, _ in ticks[1:]:
        assert before is not None
        np.testing.assert_allclose(after[:2], before[:2], rtol=0, atol=1e-12, err_msg=f"{t}")
    during = [tick for tick in ticks if 1.51 <= tick[0] <= 1.565]
    kept = {id(tick[5]) for tick in during}
    assert len(kept) == 1  # one segment, the one sent at 1.49 s, all through the outage
    (segment,) = {id(tick[5]): tick[5] for tick in during}.values()
    assert segment.sent_at == pytest.approx(1.49)
    times = segment.knot_times
    for t, _, _, (end, target), _, _ in during:  # each plan ends at that segment's next knot
        i = int(np.searchsorted(times, t + config.interface.period - 1e-9))
        assert i < len(times)  # a knot of the old segment, not past its end
        np.testing.assert_allclose(end, target, rtol=0, atol=1e-12)
    assert metrics["interface"]["packets_lost"] == len(OUTAGE)
    assert metrics["interface"]["starved_ticks"] == 0
    record = outcome.record
    assert record.has("interface")
    assert list(np.flatnonzero(record.packet_status == PACKET_LOST)) == OUTAGE
    # Normally the robot runs the segment of the cycle before (latency 1: 10 ms old); packet
    # k would have arrived at tick k + 1, so the age grows from there until 156 arrives.
    age = record.segment_age[OUTAGE[0] - 1 : OUTAGE[-1] + 3]
    np.testing.assert_allclose(
        age, [0.01, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.01], atol=1e-9
    )


def test_an_outage_longer_than_the_segment_starves_the_robot_which_holds_the_last_knot(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A segment of 2 cycles and six packets lost: the robot runs past its end, holds the
    last knot (counted, marked per cycle), and the command still does not jump."""
    ticks = _record_ticks(monkeypatch)
    config = load_experiment(
        CONFIGS / "section2" / "pressing.yaml",
        [
            "task.duration=2.0",
            "interface.horizon_time_constants=null",
            "interface.horizon_cycles=2",
            f"interface.packets.lost={OUTAGE}",
        ],
    ).config
    outcome, metrics = measure_stage(config)
    for _, before, after, _, _, _ in ticks[1:]:
        np.testing.assert_allclose(after[:2], before[:2], rtol=0, atol=1e-12)
    starved = np.flatnonzero(outcome.record.starved)
    assert metrics["interface"]["starved_ticks"] == len(starved) > 0
    assert set(starved) <= set(range(OUTAGE[0], OUTAGE[-1] + 2))


def test_late_packets_arrive_late_and_older_ones_are_dropped() -> None:
    """A packet one cycle late arrives with the next one, which is newer: packet 100 is
    dropped as stale. Packet 200 is late too, but 201 is lost: it arrives a cycle late, alone,
    and the robot takes it (the segment it runs is then 20 ms old instead of 30 ms)."""
    config = load_experiment(
        CONFIGS / "section2" / "pressing.yaml",
        [
            "task.duration=2.5",
            "interface.packets.late=[100, 200]",
            "interface.packets.lost=[201]",
            "interface.packets.late_cycles=1",
        ],
    ).config
    outcome, metrics = measure_stage(config)
    counts = metrics["interface"]
    assert (counts["packets_late"], counts["packets_lost"], counts["packets_stale"]) == (2, 1, 1)
    age = outcome.record.segment_age
    np.testing.assert_allclose(age[100:104], [0.01, 0.02, 0.01, 0.01], atol=1e-9)
    np.testing.assert_allclose(age[200:204], [0.01, 0.02, 0.02, 0.01], atol=1e-9)


def test_a_run_with_packet_loss_is_deterministic() -> None:
    overrides = ["task.duration=1.5", "interface.packets.loss_probability=0.2"]
    a = run_stage(load_experiment(CONFIGS / "section2" / "pressing.yaml", overrides).config)
    b = run_stage(load_experiment(CONFIGS / "section2" / "pressing.yaml", overrides).config)
    c = run_stage(
        load_experiment(CONFIGS / "section2" / "pressing.yaml", [*overrides, "seed=5"]).config
    )
    assert np.array_equal(a.record.packet_status, b.record.packet_status)
    assert np.array_equal(a.record.joint_position, b.record.joint_position)
    assert not np.array_equal(a.record.packet_status, c.record.packet_status)
    assert a.interface.lost == int(np.count_nonzero(a.record.packet_status == PACKET_LOST))
