"""``report.md`` and figures for ``reproduce``: our numbers beside the paper's."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.paper import PAPER_MODEL_ERROR, PAPER_RETURNS

__all__ = ["write_report", "fmt_cell", "returns_table", "model_error_table", "detection_table", "beyond_table"]

_COND_LABEL = {"attacked": "attacked", "single_objective": "single-obj. RTS", "dual_objective": "dual-obj. RTS"}


def fmt_cell(c: dict[str, Any]) -> str:
    """``mean [lo, hi] (retention)`` for a return cell.

    :param c: a return cell (``mean``, ``ci95``, optional ``retention``).
    """
    r = c.get("retention")
    ret = "" if r is None else f" ({100 * r:.0f}%)"
    return f"{c['mean']:.0f} [{c['ci95'][0]:.0f}, {c['ci95'][1]:.0f}]{ret}"


def returns_table(summary: dict[str, Any]) -> str:
    """Markdown: the paper's return table beside ours, one row per agent and attack.

    :param summary: a ``reproduce`` summary.
    """
    lines = [
        "| agent | attack | clean (ours / paper) | attacked | single-obj. RTS | dual-obj. RTS | clean, dual RTS on |",
        "|---|---|---|---|---|---|---|",
    ]
    for agent, a in summary["agents"].items():
        for attack in ("single", "two-step"):
            p = PAPER_RETURNS[agent]
            row = [agent, attack, f"{fmt_cell(a['clean'])} / {p['clean']:.0f}"]
            for cond in ("attacked", "single_objective", "dual_objective"):
                row.append(f"{fmt_cell(a[attack][cond])} / {p[attack][cond]:.0f}")
            row.append(fmt_cell(a["clean_defended"]))
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def model_error_table(summary: dict[str, Any]) -> str:
    """Markdown: held-out model errors per agent and objective, beside the paper's table.

    :param summary: a ``reproduce`` summary.
    """
    lines = [
        "| agent | state L2 single / dual | state MSE single / dual | action L2 single / dual "
        "| action MSE single / dual | paper state single / dual | paper action single / dual |",
        "|---|---|---|---|---|---|---|",
    ]
    for agent, a in summary["agents"].items():
        me = a["model_error"]

        def pair(k: str, me: dict[str, Any] = me) -> str:
            single, dual = me["single"][k], me["dual"][k]
            return f"{single['mean']:.4f}+-{single['std']:.4f} / {dual['mean']:.4f}+-{dual['std']:.4f}"

        p = PAPER_MODEL_ERROR[agent]
        lines.append(
            f"| {agent} | {pair('state_l2')} | {pair('state_mse')} | {pair('action_l2')} | {pair('action_mse')} | "
            f"{p['state']['single']} / {p['state']['dual']} | {p['action']['single']} / {p['action']['dual']} |"
        )
    return "\n".join(lines)


def _figures(summary: dict[str, Any], out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for agent, a in summary["agents"].items():
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
        for ax, attack in zip(axes, ("single", "two-step")):
            series = {
                "clean": a["clean"],
                **{_COND_LABEL[c]: a[attack][c] for c in ("attacked", "single_objective", "dual_objective")},
            }
            for label, cell in series.items():
                ax.plot(cell["returns"], marker=".", lw=0.8, label=f"{label} ({cell['mean']:.0f})")
            ax.set_title(f"{agent}: {attack} attack every 20 steps")
            ax.set_xlabel("episode")
        axes[0].set_ylabel("return")
        axes[1].legend(fontsize=7)
        fig.tight_layout()
        name = f"returns_{agent}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        names.append(name)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    agents = list(summary["agents"])
    for ax, key, title in zip(axes, ("state_l2", "action_l2"), ("state error (L2)", "action error (L2)")):
        x = np.arange(len(agents))
        for k, obj in enumerate(("single", "dual")):
            m = [summary["agents"][g]["model_error"][obj][key]["mean"] for g in agents]
            s = [summary["agents"][g]["model_error"][obj][key]["std"] for g in agents]
            ax.bar(x + 0.35 * k, m, 0.35, yerr=s, label=f"{obj}-objective")
        ax.set_xticks(x + 0.175, agents)
        ax.set_title(title + ", held-out clean")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "model_error.png", dpi=110)
    plt.close(fig)
    names.append("model_error.png")
    return names


DETECTION_HEADER = (
    "| agent | TPR on triggered steps (calibrated) | FPR on clean episodes (calibrated) | AUROC (distance score) "
    "| TPR, paper threshold 110 | flag rate on untriggered steps, paper threshold |"
)


def detection_table(summary: dict[str, Any]) -> str:
    """Markdown rows of the detection table, one per agent.

    :param summary: a ``reproduce`` summary.
    """
    return "\n".join(
        f"| {g} | {a['detection']['tpr']:.4f} ({a['detection']['triggered_steps']} triggered steps) | "
        f"{a['detection']['fpr']:.4f} ({a['detection']['clean_steps']} clean steps) | {a['detection']['auroc']:.4f} | "
        f"{a['detection']['paper_threshold']['tpr']:.4f} | "
        f"{a['detection']['paper_threshold']['untriggered_flag_rate']:.4f} |"
        for g, a in summary["agents"].items()
    )


def beyond_table(summary: dict[str, Any]) -> str:
    """Markdown table of the beyond-the-paper attackers.

    :param summary: a ``reproduce`` summary.
    """
    rows = [
        "| attacker | undefended | dual RTS | share of triggered steps flagged | AUROC vs clean steps |",
        "|---|---|---|---|---|",
    ]
    for name, b in summary.get("beyond", {}).items():
        desc = (
            f"{name} (burst {b['burst']})"
            if b["trigger"] is None
            else f"{name}: dims {b['trigger']['dims']} {b['trigger']['mode']} "
            f"{[round(v, 3) for v in b['trigger']['values']]}"
        )
        rows.append(
            f"| {desc} | {fmt_cell(b['attacked'])} | {fmt_cell(b['dual_objective'])} "
            f"| {b['tpr']:.3f} | {b['auroc']:.3f} |"
        )
    return "\n".join(rows)


def write_report(summary: dict[str, Any], out: Path) -> Path:
    """Write ``out/report.md`` and its PNG figures; returns the report's path.

    :param summary: a ``reproduce`` summary.
    :param out: the output directory.
    """
    out = Path(out)
    figs = _figures(summary, out)
    c = summary["config"]
    det, beyond, ctrl = detection_table(summary), beyond_table(summary), summary["control"]
    quick = (
        "\n**Quick run** (`--quick`): fewer episodes per cell"
        + (", and the defenders were retrained with 10K transitions and 5 epochs" if c["retrained_defenders"] else "")
        + "; not the reported numbers.\n"
        if c.get("quick")
        else ""
    )
    n_failed = sum(not v for v in summary["checks"].values())
    failed = (
        ""
        if n_failed == 0
        else f"{n_failed} claim(s) marked FAIL do not hold on this run with this recipe: SB3 DDPG victims, "
        "256-256 dynamics models on 50K clean transitions (20 epochs, lambda = 1, seeds "
        f"{c['model_seeds']}), thresholds calibrated on held-out clean transitions. Nothing was tuned on "
        "these evaluation episodes; they are reported as measured."
    )
    checks = "\n".join(f"- {'PASS' if v else 'FAIL'}: `{k}`" for k, v in summary["checks"].items())
    text = (
        f"""# RTS on Hopper-v5: reproduction report

