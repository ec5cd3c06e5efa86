"""The victim pool's section of ``report.md``: each claim pooled over the victims, and per victim.

>>> pool_section({})
''
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["pool_claims_table", "pool_victims_table", "baselines_table_md", "pool_section", "variance_table"]
__all__ += ["variance_note", "measure_text", "measures_text", "decide_note", "rate_text"]


def measure_text(m: dict[str, Any]) -> str:
    """``mean [lo, hi]`` of a measure."""
    return f"{m['mean']:.2f} [{m['ci95'][0]:.2f}, {m['ci95'][1]:.2f}]"


def measures_text(row: dict[str, Any]) -> str:
    """A row's measures with CIs, ``; ``-separated."""
    return "; ".join(
        f"{k} {measure_text(m)}" for k, m in row["measures"].items() if isinstance(m, dict) and "ci95" in m
    )


def _where(row: dict[str, Any]) -> str:
    """``recipe, operating point`` of a defence claim, ``undefended`` otherwise."""
    return f"{row['recipe']}, {row['operating_point']}" if row["recipe"] else "undefended"


def decide_note(row: dict[str, Any]) -> str:
    """For an open pooled verdict: the binding condition, what is decided already, and how many victims would
    decide it at 80% power."""
    if "binding" not in row:
        return ""
    n = row.get("victims_to_decide")
    size = (
        "no number of victims (the estimate sits on the boundary)"
        if not n
        else ("over 1,000 victims" if n > 1000 else f"about {n} victims in all")
    )
    done = f"already decided on {', '.join(row['decided_on'])}; " if row.get("decided_on") else ""
    return f" ({done}binding: {row['binding']}; {size} would decide it at 80% power)"


def pool_claims_table(pool: dict[str, Any]) -> str:
    """Markdown: each claim pooled over the poisoned victims, with the verdict decided at Holm's level."""
    lines = [
        "| claim | where | pooled (95% CI: hull of the victim -> seed -> episode bootstrap and the victim-level t) "
        "| verdict (at Holm's level) | Holm-adjusted p |",
        "|---|---|---|---|---|",
    ]
    for r in pool["claims"]:
        p = r.get("p_holm")
        holm = "-" if p is None else f"{p:.3f}"
        notes = [r[k] for k in ("holm_note", "note") if r.get(k)]
        verdict = r["verdict"] + decide_note(r) + "".join(f"; {n}" for n in notes)
        lines.append(f"| `{r['id']}` | {_where(r)} | {measures_text(r) or '-'} | {verdict} | {holm} |")
    return "\n".join(lines)


