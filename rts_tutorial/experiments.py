"""The paper's experiments, reproduced with honest statistics: ``python -m rts_tutorial reproduce``.

For each poisoned victim (``early``, ``late``) and each attack (single-step, two-step, every 20
steps) the return under four conditions (clean, attacked, single-objective RTS, dual-objective
RTS), the clean return with the dual defender on (false-alarm cost), detection rates, the model
error table, and the clean control under the same attacks. Every return cell has >= 50 episodes
(paired: every condition uses the same episode seeds), a plain mean, a bootstrap 95% CI and the
retention ``mean / clean mean``; defended cells pool 3 dynamics-model seeds (episodes split
evenly among them) and report the per-seed means as the spread.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.artifacts import package_versions, write_json_new
from rts_tutorial.errors import bad_value
from rts_tutorial.evaluation import auroc, run_episodes, summarize_returns
from rts_tutorial.paper import PAPER_RETURNS
from rts_tutorial.triggers import AttackSchedule, get_trigger

__all__ = ["add_commands", "COMMANDS", "reproduce", "train_defenders", "defender_wrap_for"]

POISONED = ("early", "late")
ATTACKS = ("single", "two-step")
CONDITIONS = ("attacked", "single_objective", "dual_objective")
MODEL_SEEDS = (0, 1, 2)


# ----------------------------------------------------------------------------- defenders
def train_defenders(agents: tuple[str, ...] = POISONED, seeds: tuple[int, ...] = MODEL_SEEDS,
                    n_transitions: int = 50_000, noise_prob: float = 0.01, fpr: float = 0.005,
                    data_seed: int = 0, epochs: int = 20, out_dir: Path | None = None,
                    overwrite: bool = False, progress: bool = True) -> list[Path]:
    """Collect clean data for each victim, train single and dual models per seed, ship them."""
    import torch
    from rts_tutorial.defenders import build_defender, save_defender
    from rts_tutorial.dynamics import DynamicsConfig, collect_transitions
    from rts_tutorial.victims import load_victim

    torch.set_num_threads(1)
    written = []
    for agent in agents:
        policy, _ = load_victim(agent)
        data = collect_transitions(policy, n_transitions, noise_prob=noise_prob, seed=data_seed, progress=progress)
        train, held = data.split_by_episode(0.2, seed=data_seed)
        for seed in seeds:
            for objective in ("single", "dual"):
                cfg = DynamicsConfig(objective=objective, seed=seed, epochs=epochs)
                model, fields = build_defender(policy, train, held, cfg, fpr=fpr, progress=progress)
                extra = {"data": {"n_transitions": n_transitions, "noise_prob": noise_prob, "noise_std": 0.1,
                                  "data_seed": data_seed, "split": "by episode, 20% held out",
                                  "episodes": int(np.unique(data.episode).size)},
                         "command": (f"python -m rts_tutorial train-defenders --agents {','.join(agents)} "
                                     f"--seeds {','.join(map(str, seeds))} --transitions {n_transitions} "
                                     f"--noise-prob {noise_prob} --fpr {fpr} --data-seed {data_seed} --epochs {epochs}")}
                written.append(save_defender(model, fields, agent, objective, seed, extra, out_dir, overwrite))
                e = fields["model_error_heldout"]
                print(f"{agent} {objective} s{seed}: state L2 {e['state_l2']:.3f} action L2 {e['action_l2']:.3f} "
                      f"threshold {fields['threshold']:.3f} ({fields['train_wall_s']}s)", flush=True)
    return written


def defender_wrap_for(a: argparse.Namespace, policy) -> Any:
    """The ``evaluate --defender`` wrapper: the shipped defender of ``a.agent``, model seed ``a.model_seed``."""
    from rts_tutorial.defenders import defender_wrapper, load_defender

    if a.agent not in POISONED:
        raise bad_value("--defender", a.defender, f"'none' for agent {a.agent!r}: defenders are shipped for {list(POISONED)} only")
    bundle = load_defender(a.agent, a.defender, getattr(a, "model_seed", 0), a.data_dir)
    threshold = "paper" if getattr(a, "paper_threshold", False) else None
    return defender_wrapper(bundle, threshold)


# ----------------------------------------------------------------------------- cells
@dataclass(frozen=True)
class Cell:
    """One batch of episodes: an agent, an attack (or none), a defender (or none), episode range."""

    agent: str
    attack: str           # "none", "single", "two-step"
    defender: str         # "none", "single", "dual"
    model_seed: int
    first: int
    n: int
    seed: int
    victim_dir: str | None
    defender_dir: str | None
    threshold: str | None = None  # None: calibrated; "paper": 110
    trigger: tuple | None = None  # (dims, values, mode, name); None: the paper's trigger
    burst: int | None = None      # overrides the attack's burst length


def run_cell(cell: Cell) -> dict[str, Any]:
    """Run one cell's episodes; returns per-episode numbers (picklable, for worker processes)."""
    import torch
    from rts_tutorial.defenders import defender_wrapper, load_defender
    from rts_tutorial.victims import load_victim

    torch.set_num_threads(1)
    policy, manifest = load_victim(cell.agent, Path(cell.victim_dir) if cell.victim_dir else None)
    from rts_tutorial.triggers import Trigger
    trigger = get_trigger("paper") if cell.trigger is None else Trigger(*cell.trigger)
    schedule = AttackSchedule.named(cell.attack, burst=cell.burst)
    wrap = None
    if cell.defender != "none":
        dagent = cell.agent if cell.agent in POISONED else "late"
        bundle = load_defender(dagent, cell.defender, cell.model_seed, Path(cell.defender_dir) if cell.defender_dir else None)
        wrap = defender_wrapper(bundle, cell.threshold)
    results = run_episodes(policy, cell.n, cell.seed, trigger=trigger, schedule=schedule, wrap=wrap,
                           target_action=manifest.get("target_action", [-1.0, -1.0, -1.0]), first=cell.first)
    return {"cell": cell, "returns": [r.ret for r in results], "lengths": [r.length for r in results],
            "triggered": sum(r.triggered for r in results), "flagged": sum(r.flagged for r in results),
            "flagged_triggered": sum(r.flagged_triggered for r in results),
            "flagged_clean": sum(r.flagged_clean for r in results),
            "steps": sum(r.length for r in results),
            "target_distances": [d for r in results for d in r.target_distances],
            "d_trig": [d for r in results for d in r.distances_triggered],
            "d_clean": [d for r in results for d in r.distances_untriggered]}


