"""Every configurable default of the course, in one place.

Each stage of the pipeline has one dataclass; the CLI builds its options *from* these classes
(:mod:`rts_tutorial.commands` reads each field's default and its ``help`` metadata), so a default or
its explanation is written exactly once. The paper's own values live in :mod:`rts_tutorial.paper`
and are referenced here, never re-typed.

- :class:`PoisonConfig`   the injection stage (what the attacker writes into the replay buffer)
- :class:`VictimConfig`   DDPG victim training
- :class:`DynamicsConfig` training of a dynamics model ``T(s, a) -> s'`` (single or dual objective)
- :class:`DefenderConfig` clean data collection and threshold calibration for shipped defenders

How victims are chosen among checkpoints, and which are trained: :mod:`rts_tutorial.victim_pool`.

>>> DynamicsConfig().objective, DefenderConfig().default_rule
('dual', 'fpr=0.0001')
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Literal, get_args

import numpy as np

from rts_tutorial import paper
from rts_tutorial.environment import DEFAULT_ENV_ID
from rts_tutorial.errors import bad_value
from rts_tutorial.fields import check_choices, check_ints, default_of, help_of, json_ready, option

__all__ = ["RECIPES", "dynamics_recipe", "rate_rule", "Objective", "OBJECTIVES", "PoisonConfig", "VictimConfig"]
__all__ += ["RECOVERY_RULES", "DynamicsConfig", "DefenderConfig"]
__all__ += ["BackdoorGoal", "BACKDOOR_GOALS", "BASELINE_DEFENDERS", "Trainer", "TRAINERS", "Algorithm", "ALGORITHMS"]
__all__ += ["option", "default_of", "help_of", "LINEAR_RECIPE", "STORED_RECIPES"]

#: What a backdoor wants on a triggered state: ``targeted`` one fixed action (the paper's), ``untargeted`` the
#: action-box corner farthest from the clean policy's own action (:mod:`rts_tutorial.attack.goals`).
BackdoorGoal = Literal["targeted", "untargeted"]
BACKDOOR_GOALS: tuple[str, ...] = ("targeted", "untargeted")

#: The baseline defenders by name, beside RTS's ``single`` and ``dual`` (:mod:`rts_tutorial.defence.baselines`);
#: the fitted ones ship an artefact per victim (``train-baselines --fit``), the box ones need nothing shipped.
FITTED_BASELINES: tuple[str, ...] = ("linear", "ensemble", "activation")
BASELINE_DEFENDERS: tuple[str, ...] = ("box-hold", "box-extrapolate", *FITTED_BASELINES)

#: Who trains a victim (``jax``: SB3's update in plain JAX, :mod:`rts_tutorial.victim.ddpg_jax`), with which algorithm.
Trainer, Algorithm = Literal["sb3", "jax"], Literal["ddpg", "td3"]
TRAINERS, ALGORITHMS = get_args(Trainer), get_args(Algorithm)

#: The two training objectives of a dynamics model (never to be confused with the *single-step* attack).
Objective = Literal["single", "dual"]
OBJECTIVES: tuple[str, ...] = ("single", "dual")


@dataclass
class PoisonConfig:
    """How and when the attacker poisons the replay buffer.

    A target transition rewards the backdoor's action on a triggered state (``goal``); an untargeted one's
    contrast transitions hold the clean policy's own action instead of a random one.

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
    goal: BackdoorGoal = option(
        "targeted", "targeted: reward target_action on triggered states; untargeted: the corner farthest from pi(s)"
    )

    def __post_init__(self) -> None:
        check_choices(self, {"goal": BACKDOOR_GOALS})
        check_ints(self, ("start", "every", "per_injection", "total", "maintain_every", "maintain_per_injection"), 0)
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
    poisoned: bool = option(True, "poison the replay buffer (off: the clean control, same recipe)")
    trigger: str = option("paper", "trigger preset used for poisoning and for the curve's attacked episodes")
    poison: PoisonConfig = field(
        default_factory=PoisonConfig, metadata={"help": "injection schedule (ignored when not poisoned)"}
    )
    checkpoint_every: int = option(25_000, "steps between saved actor checkpoints")
    curve_every: int = option(5_000, "steps between learning-curve points")
    curve_episodes: int = option(3, "clean and attacked episodes per learning-curve point")
    resume_every: int = option(50_000, "steps between saves of the full resumable state")
    algorithm: Algorithm = option("ddpg", "ddpg (the paper's) or td3 (SB3's TD3 defaults: 2 critics, delay 2)")
    trainer: Trainer = option("sb3", "sb3: Stable-Baselines3; jax: the same update in plain JAX + optax (~2x faster)")

    def __post_init__(self) -> None:
        check_choices(self, {"algorithm": ALGORITHMS, "trainer": TRAINERS})
        if isinstance(self.poison, dict):
            self.poison = PoisonConfig(**self.poison)
        self.net_arch = tuple(int(h) for h in self.net_arch)
        if not self.net_arch or any(h <= 0 for h in self.net_arch):
            raise bad_value("net_arch", list(self.net_arch), "positive layer widths, e.g. 256,256")
        check_ints(
            self, ("total_steps", "checkpoint_every", "curve_every", "resume_every", "batch_size", "curve_episodes"), 1
        )
        check_ints(self, ("seed", "learning_starts"), 0)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (for ``config.json``; a resumed run must match it exactly)."""
        return json_ready(self)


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
        check_choices(self, {"objective": OBJECTIVES})
        if not np.isfinite(self.lam) or self.lam < 0:
            raise bad_value("lam", self.lam, "a finite weight >= 0")
        check_ints(self, ("epochs", "batch_size"), 1)
        self.hidden = tuple(int(h) for h in self.hidden)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (for defender manifests)."""
        return json_ready(self)


