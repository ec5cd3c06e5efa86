"""The command-line interface: ``python -m rts_tutorial <command>``, one registry of commands.

Options that configure a stage are built from that stage's dataclass in :mod:`rts_tutorial.config`
(default and help text come from there). Every input is checked before long work starts; a bad
one exits with code 2 and a message naming the argument, the value and what was expected.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rts_tutorial import paper
from rts_tutorial.config import (
    DefenderConfig,
    PoisonConfig,
    ReproduceConfig,
    VictimConfig,
)
from rts_tutorial.errors import ArtifactError, RTSInputError, bad_value
from rts_tutorial.options import (
    check_writable_dir,
    config_from_args,
)

__all__ = ["main", "build_parser", "COMMANDS"]


from rts_tutorial.parsers import build_parser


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
    """The trigger ``evaluate`` was asked for: a ``--trigger`` preset, or one built from
    ``--trigger-mode`` / ``--trigger-dims`` / ``--trigger-value`` / ``--lag`` (bad combinations: exit 2)."""
    from rts_tutorial.attack import Trigger, get_trigger

    mode, dims, value = a.trigger_mode, a.trigger_dims, a.trigger_value
    if a.lag is not None and mode != "replay":
        raise bad_value("--lag", a.lag, "--trigger-mode replay (it is how far back the replayed observation is)")
    if value is not None and dims is None:
        raise bad_value("--trigger-value", value, "--trigger-dims as well (it sets a custom trigger's value)")
    if mode is None and dims is None:
        return get_trigger(a.trigger)
    if a.trigger != "paper":
        raise bad_value("--trigger", a.trigger, "no preset with --trigger-mode / --trigger-dims (a custom trigger)")
    mode = mode or "overwrite"
    if mode in ("replay", "freeze"):
        if value is not None:
            raise bad_value("--trigger-value", value, f"no value with --trigger-mode {mode} (it shows true values)")
        lag = 20 if a.lag is None else a.lag
        return Trigger(dims=tuple(dims or ()), mode=mode, lag=lag, name=mode)
    if mode == "hijack":
        return Trigger(dims=tuple(dims or ()), values=() if value is None else (value,), mode=mode, name=mode)
    if dims is None:
        raise bad_value("--trigger-mode", mode, "--trigger-dims as well (which dims to edit)")
    if value is None and mode == "add":
        raise bad_value("--trigger-value", None, "a value to add with --trigger-mode add")
    value = paper.TRIGGER_VALUE if value is None else value
    return Trigger(dims=dims, values=(value,), mode=mode, name="custom" if mode == "overwrite" else mode)


def _recovery_from_args(a: argparse.Namespace) -> Any:
    """The recovery rule ``--recovery`` / ``--resync-window`` name."""
    from rts_tutorial.defence.rts import Recovery

    if a.resync_window is not None and a.recovery != "resync":
        raise bad_value("--resync-window", a.resync_window, "--recovery resync (it is that rule's window)")
    return Recovery(a.recovery) if a.resync_window is None else Recovery(a.recovery, a.resync_window)


def _check_evaluate(a: argparse.Namespace) -> None:
    from rts_tutorial.attack import AttackSchedule
    from rts_tutorial.config import DefenderConfig, default_of

    if a.attack == "none":
        for name, value, default in (
            ("--burst", a.burst, None),
            ("--offset", a.offset, default_of(AttackSchedule, "offset")),
            ("--repeats", a.repeats, None),
            ("--trigger-mode", a.trigger_mode, None),
            ("--lag", a.lag, None),
        ):
            if value != default:
                raise bad_value(name, value, f"no {name} without an attack (--attack single or two-step)")
    if a.defender == "none":
        if a.trigger_mode == "hijack":
            raise bad_value("--trigger-mode", "hijack", "a defender to hijack (--defender single or dual)")
        for name, value, default in (
            ("--paper-threshold", a.paper_threshold, False),
            ("--model-seed", a.model_seed, 0),
            ("--recipe", a.recipe, "modern"),
            ("--operating-point", a.operating_point, "default"),
            ("--recovery", a.recovery, default_of(DefenderConfig, "recovery")),
            ("--resync-window", a.resync_window, None),
        ):
            if value != default:
                raise bad_value(name, value, "a defender as well (--defender single or dual)")
    if a.burst is not None and a.burst > a.period:
        raise bad_value("--burst", a.burst, f"at most --period={a.period} (consecutive triggered steps per period)")
    if a.data_dir is not None and not a.data_dir.is_dir():
        raise bad_value("--data-dir", str(a.data_dir), "an existing data directory")
    if a.paper_threshold and a.operating_point != "default":
        raise bad_value(
            "--operating-point", a.operating_point, "either --operating-point or --paper-threshold, not both"
        )
    if a.defender != "none" and a.agent == "clean":
        raise bad_value(
            "--defender", a.defender, "'none' for agent 'clean': defenders are shipped for early and late only"
        )
    if a.defender != "none":
        from rts_tutorial.defence.store import check_shipped

        check_shipped(a.agent, a.defender, a.model_seed, a.data_dir, a.recipe)


def cmd_evaluate(a: argparse.Namespace) -> int:
    """``evaluate``: episodes of a shipped victim, optionally attacked and defended."""
    from rts_tutorial.attack import AttackSchedule
    from rts_tutorial.environment import check_env_id
    from rts_tutorial.experiments.evaluate import evaluate

    _check_evaluate(a)
    trigger, recovery = _trigger_from_args(a), _recovery_from_args(a)
    schedule = AttackSchedule.named(a.attack, burst=a.burst, period=a.period)
    if schedule is not None:
        schedule = dataclasses.replace(schedule, offset=a.offset, repeats=a.repeats)
    check_env_id(a.env_id)
    threshold = "paper" if a.paper_threshold else None if a.operating_point == "default" else a.operating_point
    out = evaluate(
        a.agent,
        a.episodes,
        a.seed,
        trigger,
        schedule,
        a.defender,
        a.recipe,
        a.model_seed,
        threshold,
        a.data_dir,
        a.env_id,
        recovery,
    )
    out["attack"] = a.attack
    if a.json:
        print(json.dumps(out))
    else:
        print(
            f"{a.agent} / attack={a.attack} / defender={a.defender}: mean return {out['mean']:.1f} "
            f"(95% CI {out['ci95'][0]:.1f}..{out['ci95'][1]:.1f}, n={a.episodes}); triggered steps "
            f"{out['triggered_steps']}, flagged {out['flagged_steps']}, resynced {out['resynced_steps']}, "
            f"target distance {out['target_action_distance']}"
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
    from rts_tutorial.defence.store import defender_stem
    from rts_tutorial.defence.training import train_defenders

    cfg = config_from_args(DefenderConfig, a)
    if a.out is not None:
        check_writable_dir(a.out, "--out")
    if not a.overwrite:
        from rts_tutorial.config import OBJECTIVES

        stems = [
            defender_stem(ag, obj, s, a.out, r)
            for r in cfg.recipes
            for ag in a.agents
            for obj in OBJECTIVES
            for s in cfg.model_seeds
        ]
        existing = [p for p in (stem.with_suffix(".json") for stem in stems) if p.exists()]
        if existing:
            raise bad_value("--overwrite", False, f"--overwrite to replace {existing[0]} and {len(existing) - 1} more")
    train_defenders(a.agents, cfg, a.out, a.overwrite)
    return 0


def cmd_reproduce(a: argparse.Namespace) -> int:
    """``reproduce``: the paper's experiments; prints the checked claims."""
    from rts_tutorial.experiments.reproduce import check_out_dir, reproduce

    check_writable_dir(a.out, "--out")
    check_out_dir(a.out, a.overwrite)
    if a.quick and a.ship:
        raise bad_value("--ship", True, "a full run (without --quick): quick results are never shipped")
    cfg = config_from_args(ReproduceConfig, a)
    s = reproduce(a.out, cfg, quick=a.quick, retrain=a.retrain, overwrite=a.overwrite)
    print(f"wrote {a.out}/summary.json and {a.out}/report.md in {s['config']['wall_s']} s")
    for k, c in s["checks"].items():
        more = f" (about {c['n_to_decide']} samples would decide it)" if c["n_to_decide"] else ""
        print(f"  {c['verdict']:<12}  {k}{more}")
    if a.ship:
        from rts_tutorial.experiments.results import ship_results

        print(f"shipped: {ship_results(a.out, 'python -m rts_tutorial ' + ' '.join(sys.argv[1:]))}")
    from rts_tutorial.experiments.claims import failed

    return 1 if a.strict and failed(s["checks"]) else 0


