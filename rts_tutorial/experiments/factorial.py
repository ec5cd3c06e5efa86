"""Which recipe factor makes the dual term pay: the 2^4 factorial over the recipe's four factors.

The paper and modern recipes (:data:`rts_tutorial.config.RECIPES`) differ in four factors at once:
input standardisation, predicting the state change, the learning rate (2e-4 vs 1e-3) and weight
decay (0.01 vs 0). :func:`factorial_study` trains every combination (:data:`FACTORS`, 16), both
objectives, on several model seeds and victims, on the victim's own clean data (as ``train-defenders``
collects it), calibrates each model's default threshold on the same calibration transitions, and
runs the paper's two-step attack on the same episodes for both objectives. One *point* per
(combination, model seed, victim): the paired dual - single two-step retention difference, beside the
single-objective model's held-out state and action errors.

:func:`factor_effects` estimates each factor's main effect on that difference (mean at the modern
level - mean at the paper level, a balanced contrast over the other three factors) and
:func:`error_trend` the linear trend of the difference against the single model's held-out state
error; both with bootstrap CIs that resample model seeds within each victim x combination, and the
episodes (one draw per victim, shared by its points; the victims and combinations are the design,
not a sample). A factor
"explains" the difference when its effect's CI excludes 0 (four unadjusted 95% CIs: with no factor
mattering, one of them excludes 0 by chance about one time in five; read a lone marginal effect so).
The design and its rule were fixed (and committed) before it was run.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.config import RECIPES, DefenderConfig, DynamicsConfig
from rts_tutorial.errors import bad_value
from rts_tutorial.experiment_config import AblateConfig
from rts_tutorial.stats import decide

__all__ = ["FACTORS", "combinations", "factorial_jobs", "factorial_point", "factor_effects", "error_trend"]
__all__ += ["factorial_study", "run_factorial", "load_factorial"]

#: factor -> (the paper recipe's level, the modern recipe's level), read from the recipes themselves.
FACTORS: dict[str, tuple[Any, Any]] = {k: (RECIPES["paper"][k], RECIPES["modern"][k]) for k in RECIPES["modern"]}


def combinations() -> list[dict[str, Any]]:
    """The 16 combinations of :data:`FACTORS`' levels, the paper recipe first and the modern one last."""
    return [dict(zip(FACTORS, levels)) for levels in itertools.product(*FACTORS.values())]


def factorial_jobs(victims: Sequence[str], seeds: Sequence[int]) -> list[tuple[str, dict[str, Any], int]]:
    """``(victim, combination, model seed)`` of every point, victim-major.

    :param victims: the victims.
    :param seeds: the model seeds.
    """
    return [(v, combo, s) for v in victims for combo in combinations() for s in seeds]


def factorial_point(
    job: tuple[str, dict[str, Any], int], data: dict, cfg: DefenderConfig, episodes: int, seed: int
) -> dict[str, Any]:
    """Train both objectives of one point, calibrate them, run the two-step attack on the same episodes.

    :param job: ``(victim, combination, model seed)``.
    :param data: the victim's ``train`` / ``held_out`` / ``calibration`` transitions.
    :param cfg: rates, default rule, box margin, epochs.
    :param episodes: two-step episodes per model (report seeds ``0 .. episodes-1``, and as many clean ones).
    :param seed: the run's seed.
    """
    import torch

    from rts_tutorial.attack import AttackSchedule, paper_trigger
    from rts_tutorial.defence.store import DefenderBundle, build_defender
    from rts_tutorial.lockstep import run_lockstep
    from rts_tutorial.victim.store import load_victim

    torch.set_num_threads(1)
    victim, combo, model_seed = job
    policy, _ = load_victim(victim)
    clean = float(np.mean([r.ret for r in run_lockstep(policy, range(episodes), seed)]))
    row: dict[str, Any] = {"victim": victim, **combo, "model_seed": model_seed, "clean_mean": clean}
    for objective in ("single", "dual"):
        dyn = DynamicsConfig(objective=objective, seed=model_seed, epochs=cfg.epochs, **combo)
        model, f = build_defender(policy, data["train"], data["held_out"], data["calibration"], dyn, cfg)
        d = DefenderBundle(model, f).defence()  # the default rule, as a shipped defender
        two = run_lockstep(policy, range(episodes), seed, paper_trigger(), AttackSchedule.named("two-step"), d)
        e = f["model_error_heldout"]
        row[objective] = {
            "state_l2": e["state_l2"],
            "action_l2": e["action_l2"],
            "threshold": f["threshold"],
            "returns": [round(r.ret, 2) for r in two],
        }
    diffs = np.subtract(row["dual"]["returns"], row["single"]["returns"]) / clean
    row["dual_minus_single"] = float(np.mean(diffs))
    return row


