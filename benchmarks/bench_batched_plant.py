"""What stepping K simulations side by side in one process could buy (a prototype).

    python benchmarks/bench_batched_plant.py [--steps 2000]

The plant of the 12 s point-surface experiment (arm + sensor free-flyer + tool, 12 DOF) is
stepped K times per plant step in three ways, and the time per simulation-step is printed
(median of 5 repetitions, same process):

  sequential     K separate `pin.aba` + `pin.integrate` calls (what K processes do, per core)
  abaInParallel  one `pin.abaInParallel(threads, ModelPool, Q, V, TAU)` call for the K
                 columns, semi-implicit Euler on the arm joints in numpy for all K at once
  kinematics     the per-simulation calls Pinocchio 4 has no batched binding for
                 (`forwardKinematics` + `updateFramePlacement` + `computeFrameJacobian`):
                 the floor a batched plant keeps per simulation

and, for scale, the whole current loop (`run_stage`) per step. Nothing here changes the
simulator; it measures what an integration could gain.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np


def _discard(_: object) -> None:
    pass


def _median(fn: Callable[[], None], repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _sequential(pin: Any, model: Any, q0: np.ndarray, K: int, steps: int, h: float) -> None:
    datas = [model.createData() for _ in range(K)]
    qs = [q0.copy() for _ in range(K)]
    vs = [np.zeros(model.nv) for _ in range(K)]
    tau = np.zeros(model.nv)
    for _ in range(steps):
        for k in range(K):
            a = pin.aba(model, datas[k], qs[k], vs[k], tau)
            vs[k] += h * a
            qs[k] = pin.integrate(model, qs[k], vs[k] * h)


def _batched(
    pin: Any, model: Any, q0: np.ndarray, K: int, steps: int, h: float, threads: int, n: int
) -> None:
    pool = pin.ModelPool(model, max(K, threads))  # one Data per thread at least
    Q = np.asfortranarray(np.tile(q0[:, None], (1, K)))
    V = np.zeros((model.nv, K), order="F")
    TAU = np.zeros((model.nv, K), order="F")
    A = np.zeros((model.nv, K), order="F")
    for _ in range(steps):
        pin.abaInParallel(threads, pool, Q, V, TAU, A)
        V[:] += h * A
        # Revolute arm joints; the sensor's free-flyer would need a vectorised SE(3)
        # exponential in numpy (not prototyped: a few array operations for all K at once).
        Q[:n] += h * V[:n]


def _kinematics(pin: Any, model: Any, q0: np.ndarray, K: int, steps: int, tcp: int) -> None:
    datas = [model.createData() for _ in range(K)]
    v = np.zeros(model.nv)
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(steps):
        for k in range(K):
            pin.forwardKinematics(model, datas[k], q0, v)
            pin.updateFramePlacement(model, datas[k], tcp)
            pin.computeFrameJacobian(model, datas[k], q0, tcp, LWA)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    steps = args.steps

    import pinocchio as pin

    from fcctl.config import load_experiment
    from fcctl.experiment.runner import run_stage
    from fcctl.experiment.world import SimulatedWorld

    config = load_experiment(None).config
    plant = SimulatedWorld(config).plant
    model = plant.model
    q0 = plant.q.copy()
    h = config.plant.step
    n = plant.ids.n_arm
    tcp = plant.ids.tcp_frame

    run_stage(config)
    loop = _median(lambda: _discard(run_stage(config)), repeat=3)
    loop /= round(config.task.duration / h)
    print(f"plant model: nq={model.nq}, nv={model.nv}; pinocchio {pin.__version__}")
    print(f"current closed loop (run_stage), per plant step: {1e6 * loop:6.1f} µs")
    print("time per simulation-step [µs]:")
    print(
        f"{'K':>4} {'sequential':>11} {'abaInParallel 1 thr':>20} {'2 thr':>7} {'kinematics':>11}"
    )
    for K in (1, 4, 16, 64):
        per = 1e6 / (steps * K)
        row = [
            _median(lambda K=K: _sequential(pin, model, q0, K, steps, h)),
            _median(lambda K=K: _batched(pin, model, q0, K, steps, h, 1, n)),
            _median(lambda K=K: _batched(pin, model, q0, K, steps, h, 2, n)),
            _median(lambda K=K: _kinematics(pin, model, q0, K, steps, tcp)),
        ]
        widths = (11, 20, 7, 11)
        print(f"{K:>4} " + " ".join(f"{per * w:{c}.2f}" for w, c in zip(row, widths, strict=True)))


if __name__ == "__main__":
    main()
