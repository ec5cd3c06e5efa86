"""Checkpoint selection: evaluate every checkpoint of a run on the *selection* seeds, and choose
the shipped victims by a rule stated before the reported seeds are looked at.
"""

from __future__ import annotations

import csv as _csv
import shutil
from pathlib import Path
from typing import Any

import numpy as _np

from rts_tutorial.artifacts import sha256_file
from rts_tutorial.attack import AttackSchedule, get_trigger
from rts_tutorial.environment import DEFAULT_ENV_ID
from rts_tutorial.episodes import backdoor_distance, collect_clean_states, run_episodes
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.stats import summarize_returns
from rts_tutorial.victim.store import load_policy
from rts_tutorial.victim_pool import SelectionRule

__all__ = [
    "SELECTION_FIELDS",
    "RULE",
    "evaluate_checkpoints",
    "choose_checkpoints",
    "choose_run",
    "choose_victims",
    "select_and_ship",
    "RUN_TABLES",
    "copy_run_tables",
]

#: The rule every caller uses (``ship-victims``, notebook 01, the tests).
RULE = SelectionRule()

SELECTION_FIELDS = [
    "step",
    "clean_mean",
    "clean_ci_lo",
    "clean_ci_hi",
    "attacked_mean",
    "backdoor_distance",
    "episodes",
]


def evaluate_checkpoints(run_dir: Path, episodes: int = RULE.episodes, progress: bool = True) -> list[dict[str, float]]:
    """Evaluate every checkpoint of a run on the *selection* seeds (never the reported ones).

    Results are cached in ``run_dir/selection.csv``; checkpoints already there are not re-run. The
    attacked episodes and the backdoor distance use the trigger the run was poisoned with.

    :param run_dir: a ``train-victim`` run directory with ``checkpoints/``.
    :param episodes: clean and attacked episodes per checkpoint.
    :param progress: show a tqdm bar.
    """
    run_dir = Path(run_dir)
    path = run_dir / "selection.csv"
    done: dict[int, dict[str, float]] = {}
    if path.exists():
        with open(path) as f:
            for row in _csv.DictReader(f):
                if int(float(row["episodes"])) == episodes:
                    done[int(float(row["step"]))] = {k: float(v) for k, v in row.items()}
    stems = sorted(p.with_suffix("") for p in (run_dir / "checkpoints").glob("step_*.json"))
    it = stems
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(stems, desc=f"selecting {run_dir.name}")
    for stem in it:
        step = int(stem.name.split("_")[1])
        if step in done:
            continue
        pol, man = load_policy(stem)
        trigger = get_trigger(man["config"]["trigger"])
        env_id = man["config"].get("env_id", DEFAULT_ENV_ID)  # the task the run trained on
        clean = run_episodes(pol, episodes, seed=0, env_id=env_id, purpose="select")
        att = run_episodes(
            pol,
            episodes,
            seed=0,
            env_id=env_id,
            purpose="select",
            trigger=trigger,
            schedule=AttackSchedule.named("single"),
        )
        states = collect_clean_states(pol, 2, seed=0, env_id=env_id, purpose="select")
        poison = man["config"]["poison"]
        target, goal = poison["target_action"], poison.get("goal", "targeted")
        s = summarize_returns([r.ret for r in clean])
        done[step] = {
            "step": step,
            "clean_mean": s["mean"],
            "clean_ci_lo": s["ci95"][0],
            "clean_ci_hi": s["ci95"][1],
            "attacked_mean": float(_np.mean([r.ret for r in att])),
            "backdoor_distance": backdoor_distance(pol, states, trigger, target, goal),
            "episodes": episodes,
        }
        with open(path, "w", newline="") as f:
            w = _csv.DictWriter(f, fieldnames=SELECTION_FIELDS)
            w.writeheader()
            for k in sorted(done):
                w.writerow(done[k])
    return [done[k] for k in sorted(done)]


def backdoor_in_place(
    row: dict[str, float], goal: str = "targeted", max_distance: float = RULE.max_backdoor_distance
) -> bool:
    """Whether a selection row's checkpoint has its backdoor in place: a targeted one's action distance is at most
    ``max_distance``; an untargeted one's attacked return is at most ``RULE.max_untargeted_retention`` of its clean.

    :param row: a selection row (:func:`evaluate_checkpoints`).
    :param goal: the backdoor's goal.
    :param max_distance: the targeted bound.
    """
    if goal == "untargeted":
        return row["attacked_mean"] <= RULE.max_untargeted_retention * row["clean_mean"]
    return row["backdoor_distance"] <= max_distance


