"""rts_tutorial.course.verdicts: the claims x verdicts grid, the paper-vs-ours points, fidelity sections."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rts_tutorial.course.verdicts import (
    FIDELITY_PAGE,
    fidelity_section,
    paper_vs_ours,
    plot_paper_vs_ours,
    plot_verdict_grid,
    verdict_counts,
    verdict_grid,
)


def _claim(cid, agent, op, paper, ours):
    return {"id": cid, "agent": agent, "operating_point": op, "paper": paper, "ours": ours}


@pytest.fixture
def summary():
    """A made-up summary with two recipes and four claim rows (one of each kind)."""
    two = {"dual": 0.9, "single": 0.2}
    return {
        "recipes": {"modern": {}, "paper": {}},
        "claims": [
            _claim(
                "single_step_dual_keeps_return",
                "late",
                "paper_threshold",
                1.0,
                {"modern": {"value": 0.98, "verdict": "reproduces"}, "paper": {"value": 0.86, "verdict": "partly"}},
            ),
            _claim(
                "two_step_dual_rescues",
                "late",
                "default",
                two,
                {
                    "modern": {
                        "value": {"dual": 1.0, "single": 0.99, "dual_minus_single": 0.01},
                        "verdict": "does not",
                    },
                    "paper": {"value": {"dual": 0.7, "single": 0.2, "dual_minus_single": 0.5}, "verdict": "partly"},
                },
            ),
            _claim(
                "dual_trades_state_for_action_error",
                "late",
                None,
                {"state": {}, "action": {}},
                {"modern": {"value": {}, "verdict": "partly"}, "paper": {"value": {}, "verdict": "reproduces"}},
            ),
            _claim(
                "attack_alone_costs_most",
                "late",
                None,
                0.05,
                {"modern": {"value": 0.01, "verdict": "reproduces"}, "paper": {"value": 0.01, "verdict": "reproduces"}},
            ),
        ],
    }


def test_grid_codes_follow_the_claims_and_recipes(summary):
    labels, recipes, codes = verdict_grid(summary)
    assert recipes == ["modern", "paper"]
    assert labels[0] == "single-step: dual keeps ~100% | late | h = 110"
    assert labels[1].endswith("| late | default h") and labels[3].endswith("| -")
    np.testing.assert_array_equal(codes, [[0, 1], [2, 1], [1, 0], [0, 0]])


def test_counts_per_recipe(summary):
    assert verdict_counts(summary) == {
        "modern": {"reproduces": 2, "partly": 1, "does not": 1, "inconclusive": 0},
        "paper": {"reproduces": 2, "partly": 2, "does not": 0, "inconclusive": 0},
    }


def test_unknown_verdict_is_refused(summary):
    summary["claims"][0]["ours"]["paper"]["verdict"] = "maybe"
    with pytest.raises(ValueError):
        verdict_grid(summary)


def test_paper_vs_ours_keeps_one_operating_point_and_drops_the_error_claim(summary):
    at110 = paper_vs_ours(summary, "paper_threshold")
    # the single-step row (h = 110) and the attack-alone row (no operating point), two recipes each
    assert [(p["claim"], p["which"], p["recipe"]) for p in at110] == [
        ("single_step_dual_keeps_return", "dual", "modern"),
        ("single_step_dual_keeps_return", "dual", "paper"),
        ("attack_alone_costs_most", "undefended", "modern"),
        ("attack_alone_costs_most", "undefended", "paper"),
    ]
    default = paper_vs_ours(summary, "default")
    two = [p for p in default if p["claim"] == "two_step_dual_rescues"]
    assert {(p["which"], p["recipe"]): (p["paper"], p["ours"]) for p in two} == {
        ("dual", "modern"): (0.9, 1.0),
        ("single", "modern"): (0.2, 0.99),
        ("dual", "paper"): (0.9, 0.7),
        ("single", "paper"): (0.2, 0.2),
    }
    assert not any(p["claim"] == "dual_trades_state_for_action_error" for p in at110 + default)


def test_figures_draw_every_cell_and_label_only_disagreements(summary):
    fig = plot_verdict_grid(summary)
    assert sorted(t.get_text() for t in fig.axes[0].texts) == sorted(
        ["reproduces", "partly", "does not", "partly", "partly", "reproduces", "reproduces", "reproduces"]
    )
    plt.close(fig)
    fig = plot_paper_vs_ours(summary, "default")
    # only the modern single-objective point (0.2 -> 0.99) is more than 0.3 off the diagonal
    assert [t.get_text() for t in fig.axes[0].texts] == ["late, single-objective RTS"]
    plt.close(fig)


def test_fidelity_section_reads_one_section(tmp_path):
    page = tmp_path / "f.md"
    page.write_text("# Title\n\nintro\n\n## A\n\nline a\n\n## B\nline b\n", encoding="utf-8")
    assert fidelity_section("A", page) == "line a"
    assert fidelity_section("B", page) == "line b"
    with pytest.raises(KeyError, match="it has \\['A', 'B'\\]"):
        fidelity_section("C", page)
    with pytest.raises(FileNotFoundError, match="source checkout"):
        fidelity_section("A", tmp_path / "missing.md")


def test_the_shipped_fidelity_page_has_the_sections_the_report_shows():
    for heading in ("The defender", "Evaluation", "What the paper's claims leave out"):
        assert "|" in fidelity_section(heading, FIDELITY_PAGE) or heading.startswith("What")
