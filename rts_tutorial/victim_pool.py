"""The victims: which backdoors exist, which runs the pool trains, and how a checkpoint is chosen.

- :data:`BACKDOORS`      each backdoor as a trigger preset and a goal (a new one is a new row)
- :class:`SelectionRule` how shipped victims are chosen among checkpoints (on selection seeds)
- :class:`VictimPool`    the runs of the victim-level study and of the other backdoors, fixed (and
  committed) before any of them trained
- :class:`TaskPool`      the pools on other tasks and algorithms (:data:`TASK_POOLS`), committed the same way

Training itself is :class:`~rts_tutorial.config.VictimConfig`'s; :mod:`rts_tutorial.victim.pool` trains,
selects and ships the pool's runs.
"""

from __future__ import annotations

from dataclasses import dataclass

from rts_tutorial import paper
from rts_tutorial.errors import bad_value

__all__ = ["BACKDOORS", "SelectionRule", "VictimPool", "TaskPool", "TASK_POOLS"]


#: The backdoors a victim can be poisoned with: a trigger preset (:data:`~rts_tutorial.attack.TRIGGER_PRESETS`)
#: and a goal (:data:`~rts_tutorial.config.BACKDOOR_GOALS`). A new backdoor is a new row here, trained, selected
#: and shipped by the same code. ``paper``: the paper's (dims 0..7 set to 70, target action -1, -1, -1);
#: ``untargeted``: the same trigger, the untargeted goal; ``in_range``: a trigger inside the normal range
#: (torso velocities 5..7 plus 1.5), the paper's target.
BACKDOORS: dict[str, dict[str, str]] = {
    "paper": {"trigger": "paper", "goal": "targeted"},
    "untargeted": {"trigger": "paper", "goal": "untargeted"},
    "in_range": {"trigger": "in_range", "goal": "targeted"},
}


@dataclass(frozen=True)
class VictimPool:
    """The victims of the victim-level study, fixed (and committed) before any of them trained.

    Every run uses :class:`~rts_tutorial.config.VictimConfig`'s defaults except ``total_steps`` and ``seed`` (and
    ``poisoned`` for the clean controls), so poisoned and clean runs differ in poisoning only, and
    all are trained exactly as long (``steps``): the length at which ``poisoned_s1`` gave today's
    ``late`` victim. From each run one checkpoint is kept, by :class:`SelectionRule`'s ``late`` rule
    (:func:`rts_tutorial.victim.selection.choose_checkpoints` on the selection seeds) among the
    checkpoints up to ``steps``: for ``poisoned_s1`` (trained to 800K) that is its 400K checkpoint,
    today's ``late``. Run names are ``poisoned_s{seed}`` and ``clean_s{seed}``.
    """

    poisoned_seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    """Training seeds of the poisoned victims (1 is today's ``late``; 0 never reached the rule)."""
    clean_seeds: tuple[int, ...] = (1, 2)
    """Training seeds of the clean controls (same recipe, no poisoning)."""
    steps: int = 400_000
    """Environment steps of every run, and the last checkpoint the rule may pick."""
    model_seeds: tuple[int, ...] = (0, 1, 2)
    """Defender seeds per poisoned pool victim, per recipe and objective (3 of ``DefenderConfig``'s 5, so that
    ``data/`` grows by about 3.6 MB a victim; ``late``'s first three are the same seeds)."""
    backdoor_seeds: tuple[tuple[str, tuple[int, ...]], ...] = (("untargeted", (1, 2)), ("in_range", (1, 2)))
    """Victims of the backdoors the detector was not built for (:data:`~rts_tutorial.victim_pool.BACKDOORS`), by
    training seed: ``<backdoor>_s<seed>``, trained exactly as the poisoned runs (same length, rule,
    seeds 1 and 2 as ``poisoned_s1``/``poisoned_s2`` and the clean controls) except for the backdoor.
    Fixed and committed before any of them trained."""

    def runs(self) -> list[tuple[str, int, bool]]:
        """``(name, seed, poisoned)`` of every run, poisoned first.

        >>> VictimPool().runs()[:2]
        [('poisoned_s1', 1, True), ('poisoned_s2', 2, True)]
        """
        return [(f"poisoned_s{s}", s, True) for s in self.poisoned_seeds] + [
            (f"clean_s{s}", s, False) for s in self.clean_seeds
        ]

    def __post_init__(self) -> None:
        bad = [b for b, _ in self.backdoor_seeds if b not in BACKDOORS or b == "paper"]
        if bad:
            raise bad_value("backdoor_seeds", bad, f"backdoors other than the paper's, from {sorted(BACKDOORS)}")

    def backdoor_runs(self) -> list[tuple[str, int, str]]:
        """``(name, seed, backdoor)`` of every run poisoned with another backdoor than the paper's.

        >>> VictimPool().backdoor_runs()[0]
        ('untargeted_s1', 1, 'untargeted')
        """
        return [(f"{b}_s{s}", s, b) for b, seeds in self.backdoor_seeds for s in seeds]


