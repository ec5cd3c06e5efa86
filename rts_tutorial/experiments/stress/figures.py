"""The stress run's figures: the sweeps, the lock-out curve, the ROC curves per attack."""

from __future__ import annotations

from typing import Any

from rts_tutorial.experiments.stress.grid import SWEEP, condition_name
from rts_tutorial.experiments.stress.rows import rows_of

__all__ = ["SWEEP_AXES", "plot_sweeps", "plot_lockout", "plot_roc", "STRESS_FIGURES"]


def _style(condition: str) -> dict[str, Any]:
    return {"ls": "--" if condition.endswith("resync") else "-", "marker": "o", "ms": 3, "label": condition}


#: The sweeps of :func:`plot_sweeps`: section -> (x-axis label, log scale).
SWEEP_AXES = {
    "bursts": ("burst length k (paper's trigger, every 20 steps)", False),
    "stealth_positions": ("value added to the joint angles every 20 steps", True),
    "stealth_velocities": ("value added to the joint velocities every 20 steps", True),
}


def plot_sweeps(result: dict[str, Any], sections: tuple[str, ...] = tuple(SWEEP_AXES)) -> Any:
    """Retention (top) and the share of attacked steps flagged (bottom) along each sweep, per condition.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :param sections: which sweeps (keys of :data:`SWEEP_AXES`).
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(sections), figsize=(5 * len(sections), 7), sharex="col", squeeze=False)
    for j, section in enumerate(sections):
        xlabel, log = SWEEP_AXES[section]
        for objective, recovery in SWEEP:
            name = condition_name(objective, recovery)
            rs = rows_of(result, section, name)
            xs = [r["x"] for r in rs]
            axes[0, j].plot(xs, [r["retention"] for r in rs], **_style(name))
            if objective != "none":
                axes[1, j].plot(xs, [r["flagged_attacked"] for r in rs], **_style(name))
        axes[0, j].set_title(section.replace("_", " "), fontsize=10)
        axes[1, j].set_xlabel(xlabel, fontsize=8)
        if log:
            axes[0, j].set_xscale("log")
        axes[0, j].axhline(1.0, color="grey", lw=0.6)
    axes[0, 0].set_ylabel("retention (return / clean return)")
    axes[1, 0].set_ylabel("share of attacked steps flagged")
    axes[0, -1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_lockout(result: dict[str, Any]) -> Any:
    """The lock-out curve: retention against the one-shot magnitude, per operating point and recovery rule.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    undef = rows_of(result, "one_shot", "undefended")
    ax.plot([r["x"] for r in undef], [r["retention"] for r in undef], color="k", marker="o", ms=3, label="undefended")
    for k, rule in enumerate(result["config"]["one_shot_rules"]):
        for cond in ("dual/paper", "dual/resync"):
            rs = [r for r in rows_of(result, "one_shot", cond) if r["threshold_rule"] == rule]
            style = {**_style(cond), "label": f"{cond} @{rule}", "color": f"C{k}"}
            ax.plot([r["x"] for r in rs], [r["retention"] for r in rs], **style)
    ax.set_xscale("log")
    ax.set_xlabel("one-shot value added to the joint angles at step 20")
    ax.set_ylabel("retention")
    ax.set_title("the lock-out curve (solid: the paper's rule; dashed: resync)", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_roc(result: dict[str, Any], sections: tuple[str, ...] = ("headline", "attackers", "adaptive")) -> Any:
    """ROC curves of the distance score (dual defender, the paper's rule), one per attack of ``sections``.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :param sections: which sections' attacks.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.8))
    for key, roc in result["roc"].items():
        if key.split(":")[0] in sections:
            ax.plot(roc["fpr"], roc["tpr"], label=f"{key} (AUROC {roc['auroc']:.2f})")
    ax.plot([0, 1], [0, 1], color="grey", lw=0.6)
    ax.set_xlabel("false-positive rate (clean steps)")
    ax.set_ylabel("true-positive rate (attacked steps)")
    ax.set_title("distance score, dual defender, per attack", fontsize=10)
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


#: The figures of ``stress.md``: file name -> plot.
STRESS_FIGURES = {"stress_sweeps.png": plot_sweeps, "stress_lockout.png": plot_lockout, "stress_roc.png": plot_roc}