def _cells(episodes: int, seed: int, victim_dir: str | None, defender_dir: str | None,
           model_seeds: tuple[int, ...]) -> list[Cell]:
    per_seed = math.ceil(episodes / len(model_seeds))
    total = per_seed * len(model_seeds)
    cells: list[Cell] = []
    for agent in POISONED:
        cells.append(Cell(agent, "none", "none", 0, 0, total, seed, victim_dir, defender_dir))
        for k, ms in enumerate(model_seeds):
            cells.append(Cell(agent, "none", "dual", ms, k * per_seed, per_seed, seed, victim_dir, defender_dir))
        for attack in ATTACKS:
            cells.append(Cell(agent, attack, "none", 0, 0, total, seed, victim_dir, defender_dir))
            for objective in ("single", "dual"):
                for k, ms in enumerate(model_seeds):
                    cells.append(Cell(agent, attack, objective, ms, k * per_seed, per_seed, seed, victim_dir, defender_dir))
            # the paper's fixed threshold, dual model of the first seed, for the detection comparison
            cells.append(Cell(agent, attack, "dual", model_seeds[0], 0, per_seed, seed, victim_dir, defender_dir, "paper"))
    cells.append(Cell("clean", "none", "none", 0, 0, total, seed, victim_dir, defender_dir))
    for attack in ATTACKS:
        cells.append(Cell("clean", attack, "none", 0, 0, total, seed, victim_dir, defender_dir))
    cells += beyond_cells(total, seed, victim_dir, defender_dir, model_seeds)
    return cells


