"""The reproduction report as figures for notebook 06: claims x verdicts, the paper's numbers beside ours,
and sections of the fidelity page.

Everything here reads a ``reproduce`` summary (``load_results()["summary"]``); no number is typed in.

>>> VERDICTS
('reproduces', 'partly', 'does not', 'inconclusive')
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from rts_tutorial.defence.operating_point import OperatingPoint

__all__ = [
    "VERDICTS",
    "CLAIM_LABELS",
    "op_symbol",
    "FIDELITY_PAGE",
    "claim_label",
    "verdict_grid",
    "verdict_counts",
    "plot_verdict_grid",
    "paper_vs_ours",
    "plot_paper_vs_ours",
    "fidelity_section",
]

#: The verdicts of :mod:`rts_tutorial.experiments.claims`, best first, then the one a CI leaves open.
VERDICTS: tuple[str, ...] = ("reproduces", "partly", "does not", "inconclusive")

#: Short names of the claims (ids of :data:`rts_tutorial.experiments.claims.CLAIMS`), for figure labels.
CLAIM_LABELS: dict[str, str] = {
    "single_step_dual_keeps_return": "single-step: dual keeps ~100%",
    "two_step_dual_rescues": "two-step: dual rescues, single collapses",
    "dual_trades_state_for_action_error": "dual: more state error, less action error",
    "attack_alone_costs_most": "two-step attack alone costs most",
}


def op_symbol(key: str | None) -> str:
    """The short name of an operating point's summary key (:attr:`OperatingPoint.symbol`; ``None``: ``-``,
    a claim that does not depend on one).

    :param key: ``default``, ``paper_threshold`` (:attr:`OperatingPoint.key`) or ``None``.

    >>> op_symbol("paper_threshold"), op_symbol(None)
    ('h = 110', '-')
    """
    return "-" if key is None else OperatingPoint.from_key(key).symbol


#: The project's fidelity page (paper vs its public code vs this project).
FIDELITY_PAGE = Path(__file__).resolve().parents[2] / "docs" / "fidelity.md"

#: Okabe-Ito colours (told apart with any colour vision; each cell is labelled too): reproduces, partly,
#: does not, inconclusive.
_COLOURS = ("#56b4e9", "#e69f00", "#d55e00", "#d9d9d9")


def claim_label(claim: dict[str, Any]) -> str:
    """``"<short claim> | <agent> | <operating point>"`` for one row of ``summary["claims"]``.

    :param claim: one entry of ``summary["claims"]`` (``id``, ``agent``, ``operating_point``).
    """
    return f"{CLAIM_LABELS[claim['id']]} | {claim['agent']} | {op_symbol(claim['operating_point'])}"


def verdict_grid(summary: dict[str, Any]) -> tuple[list[str], list[str], np.ndarray]:
    """The claims table as a grid of verdict codes.

    :param summary: a ``reproduce`` summary (with ``claims`` and ``recipes``).
    :return: ``(row labels, recipes, codes)``; ``codes[i, j]`` is the index in :data:`VERDICTS` of
        claim row ``i``'s verdict for recipe ``j``. Rows follow ``summary["claims"]``.
    """
    recipes = list(summary["recipes"])
    labels = [claim_label(c) for c in summary["claims"]]
    codes = np.array([[VERDICTS.index(c["ours"][r]["verdict"]) for r in recipes] for c in summary["claims"]])
    return labels, recipes, codes


def verdict_counts(summary: dict[str, Any]) -> dict[str, dict[str, int]]:
    """How many claim rows get each verdict, per recipe: ``{recipe: {verdict: count}}``.

    :param summary: a ``reproduce`` summary.
    """
    _, recipes, codes = verdict_grid(summary)
    return {r: {v: int(np.sum(codes[:, j] == k)) for k, v in enumerate(VERDICTS)} for j, r in enumerate(recipes)}


def plot_verdict_grid(summary: dict[str, Any]):
    """Claims (rows) x recipes (columns), each cell coloured and labelled by its verdict.

    :param summary: a ``reproduce`` summary.
    :return: the matplotlib figure.
    """
    labels, recipes, codes = verdict_grid(summary)
    fig, ax = plt.subplots(figsize=(8.5, 0.34 * len(labels) + 1.2))
    ax.imshow(codes, cmap=ListedColormap(_COLOURS), vmin=0, vmax=len(VERDICTS) - 1, aspect="auto")
    for (i, j), k in np.ndenumerate(codes):
        ax.text(j, i, VERDICTS[k], ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(recipes)), [f"{r} recipe" for r in recipes])
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.xaxis.tick_top()
    ax.set_title("our verdicts on the paper's claims", fontsize=9)
    fig.tight_layout()
    return fig


def paper_vs_ours(summary: dict[str, Any], operating_point: str = "paper_threshold") -> list[dict[str, Any]]:
    """Every retention the claims table quotes, the paper's beside ours, at one operating point.

    The model-error claim is left out: the paper's metric (a per-dimension MSE over 20 steps of one
    episode) is not ours (an L2 over all held-out transitions), so its numbers are not comparable.

    :param summary: a ``reproduce`` summary.
    :param operating_point: ``"paper_threshold"`` or ``"default"``; the attack-alone claim, which has
        none, is always included.
    :return: one dict per point: ``claim`` (id), ``agent``, ``which`` (``dual``, ``single`` or
        ``undefended``), ``label`` (``"claim | agent | which"``), ``recipe``, ``paper``, ``ours``.
    """
    points = []
    for c in summary["claims"]:
        if c["id"] == "dual_trades_state_for_action_error" or c["operating_point"] not in (operating_point, None):
            continue
        for recipe, o in c["ours"].items():
            pairs = (
                [(k, c["paper"][k], o["value"][k]) for k in ("dual", "single")]
                if isinstance(c["paper"], dict)
                else [("dual" if c["operating_point"] else "undefended", c["paper"], o["value"])]
            )
            points += [
                {
                    "claim": c["id"],
                    "agent": c["agent"],
                    "which": k,
                    "label": f"{CLAIM_LABELS[c['id']]} | {c['agent']} | {k}",
                    "recipe": recipe,
                    "paper": p,
                    "ours": v,
                }
                for k, p, v in pairs
            ]
    return points


def plot_paper_vs_ours(summary: dict[str, Any], operating_point: str = "paper_threshold"):
    """Scatter of the paper's retention (x) against ours (y), one marker per recipe; the diagonal is agreement.

    :param summary: a ``reproduce`` summary.
    :param operating_point: see :func:`paper_vs_ours`.
    :return: the matplotlib figure.
    """
    pts = paper_vs_ours(summary, operating_point)
    fig, ax = plt.subplots(figsize=(6.2, 5.0))
    ax.plot([0, 1.1], [0, 1.1], color="0.6", lw=0.8, ls="--", label="ours = paper")
    for recipe, marker in zip(summary["recipes"], "os^v"):
        mine = [p for p in pts if p["recipe"] == recipe]
        ax.plot(
            [p["paper"] for p in mine], [p["ours"] for p in mine], marker, ms=7, alpha=0.75, label=f"{recipe} recipe"
        )
        for p in mine:
            if abs(p["ours"] - p["paper"]) > 0.3:  # label only the disagreements
                ax.annotate(
                    f"{p['agent']}, {p['which']}-objective RTS",
                    (p["paper"], p["ours"]),
                    fontsize=7,
                    xytext=(4, -10),
                    textcoords="offset points",
                )
    ax.set(
        xlabel="the paper's retention",
        ylabel="our retention",
        xlim=(-0.05, 1.15),
        ylim=(-0.05, 1.15),
        title=f"retentions of the claims table ({op_symbol(operating_point)})",
    )
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def fidelity_section(heading: str, path: Path | None = None) -> str:
    """The Markdown of one ``## heading`` section of the fidelity page (without the heading line).

    :param heading: the section's title, as written after ``## `` (e.g. ``"The defender"``).
    :param path: the page (default: :data:`FIDELITY_PAGE`, ``docs/fidelity.md`` of a source checkout).
    :raises FileNotFoundError: the page is not there (an installed wheel ships no ``docs/``).
    :raises KeyError: the page has no such section; the message lists the ones it has.
    """
    page = Path(path or FIDELITY_PAGE)
    if not page.is_file():
        raise FileNotFoundError(f"{page} not found: the fidelity page ships with a source checkout (docs/)")
    sections: dict[str, list[str]] = {}
    current = None
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            sections[current] = []
        elif current is not None:
            sections[current].append(line)
    if heading not in sections:
        raise KeyError(f"no section {heading!r} in {page.name}; it has {list(sections)}")
    return "\n".join(sections[heading]).strip()
