"""The recipe factorial: its design is the 2^4 between the two recipes, and its effects and trend
recover what synthetic points were built to show."""

from __future__ import annotations

import numpy as np
import pytest

from rts_tutorial.config import RECIPES
from rts_tutorial.experiments.factorial_design import (
    FACTORS,
    combinations,
    effects_by_victim,
    error_effects,
    error_trend,
    factor_effects,
    factorial_jobs,
)


def test_the_design_spans_the_two_recipes():
    combos = combinations()
    assert len(combos) == 16 and len({tuple(c.values()) for c in combos}) == 16
    assert combos[0] == RECIPES["paper"] and combos[-1] == RECIPES["modern"]
    assert len(factorial_jobs(["late", "poisoned_s2"], [0, 1, 2])) == 96


def _rows(effect_of: dict[str, float], noise: float = 0.01, slope: float = 0.0) -> list[dict]:
    """Points whose dual - single is the sum of each factor's effect at its modern level (+ noise)."""
    rng = np.random.default_rng(0)
    rows = []
    for victim in ("late", "poisoned_s2"):
        for combo in combinations():
            for seed in range(3):
                error = rng.uniform(0.1, 1.0)
                value = sum(e for f, e in effect_of.items() if combo[f] == FACTORS[f][1]) + slope * error
                single = 1000.0 + rng.normal(0, 50.0, 4)
                dual = single + 1000.0 * (value + rng.normal(0, noise, 4))  # clean mean 1000: retention points
                rows.append(
                    {
                        "victim": victim,
                        **combo,
                        "model_seed": seed,
                        "clean_mean": 1000.0,
                        "single": {"state_l2": error, "action_l2": error, "returns": list(single)},
                        "dual": {"returns": list(dual)},
                        "dual_minus_single": float(np.mean(dual - single) / 1000.0),
                    }
                )
    return rows


def test_factor_effects_name_the_factor_that_was_built_in():
    out = factor_effects(_rows({"normalize": -0.4}), n_boot=300)
    assert out["explaining"] == ["normalize"] and out["effects"]["normalize"]["verdict"] == "lowers it"
    assert out["effects"]["normalize"]["mean"] == pytest.approx(-0.4, abs=0.02)  # exact: synthetic, noise 0.01
    assert out["effects"]["lr"]["verdict"] == "no effect shown"


def test_no_factor_alone_when_there_is_none():
    out = factor_effects(_rows({}), n_boot=300)
    assert out["explaining"] == [] and out["conclusion"] == "no factor alone explains the difference"


def test_the_error_trend_recovers_its_slope():
    out = error_trend(_rows({}, slope=0.8), n_boot=300)
    assert (
        out["slope"] == pytest.approx(0.8, abs=0.05) and out["slope_ci95"][0] < 0.8 < out["slope_ci95"][1]
    )  # exact: synthetic
    assert out["points"] == 96


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["ablate", "--studies", "factorial,nope"], "--studies"),
        (["ablate", "--factorial-victims", "poisoned_s9"], "--factorial-victims"),
        (["ablate", "--factorial-seeds", "0,0"], "--factorial-seeds"),
        (["ablate", "--factorial-episodes", "0"], "--factorial-episodes"),
        (["ablate", "--quick", "--ship"], "--ship"),
    ],
)
def test_ablate_refuses_bad_factorial_input(argv, flag, capsys, tmp_path):
    from rts_tutorial.cli import main

    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert flag in capsys.readouterr().err


