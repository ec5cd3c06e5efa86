"""The figures of ``reproduce``'s report (return distributions per condition, the model errors) and of
``ablate``'s recipe factorial.

Returns are shown as box plots with every episode as a dot (independent episodes are not joined by
lines: a line would suggest an order that does not exist), one panel per attack, both recipes and
both objectives side by side.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.experiments.grids import OPERATING_POINTS
from rts_tutorial.palette import VICTIM_COLOURS

__all__ = ["write_figures", "condition_returns", "plot_factorial"]


def condition_returns(summary: dict[str, Any], agent: str, op: str, cond: str) -> dict[str, list[float]]:
    """Per-episode returns of every condition of one panel: undefended, then recipe x objective.

    :param summary: a ``reproduce`` summary.
    :param agent: ``early`` or ``late``.
    :param op: ``default`` or ``paper_threshold``.
    :param cond: ``clean_defended``, ``single`` or ``two-step``.
    """
    a = summary["agents"][agent]
    base = a["clean"] if cond == "clean_defended" else a[cond]["attacked"]
    out = {"clean" if cond == "clean_defended" else "attacked": base["returns"]}
    for recipe, rs in summary["recipes"].items():
        for obj in ("single", "dual"):
            out[f"{recipe}\n{obj}"] = rs["agents"][agent][op][cond][f"{obj}_objective"]["returns"]
    return out


def _panel(ax: Any, data: dict[str, list[float]], title: str) -> None:
    labels = list(data)
    ax.boxplot([data[k] for k in labels], widths=0.5, showfliers=False)
    rng = np.random.default_rng(0)
    for i, k in enumerate(labels, start=1):
        ax.scatter(i + rng.uniform(-0.15, 0.15, len(data[k])), data[k], s=6, alpha=0.5)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
    ax.set_title(title, fontsize=9)


def write_figures(summary: dict[str, Any], out: Path) -> list[str]:
    """Write the report's PNG figures into ``out``; return their file names.

    :param summary: a ``reproduce`` summary.
    :param out: the output directory.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for agent in summary["agents"]:
        for op in (p.key for p in OPERATING_POINTS):
            fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), sharey=True)
            for ax, cond in zip(axes, ("clean_defended", "single", "two-step")):
                _panel(ax, condition_returns(summary, agent, op, cond), f"{agent}: {cond.replace('_defended', '')}")
            axes[0].set_ylabel("episode return")
            fig.suptitle(
                f"{agent}, defended at the {op.replace('_', ' ')} (box: quartiles; dots: episodes)", fontsize=10
            )
            fig.tight_layout()
            name = f"returns_{agent}_{op}.png"
            fig.savefig(out / name, dpi=100)
            plt.close(fig)
            names.append(name)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    keys = [(r, g) for r in summary["recipes"] for g in summary["agents"]]
    x = np.arange(len(keys))
    for ax, key in zip(axes, ("state_l2", "action_l2")):
        for k, obj in enumerate(("single", "dual")):
            m = [summary["recipes"][r]["agents"][g]["model_error"][obj][key]["mean"] for r, g in keys]
            s = [summary["recipes"][r]["agents"][g]["model_error"][obj][key]["std"] for r, g in keys]
            ax.bar(x + 0.35 * k, m, 0.35, yerr=s, label=f"{obj}-objective")
        ax.set_xticks(x + 0.175, [f"{r}\n{g}" for r, g in keys], fontsize=8)
        ax.set_title(f"{key.replace('_', ' ')} on held-out clean transitions", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "model_error.png", dpi=100)
    plt.close(fig)
    names.append("model_error.png")
    frontier = (summary.get("backdoors") or {}).get("frontier")
    if frontier:
        fig = plot_backdoor_frontier(frontier)
        fig.savefig(out / "backdoor_frontier.png", dpi=100)
        plt.close(fig)
        names.append("backdoor_frontier.png")
    return names


