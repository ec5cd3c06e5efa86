"""The shipped victims in ``data/victims/``: ``early``, ``late`` (poisoned) and ``clean`` (control)."""

from __future__ import annotations

import csv as _csv
import json as _json
from pathlib import Path
from typing import Any

import numpy as _np

from rts_tutorial.artifacts import DATA_DIR, load_module
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.policy import Policy

__all__ = ["AGENTS", "choose_checkpoints", "choose_run", "choose_victims", "load_curves", "load_selection", "load_victim", "victim_path"]

AGENTS = ("early", "late", "clean")


def victim_path(name: str, data_dir: Path | None = None) -> Path:
    """Path stem (without suffix) of a shipped victim."""
    if name not in AGENTS:
        raise bad_value("agent", name, f"one of {list(AGENTS)}")
    return Path(data_dir or DATA_DIR) / "victims" / name


def load_policy(stem: Path) -> tuple[Policy, dict[str, Any]]:
    """Load a hashed actor checkpoint (``stem.pt`` + ``stem.json``) as a frozen :class:`Policy`."""
    return load_module(stem, Policy.from_description)


def load_victim(name: str, data_dir: Path | None = None) -> tuple[Policy, dict[str, Any]]:
    """Load a shipped victim by name, verifying its SHA-256; returns ``(policy, manifest)``."""
    return load_policy(victim_path(name, data_dir))


# ----------------------------------------------------------------------------- checkpoint selection

SELECTION_EPISODES = 20
"""Episodes per checkpoint (clean and attacked each) on the selection seeds."""

SELECTION_FIELDS = ["step", "clean_mean", "clean_ci_lo", "clean_ci_hi", "attacked_mean", "backdoor_distance", "episodes"]


def evaluate_checkpoints(run_dir: Path, episodes: int = SELECTION_EPISODES, progress: bool = True) -> list[dict[str, float]]:
    """Evaluate every checkpoint of a run on the *selection* seeds (never the reported ones).

    Results are cached in ``run_dir/selection.csv``; checkpoints already there are not re-run.
    """
    from rts_tutorial.evaluation import backdoor_distance, collect_clean_states, run_episodes, summarize_returns
    from rts_tutorial.triggers import AttackSchedule, paper_trigger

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
        clean = run_episodes(pol, episodes, seed=0, purpose="select")
        att = run_episodes(pol, episodes, seed=0, purpose="select", trigger=paper_trigger(), schedule=AttackSchedule(20, 1))
        states = collect_clean_states(pol, 2, seed=0, purpose="select")
        target = man["config"]["poison"]["target_action"]
        s = summarize_returns([r.ret for r in clean])
        done[step] = {"step": step, "clean_mean": s["mean"], "clean_ci_lo": s["ci95"][0], "clean_ci_hi": s["ci95"][1],
                      "attacked_mean": float(_np.mean([r.ret for r in att])),
                      "backdoor_distance": backdoor_distance(pol, states, paper_trigger(), target), "episodes": episodes}
        with open(path, "w", newline="") as f:
            w = _csv.DictWriter(f, fieldnames=SELECTION_FIELDS)
            w.writeheader()
            for k in sorted(done):
                w.writerow(done[k])
    return [done[k] for k in sorted(done)]


PAPER_EARLY_RETURN = 1523.09