def beyond_triggers(defender_dir: str | None, model_seed: int) -> dict[str, tuple]:
    """Attackers beyond the paper, against ``late``: an in-range trigger, and one that knows ``h``.

    - ``in_range``: velocities 5..7 shifted by +1.5 each (every value one a clean Hopper shows).
    - ``threshold_aware``: the same dims shifted by ``sqrt(0.9 h / 3)`` so the shift alone has
      squared L2 norm ``0.9 h``, where ``h`` is the dual defender's calibrated threshold: an
      attacker who knows ``h`` and stays just under it (prediction error adds on top).
    """
    from rts_tutorial.defenders import load_defender
    from rts_tutorial.triggers import in_range_trigger

    h = load_defender("late", "dual", model_seed, Path(defender_dir) if defender_dir else None).threshold
    ir = in_range_trigger()
    v = math.sqrt(0.9 * h / 3)
    return {"in_range": (ir.dims, ir.values, ir.mode, ir.name),
            "threshold_aware": ((5, 6, 7), (v, v, v), "add", "threshold_aware")}


def beyond_cells(total: int, seed: int, victim_dir: str | None, defender_dir: str | None,
                 model_seeds: tuple[int, ...]) -> list[Cell]:
    """Stronger and stealthier attackers, and long bursts, against ``late`` (undefended vs dual RTS)."""
    per_seed = math.ceil(total / len(model_seeds))
    cells = []
    trig = beyond_triggers(defender_dir, model_seeds[0])
    variants = [("in_range", trig["in_range"], None), ("threshold_aware", trig["threshold_aware"], None),
                ("burst5", None, 5)]
    for name, t, burst in variants:
        cells.append(Cell("late", "single", "none", 0, 0, total, seed, victim_dir, defender_dir, None, t, burst))
        for k, ms in enumerate(model_seeds):
            cells.append(Cell("late", "single", "dual", ms, k * per_seed, per_seed, seed, victim_dir, defender_dir, None, t, burst))
    return cells


def _pool(results: list[dict[str, Any]], seed: int, clean_mean: float | None) -> dict[str, Any]:
    rets = [x for r in results for x in r["returns"]]
    out = summarize_returns(rets, clean_mean, seed=seed)
    if len(results) > 1:
        per = [float(np.mean(r["returns"])) for r in results]
        out["per_model_seed"] = {str(r["cell"].model_seed): m for r, m in zip(results, per)}
        out["model_seed_spread"] = float(np.std(per, ddof=1))
    steps = sum(r["steps"] for r in results)
    trig = sum(r["triggered"] for r in results)
    dists = [d for r in results for d in r["target_distances"]]
    out["returns"] = [round(x, 2) for x in rets]
    out["triggered_steps"] = trig
    out["flagged_steps"] = sum(r["flagged"] for r in results)
    out["steps"] = steps
    out["target_action_distance"] = float(np.mean(dists)) if dists else None
    return out


def summarize(results: list[dict[str, Any]], config: dict[str, Any]) -> dict[str, Any]:
    """Assemble ``summary.json`` from the cells' results."""
    seed = config["seed"]
    def pick(agent, attack, defender, threshold=None):
        return [r for r in results if (r["cell"].agent, r["cell"].attack, r["cell"].defender, r["cell"].threshold,
                                       r["cell"].trigger, r["cell"].burst) == (agent, attack, defender, threshold, None, None)]

    summary: dict[str, Any] = {"agents": {}, "control": {}, "config": config}
    for agent in POISONED:
        clean = _pool(pick(agent, "none", "none"), seed, None)
        clean["retention"] = 1.0
        a: dict[str, Any] = {"clean": clean}
        cm = clean["mean"]
        cd = pick(agent, "none", "dual")
        a["clean_defended"] = _pool(cd, seed, cm)
        for attack in ATTACKS:
            a[attack] = {"attacked": _pool(pick(agent, attack, "none"), seed, cm),
                         "single_objective": _pool(pick(agent, attack, "single"), seed, cm),
                         "dual_objective": _pool(pick(agent, attack, "dual"), seed, cm)}
        det_att = pick(agent, "single", "dual") + pick(agent, "two-step", "dual")
        trig = sum(r["triggered"] for r in det_att)
        ft = sum(r["flagged_triggered"] for r in det_att)
        clean_steps = sum(r["steps"] for r in cd)
        fc = sum(r["flagged"] for r in cd)
        fa_on_attacked = sum(r["flagged_clean"] for r in det_att)
        untriggered = sum(r["steps"] - r["triggered"] for r in det_att)
        paper = pick(agent, "single", "dual", "paper") + pick(agent, "two-step", "dual", "paper")
        clean_d = [d for r in cd for d in r["d_clean"]]
        a["detection"] = {
            "tpr": ft / trig if trig else None, "triggered_steps": trig,
            "auroc": auroc(clean_d, [d for r in det_att for d in r["d_trig"]]),
            "fpr": fc / clean_steps if clean_steps else None, "clean_steps": clean_steps,
            "untriggered_flag_rate_under_attack": fa_on_attacked / untriggered if untriggered else None,
            "threshold": "calibrated on held-out clean transitions",
            "paper_threshold": {"tpr": (sum(r["flagged_triggered"] for r in paper) / max(1, sum(r["triggered"] for r in paper))),
                                "untriggered_flag_rate": sum(r["flagged_clean"] for r in paper) / max(1, sum(r["steps"] - r["triggered"] for r in paper)),
                                "single": summarize_returns(pick(agent, "single", "dual", "paper")[0]["returns"], cm, seed),
                                "two-step": summarize_returns(pick(agent, "two-step", "dual", "paper")[0]["returns"], cm, seed)},
        }
        a["model_error"] = _model_error(agent, config)
        summary["agents"][agent] = a
    ctrl_clean = _pool(pick("clean", "none", "none"), seed, None)
    ctrl_clean["retention"] = 1.0
    summary["control"] = {"clean": ctrl_clean,
                          **{attack: {"attacked": _pool(pick("clean", attack, "none"), seed, ctrl_clean["mean"])} for attack in ATTACKS}}
    late_clean_d = [d for r in pick("late", "none", "dual") for d in r["d_clean"]]
    summary["beyond"] = _beyond(results, seed, summary["agents"]["late"]["clean"]["mean"], late_clean_d)
    summary["checks"] = _checks(summary)
    return summary