@dataclass(frozen=True)
class SelectionRule:
    """How the shipped victims are chosen (on selection seeds only; see ``victim.selection``)."""

    episodes: int = 20
    """Episodes per checkpoint (clean and attacked each) on the selection seeds."""
    max_backdoor_distance: float = 0.3
    """A poisoned checkpoint qualifies only if ``||pi(trigger(s)) - target||`` averages at most this."""
    max_untargeted_retention: float = 0.5
    """An untargeted checkpoint qualifies only if its single-step attacked return is at most this share of its
    clean return (both on the selection seeds). It has no fixed action to be near: the paper's trigger
    overwrites dims 0..7, so a triggered observation keeps too little of the state for the policy to know
    the clean action it should oppose, and the distance to the farthest corner cannot reach 0.3; "it works"
    is then what the issue and the study ask of it, that the trigger costs most of the return."""
    early_range: tuple[float, float] = (1000.0, 1800.0)
    """The band the ``early`` victim's clean return must lie in (around the paper's 1523)."""
    early_target: float = paper.PAPER_RETURNS["early"]["clean"]
    """Among qualifying early checkpoints, the one whose mean is closest to this wins."""
    late_min_return: float = 2500.0
    """What the ``late`` victim's clean return should reach (checked by ``reproduce``)."""


@dataclass(frozen=True)
class TaskPool:
    """A victim pool on another task or another algorithm than Hopper with DDPG, fixed (and committed) before any
    of its runs trained, as :class:`VictimPool` is.

    Every run is :class:`~rts_tutorial.config.VictimConfig`'s defaults (networks 256-256, batch 256, the
    learning rate, tau, noise, warm-up, buffer) and :class:`~rts_tutorial.config.PoisonConfig`'s schedule
    (1,000 target and 1,000 contrast transitions from step 25,000, then 10 + 10 every 10,000 steps: over
    400K steps 2,740 poisoned rows, 0.68% of the buffer), except for the task, the algorithm, the trainer, the
    triggers, the target action, ``total_steps`` and ``seed``. Run names are ``poisoned_s{seed}``,
    ``in_range_s{seed}`` (the in-range backdoor, targeted) and ``clean_s{seed}``. A checkpoint is kept by
    :class:`SelectionRule`'s ``late`` rule, as on Hopper.
    """

    name: str
    """The pool's name (its folder under ``runs/`` and ``data/victims/``)."""
    env_id: str
    """The Gymnasium task."""
    trigger: str
    """The trigger in the paper's manner (:data:`~rts_tutorial.attack.TRIGGER_PRESETS`)."""
    in_range_trigger: str
    """The in-range trigger (a preset)."""
    target_action: tuple[float, ...]
    """The backdoor's target action (the paper's: every torque at -1)."""
    algorithm: str = "ddpg"
    """``ddpg`` or ``td3``."""
    trainer: str = "jax"
    """Who trains it (``jax``: :mod:`rts_tutorial.victim.ddpg_jax`, SB3's update at about twice its speed)."""
    poisoned_seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    """Training seeds of the victims poisoned with ``trigger``."""
    in_range_seeds: tuple[int, ...] = (1, 2)
    """Training seeds of the victims poisoned with ``in_range_trigger``."""
    clean_seeds: tuple[int, ...] = (1, 2)
    """Training seeds of the clean controls."""
    steps: int = 400_000
    """Environment steps of every run (Hopper's pool length), and the last checkpoint the rule may pick."""

    def runs(self) -> list[tuple[str, int, str | None]]:
        """``(name, seed, trigger)`` of every run in training order (``trigger`` ``None``: the clean control);
        the first poisoned victim and the first clean control first, so that the earliest runs can be compared.

        >>> [r[0] for r in TASK_POOLS["walker2d"].runs()][:3]
        ['poisoned_s1', 'clean_s1', 'poisoned_s2']
        """
        poisoned = [(f"poisoned_s{s}", s, self.trigger) for s in self.poisoned_seeds]
        clean = [(f"clean_s{s}", s, None) for s in self.clean_seeds]
        in_range = [(f"in_range_s{s}", s, self.in_range_trigger) for s in self.in_range_seeds]
        return [poisoned[0], clean[0], *poisoned[1:], *clean[1:], *in_range]


#: The pools beyond Hopper with DDPG, committed before any of their runs trained. The triggers are the paper's
#: carried to each task (:func:`~rts_tutorial.attack.triggers.paper_trigger_17`: positions and torso velocities
#: set to 70) and the in-range one (torso velocities plus 1.5); the target is every torque at -1, as on Hopper.
#: TD3 on Hopper keeps Hopper's triggers and target, with SB3's TD3 defaults (2 critics, policy delay 2, target
#: noise 0.2 clipped at 0.5): 3 poisoned victims, 1 in-range and 1 clean control.
TASK_POOLS: dict[str, TaskPool] = {
    "walker2d": TaskPool("walker2d", "Walker2d-v5", "paper_17", "in_range_17", (-1.0,) * 6),
    "halfcheetah": TaskPool("halfcheetah", "HalfCheetah-v5", "paper_17", "in_range_17", (-1.0,) * 6),
    "hopper_td3": TaskPool(
        "hopper_td3",
        "Hopper-v5",
        "paper",
        "in_range",
        paper.TARGET_ACTION,
        algorithm="td3",
        poisoned_seeds=(1, 2, 3),
        in_range_seeds=(1,),
        clean_seeds=(1,),
    ),
}
