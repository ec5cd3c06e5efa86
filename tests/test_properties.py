"""Property-based tests (hypothesis) of the attack and defence building blocks.

- a :class:`Trigger` changes exactly its dims, to (overwrite) or by (add) exactly its values;
- an :class:`AttackSchedule` fires on exactly ``t >= offset and (t - offset) % period < burst``, and
  :class:`TriggerWrapper` on a real Hopper marks ``info["triggered"]`` on exactly those steps;
- :class:`RTSDefender` hands the agent only a fresh finite float64 vector of the right shape, never
  warns, and flags everything that is not a finite real numeric vector of that shape;
- :func:`calibrate_threshold` never has an empirical false-positive rate above the target.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rts_tutorial.attack import AttackSchedule, Trigger, TriggerWrapper
from rts_tutorial.defence import DynamicsModel, RTSDefender, calibrate_threshold
from rts_tutorial.environment import make_env
from rts_tutorial.errors import RTSInputError

OBS_DIM, ACT_DIM = 11, 3
FINITE = st.floats(allow_nan=False, allow_infinity=False)
FINITE_OBS = hnp.arrays(np.float64, OBS_DIM, elements=FINITE)


# ----------------------------------------------------------------------------- Trigger
@st.composite
def triggers(draw: st.DrawFn) -> tuple[Trigger, tuple[int, ...], tuple[float, ...]]:
    """A valid trigger and the per-dim values it must write (a single value is broadcast)."""
    dims = tuple(draw(st.lists(st.integers(0, OBS_DIM - 1), min_size=1, max_size=OBS_DIM, unique=True)))
    if draw(st.booleans()):
        values = (draw(FINITE),)
        per_dim = values * len(dims)
    else:
        values = tuple(draw(st.lists(FINITE, min_size=len(dims), max_size=len(dims))))
        per_dim = values
    mode = draw(st.sampled_from(["overwrite", "add"]))
    return Trigger(dims=dims, values=values, mode=mode), dims, per_dim


@given(trig=triggers(), obs=FINITE_OBS)
def test_trigger_changes_exactly_its_dims_by_exactly_its_values(trig, obs) -> None:
    trigger, dims, per_dim = trig
    original = obs.copy()
    with np.errstate(over="ignore"):  # "add" near the float limits overflows to inf, as plain addition does
        out = trigger.apply(obs)
        expected_added = {d: np.float64(original[d]) + np.float64(v) for d, v in zip(dims, per_dim)}
    assert out.shape == obs.shape and out.dtype == np.float64
    np.testing.assert_array_equal(obs, original)  # a copy: the input is untouched
    others = [d for d in range(OBS_DIM) if d not in dims]
    np.testing.assert_array_equal(out[others], original[others])
    for d, v in zip(dims, per_dim):
        want = v if trigger.mode == "overwrite" else expected_added[d]
        assert out[d] == want or (np.isnan(out[d]) and np.isnan(want)), (d, out[d], want)


@given(trig=triggers(), batch=hnp.arrays(np.float64, st.tuples(st.integers(1, 4), st.just(OBS_DIM)), elements=FINITE))
def test_trigger_on_a_batch_edits_every_row_alike(trig, batch) -> None:
    trigger = trig[0]
    with np.errstate(over="ignore"):
        out = trigger.apply(batch)
        rows = np.stack([trigger.apply(row) for row in batch])
    np.testing.assert_array_equal(out, rows)


# ----------------------------------------------------------------------------- AttackSchedule
@st.composite
def schedules(draw: st.DrawFn, max_period: int = 60, max_offset: int = 100) -> AttackSchedule:
    period = draw(st.integers(1, max_period))
    burst = draw(st.integers(1, period))
    offset = draw(st.integers(0, max_offset))
    return AttackSchedule(period=period, burst=burst, offset=offset)


def _fires(s: AttackSchedule, t: int) -> bool:
    return t >= s.offset and (t - s.offset) % s.period < s.burst


@given(s=schedules(), far=st.lists(st.integers(0, 10**9), max_size=20))
def test_schedule_fires_on_exactly_the_stated_steps(s: AttackSchedule, far: list[int]) -> None:
    horizon = s.offset + 3 * s.period + 5
    assert s.triggered_steps(horizon) == [t for t in range(horizon) if _fires(s, t)]
    for t in far:
        assert s.is_triggered(t) == _fires(s, t)
    # exactly ``burst`` triggered steps in every full period after the offset, none before it
    assert not any(s.is_triggered(t) for t in range(s.offset))
    assert sum(s.is_triggered(t) for t in range(s.offset, s.offset + s.period)) == s.burst


@given(period=st.integers(-5, 30), burst=st.integers(-5, 40), offset=st.integers(-5, 30))
def test_an_invalid_schedule_is_refused(period: int, burst: int, offset: int) -> None:
    valid = period >= 1 and 1 <= burst <= period and offset >= 0
    if valid:
        AttackSchedule(period=period, burst=burst, offset=offset)
    else:
        with pytest.raises(RTSInputError):
            AttackSchedule(period=period, burst=burst, offset=offset)


@pytest.fixture(scope="module")
def hopper() -> Any:
    env = make_env()
    yield env
    env.close()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(s=schedules(max_period=20, max_offset=30), trig=triggers(), seed=st.integers(0, 2**31 - 1))
def test_trigger_wrapper_marks_exactly_the_scheduled_steps(hopper, s, trig, seed) -> None:
    trigger = trig[0]
    env = TriggerWrapper(hopper, trigger, s)  # not closed: the base env is shared by the examples
    obs, info = env.reset(seed=seed)
    marked, expected = [], []
    with np.errstate(over="ignore"):
        for t in range(41):
            assert info["t"] == t
            marked.append(info["triggered"])
            expected.append(s.is_triggered(t))
            clean = info["clean_obs"]
            want = trigger.apply(clean) if info["triggered"] else clean
            np.testing.assert_array_equal(obs, want)
            if t == 40:
                break
            obs, _, terminated, truncated, info = env.step(np.zeros(ACT_DIM))
            if terminated or truncated:
                break
    assert marked == expected, f"{s}: marked {[t for t, m in enumerate(marked) if m]}"
    assert env.n_triggered == sum(expected)


# ----------------------------------------------------------------------------- RTSDefender
class FeedEnv(gym.Env):
    """A stub env whose reset and step return, in turn, the given observations (anything at all)."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)

    def __init__(self, feed: list[Any]) -> None:
        self.feed = list(feed)

    def reset(self, seed: int | None = None, options: Any = None) -> tuple[Any, dict]:
        return self.feed.pop(0), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        return self.feed.pop(0), 0.0, False, False, {}


