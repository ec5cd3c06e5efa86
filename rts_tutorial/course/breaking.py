"""Notebook 10's helpers: the attacks of "Breaking RTS" by name, one lock-out trajectory, and a bench
that measures any recovery rule (a :class:`~rts_tutorial.defence.rts.Screen` subclass) against them.

>>> sorted(BENCH_ATTACKS)
['clean', 'one-shot', 'single', 'two-step']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rts_tutorial.attack import AttackSchedule, NamedAttack, Trigger, registry
from rts_tutorial.defence.operating_point import OperatingPointLike
from rts_tutorial.defence.rts import Recovery, Screen
from rts_tutorial.defence.store import load_defender
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.lockstep import run_lockstep
from rts_tutorial.palette import ACTED_ON, FLAGGED, TRIGGERED, TRUE_STATE
from rts_tutorial.victim.store import load_victim

__all__ = ["one_shot_trigger", "BENCH_ATTACKS", "bench_rules", "plot_trajectories", "longest_run"]


def one_shot_trigger(value: float | None = None) -> tuple[Trigger, AttackSchedule]:
    """The one-shot perturbation of ``stress`` (:func:`rts_tutorial.attack.registry.one_shot`): ``value``
    added to the joint angles at step 20.

    :param value: the magnitude (default: ``StressConfig().one_shot_value``).
    """
    cfg = StressConfig()
    attack = registry.one_shot(cfg.one_shot_value if value is None else value, cfg.one_shot_dims, cfg.one_shot_step)
    assert attack.trigger is not None and attack.schedule is not None
    return attack.trigger, attack.schedule


def _pair(attack: NamedAttack) -> tuple[Trigger, AttackSchedule | None]:
    assert attack.trigger is not None, "an attack that knows the defender has no fixed trigger"
    return attack.trigger, attack.schedule


#: The attacks a recovery rule must face (:mod:`rts_tutorial.attack.registry`): name -> (trigger, schedule)
#: (``clean``: no attack).
BENCH_ATTACKS: dict[str, tuple[Trigger, AttackSchedule | None]] = {
    "clean": _pair(registry.clean()),
    "single": _pair(registry.paper_attack("single")),
    "two-step": _pair(registry.paper_attack("two-step")),
    "one-shot": one_shot_trigger(),
}


def bench_rules(
    rules: Mapping[str, tuple[type[Screen], Recovery]],
    attacks: Mapping[str, tuple[Trigger, AttackSchedule | None]] = BENCH_ATTACKS,
    episodes: int = 16,
    operating_point: OperatingPointLike = None,
    model_seed: int = 0,
    seed: int = 0,
) -> dict[str, dict[str, dict[str, float]]]:
    """Retention of ``late`` with its dual defender under each recovery rule and attack (same episode seeds).

    :param rules: name -> (the Screen class, the Recovery it is given; a custom class may ignore it).
    :param attacks: name -> (trigger, schedule).
    :param episodes: episodes per cell (report seeds ``0 .. episodes-1``).
    :param operating_point: the operating point (``None``: the default rule).
    :param model_seed: the defender's model seed.
    :param seed: the run's seed.
    :return: ``{"retention": {rule: {attack: r}}, "accepted": {rule: {attack: a}}}``: ``r`` is the mean
        return over the undefended clean mean of the same episodes (``retention`` also has an
        ``undefended`` row); ``a`` the share of all steps the rule accepted although the distance test
        flagged them (the ``resynced`` count of :class:`~rts_tutorial.defence.rts.Decision`).
    """
    policy, manifest = load_victim("late")
    bundle = load_defender("late", "dual", model_seed)
    target = manifest["target_action"]
    idx = range(episodes)
    clean = float(np.mean([r.ret for r in run_lockstep(policy, idx, seed)]))
    out: dict[str, dict[str, float]] = {"undefended": {}}
    accepted: dict[str, dict[str, float]] = {}
    for name, (trigger, schedule) in attacks.items():
        rs = run_lockstep(policy, idx, seed, trigger, schedule, None, target_action=target)
        out["undefended"][name] = float(np.mean([r.ret for r in rs])) / clean
    for rule, (screen_class, recovery) in rules.items():
        defence = bundle.defence(operating_point, recovery)
        out[rule], accepted[rule] = {}, {}
        for name, (trigger, schedule) in attacks.items():
            rs = run_lockstep(
                policy, idx, seed, trigger, schedule, defence, target_action=target, screen_class=screen_class
            )
            out[rule][name] = float(np.mean([r.ret for r in rs])) / clean
            accepted[rule][name] = sum(r.resynced for r in rs) / sum(r.length for r in rs)
    return {"retention": out, "accepted": accepted}


def longest_run(flags: Sequence[bool]) -> int:
    """The longest run of consecutive ``True`` in ``flags``.

    :param flags: per-step flags.

    >>> longest_run([False, True, True, False, True])
    2
    """
    best = cur = 0
    for f in flags:
        cur = cur + 1 if f else 0
        best = max(best, cur)
    return best


def plot_trajectories(traces: Mapping[str, Any], dim: int = 2, steps: int = 120, title: str = "") -> Any:
    """One panel per episode: the true value of ``dim`` and what the agent acted on, attacked and flagged steps.

    :param traces: label -> an :class:`~rts_tutorial.episodes.EpisodeResult` recorded with ``record=True``.
    :param dim: the observation dimension to show.
    :param steps: how many steps from the start.
    :param title: the figure's title.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(traces), figsize=(5.2 * len(traces), 3.4), sharey=True, squeeze=False)
    for ax, (label, res) in zip(axes[0], traces.items()):
        tr = res.trace
        n = min(steps, len(tr["obs"]))
        t = np.arange(n)
        ax.plot(t, [o[dim] for o in tr["clean_obs"][:n]], color=TRUE_STATE, lw=1.2, label="true state $s_t$")
        ax.plot(t, [o[dim] for o in tr["obs"][:n]], color=ACTED_ON, lw=1.0, ls="--", label="acted on $x_t$")
        for k in range(n):
            if tr["flagged"][k]:
                ax.axvspan(k - 0.5, k + 0.5, color=FLAGGED, alpha=0.15, lw=0)
            if tr["triggered"][k]:
                ax.axvline(k, color=TRIGGERED, lw=1.5)
        fell = f"fell at step {res.length}" if res.length < 1000 else "did not fall"
        ax.set_title(f"{label}: return {res.ret:.0f}, {fell}", fontsize=9)
        ax.set_xlabel("step (red line: attacked; blue bands: flagged)")
    axes[0, 0].set_ylabel(f"observation dim {dim}")
    axes[0, 0].legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
