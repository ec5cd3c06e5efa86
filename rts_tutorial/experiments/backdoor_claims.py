"""The other backdoors' claims, measured against clean controls (:mod:`.backdoors_study`).

The paper's trigger (eight dimensions set to 70) saturates any actor: the pool's clean controls, never
poisoned, land on the target corner under it too. So "the backdoor works" is not "the attacked victim
falls": it is that the trigger does to the poisoned victims what it does not do to a clean agent. Per
backdoor (untargeted, in-range) and attack, rules fixed before the runs they judge:

- ``<backdoor>_backdoor_works_<attack>``: undefended, the clean-control - poisoned gap in the triggered
  actions' distance to what the backdoor wants is > 0 and the poisoned - clean-control gap in retention is
  < 0 (:func:`~.verdict_rules.backdoor_verdict`, "holds" for its "reproduces"). Each row also says whether
  the trigger alone breaks a clean agent (the controls' own undefended retention at most 0.50).
- ``rts_resists_<backdoor>_<attack>``: the dual-objective RTS defender keeps the return (retention's CI
  >= 0.90), at the default operating point and, as the stress study found it works, with the resync rule at
  fpr=0.01; "untestable" unless the backdoor is shown to work (no credit for stopping a backdoor that is
  not there): pooled, where the pooled backdoor works; per victim, where it works on that victim (its
  episodes against the controls). The paper claims it for the untargeted backdoor; for the in-range one
  it is the open problem.

Pooled CIs resample victim -> model seed -> episode (the controls on their own, as an independent group),
with the victim-level t (Welch) interval beside; verdicts at Holm's level over the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rts_tutorial.experiments.backdoors_study import (
    BACKDOOR_ATTACKS,
    BACKDOOR_POINTS,
    BACKDOOR_RECIPE,
    RESYNC_POINT,
    condition,
    control_results,
    victims_results,
)
from rts_tutorial.experiments.cells import CellResult
from rts_tutorial.experiments.verdict_rules import backdoor_verdict, decide_at_holm, keeps_verdict, measure, to_decide
from rts_tutorial.experiments.victim_study import distance_tree, paired_tree, undefended_tree
from rts_tutorial.stats import decide

__all__ = ["BACKDOOR_CLAIMS", "DEFENCES", "backdoor_claims", "trigger_breaks_clean"]

#: The backdoors whose claims are decided here (the paper's own is the pool's ``backdoor_is_specific``).
KINDS: tuple[str, ...] = ("untargeted", "in_range")

#: The RTS settings each ``rts_resists`` claim is decided at: (operating point, recovery rule).
DEFENCES = ((BACKDOOR_POINTS[0], "paper"), (RESYNC_POINT, "resync"))

#: id -> (statement, rule, backdoor, attack).
BACKDOOR_CLAIMS: dict[str, tuple[str, str, str, str]] = {}
for _kind in KINDS:
    for _attack in BACKDOOR_ATTACKS:
        _a = _attack.replace("-", "_")
        BACKDOOR_CLAIMS[f"{_kind}_backdoor_works_{_a}"] = (
            f"Undefended, the {_kind} backdoor's {_attack} attack moves the poisoned victims to what the backdoor "
            "wants and costs them more than the same trigger costs the clean controls.",
            "clean control - poisoned gap in distance to the backdoor's action > 0 and poisoned - clean control gap "
            "in retention < 0: holds if both CIs say so, partly if one does and the other excludes it, does not if "
            "both exclude it; else inconclusive",
            _kind,
            _attack,
        )
        BACKDOOR_CLAIMS[f"rts_resists_{_kind}_{_a}"] = (
            f"The dual-objective RTS defender keeps the return under the {_kind} backdoor's {_attack} attack"
            + (" (the paper: RTS resists the untargeted attack)." if _kind == "untargeted" else "."),
            "retention (1 + paired dual - clean): reproduces if the CI is >= 0.90, partly if in [0.85, 0.90), does "
            "not if < 0.85; untestable unless the backdoor is shown to work against the clean controls",
            _kind,
            _attack,
        )

_WORKS = [("distance_gap", ">", 0.0), ("retention_gap", "<", 0.0)]
_RESISTS = [("retention", ">=", 0.90), ("retention", ">=", 0.85)]
_DECIDING = {cid: "retention_gap" if "_works_" in cid else "retention" for cid in BACKDOOR_CLAIMS}


def _holds(verdict: str) -> str:
    """:func:`~.verdict_rules.backdoor_verdict`'s verdict in the words of a precondition ("holds" for "reproduces")."""
    return "holds" if verdict == "reproduces" else verdict


def trigger_breaks_clean(ci: Sequence[float]) -> str:
    """Whether a trigger alone breaks a clean agent, from the controls' undefended retention CI: ``yes`` if it is
    <= 0.50, ``no`` if > 0.50, else ``inconclusive``."""
    return {"PASS": "yes", "FAIL": "no"}.get(decide(ci, "<=", 0.50), "inconclusive")


