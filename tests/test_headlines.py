"""Headline sentences of docs/ and the notebooks, each read against the shipped file it summarises.

Each test names the sentence (by a phrase it must contain, or one it must no longer contain because the data
contradict it) and checks the data behind it: if a re-shipped file moves, the sentence's test fails.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ROOT / "notebooks" / "sources"


def _text(path: Path) -> str:
    """A file's text with every run of whitespace (and the ``#`` of a notebook source's markdown) as one space."""
    lines = [line.lstrip("# ") if line.startswith("#") else line for line in path.read_text().splitlines()]
    return " ".join(" ".join(lines).split())


@pytest.fixture(scope="module")
def summary() -> dict:
    from rts_tutorial.experiments.results import load_results

    return load_results()["summary"]


@pytest.fixture(scope="module")
def stress_in_range() -> dict:
    from rts_tutorial.experiments.stress.load import load_stress

    return load_stress(agent="in_range_s1")


@pytest.fixture(scope="module")
def stress_late() -> dict:
    from rts_tutorial.experiments.stress.load import load_stress

    return load_stress()


def _row(result: dict, section: str, label: str, condition: str, rule: str | None = None) -> dict:
    from rts_tutorial.experiments.stress.rows import row_of

    return row_of(result["rows"], section, label, condition, rule)


def test_in_range_headlines_name_the_setting_that_defeats_the_backdoor(stress_in_range):
    """README, the report (06) and Breaking RTS (10) once said the in-range backdoor passes RTS at every operating
    point that costs no return, and that two in-range steps defeat every defender tested; the stress run has dual /
    resync at fpr=0.01 keeping the return under both attacks at no clean cost."""
    tight = {
        lab: _row(stress_in_range, "headline_tight", lab, "dual/resync", "fpr=0.01")
        for lab in ("clean", "single", "two-step")
    }
    assert tight["clean"]["retention_ci95"][0] > 0.9  # shipped: data/stress/in_range_s1/stress.json
    assert all(
        tight[lab]["retention_ci95"][0] > 0.95 and tight[lab]["flagged_attacked"] == 1.0
        for lab in ("single", "two-step")
    )  # shipped: data/stress/in_range_s1/stress.json
    for path in (
        ROOT / "docs" / "results.md",
        SOURCES / "11_other_backdoors.py",
        SOURCES / "06_reproduction_report.py",
        SOURCES / "07_victim_pool.py",
    ):
        text = _text(path)
        assert "defeat every defender tested" not in text and "passes RTS at every operating point" not in text, path
        assert "resync" in text and "fpr=0.01" in text, path


def test_the_ensemble_is_not_called_the_only_signal(stress_late, stress_in_range):
    """Breaking RTS (10) called the ensemble "the one signal an in-range trigger does not hide from" and 04 (now
    deep dive 08) said uncertainty-aware detection "sees what one model's distance does not": RTS's own distance
    ranks the in-range steps almost perfectly, and the activation detector flags as many as the ensemble."""
    assert stress_in_range["roc"]["headline:single"]["auroc"] > 0.99  # shipped: data/stress/in_range_s1/stress.json
    assert stress_late["roc"]["baselines:in_range"]["auroc"] > 0.99  # shipped: data/stress/stress.json
    act = _row(stress_in_range, "baselines", "single", "activation")["flagged_attacked"]
    ens = _row(stress_in_range, "baselines", "single", "ensemble")["flagged_attacked"]
    assert act >= ens  # shipped: data/stress/in_range_s1/stress.json
    assert "the one signal here that an in-range trigger does not hide from" not in _text(
        SOURCES / "11_other_backdoors.py"
    )
    assert "sees what one model's distance does not" not in _text(SOURCES / "08_baselines.py")
    assert "AUROC 0.998" in _text(SOURCES / "08_baselines.py") and "AUROC 0.998" in _text(
        SOURCES / "11_other_backdoors.py"
    )


def test_no_headline_states_the_cause_the_factorial_cannot_establish():
    """ "The dual term rescues an inaccurate model" is a cause; the factorial says accuracy and weight decay cannot be
    separated (within one weight-decay level the gain follows the error on one victim only)."""
    from rts_tutorial.experiments.factorial import load_factorial
    from rts_tutorial.experiments.factorial_design import within_levels

    f = load_factorial()
    inside = {(w["victim"], w["level"]): w for w in within_levels(f["points"])}
    follows = {v: any(inside[v, lvl]["r_ci95"][0] > 0 for lvl in (0.0, 0.01)) for v in ("late", "poisoned_s2")}
    assert follows == {"late": False, "poisoned_s2": True}  # shipped: data/factorial/factorial.json
    for path in (
        ROOT / "docs" / "results.md",
        SOURCES / "04_two_step_attack.py",
        SOURCES / "09_recipe_factorial.py",
        SOURCES / "06_reproduction_report.py",
    ):
        text = _text(path)
        for phrase in (
            "rescues an inaccurate model",
            "is a correction for an inaccurate model",
            "explains the gain, by",
        ):
            assert phrase not in text, (path, phrase)


def test_the_weight_decay_sentence_names_where_it_does_not_hold_and_the_threshold_confound():
    """Deep dive 09 (the recipe factorial, once in 04): at the paper recipe dropping only the weight decay removes
    the gain on late and leaves it on poisoned_s2; the weight decay also moves each model's calibrated threshold (a
    confound)."""
    from rts_tutorial.config import RECIPES
    from rts_tutorial.experiments.factorial import load_factorial
    from rts_tutorial.experiments.factorial_design import one_at_a_time

    f = load_factorial()
    switched = one_at_a_time(f["points"], RECIPES["paper"])
    assert switched["late"]["weight_decay"]["gain"] < 0.1 < switched["late"]["base"]["gain"]
    assert switched["poisoned_s2"]["weight_decay"]["gain"] >= switched["poisoned_s2"]["base"]["gain"]
    text = _text(SOURCES / "09_recipe_factorial.py")
    assert "removes the gain on `late` and leaves it on `poisoned_s2`" in text
    assert "The threshold moves with the weight decay too." in text


def test_the_frozen_sensor_falls_in_every_condition(stress_late):
    """Breaking RTS (10) said the frozen-sensor agent falls "with RTS slightly more often": every condition falls in
    every episode; with RTS it keeps less of the return."""
    rows = {c: _row(stress_late, "attackers", "freeze5", c) for c in ("undefended", "dual/paper", "dual/resync")}
    assert all(r["fell"] == 1.0 for r in rows.values())  # shipped: data/stress/stress.json
    assert rows["dual/paper"]["retention"] < rows["undefended"]["retention"]  # shipped: data/stress/stress.json
    text = _text(SOURCES / "10_breaking_rts.py")
    assert "slightly more often" not in text and "falls in every episode" in text


def test_fidelity_says_what_is_shipped_of_the_untargeted_backdoor(summary):
    """docs/fidelity.md said untargeted attacks are "not reproduced"; two untargeted victims are shipped and
    decided against the clean controls."""
    b = summary["backdoors"]
    assert len(b["victims"]["untargeted"]) >= 2 and b["controls"]
    assert any(r["id"].startswith("untargeted_backdoor_works") for r in b["claims"])
    row = next(
        line for line in (ROOT / "docs" / "fidelity.md").read_text().splitlines() if "untargeted attacks" in line
    )
    assert "not reproduced" not in row and "clean controls" in row


def test_the_target_distance_sentence_is_the_single_step_one(summary):
    """docs/results.md (once the README): "triggered actions within 0.15 of its target" holds for single-step only
    (two-step: 0.26-0.29)."""
    eff = summary["backdoors"]["effects"]
    ir = summary["backdoors"]["victims"]["in_range"]
    assert all(eff[a]["single"]["target_distance"] < 0.15 for a in ir)
    assert not all(eff[a]["two-step"]["target_distance"] < 0.15 for a in ir)
    text = _text(ROOT / "docs" / "results.md")
    assert "single-step triggered actions within 0.15 of its target" in text


def test_the_pool_episode_count_is_read_from_the_summary(summary):
    """The README once said 18 episodes a condition; docs/hopper_victims.md now names the summary's field, and the
    field is what ran."""
    assert summary["pool"]["episodes_per_condition"] == 6
    assert "`pool.episodes_per_condition`" in _text(ROOT / "docs" / "hopper_victims.md")
    assert "18 episodes" not in _text(ROOT / "docs" / "hopper_victims.md")
    json.dumps(summary["pool"]["claims"][0]["measures"])  # the variance split serialises with the claims


def test_the_readme_in_range_numbers_are_the_shipped_ones(summary, stress_in_range):
    """Each number of docs/results.md's in-range bullet, formatted from the file it comes from."""
    tight = {
        lab: _row(stress_in_range, "headline_tight", lab, "dual/resync", "fpr=0.01")
        for lab in ("clean", "single", "two-step")
    }
    two = {
        (r["operating_point"], r["recovery"]): r["retention"]
        for r in summary["backdoors"]["table"]
        if (r["backdoor"], r["defender"], r["attack"]) == ("in_range", "dual", "two-step")
    }

    def ci(m: dict) -> str:
        return f"{m['mean']:.2f} [{m['ci95'][0]:.2f}, {m['ci95'][1]:.2f}]"

    text = _text(ROOT / "docs" / "results.md")
    assert f"AUROC {stress_in_range['roc']['headline:single']['auroc']:.3f} on `in_range_s1`" in text
    single, two_step, clean = (f"{tight[lab]['retention']:.2f}" for lab in ("single", "two-step", "clean"))
    want = f"({single} single-step, {two_step} two-step, clean {clean};"
    assert want in text
    assert (
        f"keeps {ci(two['fpr=0.01', 'resync'])} under the two-step attack against {ci(two['default', 'paper'])} at the"
        in text
    )
    assert f"`reproduce`, {summary['backdoors']['episodes_per_condition']} episodes a victim)" in text
