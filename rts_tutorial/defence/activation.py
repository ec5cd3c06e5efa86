"""The activation baseline: a detector on the victim policy's own activations, and its shipped artifact.

After Vyas, Hicks & Mavroudis, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation
Space" (2024, arXiv:2407.15168), a defence of another family than RTS: a detector trained on clean samples
only, watching the policy network's activations, which differ when a trigger is present however well the
trigger blends into the observations. Here (:class:`ActivationDetector`): a Gaussian fitted to the victim's
last-hidden-layer activations on its clean training states (covariance shrunk towards a multiple of the
identity, :func:`fit_activation_gaussian`); the score is the squared Mahalanobis distance, its threshold
calibrated at the RTS defenders' rates on the calibration transitions' arriving observations; a flagged
observation is replaced by the last accepted one (:class:`ActivationScreen`, as box + hold), so what it adds
over box + hold is its detection. Vyas et al. use lightweight classifiers on several layers of a PPO
network in Atari; the Gaussian on one layer is the simplest member of that family (one-class, no triggers
needed).

Shipped as ``defenders/activation/<agent>`` (``train-baselines --fit activation``): the mean and whitening
matrix, the thresholds, the victim's box and reset stand-in, and the victim's SHA-256 (loading refuses
another victim).

Assumes a trigger moves the activations off the clean manifold. An attacker who knows the detector picks a
trigger (or poisons with a penalty) whose activations stay typical; a frozen or replayed sensor, whose
observations are all clean-looking, passes it by construction, since it does not look at time at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rts_tutorial.artifacts import DATA_DIR, load_weights
from rts_tutorial.config import DefenderConfig
from rts_tutorial.defence.data import Transitions
from rts_tutorial.defence.operating_point import OperatingPointLike
from rts_tutorial.defence.rts import Decision, Defence, Recovery, Screen
from rts_tutorial.defence.store import calibrate_rules, load_defender_manifest, score_defence
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.experiment_config import BaselineConfig
from rts_tutorial.policy import Policy

__all__ = [
    "fit_activation_gaussian",
    "ActivationDetector",
    "ActivationScreen",
    "activation_stem",
    "activation_fields",
    "ActivationBundle",
    "load_activation",
]


def fit_activation_gaussian(activations: np.ndarray, shrinkage: float) -> tuple[np.ndarray, np.ndarray]:
    """The clean activations' mean and whitening matrix ``W`` (``||(h - mean) W||^2`` is the squared
    Mahalanobis distance), the covariance shrunk towards ``trace / d`` times the identity.

    :param activations: ``(n, d)`` clean activations (finite).
    :param shrinkage: the weight of the identity target, in ``(0, 1]`` (dead units have no variance: > 0 keeps
        the covariance invertible).

    >>> rng = np.random.default_rng(0)
    >>> mean, w = fit_activation_gaussian(rng.normal(size=(4000, 3)) * [1.0, 2.0, 4.0], 1e-6)
    >>> np.round(np.diag(w.T @ np.diag([1.0, 4.0, 16.0]) @ w), 1).tolist()
    [1.0, 1.0, 1.0]
    """
    h = np.asarray(activations, dtype=np.float64)
    if h.ndim != 2 or len(h) < 2 or not np.all(np.isfinite(h)):
        raise bad_value("activations", getattr(h, "shape", None), "two or more finite rows (n, d)")
    if not 0.0 < shrinkage <= 1.0:
        raise bad_value("shrinkage", shrinkage, "a weight in (0, 1]")
    mean = h.mean(0)
    cov = np.cov(h, rowvar=False).reshape(h.shape[1], h.shape[1])
    scale = max(float(np.trace(cov)) / h.shape[1], 1e-12)
    cov = (1.0 - shrinkage) * cov + shrinkage * scale * np.eye(h.shape[1])
    values, vectors = np.linalg.eigh(cov)
    return mean, vectors / np.sqrt(values)


class ActivationDetector:
    """The activation baseline's detector and its (hold) prediction.

    :param policy: the victim whose activations are watched (:meth:`~rts_tutorial.policy.Policy.activations`).
    :param mean: the clean activations' mean ``(d,)``.
    :param whitener: ``W`` of :func:`fit_activation_gaussian` ``(d, d)``.
    """

    def __init__(self, policy: Policy, mean: np.ndarray, whitener: np.ndarray) -> None:
        self.policy = policy
        self.mean, self.whitener = np.asarray(mean, dtype=np.float64), np.asarray(whitener, dtype=np.float64)
        width = policy.hidden[-1] if policy.hidden else policy.obs_dim
        if self.mean.shape != (width,) or self.whitener.shape != (width, width):
            raise bad_value(
                "mean/whitener shapes", (self.mean.shape, self.whitener.shape), f"({width},) and ({width}, {width})"
            )
        if not (np.all(np.isfinite(self.mean)) and np.all(np.isfinite(self.whitener))):
            raise bad_value("mean/whitener", "non-finite values", "a finite Gaussian")
        self.obs_dim, self.act_dim = int(policy.obs_dim), int(policy.act_dim)

    def predict(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``s`` (a copy): on a flag the agent acts on the last accepted observation.

        :param s: states ``(n, obs_dim)``.
        :param a: actions (unused).
        """
        return np.array(s, dtype=np.float64)

    def score(self, obs: np.ndarray) -> np.ndarray:
        """The squared Mahalanobis distance of the policy's activations on each row; ``inf`` where the row or
        its activations are not finite (so a broken observation is always flagged).

        :param obs: observations ``(n, obs_dim)``.
        """
        obs = np.asarray(obs, dtype=np.float64)
        finite = np.isfinite(obs).all(axis=1)
        h = self.policy.activations(np.where(finite[:, None], obs, 0.0))
        with np.errstate(over="ignore", invalid="ignore"):
            z = (h - self.mean) @ self.whitener
            out = np.sum(z * z, axis=1)
        return np.where(finite & np.isfinite(out), out, np.inf)


