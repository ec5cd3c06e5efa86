"""Does the learned model add anything? The baseline defenders beside RTS on every pool victim.

The paper's trigger (dims 0..7 set to 70) leaves the range box on every triggered step, so the box
alone flags it; what RTS's dynamics model could add is the *recovery*: the agent acts on a
prediction instead of a stale or extrapolated observation. :func:`baseline_grid` runs every
baseline (:data:`~rts_tutorial.defence.baselines.BASELINE_DEFENDERS`) on the victim study's own
undefended conditions (clean, single-step, two-step), split among the same model seeds, so that
episode ``i`` of a baseline pairs with episode ``i`` of RTS (:mod:`.victim_study`'s cells, modern
recipe, default operating point: the calibrated rule). :func:`baselines_table` gives each
defender's retention and detection; :func:`baseline_claims` the two rows "RTS beats box + hold",
decided on the paired difference's hierarchical CI (victim -> seed -> episode). The rule was fixed
(and committed) before any baseline was evaluated.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from rts_tutorial.config import LINEAR_RECIPE, OBJECTIVES
from rts_tutorial.defence.baselines import BASELINE_DEFENDERS
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.cells import Cell, CellResult, defended_cells, select
from rts_tutorial.experiments.grids import undefended_cells
from rts_tutorial.experiments.pooling import pooled, rate
from rts_tutorial.experiments.verdict_rules import measure
from rts_tutorial.experiments.victim_study import POOL_STUDY_SEED, paired_tree
from rts_tutorial.stats import decide, samples_to_decide

__all__ = [
    "BASELINE_RECIPE",
    "BASELINE_POINT",
    "BASELINE_CLAIMS",
    "with_baselines",
    "baseline_grid",
    "baselines_table",
    "baseline_claims",
    "region_claim",
]

#: RTS's recipe in the comparison, and the ensemble's members' (the recipe the members are shipped for).
BASELINE_RECIPE = "modern"
#: The operating point of every thresholded defender in the comparison: each one's calibrated default rule.
BASELINE_POINT = OperatingPoint.default()
#: id -> (statement, rule, attack). The verdict is the region holding the whole 95% CI; else "inconclusive".
BASELINE_CLAIMS: dict[str, tuple[str, str, str]] = {
    f"rts_beats_box_hold_{attack.replace('-', '_')}": (
        f"Under the paper's {attack} attack the dual-objective RTS defender keeps more of the return than the "
        "box + hold baseline.",
        "paired retention difference (RTS dual - box + hold, same episodes): holds if its CI is > 0, does not if < 0",
        attack,
    )
    for attack in ("single", "two-step")
}


def with_baselines(agents: Sequence[str], defender_dir: str | None = None) -> tuple[list[str], list[str]]:
    """``(ready, not yet)``: which victims have their ridge model, ensemble and activation detector shipped in
    ``defender_dir``.

    :param agents: the poisoned victims.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    from rts_tutorial.defence.activation import activation_stem
    from rts_tutorial.defence.baseline_store import ensemble_stem
    from rts_tutorial.defence.store import defender_stem

    root = Path(defender_dir) if defender_dir else None

    def ready(a: str) -> bool:
        stems = (
            defender_stem(a, "single", 0, root, LINEAR_RECIPE),
            ensemble_stem(a, BASELINE_RECIPE, root),
            activation_stem(a, root),
        )
        return all(s.with_suffix(".json").exists() for s in stems)

    return [a for a in agents if ready(a)], [a for a in agents if not ready(a)]


