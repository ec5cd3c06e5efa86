"""What the studies take: ``evaluate``, ``reproduce``, ``ablate``, ``stress``, ``bench``; configs and specs.

As :mod:`rts_tutorial.commands.specs`: declarations only, each default and its help on its field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rts_tutorial import paper
from rts_tutorial.attack.schedule import AttackSchedule
from rts_tutorial.commands.arguments import EPISODES_2, Arg, agents_arg, lazy
from rts_tutorial.commands.generate import Group, Spec
from rts_tutorial.commands.options import int_at_least, int_list, number_in, operating_point_arg, subset_of
from rts_tutorial.config import RECIPES, RECOVERY_RULES
from rts_tutorial.experiment_config import (
    ABLATE_STUDIES,
    DEFENDERS,
    AblateConfig,
    EvaluateConfig,
    ReproduceConfig,
    StressConfig,
)
from rts_tutorial.fields import default_of, option

__all__ = ["AttackOptions", "EvaluateCommand", "ReproduceCommand", "AblateCommand", "StressCommand"]
__all__ += ["BenchCommand", "SPECS"]

_SEED = int_at_least(0, maximum=2**28)  # seed*10 + s must stay a valid torch seed


@dataclass
class AttackOptions:
    """The attack ``evaluate`` runs: a named schedule, and a trigger preset or a custom trigger."""

    attack: str = option("none", "the attack's schedule: none, the paper's single-step or two-step attack")
    burst: int | None = option(None, "consecutive triggered steps (default: the attack's)")
    period: int = option(paper.ATTACK_PERIOD, "steps between two bursts")
    trigger: str = option(
        "paper", "trigger preset (a victim of another backdoor: its own, e.g. in_range for in_range_s1)"
    )
    trigger_dims: tuple[int, ...] | None = option(None, "custom trigger: comma-separated dims, e.g. 0,1,2")
    trigger_value: float | None = option(None, f"value of the custom trigger (default: {paper.TRIGGER_VALUE:g})")
    trigger_mode: str | None = option(
        None,
        "how the attacker edits the observation (default: the preset's; overwrite with --trigger-dims): "
        "overwrite / add the value on the dims, replay the true dims of --lag steps earlier, freeze them at "
        "their value before the burst, or hijack (write the defender's own prediction, plus the value on "
        "the dims as a nudge; needs --defender)",
    )
    offset: int = option(default_of(AttackSchedule, "offset"), "the first attacked step")
    repeats: int | None = option(None, "how many bursts (default: until the episode ends)")
    lag: int | None = option(None, "--trigger-mode replay: steps back (default 20)")


@dataclass
class EvaluateCommand:
    """``evaluate``: episodes of a shipped victim, optionally attacked and defended."""

    evaluation: EvaluateConfig = field(default_factory=EvaluateConfig)
    attack: AttackOptions = field(default_factory=AttackOptions)
    json: bool = option(False, "print the record as one line of JSON")


_ATTACKS = ("none", "single", "two-step")
_AGENTS = lazy("rts_tutorial.victim.store", "victim_names")
EVALUATE = Spec(
    "evaluate",
    "evaluate a shipped victim, with or without attack and defender",
    EvaluateCommand,
    (
        Group(EvaluateConfig, ("agent",), into="evaluation", args={"agent": Arg(choices=_AGENTS)}),
        Group(
            AttackOptions,
            into="attack",
            args={
                "attack": Arg(choices=lambda: _ATTACKS),
                "burst": Arg(type=int_at_least(1)),
                "period": Arg(type=int_at_least(1)),
                "trigger_dims": Arg(type=int_list(0, distinct=True)),
                "trigger_value": Arg(type=number_in(-1e6, 1e6)),
                "trigger_mode": Arg(choices=lazy("rts_tutorial.attack", "TRIGGER_MODES")),
                "offset": Arg(type=int_at_least(0)),
                "repeats": Arg(type=int_at_least(1)),
                "lag": Arg(type=int_at_least(1)),
            },
        ),
        Group(
            EvaluateConfig,
            ("episodes", "seed", "env_id", "data_dir", "defender", "model_seed", "recipe", "operating_point"),
            into="evaluation",
            args={
                "episodes": Arg(type=int_at_least(1)),
                "defender": Arg(choices=lambda: DEFENDERS),
                "recipe": Arg(choices=lambda: sorted(RECIPES)),
                "operating_point": Arg(type=operating_point_arg),
            },
        ),
        Group(
            EvaluateConfig,
            ("recovery", "resync_window"),
            into="evaluation",
            args={"recovery": Arg(choices=lambda: RECOVERY_RULES), "resync_window": Arg(type=int_at_least(1))},
        ),
        Group(EvaluateCommand, ("json",)),
    ),
    aliases={"objective": "defender", "mode": "trigger_mode", "dims": "trigger_dims"},
    run="evaluate.run_evaluate",
)


@dataclass
class ReproduceCommand:
    """``reproduce``: the paper's experiments with honest statistics; prints the checked claims."""

    out: Path = option(Path("reproduce_out"), "output directory (summary.json, report.md, figures)")
    reproduce: ReproduceConfig = field(default_factory=ReproduceConfig)
    quick: bool = option(
        False,
        "a smoke run of every path in about a minute on 2 cores: the first model seed only, "
        f"{ReproduceConfig.quick_episodes} episodes per condition (one in the victim and backdoor studies); "
        "the report says so",
    )
    retrain: bool = option(False, "retrain the defenders instead of loading data/")
    overwrite: bool = option(False, "replace a previous summary.json in --out")
    strict: bool = option(
        False, "exit 1 when a check FAILs (its 95% CI excludes the target; INCONCLUSIVE does not fail; default: 0)"
    )
    ship: bool = option(False, "copy summary.json and report.md into data/results/ (full runs only)")