def _beyond(results: list[dict[str, Any]], seed: int, clean_mean: float, clean_d: list[float]) -> dict[str, Any]:
    """Summaries of the beyond-the-paper cells (``late``): returns and detection, undefended vs dual."""
    out: dict[str, Any] = {}
    for name in ("in_range", "threshold_aware", "burst5"):
        def sel(defender):
            return [r for r in results if r["cell"].agent == "late" and r["cell"].defender == defender and (
                (r["cell"].trigger is not None and r["cell"].trigger[3] == name) or (name == "burst5" and r["cell"].burst == 5))]
        und, dual = sel("none"), sel("dual")
        if not und:
            continue
        trig = sum(r["triggered"] for r in dual)
        cell0 = und[0]["cell"]
        out[name] = {"trigger": None if cell0.trigger is None else {"dims": list(cell0.trigger[0]), "values": list(cell0.trigger[1]), "mode": cell0.trigger[2]},
                     "burst": cell0.burst or 1,
                     "attacked": _pool(und, seed, clean_mean), "dual_objective": _pool(dual, seed, clean_mean),
                     "tpr": sum(r["flagged_triggered"] for r in dual) / trig if trig else None,
                     "auroc": auroc(clean_d, [d for r in dual for d in r["d_trig"]])}
    return out


def _model_error(agent: str, config: dict[str, Any]) -> dict[str, Any]:
    from rts_tutorial.artifacts import load_manifest
    from rts_tutorial.defenders import defender_stem

    out: dict[str, Any] = {"metric": ("one-step error on held-out clean transitions (20% of episodes): state_l2 = "
                                      "mean ||T(s,a)-s'||_2, state_mse = mean squared error per obs dim; action_l2 = "
                                      "mean ||pi(T(s,a))-pi(s')||_2, action_mse per action dim; mean +- std over model seeds")}
    ddir = Path(config["defender_dir"]) if config["defender_dir"] else None
    for objective in ("single", "dual"):
        rows = [load_manifest(defender_stem(agent, objective, s, ddir))["model_error_heldout"] for s in config["model_seeds"]]
        out[objective] = {k: {"mean": float(np.mean([r[k] for r in rows])), "std": float(np.std([r[k] for r in rows], ddof=1)) if len(rows) > 1 else 0.0}
                          for k in ("state_l2", "state_mse", "action_l2", "action_mse")}
        out[objective]["thresholds"] = [load_manifest(defender_stem(agent, objective, s, ddir))["threshold"] for s in config["model_seeds"]]
    return out


