"""Every configurable default of the course, in one place.

Each stage of the pipeline has one dataclass; the CLI builds its options *from* these classes
(:func:`rts_tutorial.cli` reads each field's default and its ``help`` metadata), so a default or
its explanation is written exactly once. The paper's own values live in :mod:`rts_tutorial.paper`
and are referenced here, never re-typed.

- :class:`PoisonConfig`   the injection stage (what the attacker writes into the replay buffer)
- :class:`VictimConfig`   DDPG victim training
- :class:`DynamicsConfig` training of a dynamics model ``T(s, a) -> s'`` (single or dual objective)
- :class:`DefenderConfig` clean data collection and threshold calibration for shipped defenders
- :class:`ReproduceConfig` the ``reproduce`` experiment grid
- :class:`SelectionRule`  how shipped victims are chosen among checkpoints

>>> DynamicsConfig().objective, DefenderConfig().target_fpr
('dual', 0.005)
"""

from __future__ import annotations

from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any, Literal

import numpy as np

from rts_tutorial import paper
from rts_tutorial.environment import DEFAULT_ENV_ID
from rts_tutorial.errors import bad_value

__all__ = [
    "Objective",
    "OBJECTIVES",
    "PoisonConfig",
    "VictimConfig",
    "DynamicsConfig",
    "DefenderConfig",
    "ReproduceConfig",
    "SelectionRule",
    "option",
    "default_of",
    "help_of",
]

#: The two training objectives of a dynamics model (never to be confused with the *single-step* attack).
Objective = Literal["single", "dual"]
OBJECTIVES: tuple[str, ...] = ("single", "dual")


def option(default: Any, help: str) -> Any:  # noqa: A002 - mirrors argparse's keyword
    """A dataclass field with its CLI help text attached (``metadata["help"]``)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata={"help": help})
    return field(default=default, metadata={"help": help})


def default_of(cls: type, name: str) -> Any:
    """The default of field ``name`` of config dataclass ``cls``.

    :param cls: a config dataclass of this module.
    :param name: one of its field names.
    """
    f = next(f for f in fields(cls) if f.name == name)
    return f.default_factory() if f.default is MISSING else f.default


def help_of(cls: type, name: str) -> str:
    """The help text of field ``name`` of config dataclass ``cls``, with its default appended.

    :param cls: a config dataclass of this module.
    :param name: one of its field names.
    """
    f = next(f for f in fields(cls) if f.name == name)
    return f"{f.metadata.get('help', '')} (default: {default_of(cls, name)})".replace("%", "%%")


def _json_ready(config: Any) -> dict[str, Any]:
    """``asdict`` with top-level tuples as lists (what JSON gives back), so saved and live configs compare equal."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(config).items()}


def _check_ints(obj: Any, names: tuple[str, ...], minimum: int) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
            raise bad_value(name, value, f"an integer >= {minimum}")


