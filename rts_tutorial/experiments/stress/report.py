"""``stress.md``: the checks table, every row, the figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rts_tutorial.experiments.stress.figures import STRESS_FIGURES
from rts_tutorial.experiments.stress.roc import point_key

__all__ = ["write_stress_report", "stress_table", "stress_baselines_table"]


def write_stress_report(result: dict[str, Any], out: Path) -> list[str]:
    """``OUT/stress.md`` and its figures; returns the figure file names.

    :param result: what :func:`stress` returned.
    :param out: the output directory.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for name, plot in STRESS_FIGURES.items():
        fig = plot(result)
        fig.savefig(out / name, dpi=80)
        plt.close(fig)
        names.append(name)

    cfg = result["config"]
    lines = [
        "# Breaking RTS: stress tests",
        "",
        f"Victim `{cfg['agent']}`; operating point `{cfg['default_rule']}` unless a row says otherwise. "
        f"Headline: {_headline_n(result)} episodes per condition over model seeds "
        f"{cfg['headline_model_seeds']}; sweeps: {cfg['episodes']} over {cfg['sweep_model_seeds']}; report "
        f"seeds of seed {cfg['seed']}. Made by `{cfg['command']}` in {cfg['wall_s']} s. Retention: mean "
        "return / mean clean undefended return on the same episode seeds (its CI treats the clean mean as fixed).",
        "",
        "## Checks",
        "",
        stress_table(result),
    ]
    if any(r["section"] == "baselines" for r in result["rows"]):
        lines += [
            "",
            "## Baselines (retention [95% CI], share of attacked steps flagged)",
            "",
            stress_baselines_table(result),
        ]
    lines += [
        "",
        "## Every row",
        "",
        "| section | attack | condition | n | retention [95% CI] | fell | flagged (attacked) | resynced | AUROC |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        fa = "-" if r["flagged_attacked"] is None else f"{r['flagged_attacked']:.2f}"
        lo, hi = r["retention_ci95"]
        cond = r["condition"] + (f" (m={r['window']})" if r["section"] == "windows" else "")
        key = point_key(r["section"], r["label"], r["threshold_rule"])
        roc = result["roc"].get(key) if r["condition"] == "dual/paper" else None
        au = f"{roc['auroc']:.3f}" if roc else "-"
        lines.append(
            f"| {r['section']} | {r['label']} | {cond} @{r['threshold_rule']} | {r['n']} | {r['retention']:.2f} "
            f"[{lo:.2f}, {hi:.2f}] | {r['fell']:.2f} | {fa} | {r['resynced_steps']} | {au} |"
        )
    lines += ["", *(f"![{n}]({n})" for n in names), ""]
    (out / "stress.md").write_text("\n".join(lines), encoding="utf-8")
    return names


def _headline_n(result: dict[str, Any]) -> int:
    """Episodes of a headline condition as run (``headline_episodes`` rounded up to a multiple of the seeds)."""
    return next(r["n"] for r in result["rows"] if r["section"] == "headline")


def stress_table(result: dict[str, Any]) -> str:
    """The checks of a stress run as a Markdown table (the README and ``stress.md`` show it).

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    """
    lines = ["| check | verdict | measured |", "|---|---|---|"]
    for c in result["checks"]:
        measured = ", ".join(
            f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
            for k, v in c["measured"].items()
            if c["id"] != "resync_one_shot_curve" or v == min(c["measured"].values())
        )
        lines.append(f"| {c['claim']} | {c['verdict']} | {measured} |")
    return "\n".join(lines)


def stress_baselines_table(result: dict[str, Any]) -> str:
    """Markdown: retention [95% CI] and the share of attacked steps flagged, per attack of the ``baselines``
    block, for dual RTS (paper rule) and every baseline, on the same episodes, at the default operating point.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result, run with ``with_baselines``.
    """
    base = [r for r in result["rows"] if r["section"] == "baselines"]
    if not base:
        raise ValueError("this stress run has no baselines block (run it with `with_baselines`)")
    names = list(dict.fromkeys(r["condition"] for r in base))

    def cell(r: dict[str, Any]) -> str:
        lo, hi = r["retention_ci95"]
        flag = "" if r["flagged_attacked"] is None else f" ({100 * r['flagged_attacked']:.0f}% flagged)"
        return f"{r['retention']:.2f} [{lo:.2f}, {hi:.2f}]{flag}"

    shown = [n.replace("dual/paper", "dual RTS") for n in names]
    lines = ["| attack | " + " | ".join(shown) + " |", "|---|" + "---|" * len(names)]
    for label in dict.fromkeys(r["label"] for r in base):
        mine = {r["condition"]: r for r in base if r["label"] == label}
        lines.append(f"| {label} | " + " | ".join(cell(mine[n]) for n in names) + " |")
    return "\n".join(lines)
