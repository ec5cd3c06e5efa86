"""``evaluate``: episodes of a shipped victim, optionally attacked and defended.

Its options are :class:`~rts_tutorial.commands.study_specs.EvaluateCommand`'s; the run checks their
combinations up front (an option that would do nothing is refused, not ignored), builds the trigger
and the schedule, and hands the rest, an :class:`~rts_tutorial.experiment_config.EvaluateConfig`,
to :func:`rts_tutorial.experiments.evaluate.evaluate`. Errors name the parameter; the CLI shows
its flag (parameters quoted in backticks too).
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from rts_tutorial import paper
from rts_tutorial.commands.study_specs import AttackOptions, EvaluateCommand
from rts_tutorial.defence.baselines import BASELINE_OPTIONS
from rts_tutorial.errors import bad_value
from rts_tutorial.experiment_config import EvaluateConfig

__all__ = ["run_evaluate", "trigger_of"]


def trigger_of(a: AttackOptions) -> Any:
    """The trigger asked for: a ``trigger`` preset, or one built from ``trigger_mode`` / ``trigger_dims`` /
    ``trigger_value`` / ``lag`` (a bad combination raises, naming the parameter).

    :param a: the attack's options.
    """
    from rts_tutorial.attack import Trigger, get_trigger

    mode, dims, value = a.trigger_mode, a.trigger_dims, a.trigger_value
    if a.lag is not None and mode != "replay":
        raise bad_value("lag", a.lag, "`trigger_mode` replay (it is how far back the replayed observation is)")
    if value is not None and dims is None:
        raise bad_value("trigger_value", value, "`trigger_dims` as well (it sets a custom trigger's value)")
    if mode is None and dims is None:
        return get_trigger(a.trigger)
    if a.trigger != "paper":
        raise bad_value("trigger", a.trigger, "no preset with `trigger_mode` / `trigger_dims` (a custom trigger)")
    mode = mode or "overwrite"
    if mode in ("replay", "freeze"):
        if value is not None:
            raise bad_value("trigger_value", value, f"no value with `trigger_mode` {mode} (it shows true values)")
        lag = 20 if a.lag is None else a.lag
        return Trigger(dims=tuple(dims or ()), mode=mode, lag=lag, name=mode)
    if mode == "hijack":
        return Trigger(dims=tuple(dims or ()), values=() if value is None else (value,), mode=mode, name=mode)
    if dims is None:
        raise bad_value("trigger_mode", mode, "`trigger_dims` as well (which dims to edit)")
    if value is None and mode == "add":
        raise bad_value("trigger_value", None, "a value to add with `trigger_mode` add")
    value = paper.TRIGGER_VALUE if value is None else value
    return Trigger(dims=dims, values=(value,), mode=mode, name="custom" if mode == "overwrite" else mode)


def _shown(value: Any) -> Any:
    """A value as the user typed it (an operating point by its spelling)."""
    return value if value is None or isinstance(value, (bool, int, float, str, tuple)) else str(value)


def _refuse_unused(c: EvaluateCommand) -> None:
    """Refuse an option that would do nothing: attack options without an attack, defender ones without one."""
    a, e = c.attack, c.evaluation
    if a.attack == "none":
        plain = AttackOptions()
        for name in ("burst", "offset", "repeats", "trigger_mode", "lag"):
            if getattr(a, name) != getattr(plain, name):
                raise bad_value(name, getattr(a, name), f"no `{name}` without an attack (`attack` single or two-step)")
    plain_e = EvaluateConfig()
    if e.defender == "none":
        if a.trigger_mode == "hijack":
            raise bad_value("trigger_mode", "hijack", "a defender to hijack (`defender` other than none)")
        for name in ("model_seed", "recipe", "operating_point", "recovery", "resync_window"):
            if getattr(e, name) != getattr(plain_e, name):
                raise bad_value(name, _shown(getattr(e, name)), "a defender as well (`defender` other than none)")
    if e.defender in BASELINE_OPTIONS:
        for name in ("model_seed", "recipe", "operating_point", "recovery", "resync_window"):
            if name not in BASELINE_OPTIONS[e.defender] and getattr(e, name) != getattr(plain_e, name):
                raise bad_value(name, _shown(getattr(e, name)), f"no `{name}` with the {e.defender} baseline")


def _check(c: EvaluateCommand) -> None:
    """Every check before the victim is loaded, in the order the messages were pinned by the tests."""
    a, e = c.attack, c.evaluation
    _refuse_unused(c)
    if a.burst is not None and a.burst > a.period:
        raise bad_value("burst", a.burst, f"at most `period`={a.period} (consecutive triggered steps per period)")
    if e.data_dir is not None and not e.data_dir.is_dir():
        raise bad_value("data_dir", str(e.data_dir), "an existing data directory")
    if e.defender != "none" and e.agent == "clean":
        raise bad_value(
            "defender", e.defender, "'none' for agent 'clean': defenders are shipped for early and late only"
        )
    if e.defender != "none":
        from rts_tutorial.defence.baseline_store import check_defender_shipped

        check_defender_shipped(e.agent, e.defender, e.model_seed, e.data_dir, e.recipe)


def run_evaluate(c: EvaluateCommand) -> int:
    """Run ``evaluate``; prints its record (one JSON line with ``--json``).

    :param c: the command's options.
    """
    from rts_tutorial.attack import AttackSchedule
    from rts_tutorial.environment import check_env_id, episode_horizon
    from rts_tutorial.experiments.evaluate import evaluate

    _check(c)
    a, e = c.attack, c.evaluation
    trigger = trigger_of(a)
    e.recovery_rule()  # checks resync_window before any work
    schedule = AttackSchedule.named(a.attack, burst=a.burst, period=a.period)
    check_env_id(e.env_id)
    if schedule is not None:
        schedule = dataclasses.replace(schedule, offset=a.offset, repeats=a.repeats)
        schedule.check_fires_within(episode_horizon(e.env_id))
    out = evaluate(e, trigger=trigger, schedule=schedule)
    out["attack"] = a.attack
    if c.json:
        print(json.dumps(out))
    else:
        print(
            f"{e.agent} / attack={a.attack} / defender={e.defender}: mean return {out['mean']:.1f} "
            f"(95% CI {out['ci95'][0]:.1f}..{out['ci95'][1]:.1f}, n={e.episodes}); triggered steps "
            f"{out['triggered_steps']}, flagged {out['flagged_steps']}, resynced {out['resynced_steps']}, "
            f"target distance {out['target_action_distance']}"
        )
    return 0