def test_the_trend_band_holds_the_line_and_widens_away_from_the_points():
    out = error_trend(_rows({}, slope=0.8), n_boot=300)
    band = out["band"]
    line = [out["intercept"] + out["slope"] * x for x in band["x"]]
    assert all(lo <= y <= hi for lo, y, hi in zip(band["low"], line, band["high"]))
    width = np.subtract(band["high"], band["low"])
    assert width[0] > width[len(width) // 2] < width[-1]  # a line's band is narrowest inside the data


def test_effects_by_victim_find_an_effect_built_into_one_victim_only():
    rows = _rows({"lr": 0.3})
    for r in rows:
        if r["victim"] == "poisoned_s2":  # no effect on this victim
            r["dual_minus_single"] = 0.0
            r["dual"]["returns"] = list(r["single"]["returns"])
    out = effects_by_victim(rows, n_boot=300)
    assert out["late"]["explaining"] == ["lr"] and out["late"]["effects"]["lr"]["verdict"] == "raises it"
    assert out["poisoned_s2"]["explaining"] == []


def test_error_effects_give_the_ratio_a_factor_was_built_with():
    rows = _rows({})
    for r in rows:  # normalising halves the state error, nothing else matters
        r["single"] = {**r["single"], "state_l2": 0.5 if r["normalize"] else 1.0, "action_l2": 0.2}
    out = error_effects(rows, n_boot=200)
    assert out["state_l2"]["normalize"]["ratio"] == pytest.approx(0.5)  # exact: synthetic
    assert out["state_l2"]["lr"]["ratio"] == pytest.approx(1.0)  # exact: synthetic
    assert out["action_l2"]["lr"]["ci95"] == [pytest.approx(1.0), pytest.approx(1.0)]  # exact: synthetic


def test_the_factorial_figure_draws_from_a_result(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from rts_tutorial.experiments.figures import plot_factorial

    rows = _rows({}, slope=0.5)
    result = {"victims": ["late", "poisoned_s2"], "points": rows}
    result["trends"] = [error_trend(rows, e, n_boot=50) for e in ("state_l2", "action_l2")]
    fig = plot_factorial(result)
    fig.savefig(tmp_path / "f.png")
    assert len(fig.axes) == 2 and (tmp_path / "f.png").stat().st_size > 10_000


def test_one_at_a_time_switches_exactly_one_factor():
    from rts_tutorial.experiments.factorial_design import one_at_a_time

    out = one_at_a_time(_rows({"weight_decay": 0.5}, noise=0.0), RECIPES["paper"])
    for victim in ("late", "poisoned_s2"):
        assert out[victim]["base"]["gain"] == pytest.approx(0.0, abs=1e-9)  # exact: synthetic, no noise
        assert out[victim]["weight_decay"]["gain"] == pytest.approx(0.5)  # exact: synthetic
        assert all(
            out[victim][f]["gain"] == pytest.approx(0.0, abs=1e-9) for f in ("normalize", "lr", "predict_delta")
        )  # exact: synthetic


@pytest.mark.parametrize(
    "spoil, says",
    [
        (lambda rows: rows.pop(5), "balanced design"),
        (lambda rows: rows[0]["dual"]["returns"].pop(), "the same episodes"),
        (lambda rows: rows[7]["single"]["returns"].__setitem__(0, float("nan")), "finite"),
        (lambda rows: rows[3]["single"].__setitem__("state_l2", float("inf")), "finite"),
    ],
)
def test_points_the_analysis_would_misread_are_refused(spoil, says):
    from rts_tutorial.experiments.factorial_design import check_points, one_at_a_time

    rows = _rows({"lr": 0.2})
    spoil(rows)
    for analysis in (factor_effects, error_trend, error_effects):
        with pytest.raises(ValueError, match=says):
            analysis(rows, n_boot=10)
    with pytest.raises(ValueError, match="rows"):
        one_at_a_time(rows, RECIPES["paper"])
    with pytest.raises(ValueError, match="n_boot"):
        check_points(_rows({}), n_boot=0)


def test_one_at_a_time_refuses_a_base_that_is_no_combination():
    from rts_tutorial.experiments.factorial_design import one_at_a_time

    with pytest.raises(ValueError, match="base"):
        one_at_a_time(_rows({}), {**RECIPES["paper"], "lr": 0.5})
