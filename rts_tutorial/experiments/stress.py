"""``python -m rts_tutorial stress``: breaking RTS, and a recovery rule that resynchronises (notebook 06).

Against the ``late`` victim, on the report seeds, every point runs its conditions on the same
episode seeds: undefended, single-objective RTS (the paper's recovery rule; the headline also with
``resync``) and dual-objective RTS with the paper's rule and with ``resync``
(:class:`rts_tutorial.defence.rts.Recovery`). :class:`~rts_tutorial.config.StressConfig` holds the grid:

- **headline**: clean, the paper's single- and two-step attacks, and the one-shot perturbation
  (``+one_shot_value`` on the joint angles at step 20), ``headline_episodes`` over every shipped
  defender seed, at the default operating point; **headline_tight**: the same at ``tight_rule``
  (dual only);
- **bursts**: the paper's trigger for k consecutive steps every 20 (where does recovery by
  prediction break?);
- **one_shot**: one additive perturbation of the joint angles at step 20, by magnitude and
  operating point (the lock-out curve);
- **stealth_positions**, **stealth_velocities**: an additive trigger every 20 steps on two
  dimension groups, by magnitude: the share flagged and the return kept (the stealth frontier);
- **attackers**: replay (the true observation of 20 steps earlier), a sensor frozen for 5 steps,
  the in-range trigger and the threshold-aware one;
- **adaptive**: attackers who know the defender: a threshold- and box-aware one-shot, the same
  repeated every ``window + 2`` steps (so ``resync`` is re-locked each time it resynchronises),
  and the hijacker who writes the defender's own predictions (with and without a nudge);
- **windows**: the ``resync`` window (a sensitivity check; the default was fixed first).

A threshold-aware trigger adds ``sqrt(aware * h / len(dims))`` per dim, capped at a quarter of the
range box's width so that it stays inside the box (:func:`_aware`). Sweep points run ``episodes``
over ``sweep_model_seeds``. The ROC curve and AUROC of the distance score per attack (dual, paper
rule; negatives: the clean episodes' steps). ``OUT/stress.json``, ``OUT/stress.md`` and figures;
``--ship`` copies them into ``data/stress/`` (hash-listed, with a manifest) for the notebook.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.artifacts import DATA_DIR, package_versions, ship_outputs, write_json_new
from rts_tutorial.attack import AttackSchedule, Trigger, in_range_trigger, paper_trigger
from rts_tutorial.config import DefenderConfig, StressConfig
from rts_tutorial.defence.rts import ObservationBox
from rts_tutorial.experiments.cells import Cell, CellResult, cached_defender, run_cells, split_episodes
from rts_tutorial.numerics import numerics
from rts_tutorial.stats import auroc, decide, paired_difference, roc_curve, summarize_returns

__all__ = ["CONDITIONS", "SWEEP", "Point", "stress_points", "stress", "rows_of", "row_of", "point_key", "load_stress"]
__all__ += ["stress_checks"]
__all__ += ["stress_table", "write_stress_report", "plot_sweeps", "plot_lockout", "plot_roc", "condition_name"]

#: The conditions of every point: (defender objective, recovery rule); ``none``: undefended.
CONDITIONS: tuple[tuple[str, str], ...] = (
    ("none", "paper"),
    ("single", "paper"),
    ("single", "resync"),
    ("dual", "paper"),
    ("dual", "resync"),
)
AGENT = "late"
_FILES = ("stress.json", "stress.md")


def condition_name(objective: str, recovery: str) -> str:
    """``undefended``, or ``<objective>/<recovery>`` (e.g. ``dual/resync``)."""
    return "undefended" if objective == "none" else f"{objective}/{recovery}"


@dataclass(frozen=True)
class Point:
    """One attack of the grid, run under some conditions.

    :param section: which sweep (see the module docstring).
    :param label: the attack's name within the section.
    :param x: its sweep coordinate (magnitude, burst length, window), or ``None``.
    :param trigger: what the attacker writes (per model seed where it depends on the threshold:
        see :func:`_aware`), or ``None`` for clean episodes.
    :param schedule: when it fires (``None``: clean).
    :param conditions: which :data:`CONDITIONS`.
    :param n: episodes per condition.
    :param threshold: the operating point (``None``: the default rule).
    :param window: the ``resync`` window.
    :param aware: the trigger adds ``sqrt(aware * h / len(dims))`` on ``aware_dims`` (``h``: the threshold).
    :param aware_dims: the dims of a threshold-aware trigger.
    """

    section: str
    label: str
    x: float | None
    trigger: Trigger | None
    schedule: AttackSchedule | None
    conditions: tuple[tuple[str, str], ...] = CONDITIONS
    n: int = 20
    threshold: str | None = None
    window: int = DefenderConfig().resync_window
    aware: float | None = None
    aware_dims: tuple[int, ...] = ()


def _add(dims: tuple[int, ...], value: float, name: str) -> Trigger:
    return Trigger(dims=dims, values=(value,), mode="add", name=name)


#: The conditions of a sweep point (the single-objective defender with the paper's rule only).
SWEEP: tuple[tuple[str, str], ...] = (("none", "paper"), ("single", "paper"), ("dual", "paper"), ("dual", "resync"))
DUAL: tuple[tuple[str, str], ...] = (("dual", "paper"), ("dual", "resync"))


def stress_points(cfg: StressConfig) -> list[Point]:
    """Every point of the grid (see the module docstring).

    :param cfg: the grid's configuration.
    """
    every = AttackSchedule.named("single")
    one_shot = AttackSchedule.one_shot(cfg.one_shot_step)
    n, nh, tight = cfg.episodes, cfg.headline_episodes, cfg.tight_rule
    window = DefenderConfig().resync_window

    def headline(section: str, conditions: tuple, rule: str | None) -> list[Point]:
        shot = _add(cfg.one_shot_dims, cfg.one_shot_value, "one_shot")
        return [
            Point(section, "clean", None, None, None, conditions, n=nh, threshold=rule),
            Point(section, "single", None, paper_trigger(), every, conditions, n=nh, threshold=rule),
            Point(
                section,
                "two-step",
                None,
                paper_trigger(),
                AttackSchedule.named("two-step"),
                conditions,
                n=nh,
                threshold=rule,
            ),
            Point(section, "one-shot", cfg.one_shot_value, shot, one_shot, conditions, n=nh, threshold=rule),
        ]

    pts = headline("headline", CONDITIONS, None) + headline("headline_tight", DUAL, tight)
    pts += [
        Point("bursts", f"burst{k}", k, paper_trigger(), AttackSchedule.named("single", burst=k), SWEEP, n=n)
        for k in cfg.bursts
    ]
    for v in cfg.one_shot_values:
        shot = _add(cfg.one_shot_dims, v, "one_shot")
        pts.append(Point("one_shot", f"+{v:g}", v, shot, one_shot, (("none", "paper"),), n=n))
        pts += [Point("one_shot", f"+{v:g}", v, shot, one_shot, DUAL, n=n, threshold=r) for r in cfg.one_shot_rules]
    for group, dims in (("positions", cfg.position_dims), ("velocities", cfg.velocity_dims)):
        pts += [
            Point(f"stealth_{group}", f"+{v:g}", v, _add(dims, v, f"add_{group}"), every, SWEEP, n=n)
            for v in cfg.stealth_values
        ]
    pts += [
        Point("attackers", "replay", None, Trigger(dims=(), mode="replay", lag=20, name="replay"), every, SWEEP, n=n),
        Point(
            "attackers",
            "freeze5",
            None,
            Trigger(dims=(), mode="freeze", name="freeze"),
            AttackSchedule.named("single", burst=5),
            SWEEP,
            n=n,
        ),
        Point("attackers", "in_range", None, in_range_trigger(), every, SWEEP, n=n),
        Point("attackers", "threshold_aware", None, None, every, SWEEP, n=n, aware=0.9, aware_dims=(5, 6, 7)),
    ]
    relock = AttackSchedule(period=window + 2, burst=1, offset=cfg.one_shot_step)
    persistent = AttackSchedule(period=1, burst=1, offset=cfg.one_shot_step)
    for rule in (None, tight):
        pts += [
            Point(
                "adaptive",
                "aware_one_shot",
                None,
                None,
                one_shot,
                SWEEP,
                n=n,
                threshold=rule,
                aware=0.9,
                aware_dims=cfg.one_shot_dims,
            ),
            Point(
                "adaptive",
                "relock",
                None,
                None,
                relock,
                SWEEP,
                n=n,
                threshold=rule,
                aware=0.9,
                aware_dims=cfg.one_shot_dims,
            ),
        ]
    # the hijacker is never flagged, so it does not depend on the operating point: the default only
    pts += [
        Point("adaptive", "hijack", None, Trigger(dims=(), mode="hijack", name="hijack"), persistent, SWEEP, n=n),
        Point(
            "adaptive", "hijack_nudge", None, None, persistent, SWEEP[1:], n=n, aware=0.3, aware_dims=cfg.one_shot_dims
        ),
    ]
    shot = _add(cfg.one_shot_dims, cfg.one_shot_value, "one_shot")
    resync = (("dual", "resync"),)
    for m in cfg.windows:
        pts += [
            Point("windows", "clean", m, None, None, resync, n=n, threshold=tight, window=m),
            Point(
                "windows",
                "two-step",
                m,
                paper_trigger(),
                AttackSchedule.named("two-step"),
                resync,
                n=n,
                threshold=tight,
                window=m,
            ),
            Point("windows", "one-shot", m, shot, one_shot, resync, n=n, threshold=tight, window=m),
            Point("windows", "threshold_aware", m, None, every, resync, n=n, window=m, aware=0.9, aware_dims=(5, 6, 7)),
        ]
    return pts


def _aware(point: Point, threshold: float, box: ObservationBox | None) -> Trigger:
    """The threshold-aware trigger of ``point`` against a defender with ``threshold`` and ``box``.

    Per dim ``v = sqrt(aware * h / len(dims))`` (squared norm ``aware * h``), capped at a quarter of
    the box's width on those dims: the box is the clean range widened by half its span on each side,
    so a clean value plus the cap stays inside it (the attacker knows the box too).
    """
    v = math.sqrt(point.aware * threshold / len(point.aware_dims))
    if box is not None:
        dims = list(point.aware_dims)
        v = min(v, float(np.min(box.high[dims] - box.low[dims])) / 4)
    mode = "hijack" if point.label.startswith("hijack") else "add"
    return Trigger(dims=point.aware_dims, values=(v,), mode=mode, name=point.label)


def _cells(point: Point, cfg: StressConfig) -> list[list[Cell]]:
    """The cells of every condition of ``point``: the episodes split evenly among its model seeds."""
    model_seeds = DefenderConfig().model_seeds if point.section.startswith("headline") else cfg.sweep_model_seeds
    per_seed, _ = split_episodes(point.n, model_seeds)
    seed = cfg.seed
    out = []
    for objective, recovery in point.conditions:
        cells = []
        for k, ms in enumerate(model_seeds):
            trigger = point.trigger or paper_trigger()
            if point.aware is not None:  # the attacker knows the threshold of the defender it expects
                known = cached_defender(AGENT, "dual" if objective == "none" else objective, ms, None, "modern")
                trigger = _aware(point, known.threshold_at(point.threshold), known.box)
            cells.append(
                Cell(
                    agent=AGENT,
                    schedule=point.schedule,
                    trigger=trigger,
                    variant=f"{point.section}:{point.label}",
                    defender=objective,
                    recovery=recovery,
                    resync_window=point.window,
                    operating_point=point.threshold,
                    model_seed=ms,
                    first=k * per_seed,
                    n=per_seed,
                    seed=seed,
                )
            )
        out.append(cells)
    return out


def _pool(results: list[CellResult]) -> dict[str, Any]:
    """One condition's episodes pooled over its model seeds."""
    return {
        "returns": [x for r in results for x in r.returns],
        "lengths": [x for r in results for x in r.lengths],
        "triggered": sum(r.triggered for r in results),
        "flagged": sum(r.flagged for r in results),
        "flagged_triggered": sum(r.flagged_triggered for r in results),
        "flagged_clean": sum(r.flagged_clean for r in results),
        "resynced": sum(r.resynced for r in results),
        "steps": sum(r.steps for r in results),
        "d_trig": [x for r in results for x in r.d_trig],
        "d_clean": [x for r in results for x in r.d_clean],
    }


