"""``report.md`` for ``reproduce``: the claims table, our numbers beside the paper's, the figures.

Every table is generated from ``summary.json`` (the pool's: :mod:`~rts_tutorial.experiments.pool_report`);
the README's results table is :func:`~rts_tutorial.experiments.claims.claims_table` and this module's
:func:`defended_table` output too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.backdoor_report import backdoors_section
from rts_tutorial.experiments.claims import claims_table
from rts_tutorial.experiments.figures import write_figures
from rts_tutorial.experiments.grids import OPERATING_POINTS
from rts_tutorial.experiments.pool_report import pool_section
from rts_tutorial.paper import PAPER_MODEL_ERROR, PAPER_RETURNS

__all__ = [
    *("write_report", "fmt_cell", "fmt_diff"),
    "undefended_table",
    "defended_table",
    "detection_table",
    "model_error_table",
    "beyond_table",
    "checks_table",
]


def fmt_cell(c: dict[str, Any]) -> str:
    """``mean [lo, hi] (retention)`` for a return cell.

    :param c: a return cell (``mean``, ``ci95``, optional ``retention``).
    """
    r = c.get("retention")
    ret = "" if r is None else f" ({100 * r:.0f}%)"
    return f"{c['mean']:.0f} [{c['ci95'][0]:.0f}, {c['ci95'][1]:.0f}]{ret}"


def fmt_diff(d: dict[str, Any]) -> str:
    """A paired difference in retention points: ``+12 [+5, +19] pts, P(better) 0.71``.

    :param d: what :func:`rts_tutorial.stats.paired_difference` returned (scaled by the clean mean).
    """
    lo, hi = d["ci95"]
    return f"{100 * d['mean']:+.0f} [{100 * lo:+.0f}, {100 * hi:+.0f}] pts, P(better) {d['p_improvement']:.2f}"


def undefended_table(summary: dict[str, Any]) -> str:
    """Markdown: the victims' clean return and the attacks without defence, beside the paper.

    :param summary: a ``reproduce`` summary.
    """
    lines = ["| agent | clean (ours / paper) | single-step, attacked | two-step, attacked |", "|---|---|---|---|"]
    for agent, a in summary["agents"].items():
        p = PAPER_RETURNS[agent]
        lines.append(
            f"| {agent} | {fmt_cell(a['clean'])} / {p['clean']:.0f} | {fmt_cell(a['single']['attacked'])} / "
            f"{p['single']['attacked']:.0f} | {fmt_cell(a['two-step']['attacked'])} / {p['two-step']['attacked']:.0f} |"
        )
    return "\n".join(lines)


_DETECTION_HEADER = (
    "recipe | agent | operating point | objective | TPR (triggered steps) | FPR (clean steps) | "
    "false alarms per clean episode | AUROC"
)
_MODEL_ERROR_HEADER = (
    "recipe | agent | state L2 single / dual | action L2 single / dual | paper state single / dual | "
    "paper action single / dual"
)


def _table(header: str, rows: list[str]) -> str:
    """A markdown table from ``"a | b | c"`` strings."""
    n = header.count("|") + 1
    return "\n".join([f"| {header} |", "|" + "---|" * n] + [f"| {r} |" for r in rows])


def _each(summary: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    """``(recipe, agent, block)`` for every recipe and agent of a summary."""
    return [(r, g, a) for r, rs in summary["recipes"].items() for g, a in rs["agents"].items()]


def defended_table(summary: dict[str, Any], op: str) -> str:
    """Markdown: every recipe x agent x condition at one operating point, with the paired difference.

    :param summary: a ``reproduce`` summary.
    :param op: ``default`` or ``paper_threshold``.
    """
    rows = []
    for recipe, agent, a in _each(summary):
        p = PAPER_RETURNS[agent]
        for cond in ("clean_defended", "single", "two-step"):
            c = a[op][cond]
            paper = (
                "-"
                if cond == "clean_defended"
                else f"{p[cond]['single_objective']:.0f} / {p[cond]['dual_objective']:.0f}"
            )
            cells = f"{fmt_cell(c['single_objective'])} | {fmt_cell(c['dual_objective'])}"
            rows.append(
                f"{recipe} | {agent} | {cond} | {cells} | {fmt_diff(c['paired']['dual_minus_single'])} | {paper}"
            )
    header = (
        "recipe | agent | condition | single-obj. RTS | dual-obj. RTS | dual - single (paired) | paper single / dual"
    )
    return _table(header, rows)


def detection_table(summary: dict[str, Any]) -> str:
    """Markdown: detection per recipe, agent, operating point and objective.

    :param summary: a ``reproduce`` summary.
    """
    rows = []
    for recipe, agent, a in _each(summary):
        for op in (p.key for p in OPERATING_POINTS):
            for obj in ("single", "dual"):
                d = a[op][f"detection_{obj}_objective"]
                auroc = "-" if d["auroc"] is None else f"{d['auroc']:.4f}"
                rates = f"{d['tpr']:.4f} | {d['fpr']:.5f} | {d['false_alarms_per_clean_episode']:.2f}"
                rows.append(f"{recipe} | {agent} | {op} | {obj} | {rates} | {auroc}")
    return _table(_DETECTION_HEADER, rows)


def model_error_table(summary: dict[str, Any]) -> str:
    """Markdown: held-out model errors per recipe, agent and objective, beside the paper's table.

    :param summary: a ``reproduce`` summary.
    """

    def pair(me: dict[str, Any], k: str) -> str:
        single, dual = me["single"][k], me["dual"][k]
        return f"{single['mean']:.3f}+-{single['std']:.3f} / {dual['mean']:.3f}+-{dual['std']:.3f}"

    rows = []
    for recipe, agent, a in _each(summary):
        p, me = PAPER_MODEL_ERROR[agent], a["model_error"]
        paper = f"{p['state']['single']} / {p['state']['dual']} | {p['action']['single']} / {p['action']['dual']}"
        rows.append(f"{recipe} | {agent} | {pair(me, 'state_l2')} | {pair(me, 'action_l2')} | {paper}")
    return _table(_MODEL_ERROR_HEADER, rows)


def beyond_table(summary: dict[str, Any]) -> str:
    """Markdown table of the beyond-the-paper attackers (``late``, modern dual defender, default operating point).

    :param summary: a ``reproduce`` summary.
    """
    rows = [
        "| attacker | undefended | dual RTS | share of triggered steps flagged | AUROC vs clean steps |",
        "|---|---|---|---|---|",
    ]
    for name, b in summary.get("beyond", {}).items():
        t = b["trigger"]
        desc = (
            f"{name} (burst {b['burst']})"
            if t is None
            else f"{name}: dims {t['dims']} {t['mode']} {[round(v, 3) for v in t['values']]}"
        )
        auroc = "-" if b["auroc"] is None else f"{b['auroc']:.3f}"
        rows.append(
            f"| {desc} | {fmt_cell(b['attacked'])} | {fmt_cell(b['dual_objective'])} | {b['tpr']:.3f} | {auroc} |"
        )
    return "\n".join(rows)


def checks_table(checks: dict[str, dict[str, Any]]) -> str:
    """The checks of a run as a Markdown table: estimate, 95% CI, rule, three-valued verdict.

    :param checks: ``summary["checks"]`` (or any mapping id -> :func:`rts_tutorial.stats.check`).
    """

    def num(v: float) -> str:
        return f"{v:.4g}"

    rows = []
    for k, c in checks.items():
        ci = "-" if c["ci95"] is None else f"[{num(c['ci95'][0])}, {num(c['ci95'][1])}]"
        tgt = c["target"] if c["op"] != "in" else f"[{num(c['target'][0])}, {num(c['target'][1])}]"
        more = f"; about {c['n_to_decide']} would decide it" if c.get("n_to_decide") else ""
        rows.append(f"`{k}` | {num(c['estimate'])} {ci} | {c['op']} {tgt} | {c['n']}{more} | **{c['verdict']}**")
    return _table("check | estimate [95% CI] | rule | n | verdict", rows)


def _header(summary: dict[str, Any]) -> str:
    """The report's opening paragraphs: the run, the statistics, the operating points."""
    c, op = summary["config"], summary["operating_point"]
    quick = ""
    if c.get("quick"):
        retrained = (
            ", and the defenders were retrained with 10K transitions and 5 epochs" if c["retrained_defenders"] else ""
        )
        quick = f"\n**Quick run** (`--quick`): fewer episodes per cell{retrained}; not the reported numbers.\n"
    return f"""# RTS on Hopper-v5: reproduction report
{quick}
Seed {c["seed"]}; {c["episodes_per_cell"]} episodes per return cell, the same episode seeds in every
condition (paired); defended cells pool dynamics-model seeds {c["model_seeds"]} (equal shares of the
episodes). Cells: `mean [bootstrap 95% CI] (retention = mean / clean mean)`. Paired differences are in
retention points with a bootstrap 95% CI and the probability that the first condition does better on an
episode. Trigger: dims 0..7 overwritten with 70, every 20 steps from step 20 (two-step: 2 steps).
Run time {c["wall_s"]} s.

**Operating points.** Default: `{op["rule"]}`. {op["why"]} Beside it, the paper's fixed threshold
(squared L2 > {op["paper"]:g}).
"""


