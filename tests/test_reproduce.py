"""`reproduce --quick` end to end: the documented schema, numbers that follow from the episodes, the same bytes
with 1 and 2 workers (cells whose results do not depend on where or after what they ran, and a summary that is
a function of the results), --strict, and no overwrite."""

import json

import numpy as np
import pytest
import torch
from threadpoolctl import threadpool_limits

from rts_tutorial.cli import main
from rts_tutorial.experiment_config import ReproduceConfig
from rts_tutorial.experiments.cells import run_cells
from rts_tutorial.experiments.checks import failed
from rts_tutorial.experiments.pool_claims import POOL_CLAIMS
from rts_tutorial.fields import default_of
from rts_tutorial.lockstep import run_lockstep
from rts_tutorial.victim import load_victim


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One quick run on 2 workers with --strict, its cells and their results recorded on the way; returns
    (its directory, (cells, results), the run's exit code)."""
    import importlib

    rep = importlib.import_module("rts_tutorial.experiments.reproduce")  # the package exports a function of that name
    d2 = tmp_path_factory.mktemp("w2")
    seen = []

    def recording(cells, *args, **kwargs):
        results = run_cells(cells, *args, **kwargs)
        seen.append((list(cells), results))
        return results

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rep, "run_cells", recording)
        rc = main(["reproduce", "--quick", "--out", str(d2), "--workers", "2", "--strict"])
    (ran,) = seen
    return d2, ran, rc


@pytest.mark.slow
def test_reproduce_quick_writes_the_documented_schema(runs):
    d2, _, _ = runs
    s = json.loads((d2 / "summary.json").read_text())
    for agent in ("early", "late"):
        a = s["agents"][agent]
        cells = [a["clean"], a["single"]["attacked"], a["two-step"]["attacked"]]
        for recipe in ("modern", "paper"):
            r = s["recipes"][recipe]["agents"][agent]
            assert {"single", "dual", "metric"} <= set(r["model_error"])
            for op in ("default", "paper_threshold"):
                for cond in ("clean_defended", "single", "two-step"):
                    cells += [r[op][cond]["single_objective"], r[op][cond]["dual_objective"]]
                    pd = r[op][cond]["paired"]["dual_minus_single"]
                    assert pd["ci95"][0] <= pd["mean"] <= pd["ci95"][1] and 0 <= pd["p_improvement"] <= 1
                assert 0 <= r[op]["detection_dual_objective"]["tpr"] <= 1
        for cell in cells:
            assert {"mean", "ci95", "n", "retention", "returns"} <= set(cell)
            assert cell["ci95"][0] <= cell["mean"] <= cell["ci95"][1]
            assert cell["n"] == len(cell["returns"]) == default_of(ReproduceConfig, "quick_episodes")
            assert cell["retention"] == pytest.approx(cell["mean"] / a["clean"]["mean"])  # exact: its definition
    assert {c["id"] for c in s["claims"]} == {
        "single_step_dual_keeps_return",
        "two_step_dual_rescues",
        "dual_trades_state_for_action_error",
        "attack_alone_costs_most",
    }
    assert s["operating_point"]["rule"] == "fpr=0.0001" and s["config"]["quick"]
    pool = s["pool"]
    assert pool["victims"]["poisoned"][0] == "late" and pool["episodes_per_condition"] == 1  # --quick: one episode
    assert pool["model_seeds"] == [0] and s["config"]["model_seeds"] == [0]  # --quick: the first model seed
    assert {r["id"] for r in pool["claims"]} == set(POOL_CLAIMS)
    for r in pool["claims"]:
        assert r["verdict"] in ("reproduces", "partly", "does not", "inconclusive")
        assert all(m["ci95"][0] <= m["ci95"][1] for m in r["measures"].values() if isinstance(m, dict) and "ci95" in m)
        if r["recipe"]:
            assert set(r["per_victim"]) == set(pool["victims"]["poisoned"])
    assert "The claims over the victim pool" in (d2 / "report.md").read_text()
    assert (d2 / "report.md").exists() and "Quick run" in (d2 / "report.md").read_text()


