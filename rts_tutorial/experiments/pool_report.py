"""The victim pool's section of ``report.md``: each claim pooled over the victims, and per victim.

>>> pool_section({})
''
"""

from __future__ import annotations

from typing import Any

from rts_tutorial.errors import bad_value

__all__ = ["pool_claims_table", "pool_victims_table", "baselines_table_md", "pool_section", "backdoors_section"]
__all__ += ["backdoor_effects_md", "backdoor_claims_md", "backdoor_defenders_md"]


def _ci(m: dict[str, Any]) -> str:
    """``mean [lo, hi]`` of a measure."""
    return f"{m['mean']:.2f} [{m['ci95'][0]:.2f}, {m['ci95'][1]:.2f}]"


def _measures(row: dict[str, Any]) -> str:
    """A row's measures with CIs, ``; ``-separated."""
    return "; ".join(f"{k} {_ci(m)}" for k, m in row["measures"].items() if isinstance(m, dict) and "ci95" in m)


def _where(row: dict[str, Any]) -> str:
    """``recipe, operating point`` of a defence claim, ``undefended`` otherwise."""
    return f"{row['recipe']}, {row['operating_point']}" if row["recipe"] else "undefended"


def _decide_note(row: dict[str, Any]) -> str:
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
        verdict = r["verdict"] + _decide_note(r) + "".join(f"; {n}" for n in notes)
        lines.append(f"| `{r['id']}` | {_where(r)} | {_measures(r) or '-'} | {verdict} | {holm} |")
    return "\n".join(lines)


def pool_victims_table(pool: dict[str, Any]) -> str:
    """Markdown: each defence claim's verdict per victim (the victims' own CIs, seed -> episode)."""
    victims = pool["victims"]["poisoned"]
    lines = ["| claim | where | " + " | ".join(victims) + " |", "|---|---|" + "---|" * len(victims)]
    for r in pool["claims"]:
        per = r["per_victim"]
        if not all("verdict" in per.get(v, {}) for v in victims):
            continue
        cells = [f"{per[v]['verdict']}: {_measures(per[v])}" for v in victims]
        lines.append(f"| `{r['id']}` | {_where(r)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _rate(x: float | None) -> str:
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
            f"| {name} | {_ci(one['retention'])} | {_rate(one['detection'])} | {_ci(two['retention'])} | "
            f"{_rate(two['detection'])} | {_ci(clean['retention'])} | {_rate(clean['false_alarms'])} |"
        )
    return "\n".join(lines)


