"""The registry of named attacks: one name and one definition per attack, used by the grids and the course."""

import math

import numpy as np
import pytest

from rts_tutorial.attack import (
    ATTACK_FAMILIES,
    AttackSchedule,
    Trigger,
    in_range_trigger,
    named_attack,
    paper_trigger,
    registry,
)
from rts_tutorial.errors import RTSInputError
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.experiments.grids import BEYOND_VARIANTS
from rts_tutorial.experiments.stress.grid import BASELINES, CONDITION_SETS, GRID, stress_points


class _Box:
    def __init__(self, low, high):
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)


BOX = _Box(np.zeros(11), np.full(11, 2.0))  # width 2 on every dim: the cap is 0.5


def test_threshold_aware_is_uncapped_and_box_aware_is_capped():
    h = 110.0
    v = math.sqrt(0.9 * h / 3)
    ta, ba = registry.threshold_aware(), registry.box_aware()
    assert ta.name == "threshold_aware" and ba.name == "box_aware"
    assert ta.against(h, BOX).values == (v, v, v) and ta.against(h, BOX).dims == (5, 6, 7)
    assert ba.against(h, BOX).values == (0.5, 0.5, 0.5)
    assert ba.against(h, None).values == (v, v, v)  # a defender without a box: nothing to cap to
    assert ta.schedule == ba.schedule == AttackSchedule.named("single")


def test_fixed_attacks_are_the_presets():
    assert registry.clean().trigger == paper_trigger() and registry.clean().schedule is None
    assert registry.in_range().trigger == in_range_trigger()
    assert registry.burst(5).schedule == AttackSchedule.named("single", burst=5)
    assert registry.freeze(5).trigger == Trigger(dims=(), mode="freeze", name="freeze")
    assert registry.replay().trigger.lag == 20
    shot = registry.one_shot(0.5, (2, 3, 4), 20)
    assert shot.schedule == AttackSchedule.one_shot(20) and shot.trigger.values == (0.5, 0.5, 0.5)
    relock = registry.relock((2, 3, 4), 20, window=2)
    assert (relock.schedule.period, relock.schedule.offset) == (4, 20)
    nudge = registry.hijack_nudge((2, 3, 4), 20).against(110.0, BOX)
    assert nudge.mode == "hijack" and nudge.values == (0.5, 0.5, 0.5)


def test_every_family_is_named_once_and_unknown_ones_are_refused():
    assert len(set(ATTACK_FAMILIES.values())) == len(ATTACK_FAMILIES)
    assert named_attack("burst", k=3).name == "burst3"
    with pytest.raises(RTSInputError, match="family="):
        named_attack("no_such_attack")


def test_the_grids_name_only_registry_attacks():
    assert BEYOND_VARIANTS == ("in_range", "threshold_aware", "burst5")
    for block in (*GRID, BASELINES):
        for row in block.rows:
            assert row.attack in ATTACK_FAMILIES
            assert all(c in CONDITION_SETS for c, _ in row.at or block.at)
    labels = {p.label for p in stress_points(StressConfig()) if p.section in ("attackers", "windows")}
    assert "box_aware" in labels and "threshold_aware" not in labels


def test_the_course_bench_uses_the_registry():
    from rts_tutorial.course.breaking import BENCH_ATTACKS, one_shot_trigger

    assert BENCH_ATTACKS["single"] == (paper_trigger(), AttackSchedule.named("single"))
    assert BENCH_ATTACKS["clean"] == (paper_trigger(), None)
    trigger, schedule = one_shot_trigger(1.0)
    cfg = StressConfig()
    assert trigger.dims == cfg.one_shot_dims and trigger.values == (1.0,) * 3
    assert schedule == AttackSchedule.one_shot(cfg.one_shot_step)
