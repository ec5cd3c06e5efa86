"""The command-line interface: ``python -m rts_tutorial <command>``, one registry of commands.

Options that configure a stage are built from that stage's dataclass in :mod:`rts_tutorial.config`
(default and help text come from there). Every input is checked before long work starts; a bad
one exits with code 2 and a message naming the argument, the value and what was expected.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial import paper
from rts_tutorial.config import DefenderConfig, PoisonConfig, ReproduceConfig, SelectionRule, VictimConfig, default_of
from rts_tutorial.errors import ArtifactError, RTSInputError, bad_value
from rts_tutorial.options import (
    POSITIVE,
    add_config_args,
    check_writable_dir,
    config_from_args,
    int_at_least,
    int_list,
    number_in,
    subset_of,
)

__all__ = ["main", "build_parser", "COMMANDS"]


# ----------------------------------------------------------------------------- parsers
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
    t.add_argument("--out", type=Path, required=True, help="run directory (resumes if it holds a run)")
    add_config_args(
        t,
        VictimConfig,
        _VICTIM_FIELDS,
        flags={"total_steps": "--steps", "poisoned": "--clean"},
        types={
            "net_arch": int_list(1),
            "batch_size": int_at_least(1),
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
    from rts_tutorial.attack import TRIGGER_PRESETS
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
    e.add_argument("--episodes", type=int_at_least(1), default=default_of(ReproduceConfig, "episodes"))
    e.add_argument("--seed", type=int_at_least(0), default=0)
    e.add_argument("--env-id", default="Hopper-v5")
    e.add_argument("--data-dir", type=Path, default=None)
    e.add_argument("--json", action="store_true")
    e.add_argument(
        "--defender",
        default="none",
        choices=["none", "single", "dual"],
        help="RTS defender between the attacked observation and the agent",
    )
    e.add_argument("--model-seed", type=int_at_least(0), default=0, help="which shipped defender seed")
    e.add_argument("--paper-threshold", action="store_true", help="the paper's fixed threshold (squared L2 > 110)")


def _add_selection(sub: Any) -> None:
    sc = sub.add_parser("select-checkpoints", help="evaluate a run's checkpoints on the selection seeds")
    sc.add_argument("--run", type=Path, required=True)
    sc.add_argument("--episodes", type=int_at_least(2), default=SelectionRule.episodes)
    sv = sub.add_parser(
        "ship-victims", help="choose a run and its checkpoints by the stated rule; copy them to data/victims"
    )
    sv.add_argument(
        "--poisoned-runs",
        "--poisoned-run",
        dest="poisoned_runs",
        type=Path,
        nargs="+",
        required=True,
        help="poisoned runs to choose from (early and late come from one of them)",
    )
    sv.add_argument("--clean-run", type=Path, required=True)
    sv.add_argument("--other-runs", type=Path, nargs="*", default=[], help="runs whose curves ship too")
    sv.add_argument(
        "--episodes",
        type=int_at_least(2),
        default=SelectionRule.episodes,
        help="selection episodes per checkpoint (at least 2: a 95%% interval needs several)",
    )
    sv.add_argument("--overwrite", action="store_true")
    sd = sub.add_parser("seal-data", help="check every shipped file against its manifest, then write data/SHA256SUMS")
    sd.add_argument("--data-dir", type=Path, default=None, help="the data directory (default: the package's data/)")


def _add_defence(sub: Any) -> None:
    from rts_tutorial.victim.store import POISONED_AGENTS

    d = sub.add_parser("train-defenders", help="collect clean data and train single/dual defenders")
    d.add_argument("--agents", type=subset_of(POISONED_AGENTS), default=POISONED_AGENTS, help="comma-separated agents")
    add_config_args(
        d,
        DefenderConfig,
        ("model_seeds", "n_transitions", "noise_prob", "target_fpr", "data_seed", "epochs"),
        flags={"model_seeds": "--seeds", "n_transitions": "--transitions", "target_fpr": "--fpr"},
        types={
            "model_seeds": int_list(0, distinct=True),
            "n_transitions": int_at_least(100),
            "noise_prob": number_in(0, 1),
            "target_fpr": number_in(0, 1, True, True),
            "epochs": int_at_least(1),
        },
    )
    d.add_argument("--out", type=Path, default=None, help="data directory (default: the package's data/)")
    d.add_argument("--overwrite", action="store_true")
    r = sub.add_parser("reproduce", help="the paper's experiments with honest statistics")
    r.add_argument("--out", type=Path, default=Path("reproduce_out"))
    add_config_args(
        r,
        ReproduceConfig,
        ("seed", "episodes", "workers"),
        types={"episodes": int_at_least(1), "workers": int_at_least(1)},
    )
    r.add_argument(
        "--quick",
        action="store_true",
        help=f"{default_of(ReproduceConfig, 'quick_episodes')} episodes a cell (about 30 s); the report says so",
    )
    r.add_argument("--retrain", action="store_true", help="retrain the defenders instead of loading data/")
    r.add_argument("--overwrite", action="store_true")
    r.add_argument("--strict", action="store_true", help="exit 1 when any checked claim fails (default: exit 0)")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command."""
    p = argparse.ArgumentParser(
        prog="python -m rts_tutorial", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="command", required=True)
    for add in (_add_train_victim, _add_evaluate, _add_selection, _add_defence):
        add(sub)
    return p