_INT_DTYPES = [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]
_ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
_BIG = st.sampled_from([1e308, -1e308, 1.7976931348623157e308, 3.4e38, 1e200, 1e-320, -0.0])
_FLOATISH = st.one_of(FINITE, _ANY_FLOAT, _BIG)
_SHAPES = st.sampled_from([(), (0,), (1,), (OBS_DIM - 1,), (OBS_DIM + 1,), (1, OBS_DIM), (OBS_DIM, 1), (2, OBS_DIM)])
_JUNK_SCALAR = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    _ANY_FLOAT,
    st.complex_numbers(),
    st.text(max_size=5),
    st.sampled_from(["1.0", "nan", "0", "1e3", ""]),
    st.binary(max_size=4),
)


_LONGDOUBLE = st.lists(st.one_of(FINITE, st.just("1e4000"), st.just("-1e5000")), min_size=OBS_DIM, max_size=OBS_DIM)


OBSERVATIONS = st.one_of(
    # right shape, real numeric dtype: accepted when finite
    FINITE_OBS,
    hnp.arrays(np.float64, OBS_DIM, elements=_FLOATISH),
    st.sampled_from([np.float16, np.float32]).flatmap(lambda dt: hnp.arrays(dt, OBS_DIM)),
    _LONGDOUBLE.map(lambda v: np.array([np.longdouble(x) for x in v], dtype=np.longdouble)),  # finite, not in float64
    st.sampled_from(_INT_DTYPES).flatmap(lambda dt: hnp.arrays(dt, OBS_DIM)),
    st.lists(st.integers(-(2**70), 2**70), min_size=OBS_DIM, max_size=OBS_DIM),
    st.lists(st.one_of(st.integers(), _FLOATISH), min_size=OBS_DIM, max_size=OBS_DIM).map(tuple),
    st.lists(st.sampled_from([2**1024, -(2**1100), 10**400]) | st.integers(-5, 5), min_size=OBS_DIM, max_size=OBS_DIM),
    _LONGDOUBLE.map(lambda v: [np.longdouble(x) for x in v]),
    # never accepted
    hnp.arrays(np.bool_, OBS_DIM),
    st.lists(st.booleans(), min_size=OBS_DIM, max_size=OBS_DIM),
    hnp.arrays(np.complex128, OBS_DIM),
    hnp.arrays(np.complex64, OBS_DIM, elements=st.complex_numbers(width=64, allow_nan=False, allow_infinity=False)),
    hnp.arrays(hnp.unicode_string_dtypes(max_len=4), OBS_DIM),
    hnp.arrays(hnp.byte_string_dtypes(max_len=4), OBS_DIM),
    st.lists(st.sampled_from(["1.0", "2", "nan", "1e3"]), min_size=OBS_DIM, max_size=OBS_DIM),
    st.lists(_JUNK_SCALAR, min_size=OBS_DIM, max_size=OBS_DIM).map(lambda v: np.array(v, dtype=object)),
    st.lists(FINITE, min_size=OBS_DIM, max_size=OBS_DIM).map(lambda v: np.array(v, dtype=object)),
    st.lists(_JUNK_SCALAR, min_size=OBS_DIM, max_size=OBS_DIM),
    st.lists(st.lists(FINITE, min_size=1, max_size=2), min_size=OBS_DIM, max_size=OBS_DIM),
    _SHAPES.flatmap(lambda shape: hnp.arrays(np.float64, shape, elements=FINITE)),
    st.lists(FINITE, max_size=OBS_DIM + 2).filter(lambda v: len(v) != OBS_DIM),
    _JUNK_SCALAR,
    st.dictionaries(st.text(max_size=2), FINITE, max_size=2),
)


