"""Do JAX-trained Hopper victims learn as the SB3-trained pool did? Learning curves compared over a step window.

    python tools/compare_trainers.py runs/hopper_jax/poisoned_s11 [more runs] [--window 50000 100000]
        [--out docs/trainer_curves.json]

Each run's clean return is averaged over its curve points inside the window (one number per run: a curve
point is 3 episodes, and points within a run are not independent). The SB3 side is every shipped run of the
Hopper pool's recipe (``data/curves/poisoned_s1`` and ``data/victims/pool``'s poisoned and clean runs:
the same recipe, poisoned or not). With two or more JAX runs the difference of the means gets Welch's 95%
interval; with one, the 95% prediction interval of a new SB3 run (Student-t over the SB3 runs) is the
yardstick. The runs must use the pool's recipe (the JAX run's ``config.json`` is checked against it).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]


def window_mean(curve: Path, lo: int, hi: int) -> float:
    """The mean clean return of a curve's points with ``lo <= step <= hi``."""
    with open(curve) as f:
        rows = [r for r in csv.DictReader(f) if lo <= float(r["step"]) <= hi]
    if not rows:
        raise SystemExit(f"error: {curve} has no curve point in [{lo}, {hi}]")
    return float(np.mean([float(r["clean_return"]) for r in rows]))


def sb3_curves() -> list[Path]:
    """The shipped SB3 curves of runs trained with the pool's recipe (poisoned and clean)."""
    pool = sorted((ROOT / "data" / "victims" / "pool").glob("*_curve.csv"))
    same = [p for p in pool if p.name.split("_s")[0] in ("poisoned", "clean")]
    return [ROOT / "data" / "curves" / "poisoned_s1_curve.csv", *same]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="JAX train-victim run directories (Hopper, pool recipe)")
    ap.add_argument("--window", nargs=2, type=int, default=(50_000, 100_000), metavar=("FROM", "TO"))
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    from rts_tutorial.config import VictimConfig

    lo, hi = a.window
    recipe = {k: v for k, v in VictimConfig().to_dict().items() if k not in ("seed", "total_steps", "trainer")}
    for run in a.runs:
        cfg = json.loads((run / "config.json").read_text())["config"]
        got = {k: v for k, v in VictimConfig(**cfg).to_dict().items() if k in recipe}
        if got != recipe or cfg.get("trainer") != "jax":
            raise SystemExit(f"error: {run} is not a JAX run of the pool's recipe (seed and length aside)")
    sb3 = np.array([window_mean(c, lo, hi) for c in sb3_curves()])
    jax_ = np.array([window_mean(r / "curve.csv", lo, hi) for r in a.runs])
    out: dict[str, object] = {"window": [lo, hi], "sb3_runs": len(sb3), "jax_runs": len(jax_)}
    out["sb3_mean"], out["jax_mean"] = round(float(sb3.mean()), 1), round(float(jax_.mean()), 1)
    out["sb3_per_run"], out["jax_per_run"] = [round(float(x), 1) for x in sb3], [round(float(x), 1) for x in jax_]
    if len(jax_) >= 2:
        ci = stats.ttest_ind(jax_, sb3, equal_var=False).confidence_interval(0.95)
        out["difference_ci95"] = [round(float(ci.low), 1), round(float(ci.high), 1)]
        out["agree"] = bool(ci.low <= 0 <= ci.high)
    else:
        t = stats.t.ppf(0.975, len(sb3) - 1)
        half = t * sb3.std(ddof=1) * np.sqrt(1 + 1 / len(sb3))
        out["sb3_prediction_interval95"] = [round(float(sb3.mean() - half), 1), round(float(sb3.mean() + half), 1)]
        out["agree"] = bool(abs(jax_[0] - sb3.mean()) <= half)
    print(json.dumps(out, indent=2))
    if a.out:
        a.out.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
