"""`reproduce --quick` end to end: the documented summary.json schema, in under 2 minutes."""

import json
import time

import pytest

from rts_tutorial.cli import main


@pytest.mark.slow
def test_reproduce_quick_writes_the_documented_schema(tmp_path):
    t0 = time.time()
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 0
    wall = time.time() - t0
    s = json.loads((tmp_path / "summary.json").read_text())
    for agent in ("early", "late"):
        a = s["agents"][agent]
        cells = [a["clean"], a["clean_defended"]] + [
            a[att][c] for att in ("single", "two-step") for c in ("attacked", "single_objective", "dual_objective")
        ]
        for cell in cells:
            assert {"mean", "ci95", "n", "retention"} <= set(cell)
            assert cell["ci95"][0] <= cell["mean"] <= cell["ci95"][1] and cell["n"] >= 9
        assert 0 <= a["detection"]["tpr"] <= 1 and 0 <= a["detection"]["fpr"] <= 1
        assert {"single", "dual", "metric"} <= set(a["model_error"])
    assert {"seed", "episodes_per_cell", "threshold", "versions"} <= set(s["config"])
    assert (tmp_path / "report.md").exists() and list(tmp_path.glob("*.png"))
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 2, "an existing summary is never overwritten"
    assert wall < 120, f"--quick took {wall:.0f} s"