@pytest.mark.slow
def test_reproduce_numbers_follow_from_the_episodes(runs):
    """The clean cell is exactly the report-seed episodes of the victim, run independently here."""
    d2, _, _ = runs
    s = json.loads((d2 / "summary.json").read_text())
    late = s["agents"]["late"]
    policy, _ = load_victim("late")
    threads = torch.get_num_threads()
    try:  # as the cells run: one torch and one BLAS thread (the thread count changes the digits)
        torch.set_num_threads(1)
        with threadpool_limits(limits=1):
            mine = [round(r.ret, 2) for r in run_lockstep(policy, range(late["clean"]["n"]), seed=0)]
    finally:
        torch.set_num_threads(threads)
    assert late["clean"]["returns"] == mine  # exact: the same episodes, same machine, seeds and threads
    assert late["clean"]["mean"] == pytest.approx(np.mean(mine), abs=0.01)  # exact: mean of those returns
    op = s["recipes"]["modern"]["agents"]["late"]["default"]
    assert op["detection_dual_objective"]["triggered_steps"] == sum(
        op[a]["dual_objective"]["triggered_steps"] for a in ("single", "two-step")
    )


def _without_wall_time(path):
    s = json.loads(path.read_text())
    s["config"].pop("wall_s")
    return s


@pytest.mark.slow
def test_a_cell_gives_the_same_result_in_one_process_in_another_order(runs):
    """Half of what makes the summary the same bytes with 1 and 2 workers (or on Ray): a cell's result depends on
    the cell only, not on the process that ran it nor on the cells it ran after. One cell of every kind of the
    2-worker run (defender, attack and schedule, goal, recovery rule, operating point, recipe), run again here in
    one process and in reverse order, gives exactly the same result."""
    _, (cells, results), _ = runs
    kinds = {}
    for i, c in enumerate(cells):
        kind = (c.defender, c.trigger.mode, c.goal, repr(c.schedule), c.recovery, repr(c.operating_point), c.recipe)
        kinds[kind] = i  # each kind's last cell
    sample = sorted(kinds.values(), reverse=True)
    assert len(sample) >= 30
    again = run_cells([cells[i] for i in sample], workers=1, progress=False)
    assert again == [results[i] for i in sample]  # exact: the same cells, seeds and threads


@pytest.mark.slow
def test_the_summary_of_the_same_results_is_the_same_bytes_in_one_process(runs, tmp_path):
    """The other half: from the same cell results (in the cells' order), the 1-worker path in this process writes
    the same summary, byte for byte (but its wall time), as the 2-worker run: every CI, check and table."""
    import importlib

    rep = importlib.import_module("rts_tutorial.experiments.reproduce")
    d2, (cells, results), _ = runs

    def replay(again, *args, **kwargs):
        assert list(again) == cells  # the same cells, in the same order
        return results

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rep, "run_cells", replay)
        assert main(["reproduce", "--quick", "--out", str(tmp_path), "--workers", "1"]) == 0
    assert _without_wall_time(tmp_path / "summary.json") == _without_wall_time(d2 / "summary.json")


@pytest.mark.slow
def test_strict_exits_1_exactly_when_a_check_fails(runs, capsys):
    d2, _, rc = runs
    checks = json.loads((d2 / "summary.json").read_text())["checks"]
    assert rc == (1 if failed(checks) else 0)  # INCONCLUSIVE (a CI straddling its rule) never fails --strict


@pytest.mark.slow
def test_an_existing_summary_is_never_overwritten(runs, capsys):
    d2, _, _ = runs
    before = (d2 / "summary.json").read_bytes()
    assert main(["reproduce", "--quick", "--out", str(d2)]) == 2
    assert "--out" in capsys.readouterr().err and (d2 / "summary.json").read_bytes() == before


def test_quick_retraining_trains_what_its_baselines_need(monkeypatch, tmp_path):
    """--quick --seed N: the grids run one model seed, but every victim the ensemble baseline is fitted on has
    its two members trained (an ensemble needs two); nothing is trained here (the training is stubbed)."""
    import importlib

    rep = importlib.import_module("rts_tutorial.experiments.reproduce")
    calls = []
    monkeypatch.setattr(rep, "train_defenders", lambda agents, cfg, **kw: calls.append(("d", agents, cfg.model_seeds)))
    monkeypatch.setattr(rep, "train_baselines", lambda agents, b, cfg, **kw: calls.append(("b", agents, b.members)))
    _, seeds = rep._retrain(tmp_path, ReproduceConfig(seed=3), quick=True, overwrite=False)
    assert seeds == (30,)  # the paper grid's seeds: the first of seed 3's
    trained = {a: set(s) for kind, agents, s in calls if kind == "d" for a in agents}
    ((_, fitted, members),) = [c for c in calls if c[0] == "b"]
    assert len(members) == 2 and all(set(members) <= trained[a] for a in fitted)
