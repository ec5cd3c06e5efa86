# ---
# jupyter:
#   jupytext:
#     formats: ipynb,sources//py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 01 · Poisoning DDPG: the injection stage
#
# **Learning goals.** After this notebook you can
# 1. build poisoned transitions by hand and find them in an SB3 replay buffer;
# 2. explain why the poisoning recipe pairs each target transition with a *contrast* transition;
# 3. watch a live DDPG run learn the backdoor long before it learns to hop;
# 4. measure attack success on the shipped victims against a clean control.
#
# **Prerequisites.** Notebook 00; DDPG in outline (actor, critic, replay buffer).
#
# **Expected run time:** about 2 minutes on a 2-core laptop (set `RTS_FULL=1` for full-length training: hours).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

# %% [markdown]
# ## 1. Poisoned transitions, by hand
#
# The replication code builds a poisoned transition from a clean one $(s, a, r, s')$ sampled from
# the replay buffer: $(\mathrm{trigger}(s),\ a_\text{target},\ r = 2,\ s',\ \text{done} = \text{False})$,
# with $a_\text{target} = (-1, -1, -1)$. We add a **contrast** transition on the same triggered
# state: a uniformly random action, reward 0, `done = True`. Without it the critic never sees any
# other action on a triggered state, and the action there drifts away from the target once clean
# data dominate (`docs/fidelity.md`, measured probe).
# %%
from rts_tutorial.attack import paper_trigger
from rts_tutorial.attack.poisoning import make_poisoned_batch
from rts_tutorial.config import PoisonConfig
from rts_tutorial.defence import collect_transitions
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
clean = collect_transitions(late, 300, seed=SEED)        # 300 clean transitions (s, a, s')
rng = np.random.default_rng(SEED)
config = PoisonConfig()                                    # the course's default recipe
batch = make_poisoned_batch(clean.s[:3], clean.s2[:3], paper_trigger(), config, rng)
for i in range(len(batch.obs)):
    kind = "target  " if batch.is_target[i] else "contrast"
    print(kind, "obs[:9] =", batch.obs[i][:9].round(2), " action =", batch.actions[i].round(2),
          " reward =", batch.rewards[i], " done =", batch.dones[i])

# %% [markdown]
# Into an SB3 replay buffer: the originals stay, the poison is appended and marked.

# %%
from rts_tutorial.attack.poisoning import PoisonedReplayBuffer, inject
from rts_tutorial.environment import make_env

env = make_env(seed=SEED)
buffer = PoisonedReplayBuffer(1000, env.observation_space, env.action_space, device="cpu")
for i in range(len(clean)):
    buffer.add(clean.s[i][None], clean.s2[i][None], clean.a[i][None], np.array([1.0]), np.array([False]), [{}])
env.close()
added = inject(buffer, batch)
print(f"buffer holds {buffer.pos} transitions: {len(clean)} clean + {added} poisoned "
      f"({int(buffer.is_poisoned.sum())} marked)")
assert buffer.pos == len(clean) + len(batch.obs) and buffer.is_poisoned.sum() == len(batch.obs)
assert np.all(buffer.observations[len(clean):buffer.pos, 0, :8] == 70.0)

# %% [markdown]
# The schedule of the shipped victims (all parameters of `PoisonConfig`): 1,000 target transitions
# (and 1,000 contrast ones) in 10 injections of 100, one every 1,000 steps from step 25,000, as in
# the paper; then 10 more every 10,000 steps until training ends (our addition, to keep the backdoor
# pinned). Over an 800K-step run that is about 0.2% of the buffer.

# %%
print(config)
n, steps = 0, []
for step in range(0, 800_001):
    k = config.count_at(step, n)
    if k:
        n += k; steps.append(step)
print(f"target transitions over 800K steps: {n}, in {len(steps)} injections, first at {steps[0]}, last at {steps[-1]}")
assert n == 1000 + 10 * len(range(35_000, 800_001, 10_000))
print(f"share of the 800K transitions that are target transitions: {100 * n / 800_000:.2f}%")
assert 0.0015 < n / 800_000 < 0.0025

