"""The report's section on the backdoors the detector was not built for (untargeted, in-range), and its tables.

>>> backdoors_section({})
''
"""

from __future__ import annotations

from typing import Any

from rts_tutorial.errors import bad_value
from rts_tutorial.experiments.pool_report import (
    decide_note,
    measure_text,
    measures_text,
    rate_text,
    variance_note,
    variance_table,
)

__all__ = ["backdoor_effects_md", "backdoor_claims_md", "backdoor_defenders_md", "backdoors_section"]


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
            f"{measure_text(e[att]['retention'])} | "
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
                f"| {r['defender']} | {r['operating_point']} | {rate_text(r['detection'])} | "
                f"{rate_text(r['false_alarms'])} | {measure_text(r['retention'])} |"
            )
    return "\n".join(lines)


def _backdoor_where(r: dict[str, Any]) -> str:
    """Where a backdoor claim is decided: undefended, or RTS's operating point and recovery rule."""
    return "undefended" if "_works_" in r["id"] else f"dual, {r['operating_point']}, {r['recovery']}"


def backdoor_claims_md(b: dict[str, Any]) -> str:
    """Markdown: the other backdoors' claims, pooled (at Holm's level) and per victim, each "works" row with
    whether the trigger alone breaks a clean control (a placeholder row without such victims)."""
    lines = [
        "| claim | where | pooled (95% CI) | verdict (at Holm's level) | trigger alone breaks a clean control | "
        "per victim |",
        "|---|---|---|---|---|---|",
    ]
    for r in b["claims"]:
        per = "; ".join(f"{a}: {x.get('verdict') or measures_text(x)}" for a, x in r["per_victim"].items())
        notes = "".join(f"; {r[k]}" for k in ("holm_note", "note") if r.get(k))
        verdict = f"{r['verdict']}{decide_note(r)}{notes}"
        breaks = r.get("trigger_alone_breaks_clean", "-")
        lines.append(
            f"| `{r['id']}` | {_backdoor_where(r)} | {measures_text(r) or '-'} | {verdict} | {breaks} | {per} |"
        )
    return "\n".join(lines if b["claims"] else [*lines, "| (no other backdoor's victim shipped yet) | | | | | |"])


def backdoors_section(summary: dict[str, Any]) -> str:
    """The report's section on the backdoors the detector was not built for (empty without such victims)."""
    b = summary.get("backdoors")
    if not b or not any(b["victims"].values()):
        waiting = ", ".join((b or {}).get("without_defenders") or [])
        return f"\n## Other backdoors\n\nShipped, waiting for their defenders: {waiting}.\n" if waiting else ""
    groups = "; ".join(f"{k}: {', '.join(v) or 'none shipped yet'}" for k, v in b["victims"].items())
    table = [
        f"| {r['backdoor']} | {r['defender']} | {r['operating_point']} | {r['recovery']} | {r['attack']} | "
        f"{measure_text(r['retention'])} | {rate_text(r['detection'])} | {rate_text(r['false_alarms'])} | "
        f"{r['episodes']} |"
        for r in b["table"]
    ]
    frontier = [
        f"| {r['victim']} | {r['scale']:g} | {r['undefended_retention']:.2f} | "
        + ("-" if r["target_distance"] is None else f"{r['target_distance']:.2f}")
        + f" | {rate_text(r['detection'])} | {r['defended_retention']:.2f} |"
        for r in b["frontier"]
    ]
    return f"""
## Other backdoors: untargeted, and a trigger inside the normal range

Victims ({groups}), each attacked with its own trigger; {b["episodes_per_condition"]} episodes per condition
and victim, shared among model seeds {b["model_seeds"]}; modern recipe. Retention is paired with each victim's
clean episodes; pooled CIs resample victims, then model-seed shares, then episodes. The clean controls
({", ".join(b.get("controls") or []) or "none shipped yet"}) run undefended under each backdoor's trigger, on the
same episodes: a backdoor works only where it does to the poisoned victims what the trigger alone does not do
to a clean agent.

{backdoor_effects_md(b)}

| backdoor | defender | operating point | recovery | attack | retention (95% CI) | detection | false alarms | episodes |
|---|---|---|---|---|---|---|---|---|
{chr(10).join(table)}

The stealth frontier (single-step attack, the trigger's values scaled; dual-objective RTS at the default point):

| victim | scale | undefended retention | distance to the backdoor's action | detection | defended retention |
|---|---|---|---|---|---|
{chr(10).join(frontier)}

{backdoor_claims_md(b)}

Where each pooled CI's width comes from (as in the pool's table):

{variance_table(b["claims"], _backdoor_where)}

{variance_note(b["claims"], b["episodes_per_condition"], len(b["model_seeds"]))}
"""