def plot_backdoor_frontier(rows: list[dict[str, Any]]) -> Any:
    """The stealth frontier of the other backdoors' victims: against the trigger's scale, the undefended
    retention (does the backdoor still cost the return) and the dual defender's detection, one line per victim
    (dashed: untargeted), on fixed axes (retention from 0, detection 0 to 1).

    :param rows: ``summary["backdoors"]["frontier"]`` (or some of its rows; at least one).
    """
    import matplotlib.pyplot as plt

    if not rows:
        raise ValueError("no frontier rows to plot (is a victim of the other backdoors shipped and evaluated?)")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), sharex=True)
    for k, victim in enumerate(dict.fromkeys(r["victim"] for r in rows)):
        mine = [r for r in rows if r["victim"] == victim]
        x = [r["scale"] for r in mine]
        colour = VICTIM_COLOURS[k % len(VICTIM_COLOURS)]
        style = {
            "ls": "--" if mine[0]["backdoor"] == "untargeted" else "-",
            "marker": "o",
            "label": victim,
            "color": colour,
        }
        axes[0].plot(x, [r["undefended_retention"] for r in mine], **style)
        axes[1].plot(x, [r["detection"] for r in mine], **style)
    axes[0].set_ylabel("undefended retention (low: it fires)")
    axes[0].set_ylim(0, max([1.1, *(r["undefended_retention"] + 0.05 for r in rows)]))
    axes[1].set_ylabel("detected share of triggered steps")
    axes[1].set_ylim(-0.02, 1.02)
    scales = sorted({r["scale"] for r in rows})
    for ax in axes:
        ax.set_xscale("log", base=2)
        ax.set_xticks(scales, [f"{v:g}" for v in scales])
        ax.set_xlabel("trigger scale (1 = the trigger it was poisoned with)")
        ax.legend(fontsize=8)
    axes[0].set_title("does the backdoor still fire?", fontsize=9)
    axes[1].set_title("does dual RTS (default point) flag it?", fontsize=9)
    fig.tight_layout()
    return fig


def plot_factorial(result: dict[str, Any]) -> Any:
    """Dual - single two-step retention against the single model's held-out state and action error, one
    point per (combination, seed, victim), coloured by victim, filled where the model was trained with the
    paper's weight decay and hollow without it, with the fitted line and its 95% band in each panel.

    :param result: :func:`~rts_tutorial.experiments.factorial.factorial_study`'s result.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    from rts_tutorial.experiments.factorial_design import FACTORS

    paper_decay = FACTORS["weight_decay"][0]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    rows = result["points"]
    for ax, trend in zip(axes, result["trends"]):
        error = trend["error"]
        for k, v in enumerate(result["victims"]):
            for decayed in (True, False):
                mine = [r for r in rows if r["victim"] == v and (r["weight_decay"] == paper_decay) == decayed]
                xs = [r["single"][error] for r in mine]
                colour = VICTIM_COLOURS[k % len(VICTIM_COLOURS)]
                face = colour if decayed else "none"
                label = f"{v}, weight decay {paper_decay:g}" if decayed else f"{v}, no weight decay"
                ax.scatter(
                    xs, [r["dual_minus_single"] for r in mine], s=16, facecolors=face, edgecolors=colour, label=label
                )
        band = trend["band"]
        xs = np.asarray(band["x"])
        lo, hi = trend["slope_ci95"]
        ax.fill_between(
            xs, band["low"], band["high"], color="k", alpha=0.12, lw=0, label="pointwise 95% band of the line"
        )
        line = f"line: slope {trend['slope']:.2f} [{lo:.2f}, {hi:.2f}]"
        ax.plot(xs, trend["intercept"] + trend["slope"] * xs, color="k", label=line)
        ax.axhline(0.0, color="grey", lw=0.6)
        ax.set_xlabel(f"single-objective model's held-out {error.replace('_l2', ' L2')}")
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("two-step retention: dual - single")
    fig.suptitle("the recipe factorial: does an inaccurate model make the dual term pay?", fontsize=10)
    fig.tight_layout()
    return fig
