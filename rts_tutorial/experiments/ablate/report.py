"""The sweeps' report: retention against the threshold per victim, the lambda sweep, and ``ablation.md``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.config import OBJECTIVES, RECIPES
from rts_tutorial.experiments.ablate.grid import ATTACKERS
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = ["write_ablation_report"]


def write_ablation_report(result: dict[str, Any], out: Path) -> Path:
    """``OUT/ablation.md`` with its figures: retention against the threshold, and the lambda sweep.

    :param result: what :func:`ablate` returned.
    :param out: the output directory.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, names = result["thresholds"], []
    for agent in POISONED_AGENTS:
        fig, axes = plt.subplots(1, len(ATTACKERS), figsize=(17, 3.4), sharey=True)
        for ax, attacker in zip(axes, ATTACKERS):
            mine = [r for r in rows if r["agent"] == agent and r["attacker"] == attacker]
            base = next(r for r in mine if r["recipe"] == "none")
            ax.axhline(base["retention"], color="k", ls=":", lw=1, label="undefended")
            for recipe in RECIPES:
                for obj in OBJECTIVES:
                    pts = sorted(
                        (r["threshold"], r["retention"]) for r in mine if (r["recipe"], r["objective"]) == (recipe, obj)
                    )
                    ax.plot(*zip(*pts), marker=".", label=f"{recipe} {obj}")
            ax.axvline(110, color="grey", lw=0.8)
            ax.set_xscale("log")
            ax.set_title(f"{agent}: {attacker}", fontsize=9)
            ax.set_xlabel("threshold (squared L2; grey: the paper's 110)", fontsize=8)
        axes[0].set_ylabel("retention")
        axes[-1].legend(fontsize=7)
        fig.tight_layout()
        names.append(f"ablation_threshold_{agent}.png")
        fig.savefig(out / names[-1], dpi=100)
        plt.close(fig)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    for recipe in RECIPES:
        lam = sorted((r for r in result["lambda"] if r["recipe"] == recipe), key=lambda r: r["lambda"])
        xs = sorted({r["lambda"] for r in lam})
        for ax, key in zip(axes, ("state_l2", "action_l2", "two_step_retention")):
            ys = [np.mean([r[key] for r in lam if r["lambda"] == x]) for x in xs]
            ax.plot([max(x, 0.01) for x in xs], ys, marker="o", label=recipe)
            ax.set_xscale("log")
            ax.set_title(f"late: {key.replace('_', ' ')} (lambda 0 plotted at 0.01)", fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    names.append("ablation_lambda.png")
    fig.savefig(out / names[-1], dpi=100)
    plt.close(fig)
    text = (
        f"# Ablation: threshold and lambda\n\n{result['config']['episodes']} episodes per point; made by "
        f"`{result['config']['command']}` in {result['config']['wall_s']} s.\n\n"
        + "\n".join(f"![{n}]({n})" for n in names)
        + "\n"
    )
    path = out / "ablation.md"
    path.write_text(text)
    return path
