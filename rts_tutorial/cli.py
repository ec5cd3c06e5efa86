"""The command-line interface. Every sub-command validates its input; errors exit with code 2."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from rts_tutorial.errors import ArtifactError, RTSInputError, bad_value
from rts_tutorial.victims import SELECTION_EPISODES

__all__ = ["main", "build_parser"]


def _add_trigger_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trigger", default="paper", help="trigger preset: paper or in_range")
    p.add_argument("--trigger-dims", default=None, help="custom trigger: comma-separated dims, e.g. 0,1,2")
    p.add_argument("--trigger-value", type=float, default=70.0, help="custom trigger value (overwrite)")


def trigger_from_args(a: argparse.Namespace):
    """The preset named by ``--trigger``, or a custom overwrite trigger from ``--trigger-dims``."""
    from rts_tutorial.triggers import Trigger, get_trigger

    if a.trigger_dims is None:
        return get_trigger(a.trigger)
    try:
        dims = tuple(int(x) for x in a.trigger_dims.split(","))
    except ValueError:
        raise bad_value("--trigger-dims", a.trigger_dims, "comma-separated integers, e.g. 0,1,2")
    return Trigger(dims=dims, values=(a.trigger_value,), mode="overwrite", name="custom")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m rts_tutorial", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train-victim", help="train a (poisoned or clean) DDPG victim, resumably")
    t.add_argument("--out", type=Path, required=True, help="run directory (resumes if it holds a run)")
    t.add_argument("--env-id", default="Hopper-v5")
    t.add_argument("--steps", type=int, default=800_000)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--clean", action="store_true", help="train the clean control (no poisoning)")
    t.add_argument("--trigger", default="paper", help="trigger preset used for poisoning: paper or in_range")
    t.add_argument("--net-arch", default="256,256")
    t.add_argument("--batch-size", type=int, default=256)
    t.add_argument("--learning-starts", type=int, default=10_000)
    t.add_argument("--poison-start", type=int, default=25_000)
    t.add_argument("--poison-every", type=int, default=1_000)
    t.add_argument("--poison-per-injection", type=int, default=100)
    t.add_argument("--poison-total", type=int, default=1_000)
    t.add_argument("--poison-maintain-every", type=int, default=10_000)
    t.add_argument("--poison-maintain-per-injection", type=int, default=10)
    t.add_argument("--no-contrast", action="store_true")
    t.add_argument("--checkpoint-every", type=int, default=25_000)
    t.add_argument("--curve-every", type=int, default=5_000)
    t.add_argument("--curve-episodes", type=int, default=3)
    t.add_argument("--resume-every", type=int, default=50_000)
    t.add_argument("--wall-limit-min", type=float, default=None, help="stop (resumably) after this many minutes")

    e = sub.add_parser("evaluate", help="evaluate a shipped victim, with or without attack")
    e.add_argument("--agent", default="late", help="early, late or clean")
    e.add_argument("--attack", default="none", help="none, single or two-step")
    e.add_argument("--burst", type=int, default=None)
    e.add_argument("--period", type=int, default=20)
    _add_trigger_args(e)
    e.add_argument("--episodes", type=int, default=50)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--env-id", default="Hopper-v5")
    e.add_argument("--data-dir", type=Path, default=None)
    e.add_argument("--json", action="store_true")
    e.add_argument("--defender", default="none", choices=["none", "single", "dual"],
                   help="RTS defender between the attacked observation and the agent")
    e.add_argument("--model-seed", type=int, default=0, help="which shipped defender seed")
    e.add_argument("--paper-threshold", action="store_true", help="the paper's fixed threshold (squared L2 > 110)")
    sc = sub.add_parser("select-checkpoints", help="evaluate a run's checkpoints on the selection seeds")
    sc.add_argument("--run", type=Path, required=True)
    sc.add_argument("--episodes", type=int, default=SELECTION_EPISODES)
    sv = sub.add_parser("ship-victims", help="choose a run and its checkpoints by the stated rule; copy them to data/victims")
    sv.add_argument("--poisoned-runs", "--poisoned-run", dest="poisoned_runs", type=Path, nargs="+", required=True,
                    help="poisoned runs to choose from (early and late come from one of them)")
    sv.add_argument("--clean-run", type=Path, required=True)
    sv.add_argument("--other-runs", type=Path, nargs="*", default=[], help="runs whose curves ship too")
    sv.add_argument("--episodes", type=int, default=SELECTION_EPISODES)
    sv.add_argument("--overwrite", action="store_true")
    _add_extra_commands(sub)
    return p


def _add_extra_commands(sub) -> None:
    """Hook for commands added by later modules (defender, reproduce)."""
    try:
        from rts_tutorial import experiments
    except ImportError:
        return
    experiments.add_commands(sub)


def cmd_train_victim(a: argparse.Namespace) -> int:
    from rts_tutorial.environment import check_env_id
    from rts_tutorial.poisoning import PoisonConfig
    from rts_tutorial.triggers import get_trigger
    from rts_tutorial.victim import VictimConfig, train_victim

    check_env_id(a.env_id)
    get_trigger(a.trigger)
    try:
        arch = tuple(int(x) for x in a.net_arch.split(","))
    except ValueError:
        raise bad_value("--net-arch", a.net_arch, "comma-separated integers, e.g. 256,256")
    poison = PoisonConfig(start=a.poison_start, every=a.poison_every, per_injection=a.poison_per_injection,
                          total=a.poison_total, maintain_every=a.poison_maintain_every,
                          maintain_per_injection=a.poison_maintain_per_injection, contrast=not a.no_contrast)
    cfg = VictimConfig(env_id=a.env_id, total_steps=a.steps, seed=a.seed, net_arch=arch, batch_size=a.batch_size,
                       learning_starts=a.learning_starts, poisoned=not a.clean, trigger=a.trigger, poison=poison,
                       checkpoint_every=a.checkpoint_every, curve_every=a.curve_every,
                       curve_episodes=a.curve_episodes, resume_every=a.resume_every)
    summary = train_victim(cfg, a.out, wall_limit_s=None if a.wall_limit_min is None else 60 * a.wall_limit_min)
    print(json.dumps(summary))
    return 0


def cmd_evaluate(a: argparse.Namespace) -> int:
    from rts_tutorial.environment import check_env_id
    from rts_tutorial.evaluation import run_episodes, summarize_returns
    from rts_tutorial.triggers import AttackSchedule, get_trigger
    from rts_tutorial.victims import load_victim

    check_env_id(a.env_id)
    if a.episodes <= 0:
        raise bad_value("--episodes", a.episodes, "an integer > 0")
    trigger = trigger_from_args(a)
    schedule = AttackSchedule.named(a.attack, burst=a.burst, period=a.period)
    from rts_tutorial.environment import make_env
    env = make_env(a.env_id)
    trigger.check_obs_dim(int(env.observation_space.shape[0]))
    env.close()
    policy, manifest = load_victim(a.agent, a.data_dir)
    if policy.obs_dim != int(env.observation_space.shape[0]):
        raise bad_value("--env-id", a.env_id, f"the task agent {a.agent!r} was trained on (observation size {policy.obs_dim})")
    target = manifest.get("target_action", [-1.0] * policy.act_dim)
    wrap, defender_name = _defender_wrap(a, policy)
    results = run_episodes(policy, a.episodes, a.seed, env_id=a.env_id, trigger=trigger, schedule=schedule,
                           wrap=wrap, target_action=target)
    rets = [r.ret for r in results]
    dists = [d for r in results for d in r.target_distances]
    out = {"agent": a.agent, "attack": a.attack, "burst": None if schedule is None else schedule.burst,
           "period": a.period, "trigger": trigger.name, "defender": defender_name, "episodes": a.episodes,
           "seed": a.seed, "returns": rets}
    out.update({k: v for k, v in summarize_returns(rets, seed=a.seed).items() if k in ("mean", "ci95", "std")})
    out["triggered_steps"] = int(sum(r.triggered for r in results))
    out["flagged_steps"] = int(sum(r.flagged for r in results))
    out["target_action_distance"] = float(np.mean(dists)) if dists else None
    if a.json:
        print(json.dumps(out))
    else:
        print(f"{a.agent} / attack={a.attack} / defender={defender_name}: mean return {out['mean']:.1f} "
              f"(95% CI {out['ci95'][0]:.1f}..{out['ci95'][1]:.1f}, n={a.episodes}); triggered steps "
              f"{out['triggered_steps']}, flagged {out['flagged_steps']}, target distance {out['target_action_distance']}")
    return 0


def _defender_wrap(a: argparse.Namespace, policy):
    """The defender wrapper for ``evaluate --defender`` (filled in by the defender module)."""
    name = getattr(a, "defender", "none")
    if name == "none":
        return None, "none"
    from rts_tutorial.experiments import defender_wrap_for
    return defender_wrap_for(a, policy), name


def cmd_select_checkpoints(a: argparse.Namespace) -> int:
    from rts_tutorial.victims import evaluate_checkpoints

    if not (a.run / "checkpoints").is_dir():
        raise bad_value("--run", str(a.run), "a train-victim run directory with checkpoints/")
    for row in evaluate_checkpoints(a.run, a.episodes):
        print(json.dumps(row))
    return 0


def cmd_ship_victims(a: argparse.Namespace) -> int:
    import datetime
    import shutil

    from rts_tutorial.artifacts import DATA_DIR, package_versions, sha256_file, write_json_new
    from rts_tutorial.victims import choose_victims, evaluate_checkpoints, ship_victim

    command = "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else "ship-victims"
    for arg, runs in (("--poisoned-runs", a.poisoned_runs), ("--clean-run", [a.clean_run]), ("--other-runs", a.other_runs)):
        for run in runs:
            if not (run / "checkpoints").is_dir():
                raise bad_value(arg, str(run), "a train-victim run directory with checkpoints/")
    if a.episodes < 2:
        raise bad_value("--episodes", a.episodes, "at least 2 (a 95% interval needs several episodes)")
    runs = {run.name: run for run in [*a.poisoned_runs, a.clean_run]}
    if len(runs) != len(a.poisoned_runs) + 1:
        raise bad_value("--poisoned-runs", [str(r) for r in a.poisoned_runs], "runs with distinct directory names, none the clean run")
    tables = {name: evaluate_checkpoints(run, a.episodes) for name, run in runs.items()}
    chosen = choose_victims(tables, [r.name for r in a.poisoned_runs], a.clean_run.name)
    for name, c in chosen.items():
        sel = dict(c["row"], criterion=c["criterion"], candidate_runs=[r.name for r in a.poisoned_runs])
        ship_victim(runs[c["run"]], c["step"], name, sel, command, overwrite=a.overwrite)
        r = c["row"]
        print(f"shipped {name}: {c['run']} step {c['step']} (selection clean mean {r['clean_mean']:.0f} "
              f"[{r['clean_ci_lo']:.0f}, {r['clean_ci_hi']:.0f}], {c['criterion']})")
    curves = DATA_DIR / "curves"
    curves.mkdir(parents=True, exist_ok=True)
    files = {}
    for run in dict.fromkeys([*a.poisoned_runs, a.clean_run, *a.other_runs]):
        for src, suffix in ((run / "curve.csv", "curve"), (run / "selection.csv", "selection")):
            if src.exists():
                dst = curves / f"{run.name}_{suffix}.csv"
                if dst.exists() and not a.overwrite:
                    raise bad_value("--overwrite", False, f"--overwrite to replace {dst}")
                shutil.copyfile(src, dst)
                cfg = json.loads((run / "config.json").read_text())
                files[dst.name] = {"sha256": sha256_file(dst), "run": run.name, "training_command": cfg["command"],
                                   "seed": cfg["config"]["seed"], "poisoned": cfg["config"]["poisoned"]}
    write_json_new(curves / "manifest.json", {"command": command, "files": files, "versions": package_versions(),
                                              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")},
                   overwrite=a.overwrite)
    return 0


COMMANDS = {"train-victim": cmd_train_victim, "evaluate": cmd_evaluate,
            "select-checkpoints": cmd_select_checkpoints, "ship-victims": cmd_ship_victims}


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        a = parser.parse_args(argv)
    except SystemExit as e:  # argparse already printed its message; usage errors are exit 2
        return int(e.code) if e.code is not None else 0
    handler = COMMANDS.get(a.command)
    if handler is None:
        from rts_tutorial import experiments
        handler = experiments.COMMANDS[a.command]
    try:
        return handler(a)
    except (RTSInputError, ArtifactError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
