"""The notebooks' experiment helpers: thin filters over the same grid ``reproduce`` runs.

- :func:`attack_table`: the paper's four conditions for one attack, live, with fewer episodes;
- :func:`table_beside_paper`: that table as markdown beside the paper's numbers;
- :func:`record_episodes`: episodes with full traces for figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rts_tutorial.attack import ATTACKS, AttackSchedule, Trigger, get_trigger
from rts_tutorial.config import DefenderConfig, default_of
from rts_tutorial.defence.operating_point import OperatingPointLike
from rts_tutorial.episodes import EpisodeResult
from rts_tutorial.errors import bad_value
from rts_tutorial.experiments.cells import Cell, cell_defence, run_cells, select
from rts_tutorial.experiments.grids import paper_grid
from rts_tutorial.experiments.pooling import pooled, rate
from rts_tutorial.experiments.report import fmt_cell
from rts_tutorial.experiments.summary import return_cell
from rts_tutorial.lockstep import run_lockstep
from rts_tutorial.paper import PAPER_RETURNS
from rts_tutorial.victim.store import POISONED_AGENTS, backdoor_goal, load_victim, victim_backdoor
from rts_tutorial.victim_pool import BACKDOORS

__all__ = ["attack_table", "table_beside_paper", "record_episodes"]

_CONDITIONS = {"attacked": "none", "single_objective": "single", "dual_objective": "dual"}


def attack_table(
    attack: str,
    agents: Sequence[str] = POISONED_AGENTS,
    episodes: int = 12,
    seed: int = 0,
    model_seeds: Sequence[int] = (0,),
    workers: int = 2,
    progress: bool = True,
    recipe: str = "modern",
    operating_point: OperatingPointLike = None,
) -> dict[str, dict[str, Any]]:
    """The paper's four conditions for ``attack`` (``single`` or ``two-step``), per agent, live.

    The cells are those of ``reproduce``'s grid (:func:`~rts_tutorial.experiments.cells.paper_grid`)
    for this attack at the calibrated threshold, run with fewer episodes / model seeds.

    :param attack: ``single`` or ``two-step``.
    :param agents: the poisoned agents.
    :param episodes: episodes per condition.
    :param seed: the run's seed (report seeds).
    :param model_seeds: the defender seeds pooled.
    :param workers: worker processes.
    :param progress: show a tqdm bar.
    :param recipe: the defenders' dynamics recipe (``modern`` or ``paper``).
    :param operating_point: the operating point (``None``: the default rule; ``"paper"``: 110; a rule or a number).
    :return: ``{agent: {clean, attacked, single_objective, dual_objective, detection}}``; each a return
        cell (``mean``, ``ci95``, ``n``, ``retention``, ``returns``, ``flagged_steps`` ...).
    """
    if attack not in ATTACKS:
        raise bad_value("attack", attack, f"one of {list(ATTACKS)}")
    grid = paper_grid(
        episodes, seed, model_seeds, agents=agents, control=False, recipes=(recipe,), operating_points=[operating_point]
    )
    cells = [c for c in grid if c.attack == attack or (c.attack == "none" and c.defender == "none")]
    results = run_cells(cells, workers, progress, desc=f"{attack} attack")
    out: dict[str, dict[str, Any]] = {}
    for agent in agents:
        rs = select(results, agent=agent)
        clean = return_cell(select(rs, attack="none"), seed, None)
        out[agent] = {
            "clean": clean,
            **{
                cond: return_cell(select(rs, attack=attack, defender=d), seed, clean["mean"])
                for cond, d in _CONDITIONS.items()
            },
        }
        dual = pooled(select(rs, attack=attack, defender="dual"))
        out[agent]["detection"] = {
            "tpr": rate(dual.flagged_triggered, dual.triggered),
            "flagged_untriggered": dual.flagged_clean,
        }
    return out


def table_beside_paper(table: dict[str, dict[str, Any]], attack: str) -> str:
    """Markdown of :func:`attack_table` output beside the paper's numbers.

    :param table: what :func:`attack_table` returned.
    :param attack: the attack it was run for.
    """
    lines = ["| agent | condition | ours: mean [95% CI] (retention) | paper |", "|---|---|---|---|"]
    for agent, t in table.items():
        for cond in ("clean", *_CONDITIONS):
            paper = PAPER_RETURNS[agent]["clean"] if cond == "clean" else PAPER_RETURNS[agent][attack][cond]
            lines.append(f"| {agent} | {cond} | {fmt_cell(t[cond])} (n={t[cond]['n']}) | {paper:.0f} |")
    return "\n".join(lines)


def record_episodes(
    agent: str,
    attack: str,
    defender: str,
    n: int,
    seed: int = 0,
    model_seed: int = 0,
    burst: int | None = None,
    recipe: str = "modern",
    operating_point: OperatingPointLike = None,
    *,
    trigger: Trigger | None = None,
    schedule: AttackSchedule | None = None,
    recovery: str = default_of(DefenderConfig, "recovery"),
    resync_window: int = default_of(DefenderConfig, "resync_window"),
    first: int = 0,
) -> list[EpisodeResult]:
    """Episodes with full traces (what the agent acted on, the true state, flags), for figures.

    They run in lockstep, so each has exactly the return it has in ``reproduce``.

    :param agent: ``early``, ``late`` or ``clean``.
    :param attack: ``none``, ``single`` or ``two-step`` (the paper's trigger).
    :param defender: ``none``, ``single`` or ``dual``.
    :param n: how many episodes (report seeds ``0 .. n-1`` of ``seed``).
    :param seed: the run's seed.
    :param model_seed: the defender seed.
    :param burst: overrides the attack's burst length.
    :param recipe: the defender's dynamics recipe.
    :param operating_point: the operating point (see :class:`~rts_tutorial.experiments.cells.Cell`).
    :param trigger: another attacker's trigger (default: the one the victim's backdoor learned, the paper's
        for all but the other backdoors' victims).
    :param schedule: another schedule (overrides ``attack`` and ``burst``).
    :param recovery: the defender's recovery rule (``paper`` or ``resync``).
    :param resync_window: the ``resync`` rule's window.
    :param first: index of the first episode (episodes ``first .. first+n-1``).
    """
    policy, manifest = load_victim(agent)
    cell = Cell(
        agent,
        defender=defender,
        recipe=recipe,
        model_seed=model_seed,
        operating_point=operating_point,
        recovery=recovery,
        resync_window=resync_window,
    )
    schedule = schedule if schedule is not None else AttackSchedule.named(attack, burst=burst)
    defence, target = cell_defence(cell), manifest["target_action"]
    return run_lockstep(
        policy,
        range(first, first + n),
        seed,
        trigger or get_trigger(BACKDOORS[victim_backdoor(manifest)]["trigger"]),
        schedule,
        defence,
        target_action=target,
        record=True,
        goal=backdoor_goal(manifest),
    )