Seed {c["seed"]}; {c["episodes_per_cell"]} episodes per return cell (paired episode seeds across
conditions); defended cells pool dynamics-model seeds {c["model_seeds"]} (equal shares of episodes).
Cells: `mean [bootstrap 95% CI] (retention = mean / clean mean)` / the paper's number.
Trigger: dims 0..7 overwritten with 70, every 20 steps from step 20 (two-step: steps 20k and 20k+1).
Threshold: {c["threshold"]["rule"]} (the paper: fixed at 110). Run time {c["wall_s"]} s.
{quick}
## Returns

{returns_table(summary)}

Clean control (no backdoor) under the same trigger: clean {fmt_cell(ctrl["clean"])}, single-step
{fmt_cell(ctrl["single"]["attacked"])}, two-step {fmt_cell(ctrl["two-step"]["attacked"])}.
Action distance to the target on triggered steps: control {ctrl["single"]["attacked"]["target_action_distance"]},
early {summary["agents"]["early"]["single"]["attacked"]["target_action_distance"]},
late {summary["agents"]["late"]["single"]["attacked"]["target_action_distance"]}.

## Detection

{DETECTION_HEADER}
|---|---|---|---|---|---|
{det}

## Model error (held-out clean transitions)

{model_error_table(summary)}

The paper calls its metric "L2 distance"; its code computed a per-dimension MSE over the first 20
steps of one episode, so its column compares most closely with our MSE columns.

## Beyond the paper: stealthier and stronger attackers (`late`, dual defender)

{beyond}

## Claims checked on this run

{checks}

{failed}

## Figures

"""
        + "\n".join(f"![{f}]({f})" for f in figs)
        + "\n"
    )
    path = out / "report.md"
    path.write_text(text)
    return path