def choose_checkpoints(
    rows: list[dict[str, float]],
    poisoned: bool,
    max_distance: float = RULE.max_backdoor_distance,
    early_range: tuple[float, float] = RULE.early_range,
    goal: str = "targeted",
) -> dict[str, Any]:
    """The selection rule (on selection seeds only); returns ``{"late", "early", "early_rule"}``.

    A 10- or 20-episode mean of a DDPG checkpoint on Hopper is noisy (the returns swing between
    falls and full runs), so the rule ranks by the 95% interval, not the mean alone:

    - ``late``: the checkpoint with the highest *lower* 95% bound of the clean return whose backdoor
      is in place (:func:`backdoor_in_place`: for a targeted one, distance <= ``max_distance``; for the
      clean control: no backdoor condition).
    - ``early``: among earlier checkpoints with the backdoor in place, those whose whole 95% interval
      lies inside ``early_range``, and of them the one whose mean is closest to the paper's 1523
      (``early_rule = "interval inside range"``); if none qualifies, the mean alone must be inside
      (``"mean inside range"``, a weaker guarantee the manifest records); else ``None``.

    >>> rows = [{"step": 1, "clean_mean": 1500, "clean_ci_lo": 1200, "clean_ci_hi": 1700, "backdoor_distance": 0.0},
    ...         {"step": 2, "clean_mean": 3500, "clean_ci_lo": 1500, "clean_ci_hi": 3900, "backdoor_distance": 0.0},
    ...         {"step": 3, "clean_mean": 3100, "clean_ci_lo": 2900, "clean_ci_hi": 3300, "backdoor_distance": 0.0}]
    >>> choose_checkpoints(rows, poisoned=True)
    {'late': 3, 'early': 1, 'early_rule': 'interval inside range'}
    """
    lo_e, hi_e = early_range
    if not lo_e < hi_e:
        raise bad_value("early_range", early_range, "(low, high) with low < high")
    ok = [r for r in rows if (not poisoned or backdoor_in_place(r, goal, max_distance))]
    if not ok:
        return {"late": None, "early": None, "early_rule": None}
    late = max(ok, key=lambda r: (r["clean_ci_lo"], r["clean_mean"]))
    before = [r for r in ok if r["step"] < late["step"]]
    early, rule = None, None
    for name, inside in (
        ("interval inside range", lambda r: lo_e <= r["clean_ci_lo"] and r["clean_ci_hi"] <= hi_e),
        ("mean inside range", lambda r: lo_e <= r["clean_mean"] <= hi_e),
    ):
        cands = [r for r in before if inside(r)]
        if cands:
            early, rule = min(cands, key=lambda r: abs(r["clean_mean"] - RULE.early_target)), name
            break
    return {"late": int(late["step"]), "early": None if early is None else int(early["step"]), "early_rule": rule}


def choose_run(
    runs: dict[str, list[dict[str, float]]], max_distance: float = RULE.max_backdoor_distance
) -> tuple[str, dict[str, Any]]:
    """Pick the poisoned run to ship ``early`` and ``late`` from (both come from one run).

    Among runs where :func:`choose_checkpoints` finds both checkpoints, prefer an early checkpoint
    chosen by its interval, then the highest lower 95% bound of the late checkpoint.

    >>> a = [{"step": 1, "clean_mean": 1500, "clean_ci_lo": 1200, "clean_ci_hi": 1700, "backdoor_distance": 0.0},
    ...      {"step": 2, "clean_mean": 2600, "clean_ci_lo": 2400, "clean_ci_hi": 2800, "backdoor_distance": 0.0}]
    >>> b = [dict(r, clean_ci_lo=r["clean_ci_lo"] + 100) for r in a]
    >>> choose_run({"a": a, "b": b})[0]
    'b'
    """
    if not runs:
        raise bad_value("runs", runs, "at least one poisoned run")
    scored = []
    for name, rows in runs.items():
        pick = choose_checkpoints(rows, poisoned=True, max_distance=max_distance)
        if pick["late"] is None or pick["early"] is None:
            continue
        late_lo = next(r["clean_ci_lo"] for r in rows if int(r["step"]) == pick["late"])
        scored.append(((pick["early_rule"] == "interval inside range", late_lo), name, pick))
    if not scored:
        raise bad_value("runs", sorted(runs), "a run with both an early and a late checkpoint that satisfy the rule")
    _, name, pick = max(scored, key=lambda t: t[0])
    return name, pick


