"""The JAX trainer runs SB3's algorithm: its updates match SB3's on fixed batches, and a run trains and resumes."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

jax = pytest.importorskip("jax")

from stable_baselines3 import DDPG, TD3  # noqa: E402
from stable_baselines3.common.logger import configure  # noqa: E402
from stable_baselines3.common.type_aliases import ReplayBufferSamples  # noqa: E402

from rts_tutorial.config import VictimConfig  # noqa: E402
from rts_tutorial.victim import ddpg_jax, replay  # noqa: E402
from rts_tutorial.victim.training import train_victim  # noqa: E402


def _layers(seq: torch.nn.Sequential) -> list[tuple[jax.Array, jax.Array]]:
    import jax.numpy as jnp

    lin = [m for m in seq if isinstance(m, torch.nn.Linear)]
    return [(jnp.asarray(m.weight.detach().numpy().T.copy()), jnp.asarray(m.bias.detach().numpy().copy())) for m in lin]


def _state_of(model, opt):
    actor, critics = _layers(model.actor.mu), tuple(_layers(q) for q in model.critic.q_networks)
    actor_t, critics_t = _layers(model.actor_target.mu), tuple(_layers(q) for q in model.critic_target.q_networks)
    return ddpg_jax.TrainState(
        actor, critics, actor_t, critics_t, opt.init(actor), opt.init(critics), jax.random.key(0)
    )


def _batches(n_batches: int, obs_dim: int = 11, act_dim: int = 3, n: int = 256):
    rng = np.random.default_rng(7)
    for _ in range(n_batches):
        yield {
            "obs": rng.normal(size=(n, obs_dim)).astype(np.float32),
            "act": rng.uniform(-1, 1, size=(n, act_dim)).astype(np.float32),
            "rew": rng.normal(size=n).astype(np.float32),
            "next_obs": rng.normal(size=(n, obs_dim)).astype(np.float32),
            "done": (rng.random(n) < 0.1).astype(np.float32),
        }


def _packed(batch):
    return replay.pack(batch["obs"], batch["act"], batch["rew"], batch["next_obs"], batch["done"])


def _sb3_step(model, batch) -> None:
    t = {k: torch.as_tensor(v) for k, v in batch.items()}
    sample = ReplayBufferSamples(t["obs"], t["act"], t["next_obs"], t["done"][:, None], t["rew"][:, None])
    model.replay_buffer.sample = lambda *a, **k: sample
    model.train(gradient_steps=1, batch_size=len(batch["rew"]))


def _assert_same(model, state, lr: float = 1e-3) -> None:
    """Every layer of every network as SB3's, to float32 rounding.

    Adam's first steps move each weight by about ``lr * g / (|g| + eps)``: where a gradient is near 0 (a few in
    10,000 weights, e.g. behind a ReLU that barely fires), rounding in ``g`` changes that ratio, so those weights
    may differ by a share of one step. Measured: at most 0.03% of a layer's weights beyond 2e-6 after one update.
    So: 99.5% of each layer within 2e-6, and none more than half a step (``lr / 2``) away; a wrong rule moves most
    weights by a whole step (``test_update_differs_from_a_wrong_rule``).
    """
    pairs = [(model.actor.mu, state.actor), (model.actor_target.mu, state.actor_target)]
    pairs += list(zip(model.critic.q_networks, state.critics))
    pairs += list(zip(model.critic_target.q_networks, state.critics_target))
    for seq, params in pairs:
        for (w, b), (w_sb3, b_sb3) in zip(params, _layers(seq)):
            for ours, theirs in ((w, w_sb3), (b, b_sb3)):
                gap = np.abs(np.asarray(ours, np.float64) - np.asarray(theirs, np.float64))
                assert (gap <= 2e-6).mean() >= 0.995, f"{(gap > 2e-6).mean():.2%} of a layer differ"
                assert gap.max() <= lr / 2, f"a weight differs by {gap.max():.2e}, more than half a step"


@pytest.mark.parametrize("algorithm", ["ddpg", "td3"])
def test_updates_match_sb3(algorithm: str) -> None:
    """Updates on fixed batches from the same weights leave every network (and target) as SB3 leaves it: one for
    DDPG; two for TD3 (a critic-only update, then a full one).

    TD3 is compared with its target smoothing noise at 0 on both sides (the noise is random), which keeps what
    TD3 adds: two critics and their minimum, and the actor and targets moving every second update only.
    """
    torch.manual_seed(0)
    cls = DDPG if algorithm == "ddpg" else TD3
    model = cls("MlpPolicy", "Hopper-v5", learning_rate=1e-3, batch_size=256, tau=0.005, gamma=0.99, seed=0,
                policy_kwargs={"net_arch": [256, 256]}, device="cpu")  # fmt: skip
    model.set_logger(configure(None, []))
    settings = ddpg_jax.ALGORITHM_SETTINGS[algorithm]._replace(target_noise=0.0)
    model.target_policy_noise = 0.0
    import optax

    opt = optax.adam(1e-3)
    state = _state_of(model, opt)
    critic_only, full = ddpg_jax.make_update(opt, 0.99, 0.005, settings)
    before = np.asarray(state.actor[0][0]).copy()
    for i, batch in enumerate(_batches(settings.policy_delay), start=1):
        _sb3_step(model, batch)
        step = full if i % settings.policy_delay == 0 else critic_only
        state, action = step(state, _packed(batch), batch["obs"][:2])
        if i < settings.policy_delay:  # TD3's first update leaves the actor alone, in both
            assert np.array_equal(np.asarray(state.actor[0][0]), before)
            _assert_same(model, state)
    assert not np.allclose(np.asarray(state.actor[0][0]), before)  # it did move
    _assert_same(model, state)
    # the action returned with the update is the updated actor's, as SB3's next step acts
    sb3_action = model.actor(torch.as_tensor(batch["obs"][:2])).detach().numpy()
    np.testing.assert_allclose(np.asarray(action), sb3_action, atol=1e-4)


def test_update_differs_from_a_wrong_rule() -> None:
    """The comparison can fail: an update with another discount does not match SB3's."""
    torch.manual_seed(0)
    model = DDPG("MlpPolicy", "Hopper-v5", batch_size=256, seed=0, policy_kwargs={"net_arch": [64, 64]}, device="cpu")
    model.set_logger(configure(None, []))
    import optax

    opt = optax.adam(1e-3)
    state = _state_of(model, opt)
    _, full = ddpg_jax.make_update(opt, 0.9, 0.005, ddpg_jax.ALGORITHM_SETTINGS["ddpg"])
    batch = next(_batches(1))
    _sb3_step(model, batch)
    state = full(state, _packed(batch), batch["obs"][:1])[0]
    with pytest.raises(AssertionError):
        _assert_same(model, state)