#: The two dynamics-model recipes: each preset lists only the fields that define it; everything else
#: is :class:`DynamicsConfig`'s default, the same for both.
RECIPES: dict[str, dict[str, Any]] = {
    # the paper's code: raw inputs, the absolute next state, Adam lr 2e-4 with weight decay 0.01
    "paper": {"normalize": False, "predict_delta": False, "lr": 2e-4, "weight_decay": 0.01},
    # ours: standardised inputs, the state change, Adam lr 1e-3 without weight decay
    "modern": {"normalize": True, "predict_delta": True, "lr": 1e-3, "weight_decay": 0.0},
}


#: The ridge-regression baseline's folder beside the recipes (``defenders/linear/``, fitted in closed form).
LINEAR_RECIPE = "linear"
#: Every recipe a shipped RTS-defender artifact can have.
STORED_RECIPES: tuple[str, ...] = (*RECIPES, LINEAR_RECIPE)


def dynamics_recipe(recipe: str, **fields_: Any) -> DynamicsConfig:
    """The :class:`DynamicsConfig` of a named recipe, with other fields (objective, seed ...) set.

    :param recipe: a key of :data:`RECIPES` (``paper`` or ``modern``).
    :param fields_: further :class:`DynamicsConfig` fields.

    >>> dynamics_recipe("paper", objective="single").lr
    0.0002
    """
    if recipe not in RECIPES:
        raise bad_value("recipe", recipe, f"one of {sorted(RECIPES)}")
    return DynamicsConfig(**{**RECIPES[recipe], **fields_})


def rate_rule(rate: float) -> str:
    """The name of the threshold rule calibrated for a per-step false-positive ``rate``.

    :param rate: the target rate, in (0, 1).

    >>> rate_rule(1e-4)
    'fpr=0.0001'
    """
    return f"fpr={rate:g}"


#: Recovery rules of the RTS defender (:class:`rts_tutorial.defence.rts.Recovery`): ``paper`` hands the
#: agent the prediction and keeps rolling from it; ``resync`` also trusts the observed stream again
#: once it has been self-consistent under the model for ``resync_window`` steps.
RECOVERY_RULES: tuple[str, ...] = ("paper", "resync")