class ActivationScreen(Screen):
    """Flag a row when it leaves the box, is not finite, or its activation score exceeds the threshold;
    the agent then acts on the last accepted observation (on the first step: the reset stand-in).

    ``defence.threshold`` is a threshold on :meth:`ActivationDetector.score`; ``Decision.distance``
    carries the score. No prediction enters the test, so the ``resync`` rule is not defined for it.
    """

    def __init__(self, defence: Defence) -> None:
        if defence.recovery.rule != "paper":
            raise bad_value("recovery", defence.recovery.rule, "'paper' for the activation baseline")
        super().__init__(defence)

    def _screen(self, seen: np.ndarray, stand_in: np.ndarray) -> Decision:
        score = self.defence.model.score(seen)
        ok = self.plausible(seen) & (score <= self.defence.threshold)
        acted = np.where(ok[:, None], seen, stand_in)
        return Decision(acted, ~ok, score, np.zeros(len(seen), dtype=bool))

    def start(self, seen: np.ndarray) -> Decision:
        super().start(seen)
        decision = self._screen(seen, np.broadcast_to(self.defence.initial_state, seen.shape))
        self.x = decision.acted
        return decision

    def step(self, seen: np.ndarray, actions: np.ndarray, prediction: np.ndarray | None = None) -> Decision:
        if self.x is None:
            raise RuntimeError("Screen.step called before start")
        decision = self._screen(seen, self.x)
        self.x = decision.acted
        return decision


def activation_stem(agent: str, data_dir: Path | None = None) -> Path:
    """Path stem of a shipped activation detector: ``defenders/activation/<agent>``.

    :param agent: the victim.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return Path(data_dir or DATA_DIR) / "defenders" / "activation" / agent


def activation_fields(
    agent: str,
    policy: Policy,
    victim_sha256: str,
    data: dict[str, Transitions],
    cfg: DefenderConfig,
    bcfg: BaselineConfig,
    data_dir: Path | None,
) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Fit the activation detector of one victim and calibrate its thresholds.

    :param agent: the victim.
    :param policy: its actor.
    :param victim_sha256: its weights' SHA-256 (recorded; loading refuses another victim).
    :param data: its ``train`` and ``calibration`` transitions.
    :param cfg: the rates and default rule.
    :param bcfg: the shrinkage.
    :param data_dir: where its RTS defenders are (the box and reset stand-in are theirs).
    :return: the artifact's tensors and its manifest fields.
    """
    mean, whitener = fit_activation_gaussian(policy.activations(data["train"].s), bcfg.activation_shrinkage)
    detector = ActivationDetector(policy, mean, whitener)
    scores = detector.score(data["calibration"].s2)
    thresholds = calibrate_rules(scores, cfg.rates)
    rts = load_defender_manifest(agent, "single", 0, data_dir, "modern")
    tensors = {"mean": torch.as_tensor(mean), "whitener": torch.as_tensor(whitener)}
    return tensors, {
        "kind": "activation_defender",
        "agent": agent,
        "victim_sha256": victim_sha256,
        "layer": "last hidden (after its ReLU)",
        "shrinkage": bcfg.activation_shrinkage,
        "fit_states": len(data["train"]),
        "default_rule": cfg.default_rule,
        "threshold": thresholds[cfg.default_rule],
        "thresholds": thresholds,
        "calibration_fpr_at_threshold": {r: float(np.mean(scores > h)) for r, h in thresholds.items()},
        "calibration_transitions": len(data["calibration"]),
        "box_low": rts["box_low"],
        "box_high": rts["box_high"],
        "initial_state": rts["initial_state"],
    }


@dataclass
class ActivationBundle:
    """A loaded activation detector: the detector and its manifest.

    :param model: the detector (around the victim's actor).
    :param manifest: its manifest.
    """

    model: ActivationDetector
    manifest: dict[str, Any]

    def defence(self, point: OperatingPointLike = None, recovery: Recovery | None = None) -> Defence:
        """The activation defender at a calibrated operating point (its threshold is on the score).

        :param point: ``default`` or ``fpr=<rate>``.
        :param recovery: the recovery rule (``paper`` only: the last accepted observation).
        """
        return score_defence(self.model, self.manifest, ActivationScreen, point, recovery, "activation baseline")


def load_activation(agent: str, data_dir: Path | None = None) -> ActivationBundle:
    """A shipped activation detector, hash-checked, around the victim it was fitted on.

    :param agent: the victim.
    :param data_dir: where the detector is (default: the package's ``data/``; a retrained run's directory
        holds defenders only, so the victim always comes from the package's ``data/``).
    """
    from rts_tutorial.victim.store import load_victim

    stem = activation_stem(agent, data_dir)
    tensors, manifest = load_weights(stem, "activation_defender", Path(data_dir or DATA_DIR))
    policy, victim = load_victim(agent)
    if victim["sha256"] != manifest["victim_sha256"]:
        raise ArtifactError(f"{stem}.json was fitted on another {agent} victim; refit it (train-baselines)")
    return ActivationBundle(ActivationDetector(policy, tensors["mean"].numpy(), tensors["whitener"].numpy()), manifest)