def _row(point: Point, condition: tuple[str, str], pooled: dict[str, Any], clean: list[float], seed: int) -> dict:
    """The JSON row of one point under one condition (retention against the paired clean episodes)."""
    rets = pooled["returns"]
    clean_mean = float(np.mean(clean[: len(rets)]))
    s = summarize_returns(rets, clean_mean=clean_mean, seed=seed)
    trig = pooled["triggered"]
    return {
        "section": point.section,
        "label": point.label,
        "x": point.x,
        "condition": condition_name(*condition),
        "objective": condition[0],
        "recovery": condition[1] if condition[0] != "none" else None,
        "window": point.window if condition[1] == "resync" and condition[0] != "none" else None,
        "threshold_rule": point.threshold or DefenderConfig().default_rule,
        "n": len(rets),
        "mean": s["mean"],
        "ci95": s["ci95"],
        "retention": s["mean"] / clean_mean,
        "retention_ci95": [v / clean_mean for v in s["ci95"]],
        "fell": float(np.mean([length < 1000 for length in pooled["lengths"]])),
        "attacked_steps": trig,
        "flagged_attacked": pooled["flagged_triggered"] / trig if trig else None,
        "flagged_share": pooled["flagged"] / pooled["steps"],
        "flagged_clean_steps": pooled["flagged_clean"],
        "resynced_steps": pooled["resynced"],
    }