def cmd_seal_data(a: argparse.Namespace) -> int:
    """``seal-data``: verify the data directory's files and write its hash list."""
    from rts_tutorial.artifacts import seal_data

    if a.data_dir is not None and not Path(a.data_dir).is_dir():
        raise bad_value("--data-dir", str(a.data_dir), "an existing data directory")
    path = seal_data(a.data_dir)
    print(f"wrote {path} ({len(path.read_text().splitlines())} files)")
    return 0


def cmd_ablate(a: argparse.Namespace) -> int:
    """``ablate``: the threshold and lambda sweeps."""
    from rts_tutorial.experiments.ablate import ablate

    check_writable_dir(a.out, "--out")
    r = ablate(a.out, a.episodes, a.seed, a.workers, a.ship)
    print(
        f"wrote {a.out}/ablation.json ({len(r['thresholds'])} threshold rows, {len(r['lambda'])} lambda rows) "
        f"in {r['config']['wall_s']} s"
    )
    return 0


def cmd_stress(a: argparse.Namespace) -> int:
    """``stress``: attacks beyond the paper and the resync recovery rule (notebook 06)."""
    from rts_tutorial.config import StressConfig
    from rts_tutorial.experiments.stress import stress

    check_writable_dir(a.out, "--out")
    if (Path(a.out) / "stress.json").exists() and not a.overwrite:
        raise bad_value("--out", str(a.out), "a directory without a previous stress.json (or pass --overwrite)")
    cfg = config_from_args(StressConfig, a)
    if a.ship and dataclasses.replace(cfg, workers=StressConfig().workers) != StressConfig(seed=cfg.seed):
        raise bad_value("--ship", True, "a run with the default --episodes and --headline-episodes")
    r = stress(a.out, cfg, ship=a.ship)
    by = {v: [c["id"] for c in r["checks"] if c["verdict"] == v] for v in ("PASS", "FAIL", "INCONCLUSIVE")}
    print(
        f"wrote {a.out}/stress.json ({len(r['rows'])} rows) and stress.md in {r['config']['wall_s']} s; "
        f"{len(by['PASS'])} of {len(r['checks'])} checks PASS"
        + "".join(f"; {v}: {', '.join(ids)}" for v, ids in by.items() if v != "PASS" and ids)
    )
    return 0


def cmd_bench(a: argparse.Namespace) -> int:
    """``bench``: throughput of each piece on this machine."""
    from rts_tutorial.experiments.bench import bench

    r = bench()
    print(json.dumps(r) if a.json else "\n".join(f"{k}: {v:.3g}" for k, v in r.items()))
    return 0


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "train-victim": cmd_train_victim,
    "evaluate": cmd_evaluate,
    "select-checkpoints": cmd_select_checkpoints,
    "ship-victims": cmd_ship_victims,
    "seal-data": cmd_seal_data,
    "ablate": cmd_ablate,
    "stress": cmd_stress,
    "bench": cmd_bench,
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
    except OSError as e:  # a path the system refuses (too long, no permission, no space): say which, no traceback
        print(f"error: {e.strerror or e}: {e.filename!r}" if e.filename else f"error: {e}", file=sys.stderr)
        return 2
