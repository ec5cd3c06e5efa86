"""The hierarchical (cluster) bootstrap: victim -> model seed -> episode.

The episodes behind a pooled number are not independent draws: the episodes of one defender seed
share a dynamics model, and the seeds of one victim share a poisoned policy. A bootstrap that
resamples all episodes as one sample ignores that, and its CI is too narrow whenever the clusters
differ (a defender seed that locks out, a victim whose backdoor is weak). This one resamples each
level with replacement, top down (the victims; within each chosen victim its model seeds; within
each chosen seed its episodes), so the CI carries the spread between victims and between seeds
(Davison & Hinkley 1997, sec. 3.8; Field & Welsh 2007, "Bootstrapping clustered data", JRSS B).
``scipy.stats.bootstrap`` resamples a single level, hence this module.

Data are a *tree*: nested sequences whose leaves are 1-D sequences of per-episode values (a
retention ``return / clean mean``, or a paired difference). The statistic weights every cluster of a
level equally: the mean over victims of the mean over their seeds of the mean over episodes. How
many victims would decide a verdict the CI leaves open: :func:`rts_tutorial.stats.samples_to_decide`
with ``n`` the number of victims (the half-width shrinks as ``1/sqrt(victims)`` when they differ most).

>>> tree = [[[1.0, 1.0], [1.0]], [[3.0, 3.0, 3.0]]]   # two victims: one of two seeds, one of one
>>> tree_mean(tree)
2.0
>>> r = cluster_ci(tree, n_boot=200, seed=0)
>>> r["ci95"][0] >= 1.0 and r["ci95"][1] <= 3.0, r["clusters"]
(True, [2, 3, 6])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Union

import numpy as np

from rts_tutorial.errors import bad_value

__all__ = ["Tree", "tree_mean", "cluster_bootstrap", "cluster_ci", "difference_ci"]

#: Nested sequences of per-episode values: ``[victim][model seed][episode]`` (any depth >= 1).
Tree = Union[Sequence["Tree"], Sequence[float], np.ndarray]


def _is_leaf(node: Any) -> bool:
    if isinstance(node, np.ndarray):
        return node.ndim == 1
    return (
        isinstance(node, Sequence)
        and not isinstance(node, (str, bytes))
        and len(node) > 0
        and all(isinstance(x, (int, float, np.number)) and not isinstance(x, bool) for x in node)
    )


def _check(node: Any, depth: int = 0) -> int:
    """The depth of a well-formed tree (every leaf at the same depth, nothing empty, every value finite)."""
    if _is_leaf(node):
        values = np.asarray(node, dtype=np.float64)
        if values.size == 0 or not np.all(np.isfinite(values)):
            raise bad_value("tree", f"a leaf of {values.size} values", "non-empty leaves of finite numbers")
        return depth + 1
    if not isinstance(node, Sequence) or isinstance(node, (str, bytes)) or len(node) == 0:
        raise bad_value("tree", type(node).__name__, "nested non-empty sequences of numbers")
    depths = {_check(child, depth + 1) for child in node}
    if len(depths) != 1:
        raise bad_value("tree", f"leaves at depths {sorted(depths)}", "every leaf at the same depth")
    return depths.pop()


def tree_mean(tree: Tree) -> float:
    """The statistic: the mean of the children's means, at every level (each cluster weighs the same).

    :param tree: the data (see the module docstring).
    """
    if _is_leaf(tree):
        return float(np.mean(np.asarray(tree, dtype=np.float64)))
    return float(np.mean([tree_mean(child) for child in tree]))


def _resampled(node: Any, n_boot: int, slots: int, rng: np.random.Generator) -> np.ndarray:
    """``(n_boot, slots)`` resampled means of ``node``, every slot an independent resample of it."""
    if _is_leaf(node):
        values = np.asarray(node, dtype=np.float64)
        picks = rng.integers(0, values.size, size=(n_boot, slots, values.size))
        return values[picks].mean(axis=2)
    m = len(node)
    draws = slots * m  # each slot draws m children with replacement
    inner = np.stack([_resampled(child, n_boot, draws, rng) for child in node])  # (m, n_boot, draws)
    which = rng.integers(0, m, size=(n_boot, draws))
    chosen = np.take_along_axis(inner, which[None], axis=0)[0]  # (n_boot, draws)
    return chosen.reshape(n_boot, slots, m).mean(axis=2)


def cluster_bootstrap(tree: Tree, n_boot: int = 2000, seed: int = 0) -> np.ndarray:
    """``n_boot`` bootstrap replicates of :func:`tree_mean`, resampling every level (see the module docstring).

    :param tree: the data.
    :param n_boot: replicates.
    :param seed: seeds the resampling.
    """
    _check(tree)
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 2:
        raise bad_value("n_boot", n_boot, "an integer >= 2")
    return _resampled(tree, int(n_boot), 1, np.random.default_rng(seed))[:, 0]


def _sizes(tree: Any) -> list[int]:
    """Clusters per level, totalled: ``[victims, model seeds, episodes]`` for a depth-3 tree."""
    if _is_leaf(tree):
        return [len(tree)]
    below = [_sizes(child) for child in tree]
    return [len(tree), *(int(sum(b[k] for b in below)) for k in range(len(below[0])))]


def cluster_ci(tree: Tree, n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """The statistic, its percentile 95% CI under the hierarchical bootstrap, and the clusters behind it.

    :param tree: the data.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the resampling.
    :return: ``{"mean", "ci95", "clusters"}``; ``clusters`` counts the units of each level, top first
        (e.g. ``[5, 25, 250]``: victims, model seeds, episodes).
    """
    reps = cluster_bootstrap(tree, n_boot, seed)
    lo, hi = np.percentile(reps, [2.5, 97.5])
    return {"mean": tree_mean(tree), "ci95": [float(lo), float(hi)], "clusters": _sizes(tree)}


def difference_ci(a: Tree, b: Tree, n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """``tree_mean(a) - tree_mean(b)`` for two *independent* groups (e.g. poisoned victims vs clean controls).

    Each group is resampled on its own (:func:`cluster_bootstrap`, different streams); the CI is the
    percentile interval of the replicates' differences.

    :param a: the first group's tree.
    :param b: the second group's tree.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the resampling (``b`` uses ``seed + 1``).
    :return: ``{"mean", "ci95", "clusters"}`` (``clusters`` is ``[a's, b's]``).
    """
    reps = cluster_bootstrap(a, n_boot, seed) - cluster_bootstrap(b, n_boot, seed + 1)
    lo, hi = np.percentile(reps, [2.5, 97.5])
    return {"mean": tree_mean(a) - tree_mean(b), "ci95": [float(lo), float(hi)], "clusters": [_sizes(a), _sizes(b)]}
