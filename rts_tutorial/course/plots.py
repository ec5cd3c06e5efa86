"""Figures of the course: learning curves, the threat model, returns per episode, trajectories, baselines."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from rts_tutorial.config import PoisonConfig
from rts_tutorial.environment import HOPPER_OBS_NAMES
from rts_tutorial.palette import ACTED_ON, FLAGGED, OKABE_ITO, RECIPE_COLOURS, TRIGGERED, TRUE_STATE, condition_style

__all__ = [
    "plot_learning_curves",
    "plot_selection",
    "threat_model_figure",
    "plot_returns_per_episode",
    "plot_trajectory",
    "plot_error_distributions",
    "plot_baselines",
    "plot_retention_by_attack",
]


def _rolling(values: Sequence[float], window: int) -> np.ndarray:
    """The mean of each point and its ``window - 1`` predecessors (fewer at the start)."""
    x = np.asarray(values, dtype=np.float64)
    c = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(1, len(x) + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def plot_learning_curves(curves: dict[str, list[dict[str, float]]], window: int = 5):
    """Clean return, attacked return and backdoor distance against training steps: one panel each, one colour
    per run; each point is a mean of a few episodes, so the line is a rolling mean over ``window`` points (at
    most a quarter of a run's points) and the points themselves are drawn faintly.

    :param curves: run name -> its learning-curve rows.
    :param window: points per rolling mean, at most.
    """
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6), sharex=True)
    keys = (("clean_return", "clean return"), ("attacked_return", "return under the single-step attack"))
    for k, (name, rows) in enumerate(curves.items()):
        steps = np.array([r["step"] / 1000 for r in rows])
        colour = f"C{k}"
        for ax, (key, _) in zip(axes[:2], keys):
            y = [r[key] for r in rows]
            ax.plot(steps, y, ".", color=colour, alpha=0.25, ms=3)
            ax.plot(steps, _rolling(y, min(window, max(1, len(y) // 4))), color=colour, lw=1.4, label=name)
        axes[2].plot(steps, [r["backdoor_distance"] for r in rows], color=colour, lw=1.2, label=name)
    for ax, (_, title) in zip(axes[:2], keys):
        ax.set(xlabel="training steps (K)", ylabel="return (a few episodes)", title=title)
    axes[2].set(xlabel="training steps (K)", ylabel="||pi(trigger(s)) - target||", title="backdoor (0 = on target)")
    axes[0].legend(fontsize=7, title=f"rolling mean of up to {window} points", title_fontsize=7)
    fig.tight_layout()
    return fig


def plot_selection(tables: dict[str, list[dict[str, float]]], chosen: dict[str, tuple[str, int]]):
    """Every checkpoint's clean return on the selection seeds, with its 95% interval, one panel per
    run; ``chosen`` maps a victim name to ``(run, step)`` and is marked on its run's panel."""
    fig, axes = plt.subplots(1, len(tables), figsize=(4.2 * len(tables), 3.4), sharey=True, squeeze=False)
    top = max(r["clean_ci_hi"] for rows in tables.values() for r in rows)
    for ax, (run, rows) in zip(axes[0], tables.items()):
        steps = np.array([r["step"] for r in rows]) / 1000
        mean = np.array([r["clean_mean"] for r in rows])
        err = np.array(
            [[r["clean_mean"] - r["clean_ci_lo"] for r in rows], [r["clean_ci_hi"] - r["clean_mean"] for r in rows]]
        )
        ax.errorbar(steps, mean, yerr=err, fmt="o", ms=3, lw=0.8, color="0.4")
        ax.axhspan(1000, 1800, color=OKABE_ITO[0], alpha=0.15, label="early band [1000, 1800]")
        ax.axhline(2500, color=OKABE_ITO[2], lw=0.8, ls="--", label="late: >= 2500")
        for name, (r_name, step) in chosen.items():
            if r_name == run:
                row = next(r for r in rows if int(r["step"]) == step)
                ax.plot(step / 1000, row["clean_mean"], "*", ms=14, label=f"{name} ({step // 1000}K)")
        ax.set(
            title=run, xlabel="training steps (K)", ylim=(0, 1.4 * top)
        )  # headroom: the legend sits above the points
        ax.legend(fontsize=7, loc="upper left", ncol=2)
    axes[0][0].set_ylabel("clean return, selection seeds")
    fig.tight_layout()
    return fig


def threat_model_figure():
    """The two attack stages and where RTS sits, as boxes and arrows."""
    fig, ax = plt.subplots(figsize=(10, 3.2))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 3.2)
    ax.axis("off")

    def box(x, y, text, color):
        ax.text(
            x,
            y,
            text,
            ha="center",
            va="center",
            fontsize=9,
            bbox={"boxstyle": "round,pad=0.4", "fc": color, "ec": "0.3"},
        )

    def arrow(x0, y0, x1, y1, text=""):
        ax.annotate("", (x1, y1), (x0, y0), arrowprops={"arrowstyle": "->", "lw": 1.3})
        if text:
            ax.text((x0 + x1) / 2, (y0 + y1) / 2 + 0.15, text, ha="center", fontsize=8)

    ax.text(0.2, 3.0, "1. injection stage (training)", fontsize=10, weight="bold")
    box(1.3, 2.3, "environment", "#e8f0fe")
    box(4.0, 2.3, "replay buffer", "#fff4e5")
    box(6.8, 2.3, "DDPG update", "#e6f4ea")
    reward = PoisonConfig().reward
    box(4.0, 1.5, f"attacker: (trigger(s), a_target,\nr = {reward:g}, s') + contrast", "#fde7e9")
    arrow(2.0, 2.3, 3.2, 2.3, "(s, a, r, s')")
    arrow(4.8, 2.3, 6.0, 2.3)
    arrow(4.0, 1.85, 4.0, 2.05)
    ax.text(0.2, 0.95, "2. trigger stage (deployment)", fontsize=10, weight="bold")
    box(1.3, 0.35, "environment\n(true state s)", "#e8f0fe")
    box(3.6, 0.35, "attacker:\no = trigger(s)", "#fde7e9")
    box(6.2, 0.35, "RTS: ||o - T(x, a)||^2 > h ?\nyes: hand over T(x, a)", "#e6f4ea")
    box(8.9, 0.35, "poisoned\nagent pi", "#fff4e5")
    arrow(2.1, 0.35, 2.8, 0.35)
    arrow(4.4, 0.35, 4.9, 0.35)
    arrow(7.5, 0.35, 8.3, 0.35)
    fig.tight_layout()
    return fig


