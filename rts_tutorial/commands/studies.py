"""The studies' commands: ``reproduce``, ``ablate``, ``stress``, ``bench`` (``evaluate`` has its own module).

Each ``run_*`` takes its command's config (:mod:`rts_tutorial.commands.study_specs`), refuses a bad
output directory or a combination that cannot ship before any episode runs, and returns the exit code.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

from rts_tutorial.commands.options import check_writable_dir
from rts_tutorial.commands.study_specs import AblateCommand, BenchCommand, ReproduceCommand, StressCommand
from rts_tutorial.errors import bad_value

__all__ = ["run_reproduce", "run_ablate", "run_stress", "run_bench"]


def _this_command() -> str:
    return "python -m rts_tutorial " + " ".join(sys.argv[1:])


def run_reproduce(c: ReproduceCommand) -> int:
    """``reproduce``: the paper's experiments; prints the checked claims (exit 1 on a FAIL with ``--strict``).

    :param c: the command's options.
    """
    from rts_tutorial.experiments.reproduce import check_out_dir, reproduce

    check_writable_dir(c.out, "out")
    check_out_dir(c.out, c.overwrite)
    if c.quick and c.ship:
        raise bad_value("ship", True, "a full run (without `quick`): quick results are never shipped")
    s = reproduce(c.out, c.reproduce, quick=c.quick, retrain=c.retrain, overwrite=c.overwrite)
    print(f"wrote {c.out}/summary.json and {c.out}/report.md in {s['config']['wall_s']} s")
    for k, check in s["checks"].items():
        more = f" (about {check['n_to_decide']} samples would decide it)" if check["n_to_decide"] else ""
        print(f"  {check['verdict']:<12}  {k}{more}")
    if c.ship:
        from rts_tutorial.experiments.results import ship_results

        print(f"shipped: {ship_results(c.out, _this_command())}")
    from rts_tutorial.experiments.checks import failed

    return 1 if c.strict and failed(s["checks"]) else 0


def run_ablate(c: AblateCommand) -> int:
    """``ablate``: the threshold and lambda sweeps, and the recipe factorial.

    :param c: the command's options.
    """
    from rts_tutorial.experiments.ablate import ablate

    check_writable_dir(c.out, "out")
    if c.quick and "factorial" not in c.ablate.studies:
        raise bad_value("quick", True, "`studies` with factorial: --quick is the factorial's smoke run")
    if "factorial" in c.ablate.studies:
        from rts_tutorial.commands.pipeline import shipped_victims

        shipped_victims(c.ablate.factorial_victims, "factorial_victims")
        if c.quick and c.ship:
            raise bad_value("ship", True, "no `ship` with `quick`: the factorial's smoke run is not its design")
    r = ablate(c.out, c.ablate, ship=c.ship, quick=c.quick)
    done = [f"{len(r['thresholds'])} threshold rows, {len(r['lambda'])} lambda rows" if "thresholds" in r else ""]
    done += [f"{len(r['factorial']['points'])} factorial points" if "factorial" in r else ""]
    print(f"wrote {c.out}: {'; '.join(d for d in done if d)}")
    return 0


def run_stress(c: StressCommand) -> int:
    """``stress``: attacks beyond the paper and the resync recovery rule (notebook 10).

    :param c: the command's options.
    """
    from rts_tutorial.experiment_config import StressConfig
    from rts_tutorial.experiments.stress import check_stress_victim, stress

    check_writable_dir(c.out, "out")
    if (Path(c.out) / "stress.json").exists() and not c.overwrite:
        raise bad_value("out", str(c.out), "a directory without a previous stress.json (or pass `overwrite`)")
    cfg = c.stress
    check_stress_victim(cfg)
    where = {"workers": StressConfig().workers, "executor": StressConfig().executor}  # results do not depend on it
    chosen = {"seed": cfg.seed, "agent": cfg.agent, "with_baselines": cfg.with_baselines}
    if c.ship and dataclasses.replace(cfg, **where) != StressConfig(**chosen):
        raise bad_value("ship", True, "a run with the default `episodes` and `headline_episodes`")
    r = stress(c.out, cfg, ship=c.ship)
    by = {v: [x["id"] for x in r["checks"] if x["verdict"] == v] for v in ("PASS", "FAIL", "INCONCLUSIVE")}
    print(
        f"wrote {c.out}/stress.json ({len(r['rows'])} rows) and stress.md in {r['config']['wall_s']} s; "
        f"{len(by['PASS'])} of {len(r['checks'])} checks PASS"
        + "".join(f"; {v}: {', '.join(ids)}" for v, ids in by.items() if v != "PASS" and ids)
    )
    return 0


def run_bench(c: BenchCommand) -> int:
    """``bench``: throughput of each piece on this machine.

    :param c: the command's options.
    """
    from rts_tutorial.experiments.bench import bench

    r = bench()
    print(json.dumps(r) if c.json else "\n".join(f"{k}: {v:.3g}" for k, v in r.items()))
    return 0