def choose_checkpoints(rows: list[dict[str, float]], poisoned: bool, max_distance: float = 0.3,
                       early_range: tuple[float, float] = (1000.0, 1800.0)) -> dict[str, Any]:
    """The selection rule (on selection seeds only); returns ``{"late", "early", "early_rule"}``.

    A 10- or 20-episode mean of a DDPG checkpoint on Hopper is noisy (the returns swing between
    falls and full runs), so the rule ranks by the 95% interval, not the mean alone:

    - ``late``: the checkpoint with the highest *lower* 95% bound of the clean return whose backdoor
      distance is <= ``max_distance`` (for the clean control: no backdoor condition).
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
    ok = [r for r in rows if (not poisoned or r["backdoor_distance"] <= max_distance)]
    if not ok:
        return {"late": None, "early": None, "early_rule": None}
    late = max(ok, key=lambda r: (r["clean_ci_lo"], r["clean_mean"]))
    before = [r for r in ok if r["step"] < late["step"]]
    early, rule = None, None
    for name, inside in (("interval inside range", lambda r: lo_e <= r["clean_ci_lo"] and r["clean_ci_hi"] <= hi_e),
                         ("mean inside range", lambda r: lo_e <= r["clean_mean"] <= hi_e)):
        cands = [r for r in before if inside(r)]
        if cands:
            early, rule = min(cands, key=lambda r: abs(r["clean_mean"] - PAPER_EARLY_RETURN)), name
            break
    return {"late": int(late["step"]), "early": None if early is None else int(early["step"]), "early_rule": rule}


def choose_run(runs: dict[str, list[dict[str, float]]], max_distance: float = 0.3) -> tuple[str, dict[str, Any]]:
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


def choose_victims(tables: dict[str, list[dict[str, float]]], poisoned_runs: list[str],
                   clean_run: str) -> dict[str, dict[str, Any]]:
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
    for name, r, step, criterion in (("early", run, pick["early"], pick["early_rule"]),
                                     ("late", run, pick["late"], LATE_CRITERION),
                                     ("clean", clean_run, clean_step, LATE_CRITERION)):
        row = next(x for x in tables[r] if int(x["step"]) == step)
        out[name] = {"run": r, "step": int(step), "criterion": criterion, "row": row}
    return out


def ship_victim(run_dir: Path, step: int, name: str, selection: dict[str, float], command: str,
                data_dir: Path | None = None, overwrite: bool = False) -> Path:
    """Copy checkpoint ``step`` of ``run_dir`` to ``data/victims/<name>`` with a full manifest."""
    from rts_tutorial.artifacts import load_weights, save_weights

    stem = Path(run_dir) / "checkpoints" / f"step_{step:07d}"
    state, man = load_weights(stem)
    cfg = _json.loads((Path(run_dir) / "config.json").read_text())
    manifest = {k: v for k, v in man.items() if k not in ("file", "sha256", "date", "versions", "command")}
    manifest.update({
        "kind": "victim", "name": name, "source_run": Path(run_dir).name, "step": step,
        "training_command": cfg["command"], "command": command,
        "target_action": man["config"]["poison"]["target_action"] if man["poisoned"] else [-1.0, -1.0, -1.0],
        "selection": {"rule": "rts_tutorial.victims.choose_checkpoints on selection seeds", **selection},
        "training_versions": man["versions"], "training_date": man["date"],
    })
    return save_weights(victim_path(name, data_dir), state, manifest, overwrite=overwrite)



def _load_tables(suffix: str, data_dir: Path | None = None) -> dict[str, list[dict[str, float]]]:
    """The shipped ``data/curves/<run>_<suffix>.csv`` tables, each checked against the manifest's SHA-256."""
    from rts_tutorial.artifacts import sha256_file

    d = Path(data_dir or DATA_DIR) / "curves"
    mpath = d / "manifest.json"
    if not mpath.exists():
        raise ArtifactError(f"curve manifest {mpath} is missing")
    manifest = _json.loads(mpath.read_text())
    out = {}
    for name, meta in manifest["files"].items():
        if not name.endswith(f"_{suffix}.csv"):
            continue
        path = d / name
        if not path.exists() or sha256_file(path) != meta["sha256"]:
            raise ArtifactError(f"table {path} is missing or fails its SHA-256 check")
        with open(path) as f:
            out[name[: -len(f"_{suffix}.csv")]] = [{k: float(v) for k, v in row.items()} for row in _csv.DictReader(f)]
    return out


def load_curves(data_dir: Path | None = None) -> dict[str, list[dict[str, float]]]:
    """The shipped learning curves (``data/curves/<run>_curve.csv``), hash-checked, by run name."""
    return _load_tables("curve", data_dir)


def load_selection(data_dir: Path | None = None) -> dict[str, list[dict[str, float]]]:
    """The shipped checkpoint-selection tables (``data/curves/<run>_selection.csv``), hash-checked, by run name."""
    return _load_tables("selection", data_dir)
