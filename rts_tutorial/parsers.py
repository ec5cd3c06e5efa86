"""The argument parsers of every ``python -m rts_tutorial`` command.

Options that configure a stage are built from that stage's dataclass in :mod:`rts_tutorial.config`
(default and help text come from there, through :func:`rts_tutorial.options.add_config_args`); the
argument types refuse a bad value with exit 2 and a message naming the argument, the value and what
was expected. The commands themselves, and their one registry, are in :mod:`rts_tutorial.cli`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rts_tutorial import paper
from rts_tutorial.config import (
    RECIPES,
    RECOVERY_RULES,
    DefenderConfig,
    PoisonConfig,
    ReproduceConfig,
    SelectionRule,
    StressConfig,
    VictimConfig,
    default_of,
    rate_rule,
)
from rts_tutorial.options import (
    POSITIVE,
    add_config_args,
    int_at_least,
    int_list,
    number_in,
    path_arg,
    subset_of,
)

__all__ = ["build_parser"]

_VICTIM_FIELDS = (
    "env_id",
    "total_steps",
    "seed",
    "net_arch",
    "batch_size",
    "learning_starts",
    "poisoned",
    "trigger",
    "checkpoint_every",
    "curve_every",
    "curve_episodes",
    "resume_every",
)
_POISON_FIELDS = ("start", "every", "per_injection", "total", "maintain_every", "maintain_per_injection", "contrast")


def _add_train_victim(sub: Any) -> None:
    from rts_tutorial.attack import TRIGGER_PRESETS

    t = sub.add_parser("train-victim", help="train a (poisoned or clean) DDPG victim, resumably")
    t.add_argument("--out", type=path_arg, required=True, help="run directory (resumes if it holds a run)")
    add_config_args(
        t,
        VictimConfig,
        _VICTIM_FIELDS,
        flags={"total_steps": "--steps", "poisoned": "--clean"},
        types={
            "net_arch": int_list(1, maximum=4096),
            "batch_size": int_at_least(1, maximum=65536),
            "total_steps": int_at_least(1),
            "checkpoint_every": int_at_least(1),
            "curve_every": int_at_least(1),
            "curve_episodes": int_at_least(1),
            "resume_every": int_at_least(1),
        },
    )
    t.set_defaults(trigger="paper")
    for action in t._actions:
        if action.dest == "trigger":
            action.choices = sorted(TRIGGER_PRESETS)
    add_config_args(
        t,
        PoisonConfig,
        _POISON_FIELDS,
        prefix="poison_",
        flags={"contrast": "--no-contrast"},
        types={"every": int_at_least(1)},
    )
    t.add_argument("--wall-limit-min", type=POSITIVE, default=None, help="stop (resumably) after this many minutes")


def _add_evaluate(sub: Any) -> None:
    from rts_tutorial.attack import TRIGGER_MODES, TRIGGER_PRESETS, AttackSchedule
    from rts_tutorial.victim.store import AGENTS

    e = sub.add_parser("evaluate", help="evaluate a shipped victim, with or without attack and defender")
    e.add_argument("--agent", default="late", choices=AGENTS)
    e.add_argument("--attack", default="none", choices=("none", "single", "two-step"))
    e.add_argument(
        "--burst", type=int_at_least(1), default=None, help="consecutive triggered steps (overrides the attack's)"
    )
    e.add_argument("--period", type=int_at_least(1), default=paper.ATTACK_PERIOD, help="steps between two bursts")
    e.add_argument("--trigger", default="paper", choices=sorted(TRIGGER_PRESETS), help="trigger preset")
    e.add_argument(
        "--trigger-dims",
        type=int_list(0, distinct=True),
        default=None,
        help="custom overwrite trigger: comma-separated dims, e.g. 0,1,2",
    )
    e.add_argument(
        "--trigger-value",
        type=number_in(-1e6, 1e6),
        default=None,
        help=f"value of the custom trigger (default: {paper.TRIGGER_VALUE:g})",
    )
    e.add_argument(
        "--trigger-mode",
        default=None,
        choices=TRIGGER_MODES,
        help="how the attacker edits the observation (default: the preset's; overwrite with --trigger-dims): "
        "overwrite / add the value on the dims, replay the true dims of --lag steps earlier, freeze them at "
        "their value before the burst, or hijack (write the defender's own prediction, plus the value on "
        "the dims as a nudge; needs --defender)",
    )
    e.add_argument(
        "--offset", type=int_at_least(0), default=default_of(AttackSchedule, "offset"), help="the first attacked step"
    )
    e.add_argument(
        "--repeats", type=int_at_least(1), default=None, help="how many bursts (default: until the episode ends)"
    )
    e.add_argument("--lag", type=int_at_least(1), default=None, help="--trigger-mode replay: steps back (default 20)")
    e.add_argument("--episodes", type=int_at_least(1), default=default_of(ReproduceConfig, "episodes"))
    e.add_argument("--seed", type=int_at_least(0), default=0)
    e.add_argument("--env-id", default="Hopper-v5")
    e.add_argument("--data-dir", type=path_arg, default=None)
    e.add_argument("--json", action="store_true")
    e.add_argument(
        "--defender",
        default="none",
        choices=["none", "single", "dual"],
        help="RTS defender between the attacked observation and the agent",
    )
    e.add_argument("--model-seed", type=int_at_least(0), default=0, help="which shipped defender seed")
    e.add_argument("--paper-threshold", action="store_true", help="the paper's fixed threshold (squared L2 > 110)")
    e.add_argument("--recipe", default="modern", choices=sorted(RECIPES), help="the defender's dynamics recipe")
    e.add_argument(
        "--operating-point",
        default="default",
        choices=["default", *(rate_rule(r) for r in default_of(DefenderConfig, "rates"))],
        help="the defender's threshold rule (default: the shipped default rule)",
    )
    e.add_argument(
        "--recovery",
        default=default_of(DefenderConfig, "recovery"),
        choices=RECOVERY_RULES,
        help="what a flagged observation leads to: the paper's rule (roll on from the prediction) or resync "
        "(also trust the observed stream again once it is self-consistent under the model)",
    )
    e.add_argument(
        "--resync-window",
        type=int_at_least(1),
        default=None,
        help=f"--recovery resync: self-consistent steps needed (default {default_of(DefenderConfig, 'resync_window')})",
    )


def _add_selection(sub: Any) -> None:
    sc = sub.add_parser("select-checkpoints", help="evaluate a run's checkpoints on the selection seeds")
    sc.add_argument("--run", type=path_arg, required=True)
    sc.add_argument("--episodes", type=int_at_least(2), default=SelectionRule.episodes)
    sv = sub.add_parser(
        "ship-victims", help="choose a run and its checkpoints by the stated rule; copy them to data/victims"
    )
    sv.add_argument(
        "--poisoned-runs",
        "--poisoned-run",
        dest="poisoned_runs",
        type=path_arg,
        nargs="+",
        required=True,
        help="poisoned runs to choose from (early and late come from one of them)",
    )
    sv.add_argument("--clean-run", type=path_arg, required=True)
    sv.add_argument("--other-runs", type=path_arg, nargs="*", default=[], help="runs whose curves ship too")
    sv.add_argument(
        "--episodes",
        type=int_at_least(2),
        default=SelectionRule.episodes,
        help="selection episodes per checkpoint (at least 2: a 95%% interval needs several)",
    )
    sv.add_argument("--overwrite", action="store_true")
    sd = sub.add_parser("seal-data", help="check every shipped file against its manifest, then write data/SHA256SUMS")
    sd.add_argument("--data-dir", type=path_arg, default=None, help="the data directory (default: the package's data/)")


def _add_defence(sub: Any) -> None:
    from rts_tutorial.victim.store import POISONED_AGENTS

    d = sub.add_parser("train-defenders", help="collect clean data and train single/dual defenders")
    d.add_argument("--agents", type=subset_of(POISONED_AGENTS), default=POISONED_AGENTS, help="comma-separated agents")
    add_config_args(
        d,
        DefenderConfig,
        ("recipes", "model_seeds", "n_transitions", "calibration_transitions", "noise_prob", "data_seed", "epochs"),
        flags={"model_seeds": "--seeds", "n_transitions": "--transitions"},
        types={
            "recipes": subset_of(tuple(RECIPES)),
            "model_seeds": int_list(0, distinct=True),
            "n_transitions": int_at_least(100),
            "calibration_transitions": int_at_least(100),
            "noise_prob": number_in(0, 1),
            "epochs": int_at_least(1),
        },
    )
    d.add_argument("--out", type=path_arg, default=None, help="data directory (default: the package's data/)")
    d.add_argument("--overwrite", action="store_true")
    r = sub.add_parser("reproduce", help="the paper's experiments with honest statistics")
    r.add_argument("--out", type=path_arg, default=Path("reproduce_out"))
    add_config_args(
        r,
        ReproduceConfig,
        ("seed", "episodes", "workers"),
        types={
            "episodes": int_at_least(1, maximum=100_000),
            "workers": int_at_least(1, maximum=64),
            "seed": int_at_least(0, maximum=2**28),
        },
    )
    r.add_argument(
        "--quick",
        action="store_true",
        help=f"{default_of(ReproduceConfig, 'quick_episodes')} episodes per condition (about 40 s); the report says so",
    )
    r.add_argument("--retrain", action="store_true", help="retrain the defenders instead of loading data/")
    r.add_argument("--overwrite", action="store_true")
    r.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 when a check FAILs (its 95%% CI excludes the target; INCONCLUSIVE does not fail; default: 0)",
    )
    r.add_argument(
        "--ship", action="store_true", help="copy summary.json and report.md into data/results/ (full runs only)"
    )
    ab = sub.add_parser("ablate", help="threshold and lambda sweeps (about 15 minutes on 2 cores)")
    ab.add_argument("--out", type=path_arg, default=Path("ablate_out"))
    ab.add_argument("--episodes", type=int_at_least(2), default=32, help="episodes per cell (default: 32)")
    ab.add_argument("--seed", type=int_at_least(0), default=0)
    ab.add_argument("--workers", type=int_at_least(1, maximum=64), default=2)
    ab.add_argument("--ship", action="store_true", help="also copy the results into data/ablation/ (hash-listed)")
    st = sub.add_parser(
        "stress", help="Breaking RTS: the lock-out, bursts, the stealth frontier, adaptive attackers (about 5 minutes)"
    )
    st.add_argument("--out", type=path_arg, default=Path("stress_out"))
    add_config_args(
        st,
        StressConfig,
        ("seed", "episodes", "headline_episodes", "workers"),
        types={
            "seed": int_at_least(0, maximum=2**28),
            "episodes": int_at_least(2),
            "headline_episodes": int_at_least(2),
            "workers": int_at_least(1, maximum=64),
        },
    )
    st.add_argument("--overwrite", action="store_true", help="replace a previous stress.json in --out")
    st.add_argument("--ship", action="store_true", help="also copy the results into data/stress/ (hash-listed)")
    bn = sub.add_parser("bench", help="steps per second of the env, the victim, the defender, and reproduce cells")
    bn.add_argument("--json", action="store_true")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command."""
    from rts_tutorial import cli

    p = argparse.ArgumentParser(
        prog="python -m rts_tutorial", description=cli.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="command", required=True)
    for add in (_add_train_victim, _add_evaluate, _add_selection, _add_defence):
        add(sub)
    return p


# ----------------------------------------------------------------------------- commands
