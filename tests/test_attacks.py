"""The attack library and the recovery rules: each attacker edits exactly what it says on exactly the
scheduled steps; ``resync`` resynchronises after a one-shot perturbation on a toy system with an exact
model, and never accepts a persistent trigger; the lockstep runner agrees with the wrappers."""

import gymnasium as gym
import numpy as np
import pytest

from rts_tutorial.attack import AttackSchedule, Trigger, TriggerWrapper, make_attack, paper_trigger
from rts_tutorial.defence import RTSDefender
from rts_tutorial.defence.rts import Defence, Recovery, Screen
from rts_tutorial.environment import make_env
from rts_tutorial.errors import RTSInputError

# ----------------------------------------------------------------------------- each attacker, on Hopper


def _rollout(trigger, schedule, steps=40, knowledge=None, defender=None):
    """(seen, clean, infos) per step of a Hopper episode with a fixed action, attacked by ``trigger``."""
    env = TriggerWrapper(make_env(), trigger, schedule, knowledge)
    if defender is not None:
        env = defender(env)
    obs, info = env.reset(seed=3)
    seen, clean, infos = [obs], [info["clean_obs"]], [info]
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(np.array([0.1, -0.1, 0.05]))
        seen.append(obs)
        clean.append(info["clean_obs"])
        infos.append(info)
        if term or trunc:
            break
    env.close()
    return np.array(seen), np.array(clean), infos


def _edited(seen, clean):
    """Per step, the dims where the observation differs from the true one."""
    return [tuple(np.flatnonzero(s != c)) for s, c in zip(seen, clean)]


@pytest.mark.parametrize("mode", ["overwrite", "add"])
def test_overwrite_and_add_edit_their_dims_on_their_steps_only(mode):
    schedule = AttackSchedule(period=7, burst=2, offset=5)
    trig = Trigger(dims=(1, 4), values=(0.7,), mode=mode)
    seen, clean, infos = _rollout(trig, schedule)
    for t, dims in enumerate(_edited(seen, clean)):
        assert infos[t]["triggered"] == schedule.is_triggered(t)
        assert dims == ((1, 4) if schedule.is_triggered(t) else ()), t
        if schedule.is_triggered(t):
            want = 0.7 if mode == "overwrite" else clean[t][[1, 4]] + 0.7
            np.testing.assert_array_equal(seen[t][[1, 4]], want)


def test_a_one_shot_schedule_fires_once():
    seen, clean, _ = _rollout(Trigger(dims=(2, 3, 4), values=(0.5,), mode="add"), AttackSchedule.one_shot(20))
    assert [t for t, d in enumerate(_edited(seen, clean)) if d] == [20]
    assert AttackSchedule(period=5, burst=2, offset=3, repeats=2).triggered_steps(40) == [3, 4, 8, 9]


def test_replay_shows_the_true_observation_of_lag_steps_earlier():
    schedule = AttackSchedule(period=6, burst=2, offset=2)
    seen, clean, _ = _rollout(Trigger(dims=(0, 7), mode="replay", lag=3), schedule)
    for t in range(len(seen)):
        if schedule.is_triggered(t):
            np.testing.assert_array_equal(seen[t][[0, 7]], clean[max(t - 3, 0)][[0, 7]])
            others = [d for d in range(11) if d not in (0, 7)]
            np.testing.assert_array_equal(seen[t][others], clean[t][others])
        else:
            np.testing.assert_array_equal(seen[t], clean[t])


def test_freeze_holds_the_last_value_before_the_burst():
    schedule = AttackSchedule(period=10, burst=4, offset=5)
    seen, clean, _ = _rollout(Trigger(dims=(), mode="freeze"), schedule)
    for t in range(len(seen)):
        if schedule.is_triggered(t):
            start = t - (t - schedule.offset) % schedule.period
            np.testing.assert_array_equal(seen[t], clean[start - 1])
        else:
            np.testing.assert_array_equal(seen[t], clean[t])