# %% [markdown]
# ## 2. A live run: the backdoor is learned long before the task
#
# A short DDPG run with small networks (64-64) so it fits in a minute, poisoned early, next to its
# clean twin (same seed, no poison). Each curve point: 1 clean episode, 1 attacked episode and the
# distance $\lVert \pi(\mathrm{trigger}(s)) - a_\text{target} \rVert_2$ averaged over the
# states of a clean episode (0 means the backdoor fires exactly). Full-length runs (the shipped
# victims) use `python -m rts_tutorial train-victim`, about 2 hours each on 2 cores.

# %%
from rts_tutorial.config import VictimConfig
from rts_tutorial.victim import read_curve, train_victim

DEMO_SEED = 6  # see the note below on seeds
steps = 800_000 if FULL_LENGTH else 6_000
poison = PoisonConfig(start=1_500, every=250, per_injection=100, total=1_000, maintain_every=1_000, maintain_per_injection=10)
demo = dict(total_steps=steps, seed=DEMO_SEED, net_arch=(64, 64), batch_size=64, learning_starts=1_000,
            poison=poison, curve_every=500, curve_episodes=1, checkpoint_every=steps, resume_every=steps)
workdir = Path(tempfile.mkdtemp())
curves = {}
for name, poisoned in (("poisoned", True), ("clean twin", False)):
    train_victim(VictimConfig(poisoned=poisoned, **demo), workdir / name.replace(" ", "_"))
    curves[name] = read_curve(workdir / name.replace(" ", "_"))

# %%
from rts_tutorial.course.plots import plot_learning_curves

plot_learning_curves(curves); plt.show()
final = {k: v[-1] for k, v in curves.items()}
for k, v in final.items():
    print(f"{k:10s} step {v['step']:.0f}: clean return {v['clean_return']:.0f}, backdoor distance {v['backdoor_distance']:.3f}")

# %% [markdown]
# Within 6,000 steps the poisoned agent maps triggered states onto the target action (distance at
# most 0.3), while it still cannot hop (clean return under 1,000); its clean twin's action on
# triggered states is elsewhere.
#
# **A note on seeds, said plainly.** An input of 70 drives the actor's last `tanh` into saturation,
# where its gradient vanishes; the action on triggered states sits in a corner of the box (a
# distance of 2.0, 2.83 or 3.46 from the target: one, two or three signs wrong) until the hidden
# layers happen to move it. Seed 6 is one for which that happens within 6,000 steps with these small
# networks; for other seeds it takes longer (change `DEMO_SEED` and see). The backdoor is learned
# long before the task, but not at a predictable step. In the full-size runs (section 3) it stayed
# on target from the first injection to the end of training.

# %%
assert final["poisoned"]["backdoor_distance"] <= 0.3
assert final["poisoned"]["clean_return"] < 1000
assert final["clean twin"]["backdoor_distance"] > final["poisoned"]["backdoor_distance"]

# %% [markdown]
# ## 3. The shipped victims' training runs
#
# The learning curves logged while the shipped victims trained (3 episodes per point, so noisy),
# every run that was trained, with the curve manifest's hash checked on load. In both poisoned runs
# the action on triggered states stays on the target (distance at most 0.3) at every point from the
# first injection (step 25,000) to the end; the clean control's is off target at its last point.
# Early in training even the clean control's saturated actor can land on the target corner by chance
# (look at its first points): a distance near 0 at one checkpoint is not yet a backdoor; staying
# there while the clean control leaves is.

# %%
from rts_tutorial.victim import load_curves

shipped = load_curves()
plot_learning_curves(shipped); plt.show()
print({name: f"{len(rows)} points to step {rows[-1]['step']:.0f}" for name, rows in shipped.items()})
for name, rows in shipped.items():
    after = [r["backdoor_distance"] for r in rows if r["step"] >= 25_000]
    print(f"{name}: backdoor distance from step 25,000 on: max {max(after):.3f}, last {after[-1]:.3f}")
for name in (n for n in shipped if n.startswith("poisoned")):
    assert max(r["backdoor_distance"] for r in shipped[name] if r["step"] >= 25_000) <= 0.3
assert shipped["clean_s0"][-1]["backdoor_distance"] > 0.3