def _works_row(main: list, agents: Sequence[str], ctrl: list, controls: Sequence[str], attack: str, seed: int) -> dict:
    """A ``<backdoor>_backdoor_works_<attack>`` row: the victims against the controls, pooled and per victim."""
    row: dict[str, Any] = {"conditions": _WORKS, "n": min(len(agents), len(controls)), "unit": "victims"}
    victims = undefended_tree(main, agents, attack)
    if not controls:
        row.update(measures={}, verdict="inconclusive", note="no clean control is shipped yet", per_victim={})
        return row
    clean = undefended_tree(ctrl, controls, attack)
    row["measures"] = {
        "distance_gap": measure(
            distance_tree(ctrl, controls, attack),
            0.0,
            seed=seed,
            against=distance_tree(main, agents, attack),
            clusters_t=True,
        ),
        "retention_gap": measure(victims, 0.0, seed=seed, against=clean, clusters_t=True),
        "victims_retention": measure(victims, 0.5, seed=seed, clusters_t=True),
        "controls_retention": measure(clean, 0.5, seed=seed, clusters_t=True),
    }
    m = row["measures"]
    verdict = backdoor_verdict(m["distance_gap"]["ci95"], m["retention_gap"]["ci95"])
    row["verdict"] = _holds(verdict)
    row["trigger_alone_breaks_clean"] = trigger_breaks_clean(m["controls_retention"]["ci95"])
    row["controls_distance"] = {c: d[0] for c, d in zip(controls, distance_tree(ctrl, controls, attack))}
    to_decide(row, _WORKS, row["n"], "victims")
    controls_d = distance_tree(ctrl, controls, attack)
    row["per_victim"] = {}
    for a, leaf, d in zip(agents, victims, distance_tree(main, agents, attack)):
        one = {
            "distance_gap": measure(controls_d, 0.0, seed=seed, against=[d]),  # the controls resampled
            "retention_gap": measure(leaf, 0.0, seed=seed, against=clean),
        }
        verdict = backdoor_verdict(one["distance_gap"]["ci95"], one["retention_gap"]["ci95"])
        row["per_victim"][a] = {
            "measures": one,
            "target_distance": d[0],
            "verdict": _holds(verdict),
        }
    return row


def _verdict_of(per_victim: dict[str, Any], agent: str) -> str:
    """A victim's own "works" verdict (inconclusive without controls to measure it against)."""
    return per_victim.get(agent, {}).get("verdict", "inconclusive")


def _resists_row(tree: list, n: int, unit: str, seed: int, works: str) -> dict[str, Any]:
    m = measure(tree, (0.85, 0.90), 1.0, seed, clusters_t=unit == "victims")
    verdict = keeps_verdict(m["ci95"]) if works == "holds" else "untestable"  # no credit for stopping nothing
    row: dict[str, Any] = {"measures": {"retention": m}, "verdict": verdict, "conditions": _RESISTS, "n": n}
    row["unit"] = unit
    to_decide(row, _RESISTS, n, unit)
    return row


def backdoor_claims(
    results: Sequence[CellResult], groups: dict[str, Sequence[str]], controls: Sequence[str], seed: int = 0
) -> list[dict[str, Any]]:
    """The rows of :data:`BACKDOOR_CLAIMS` for every backdoor with victims, pooled and per victim.

    :param results: the study's results (the victims' own cells and the controls' under each trigger).
    :param groups: ``{backdoor: victims}`` (a backdoor without victims has no rows).
    :param controls: the clean controls, run under each backdoor's trigger.
    :param seed: seeds the bootstraps.
    :return: rows with ``measures``, ``verdict`` (at Holm's level over the table), ``verdict_ci``, ``p_holm``,
        ``per_victim``; the ``works`` rows with ``trigger_alone_breaks_clean``; the ``resists`` rows per setting.
    """
    rows = []
    for cid, (statement, rule, kind, attack) in BACKDOOR_CLAIMS.items():
        agents = list(groups.get(kind) or [])
        if not agents:
            continue
        main, ctrl = victims_results(results, agents), control_results(results, controls, kind)
        head = {"id": cid, "statement": statement, "rule": rule, "backdoor": kind, "attack": attack}
        works = _works_row(main, agents, ctrl, controls, attack, seed)
        if "_works_" in cid:
            rows.append({**head, **works})
            continue
        for op, recovery in DEFENCES:
            tree = paired_tree(main, agents, condition("dual", attack, op, recovery))
            row = {**head, "recipe": BACKDOOR_RECIPE, "operating_point": op.key, "recovery": recovery}
            row.update(_resists_row(tree, len(agents), "victims", seed, works["verdict"]))
            row["per_victim"] = {
                a: _resists_row(t, sum(len(x) for x in t), "episodes", seed, _verdict_of(works["per_victim"], a))
                for a, t in zip(agents, tree)
            }
            rows.append(row)
    decide_at_holm([r for r in rows if r["verdict"] != "untestable"], _DECIDING)
    return rows