def _exact_hopper_defence():
    from rts_tutorial.defence import DynamicsModel

    return Defence(DynamicsModel(11, 3, (16,)), 5.0, None, np.zeros(11))


def test_hijack_writes_the_defenders_own_prediction_and_is_never_flagged():
    d = _exact_hopper_defence()
    nudge = 0.2
    schedule = AttackSchedule(period=1, burst=1, offset=4)
    trig = Trigger(dims=(2,), values=(nudge,), mode="hijack")

    def defender(env):
        return RTSDefender(env, d.model, d.threshold, d.box, d.initial_state)

    seen, clean, infos = _rollout(trig, schedule, steps=30, knowledge=d, defender=defender)
    for t in range(len(seen)):
        if t >= 4:
            want = infos[t]["prediction"].copy()
            want[2] += nudge
            np.testing.assert_allclose(seen[t], want, rtol=0, atol=1e-12)
            assert not infos[t]["flagged"] and infos[t]["distance"] == pytest.approx(
                nudge**2
            )  # exact: toy linear system, exact model
        else:
            np.testing.assert_array_equal(seen[t], clean[t])


def test_stateful_modes_refuse_apply_and_hijack_needs_knowledge():
    with pytest.raises(RTSInputError, match="make_attack"):
        Trigger(dims=(), mode="replay").apply(np.zeros(11))
    with pytest.raises(RTSInputError, match="knowledge="):
        make_attack(Trigger(dims=(), mode="hijack"), AttackSchedule())
    with pytest.raises(RTSInputError, match="values"):
        Trigger(dims=(1,), values=(1.0,), mode="freeze")
    with pytest.raises(RTSInputError, match="lag"):
        Trigger(dims=(), mode="replay", lag=0)


# ----------------------------------------------------------------------------- the recovery rules, on a toy system


class LinearToy(gym.Env):
    """``s' = A s + B a``, unstable on its own (eigenvalue 2 on the first axis), stabilised by :func:`_policy`."""

    A = np.array([[2.0, 0.0, 0.0], [0.0, 0.5, 0.3], [0.0, -0.3, 0.5]])
    B = np.array([[1.0], [0.0], [1.0]])

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float64)
        self.action_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float64)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.s = np.array([1.0, 1.0, -1.0])
        return self.s.copy(), {}

    def step(self, action):
        self.s = self.A @ self.s + self.B @ np.asarray(action, dtype=np.float64)
        return self.s.copy(), 0.0, False, False, {}


class ExactModel:
    """The toy's dynamics, exactly (what a perfect ``T`` would be)."""

    obs_dim = 3

    def predict(self, s, a):
        return s @ LinearToy.A.T + a @ LinearToy.B.T


def _policy(x):
    return np.array([-1.9 * x[0] + 0.1 * np.sin(x[1])])  # closed loop: first axis 2 - 1.9 = 0.1


def _run_toy(trigger, schedule, recovery, steps=40, threshold=0.5):
    env = RTSDefender(TriggerWrapper(LinearToy(), trigger, schedule), ExactModel(), threshold, recovery=recovery)
    obs, info = env.reset(seed=0)
    flags, resynced, gaps = [info["flagged"]], [info["resynced"]], [0.0]
    for _ in range(steps):
        obs, _, _, _, info = env.step(_policy(obs))
        flags.append(info["flagged"])
        resynced.append(info["resynced"])
        gaps.append(float(np.linalg.norm(env.state - info["clean_obs"])))
    return np.array(flags), np.array(resynced), np.array(gaps)


def test_the_paper_rule_locks_out_after_one_sub_threshold_perturbation():
    shot = Trigger(dims=(0,), values=(0.5,), mode="add")  # squared distance 0.25 < 0.5: accepted
    flags, _, gaps = _run_toy(shot, AttackSchedule.one_shot(5), Recovery("paper"))
    assert not flags[5] and flags[6:].all(), "accepted at step 5, then every true observation is flagged"
    assert gaps[-1] > gaps[6] > 0, "the defender's state drifts away from the truth"


