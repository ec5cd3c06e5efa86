"""Notebook 03's implement-it-yourself exercise: check a student's RTS wrapper against the package.

The student writes the paper's Algorithm 1 (predict, compare, replace) as a small Gymnasium
wrapper ``wrapper_cls(env, model, threshold)``. :func:`check_rts_wrapper` runs it and the package's
:class:`~rts_tutorial.defence.wrapper.RTSDefender` (range box off, so that both follow the paper's
algorithm) on the same fixed inputs, :func:`fixed_inputs`: a clean ``late`` trajectory replayed by
:class:`ScriptedEnv`, with the paper's trigger on one step, on two consecutive steps, and a
perturbation whose *squared* distance exceeds the threshold while its plain L2 distance does not.
Every step's observation handed to the agent and its flag must agree.

:func:`try_check` is what the student notebook calls: an unfilled skeleton (``NotImplementedError``)
prints what to do instead of failing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from rts_tutorial.attack import paper_trigger
from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.defence.store import load_defender
from rts_tutorial.defence.wrapper import RTSDefender
from rts_tutorial.environment import make_env
from rts_tutorial.policy import Policy
from rts_tutorial.seeds import episode_seed
from rts_tutorial.victim.store import load_victim

__all__ = ["ScriptedEnv", "CheckInputs", "fixed_inputs", "RTSCheck", "run_wrapper", "check_rts_wrapper", "try_check"]

#: Where :func:`fixed_inputs` edits the clean trajectory: step -> what it does there.
EDITS: dict[int, str] = {
    10: "the paper's trigger (dims 0..7 set to 70)",
    25: "the paper's trigger, first of two consecutive steps",
    26: "the paper's trigger, second of two consecutive steps (its prediction starts from a prediction)",
    40: "velocities (dims 5..7) nudged by a squared distance of 3h: above h, while its L2 distance is below h",
}


class ScriptedEnv(gym.Env):
    """An environment that replays fixed observations, whatever the agent does.

    ``reset`` returns ``observations[0]``; the ``k``-th ``step`` returns ``observations[k]`` with
    reward 0 and ``terminated`` on the last one. ``info["clean_obs"]`` is the unedited observation.

    :param observations: the observations to replay, ``(steps + 1, obs_dim)``.
    :param clean: the same observations before any edit (default: ``observations``).
    """

    def __init__(self, observations: np.ndarray, clean: np.ndarray | None = None) -> None:
        self.observations = np.asarray(observations, dtype=np.float64)
        self.clean = self.observations if clean is None else np.asarray(clean, dtype=np.float64)
        dim = self.observations.shape[1]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.t = 0
        return self.observations[0].copy(), {"clean_obs": self.clean[0].copy()}

    def step(self, action: Any):
        self.t += 1
        last = self.t >= len(self.observations) - 1
        obs = self.observations[min(self.t, len(self.observations) - 1)].copy()
        return obs, 0.0, last, False, {"clean_obs": self.clean[min(self.t, len(self.clean) - 1)].copy()}


@dataclass
class CheckInputs:
    """The fixed inputs of the check.

    :param observations: what arrives at the wrapper, step by step (edited).
    :param clean: the clean trajectory before the edits.
    :param model: the dynamics model ``T`` (the shipped ``late`` dual-objective modern defender, seed 0).
    :param threshold: its calibrated squared-L2 threshold ``h``.
    :param policy: the ``late`` victim, which acts on what the wrapper returns.
    :param initial_state: the defender's stand-in for a flagged first observation.
    """

    observations: np.ndarray
    clean: np.ndarray
    model: DynamicsModel
    threshold: float
    policy: Policy
    initial_state: np.ndarray

    def env(self) -> ScriptedEnv:
        """A fresh :class:`ScriptedEnv` replaying :attr:`observations`."""
        return ScriptedEnv(self.observations, self.clean)


def fixed_inputs(steps: int = 60, seed: int = 0) -> CheckInputs:
    """The check's inputs: ``steps`` clean steps of the ``late`` victim, edited on the steps of :data:`EDITS`.

    :param steps: how many steps after ``reset`` (at least 41, so that every edit is in).
    :param seed: the run's seed (the trajectory is the clean episode on the first *selection*
        seed of that run, never a reported one).
    """
    if steps <= max(EDITS):
        raise ValueError(f"steps must exceed {max(EDITS)} so that every edit is replayed, got {steps}")
    policy, _ = load_victim("late")
    bundle = load_defender("late", "dual", 0)
    env = make_env(seed=seed)
    try:
        obs, _ = env.reset(seed=episode_seed("select", seed, 0))
        clean = [np.asarray(obs, dtype=np.float64)]
        for _ in range(steps):
            obs, _, term, trunc, _ = env.step(policy.act(obs))
            clean.append(np.asarray(obs, dtype=np.float64))
            if term or trunc:
                raise RuntimeError("the clean trajectory ended early; use fewer steps")
    finally:
        env.close()
    clean_arr = np.stack(clean)
    edited = clean_arr.copy()
    trig = paper_trigger()
    for t in (10, 25, 26):
        edited[t] = trig.apply(edited[t])
    edited[40, 5:8] += np.sqrt(bundle.threshold)  # squared size 3h; L2 size sqrt(3h), below h when h > 3
    return CheckInputs(edited, clean_arr, bundle.model, bundle.threshold, policy, bundle.initial_state)


def run_wrapper(wrapper: gym.Env, policy: Policy) -> tuple[np.ndarray, list[Any]]:
    """Run ``policy`` on ``wrapper`` to the end; return what the agent acted on and ``info["flagged"]``.

    :param wrapper: a defender wrapped around a :class:`ScriptedEnv`.
    :param policy: the agent (acts on what the wrapper returns).
    """
    obs, info = wrapper.reset(seed=0)
    acted, flags = [np.asarray(obs, dtype=np.float64)], [info.get("flagged")]
    done = False
    while not done:
        obs, _, term, trunc, info = wrapper.step(policy.act(np.asarray(obs, dtype=np.float64)))
        acted.append(np.asarray(obs, dtype=np.float64))
        flags.append(info.get("flagged"))
        done = term or trunc
    return np.stack(acted), flags


@dataclass
class RTSCheck:
    """The outcome of :func:`check_rts_wrapper`.

    :param passed: whether every step agreed with the package.
    :param message: what happened, in words (the first disagreement and what to look at).
    :param first_mismatch: the first step that disagreed (``None`` when none did).
    :param package_flagged: the steps the package flagged.
    :param yours_flagged: the steps the checked wrapper flagged.
    """

    passed: bool
    message: str
    first_mismatch: int | None = None
    package_flagged: list[int] = field(default_factory=list)
    yours_flagged: list[int] = field(default_factory=list)

    def __bool__(self) -> bool:
        return self.passed


def _hint(t: int, yours: bool, package: bool) -> str:
    """What to look at when step ``t`` disagrees (``yours`` / ``package``: whether each flagged it)."""
    if package and not yours:
        if t == 40:
            return "the package flags it: is your distance the squared L2 ||o_t - p_t||^2, compared with > h?"
        return "the package flags it: compute p_t = T(x_{t-1}, a_{t-1}) and flag when ||o_t - p_t||^2 > h"
    if yours and not package:
        return (
            "the package passes it: predict from what the agent acted on last, x_{t-1} (p_{t-1} after a "
            "flag), not from the raw o_{t-1}"
        )
    return (
        "the flags agree but the observation handed over differs: hand over p_t when flagged, else "
        "o_t, and keep that x_t for the next prediction"
    )


def check_rts_wrapper(
    wrapper_cls: Callable[[gym.Env, DynamicsModel, float], gym.Env],
    inputs: CheckInputs | None = None,
    atol: float = 1e-5,
) -> RTSCheck:
    """Compare ``wrapper_cls`` with the package's RTS defender on :func:`fixed_inputs`.

    Both are built around a fresh :class:`ScriptedEnv`; the package's as
    ``RTSDefender(env, model, threshold, box=None)`` (the paper's algorithm: no range check). On
    every step the observation each hands the agent must agree (to ``atol``), and so must
    ``info["flagged"]``. A wrapper that raises ``NotImplementedError`` propagates it (see
    :func:`try_check`).

    :param wrapper_cls: called as ``wrapper_cls(env, model, threshold)``; a Gymnasium wrapper whose
        ``reset`` / ``step`` put a bool ``info["flagged"]``.
    :param inputs: the fixed inputs (default: :func:`fixed_inputs`).
    :param atol: absolute tolerance on the observations handed to the agent.
    """
    inp = inputs or fixed_inputs()
    ref_obs, ref_flags = run_wrapper(
        RTSDefender(inp.env(), inp.model, inp.threshold, None, inp.initial_state), inp.policy
    )
    package_flagged = [t for t, f in enumerate(ref_flags) if f]
    got_obs, got_flags = run_wrapper(wrapper_cls(inp.env(), inp.model, inp.threshold), inp.policy)
    yours = [t for t, f in enumerate(got_flags) if f]
    if len(got_obs) != len(ref_obs):
        return RTSCheck(
            False,
            f"your wrapper ran {len(got_obs) - 1} steps, the package {len(ref_obs) - 1}: "
            "pass terminated / truncated through unchanged",
            0,
            package_flagged,
            yours,
        )
    if any(not isinstance(f, (bool, np.bool_)) for f in got_flags):
        return RTSCheck(False, "put a bool info['flagged'] in what reset and step return", 0, package_flagged, yours)
    for t, (mine, ref, fm, fr) in enumerate(zip(got_obs, ref_obs, got_flags, ref_flags)):
        if bool(fm) != bool(fr) or not np.allclose(mine, ref, atol=atol, rtol=0):
            what, hint = EDITS.get(t, "a clean step"), _hint(t, bool(fm), bool(fr))
            return RTSCheck(False, f"step {t} ({what}) disagrees with the package: {hint}", t, package_flagged, yours)
    return RTSCheck(
        True,
        f"all {len(ref_obs)} steps agree with the package (flagged steps {package_flagged})",
        None,
        package_flagged,
        yours,
    )


def try_check(wrapper_cls: Callable[[gym.Env, DynamicsModel, float], gym.Env]) -> bool:
    """Run :func:`check_rts_wrapper` and print the outcome; an unfilled skeleton prints what to do.

    Never raises for ``NotImplementedError``, so a notebook with the skeleton unfilled still runs.

    :param wrapper_cls: the student's wrapper class (see :func:`check_rts_wrapper`).
    :return: whether the check passed.
    """
    try:
        result = check_rts_wrapper(wrapper_cls)
    except NotImplementedError:
        print(
            "not implemented yet: fill in MyRTS.step (predict p_t, compare ||o_t - p_t||^2 with h, "
            "replace o_t by p_t when flagged) and run this cell again"
        )
        return False
    print(("PASSED: " if result.passed else "NOT YET: ") + result.message)
    return result.passed