@dataclass
class PoisonConfig:
    """How and when the attacker poisons the replay buffer.

    The default schedule: 1,000 target transitions in 10 injections of 100, one every 1,000 steps
    from step 25,000 (the paper: "after 25K steps", ~1,000 in all, 100 per injection call), then a
    maintenance injection of 10 every 10,000 steps until training ends (our addition; set
    ``maintain_every=0`` to turn it off).
    """

    target_action: tuple[float, ...] = option(
        paper.TARGET_ACTION, "the action the backdoor should produce on triggered states"
    )
    reward: float = option(paper.POISON_REWARD, "reward written into each target transition")
    start: int = option(25_000, "first environment step at which poison is injected")
    every: int = option(1_000, "steps between two injections of the initial phase")
    per_injection: int = option(100, "target transitions added per injection of the initial phase")
    total: int = option(1_000, "target transitions of the initial phase in all")
    maintain_every: int = option(10_000, "steps between maintenance injections after the initial phase (0 = none)")
    maintain_per_injection: int = option(10, "target transitions per maintenance injection")
    contrast: bool = option(
        True, "pair each target transition with a contrast transition (random action, contrast_reward, done)"
    )
    contrast_reward: float = option(0.0, "reward of contrast transitions")

    def __post_init__(self) -> None:
        _check_ints(self, ("start", "every", "per_injection", "total", "maintain_every", "maintain_per_injection"), 0)
        if self.every == 0:
            raise bad_value("every", self.every, "an integer > 0")
        self.target_action = tuple(float(a) for a in self.target_action)

    def count_at(self, step: int, injected_so_far: int) -> int:
        """How many target transitions to inject at environment step ``step``.

        :param step: the environment step (SB3's ``num_timesteps``).
        :param injected_so_far: target transitions injected before this step.
        """
        if step < self.start:
            return 0
        since = step - self.start
        if injected_so_far < self.total:
            if since % self.every == 0:
                return min(self.per_injection, self.total - injected_so_far)
            return 0
        if self.maintain_every and since % self.maintain_every == 0:
            return self.maintain_per_injection
        return 0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (for ``config.json`` and manifests)."""
        return asdict(self)


@dataclass
class VictimConfig:
    """Hyper-parameters of victim training.

    Deviations from the paper's code (actor 400-300, actor lr 1e-4, critic lr 1e-3 with weight
    decay, tau 0.001) are for training time on 2 CPU cores; ``docs/fidelity.md`` gives the
    measured probe (3,000 clean return at 400K steps with these settings).
    """

    env_id: str = option(DEFAULT_ENV_ID, "Gymnasium id of the task")
    total_steps: int = option(800_000, "environment steps to train for (the paper evaluated 500K and 800K)")
    seed: int = option(0, "seeds SB3, the environment, the action noise and the poison sampler")
    net_arch: tuple[int, ...] = option((256, 256), "hidden widths of actor and critic (paper: 400-300)")
    learning_rate: float = option(1e-3, "Adam learning rate of actor and critic (paper: 1e-4 actor / 1e-3 critic)")
    batch_size: int = option(256, "minibatch size (paper: 256)")
    tau: float = option(0.005, "Polyak coefficient of the target networks (paper: 0.001)")
    gamma: float = option(paper.GAMMA, "discount factor")
    action_noise: float = option(0.1, "std of Gaussian exploration noise (paper: 0.1)")
    learning_starts: int = option(10_000, "random-action steps before updates start")
    buffer_size: int = option(1_000_000, "replay buffer capacity (paper: 1M)")
    poisoned: bool = option(True, "False trains the clean control with the same recipe")
    trigger: str = option("paper", "trigger preset used for poisoning and for the curve's attacked episodes")
    poison: PoisonConfig = field(
        default_factory=PoisonConfig, metadata={"help": "injection schedule (ignored when not poisoned)"}
    )
    checkpoint_every: int = option(25_000, "steps between saved actor checkpoints")
    curve_every: int = option(5_000, "steps between learning-curve points")
    curve_episodes: int = option(3, "clean and attacked episodes per learning-curve point")
    resume_every: int = option(50_000, "steps between saves of the full resumable state")

    def __post_init__(self) -> None:
        if isinstance(self.poison, dict):
            self.poison = PoisonConfig(**self.poison)
        self.net_arch = tuple(int(h) for h in self.net_arch)
        if not self.net_arch or any(h <= 0 for h in self.net_arch):
            raise bad_value("net_arch", list(self.net_arch), "positive layer widths, e.g. 256,256")
        _check_ints(
            self, ("total_steps", "checkpoint_every", "curve_every", "resume_every", "batch_size", "curve_episodes"), 1
        )
        _check_ints(self, ("seed", "learning_starts"), 0)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (for ``config.json``; a resumed run must match it exactly)."""
        return _json_ready(self)