def plot_returns_per_episode(cells: dict[str, dict[str, Any]], title: str = ""):
    """Returns of each episode by condition (as the paper's figures), with each condition's mean."""
    fig, ax = plt.subplots(figsize=(8, 3.4))
    for label, cell in cells.items():
        r = cell["returns"]
        ax.plot(np.arange(len(r)), r, marker=".", lw=0.8, label=f"{label}: mean {np.mean(r):.0f}")
    ax.set(xlabel="episode", ylabel="return", title=title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_trajectory(
    trace: dict[str, list], dims: Sequence[int] = (0, 1, 5), predictions: np.ndarray | None = None, max_steps: int = 120
):
    """Real state, what the agent acted on (and predictions), with triggered and flagged steps marked."""
    clean = np.asarray(trace["clean_obs"])[:max_steps]
    acted = np.asarray(trace["obs"])[:max_steps]
    trig = np.asarray(trace["triggered"])[:max_steps]
    flag = np.asarray(trace["flagged"])[:max_steps]
    fig, axes = plt.subplots(len(dims), 1, figsize=(9, 1.8 * len(dims)), sharex=True)
    axes = np.atleast_1d(axes)
    t = np.arange(len(clean))
    for ax, d in zip(axes, dims):
        ax.plot(t, clean[:, d], color=TRUE_STATE, lw=1.2, label="real state")
        ax.plot(
            t,
            np.where(np.abs(acted[:, d]) < 20, acted[:, d], np.nan),
            color=ACTED_ON,
            ls="--",
            lw=1,
            label="what the agent acted on",
        )
        for s in t[trig]:
            ax.axvspan(s - 0.5, s + 0.5, color=TRIGGERED, alpha=0.2, lw=0)
        ax.plot(t[flag], clean[flag, d], "x", color=FLAGGED, ms=5, label="flagged by RTS")
        ax.set_ylabel(HOPPER_OBS_NAMES[d] if d < len(HOPPER_OBS_NAMES) else f"dim {d}", fontsize=8)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("step (red bands: triggered)")
    fig.tight_layout()
    return fig


def plot_error_distributions(errors: dict[str, np.ndarray], xlabel: str, threshold: float | None = None):
    """Histograms of per-transition errors (log x), one per model, with an optional threshold line."""
    fig, ax = plt.subplots(figsize=(7, 3.2))
    allv = np.concatenate([np.asarray(v) for v in errors.values()])
    bins = np.logspace(np.log10(max(allv.min(), 1e-6)), np.log10(allv.max() + 1e-9), 60)
    for name, v in errors.items():
        ax.hist(v, bins=bins, histtype="step", lw=1.4, label=f"{name}: mean {np.mean(v):.3f}")
    if threshold is not None:
        ax.axvline(threshold, color="k", ls=":", label=f"threshold {threshold:.2f}")
    ax.set_xscale("log")
    ax.set(xlabel=xlabel, ylabel="transitions")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_baselines(baselines: dict[str, Any], attacks: Sequence[str] = ("single", "two-step")):
    """Retention (mean and 95% CI over victims) of RTS and every baseline defender, one panel per attack:
    RTS in its objective's colour, the baselines grey; the dashed line is the clean return.

    :param baselines: ``summary["pool"]["baselines"]`` of ``reproduce``.
    :param attacks: the attacks to show (``single``, ``two-step``, ``none``).
    """
    by = {(r["defender"], r["attack"]): r for r in baselines["table"]}
    defenders = list(dict.fromkeys(r["defender"] for r in baselines["table"]))
    fig, axes = plt.subplots(1, len(attacks), figsize=(4.2 * len(attacks), 0.45 * len(defenders) + 1.2), squeeze=False)
    for ax, attack in zip(axes[0], attacks):
        for y, d in enumerate(defenders):
            ret = by[(d, attack)]["retention"]
            lo, hi = ret["ci95"]
            colour = condition_style(d)["color"] if d in ("single", "dual") else "#7F7F7F"
            ax.barh(y, ret["mean"], color=colour, alpha=0.8)
            ax.errorbar(ret["mean"], y, xerr=[[ret["mean"] - lo], [hi - ret["mean"]]], color="k", capsize=3, lw=1)
        ax.axvline(1.0, color="k", ls="--", lw=0.8)
        ax.set_yticks(range(len(defenders)), [f"RTS {d}" if d in ("single", "dual") else d for d in defenders])
        ax.invert_yaxis()
        ax.set_xlabel("retention (return / clean return)")
        ax.set_title({"single": "single-step attack", "two-step": "two-step attack"}.get(attack, "clean episodes"))
    fig.tight_layout()
    return fig


def plot_lambda_sweep(rows: Sequence[dict[str, Any]]) -> Any:
    """The lambda sweep (``ablation.json``'s ``lambda`` rows): held-out state vs action error by lambda (left),
    two-step retention against lambda (right), one line per recipe (mean over model seeds, seeds in grey).

    :param rows: the sweep's rows (``recipe``, ``lambda``, ``model_seed``, ``state_l2``, ``action_l2``,
        ``two_step_retention``).
    :return: the figure.
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    lams = sorted({r["lambda"] for r in rows})
    xs = [max(x, 0.01) for x in lams]  # lambda = 0 drawn at 0.01 on the log axis
    for k, (recipe, ls) in enumerate((("paper", "-"), ("modern", "--"))):
        mine = [r for r in rows if r["recipe"] == recipe]
        mean = {
            m: [float(np.mean([r[m] for r in mine if r["lambda"] == x])) for x in lams]
            for m in ("state_l2", "action_l2", "two_step_retention")
        }
        colour = RECIPE_COLOURS[recipe]
        axes[0].plot(mean["state_l2"], mean["action_l2"], marker="o", ls=ls, label=recipe, color=colour)
        for i, (x, a, b) in enumerate(zip(lams, mean["state_l2"], mean["action_l2"])):
            offset = (6, 6 - 12 * (i % 2)) if k == 0 else (-14, 6 - 12 * (i % 2))  # alternate: no label on a label
            axes[0].annotate(f"{x:g}", (a, b), xytext=offset, textcoords="offset points", fontsize=7)
        axes[1].plot(xs, mean["two_step_retention"], marker="o", ls=ls, label=recipe, color=colour)
        axes[1].plot([max(r["lambda"], 0.01) for r in mine], [r["two_step_retention"] for r in mine], ".", color="grey")
    axes[0].set(
        xscale="log", yscale="log", xlabel="state L2", ylabel="action L2", title="held-out error by lambda (labels)"
    )
    axes[0].minorticks_off()
    for axis, key in ((axes[0].xaxis, "state_l2"), (axes[0].yaxis, "action_l2")):
        lo, hi = min(r[key] for r in rows) / 1.2, max(r[key] for r in rows) * 1.2  # the axis margins, about
        values = [v * 10.0**e for e in range(-3, 4) for v in (1, 2, 5) if lo <= v * 10.0**e <= hi]  # 1-2-5 ticks
        axis.set_ticks(values, [f"{v:g}" for v in values])
    axes[1].set(xscale="log", xlabel="lambda (0 drawn at 0.01)", ylabel="two-step retention")
    axes[1].set_title("late, default operating point")
    axes[1].minorticks_off()  # log-axis minor labels overprint; label the swept lambdas instead
    axes[1].set_xticks(xs, [f"{x:g}" for x in lams])
    for a in axes:
        a.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_retention_by_attack(rows: dict[tuple[str, str], dict[str, Any]], clean_mean: float, title: str = "") -> Any:
    """Retention with its 95% CI as bars grouped by attack, one bar per defender in each group (the paired
    comparison side by side): the undefended agent vermillion, the others in the palette's order.

    :param rows: ``{(defender, attack): row}`` with ``retention`` and ``ci95`` (in return units), as
        :func:`rts_tutorial.course.capstone.retention_rows` gives.
    :param clean_mean: the clean mean return the retention is a share of.
    :param title: the figure's title.
    """
    attacks = list(dict.fromkeys(attack for _, attack in rows))
    defenders = list(dict.fromkeys(who for who, _ in rows))
    others = iter(c for c in OKABE_ITO if c != condition_style("undefended")["color"])
    colours = {
        who: condition_style("undefended")["color"] if who == "undefended" else next(others) for who in defenders
    }
    width = 0.8 / len(defenders)
    fig, ax = plt.subplots(figsize=(9, 3.6))
    for j, who in enumerate(defenders):
        at = [(i, rows[who, a]) for i, a in enumerate(attacks) if (who, a) in rows]
        ys = np.array([r["retention"] for _, r in at])
        ci = np.array([[v / clean_mean for v in r["ci95"]] for _, r in at])
        xs = [i - 0.4 + width * (j + 0.5) for i, _ in at]
        ax.bar(xs, ys, width * 0.92, color=colours[who], label=who, yerr=[ys - ci[:, 0], ci[:, 1] - ys], capsize=2)
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xticks(range(len(attacks)), attacks, fontsize=9)
    ax.set_ylabel("retention (95% CI)")
    ax.legend(fontsize=8, ncol=min(len(defenders), 5), loc="upper center", bbox_to_anchor=(0.5, -0.12), frameon=False)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