def baseline_grid(
    per_seed: int, seed: int, poisoned: Sequence[str], model_seeds: Sequence[int], defender_dir: str | None = None
) -> list[Cell]:
    """Every baseline on each victim's undefended conditions, split among ``model_seeds`` like RTS's cells.

    :param per_seed: episodes per model seed (the victim study's).
    :param seed: the run's seed (episodes use ``seed + POOL_STUDY_SEED``, the victim study's).
    :param poisoned: the victims.
    :param model_seeds: the victim study's model seeds (a baseline's seed only picks its share of episodes).
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    total, s = per_seed * len(model_seeds), seed + POOL_STUDY_SEED
    cells: list[Cell] = []
    for agent in poisoned:
        for base in undefended_cells(agent, total, s, defender_dir):
            at = replace(base, recipe=BASELINE_RECIPE, operating_point=BASELINE_POINT)
            for name in BASELINE_DEFENDERS:
                cells += defended_cells(at, name, model_seeds, per_seed)
    return cells


def _condition(defender: str, attack: str) -> dict[str, object]:
    return {"defender": defender, "attack": attack, "recipe": BASELINE_RECIPE, "operating_point": BASELINE_POINT}


def baselines_table(results: Sequence[CellResult], agents: Sequence[str], seed: int = 0) -> list[dict[str, Any]]:
    """Per defender (RTS's objectives, then the baselines) and attack: the retention pooled over the
    victims (paired with their clean episodes) with its CI, and the detection and false-alarm rates.

    :param results: the victim study's results with the baselines' (same episodes).
    :param agents: the victims.
    :param seed: seeds the bootstraps.
    """
    rows = []
    for defender in (*OBJECTIVES, *BASELINE_DEFENDERS):
        for attack in ("single", "two-step", "none"):
            cond = _condition(defender, attack)
            tree = paired_tree(results, agents, cond)
            p = pooled(r for a in agents for r in select(results, agent=a, **cond))
            rows.append(
                {
                    "defender": defender,
                    "attack": attack,
                    "retention": measure(tree, 1.0, 1.0, seed),
                    "detection": rate(p.flagged_triggered, p.triggered),
                    "false_alarms": rate(p.flagged_clean, p.steps - p.triggered),
                    "episodes": p.n,
                }
            )
    return rows


def region_claim(
    tree: list, n: int, unit: str, seed: int, key: str, op: str, boundary: float, offset: float = 0.0
) -> dict[str, Any]:
    """A one-sided claim: the measure ``key`` (mean and CI of ``tree``, plus ``offset``), "holds" if its CI is
    wholly on the ``op`` side of ``boundary``, "does not" if wholly on the other, else "inconclusive" with
    about how many ``unit`` would decide it.

    :param tree: the data (:mod:`rts_tutorial.cluster_bootstrap`).
    :param n: how many ``unit`` the tree holds.
    :param unit: ``victims`` or ``episodes``.
    :param seed: seeds the resampling.
    :param key: the measure's name in the row.
    :param op: ``>=`` or ``<=``.
    :param boundary: the rule's boundary.
    :param offset: added to the mean and CI (1.0 turns a paired difference into a retention).
    """
    m = measure(tree, boundary, offset, seed)
    verdict = {"PASS": "holds", "FAIL": "does not", "INCONCLUSIVE": "inconclusive"}[decide(m["ci95"], op, boundary)]
    row: dict[str, Any] = {"measures": {key: m}, "verdict": verdict}
    if verdict == "inconclusive":
        row[f"{unit}_to_decide"] = samples_to_decide(m["mean"], m["ci95"], n, boundary)
    return row


def _claim(tree: list, n: int, unit: str, seed: int) -> dict[str, Any]:
    """RTS minus box + hold, paired: holds if its CI is above 0."""
    return region_claim(tree, n, unit, seed, "rts_minus_box_hold", ">", 0.0)


def baseline_claims(results: Sequence[CellResult], agents: Sequence[str], seed: int = 0) -> list[dict[str, Any]]:
    """The rows of :data:`BASELINE_CLAIMS`, pooled over ``agents`` and per victim.

    :param results: the victim study's results with the baselines'.
    :param agents: the victims.
    :param seed: seeds the bootstraps.
    """
    rows = []
    for cid, (statement, rule, attack) in BASELINE_CLAIMS.items():
        tree = paired_tree(results, agents, _condition("dual", attack), _condition("box-hold", attack))
        row = {"id": cid, "statement": statement, "rule": rule, "recipe": BASELINE_RECIPE}
        row.update(operating_point=BASELINE_POINT.key, **_claim(tree, len(agents), "victims", seed))
        episodes = [sum(len(leaf) for leaf in t) for t in tree]
        row["per_victim"] = {a: _claim(t, n, "episodes", seed) for a, t, n in zip(agents, tree, episodes)}
        rows.append(row)
    return rows
