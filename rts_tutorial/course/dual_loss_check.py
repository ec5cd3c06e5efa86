"""Notebook 02's implement-it-yourself check: compare a student's dual-objective loss with the package's.

The reference is :func:`rts_tutorial.defence.dynamics.dual_loss`,
``MSE(T(s, a), s') + lam * MSE(pi(T(s, a)), pi(s'))`` with ``pi`` frozen but differentiated through.
:func:`check_dual_loss` calls the candidate on fixed inputs (a seeded random dynamics model and
batch, several values of ``lam``) and compares both the loss **value** and its **gradient** with
respect to the model's parameters: a loss with the right value whose action term does not reach
``T`` (the prediction detached before ``pi``) is rejected too. A candidate that still raises
``NotImplementedError`` is reported as not implemented yet, never as an error, so an unfilled
notebook still runs.

>>> from rts_tutorial.defence.dynamics import dual_loss
>>> check_dual_loss(dual_loss).passed
True
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from rts_tutorial.defence.dynamics import DynamicsModel, dual_loss
from rts_tutorial.policy import Policy

__all__ = ["LossCheck", "check_dual_loss"]

#: What to do when the skeleton is still unfilled.
TODO = (
    "not implemented yet: fill in my_dual_loss (replace the `raise NotImplementedError` with the loss "
    "written above: state MSE + lam * action MSE, the action term through the frozen policy), then run "
    "this cell again."
)


@dataclass(frozen=True)
class LossCheck:
    """The outcome of :func:`check_dual_loss`.

    :param implemented: ``False`` while the candidate raises ``NotImplementedError``.
    :param passed: value and gradient match the package's loss at every ``lam`` tried.
    :param message: what was found, and what to do next; ``str(check)`` is this message.
    """

    implemented: bool
    passed: bool
    message: str

    def __str__(self) -> str:
        return self.message


def _fixed_inputs(
    policy: Policy | None, batch: int, seed: int
) -> tuple[Policy, DynamicsModel, tuple[torch.Tensor, ...]]:
    """A policy (the given one or a seeded random one), a seeded random model and batch; global RNG untouched."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        if policy is None:
            policy = Policy(11, 3, (32, 32), -np.ones(3), np.ones(3))
        obs_dim, act_dim = policy.obs_dim, policy.act_dim
        model = DynamicsModel(obs_dim, act_dim, (32, 32), normalize=False, predict_delta=True)
        s = torch.randn(batch, obs_dim)
        a = torch.rand(batch, act_dim) * 2 - 1
        s2 = s + 0.1 * torch.randn(batch, obs_dim)
    return policy, model, (s, a, s2)


def _diagnose(value: float, model: DynamicsModel, policy: Policy, batch: tuple[torch.Tensor, ...], lam: float) -> str:
    """Name the likely mistake when the candidate's value is wrong."""
    s, a, s2 = batch
    with torch.no_grad():
        pred = model(s, a)
        ds, da = pred - s2, policy(pred) - policy(s2)
        state, action = float((ds**2).mean()), float((da**2).mean())
        norms = float(ds.norm(dim=1).mean()) + lam * float(da.norm(dim=1).mean())
    known = {
        "the state term alone: the action term is missing": state,
        "lam on the state term instead of the action term": lam * state + action,
        "sums of squares instead of means (use .mean() over batch and dimensions, i.e. MSE)": float((ds**2).sum())
        + lam * float((da**2).sum()),
        "the paper's (unsquared) L2 norms; the course's loss uses the per-dimension MSE of both terms": norms,
        "the state term minus the action term (wrong sign)": state - lam * action,
    }
    for what, v in known.items():
        if np.isclose(value, v, rtol=1e-4, atol=1e-7) and not np.isclose(value, state + lam * action, rtol=1e-4):
            return f"your loss looks like {what}."
    return "compare your code with the formula term by term: MSE(T(s,a), s') + lam * MSE(pi(T(s,a)), pi(s'))."


