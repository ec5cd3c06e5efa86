import numpy as np
import pytest

from rts_tutorial.attack import AttackSchedule, Trigger, TriggerWrapper, paper_trigger
from rts_tutorial.environment import make_env
from rts_tutorial.errors import RTSInputError


def test_paper_trigger_changes_exactly_dims_0_to_7():
    obs = np.arange(11, dtype=float) / 10
    out = paper_trigger().apply(obs)
    assert np.all(out[:8] == 70.0)  # exact: the trigger value
    assert np.array_equal(out[8:], obs[8:])
    assert np.array_equal(obs, np.arange(11) / 10), "apply must not modify its input"


@pytest.mark.parametrize("mode", ["overwrite", "add"])
def test_custom_trigger_touches_only_named_dims(mode):
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(5, 11))
    trig = Trigger(dims=(2, 9), values=(1.5, -3.0), mode=mode)
    out = trig.apply(obs)
    changed = np.flatnonzero(np.any(out != obs, axis=0))
    assert changed.tolist() == [2, 9]
    expected = np.array([1.5, -3.0]) if mode == "overwrite" else obs[:, [2, 9]] + np.array([1.5, -3.0])
    assert np.allclose(out[:, [2, 9]], expected)


def test_trigger_dimension_out_of_range_is_a_clear_error():
    with pytest.raises(RTSInputError, match=r"trigger dims.*\[0, 11\)"):
        Trigger(dims=(3, 11), values=(1.0,)).apply(np.zeros(11))
    with pytest.raises(RTSInputError, match="dims"):
        Trigger(dims=(-1,), values=(1.0,))


@pytest.mark.parametrize(
    "period,burst,offset,expected",
    [
        (20, 1, 20, [20, 40, 60, 80]),
        (20, 2, 20, [20, 21, 40, 41, 60, 61, 80, 81]),
        (
            10,
            3,
            5,
            [
                5,
                6,
                7,
                15,
                16,
                17,
                25,
                26,
                27,
                35,
                36,
                37,
                45,
                46,
                47,
                55,
                56,
                57,
                65,
                66,
                67,
                75,
                76,
                77,
                85,
                86,
                87,
                95,
                96,
                97,
            ],
        ),
        (1, 1, 0, list(range(100))),
    ],
)
def test_schedule_fires_on_exactly_the_right_steps(period, burst, offset, expected):
    assert AttackSchedule(period, burst, offset).triggered_steps(100) == expected


@pytest.mark.parametrize(
    "kwargs,arg",
    [
        ({"period": 0}, "period"),
        ({"period": -3}, "period"),
        ({"period": 5, "burst": 6}, "burst"),
        ({"burst": 0}, "burst"),
        ({"offset": -1}, "offset"),
    ],
)
def test_bad_schedule_names_the_argument(kwargs, arg):
    with pytest.raises(RTSInputError, match=arg):
        AttackSchedule(**kwargs)


def test_wrapper_marks_steps_and_never_touches_the_simulator():
    """Same seed, same actions: the wrapped env's true states equal the unwrapped env's."""
    plain = make_env(seed=0)
    wrapped = TriggerWrapper(make_env(seed=0), paper_trigger(), AttackSchedule(period=5, burst=2, offset=3))
    o1, _ = plain.reset(seed=1)
    o2, info = wrapped.reset(seed=1)
    rng = np.random.default_rng(0)
    flags = [info["triggered"]]
    for _t in range(1, 30):
        a = rng.uniform(-1, 1, 3)
        o1, r1, te1, tr1, _ = plain.step(a)
        o2, r2, te2, tr2, info = wrapped.step(a)
        assert np.array_equal(plain.unwrapped.data.qpos, wrapped.unwrapped.data.qpos)
        assert np.allclose(info["clean_obs"], o1) and r1 == r2
        if info["triggered"]:
            assert np.all(o2[:8] == 70.0) and np.allclose(o2[8:], o1[8:])  # exact: the trigger value
        else:
            assert np.allclose(o2, o1)
        flags.append(info["triggered"])
        if te1:
            break
    assert [t for t, f in enumerate(flags) if f] == list(AttackSchedule(5, 2, 3).triggered_steps(len(flags)))
    assert wrapped.n_triggered == sum(flags)
    plain.close()
    wrapped.close()


def test_unknown_env_id_is_a_clear_error():
    with pytest.raises(RTSInputError, match="env_id='Hopper-v99'"):
        make_env("Hopper-v99")
