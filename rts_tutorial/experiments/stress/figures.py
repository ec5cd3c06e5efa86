"""The stress run's figures: the sweeps, the lock-out curve, the ROC curves per attack.

Colours follow :mod:`rts_tutorial.palette` (undefended red, single-objective orange, dual-objective blue,
``resync`` dashed), the same in every panel and every figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rts_tutorial.experiments.stress.grid import SWEEP, condition_name
from rts_tutorial.experiments.stress.rows import rows_of
from rts_tutorial.palette import OKABE_ITO, condition_style

__all__ = ["SWEEP_AXES", "plot_sweeps", "plot_lockout", "plot_roc", "STRESS_FIGURES"]


#: The sweeps of :func:`plot_sweeps`: section -> (x-axis label, log scale).
SWEEP_AXES = {
    "bursts": ("burst length k (the victim's trigger, every 20 steps)", False),
    "stealth_positions": ("value added to the joint angles every 20 steps", True),
    "stealth_velocities": ("value added to the joint velocities every 20 steps", True),
}


def _ticks_at(ax: Any, xs: Sequence[float], log: bool) -> None:
    """Ticks at the swept values only (on a log axis matplotlib's own minor labels overprint them)."""
    if log:
        ax.set_xscale("log")
        ax.minorticks_off()
    ax.set_xticks(list(xs), [f"{x:g}" for x in xs])


def plot_sweeps(result: dict[str, Any], sections: tuple[str, ...] = tuple(SWEEP_AXES), flagged: bool = True) -> Any:
    """Retention (top) and, with ``flagged``, the share of attacked steps flagged (bottom) along each sweep,
    per condition (the undefended agent flags nothing: its line sits at 0).

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :param sections: which sweeps (keys of :data:`SWEEP_AXES`).
    :param flagged: draw the flagged-share row (off for a sweep where every attacked step is flagged).
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    n_rows = 2 if flagged else 1
    size = (5 * len(sections), 3.6 * n_rows)
    fig, axes = plt.subplots(n_rows, len(sections), figsize=size, sharex="col", squeeze=False)
    for j, section in enumerate(sections):
        xlabel, log = SWEEP_AXES[section]
        for objective, recovery in SWEEP:
            name = condition_name(objective, recovery)
            rs = rows_of(result, section, name)
            xs = [r["x"] for r in rs]
            axes[0, j].plot(xs, [r["retention"] for r in rs], **condition_style(name))
            if flagged:
                shares = [r["flagged_attacked"] if objective != "none" else 0.0 for r in rs]
                axes[1, j].plot(xs, shares, **condition_style(name))
        axes[0, j].set_title(section.replace("_", " "), fontsize=10)
        axes[-1, j].set_xlabel(xlabel, fontsize=8)
        _ticks_at(axes[-1, j], xs, log)
        axes[0, j].axhline(1.0, color="grey", lw=0.6)
    axes[0, 0].set_ylabel("retention (return / clean return)")
    if flagged:
        axes[1, 0].set_ylabel("share of attacked steps flagged")
    axes[0, -1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_lockout(result: dict[str, Any]) -> Any:
    """The lock-out curve: retention against the one-shot magnitude, one panel per operating point, the
    paper's recovery rule (solid) and ``resync`` (dashed) beside the undefended agent.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    rules = result["config"]["one_shot_rules"]
    fig, axes = plt.subplots(1, len(rules), figsize=(4.2 * len(rules), 3.6), sharey=True, squeeze=False)
    undef = rows_of(result, "one_shot", "undefended")
    for ax, rule in zip(axes[0], rules):
        ax.plot([r["x"] for r in undef], [r["retention"] for r in undef], **condition_style("undefended"))
        for cond in ("dual/paper", "dual/resync"):
            rs = [r for r in rows_of(result, "one_shot", cond) if r["threshold_rule"] == rule]
            ax.plot([r["x"] for r in rs], [r["retention"] for r in rs], **condition_style(cond))
        ax.set_title(f"operating point {rule}", fontsize=9)
        ax.set_xlabel("one-shot value added to the joint angles at step 20", fontsize=8)
        _ticks_at(ax, [r["x"] for r in undef], log=True)
        ax.axhline(1.0, color="grey", lw=0.6)
    axes[0, 0].set_ylabel("retention")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("the lock-out curve (dual defender: the paper's recovery rule solid, resync dashed)", fontsize=10)
    fig.tight_layout()
    return fig


#: The smallest false-positive rate a ROC figure shows (its log axis has no 0).
ROC_FLOOR = 1e-5


def plot_roc(result: dict[str, Any], sections: tuple[str, ...] = ("headline", "attackers", "adaptive")) -> Any:
    """ROC curves of the distance score (dual defender, the paper's recovery rule), one panel per section, one
    curve per attack with its AUROC; the false-positive rate on a log axis, where the operating points sit.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :param sections: which sections' attacks (one panel each).
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(sections), figsize=(4.4 * len(sections), 4.2), sharey=True, squeeze=False)
    for ax, section in zip(axes[0], sections):
        curves = [(k, roc) for k, roc in result["roc"].items() if k.split(":")[0] == section]
        for i, (key, roc) in enumerate(curves):
            fpr, tpr = np.asarray(roc["fpr"], dtype=float), np.asarray(roc["tpr"], dtype=float)
            seen = fpr > 0  # a log axis has no 0: the curve is drawn where it was measured (dots), no further
            order = np.argsort(fpr[seen], kind="stable")
            ax.plot(
                fpr[seen][order],
                tpr[seen][order],
                marker=".",
                ms=3,
                color=OKABE_ITO[i % len(OKABE_ITO)],
                ls=("-", "--", ":", "-.")[i // 4 % 4],
                label=f"{key.split(':', 1)[1]} (AUROC {roc['auroc']:.3f})",
            )
        for rate in (1e-4, 1e-3, 1e-2):
            ax.axvline(rate, color="0.6", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_xlim(ROC_FLOOR, 1)
        ax.set_title(section, fontsize=10)
        ax.set_xlabel("false-positive rate, clean steps (log)", fontsize=8)
        ax.legend(fontsize=7, loc="best")
    axes[0, 0].set_ylabel("true-positive rate (attacked steps)")
    fig.suptitle(
        "distance score of the dual defender, per attack (dots: measured points; dotted: the rates 1e-4, 1e-3, 1e-2)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


#: The figures of ``stress.md``: file name -> plot.
STRESS_FIGURES = {"stress_sweeps.png": plot_sweeps, "stress_lockout.png": plot_lockout, "stress_roc.png": plot_roc}