def test_replay_samples_as_sb3() -> None:
    """Minibatches come from filled rows only, and a full buffer never offers the row about to be overwritten."""
    buf = replay.ArrayReplay(5, 2, 1)
    for i in range(3):
        buf.add(np.full(2, i), np.full(2, i + 1), np.zeros(1), float(i), False)
    rows = buf.sample(np.random.default_rng(0), 1000)[:, 2 + 1]  # obs (2), act (1), then rew
    assert set(rows.tolist()) == {0.0, 1.0, 2.0}
    for i in range(3, 7):
        buf.add(np.full(2, i), np.full(2, i + 1), np.zeros(1), float(i), False)
    assert buf.full and buf.pos == 2
    rows = buf.sample(np.random.default_rng(0), 1000)[:, 2 + 1]
    assert set(rows.tolist()) == {3.0, 4.0, 5.0, 6.0}  # row 2 (holding 2.0) is next to be overwritten


def _tiny(tmp_path, **kw) -> VictimConfig:
    every = {"checkpoint_every": 200, "curve_every": 200, "resume_every": 200}
    return VictimConfig(total_steps=400, learning_starts=100, net_arch=(16, 16), batch_size=32, curve_episodes=1,
                        trainer="jax", buffer_size=2000, **every, **kw)  # fmt: skip


def test_jax_run_poisons_checkpoints_and_resumes(tmp_path) -> None:
    """A short poisoned run writes its curve and checkpoints, injects on the schedule, and a run stopped and resumed
    reaches the same steps with the same poison counts."""
    from rts_tutorial.config import PoisonConfig

    poison = PoisonConfig(start=150, every=50, per_injection=10, total=30, maintain_every=100)
    cfg = _tiny(tmp_path, poison=poison)
    out = train_victim(cfg, tmp_path / "whole")
    assert out["finished"] and out["steps"] == 400
    assert out["poison"]["n_target"] == 30 + 10  # initial injections at 150, 200, 250; maintenance at 350
    assert sorted(p.name for p in (tmp_path / "whole" / "checkpoints").glob("*.pt")) == [
        "step_0000200.pt",
        "step_0000400.pt",
    ]
    curve = (tmp_path / "whole" / "curve.csv").read_text().splitlines()
    assert len(curve) == 3
    # stopped at once after its first resumable save, then resumed
    part = train_victim(cfg, tmp_path / "parts", wall_limit_s=1e-9)
    assert not part["finished"]
    # what a session wrote after its last resumable save (here: a stale curve point and checkpoint) is dropped
    parts = tmp_path / "parts"
    (parts / "curve.csv").write_text("step,clean_return\n0,1.0\n200,5.0\n")
    (parts / "checkpoints").mkdir(exist_ok=True)
    (parts / "checkpoints" / "step_0000200.json").write_text("{}")
    rest = train_victim(cfg, parts)
    assert rest["finished"] and rest["poison"]["n_target"] == out["poison"]["n_target"]
    steps = [ln.split(",")[0] for ln in (parts / "curve.csv").read_text().splitlines()[1:]]
    assert steps == ["0", "200", "400"]  # the stale 200 went, the resumed run wrote its own
    assert json.loads((parts / "checkpoints" / "step_0000200.json").read_text())["step"] == 200
    assert json.loads((tmp_path / "parts" / "config.json").read_text())["config"]["trainer"] == "jax"


def test_policy_from_params_acts_as_the_jax_actor() -> None:
    rng = np.random.default_rng(0)
    actor = ddpg_jax.init_mlp(rng, [11, 8, 3])
    pol = ddpg_jax.policy_from_params(actor, -np.ones(3), np.ones(3))
    obs = rng.normal(size=(4, 11)).astype(np.float32)
    np.testing.assert_allclose(pol.act(obs), np.asarray(ddpg_jax.mlp(actor, obs, squash=True)), atol=1e-6)