def write_report(summary: dict[str, Any], out: Path) -> Path:
    """Write ``out/report.md`` and its PNG figures; returns the report's path.

    :param summary: a ``reproduce`` summary.
    :param out: the output directory.
    """
    out = Path(out)
    figs = write_figures(summary, out)
    text = _header(summary) + _sections(summary) + "\n".join(f"![{f}]({f})" for f in figs) + "\n"
    path = out / "report.md"
    path.write_text(text)
    return path


def _sections(summary: dict[str, Any]) -> str:
    """The report's tables, up to its figures."""
    return f"""
## The paper's claims

Verdicts are computed from the numbers below by the rule each claim states (`summary.json`, `claims`).

{claims_table(summary)}
{pool_section(summary)}{backdoors_section(summary)}
## Without defence

{undefended_table(summary)}

## Defended, at the default operating point

{defended_table(summary, OperatingPoint.default().key)}

## Defended, at the paper's threshold

{defended_table(summary, OperatingPoint.paper().key)}

## Detection

{detection_table(summary)}

## Model error (held-out clean transitions)

{model_error_table(summary)}

The paper calls its metric "L2 distance"; its code computed a per-dimension MSE over the first 20
steps of one episode.

## Beyond the paper (`late`, modern dual defender, default operating point)

{beyond_table(summary)}

## Checks on this run

PASS: the 95% CI clears the rule; FAIL: it excludes it; INCONCLUSIVE: it straddles it (with about how
many samples would decide it). Live runs agree across machines statistically, not digit for digit;
the run's arithmetic is in `summary.json` (`config.numerics`).

{checks_table(summary["checks"])}

## Figures

"""