# ----------------------------------------------------------------------------- commands
def cmd_train_victim(a: argparse.Namespace) -> int:
    """``train-victim``: train or resume a victim run."""
    from rts_tutorial.environment import check_env_id
    from rts_tutorial.victim.training import train_victim

    check_env_id(a.env_id)
    check_writable_dir(a.out, "--out")
    cfg = config_from_args(VictimConfig, a, poison=config_from_args(PoisonConfig, a, prefix="poison_"))
    summary = train_victim(cfg, a.out, wall_limit_s=None if a.wall_limit_min is None else 60 * a.wall_limit_min)
    print(json.dumps(summary))
    return 0


def _trigger_from_args(a: argparse.Namespace) -> Any:
    """The preset named by ``--trigger``, or a custom overwrite trigger from ``--trigger-dims``."""
    from rts_tutorial.attack import Trigger, get_trigger

    if a.trigger_dims is None:
        if a.trigger_value is not None:
            raise bad_value(
                "--trigger-value", a.trigger_value, "--trigger-dims as well (it sets a custom trigger's value)"
            )
        return get_trigger(a.trigger)
    value = paper.TRIGGER_VALUE if a.trigger_value is None else a.trigger_value
    return Trigger(dims=a.trigger_dims, values=(value,), mode="overwrite", name="custom")


def _check_evaluate(a: argparse.Namespace) -> None:
    if a.attack == "none" and a.burst is not None:
        raise bad_value("--burst", a.burst, "no --burst without an attack (--attack single or two-step)")
    if a.defender == "none" and (a.paper_threshold or a.model_seed != 0):
        name, value = ("--paper-threshold", True) if a.paper_threshold else ("--model-seed", a.model_seed)
        raise bad_value(name, value, "a defender as well (--defender single or dual)")
    if a.defender != "none" and a.agent == "clean":
        raise bad_value(
            "--defender", a.defender, "'none' for agent 'clean': defenders are shipped for early and late only"
        )


def cmd_evaluate(a: argparse.Namespace) -> int:
    """``evaluate``: episodes of a shipped victim, optionally attacked and defended."""
    from rts_tutorial.attack import AttackSchedule
    from rts_tutorial.defence.store import defender_wrapper, load_defender
    from rts_tutorial.environment import check_env_id, make_env
    from rts_tutorial.episodes import run_episodes
    from rts_tutorial.stats import summarize_returns
    from rts_tutorial.victim.store import load_victim

    check_env_id(a.env_id)
    _check_evaluate(a)
    trigger = _trigger_from_args(a)
    schedule = AttackSchedule.named(a.attack, burst=a.burst, period=a.period)
    env = make_env(a.env_id)
    obs_dim = int(env.observation_space.shape[0])
    env.close()
    trigger.check_obs_dim(obs_dim)
    policy, manifest = load_victim(a.agent, a.data_dir)
    if policy.obs_dim != obs_dim:
        raise bad_value(
            "--env-id", a.env_id, f"the task agent {a.agent!r} was trained on (observation size {policy.obs_dim})"
        )
    wrap = None
    if a.defender != "none":
        bundle = load_defender(a.agent, a.defender, a.model_seed, a.data_dir)
        wrap = defender_wrapper(bundle, "paper" if a.paper_threshold else None)
    results = run_episodes(
        policy,
        a.episodes,
        a.seed,
        env_id=a.env_id,
        trigger=trigger,
        schedule=schedule,
        wrap=wrap,
        target_action=manifest["target_action"],
    )
    rets = [r.ret for r in results]
    dists = [d for r in results for d in r.target_distances]
    out = {
        "agent": a.agent,
        "attack": a.attack,
        "burst": None if schedule is None else schedule.burst,
        "period": a.period,
        "trigger": trigger.name,
        "defender": a.defender,
        "episodes": a.episodes,
        "seed": a.seed,
        "returns": rets,
    }
    out.update({k: v for k, v in summarize_returns(rets, seed=a.seed).items() if k in ("mean", "ci95", "std")})
    out["triggered_steps"] = int(sum(r.triggered for r in results))
    out["flagged_steps"] = int(sum(r.flagged for r in results))
    out["target_action_distance"] = float(np.mean(dists)) if dists else None
    if a.json:
        print(json.dumps(out))
    else:
        print(
            f"{a.agent} / attack={a.attack} / defender={a.defender}: mean return {out['mean']:.1f} "
            f"(95% CI {out['ci95'][0]:.1f}..{out['ci95'][1]:.1f}, n={a.episodes}); triggered steps "
            f"{out['triggered_steps']}, flagged {out['flagged_steps']}, target distance {out['target_action_distance']}"
        )
    return 0