def _check_at(
    candidate: Callable[..., Any], model: Any, policy: Policy, data: tuple, lam: float, rtol: float
) -> LossCheck | None:
    """The verdict on ``candidate`` at one ``lam``: a failing :class:`LossCheck`, or ``None`` when it matches."""
    ref_model, cand_model = copy.deepcopy(model), copy.deepcopy(model)
    ref = dual_loss(ref_model, policy, *data, lam)[0]
    ref.backward()
    try:
        out = candidate(cand_model, policy, *(x.clone() for x in data), lam)
    except NotImplementedError:
        return LossCheck(False, False, TODO)
    except Exception as exc:  # noqa: BLE001 - any error is feedback for the student
        return LossCheck(True, False, f"failed: calling your loss raised {type(exc).__name__}: {exc}")
    if isinstance(out, (tuple, list)):
        out = out[0] if out else None
    if not isinstance(out, torch.Tensor) or out.numel() != 1:
        shape = f" of shape {tuple(out.shape)}" if isinstance(out, torch.Tensor) else ""
        return LossCheck(
            True, False, f"failed: return the total loss as a scalar torch tensor, not {type(out).__name__}{shape}."
        )
    value = float(out.detach())
    if not np.isclose(value, float(ref.detach()), rtol=rtol, atol=1e-7):
        hint = _diagnose(value, model, policy, data, lam)
        expected = float(ref.detach())
        return LossCheck(
            True, False, f"failed at lam={lam:g}: your loss is {value:.6g}, expected {expected:.6g}; {hint}"
        )
    if not out.requires_grad:
        return LossCheck(
            True,
            False,
            "failed: the value is right but it carries no gradient (computed under "
            "torch.no_grad(), or via .item() / numpy?); training needs a loss that backpropagates into T.",
        )
    out.reshape(()).backward()
    for (name, p_ref), p_c in zip(ref_model.named_parameters(), cand_model.parameters()):
        g = torch.zeros_like(p_c) if p_c.grad is None else p_c.grad
        if not torch.allclose(g, p_ref.grad, rtol=rtol, atol=1e-7):
            return LossCheck(
                True,
                False,
                f"failed at lam={lam:g}: the value is right but the gradient for {name} is not; "
                "the action term must reach T through pi: do not detach T(s, a) before passing it to pi.",
            )
    return None


def check_dual_loss(
    candidate: Callable[..., Any],
    policy: Policy | None = None,
    lams: Sequence[float] = (0.0, 0.5, 1.0, 4.0),
    batch: int = 64,
    seed: int = 0,
    rtol: float = 1e-4,
) -> LossCheck:
    """Compare ``candidate(model, policy, s, a, s2, lam)`` with :func:`~rts_tutorial.defence.dynamics.dual_loss`.

    :param candidate: the loss to check; it returns the total loss as a scalar tensor, or a tuple
        whose first element is (as the package's ``dual_loss`` does).
    :param policy: the frozen victim to differentiate through (``None``: a seeded random actor with
        Hopper's sizes). Its parameters are frozen during the check and their flags restored after.
    :param lams: the weights of the action term tried; a candidate must match at every one.
    :param batch: the batch size of the fixed inputs.
    :param seed: seeds the fixed model and batch (the caller's torch RNG is left untouched).
    :param rtol: relative tolerance on the value and on each parameter's gradient.
    :return: a :class:`LossCheck`; print it for the verdict and what to do next.
    """
    policy, model, data = _fixed_inputs(policy, batch, seed)
    flags = [p.requires_grad for p in policy.parameters()]
    for p in policy.parameters():
        p.requires_grad_(False)
    try:
        for lam in lams:
            failure = _check_at(candidate, model, policy, data, lam, rtol)
            if failure is not None:
                return failure
    finally:
        for p, f in zip(policy.parameters(), flags):
            p.requires_grad_(f)
    return LossCheck(
        True,
        True,
        f"passed: value and gradient match rts_tutorial.defence.dynamics.dual_loss "
        f"at lam in {tuple(float(x) for x in lams)}.",
    )