def _baselines_section(pool: dict[str, Any]) -> str:
    """The comparison with the baseline defenders (empty without it)."""
    b = pool.get("baselines")
    if not b:
        return ""
    v = pool["baseline_victims"]
    rows = [
        f"| `{r['id']}` | {_measures(r)} | {r['verdict']}{_decide_note(r)} | "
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
{_baselines_section(pool)}"""


def backdoor_effects_md(b: dict[str, Any]) -> str:
    """Markdown: each other-backdoor victim's clean return, and each attack's undefended retention (95% CI)
    and the triggered actions' distance to what the backdoor wants."""
    lines = [
        "| victim | backdoor | clean return | single: retention (95% CI) | distance to its action | two-step "
        "| distance |",
        "|---|---|---|---|---|---|---|",
    ]
    for a, e in b["effects"].items():
        cells = [
            f"{_ci(e[att]['retention'])} | "
            + ("-" if e[att]["target_distance"] is None else f"{e[att]['target_distance']:.2f}")
            for att in ("single", "two-step")
        ]
        lines.append(f"| {a} | {e['backdoor']} | {e['clean_return']:.0f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def backdoor_defenders_md(b: dict[str, Any], backdoor: str, attack: str = "single", recovery: str = "paper") -> str:
    """Markdown: each defender and operating point against one backdoor and attack, pooled over its victims.

    :param b: the summary's ``backdoors`` part.
    :param backdoor: ``untargeted`` or ``in_range``.
    :param attack: ``single`` or ``two-step``.
    :param recovery: the recovery rule of RTS's rows (``paper`` or ``resync``).

    >>> row = {"backdoor": "in_range", "attack": "single", "recovery": "paper", "defender": "dual",
    ...        "operating_point": "default", "detection": 0.0, "false_alarms": 0.001,
    ...        "retention": {"mean": 0.8, "ci95": [0.6, 1.0]}}
    >>> backdoor_defenders_md({"table": [row]}, "in_range").splitlines()[-1]
    '| dual | default | 0.0% | 0.1% | 0.80 [0.60, 1.00] |'
    """
    kinds = {(r["backdoor"], r["attack"], r["recovery"]) for r in b["table"]}
    if (backdoor, attack, recovery) not in kinds:
        raise bad_value("backdoor, attack, recovery", (backdoor, attack, recovery), f"one of {sorted(kinds)}")
    lines = [
        "| defender | operating point | triggered steps flagged | untriggered steps flagged | retention (95% CI) |",
        "|---|---|---|---|---|",
    ]
    for r in b["table"]:
        if (r["backdoor"], r["attack"], r["recovery"]) == (backdoor, attack, recovery):
            lines.append(
                f"| {r['defender']} | {r['operating_point']} | {_rate(r['detection'])} | "
                f"{_rate(r['false_alarms'])} | {_ci(r['retention'])} |"
            )
    return "\n".join(lines)


def backdoor_claims_md(b: dict[str, Any]) -> str:
    """Markdown: the untargeted claim's rows, pooled and per victim (a placeholder row without such victims)."""
    lines = ["| claim | pooled (95% CI) | verdict | per victim |", "|---|---|---|---|"]
    for r in b["claims"]:
        per = "; ".join(f"{a}: {x['verdict']}" for a, x in r["per_victim"].items())
        lines.append(f"| `{r['id']}` | {_measures(r)} | {r['verdict']}{_decide_note(r)} | {per} |")
    return "\n".join(lines if b["claims"] else [*lines, "| (no untargeted victim shipped yet) | | | |"])


def backdoors_section(summary: dict[str, Any]) -> str:
    """The report's section on the backdoors the detector was not built for (empty without such victims)."""
    b = summary.get("backdoors")
    if not b or not any(b["victims"].values()):
        waiting = ", ".join((b or {}).get("without_defenders") or [])
        return f"\n## Other backdoors\n\nShipped, waiting for their defenders: {waiting}.\n" if waiting else ""
    groups = "; ".join(f"{k}: {', '.join(v) or 'none shipped yet'}" for k, v in b["victims"].items())
    table = [
        f"| {r['backdoor']} | {r['defender']} | {r['operating_point']} | {r['recovery']} | {r['attack']} | "
        f"{_ci(r['retention'])} | {_rate(r['detection'])} | {_rate(r['false_alarms'])} | {r['episodes']} |"
        for r in b["table"]
    ]
    frontier = [
        f"| {r['victim']} | {r['scale']:g} | {r['undefended_retention']:.2f} | "
        + ("-" if r["target_distance"] is None else f"{r['target_distance']:.2f}")
        + f" | {_rate(r['detection'])} | {r['defended_retention']:.2f} |"
        for r in b["frontier"]
    ]
    return f"""
## Other backdoors: untargeted, and a trigger inside the normal range

Victims ({groups}), each attacked with its own trigger; {b["episodes_per_condition"]} episodes per condition
and victim, shared among model seeds {b["model_seeds"]}; modern recipe. Retention is paired with each victim's
clean episodes; pooled CIs resample victims, then model-seed shares, then episodes.

{backdoor_effects_md(b)}

| backdoor | defender | operating point | recovery | attack | retention (95% CI) | detection | false alarms | episodes |
|---|---|---|---|---|---|---|---|---|
{chr(10).join(table)}

The stealth frontier (single-step attack, the trigger's values scaled; dual-objective RTS at the default point):

| victim | scale | undefended retention | distance to the backdoor's action | detection | defended retention |
|---|---|---|---|---|---|
{chr(10).join(frontier)}

{backdoor_claims_md(b)}
"""
