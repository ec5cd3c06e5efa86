"""The study of the other backdoors: its grid uses each victim's own trigger, its tables and claims follow
the rules, and the report renders them. ``late`` stands in for a backdoor victim where one must run."""

import numpy as np
import pytest

from rts_tutorial.attack import AttackSchedule, get_trigger
from rts_tutorial.config import RECOVERY_RULES
from rts_tutorial.defence.baselines import BASELINE_DEFENDERS
from rts_tutorial.experiments.backdoor_claims import (
    BACKDOOR_CLAIMS,
    DEFENCES,
    _resists_row,
    _works_row,
    backdoor_claims,
    trigger_breaks_clean,
)
from rts_tutorial.experiments.backdoor_report import backdoors_section
from rts_tutorial.experiments.backdoors_study import (
    BACKDOOR_POINTS,
    FRONTIER_SCALES,
    RESYNC_POINT,
    backdoor_effects,
    backdoor_grid,
    backdoors_table,
    control_results,
    frontier_table,
    scaled_trigger,
    victims_results,
)
from rts_tutorial.experiments.cells import Cell, CellResult, run_cells
from rts_tutorial.victim_pool import BACKDOORS


def test_each_victim_is_attacked_with_its_own_trigger_and_every_condition_is_there():
    cells = backdoor_grid(
        2, 0, ["in_range_s1", "untargeted_s2"], (0, 1), with_baselines=["in_range_s1"], controls=["clean_s1"]
    )
    mine = [c for c in cells if c.agent == "in_range_s1" and c.variant == "in_range"]
    assert {c.trigger for c in mine if c.schedule} == {get_trigger(BACKDOORS["in_range"]["trigger"])}
    assert {c.trigger.name for c in cells if c.agent == "untargeted_s2" and c.schedule} >= {"paper"}
    conds = {(c.defender, c.operating_point.key, c.recovery) for c in mine if c.defender != "none"}
    want = {(o, "default", r) for o in ("single", "dual") for r in RECOVERY_RULES}
    want |= {("dual", p.key, "paper") for p in BACKDOOR_POINTS[1:]} | {
        (b, "default", "paper") for b in BASELINE_DEFENDERS
    }
    want |= {("dual", RESYNC_POINT.key, "resync")}  # the combination the stress study found to hold
    assert conds == want
    ctrl = {(c.trigger.name, c.goal, c.attack) for c in cells if c.agent == "clean_s1"}
    assert ctrl == {
        (t, g, a)
        for t, g in (("in_range", "targeted"), ("paper", "untargeted"))
        for a in ("none", "single", "two-step")
    }
    assert all(c.defender == "none" for c in cells if c.agent == "clean_s1")
    assert not any(c.defender in BASELINE_DEFENDERS for c in cells if c.agent == "untargeted_s2")
    scaled = {c.variant for c in cells if c.agent == "in_range_s1" and c.variant != "in_range"}
    assert scaled == {f"in_range_x{k:g}" for k in FRONTIER_SCALES if k != 1.0}  # exact: labels of the scales
    assert all(c.seed == 2000 for c in cells), "the study's own episode seeds"


def test_a_scaled_trigger_scales_its_values_only():
    t = scaled_trigger(get_trigger("in_range"), 2.0)
    assert t.values == (3.0, 3.0, 3.0) and t.dims == (5, 6, 7) and t.mode == "add" and t.name == "in_range_x2"
    with pytest.raises(ValueError, match="scale"):
        scaled_trigger(t, 0.0)


def _undefended(agent, attack, returns, distance, goal=None):
    schedule = None if attack == "none" else AttackSchedule.named(attack)
    cell = Cell(agent=agent, schedule=schedule, variant="paper", goal=goal, n=len(returns))
    dists = [] if attack == "none" else [distance] * 4
    return CellResult(cell=cell, returns=list(returns), target_distances=dists)


def _study(victim_ret, victim_dist, control_ret, control_dist):
    """Undefended cells of the two untargeted victims and two clean controls under the paper's trigger."""
    rng, out = np.random.default_rng(0), []
    for agents, ret, dist, goal in (
        (("untargeted_s1", "untargeted_s2"), victim_ret, victim_dist, None),
        (("clean_s1", "clean_s2"), control_ret, control_dist, "untargeted"),
    ):
        for a in agents:
            out.append(_undefended(a, "none", 1000 + rng.normal(0, 10, 6), 0.0, goal))
            for attack in ("single", "two-step"):
                out.append(_undefended(a, attack, 1000 * ret + rng.normal(0, 10, 6), dist + rng.normal(0, 0.01), goal))
    return out