def variance_table(rows: list[dict[str, Any]], where: Callable[[dict[str, Any]], str] | None = None) -> str:
    """Markdown: for each pooled measure with a variance split, where its CI's width comes from (each level's
    share of the variance of the pooled mean), the episode term's share of the width, and the episodes per
    lowest cluster that would bring that share to a quarter.

    :param rows: claim rows with ``measures``.
    :param where: a row's setting, for the table (default: recipe and operating point, or "undefended").
    """
    where = where or _where
    lines = [
        "| claim | where | measure | victim | model seed | episode | episode term / CI width | episodes a seed "
        "for a quarter |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for key, m in r["measures"].items():
            v = m.get("variance_split") if isinstance(m, dict) else None
            if not v:
                continue
            sh = v["shares"]
            cells = ["-" if sh.get(k) is None else f"{100 * sh[k]:.0f}%" for k in ("victim", "model_seed", "episode")]
            share = v.get("episode_width_share")
            lines.append(
                f"| `{r['id']}` | {where(r)} | {key} | "
                + " | ".join(cells)
                + f" | {'-' if share is None else f'{share:.2f}'} | {v.get('episodes_for_quarter', '-')} |"
            )
    return "\n".join(lines)


def variance_note(rows: list[dict[str, Any]], episodes: int, seeds: int) -> str:
    """One sentence: how many pooled measures the episode noise limits (its share of the CI's width above a
    quarter), and what it would take.

    :param rows: claim rows with ``measures``.
    :param episodes: episodes a condition and victim.
    :param seeds: model seeds they are split among.
    """
    splits = [m.get("variance_split") for r in rows for m in r["measures"].values() if isinstance(m, dict)]
    splits = [v for v in splits if v and v.get("episode_width_share") is not None]
    over = [v for v in splits if v["episode_width_share"] > 0.25]
    if not splits:
        return ""
    if not over:
        return f"Episode noise is at most a quarter of every pooled CI's width ({len(splits)} measures)."
    need = max(v["episodes_for_quarter"] for v in over)
    return (
        f"Episode noise is more than a quarter of the CI's width for {len(over)} of {len(splits)} pooled measures: "
        f"there more episodes would narrow the CI (up to {need} a model seed, against "
        f"{episodes // max(1, seeds)} now). They are not run by default: {episodes} a condition keeps `reproduce` "
        "within about 10 minutes on 2 cores; `--pool-episodes` buys more."
    )


def pool_victims_table(pool: dict[str, Any]) -> str:
    """Markdown: each defence claim's verdict per victim (the victims' own CIs, seed -> episode)."""
    victims = pool["victims"]["poisoned"]
    lines = ["| claim | where | " + " | ".join(victims) + " |", "|---|---|" + "---|" * len(victims)]
    for r in pool["claims"]:
        per = r["per_victim"]
        if not all("verdict" in per.get(v, {}) for v in victims):
            continue
        cells = [f"{per[v]['verdict']}: {measures_text(per[v])}" for v in victims]
        lines.append(f"| `{r['id']}` | {_where(r)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def rate_text(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def baselines_table_md(b: dict[str, Any]) -> str:
    """Markdown: every defender's retention (95% CI) and detection under each attack, and its false alarms."""
    by = {(r["defender"], r["attack"]): r for r in b["table"]}
    lines = [
        "| defender | single-step: retention | detected | two-step: retention | detected | clean: retention | "
        "false alarms per clean step |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in dict.fromkeys(r["defender"] for r in b["table"]):
        one, two, clean = by[(d, "single")], by[(d, "two-step")], by[(d, "none")]
        name = f"RTS {d}-objective" if d in ("single", "dual") else d
        lines.append(
            f"| {name} | {measure_text(one['retention'])} | {rate_text(one['detection'])} | "
            f"{measure_text(two['retention'])} | {rate_text(two['detection'])} | {measure_text(clean['retention'])} | "
            f"{rate_text(clean['false_alarms'])} |"
        )
    return "\n".join(lines)


def _baselines_section(pool: dict[str, Any]) -> str:
    """The comparison with the baseline defenders (empty without it)."""
    b = pool.get("baselines")
    if not b:
        return ""
    v = pool["baseline_victims"]
    rows = [
        f"| `{r['id']}` | {measures_text(r)} | {r['verdict']}{decide_note(r)} | "
        + "; ".join(f"{a}: {x['verdict']}" for a, x in r["per_victim"].items())
        + " |"
        for r in b["claims"]
    ]
    return f"""
### RTS against baseline defenders

Every baseline on the same episodes as RTS ({b["recipe"]} recipe, each defender at its calibrated default
operating point), on {len(v["compared"])} victims ({", ".join(v["compared"])}); retention is paired with
each victim's clean episodes, CIs resample victims, then model-seed shares, then episodes.

{baselines_table_md(b)}

| claim | paired difference (95% CI) | verdict | per victim |
|---|---|---|---|
{chr(10).join(rows)}
"""


def pool_section(summary: dict[str, Any]) -> str:
    """The report's section on the victim pool (empty when the summary has none)."""
    pool = summary.get("pool")
    if not pool:
        return ""
    v = pool["victims"]
    waiting = v.get("without_defenders") or []
    left_out = f" Shipped but left out until their defenders are trained: {', '.join(waiting)}." if waiting else ""
    return f"""
## The claims over the victim pool

{len(v["poisoned"])} poisoned victims ({", ".join(v["poisoned"])}) and {len(v["clean"])} equally long clean
controls ({", ".join(v["clean"]) or "none shipped yet"}); {pool["episodes_per_condition"]} episodes per condition
and victim, shared among model seeds {pool["model_seeds"]}. CIs resample victims, then model seeds, then
episodes. A verdict is the rule's region that holds the whole CI, else "inconclusive". The p-values are
two-sided bootstrap p-values of each row's deciding measure against its nearest boundary, adjusted over the
table by Holm's step-down method.{left_out}

{pool_claims_table(pool)}

Per victim (each victim's own CI over its model seeds and episodes):

{pool_victims_table(pool)}

Where each pooled CI's width comes from (method-of-moments variance components, each level's share of the
variance of the pooled mean; the episode term's own 95% width over the CI's width, at most about a quarter
when episodes are not what limits the CI):

{variance_table(pool["claims"])}

{variance_note(pool["claims"], pool["episodes_per_condition"], len(pool["model_seeds"]))}
{_baselines_section(pool)}"""
