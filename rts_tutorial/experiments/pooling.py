"""Pooling: episodes' counts and scores added up, in order. One function, :func:`pooled`, for every study.

A :class:`Pool` holds what a batch of episodes produced: the returns and lengths (one per episode,
in order), step counts (attacked, flagged ...) and the distance scores. A cell's result is a pool
(:class:`~rts_tutorial.experiments.cells.CellResult` adds the cell); pooling cells (a condition's
model seeds, say) concatenates their lists and adds their counts, in the order given, so everything
computed from a pool (means, bootstrap CIs) depends on the grid's order only. A condition pooled over model
seeds is split back by seed for its CI (:func:`by_model_seed`, :func:`seed_clustered`).

>>> a = Pool(returns=[1.0], lengths=[10], triggered=2, steps=10)
>>> p = pooled([a, Pool(returns=[3.0], lengths=[5], flagged=1, steps=5)])
>>> p.returns, p.steps, p.flagged, p.n
([1.0, 3.0], 15, 1, 2)
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from rts_tutorial.cluster_bootstrap import cluster_ci
from rts_tutorial.counts import StepCounts

__all__ = ["Pool", "pooled", "episode_pool", "rate", "by_model_seed", "seed_clustered"]


@dataclass
class Pool(StepCounts):
    """Episodes' returns and lengths, with their step counts (:class:`~rts_tutorial.counts.StepCounts`) added
    up (picklable, for worker processes).

    :param returns: the episodes' returns, in order.
    :param lengths: their lengths.
    :param steps: every step.
    """

    returns: list[float] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)
    steps: int = 0

    @property
    def n(self) -> int:
        """How many episodes."""
        return len(self.returns)


_FIELDS = tuple(f.name for f in fields(Pool))
_COUNTS = tuple(f.name for f in fields(StepCounts))
_LISTS = frozenset(name for name in _FIELDS if isinstance(getattr(Pool(), name), list))


def pooled(results: Iterable[Pool]) -> Pool:
    """One pool of ``results`` (pools, or cell results): lists concatenated and counts added, in order.

    :param results: what to pool.
    """
    results = list(results)
    out: dict[str, Any] = {}
    for name in _FIELDS:
        values = [getattr(r, name) for r in results]
        out[name] = [x for v in values for x in v] if name in _LISTS else sum(values)
    return Pool(**out)


def episode_pool(result: Any) -> Pool:
    """One episode as a pool.

    :param result: an :class:`~rts_tutorial.episodes.EpisodeResult`.
    """
    counts = {name: copy.copy(getattr(result, name)) for name in _COUNTS}  # lists copied, counts as they are
    return Pool(returns=[result.ret], lengths=[result.length], steps=result.length, **counts)


def rate(num: int, den: int) -> float | None:
    """``num / den``, or ``None`` without a denominator (a rate over no steps).

    :param num: the count.
    :param den: what it is counted among.
    """
    return num / den if den else None


def by_model_seed(results: Sequence[Pool], values: Sequence[float]) -> list[list[float]]:
    """Pooled per-episode ``values`` of ``results`` split back into one leaf per cell (a model seed), in order.

    :param results: the cells the values were pooled from (:func:`pooled` order).
    :param values: one value per episode, in that order (a return, or a paired difference).
    """
    leaves, start = [], 0
    for r in results:
        leaves.append([float(v) for v in values[start : start + r.n]])
        start += r.n
    if start != len(values):
        raise ValueError(f"{len(values)} values for {start} episodes")
    return leaves


def seed_clustered(out: dict[str, Any], tree: list[list[float]], seed: int) -> dict[str, Any]:
    """``out`` with its ``ci95`` from the model seed -> episode bootstrap when it pools several seeds.

    The episodes of one defender seed share a dynamics model, so pooling 50 episodes of 5 seeds as one
    sample gives too narrow a CI (:mod:`rts_tutorial.cluster_bootstrap`). The one-level interval is kept
    as ``ci95_episodes``; ``clusters`` says what was resampled (``[model seeds, episodes]``).

    :param out: a return cell or paired difference with ``ci95``.
    :param tree: its values per model seed (:func:`by_model_seed`).
    :param seed: seeds the bootstrap.
    """
    if len(tree) < 2:
        return out
    out["ci95_episodes"] = out["ci95"]
    hier = cluster_ci(tree, seed=seed)
    out["ci95"], out["clusters"] = hier["ci95"], hier["clusters"]
    return out