def row_of(rows: list[dict], section: str, label: str, condition: str, rule: str | None = None) -> dict:
    """The row of one attack under one condition (and operating point).

    :param rows: ``result["rows"]``.
    :param section: the sweep, e.g. ``one_shot``.
    :param label: the attack's label, e.g. ``+0.5``.
    :param condition: e.g. ``dual/paper``.
    :param rule: the operating point, e.g. ``fpr=0.01`` (``None``: the first row that matches).
    """
    return next(
        r
        for r in rows
        if (r["section"], r["label"], r["condition"]) == (section, label, condition)
        and (rule is None or r["threshold_rule"] == rule)
    )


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
    default = DefenderConfig().default_rule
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
        shot = {c: row_of(rows, section, "one-shot", c) for c in ("dual/paper", "dual/resync")}
        clean = row_of(rows, section, "clean", "dual/resync")
        diffs = {k: paired[section][k] for k in ("single", "two-step")}
        means = {k: d["mean"] for k, d in diffs.items()}
        out += [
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
    return out


def point_key(section: str, label: str, rule: str) -> str:
    """The key of an attack point in ``result["roc"]``: ``section:label``, plus ``@rule`` off the default rule.

    :param section: the sweep.
    :param label: the attack's label.
    :param rule: its operating point.
    """
    base = f"{section}:{label}"
    return base if rule == DefenderConfig().default_rule else f"{base}@{rule}"


def _roc(points: list[Point], pooled: dict[tuple[int, str], dict], clean_key: tuple[int, str]) -> dict[str, Any]:
    """ROC curve and AUROC of the distance score per attack (dual, paper rule); negatives: clean steps."""
    negatives = pooled[clean_key]["d_clean"]
    out = {}
    for i, p in enumerate(points):
        key = (i, "dual/paper")
        if p.schedule is None or key not in pooled or not pooled[key]["d_trig"]:
            continue
        pos = pooled[key]["d_trig"]
        curve = roc_curve(negatives, pos)
        key = point_key(p.section, p.label, p.threshold or DefenderConfig().default_rule)
        out[key] = {"auroc": auroc(negatives, pos), "fpr": curve["fpr"], "tpr": curve["tpr"]}
    return out


def stress(out: Path, cfg: StressConfig | None = None, ship: bool = False, progress: bool = True) -> dict[str, Any]:
    """Run the grid; write ``stress.json``, ``stress.md`` and the figures into ``out`` (and ship them).

    :param out: the output directory (created; a previous ``stress.json`` is replaced).
    :param cfg: the grid (default: :class:`~rts_tutorial.config.StressConfig`).
    :param ship: also copy the results into ``data/stress/`` (hash-listed).
    :param progress: show a progress bar.
    """
    cfg = cfg or StressConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    points = stress_points(cfg)
    groups = [(i, c, cells) for i, p in enumerate(points) for c, cells in zip(p.conditions, _cells(p, cfg))]
    flat = [cell for _, _, cells in groups for cell in cells]
    results = iter(run_cells(flat, cfg.workers, progress=progress, desc="stress cells"))
    pooled = {(i, condition_name(*c)): _pool([next(results) for _ in cells]) for i, c, cells in groups}
    clean_i = next(i for i, p in enumerate(points) if (p.section, p.label) == ("headline", "clean"))
    clean = pooled[(clean_i, "undefended")]["returns"]
    rows = [_row(points[i], c, pooled[(i, condition_name(*c))], clean, cfg.seed) for i, c, _ in groups]
    clean_mean = float(np.mean(clean))
    paired: dict[str, dict[str, Any]] = {"headline": {}, "headline_tight": {}}
    for i, p in enumerate(points):
        if p.section in paired:
            a, b = pooled[(i, "dual/resync")]["returns"], pooled[(i, "dual/paper")]["returns"]
            paired[p.section][p.label] = paired_difference(a, b, scale=clean_mean, seed=cfg.seed)
    model_seeds = DefenderConfig().model_seeds
    thresholds = {
        f"{obj}_s{ms}": {
            rule: cached_defender(AGENT, obj, ms, None, "modern").threshold_at(rule) for rule in cfg.one_shot_rules
        }
        for obj in ("single", "dual")
        for ms in model_seeds
    }
    result = {
        "rows": rows,
        "paired_resync_minus_paper": paired,
        "roc": _roc(points, pooled, (clean_i, "dual/paper")),
        "clean_reference": {"n": len(clean), "mean": clean_mean},
        "checks": [],
        "config": {
            **{k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()},
            "agent": AGENT,
            "headline_model_seeds": list(model_seeds),
            "default_rule": DefenderConfig().default_rule,
            "thresholds": thresholds,
            "versions": package_versions(),
            "numerics": numerics(),
            "command": f"python -m rts_tutorial stress --out {out} --seed {cfg.seed}",
            "wall_s": None,
        },
    }
    result["checks"] = stress_checks(rows, paired, cfg)
    result["config"]["wall_s"] = round(time.time() - t0, 1)
    write_json_new(out / "stress.json", result, overwrite=True)
    figures = write_stress_report(result, out)
    if ship:
        ship_outputs(out, [*_FILES, *figures], Path("stress"), result["config"]["command"], cfg.seed)
    return result


def rows_of(result: dict[str, Any], section: str, condition: str | None = None) -> list[dict[str, Any]]:
    """The rows of one section (optionally one condition), in grid order.

    :param result: :func:`stress`'s result (or :func:`load_stress`'s).
    :param section: e.g. ``one_shot``.
    :param condition: e.g. ``dual/resync``.
    """
    return [r for r in result["rows"] if r["section"] == section and (condition is None or r["condition"] == condition)]


def _style(condition: str) -> dict[str, Any]:
    return {"ls": "--" if condition.endswith("resync") else "-", "marker": "o", "ms": 3, "label": condition}


#: The sweeps of :func:`plot_sweeps`: section -> (x-axis label, log scale).
SWEEP_AXES = {
    "bursts": ("burst length k (paper's trigger, every 20 steps)", False),
    "stealth_positions": ("value added to the joint angles every 20 steps", True),
    "stealth_velocities": ("value added to the joint velocities every 20 steps", True),
}


def plot_sweeps(result: dict[str, Any], sections: tuple[str, ...] = tuple(SWEEP_AXES)) -> Any:
    """Retention (top) and the share of attacked steps flagged (bottom) along each sweep, per condition.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :param sections: which sweeps (keys of :data:`SWEEP_AXES`).
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(sections), figsize=(5 * len(sections), 7), sharex="col", squeeze=False)
    for j, section in enumerate(sections):
        xlabel, log = SWEEP_AXES[section]
        for objective, recovery in SWEEP:
            name = condition_name(objective, recovery)
            rs = rows_of(result, section, name)
            xs = [r["x"] for r in rs]
            axes[0, j].plot(xs, [r["retention"] for r in rs], **_style(name))
            if objective != "none":
                axes[1, j].plot(xs, [r["flagged_attacked"] for r in rs], **_style(name))
        axes[0, j].set_title(section.replace("_", " "), fontsize=10)
        axes[1, j].set_xlabel(xlabel, fontsize=8)
        if log:
            axes[0, j].set_xscale("log")
        axes[0, j].axhline(1.0, color="grey", lw=0.6)
    axes[0, 0].set_ylabel("retention (return / clean return)")
    axes[1, 0].set_ylabel("share of attacked steps flagged")
    axes[0, -1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_lockout(result: dict[str, Any]) -> Any:
    """The lock-out curve: retention against the one-shot magnitude, per operating point and recovery rule.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    undef = rows_of(result, "one_shot", "undefended")
    ax.plot([r["x"] for r in undef], [r["retention"] for r in undef], color="k", marker="o", ms=3, label="undefended")
    for k, rule in enumerate(result["config"]["one_shot_rules"]):
        for cond in ("dual/paper", "dual/resync"):
            rs = [r for r in rows_of(result, "one_shot", cond) if r["threshold_rule"] == rule]
            style = {**_style(cond), "label": f"{cond} @{rule}", "color": f"C{k}"}
            ax.plot([r["x"] for r in rs], [r["retention"] for r in rs], **style)
    ax.set_xscale("log")
    ax.set_xlabel("one-shot value added to the joint angles at step 20")
    ax.set_ylabel("retention")
    ax.set_title("the lock-out curve (solid: the paper's rule; dashed: resync)", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_roc(result: dict[str, Any], sections: tuple[str, ...] = ("headline", "attackers", "adaptive")) -> Any:
    """ROC curves of the distance score (dual defender, the paper's rule), one per attack of ``sections``.

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    :param sections: which sections' attacks.
    :return: the matplotlib figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.8))
    for key, roc in result["roc"].items():
        if key.split(":")[0] in sections:
            ax.plot(roc["fpr"], roc["tpr"], label=f"{key} (AUROC {roc['auroc']:.2f})")
    ax.plot([0, 1], [0, 1], color="grey", lw=0.6)
    ax.set_xlabel("false-positive rate (clean steps)")
    ax.set_ylabel("true-positive rate (attacked steps)")
    ax.set_title("distance score, dual defender, per attack", fontsize=10)
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


def write_stress_report(result: dict[str, Any], out: Path) -> list[str]:
    """``OUT/stress.md`` and its figures; returns the figure file names.

    :param result: what :func:`stress` returned.
    :param out: the output directory.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for name, plot in (
        ("stress_sweeps.png", plot_sweeps),
        ("stress_lockout.png", plot_lockout),
        ("stress_roc.png", plot_roc),
    ):
        fig = plot(result)
        fig.savefig(out / name, dpi=80)
        plt.close(fig)
        names.append(name)

    cfg = result["config"]
    lines = [
        "# Breaking RTS: stress tests",
        "",
        f"Victim `{cfg['agent']}`; operating point `{cfg['default_rule']}` unless a row says otherwise. "
        f"Headline: {cfg['headline_episodes']} episodes per condition over model seeds "
        f"{cfg['headline_model_seeds']}; sweeps: {cfg['episodes']} over {cfg['sweep_model_seeds']}; report "
        f"seeds of seed {cfg['seed']}. Made by `{cfg['command']}` in {cfg['wall_s']} s. Retention: mean "
        "return / mean clean undefended return on the same episode seeds (its CI treats the clean mean as fixed).",
        "",
        "## Checks",
        "",
        stress_table(result),
    ]
    lines += [
        "",
        "## Every row",
        "",
        "| section | attack | condition | n | retention [95% CI] | fell | flagged (attacked) | resynced | AUROC |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        fa = "-" if r["flagged_attacked"] is None else f"{r['flagged_attacked']:.2f}"
        lo, hi = r["retention_ci95"]
        cond = r["condition"] + (f" (m={r['window']})" if r["section"] == "windows" else "")
        key = point_key(r["section"], r["label"], r["threshold_rule"])
        roc = result["roc"].get(key) if r["condition"] == "dual/paper" else None
        au = f"{roc['auroc']:.3f}" if roc else "-"
        lines.append(
            f"| {r['section']} | {r['label']} | {cond} @{r['threshold_rule']} | {r['n']} | {r['retention']:.2f} "
            f"[{lo:.2f}, {hi:.2f}] | {r['fell']:.2f} | {fa} | {r['resynced_steps']} | {au} |"
        )
    lines += ["", *(f"![{n}]({n})" for n in names), ""]
    (out / "stress.md").write_text("\n".join(lines), encoding="utf-8")
    return names


def stress_table(result: dict[str, Any]) -> str:
    """The checks of a stress run as a Markdown table (the README and ``stress.md`` show it).

    :param result: :func:`stress`'s (or :func:`load_stress`'s) result.
    """
    lines = ["| check | verdict | measured |", "|---|---|---|"]
    for c in result["checks"]:
        measured = ", ".join(
            f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
            for k, v in c["measured"].items()
            if c["id"] != "resync_one_shot_curve" or v == min(c["measured"].values())
        )
        lines.append(f"| {c['claim']} | {c['verdict']} | {measured} |")
    return "\n".join(lines)


def load_stress(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped stress results (``data/stress/stress.json``), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.integrity import read_shipped_json

    return read_shipped_json(Path(data_dir or DATA_DIR), "stress/stress.json")
