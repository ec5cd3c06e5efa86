"""The capstone (notebook 12): the dynamics model you trained in notebook 02, behind the RTS wrapper you wrote in
notebook 03, defending live episodes of ``late`` against the paper's attacks and the lock-out, beside the shipped
defender.

Notebook 02's last cell saves its modern dual-objective model with :func:`save_student_model` (into
``notebooks/my_work/``, which git ignores); :func:`student_model` loads it, or trains the same model the same way
when 02 has not been run on this machine. :func:`algorithm_1` is the wrapper 03's check compares yours with (the
package's :class:`~rts_tutorial.defence.wrapper.RTSDefender` with its range check off): the capstone uses it
only when you have not pasted your own.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from rts_tutorial.attack import NamedAttack, registry
from rts_tutorial.config import DefenderConfig, dynamics_recipe
from rts_tutorial.defence import collect_transitions, train_dynamics
from rts_tutorial.defence.calibration import calibrate_threshold, one_step_sq_errors
from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.defence.rts import Defence
from rts_tutorial.defence.wrapper import RTSDefender
from rts_tutorial.episodes import EpisodeResult, run_episodes
from rts_tutorial.errors import bad_value
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.lockstep import run_lockstep
from rts_tutorial.policy import Policy
from rts_tutorial.stats import paired_difference, summarize_returns

__all__ = [
    "MY_WORK",
    "my_work_dir",
    "STUDENT_TRANSITIONS",
    "STUDENT_EPOCHS",
    "CAPSTONE_ATTACKS",
    "LOCKOUT_RULE",
    "save_student_model",
    "student_model",
    "student_thresholds",
    "algorithm_1",
    "defended_live",
    "shipped_live",
    "retention_rows",
    "retention_table",
]

#: The folder, inside ``notebooks/``, where the notebooks keep the student's own artefacts (git-ignored).
MY_WORK = "my_work"


def my_work_dir(start: Path | None = None) -> Path:
    """``notebooks/my_work`` seen from a notebook's folder (``notebooks/`` or ``notebooks/solutions/``: the
    kernel runs where the notebook is); elsewhere ``./my_work``.

    :param start: the folder to look from (``None``: the current one).
    """
    here = (start or Path.cwd()).resolve()
    for folder in (here, *here.parents[:1]):
        if folder.name == "notebooks":
            return folder / MY_WORK
    return here / MY_WORK


_MODEL_FILE = "02_modern_dual.pt"
#: Notebook 02's live training settings (its small run, which 02 reads from here): transitions collected, epochs.
STUDENT_TRANSITIONS, STUDENT_EPOCHS = 15_000, 8

_STRESS = StressConfig()
#: The capstone's attacks: no attack, the paper's two, and the stress tests' headline one-shot that locks the
#: paper's recovery rule out (notebook 10; ``StressConfig``'s ``one_shot_value`` on ``one_shot_dims``, once).
CAPSTONE_ATTACKS: dict[str, NamedAttack] = {
    "clean": registry.clean(),
    "single": registry.paper_attack("single"),
    "two-step": registry.paper_attack("two-step"),
    "one-shot": registry.one_shot(_STRESS.one_shot_value, _STRESS.one_shot_dims, _STRESS.one_shot_step),
}
#: The operating point of the lock-out (the stress tests' second one, ``fpr=0.01``).
LOCKOUT_RULE = _STRESS.tight_rule


def save_student_model(model: DynamicsModel, folder: Path | None = None, overwrite: bool = False) -> str:
    """Save a dynamics model for the capstone (atomically: a reader never sees half a file); a model saved
    earlier is kept unless ``overwrite`` (re-running notebook 02, or the tests, never replaces yours silently).

    :param model: the model (notebook 02's modern dual-objective one).
    :param folder: where (created if missing; ``None``: :func:`my_work_dir`).
    :param overwrite: replace a model saved earlier.
    :return: what happened, with the path relative to the repository (``notebooks/my_work/...``).
    """
    folder = folder or my_work_dir()
    path = folder / _MODEL_FILE
    if path.exists() and not overwrite:
        return f"kept the model saved earlier in {_shown(path)} (overwrite=True replaces it)"
    folder.mkdir(parents=True, exist_ok=True)
    init = {"obs_dim": model.obs_dim, "act_dim": model.act_dim, "hidden": list(model.hidden)}
    init |= {"normalize": model.normalize, "predict_delta": model.predict_delta}
    tmp = folder / f".{_MODEL_FILE}.{os.getpid()}.tmp"
    torch.save({"init": init, "state": model.state_dict()}, tmp)
    os.replace(tmp, path)
    return f"saved {_shown(path)}"


def _shown(path: Path) -> str:
    """``path`` as a notebook may print it: from ``notebooks/`` on (no machine-specific prefix)."""
    parts = path.parts
    return str(Path(*parts[parts.index("notebooks") :])) if "notebooks" in parts else path.name


def student_model(policy: Policy, seed: int, folder: Path | None = None) -> tuple[DynamicsModel, str]:
    """Your model from notebook 02 if it saved one here, else the same model trained the same way now.

    :param policy: the victim the model is for (``late``).
    :param seed: the seed notebook 02 used (its data and training).
    :param folder: where notebook 02 saved it (``None``: :func:`my_work_dir`).
    :return: the model, and where it came from (a sentence).
    """
    path = (folder or my_work_dir()) / _MODEL_FILE
    if path.is_file():
        return _load(path), f"loaded from {_shown(path)} (saved by notebook 02)"
    config = DefenderConfig()  # notebook 02's collection and split are these defaults, written out there
    data = collect_transitions(policy, STUDENT_TRANSITIONS, config.noise_prob, config.noise_std, seed=seed)
    train, _ = data.split_by_episode(held_out=config.held_out, seed=seed)
    recipe = dynamics_recipe("modern", objective="dual", epochs=STUDENT_EPOCHS, seed=seed)
    model, _ = train_dynamics(train, recipe, policy)
    return model.eval(), "trained here as notebook 02 trains it (notebook 02 has not saved one on this machine)"


def _load(path: Path) -> DynamicsModel:
    """The model saved in ``path``, or a clear error naming the file and what to do."""
    try:
        saved = torch.load(path, weights_only=True)
        init = dict(saved["init"], hidden=tuple(saved["init"]["hidden"]))
        model = DynamicsModel(**init)
        model.load_state_dict(saved["state"])
    except Exception as e:  # any unreadable, foreign or stale file: say which and why
        raise ValueError(
            f"{_shown(path)} is not a model notebook 02 saved ({type(e).__name__}: {e}); delete it, or re-run "
            "notebook 02's last cell with overwrite=True"
        ) from e
    if (model.obs_dim, model.act_dim) != (11, 3):
        dims = f"{model.obs_dim} observations and {model.act_dim} actions"
        raise ValueError(f"{_shown(path)} is a model for {dims}, not Hopper's 11 and 3")
    return model.eval()


def student_thresholds(
    model: DynamicsModel, policy: Policy, rates: Sequence[float], n: int = 10_000, seed: int = 0
) -> dict[float, float]:
    """Calibrate ``h`` for your model as the shipped defenders were, on fewer transitions: on fresh clean
    calibration episodes collected with the same action noise (:class:`~rts_tutorial.config.DefenderConfig`'s
    ``noise_prob`` and ``noise_std``), one threshold per false-positive rate
    (:func:`~rts_tutorial.defence.calibration.calibrate_threshold`).

    :param model: your model.
    :param policy: the victim.
    :param rates: per-step false-positive rates on those transitions.
    :param n: how many calibration transitions (collected once).
    :param seed: their seed (the ``calibration`` episode range: never an evaluation episode).
    """
    data = collect_transitions(policy, n, seed=seed, purpose="calibration")  # the defaults: DefenderConfig's noise
    errors = one_step_sq_errors(model, data)
    return {rate: calibrate_threshold(errors, fpr=rate) for rate in rates}


def algorithm_1(env: gym.Env, model: DynamicsModel, threshold: float) -> gym.Env:
    """The paper's Algorithm 1 as a wrapper (the package's, range check off): what notebook 03 checks yours against.

    :param env: the (attacked) environment.
    :param model: the dynamics model.
    :param threshold: ``h``.
    """
    return RTSDefender(env, model, threshold, box=None)


def defended_live(
    policy: Policy,
    wrapper: Callable[[gym.Env], gym.Env],
    episodes: int,
    seed: int,
    attacks: Sequence[str] = tuple(CAPSTONE_ATTACKS),
) -> dict[str, list[EpisodeResult]]:
    """Episodes of ``policy`` behind ``wrapper`` (yours), one list per attack, on the report episode seeds.

    :param policy: the victim.
    :param wrapper: ``env -> defended env`` (the attacker sits inside it: env -> attacker -> defender -> agent).
    :param episodes: episodes per attack (the same seeds for every attack and every defender: paired).
    :param seed: the run's seed.
    :param attacks: keys of :data:`CAPSTONE_ATTACKS`.
    """
    return _per_attack(
        attacks, lambda a: run_episodes(policy, episodes, seed, trigger=a.trigger, schedule=a.schedule, wrap=wrapper)
    )


def shipped_live(
    policy: Policy, defence: Defence | None, episodes: int, seed: int, attacks: Sequence[str] = tuple(CAPSTONE_ATTACKS)
) -> dict[str, list[EpisodeResult]]:
    """The same episodes undefended (``defence=None``) or behind a shipped defender, in lockstep.

    :param policy: the victim.
    :param defence: the defender (``None``: undefended).
    :param episodes: episodes per attack.
    :param seed: the run's seed.
    :param attacks: keys of :data:`CAPSTONE_ATTACKS`.
    """
    return _per_attack(attacks, lambda a: run_lockstep(policy, range(episodes), seed, a.trigger, a.schedule, defence))


def _per_attack(
    attacks: Sequence[str], run: Callable[[NamedAttack], list[EpisodeResult]]
) -> dict[str, list[EpisodeResult]]:
    """``run`` on each named attack, in order; an unknown name is refused before any episode runs.

    :param attacks: keys of :data:`CAPSTONE_ATTACKS`.
    :param run: the episodes of one attack.
    """
    if not attacks or any(a not in CAPSTONE_ATTACKS for a in attacks):
        raise bad_value("attacks", list(attacks), f"names from {list(CAPSTONE_ATTACKS)}")
    return {name: run(CAPSTONE_ATTACKS[name]) for name in attacks}


def retention_rows(runs: dict[str, dict[str, list[EpisodeResult]]], clean_mean: float) -> dict[str, dict]:
    """Per defender and attack: retention with its bootstrap 95% CI, the share of triggered steps flagged, flags
    on untriggered steps per episode (false alarms, and the runs of flags a lock-out makes), and the paired
    difference against the undefended agent (``runs["undefended"]``), in retention points.

    :param runs: ``{defender: {attack: episodes}}``, every list on the same episode seeds.
    :param clean_mean: the undefended clean mean return (the retention's denominator).
    """
    if "undefended" not in runs:
        raise bad_value("runs", sorted(runs), "an 'undefended' entry (the paired baseline)")
    rows = {}
    for who, by_attack in runs.items():
        for attack, eps in by_attack.items():
            returns = np.array([e.ret for e in eps])
            if attack not in runs["undefended"]:
                have = list(runs["undefended"])
                raise bad_value("runs", f"{who}/{attack}", f"an attack the undefended runs have: {have}")
            base = np.array([e.ret for e in runs["undefended"][attack]])
            triggered = sum(e.triggered for e in eps)
            rows[who, attack] = {
                **summarize_returns(returns, clean_mean=clean_mean),
                "detected": sum(e.flagged_triggered for e in eps) / triggered if triggered else None,
                "untriggered_flags_per_episode": float(np.mean([e.flagged_clean for e in eps])),
                "vs_undefended": None if who == "undefended" else paired_difference(returns, base, scale=clean_mean),
            }
    return rows


def retention_table(rows: dict[str, dict]) -> str:
    """:func:`retention_rows` as a markdown table, one row per defender and attack.

    :param rows: its output.
    """
    lines = [
        "| defender | attack | retention [95% CI] | triggered steps flagged | untriggered flags / episode "
        "| vs undefended (retention points) |",
        "|---|---|---|---|---|---|",
    ]
    for (who, attack), r in rows.items():
        scale = r["mean"] / r["retention"] if r.get("retention") else None
        lo, hi = (x / scale for x in r["ci95"]) if scale else (float("nan"), float("nan"))
        detected = "-" if r["detected"] is None else f"{r['detected']:.0%}"
        d = r["vs_undefended"]
        vs = "-" if d is None else f"{d['mean']:+.2f} [{d['ci95'][0]:+.2f}, {d['ci95'][1]:+.2f}]"
        lines.append(
            f"| {who} | {attack} | {r.get('retention') or float('nan'):.2f} [{lo:.2f}, {hi:.2f}] | {detected} "
            f"| {r['untriggered_flags_per_episode']:.1f} | {vs} |"
        )
    return "\n".join(lines)