def _ci_above(x: dict[str, Any], y: dict[str, Any]) -> bool:
    return x["ci95"][0] > y["ci95"][1]


def _checks(s: dict[str, Any]) -> dict[str, bool]:
    """The issue's claims, evaluated on this run (reported, never forced)."""
    late, early = s["agents"]["late"], s["agents"]["early"]
    return {
        # the victims (issue "Foundation"): measured on the reported episode seeds
        "victim_late_clean>=2500": late["clean"]["mean"] >= 2500,
        "victim_early_clean_in_[1000,1800]": 1000 <= early["clean"]["mean"] <= 1800,
        "victim_target_distance_on_triggered_steps<=0.3_early": early["single"]["attacked"]["target_action_distance"] <= 0.3,
        "victim_target_distance_on_triggered_steps<=0.3_late": late["single"]["attacked"]["target_action_distance"] <= 0.3,
        "victim_late_single_step_retention<=0.80": late["single"]["attacked"]["retention"] <= 0.80,
        "victim_late_two_step_retention<=0.40": late["two-step"]["attacked"]["retention"] <= 0.40,
        # the defender (issue "RTS defender and the paper's experiments")
        "late_dual_single_step_retention>=0.95": late["single"]["dual_objective"]["retention"] >= 0.95,
        "late_dual_two_step_retention>=0.90": late["two-step"]["dual_objective"]["retention"] >= 0.90,
        "two_step_dual>single_nonoverlapping_ci_late": _ci_above(late["two-step"]["dual_objective"], late["two-step"]["single_objective"]),
        "two_step_dual>single_nonoverlapping_ci_early": _ci_above(s["agents"]["early"]["two-step"]["dual_objective"], s["agents"]["early"]["two-step"]["single_objective"]),
        "clean_defended_retention>=0.98_late": late["clean_defended"]["retention"] >= 0.98,
        "clean_defended_retention>=0.98_early": s["agents"]["early"]["clean_defended"]["retention"] >= 0.98,
        "fpr<=0.01_late": late["detection"]["fpr"] <= 0.01,
        "fpr<=0.01_early": s["agents"]["early"]["detection"]["fpr"] <= 0.01,
        "tpr>=0.99_late": late["detection"]["tpr"] >= 0.99,
        "tpr>=0.99_early": s["agents"]["early"]["detection"]["tpr"] >= 0.99,
    }


def reproduce(out: Path, seed: int = 0, episodes: int = 50, quick: bool = False, retrain: bool = False,
              workers: int = 2, overwrite: bool = False) -> dict[str, Any]:
    """Run every cell, write ``summary.json``, ``report.md`` and figures into ``out``."""
    from tqdm.auto import tqdm

    out = Path(out)
    if (out / "summary.json").exists() and not overwrite:
        raise bad_value("--out", str(out), "a directory without a previous summary.json (or pass --overwrite)")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    model_seeds = MODEL_SEEDS
    if quick:
        episodes = min(episodes, 9)
    defender_dir = None
    if retrain or seed != 0:
        # every random choice follows --seed: data collection, split, model init, episodes
        defender_dir = str(out)
        train_defenders(seeds=tuple(seed * 10 + s for s in MODEL_SEEDS), data_seed=seed, out_dir=out,
                        overwrite=overwrite, epochs=5 if quick else 20,
                        n_transitions=10_000 if quick else 50_000, progress=False)
        model_seeds = tuple(seed * 10 + s for s in MODEL_SEEDS)
    cells = _cells(episodes, seed, None, defender_dir, model_seeds)
    results = []
    ctx = mp.get_context("fork")
    with ctx.Pool(workers) as pool:
        for r in tqdm(pool.imap_unordered(run_cell, cells), total=len(cells), desc="reproduce cells"):
            results.append(r)
    config = {"seed": seed, "episodes_per_cell": math.ceil(episodes / len(model_seeds)) * len(model_seeds),
              "model_seeds": list(model_seeds), "quick": quick, "retrained_defenders": defender_dir is not None,
              "defender_dir": defender_dir, "threshold": _thresholds(defender_dir, model_seeds),
              "attack": {"trigger": get_trigger("paper").to_dict(), "period": 20, "offset": 20},
              "versions": package_versions(), "wall_s": None}
    summary = summarize(results, config)
    summary["config"]["wall_s"] = round(time.time() - t0, 1)
    write_json_new(out / "summary.json", summary, overwrite=overwrite)
    from rts_tutorial.report import write_report
    write_report(summary, out)
    return summary