def acceptable(obs: Any) -> bool:
    """The documented rule: a finite real numeric vector of shape ``(obs_dim,)``.

    A NumPy array of an integer dtype or a floating dtype up to float64 (extended precision is refused),
    or a list / tuple of ints and floats (no bools), whose float64 values are all finite. A Python int
    too large for a float64 is not a finite float64 value.
    """
    if isinstance(obs, (list, tuple)):
        if len(obs) != OBS_DIM:
            return False
        if not all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_)) for v in obs
        ):
            return False
        try:
            with np.errstate(all="ignore"):
                vals = [float(v) for v in obs]
        except OverflowError:
            return False
        return all(math.isfinite(v) for v in vals)
    kind = obs.dtype.kind if isinstance(obs, np.ndarray) else ""
    real = kind in ("i", "u") or (kind == "f" and obs.dtype.itemsize <= 8)
    if real and obs.shape == (OBS_DIM,):
        with np.errstate(all="ignore"):
            return bool(np.all(np.isfinite(obs.astype(np.float64))))
    return False


def as_float64(obs: Any) -> np.ndarray:
    with np.errstate(all="ignore"):
        return np.array([float(v) for v in obs], dtype=np.float64)


torch.manual_seed(0)
MODEL = DynamicsModel(OBS_DIM, ACT_DIM, (8,))
THRESHOLD = 5.0


def _check_agent_obs(obs: Any, env: RTSDefender) -> None:
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float64 and obs.shape == (OBS_DIM,), repr(obs)
    assert np.all(np.isfinite(obs)), obs
    # a fresh copy: editing it in place does not touch the defender's state (its next prediction's seed)
    state = env.state.copy()
    obs.fill(-7.0)
    np.testing.assert_array_equal(env.state, state)


_ZERO_ACTIONS = [np.zeros(ACT_DIM)] * 4