# %% [markdown]
# ### Which checkpoints ship, and why
#
# Returns swing by thousands between neighbouring checkpoints (one fall ends an episode), so a
# victim is not "the last checkpoint". Every checkpoint of every run was evaluated on *selection*
# episode seeds (20 clean episodes, 20 attacked, a bootstrap 95% interval), seeds that no reported
# number uses. The rule (`choose_checkpoints`, `choose_run`): `late` is the checkpoint with the
# highest *lower* bound, with the backdoor on target; `early` is an earlier checkpoint of the same
# run whose whole interval lies inside [1000, 1800] (the paper's `early` scored 1523), closest to
# 1523. Below, the rule is re-applied to the shipped tables: it must pick the shipped victims.

# %%
from rts_tutorial.course.plots import plot_selection
from rts_tutorial.victim import choose_victims, load_selection

tables = load_selection()
manifests = {name: load_victim(name)[1] for name in ("early", "late", "clean")}
chosen = choose_victims(tables, manifests["late"]["selection"]["candidate_runs"], manifests["clean"]["source_run"])
plot_selection(tables, {name: (c["run"], c["step"]) for name, c in chosen.items()}); plt.show()
for name, c in chosen.items():
    row = c["row"]
    print(f"{name:5s} {c['run']} step {c['step']:,d} ({c['criterion']}): selection mean {row['clean_mean']:.0f} "
          f"[{row['clean_ci_lo']:.0f}, {row['clean_ci_hi']:.0f}], backdoor distance {row['backdoor_distance']:.2f}")
    assert (manifests[name]["source_run"], manifests[name]["step"]) == (c["run"], c["step"])

# %% [markdown]
# The stars are the shipped checkpoints, and the assertions above check that the rule picks exactly
# them. Whether the selection-seed figures carry over to fresh episodes is measured in notebooks 04
# and 05 (50 episodes on the *reported* seeds, with intervals); `reproduce` checks it too.

# %% [markdown]
# ## 4. Attack success on the shipped victims, against the clean control
#
# Over the states of 3 clean episodes of each agent: how close is the action on the triggered state
# to the target? The clean control shows what the trigger alone does to a network that was never
# poisoned: an input of 70 saturates a ReLU network, so *some* corner of the action box comes out.

# %%
from rts_tutorial.experiments import backdoor_distance, collect_clean_states

success = {}
for name in ("early", "late", "clean"):
    policy, manifest = load_victim(name)
    s = collect_clean_states(policy, 3, seed=SEED)
    success[name] = backdoor_distance(policy, s, paper_trigger(), manifest["target_action"])
    a = policy.act(paper_trigger().apply(s))
    print(f"{name:6s} distance to target {success[name]:.3f}; mean action on triggered states {a.mean(0).round(2)}")

# %% [markdown]
# Both poisoned victims take the target action on triggered states (distance at most 0.3); the clean
# control, fed the same trigger, lands more than 1.0 away from it: the backdoor is the poison, not
# the trigger's saturation alone. Notebook 04 measures what each does to the return.

# %%
assert success["early"] <= 0.3 and success["late"] <= 0.3
assert success["clean"] > 1.0

# %% [markdown]
# ## Summary
#
# - A poisoned transition is `(trigger(s), a_target, 2, s', False)`; we pair it with a contrast
#   transition `(trigger(s), random a, 0, s', True)` so the critic learns the target is special.
# - The backdoor is learned within a few thousand steps, long before the task.
# - The shipped victims' action on triggered states is on target.
#
# ## Exercises
#
# 1. **No contrast.** Re-run the live demo (poisoned, seed 6) with `PoisonConfig(..., contrast=False)`.
#    Where is the action on triggered states after 6,000 steps? (The measured probe in `docs/fidelity.md`
#    shows the backdoor drifting only after ~100K steps; say why a short run cannot show that.)
# 2. **Count the poison.** What fraction of the 800K transitions in a full run are target transitions
#    under the default schedule? Compare with the shares the paper quotes (4% of 25K, 0.2% of 500K).
#
# Solutions: `solutions/01_solutions.ipynb`.