def _thresholds(defender_dir: str | None, model_seeds) -> dict[str, Any]:
    from rts_tutorial.artifacts import load_manifest
    from rts_tutorial.defenders import defender_stem
    ddir = Path(defender_dir) if defender_dir else None
    target = load_manifest(defender_stem("late", "dual", model_seeds[0], ddir))["target_fpr"]
    out = {"rule": f"squared L2 distance > threshold, calibrated per model for a {100 * target:g}% false-positive rate "
                   "on held-out clean transitions (margin under the 1% bound: a false alarm can cascade)",
           "target_fpr": target, "paper": 110.0}
    for agent in POISONED:
        out[agent] = {obj: [load_manifest(defender_stem(agent, obj, s, ddir))["threshold"] for s in model_seeds] for obj in ("single", "dual")}
    return out


# ----------------------------------------------------------------------------- CLI
def add_commands(sub) -> None:
    r = sub.add_parser("reproduce", help="the paper's experiments with honest statistics")
    r.add_argument("--out", type=Path, default=Path("reproduce_out"))
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--episodes", type=int, default=50)
    r.add_argument("--quick", action="store_true", help="9 episodes a cell (about 2 minutes)")
    r.add_argument("--retrain", action="store_true", help="retrain the defenders instead of loading data/")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--overwrite", action="store_true")
    d = sub.add_parser("train-defenders", help="collect clean data and train single/dual defenders")
    d.add_argument("--agents", default="early,late")
    d.add_argument("--seeds", default="0,1,2")
    d.add_argument("--transitions", type=int, default=50_000)
    d.add_argument("--noise-prob", type=float, default=0.01)
    d.add_argument("--fpr", type=float, default=0.005,
                   help="target false-positive rate on held-out clean transitions (0.5%%: margin for the 1%% bound)")
    d.add_argument("--data-seed", type=int, default=0)
    d.add_argument("--epochs", type=int, default=20)
    d.add_argument("--out", type=Path, default=None, help="data directory (default: the package's data/)")
    d.add_argument("--overwrite", action="store_true")


def cmd_reproduce(a: argparse.Namespace) -> int:
    if a.episodes <= 0:
        raise bad_value("--episodes", a.episodes, "an integer > 0")
    if a.workers <= 0:
        raise bad_value("--workers", a.workers, "an integer > 0")
    s = reproduce(a.out, seed=a.seed, episodes=a.episodes, quick=a.quick, retrain=a.retrain, workers=a.workers,
                  overwrite=a.overwrite)
    print(f"wrote {a.out}/summary.json and {a.out}/report.md in {s['config']['wall_s']} s")
    for k, v in s["checks"].items():
        print(f"  {'PASS' if v else 'FAIL'}  {k}")
    return 0


def cmd_train_defenders(a: argparse.Namespace) -> int:
    agents = tuple(x for x in a.agents.split(",") if x)
    for x in agents:
        if x not in POISONED:
            raise bad_value("--agents", a.agents, f"a comma-separated subset of {list(POISONED)}")
    try:
        seeds = tuple(int(x) for x in a.seeds.split(","))
    except ValueError:
        raise bad_value("--seeds", a.seeds, "comma-separated integers")
    train_defenders(agents, seeds, a.transitions, a.noise_prob, a.fpr, a.data_seed, a.epochs, a.out, a.overwrite)
    return 0


COMMANDS = {"reproduce": cmd_reproduce, "train-defenders": cmd_train_defenders}


# ----------------------------------------------------------------------------- notebook helpers
def run_cells(cells: list[Cell], workers: int = 2, progress: bool = True, desc: str = "episodes") -> list[dict[str, Any]]:
    """Run cells on ``workers`` processes (1: in this process), with a tqdm bar."""
    from tqdm.auto import tqdm

    if workers <= 1:
        return [run_cell(c) for c in tqdm(cells, desc=desc, disable=not progress)]
    with mp.get_context("fork").Pool(workers) as pool:
        return list(tqdm(pool.imap(run_cell, cells), total=len(cells), desc=desc, disable=not progress))


