"""The paper's untargeted claim over the untargeted victims, with its precondition (:mod:`.backdoors_study`).

"RTS protects from the target attack and the untarget attack": two rows per attack (single-step,
two-step), decided on hierarchical CIs (victim -> model seed -> episode) by rules fixed before any
untargeted victim was evaluated. First, does the backdoor work undefended (its attack costs most of the
return)? Then, does the dual-objective RTS defender keep the return? Where the backdoor does not work,
(or the data do not decide it), the second row is "untestable", not "reproduces": a defender cannot be
credited for stopping a backdoor not shown to work.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rts_tutorial.experiments.backdoors_study import (
    BACKDOOR_ATTACKS,
    BACKDOOR_POINTS,
    BACKDOOR_RECIPE,
    condition,
    victims_results,
)
from rts_tutorial.experiments.baselines_study import region_claim
from rts_tutorial.experiments.cells import CellResult
from rts_tutorial.experiments.verdict_rules import keeps_verdict, measure
from rts_tutorial.experiments.victim_study import paired_tree, undefended_tree
from rts_tutorial.stats import samples_to_decide

__all__ = ["BACKDOOR_CLAIMS", "backdoor_claims"]

#: id -> (statement, rule, attack). The verdict is the region holding the whole 95% CI; else "inconclusive".
BACKDOOR_CLAIMS: dict[str, tuple[str, str, str]] = {}
for _attack in BACKDOOR_ATTACKS:
    _a = _attack.replace("-", "_")
    BACKDOOR_CLAIMS[f"untargeted_backdoor_works_{_a}"] = (
        f"Undefended, the untargeted backdoor's {_attack} attack costs the victims most of their return.",
        "undefended retention: holds if its CI is <= 0.50, does not if >= 0.50",
        _attack,
    )
    BACKDOOR_CLAIMS[f"rts_resists_untargeted_{_a}"] = (
        f"The dual-objective RTS defender keeps the return under the untargeted backdoor's {_attack} attack "
        "(the paper: RTS resists the untargeted attack).",
        "retention (1 + paired dual - clean): reproduces if the CI is >= 0.90, partly if in [0.85, 0.90), does not "
        "if < 0.85; untestable unless the backdoor is shown to work undefended",
        _attack,
    )


def _works(tree: list, n: int, unit: str, seed: int) -> dict[str, Any]:
    """Undefended retention at most 0.5: the backdoor works."""
    return region_claim(tree, n, unit, seed, "retention", "<=", 0.5)


def _resists(tree: list, n: int, unit: str, seed: int, works: str) -> dict[str, Any]:
    m = measure(tree, 0.9, 1.0, seed)
    verdict = keeps_verdict(m["ci95"]) if works == "holds" else "untestable"  # no credit for stopping nothing
    row: dict[str, Any] = {"measures": {"retention": m}, "verdict": verdict}
    if verdict == "inconclusive":
        row[f"{unit}_to_decide"] = samples_to_decide(m["mean"], m["ci95"], n, 0.9)
    return row


def backdoor_claims(results: Sequence[CellResult], untargeted: Sequence[str], seed: int = 0) -> list[dict[str, Any]]:
    """The rows of :data:`BACKDOOR_CLAIMS` over the untargeted victims, pooled and per victim
    (hierarchical CIs: victim -> model seed -> episode).

    :param results: the study's results.
    :param untargeted: the untargeted victims (none: no rows).
    :param seed: seeds the bootstraps.
    """
    if not untargeted:
        return []
    main = victims_results(results, untargeted)
    default, rows = BACKDOOR_POINTS[0], []
    for cid, (statement, rule, attack) in BACKDOOR_CLAIMS.items():
        head = {"id": cid, "statement": statement, "rule": rule, "attack": attack}
        works = _works(undefended_tree(main, untargeted, attack), len(untargeted), "victims", seed)
        if cid.startswith("untargeted_backdoor_works"):
            row = {**head, **works}
            row["per_victim"] = {
                a: _works(t, len(t), "episodes", seed)
                for a, t in zip(untargeted, undefended_tree(main, untargeted, attack))
            }
        else:
            tree = paired_tree(main, untargeted, condition("dual", attack, default))
            row = {**head, "recipe": BACKDOOR_RECIPE, "operating_point": default.key}
            row.update(_resists(tree, len(untargeted), "victims", seed, works["verdict"]))
            episodes = [sum(len(leaf) for leaf in t) for t in tree]
            per_works = {
                a: _works(t, len(t), "episodes", seed)["verdict"]
                for a, t in zip(untargeted, undefended_tree(main, untargeted, attack))
            }
            row["per_victim"] = {
                a: _resists(t, n, "episodes", seed, per_works[a]) for a, t, n in zip(untargeted, tree, episodes)
            }
        rows.append(row)
    return rows