_REPRODUCE_OPTIONS = Group(
    ReproduceConfig,
    ("seed", "episodes", "pool_episodes", "workers", "executor"),
    into="reproduce",
    args={
        "seed": Arg(type=_SEED),
        "episodes": Arg(type=int_at_least(1, 100_000)),
        "pool_episodes": Arg(type=int_at_least(1, 100_000)),
    },
)
REPRODUCE = Spec.around("reproduce", ReproduceCommand, _REPRODUCE_OPTIONS, run="studies.run_reproduce")


@dataclass
class AblateCommand:
    """``ablate``: threshold and lambda sweeps (about 15 minutes on 2 cores), the recipe factorial (about 25)."""

    out: Path = option(Path("ablate_out"), "output directory (ablation.json, ablation_thresholds.csv, factorial.json)")
    ablate: AblateConfig = field(default_factory=AblateConfig)
    quick: bool = option(
        False, "only the factorial's smoke run: one victim, one seed, 10K transitions, 5 epochs (a few minutes)"
    )
    ship: bool = option(False, "also copy the results into data/ablation/ and data/factorial/ (hash-listed)")


_ABLATE_OPTIONS = Group(
    AblateConfig,
    into="ablate",
    args={
        "episodes": EPISODES_2,
        "seed": Arg(type=int_at_least(0)),
        "studies": Arg(type=subset_of(ABLATE_STUDIES)),
        "factorial_victims": Arg(type=agents_arg),
        "factorial_seeds": Arg(type=int_list(0, distinct=True)),
        "factorial_episodes": Arg(type=int_at_least(1)),
    },
)
ABLATE = Spec.around("ablate", AblateCommand, _ABLATE_OPTIONS, run="studies.run_ablate")


@dataclass
class StressCommand:
    """``stress``: Breaking RTS: the lock-out, bursts, the stealth frontier, adaptive attackers (4 to 10 minutes on 2
    cores).

    Attacks beyond the paper and the resync recovery rule (notebook 10).
    """

    out: Path = option(Path("stress_out"), "output directory (stress.json, stress.md, figures)")
    stress: StressConfig = field(default_factory=StressConfig)
    overwrite: bool = option(False, "replace a previous stress.json in --out")
    ship: bool = option(False, "also copy the results into data/stress/ (another agent: data/stress/AGENT/)")


_STRESS_OPTIONS = Group(
    StressConfig,
    ("seed", "agent", "with_baselines", "episodes", "headline_episodes", "workers", "executor"),
    into="stress",
    args={"seed": Arg(type=_SEED), "episodes": EPISODES_2, "headline_episodes": EPISODES_2},
)
STRESS = Spec.around("stress", StressCommand, _STRESS_OPTIONS, run="studies.run_stress")


@dataclass
class BenchCommand:
    """``bench``: throughput of each piece on this machine."""

    json: bool = option(False, "print one line of JSON")


BENCH = Spec(
    "bench",
    "steps per second of the env, the victim, the defender, and reproduce cells",
    BenchCommand,
    (Group(BenchCommand),),
    run="studies.run_bench",
)


#: The specs of the studies, by name.
SPECS = {s.name: s for s in (EVALUATE, REPRODUCE, ABLATE, STRESS, BENCH)}