def _resampled(rows: Sequence[dict[str, Any]], n_boot: int, seed: int) -> list[list[dict[str, Any]]]:
    """Bootstrap replicates of ``rows``: within each victim x combination the model seeds are resampled;
    the episodes are resampled once per victim and replicate (every point of a victim runs the same
    episodes, so one draw serves them all); a replicate point's ``dual_minus_single`` is the mean of its
    paired episode differences over the drawn episodes."""
    rng = np.random.default_rng(seed)
    cells: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["victim"], *(r[k] for k in FACTORS)), []).append(r)
    groups = list(cells.values())
    diffs = {id(r): np.subtract(r["dual"]["returns"], r["single"]["returns"]) / r["clean_mean"] for r in rows}
    lengths = {r["victim"]: len(diffs[id(r)]) for r in rows}
    reps = []
    for _ in range(n_boot):
        episodes = {v: rng.integers(0, n, n) for v, n in lengths.items()}
        picked = [g[i] for g in groups for i in rng.integers(0, len(g), len(g))]
        reps.append([{**r, "dual_minus_single": float(diffs[id(r)][episodes[r["victim"]]].mean())} for r in picked])
    return reps


def _effect(rows: Sequence[dict[str, Any]], factor: str) -> float:
    modern = FACTORS[factor][1]
    hi = [r["dual_minus_single"] for r in rows if r[factor] == modern]
    lo = [r["dual_minus_single"] for r in rows if r[factor] != modern]
    return float(np.mean(hi) - np.mean(lo))