def _check_run(arg: str, run: Path) -> None:
    if not (Path(run) / "checkpoints").is_dir():
        raise bad_value(arg, str(run), "a train-victim run directory with checkpoints/")


def cmd_select_checkpoints(a: argparse.Namespace) -> int:
    """``select-checkpoints``: evaluate a run's checkpoints on the selection seeds."""
    from rts_tutorial.victim.selection import evaluate_checkpoints

    _check_run("--run", a.run)
    for row in evaluate_checkpoints(a.run, a.episodes):
        print(json.dumps(row))
    return 0


def cmd_ship_victims(a: argparse.Namespace) -> int:
    """``ship-victims``: choose the victims by the rule and ship them with their curves."""
    from rts_tutorial.victim.selection import select_and_ship

    for arg, runs in (
        ("--poisoned-runs", a.poisoned_runs),
        ("--clean-run", [a.clean_run]),
        ("--other-runs", a.other_runs),
    ):
        for run in runs:
            _check_run(arg, run)
    if len({run.name for run in [*a.poisoned_runs, a.clean_run]}) != len(a.poisoned_runs) + 1:
        raise bad_value(
            "--poisoned-runs",
            [str(r) for r in a.poisoned_runs],
            "runs with distinct directory names, none the clean run",
        )
    command = "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else "ship-victims"
    select_and_ship(a.poisoned_runs, a.clean_run, a.other_runs, a.episodes, command, overwrite=a.overwrite)
    return 0


def cmd_train_defenders(a: argparse.Namespace) -> int:
    """``train-defenders``: collect clean data per agent, train and ship single / dual defenders."""
    from rts_tutorial.defence.store import defender_stem, train_defenders

    cfg = config_from_args(DefenderConfig, a)
    if a.out is not None:
        check_writable_dir(a.out, "--out")
    if not a.overwrite:
        existing = [
            defender_stem(ag, "dual", s, a.out).with_suffix(".json") for ag in a.agents for s in cfg.model_seeds
        ]
        existing += [
            defender_stem(ag, "single", s, a.out).with_suffix(".json") for ag in a.agents for s in cfg.model_seeds
        ]
        if any(p.exists() for p in existing):
            raise bad_value(
                "--overwrite", False, f"--overwrite to replace {next(p for p in existing if p.exists())} and the others"
            )
    train_defenders(a.agents, cfg, a.out, a.overwrite)
    return 0


def cmd_reproduce(a: argparse.Namespace) -> int:
    """``reproduce``: the paper's experiments; prints the checked claims."""
    from rts_tutorial.experiments.reproduce import check_out_dir, reproduce

    check_writable_dir(a.out, "--out")
    check_out_dir(a.out, a.overwrite)
    cfg = config_from_args(ReproduceConfig, a)
    s = reproduce(a.out, cfg, quick=a.quick, retrain=a.retrain, overwrite=a.overwrite)
    print(f"wrote {a.out}/summary.json and {a.out}/report.md in {s['config']['wall_s']} s")
    for k, v in s["checks"].items():
        print(f"  {'PASS' if v else 'FAIL'}  {k}")
    return 1 if a.strict and not all(s["checks"].values()) else 0


def cmd_seal_data(a: argparse.Namespace) -> int:
    """``seal-data``: verify the data directory's files and write its hash list."""
    from rts_tutorial.artifacts import seal_data

    if a.data_dir is not None and not Path(a.data_dir).is_dir():
        raise bad_value("--data-dir", str(a.data_dir), "an existing data directory")
    path = seal_data(a.data_dir)
    print(f"wrote {path} ({len(path.read_text().splitlines())} files)")
    return 0


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "train-victim": cmd_train_victim,
    "evaluate": cmd_evaluate,
    "select-checkpoints": cmd_select_checkpoints,
    "ship-victims": cmd_ship_victims,
    "seal-data": cmd_seal_data,
    "train-defenders": cmd_train_defenders,
    "reproduce": cmd_reproduce,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns its exit code (2 for bad input or a bad artifact).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    """
    parser = build_parser()
    try:
        a = parser.parse_args(argv)
    except SystemExit as e:  # argparse already printed its message; usage errors are exit 2
        return int(e.code) if e.code is not None else 0
    try:
        return COMMANDS[a.command](a)
    except (RTSInputError, ArtifactError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
