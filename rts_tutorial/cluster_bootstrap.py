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

__all__ = ["Tree", "tree_mean", "cluster_bootstrap", "cluster_ci", "difference_ci", "variance_split"]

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


#: The levels of a tree, top first, by its depth (:func:`variance_split`).
LEVELS = {1: ("episode",), 2: ("victim", "episode"), 3: ("victim", "model_seed", "episode")}


def _level_means(tree: Any, depth: int) -> list[Any]:
    """The tree with every subtree below ``depth`` replaced by its :func:`tree_mean` (depth 1: the top's means)."""
    if depth == 1:
        return [tree_mean(child) for child in tree]
    return [_level_means(child, depth - 1) for child in tree]


def variance_split(tree: Tree, ci_width: float | None = None) -> dict[str, Any]:
    """How the variance of :func:`tree_mean` splits between the levels (victim / model seed / episode).

    Method-of-moments estimates of each level's variance component for a nested design (the within-cluster
    variance of each level, less what the level below contributes to it; negative estimates set to 0), and
    each component's share of the variance of the pooled mean: ``sigma2_level / (clusters down to it)``,
    sizes as harmonic means. With ``ci_width``, ``episode_width_share``: the width of a 95% interval from
    the episode term alone over the CI's width (at most about 0.25: episodes are not what limits the CI), and
    ``episodes_for_quarter``: the episodes per lowest cluster that would bring it to 0.25.

    :param tree: a tree of depth 2 (``[victim][episode]``) or 3 (``[victim][model seed][episode]``).
    :param ci_width: the width of the measure's 95% CI.
    :return: ``{"levels", "components", "of_mean", "shares", ...}``.

    >>> r = variance_split([[[0.0, 2.0], [0.0, 2.0]], [[10.0, 12.0], [10.0, 12.0]]])
    >>> r["levels"], [round(x, 3) for x in r["components"].values()]
    (('victim', 'model_seed', 'episode'), [49.5, 0.0, 2.0])
    """
    depth = _check(tree)
    if depth not in (2, 3):
        raise bad_value("tree", f"depth {depth}", "a tree of depth 2 or 3")
    levels = LEVELS[depth]
    leaves = _leaves(tree)
    sizes = [len(leaf) for leaf in leaves]
    within = [float(np.var(leaf, ddof=1)) for leaf in leaves if len(leaf) > 1]
    comp: dict[str, float] = {"episode": float(np.mean(within)) if within else 0.0}
    e_bar = float(len(sizes) / np.sum(1.0 / np.asarray(sizes)))
    per = [e_bar]  # units below one cluster of each level, from the bottom
    if depth == 3:
        seed_means = _level_means(tree, 2)  # [victim][seed mean]
        inside = [float(np.var(m, ddof=1)) for m in seed_means if len(m) > 1]
        s_bar = float(len(seed_means) / np.sum([1.0 / len(m) for m in seed_means]))
        comp["model_seed"] = max(0.0, (float(np.mean(inside)) if inside else 0.0) - comp["episode"] / e_bar)
        per.append(s_bar)
    tops = _level_means(tree, 1)
    below = comp["episode"] / float(np.prod(per)) + (comp["model_seed"] / per[1] if depth == 3 else 0.0)
    comp["victim"] = max(0.0, (float(np.var(tops, ddof=1)) if len(tops) > 1 else 0.0) - below)
    n_top = len(tops)
    of_mean = {"victim": comp["victim"] / n_top, "episode": comp["episode"] / (n_top * float(np.prod(per)))}
    if depth == 3:
        of_mean["model_seed"] = comp["model_seed"] / (n_top * per[1])
    total = sum(of_mean.values())
    out: dict[str, Any] = {
        "levels": levels,
        "components": {k: comp[k] for k in levels},
        "of_mean": {k: of_mean[k] for k in levels},
        "shares": {k: (of_mean[k] / total if total > 0 else None) for k in levels},
        "clusters": _sizes(tree),
    }
    if ci_width is not None and ci_width > 0:
        ep_width = 2 * 1.96 * float(np.sqrt(of_mean["episode"]))
        out["episode_width_share"] = ep_width / ci_width
        target = (0.25 * ci_width / 3.92) ** 2  # the episode term's variance of the mean at a quarter of the width
        units = n_top * (per[1] if depth == 3 else 1.0)
        out["episodes_for_quarter"] = int(np.ceil(comp["episode"] / (units * target))) if target > 0 else None
    return out


def _leaves(tree: Any) -> list[np.ndarray]:
    """Every leaf of ``tree``, in order."""
    if _is_leaf(tree):
        return [np.asarray(tree, dtype=np.float64)]
    return [leaf for child in tree for leaf in _leaves(child)]