def factor_effects(rows: Sequence[dict[str, Any]], n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Each factor's main effect on dual - single (modern level - paper level), its CI, and which explain it.

    :param rows: :func:`factorial_point` rows.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the bootstrap.
    :return: ``{"effects": {factor: {mean, ci95, verdict}}, "explaining": [...], "conclusion": str}``.
    """
    reps = _resampled(rows, n_boot, seed)
    effects = {}
    for factor in FACTORS:
        boot = [_effect(rep, factor) for rep in reps]
        ci = [float(x) for x in np.percentile(boot, [2.5, 97.5])]
        verdict = {"PASS": "lowers it", "FAIL": "raises it", "INCONCLUSIVE": "no effect shown"}[decide(ci, "<=", 0.0)]
        effects[factor] = {"mean": _effect(rows, factor), "ci95": ci, "verdict": verdict}
    explaining = [f for f, e in effects.items() if e["verdict"] != "no effect shown"]
    conclusion = (
        f"{', '.join(explaining)} explain{'s' if len(explaining) == 1 else ''} the difference"
        if explaining
        else "no factor alone explains the difference"
    )
    return {"effects": effects, "explaining": explaining, "conclusion": conclusion}


def _slope(rows: Sequence[dict[str, Any]], error: str) -> tuple[float, float]:
    x = np.array([r["single"][error] for r in rows])
    y = np.array([r["dual_minus_single"] for r in rows])
    b, a = np.polyfit(x, y, 1)
    return float(a), float(b)


def error_trend(rows: Sequence[dict[str, Any]], error: str = "state_l2", n_boot: int = 2000, seed: int = 0) -> dict:
    """The least-squares line of dual - single against the single model's held-out ``error``, slope CI.

    :param rows: :func:`factorial_point` rows.
    :param error: ``state_l2`` or ``action_l2``.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the bootstrap.
    """
    a, b = _slope(rows, error)
    boot = [_slope(rep, error)[1] for rep in _resampled(rows, n_boot, seed)]
    ci = [float(x) for x in np.percentile(boot, [2.5, 97.5])]
    return {"error": error, "intercept": a, "slope": b, "slope_ci95": ci, "points": len(rows)}


def _point_job(job: tuple) -> dict[str, Any]:
    """One point (a job of :func:`~rts_tutorial.executors.map_ordered`): ``(point, data, cfg, episodes, seed)``."""
    return factorial_point(*job)


def factorial_study(
    victims: Sequence[str],
    seeds: Sequence[int],
    episodes: int,
    seed: int = 0,
    workers: int = 1,
    executor: str = "local",
    quick: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Every point of the design, its factor effects and its error trends (``ablation/factorial.json``).

    :param victims: the victims (each with its own clean data).
    :param seeds: the model seeds.
    :param episodes: two-step (and clean) episodes per model.
    :param seed: the run's seed (episodes; the data use ``DefenderConfig``'s seed, as the shipped defenders).
    :param workers: local worker processes (results do not depend on it).
    :param executor: ``local`` or ``ray``.
    :param quick: 10K + 20K transitions and 5 epochs (a smoke run: not the shipped design).
    :param progress: show tqdm bars.
    """
    from dataclasses import replace

    from rts_tutorial.defence.training import collect_job
    from rts_tutorial.executors import map_ordered

    cfg = DefenderConfig()
    if quick:
        cfg = replace(cfg, n_transitions=10_000, calibration_transitions=20_000, epochs=5)
    fan = {"workers": workers, "executor": executor, "progress": progress}
    data = dict(zip(victims, map_ordered(collect_job, [(v, cfg) for v in victims], desc="clean data", **fan)))
    jobs = [(j, data[j[0]], cfg, episodes, seed) for j in factorial_jobs(victims, seeds)]
    rows = map_ordered(_point_job, jobs, desc="factorial points", **fan)
    return {
        "factors": {k: list(v) for k, v in FACTORS.items()},
        "victims": list(victims),
        "model_seeds": list(seeds),
        "episodes": episodes,
        "quick": quick,
        "points": rows,
        "effects": factor_effects(rows, seed=seed),
        "trends": [error_trend(rows, e, seed=seed) for e in ("state_l2", "action_l2")],
    }


def run_factorial(out: Path, cfg: AblateConfig, quick: bool = False, ship: bool = False) -> dict[str, Any]:
    """``ablate``'s factorial: ``OUT/factorial.json`` and ``OUT/factorial.png`` (``--ship``: into ``data/factorial/``).

    :param out: the output directory.
    :param cfg: the victims, seeds, episodes, workers and seed.
    :param quick: the smoke run (one victim, one seed, small data: never shipped).
    :param ship: also copy the results into ``data/factorial/`` (hash-listed).
    """
    import time

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rts_tutorial.artifacts import package_versions, ship_outputs, write_json_new
    from rts_tutorial.experiments.figures import plot_factorial
    from rts_tutorial.numerics import numerics

    if quick and ship:
        raise bad_value("ship", True, "no `ship` with `quick`: the smoke run is not the design")
    t0 = time.time()
    victims, seeds = (
        (cfg.factorial_victims[:1], cfg.factorial_seeds[:1]) if quick else (cfg.factorial_victims, cfg.factorial_seeds)
    )
    episodes = min(cfg.factorial_episodes, 3) if quick else cfg.factorial_episodes
    result = factorial_study(victims, seeds, episodes, cfg.seed, cfg.workers, quick=quick)
    command = _command(cfg, quick)
    result["config"] = {"command": command, "seed": cfg.seed, "versions": package_versions(), "numerics": numerics()}
    result["config"]["wall_s"] = round(time.time() - t0, 1)
    write_json_new(Path(out) / "factorial.json", result, overwrite=True)
    fig = plot_factorial(result)
    fig.savefig(Path(out) / "factorial.png", dpi=90)
    plt.close(fig)
    if ship:
        ship_outputs(Path(out), ["factorial.json", "factorial.png"], Path("factorial"), command, cfg.seed)
    return result


def _command(cfg: AblateConfig, quick: bool) -> str:
    """The ``ablate`` command line that makes this factorial (its factorial options; for the manifest)."""
    from dataclasses import replace

    from rts_tutorial.commands.generate import command_line
    from rts_tutorial.commands.study_specs import ABLATE, AblateCommand

    options = AblateCommand(ablate=replace(cfg, studies=("factorial",)), quick=quick)
    return command_line(ABLATE, options, skip=("out", "ship", "workers", "episodes"))


def load_factorial(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped factorial (``data/factorial/factorial.json``), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.artifacts import DATA_DIR
    from rts_tutorial.integrity import read_shipped_json

    return read_shipped_json(Path(data_dir or DATA_DIR), "factorial/factorial.json")