@pytest.mark.parametrize("window", [1, 2, 4])
def test_resync_resynchronises_after_a_one_shot_perturbation(window):
    shot = Trigger(dims=(0,), values=(0.5,), mode="add")
    flags, resynced, gaps = _run_toy(shot, AttackSchedule.one_shot(5), Recovery("resync", window))
    back = 6 + window  # 5 -> 6 is inconsistent (it starts from the perturbed 5); 6 -> 7 is the first consistent one
    assert flags[6:back].all() and resynced[back] and not flags[back:].any()
    assert np.all(gaps[back:] < 1e-9), "from then on the agent acts on the true state"


def test_resync_never_accepts_a_persistent_trigger():
    persistent = AttackSchedule(period=1, burst=1, offset=5)
    for trig in (
        Trigger(dims=(0, 1), values=(3.0,), mode="overwrite"),  # the paper's kind: constant values
        Trigger(dims=(0,), values=(1.0,), mode="add"),  # an offset the unstable axis does not carry along
    ):
        flags, resynced, _ = _run_toy(trig, persistent, Recovery("resync", 2))
        assert flags[6:].all() and not resynced.any(), trig


def test_screen_batches_rows_independently():
    d = Defence(ExactModel(), 0.5, None, np.zeros(3), Recovery("resync", 2))
    screen = Screen(d)
    s = np.array([[1.0, 1.0, -1.0], [0.5, -0.2, 0.3]])
    screen.start(s)
    a = np.array([[-1.9], [-0.9]])
    nxt = ExactModel().predict(s, a)
    seen = nxt.copy()
    seen[1, 0] += 5.0  # row 1 attacked, row 0 clean
    dec = screen.step(seen, a)
    assert dec.flagged.tolist() == [False, True]
    np.testing.assert_array_equal(dec.acted[0], nxt[0])
    np.testing.assert_array_equal(dec.acted[1], nxt[1])


def test_recovery_rejects_bad_values():
    with pytest.raises(RTSInputError, match="recovery"):
        Recovery("sometimes")
    with pytest.raises(RTSInputError, match="resync_window"):
        Recovery("resync", 0)


# ----------------------------------------------------------------------------- lockstep = wrappers, for the new modes


@pytest.mark.parametrize(
    "trigger, schedule, recovery",
    [
        (Trigger(dims=(), mode="replay", lag=4), AttackSchedule(6, 2, 3), Recovery("paper")),
        (Trigger(dims=(0, 5), mode="freeze"), AttackSchedule(8, 3, 2), Recovery("resync", 2)),
        (Trigger(dims=(2, 3, 4), values=(0.3,), mode="add"), AttackSchedule.one_shot(4), Recovery("resync", 1)),
        (paper_trigger(), AttackSchedule(5, 2, 3), Recovery("resync", 2)),
        (Trigger(dims=(), mode="hijack"), AttackSchedule(1, 1, 3), Recovery("resync", 2)),
    ],
    ids=["replay", "freeze", "one-shot", "paper", "hijack"],
)
def test_lockstep_matches_the_wrappers_for_every_attacker_and_rule(trigger, schedule, recovery, exact_pair):
    from rts_tutorial.defence import ObservationBox
    from rts_tutorial.episodes import run_episodes
    from rts_tutorial.lockstep import run_lockstep

    pol, model = exact_pair
    d = Defence(model, 0.05, ObservationBox(np.full(11, -20.0), np.full(11, 20.0)), np.zeros(11), recovery)
    lock = run_lockstep(pol, range(3), 0, trigger, schedule, d)

    def stack(env):
        return RTSDefender(env, d.model, d.threshold, d.box, d.initial_state, d.recovery)

    def attacked(env):
        return stack(TriggerWrapper(env, trigger, schedule, d))

    seq = run_episodes(pol, 3, 0, wrap=attacked)
    for a, b in zip(lock, seq):
        assert (a.ret, a.length, a.flagged, a.resynced) == (b.ret, b.length, b.flagged, b.resynced)
        assert a.triggered > 0