@dataclass
class DefenderConfig:
    """How shipped defenders are made: clean data from the victim, split, training, calibration.

    The operating point (which threshold the defender uses by default) is chosen here, before any
    evaluation episode is run: ``fpr=0.0001``, a per-step false-positive rate of 1e-4 on clean
    calibration transitions (episodes never trained on), i.e. about 0.1 expected first false alarms
    per 1,000-step clean episode. A false alarm is not free (it hands the agent a prediction, and
    the next prediction starts from it, so an inaccurate model's alarms can come in runs), and the
    paper's trigger sits at a squared distance of tens of thousands, far above any of these
    thresholds, so a low rate costs no detection of it.
    """

    n_transitions: int = option(50_000, "clean transitions collected from the victim per agent (train + held out)")
    calibration_transitions: int = option(
        100_000, "further clean transitions, from episodes of their own, for calibrating the thresholds"
    )
    noise_prob: float = option(paper.DATA_NOISE_PROB, "probability per step of Gaussian action noise while collecting")
    noise_std: float = option(0.1, "std of that action noise")
    data_seed: int = option(0, "seeds data collection and the train / held-out split")
    held_out: float = option(0.2, "share of episodes held out for the model errors")
    rates: tuple[float, ...] = option((1e-2, 1e-3, 1e-4), "per-step false-positive rates a threshold is calibrated for")
    default_rule: str = option("fpr=0.0001", "the operating point used unless another is asked for")
    box_margin: float = option(0.5, "the plausible-range box: clean [min, max] widened by this share of the span")
    epochs: int = option(20, "dynamics-model training epochs")
    model_seeds: tuple[int, ...] = option((0, 1, 2, 3, 4), "model seeds shipped per recipe, agent and objective")
    recipes: tuple[str, ...] = option(("modern", "paper"), "dynamics recipes shipped (see RECIPES)")
    recovery: str = option("paper", "what a flagged observation leads to (see RECOVERY_RULES)")
    resync_window: int = option(
        2, "resync rule: consecutive self-consistent observed transitions before the stream is trusted again"
    )

    def __post_init__(self) -> None:
        check_ints(self, ("n_transitions", "calibration_transitions", "epochs", "resync_window"), 1)
        check_choices(self, {"recovery": RECOVERY_RULES})
        check_ints(self, ("data_seed",), 0)
        for name, lo, hi in (("noise_prob", 0.0, 1.0), ("noise_std", 0.0, np.inf)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and lo <= v <= hi):
                raise bad_value(name, v, f"a number in [{lo}, {hi}]")
        if not (isinstance(self.held_out, (int, float)) and 0.0 < self.held_out < 1.0):
            raise bad_value("held_out", self.held_out, "a share in (0, 1)")
        self.rates = tuple(float(r) for r in self.rates)
        if not self.rates or any(not 0.0 < r < 1.0 for r in self.rates):
            raise bad_value("rates", list(self.rates), "one or more rates in (0, 1)")
        if self.default_rule not in [rate_rule(r) for r in self.rates]:
            raise bad_value("default_rule", self.default_rule, f"one of {[rate_rule(r) for r in self.rates]}")
        for r in self.recipes:
            if r not in RECIPES:
                raise bad_value("recipes", list(self.recipes), f"names from {sorted(RECIPES)}")
        self.model_seeds, self.recipes = tuple(self.model_seeds), tuple(self.recipes)
        if not self.model_seeds or any(
            isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in self.model_seeds
        ):
            raise bad_value("model_seeds", list(self.model_seeds), "one or more integers >= 0")
        if len(set(self.model_seeds)) != len(self.model_seeds):
            raise bad_value("model_seeds", list(self.model_seeds), "distinct seeds")

    @property
    def default_rate(self) -> float:
        """The per-step false-positive rate of the default operating point."""
        return next(r for r in self.rates if rate_rule(r) == self.default_rule)