def _works(results, attack="single"):
    victims, controls = ["untargeted_s1", "untargeted_s2"], ["clean_s1", "clean_s2"]
    main = victims_results(results, victims)
    return _works_row(main, victims, control_results(results, controls, "untargeted"), controls, attack, 0)


def test_a_backdoor_works_only_against_the_clean_controls():
    """The old rule (victims' retention <= 0.5) called a trigger that breaks every agent a working backdoor."""
    both_fall = _works(_study(0.1, 0.0, 0.1, 0.0))
    assert both_fall["verdict"] != "holds" and both_fall["trigger_alone_breaks_clean"] == "yes"
    assert both_fall["measures"]["victims_retention"]["ci95"][1] < 0.5  # what the old rule decided on
    specific = _works(_study(0.1, 0.0, 0.95, 3.0))
    assert specific["measures"]["distance_gap"]["mean"] > 2.9 and specific["trigger_alone_breaks_clean"] == "no"
    assert specific["measures"]["retention_gap"]["ci95"][1] < 0
    assert specific["verdict"] == "holds"
    assert trigger_breaks_clean([0.2, 0.6]) == "inconclusive" and trigger_breaks_clean([0.6, 0.9]) == "no"


def test_the_resists_claim_is_untestable_unless_the_backdoor_works():
    fine = [[[0.95, 1.0, 1.05] * 2] * 3] * 2
    assert _resists_row(fine, 2, "victims", 0, "does not")["verdict"] == "untestable"
    assert _resists_row(fine, 2, "victims", 0, "inconclusive")["verdict"] == "untestable"
    assert _resists_row(fine, 2, "victims", 0, "holds")["verdict"] == "reproduces"
    assert [op.key for op, _ in DEFENCES][0] == BACKDOOR_POINTS[0].key and DEFENCES[1] == (RESYNC_POINT, "resync")


@pytest.mark.slow
def test_the_study_runs_end_to_end_and_renders():
    cells = backdoor_grid(1, 0, ["late"], (0,), with_baselines=["late"], controls=["clean_s1"])
    cells += backdoor_grid(1, 0, ["untargeted_s1"], (0,), controls=["clean_s1"])
    res = run_cells(cells, workers=1, progress=False)
    effects = backdoor_effects(res, ["late"])
    assert effects["late"]["single"]["target_distance"] is not None
    table = backdoors_table(res, {"paper": ["late"], "in_range": []})
    assert {r["backdoor"] for r in table} == {"paper"}
    assert all(r["episodes"] == 1 and r["victims"] == 1 for r in table)
    assert {(r["defender"], r["operating_point"], r["recovery"]) for r in table} >= {
        ("dual", BACKDOOR_POINTS[-1].key, "paper")
    }
    frontier = frontier_table(res, ["late"])
    assert [r["scale"] for r in frontier] == list(FRONTIER_SCALES)
    assert all(0.0 <= r["detection"] <= 1.0 for r in frontier)
    claims = backdoor_claims(res, {"untargeted": ["untargeted_s1"]}, ["clean_s1"])
    want = [c for c, spec in BACKDOOR_CLAIMS.items() if spec[2] == "untargeted"]
    assert list(dict.fromkeys(r["id"] for r in claims)) == want
    assert all(r["trigger_alone_breaks_clean"] in ("yes", "no", "inconclusive") for r in claims if "_works_" in r["id"])
    assert all(
        r["verdict"] in ("holds", "does not", "inconclusive", "reproduces", "partly", "untestable") for r in claims
    )
    summary = {
        "backdoors": {
            "victims": {"paper": ["late"]},
            "episodes_per_condition": 1,
            "model_seeds": [0],
            "effects": effects,
            "table": table,
            "frontier": frontier,
            "claims": claims,
        }
    }
    text = backdoors_section(summary)
    assert "stealth frontier" in text and "`rts_resists_untargeted_single`" in text
    assert np.isfinite(effects["late"]["clean_return"])