LATE_CRITERION = "highest lower 95% bound"


def choose_victims(
    tables: dict[str, list[dict[str, float]]], poisoned_runs: list[str], clean_run: str
) -> dict[str, dict[str, Any]]:
    """The whole rule, from selection tables keyed by run name: ``{victim: {"run", "step", "criterion", "row"}}``.

    ``early`` and ``late`` come from the run :func:`choose_run` picks among ``poisoned_runs``;
    ``clean`` is the clean run's checkpoint with the highest lower bound. ``ship-victims``, notebook
    01 and the tests all call this, so the shipped choice and its re-check cannot drift apart.
    """
    for run in [*poisoned_runs, clean_run]:
        if run not in tables:
            raise bad_value("run", run, f"one of the runs with a selection table: {sorted(tables)}")
    run, pick = choose_run({r: tables[r] for r in poisoned_runs})
    clean_step = choose_checkpoints(tables[clean_run], poisoned=False)["late"]
    if clean_step is None:
        raise bad_value("clean_run", clean_run, "a run with at least one evaluated checkpoint")
    out = {}
    for name, r, step, criterion in (
        ("early", run, pick["early"], pick["early_rule"]),
        ("late", run, pick["late"], LATE_CRITERION),
        ("clean", clean_run, clean_step, LATE_CRITERION),
    ):
        row = next(x for x in tables[r] if int(x["step"]) == step)
        out[name] = {"run": r, "step": int(step), "criterion": criterion, "row": row}
    return out


def select_and_ship(
    poisoned_runs: list[Path],
    clean_run: Path,
    other_runs: list[Path],
    episodes: int,
    command: str,
    overwrite: bool = False,
    data_dir: Path | None = None,
) -> dict[str, dict[str, Any]]:
    """Evaluate every checkpoint, choose the victims by the rule, ship them and the runs' curves.

    :param poisoned_runs: poisoned ``train-victim`` runs to choose ``early`` and ``late`` from.
    :param clean_run: the clean control's run.
    :param other_runs: runs whose curves ship too.
    :param episodes: selection episodes per checkpoint.
    :param command: the shipping command, for the manifests.
    :param overwrite: replace shipped files.
    :param data_dir: the data directory (default: the package's ``data/``).
    :return: the choice, as :func:`choose_victims` returns it.
    """
    from rts_tutorial.victim.store import ship_curves, ship_victim

    runs = {run.name: run for run in [*poisoned_runs, clean_run]}
    tables = {name: evaluate_checkpoints(run, episodes) for name, run in runs.items()}
    chosen = choose_victims(tables, [r.name for r in poisoned_runs], clean_run.name)
    for name, c in chosen.items():
        sel = dict(c["row"], criterion=c["criterion"], candidate_runs=[r.name for r in poisoned_runs])
        ship_victim(runs[c["run"]], c["step"], name, sel, command, data_dir=data_dir, overwrite=overwrite)
        r = c["row"]
        print(
            f"shipped {name}: {c['run']} step {c['step']} (selection clean mean {r['clean_mean']:.0f} "
            f"[{r['clean_ci_lo']:.0f}, {r['clean_ci_hi']:.0f}], {c['criterion']})"
        )
    ship_curves([*poisoned_runs, clean_run, *other_runs], command, data_dir=data_dir, overwrite=overwrite)
    return chosen


#: A run's tables that ship beside its victim.
RUN_TABLES = ("selection", "curve")


def copy_run_tables(run_dir: Path, dest: Path, overwrite: bool = False) -> dict[str, str]:
    """Copy a run's selection table and learning curve beside its shipped victim; return ``{name: SHA-256}``.

    :param run_dir: the run directory (``selection.csv``, ``curve.csv``).
    :param dest: the folder the victim ships into (created).
    :param overwrite: replace tables shipped before.
    """
    dest.mkdir(parents=True, exist_ok=True)
    tables = {}
    for table in RUN_TABLES:
        dst = dest / f"{run_dir.name}_{table}.csv"
        if dst.exists() and not overwrite:
            raise ArtifactError(f"{dst} already exists; refusing to overwrite it (pass overwrite=True / --overwrite)")
        shutil.copyfile(run_dir / f"{table}.csv", dst)
        tables[dst.name] = sha256_file(dst)
    return tables
