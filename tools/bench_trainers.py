"""Time the two victim trainers side by side on this machine: environment steps/s per core, and the FLOP bound.

    python tools/bench_trainers.py [--steps 10000] [--env-id Hopper-v5] [--out docs/trainer_speed.json]

Each trainer trains the same configuration (the pool's networks, batch and update rule; a short run) in
its own process pinned to core 0, one after the other, so neither shares the core. The rate is taken
from the run's own learning curve: the environment steps between its first and last curve points
over the wall seconds between them, so it counts training steady state (updates, acting, the curve's
evaluation episodes) and leaves out start-up and JIT compilation. The bound is one update's matrix
FLOPs over the single-core sgemm rate numpy's BLAS measures here.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def update_flops(obs_dim: int, act_dim: int, hidden: tuple[int, ...], batch: int) -> float:
    """Matrix FLOPs of one DDPG update (SB3's): target actor and critic forward; critic forward and backward
    (weight gradients, and input gradients above its first layer); actor forward, critic forward on its
    actions and backward to them (input gradients only); actor backward."""

    def dense(sizes: list[int]) -> tuple[float, float]:
        fwd = sum(2.0 * batch * a * b for a, b in zip(sizes[:-1], sizes[1:]))
        inner = sum(2.0 * batch * a * b for a, b in zip(sizes[1:-1], sizes[2:]))  # input grads above layer 1
        return fwd, inner

    fa, fa_in = dense([obs_dim, *hidden, act_dim])
    fc, fc_in = dense([obs_dim + act_dim, *hidden, 1])
    return fa + fc + (fc + fc + fc_in) + (fa + fc + fc) + (fa + fa_in)


def sgemm_rate(n: int = 256, seconds: float = 2.0) -> float:
    """GFLOP/s of a float32 ``n x n`` matrix product on one core (numpy's BLAS, one thread)."""
    from threadpoolctl import threadpool_limits

    a = np.random.default_rng(0).random((n, n), dtype=np.float32)
    with threadpool_limits(1):
        a @ a
        count, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            a @ a
            count += 1
        return 2.0 * n**3 * count / (time.perf_counter() - t0) / 1e9


def _run(trainer: str, steps: int, env_id: str, curve_every: int, out: Path) -> dict[str, float]:
    code = (
        "from rts_tutorial.config import VictimConfig; from rts_tutorial.victim.training import train_victim; "
        f"train_victim(VictimConfig(env_id={env_id!r}, total_steps={steps}, learning_starts=1000, "
        f"curve_every={curve_every}, checkpoint_every={steps}, resume_every={10 * steps}, trainer={trainer!r}), "
        f"{str(out)!r})"
    )
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    subprocess.run(["taskset", "-c", "0", sys.executable, "-c", code], check=True, env=env, stdout=subprocess.DEVNULL)
    with open(out / "curve.csv") as f:
        rows = list(csv.DictReader(f))
    first, last = rows[0], rows[-1]
    span = float(last["wall_s"]) - float(first["wall_s"])
    return {"steps_per_s": (float(last["step"]) - float(first["step"])) / span, "measured_steps": float(last["step"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=15_000, help="environment steps per run (>= 3 curve points)")
    ap.add_argument("--curve-every", type=int, default=5_000, help="steps between curve points (a run's default)")
    ap.add_argument("--env-id", default="Hopper-v5")
    ap.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    a = ap.parse_args()
    if a.curve_every < 1000 or a.steps < 3 * a.curve_every:
        ap.error(f"--steps {a.steps}: expected at least 3 x --curve-every ({a.curve_every} >= 1000): 3 curve points")
    import gymnasium as gym

    env = gym.make(a.env_id)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    flops = update_flops(obs_dim, act_dim, (256, 256), 256)
    rate = sgemm_rate()
    figures: dict[str, object] = {"env_id": a.env_id, "steps": a.steps, "machine": platform.processor() or "?"}
    figures["cpu"] = next((ln.split(":")[1].strip() for ln in open("/proc/cpuinfo") if "model name" in ln), "?")
    figures["avx512"] = "avx512f" in open("/proc/cpuinfo").read()
    figures["update_mflop"] = round(flops / 1e6, 1)
    figures["sgemm_gflops_one_core"] = round(rate, 1)
    figures["bound_updates_per_s"] = round(rate * 1e9 / flops, 1)
    with tempfile.TemporaryDirectory() as tmp:
        for trainer in ("sb3", "jax"):
            r = _run(trainer, a.steps, a.env_id, a.curve_every, Path(tmp) / trainer)
            figures[trainer] = {"steps_per_s": round(r["steps_per_s"], 1)}
            figures[trainer]["share_of_bound"] = round(r["steps_per_s"] / figures["bound_updates_per_s"], 3)
            print(f"{trainer}: {r['steps_per_s']:.1f} env steps/s on one core", flush=True)
    figures["speedup"] = round(figures["jax"]["steps_per_s"] / figures["sb3"]["steps_per_s"], 2)
    print(json.dumps(figures, indent=2))
    if a.out:
        a.out.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