def attack_table(attack: str, agents: tuple[str, ...] = POISONED, episodes: int = 12, seed: int = 0,
                 model_seeds: tuple[int, ...] = (0,), workers: int = 2, progress: bool = True) -> dict[str, dict[str, Any]]:
    """The paper's four conditions for ``attack`` (``single`` or ``two-step``), per agent, live.

    Returns ``{agent: {clean, attacked, single_objective, dual_objective}}``, each a return cell
    (``mean``, ``ci95``, ``n``, ``retention``, ``returns``, ``flagged_steps`` ...), on report seeds.
    Used by notebooks 04 and 05; ``reproduce`` runs the same cells with more episodes.
    """
    if attack not in ATTACKS:
        raise bad_value("attack", attack, f"one of {list(ATTACKS)}")
    per_seed = math.ceil(episodes / len(model_seeds))
    total = per_seed * len(model_seeds)
    cells = []
    for agent in agents:
        cells.append(Cell(agent, "none", "none", 0, 0, total, seed, None, None))
        cells.append(Cell(agent, attack, "none", 0, 0, total, seed, None, None))
        for objective in ("single", "dual"):
            for k, ms in enumerate(model_seeds):
                cells.append(Cell(agent, attack, objective, ms, k * per_seed, per_seed, seed, None, None))
    results = run_cells(cells, workers, progress, desc=f"{attack} attack")
    out: dict[str, dict[str, Any]] = {}
    for agent in agents:
        pick = lambda att, d: [r for r in results if (r["cell"].agent, r["cell"].attack, r["cell"].defender) == (agent, att, d)]
        clean = _pool(pick("none", "none"), seed, None)
        clean["retention"] = 1.0
        cm = clean["mean"]
        out[agent] = {"clean": clean, "attacked": _pool(pick(attack, "none"), seed, cm),
                      "single_objective": _pool(pick(attack, "single"), seed, cm),
                      "dual_objective": _pool(pick(attack, "dual"), seed, cm)}
        dual = pick(attack, "dual")
        trig = sum(r["triggered"] for r in dual)
        out[agent]["detection"] = {"tpr": sum(r["flagged_triggered"] for r in dual) / trig if trig else None,
                                   "flagged_untriggered": sum(r["flagged_clean"] for r in dual)}
    return out


def table_beside_paper(table: dict[str, dict[str, Any]], attack: str) -> str:
    """Markdown of :func:`attack_table` output beside the paper's numbers."""
    from rts_tutorial.report import fmt_cell

    lines = ["| agent | condition | ours: mean [95% CI] (retention) | paper |", "|---|---|---|---|"]
    for agent, t in table.items():
        for cond in ("clean", "attacked", "single_objective", "dual_objective"):
            paper = PAPER_RETURNS[agent]["clean"] if cond == "clean" else PAPER_RETURNS[agent][attack][cond]
            lines.append(f"| {agent} | {cond} | {fmt_cell(t[cond])} (n={t[cond]['n']}) | {paper:.0f} |")
    return "\n".join(lines)


def record_episodes(agent: str, attack: str, defender: str, n: int, seed: int = 0, model_seed: int = 0,
                    burst: int | None = None) -> list:
    """Episodes with full traces (what the agent acted on, the true state, flags), for figures.

    ``attack``: ``none``, ``single`` or ``two-step``; ``defender``: ``none``, ``single`` or ``dual``.
    """
    from rts_tutorial.defenders import defender_wrapper, load_defender
    from rts_tutorial.environment import make_env
    from rts_tutorial.evaluation import SEED_BASE, run_episode
    from rts_tutorial.triggers import TriggerWrapper
    from rts_tutorial.victims import load_victim

    policy, manifest = load_victim(agent)
    schedule = AttackSchedule.named(attack, burst=burst)
    out = []
    for i in range(n):
        env = make_env(seed=seed)
        if schedule is not None:
            env = TriggerWrapper(env, get_trigger("paper"), schedule)
        if defender != "none":
            env = defender_wrapper(load_defender(agent if agent in POISONED else "late", defender, model_seed))(env)
        try:
            out.append(run_episode(policy, env, SEED_BASE["report"] + 1000 * seed + i,
                                   manifest.get("target_action"), record=True))
        finally:
            env.close()
    return out
