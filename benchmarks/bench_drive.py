"""Acceptance of `fcctl drive` in software in the loop (issue 10, requirement 9), measured.

`fcctl drive` against `fcctl robot-sim` (two processes on loopback UDP, fcctl/sil.py): the
paper's point-surface experiment, 12 s of real time, stage 4.3 and stage none, over KUKA RSI
at 12 ms and at 4 ms and ABB EGM at 4 ms, the sensor served by robot-sim as an ATI Net F/T.
Against the offline `fcctl simulate` of the same config, in the same process.

Printed per interface:
- the normal force over the last 2 s (mean) against the desired, ≤ 5 % off;
- the desired pose's β drift during the hold, stage 4.3's ≤ 10 % of stage none's;
- the result against the offline simulation: force within 10 %, β drift within 10 % of the
  offline stage none's drift (stage 4.3's own drift is nearly 0, a ratio of it means nothing);
- timing: answers in time as the robot counts them (robot-sim's late answers over its
  cycles) and as the drive measures them (latency ≤ cycle), ≥ 99.9 % at 12 ms and ≥ 99 % at
  4 ms; the drive's arrival-to-answer latency p50/p99/p99.9/max; stale IPOCs the robot
  received (0); packets missed.

Exit 1 if a criterion fails. `--smoke`: RSI at 12 ms, stage 4.3 only, 3 s (the CI run: the
force and the counts, the timing printed but not judged on a shared CI machine).

    python benchmarks/bench_drive.py [--smoke] [--duration S]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

from fcctl.config import load_experiment
from fcctl.experiment.run_dir import measure_stage, stage_config
from fcctl.sil import SilRun, run_sil

INTERFACES = (("rsi", 12.0, 0.999), ("rsi", 4.0, 0.99), ("egm", 4.0, 0.99))


def offline(duration: float) -> dict[str, dict[str, Any]]:
    """The offline simulation's metrics of stages 4.3 and none."""
    config = load_experiment(None, [f"task.duration={duration}"]).config
    return {stage: measure_stage(stage_config(config, stage))[1] for stage in ("4.3", "none")}


def judged(ok: bool) -> str:
    return "ok" if ok else "FAIL"


def report(
    protocol: str,
    cycle: float,
    share: float,
    runs: dict[str, SilRun],
    reference: dict[str, dict[str, Any]],
    judge_timing: bool,
) -> bool:
    """Print one interface's figures; whether every criterion holds."""
    good = True
    print(f"\n{protocol.upper()} at {cycle:g} ms")
    for stage, run in runs.items():
        if run.drive_code != 0 or run.summary is None:
            print(f"  stage {stage}: the drive failed: {run.drive_stderr.strip()[-300:]}")
            return False
    m43 = runs["4.3"].stage("4.3")
    desired = m43["desired_normal_force_N"]
    force = m43["normal_force_final_mean_N"]
    ok = abs(force - desired) <= 0.05 * desired
    good &= ok
    print(f"  normal force, last 2 s: {force:.1f} N (desired {desired:.0f} N, "
          f"{100 * (force / desired - 1):+.1f} %; ≤ 5 %: {judged(ok)})")  # fmt: skip
    ref_none = reference["none"]["desired_beta_drift_mrad"]
    if "none" in runs:
        drift_none = runs["none"].stage("none")["desired_beta_drift_mrad"]
        drift = m43["desired_beta_drift_mrad"]
        ok = abs(drift) <= 0.1 * abs(drift_none)
        good &= ok
        print(f"  β drift: stage 4.3 {drift:+.2f} mrad, stage none {drift_none:+.2f} mrad "
              f"({100 * abs(drift / drift_none):.1f} %; ≤ 10 %: {judged(ok)})")  # fmt: skip
        ok = abs(drift_none - ref_none) <= 0.1 * abs(ref_none)
        good &= ok
        print(f"  against fcctl simulate, stage none: β drift {drift_none:+.2f} vs "
              f"{ref_none:+.2f} mrad (within 10 %: {judged(ok)})")  # fmt: skip
    ref = reference["4.3"]
    ok = abs(force - ref["normal_force_final_mean_N"]) <= 0.1 * ref["normal_force_final_mean_N"]
    ok_beta = abs(m43["desired_beta_drift_mrad"] - ref["desired_beta_drift_mrad"]) <= 0.1 * abs(
        ref_none
    )
    good &= ok and ok_beta
    print(f"  against fcctl simulate, stage 4.3: force {force:.1f} vs "
          f"{ref['normal_force_final_mean_N']:.1f} N, β drift {m43['desired_beta_drift_mrad']:+.2f}"
          f" vs {ref['desired_beta_drift_mrad']:+.2f} mrad (within 10 %: "
          f"{judged(ok and ok_beta)})")  # fmt: skip
    for stage, run in runs.items():
        timing = run.stage(stage)["drive"]
        robot = run.robot or {}
        cycles = robot.get("cycles", 0)
        robot_share = 1.0 - robot.get("late", cycles) / cycles if cycles else 0.0
        own = timing["answered_in_time_share"] or 0.0
        stale = robot.get("dropped", {}).get("stale ipoc", 0)
        latency = timing["answer_latency_ms"]
        ok = robot_share >= share and own >= share and stale == 0
        verdict = judged(ok) if judge_timing else "not judged"
        good &= ok or not judge_timing
        print(f"  stage {stage} timing: {timing['packets_answered']} packets, in time "
              f"{100 * robot_share:.2f} % (robot) / {100 * own:.2f} % (drive), ≥ "
              f"{100 * share:g} %: {verdict}; latency p50 {latency['p50']:.3f}, p99 "
              f"{latency['p99']:.3f}, p99.9 {latency['p99_9']:.3f}, max {latency['max']:.3f}"
              f" ms; stale IPOCs {stale}; missed {timing['packets_missed']}; controller "
              f"cycle p99 {timing['controller_duration_ms']['p99']:.2f} ms, "
              f"{timing['controller_late']} late")  # fmt: skip
    return good


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--smoke", action="store_true", help="RSI at 12 ms, stage 4.3, 3 s")
    parser.add_argument("--duration", type=float, default=None, help="seconds per run")
    args = parser.parse_args()
    duration = args.duration or (3.0 if args.smoke else 12.0)
    interfaces = INTERFACES[:1] if args.smoke else INTERFACES
    stages = ("4.3",) if args.smoke else ("4.3", "none")
    reference = offline(duration)
    good = True
    with tempfile.TemporaryDirectory() as tmp:
        for protocol, cycle, share in interfaces:
            runs = {
                stage: run_sil(
                    Path(tmp) / f"{protocol}-{cycle:g}-{stage}", protocol, cycle, stage, duration
                )
                for stage in stages
            }
            good &= report(protocol, cycle, share, runs, reference, judge_timing=not args.smoke)
    print("\nacceptance:", "passed" if good else "FAILED")
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