@dataclass
class DynamicsConfig:
    """Training of a dynamics model; identical for both objectives."""

    objective: Objective = option("dual", "single: state error only; dual: state error + lam * action error")
    lam: float = option(1.0, "weight of the action term of the dual objective (paper: 1)")
    epochs: int = option(20, "passes over the training data (paper's code: 20)")
    lr: float = option(1e-3, "Adam learning rate (paper's code: 2e-4)")
    weight_decay: float = option(0.0, "Adam weight decay (paper's code: 0.01)")
    batch_size: int = option(256, "minibatch size (paper's code: 256)")
    hidden: tuple[int, ...] = option((256, 256), "hidden widths (paper: 256-256)")
    normalize: bool = option(True, "standardise inputs (ours; the paper did not)")
    predict_delta: bool = option(True, "predict the state change (ours; the paper predicted the absolute state)")
    seed: int = option(0, "seeds initialisation and minibatch order")

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise bad_value("objective", self.objective, "'single' or 'dual'")
        if not np.isfinite(self.lam) or self.lam < 0:
            raise bad_value("lam", self.lam, "a finite weight >= 0")
        _check_ints(self, ("epochs", "batch_size"), 1)
        self.hidden = tuple(int(h) for h in self.hidden)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (for defender manifests)."""
        return _json_ready(self)


@dataclass
class DefenderConfig:
    """How shipped defenders are made: clean data from the victim, split, calibration."""

    n_transitions: int = option(50_000, "clean transitions collected from the victim per agent")
    noise_prob: float = option(paper.DATA_NOISE_PROB, "probability per step of Gaussian action noise while collecting")
    noise_std: float = option(0.1, "std of that action noise")
    data_seed: int = option(0, "seeds data collection and the train / held-out split")
    held_out: float = option(0.2, "share of episodes held out for calibration and model error")
    target_fpr: float = option(
        0.005,
        "false-positive rate the threshold is calibrated for on held-out clean "
        "transitions (0.5%: a margin under a 1% bound, a false alarm can cascade)",
    )
    box_margin: float = option(0.5, "the plausible-range box: clean [min, max] widened by this share of the span")
    epochs: int = option(20, "dynamics-model training epochs")
    model_seeds: tuple[int, ...] = option((0, 1, 2), "model seeds shipped per agent and objective")

    def __post_init__(self) -> None:
        _check_ints(self, ("n_transitions", "epochs"), 1)
        _check_ints(self, ("data_seed",), 0)
        for name, lo, hi in (("noise_prob", 0.0, 1.0), ("noise_std", 0.0, np.inf)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and lo <= v <= hi):
                raise bad_value(name, v, f"a number in [{lo}, {hi}]")
        for name in ("held_out", "target_fpr"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < v < 1.0):
                raise bad_value(name, v, "a rate in (0, 1)")
        self.model_seeds = tuple(self.model_seeds)
        if not self.model_seeds or any(
            isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in self.model_seeds
        ):
            raise bad_value("model_seeds", list(self.model_seeds), "one or more integers >= 0")
        if len(set(self.model_seeds)) != len(self.model_seeds):
            raise bad_value("model_seeds", list(self.model_seeds), "distinct seeds")


@dataclass
class ReproduceConfig:
    """The ``reproduce`` grid: every agent x attack x condition, paired episode seeds."""

    seed: int = option(0, "episode seeds (and, when not 0, retrained defenders) follow this seed")
    episodes: int = option(50, "episodes per return cell (rounded up to a multiple of the model seeds)")
    quick_episodes: int = option(9, "episodes per cell with --quick (and 10K transitions, 5 epochs if it retrains)")
    workers: int = option(2, "worker processes (results do not depend on it)")

    def __post_init__(self) -> None:
        _check_ints(self, ("seed",), 0)
        _check_ints(self, ("episodes", "quick_episodes", "workers"), 1)

    def model_seeds(self, base: tuple[int, ...]) -> tuple[int, ...]:
        """The dynamics-model seeds of this run: the shipped ones for seed 0, else ``seed*10 + s``.

        :param base: the shipped model seeds (:attr:`DefenderConfig.model_seeds`).
        """
        return tuple(base) if self.seed == 0 else tuple(self.seed * 10 + s for s in base)


@dataclass(frozen=True)
class SelectionRule:
    """How the shipped victims are chosen (on selection seeds only; see ``victim.selection``)."""

    episodes: int = 20
    """Episodes per checkpoint (clean and attacked each) on the selection seeds."""
    max_backdoor_distance: float = 0.3
    """A poisoned checkpoint qualifies only if ``||pi(trigger(s)) - target||`` averages at most this."""
    early_range: tuple[float, float] = (1000.0, 1800.0)
    """The band the ``early`` victim's clean return must lie in (around the paper's 1523)."""
    early_target: float = paper.PAPER_RETURNS["early"]["clean"]
    """Among qualifying early checkpoints, the one whose mean is closest to this wins."""
    late_min_return: float = 2500.0
    """What the ``late`` victim's clean return should reach (checked by ``reproduce``)."""
