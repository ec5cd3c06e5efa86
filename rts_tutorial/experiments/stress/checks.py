"""The claims of "Breaking RTS" as checks on the stress rows, each decided with the 95% CIs."""

from __future__ import annotations

from typing import Any

from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.experiments.stress.rows import row_of
from rts_tutorial.stats import decide

__all__ = ["stress_checks"]


def _all(verdicts: list[str]) -> str:
    """Three-valued AND: FAIL if any part fails, PASS if every part passes, else INCONCLUSIVE."""
    return "FAIL" if "FAIL" in verdicts else "PASS" if all(v == "PASS" for v in verdicts) else "INCONCLUSIVE"


def _any(verdicts: list[str]) -> str:
    """Three-valued OR: PASS if any part passes, FAIL if every part fails, else INCONCLUSIVE."""
    return "PASS" if "PASS" in verdicts else "FAIL" if all(v == "FAIL" for v in verdicts) else "INCONCLUSIVE"


def _lockout_verdict(rows: list[dict], shots: list[dict]) -> str:
    """Some one-shot point where dual/paper keeps < 50% and the undefended agent >= 90% (by their CIs)."""
    parts = []
    for r in (r for r in shots if r["condition"] == "dual/paper"):
        undef = row_of(rows, "one_shot", r["label"], "undefended")
        defended = decide(r["retention_ci95"], "<=", 0.5)
        parts.append(_all([defended, decide(undef["retention_ci95"], ">=", 0.9)]))
    return _any(parts)


def stress_checks(rows: list[dict], paired: dict[str, Any], cfg: StressConfig) -> list[dict[str, Any]]:
    """The claims of "Breaking RTS", each with what was measured and a verdict decided with the CIs.

    PASS when the 95% CIs clear the claim, FAIL when they exclude it, INCONCLUSIVE when they straddle
    it (``docs/numbers.md``); a claim over several points combines their verdicts (all / some).

    :param rows: ``result["rows"]``.
    :param paired: ``result["paired_resync_minus_paper"]``.
    :param cfg: the grid's configuration.
    """
    default = OperatingPoint.default().rule
    shots = [r for r in rows if r["section"] == "one_shot"]
    worst = min((r for r in shots if r["condition"] == "dual/paper"), key=lambda r: r["retention"])
    undef = row_of(rows, "one_shot", worst["label"], "undefended")
    resync_worst = row_of(rows, "one_shot", worst["label"], "dual/resync", worst["threshold_rule"])
    resync = [r for r in shots if r["condition"] == "dual/resync"]
    out = [
        {
            "id": "lockout_reproduced",
            "claim": "with the paper's rule a one-shot perturbation locks the dual defender out: at some magnitude "
            "and operating point the defended agent keeps < 50% while the undefended one keeps >= 90%",
            "measured": {
                "magnitude": worst["x"],
                "operating_point": worst["threshold_rule"],
                "dual_paper": worst["retention"],
                "undefended": undef["retention"],
                "dual_resync": resync_worst["retention"],
            },
            "verdict": _lockout_verdict(rows, shots),
        },
        {
            "id": "resync_one_shot_curve",
            "claim": "dual/resync keeps >= 90% at every magnitude and operating point of the lock-out curve",
            "measured": {f"{r['label']}@{r['threshold_rule']}": r["retention"] for r in resync},
            "verdict": _all([decide(r["retention_ci95"], ">=", 0.9) for r in resync]),
        },
    ]
    for section, rule in (("headline", default), ("headline_tight", cfg.tight_rule)):
        out += _headline_checks(rows, paired, section, rule, cfg)
    return out


def _headline_checks(
    rows: list[dict], paired: dict[str, Any], section: str, rule: str, cfg: StressConfig
) -> list[dict[str, Any]]:
    """The checks of one headline section (``headline`` or ``headline_tight``) at its operating point ``rule``."""
    shot = {c: row_of(rows, section, "one-shot", c) for c in ("dual/paper", "dual/resync")}
    clean = row_of(rows, section, "clean", "dual/resync")
    diffs = {k: paired[section][k] for k in ("single", "two-step")}
    means = {k: d["mean"] for k, d in diffs.items()}
    return [
        {
            "id": f"{section}_one_shot",
            "claim": f"at {rule}, dual/resync keeps >= 90% under the one-shot +{cfg.one_shot_value:g} on dims "
            f"{list(cfg.one_shot_dims)} at step {cfg.one_shot_step}",
            "measured": {c: r["retention"] for c, r in shot.items()},
            "verdict": decide(shot["dual/resync"]["retention_ci95"], ">=", 0.9),
        },
        {
            "id": f"{section}_paper_attacks",
            "claim": f"at {rule}, under the paper's single- and two-step attacks, dual/resync keeps within 2 "
            "points of dual/paper (paired mean difference of retention)",
            "measured": means,
            "verdict": _all([decide(d["ci95"], "in", [-0.02, 0.02]) for d in diffs.values()]),
        },
        {
            "id": f"{section}_paper_attacks_no_loss",
            "claim": f"at {rule}, under the paper's single- and two-step attacks, dual/resync loses at most 2 "
            "points against dual/paper",
            "measured": means,
            "verdict": _all([decide(d["ci95"], ">=", -0.02) for d in diffs.values()]),
        },
        {
            "id": f"{section}_clean",
            "claim": f"at {rule}, dual/resync keeps >= 99% of the clean return on clean episodes",
            "measured": {"retention": clean["retention"]},
            "verdict": decide(clean["retention_ci95"], ">=", 0.99),
        },
    ]