@settings(max_examples=300, deadline=None)
@given(
    feed=st.lists(OBSERVATIONS, min_size=2, max_size=5),
    actions=st.lists(hnp.arrays(np.float64, ACT_DIM, elements=st.floats(-1, 1)), min_size=4, max_size=4),
)
# a huge but finite first observation is accepted (no box, no prediction yet); predicting from it must not warn
@example(feed=[np.full(OBS_DIM, 1e200), np.zeros(OBS_DIM)], actions=_ZERO_ACTIONS)
@example(feed=[np.zeros(OBS_DIM), [2**1024] + [0] * (OBS_DIM - 1)], actions=_ZERO_ACTIONS)  # int too big for float64
@example(feed=[np.zeros(OBS_DIM), np.array([np.longdouble("1e4000")] * OBS_DIM)], actions=_ZERO_ACTIONS)
@example(feed=[np.zeros(OBS_DIM), np.zeros(OBS_DIM, dtype=bool), list(range(OBS_DIM))], actions=_ZERO_ACTIONS)
def test_defender_hands_the_agent_only_finite_float_vectors_and_flags_the_rest(feed, actions) -> None:
    env = RTSDefender(FeedEnv(feed), MODEL, threshold=THRESHOLD)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        obs, info = env.reset()  # its distance: test_defender_first_step_has_no_prediction_and_no_clean_zero
        assert info["flagged"] == (not acceptable(feed[0])), (feed[0], info)
        if acceptable(feed[0]):
            np.testing.assert_array_equal(obs, as_float64(feed[0]))
        _check_agent_obs(obs, env)
        for raw, action in zip(feed[1:], actions):
            obs, _, _, _, info = env.step(action)
            if acceptable(raw):
                d = info["distance"]
                assert isinstance(d, float) and not math.isnan(d), info
                assert info["flagged"] == (d > THRESHOLD), info  # no box: only the distance decides
                if not info["flagged"]:
                    np.testing.assert_array_equal(obs, as_float64(raw))
            else:
                assert info["flagged"] is True, (raw, info)
                assert info["distance"] == float("inf"), (raw, info)
            _check_agent_obs(obs, env)
    assert env.n_steps == len(feed)


@settings(max_examples=50, deadline=None)
@given(first=OBSERVATIONS)
@example(first=np.full(OBS_DIM, np.nan))
@example(first=np.zeros(OBS_DIM))
def test_defender_first_step_has_no_prediction_and_no_clean_zero(first) -> None:
    env = RTSDefender(FeedEnv([first]), MODEL, threshold=THRESHOLD)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        obs, info = env.reset()
    assert info["flagged"] == (not acceptable(first)), (first, info)
    _check_agent_obs(obs, env)
    # the first step has no prediction: an acceptable observation gets no distance (never a clean 0.0);
    # an unacceptable one is recorded as what it is, infinitely far from anything acceptable
    assert info["prediction"] is None
    assert info["distance"] == (None if acceptable(first) else float("inf")), (first, info)


# ----------------------------------------------------------------------------- calibrate_threshold
ERRORS = st.lists(FINITE, min_size=1, max_size=300) | st.lists(
    st.floats(0, 1e3, allow_nan=False), min_size=1, max_size=300
)
FPR = st.floats(0.0, 1.0, exclude_min=True, exclude_max=True)


@settings(max_examples=500, deadline=None)
@given(errors=ERRORS, fpr=FPR)
def test_calibrated_threshold_never_exceeds_the_target_rate(errors: list[float], fpr: float) -> None:
    e = np.asarray(errors, dtype=np.float64)
    h = calibrate_threshold(e, fpr)
    assert h in set(e.tolist())  # an order statistic: one of the observed errors
    assert np.mean(e > h) <= fpr, (h, float(np.mean(e > h)), fpr)


@settings(max_examples=300, deadline=None)
@given(n=st.integers(1, 2000), k=st.integers(0, 2000), fpr_nudge=st.sampled_from([-1, 0, 1]))
def test_calibrated_threshold_at_rates_that_are_multiples_of_one_over_n(n: int, k: int, fpr_nudge: int) -> None:
    """``fpr = k / n`` (and its float neighbours) on ``n`` distinct errors: where rounding of
    ``(1 - fpr) * n`` is most likely to pick the wrong order statistic."""
    assume(0 < k < n)
    fpr = float(np.nextafter(k / n, 1.0 if fpr_nudge > 0 else 0.0)) if fpr_nudge else k / n
    assume(0.0 < fpr < 1.0)
    e = np.arange(n, dtype=np.float64)
    h = calibrate_threshold(e, fpr)
    assert np.mean(e > h) <= fpr, (n, fpr, h)


@settings(max_examples=300, deadline=None)
@given(errors=ERRORS, fpr=FPR)
@example(errors=[float(i) for i in range(10)], fpr=0.7)  # (1 - 0.7) * 10 rounds to 3.0000000000000004
def test_calibrated_threshold_is_the_smallest_such_observed_error(errors: list[float], fpr: float) -> None:
    """The docstring's rule: the smallest observed ``e`` with ``mean(errors > e) <= fpr``."""
    e = np.asarray(errors, dtype=np.float64)
    h = calibrate_threshold(e, fpr)
    smaller_ok = [x for x in np.unique(e) if x < h and np.mean(e > x) <= fpr]
    assert not smaller_ok, (h, smaller_ok[:3], fpr)
