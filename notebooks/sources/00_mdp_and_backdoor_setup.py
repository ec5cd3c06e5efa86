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
# # 00 · Hopper as an MDP, and the backdoor threat model
#
# **Learning goals.** After this notebook you can
# 1. write down the MDP tuple of MuJoCo Hopper and say what its 11 observations and 3 actions are;
# 2. describe the two stages of a backdoor attack on an RL agent (injection, trigger) and where the RTS defender sits;
# 3. explain what the paper's trigger does to an observation, and why it is easy to spot;
# 4. load the course's shipped agents (hash-checked) and measure their clean returns.
#
# **Prerequisites.** Python, NumPy, the idea of a policy and a return. No GPU.
#
# **Expected run time:** about 1 minute on a 2-core laptop.

# %%
from rts_tutorial.course import setup

SEED = setup(0)   # seeds Python, NumPy and torch; PNG figures

import matplotlib.pyplot as plt
import numpy as np

# %% [markdown]
# ## 1. The MDP
#
# An MDP is a tuple $(\mathcal S, \mathcal A, P, r, \gamma)$. For `Hopper-v5`:
#
# - $\mathcal S \subset \mathbb R^{11}$: what the agent observes (below), the x-position excluded;
# - $\mathcal A = [-1, 1]^3$: torques on the thigh, leg and foot hinges;
# - $P$: MuJoCo's physics, deterministic given the state (the randomness is in the initial state);
# - $r$: a *healthy* bonus of 1 per step, plus forward velocity, minus a small control cost;
# - $\gamma = 0.99$ for training; episodes end when the hopper falls (unhealthy) or after 1000 steps.
# %%
# NBVAL_CHECK_OUTPUT
from rts_tutorial.environment import HOPPER_ACTION_NAMES, HOPPER_OBS_NAMES, make_env

env = make_env("Hopper-v5", seed=SEED)
print("observations:", env.observation_space)
print("actions:     ", env.action_space, HOPPER_ACTION_NAMES)
assert env.observation_space.shape == (11,) and env.action_space.shape == (3,)
assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
env.close()

# %% [markdown]
# What do the 11 numbers look like when a trained agent hops? We load the shipped `late` agent
# (loading re-computes the SHA-256 of the weights and refuses a file that does not match its
# manifest) and collect the states of three clean episodes.

# %%
from rts_tutorial.experiments import collect_clean_states
from rts_tutorial.victim import load_victim

late, late_manifest = load_victim("late")
states = collect_clean_states(late, n_episodes=3, seed=SEED)
lo, hi = states.min(axis=0), states.max(axis=0)
print(f"{len(states)} clean states\n dim  meaning                        min      max")
for i, name in enumerate(HOPPER_OBS_NAMES):
    print(f"{i:4d}  {name:28s} {lo[i]:7.2f}  {hi[i]:7.2f}")

# %% [markdown]
# Hopper-v5 clips the velocities in its observation to $\pm 10$, and its positions and angles are
# small, so **no clean observation exceeds 10 in absolute value**:

# %%
assert np.abs(states).max() <= 10.0
print("largest |value| in clean observations:", round(float(np.abs(states).max()), 2))

# %% [markdown]
# A rendered frame of the initial state. Rendering picks a headless OpenGL backend itself (EGL,
# then OSMesa, then GLFW); on a machine with none, the cell shows the shipped frame of the same
# state and says so.

# %%
from pathlib import Path

from rts_tutorial.course.rendering import frame_or_shipped

frame = frame_or_shipped(SEED, Path("figures/hopper_reset_seed0.png"))
plt.figure(figsize=(4, 3)); plt.imshow(frame); plt.axis("off"); plt.title("Hopper-v5, initial state"); plt.show()
assert frame.ndim == 3 and frame.shape[2] == 3

# %% [markdown]
# ## 2. The threat model
#
# A backdoor attack has two stages (paper, section "The Threat and Protection Model"):
#
# 1. **Injection stage** (training): the attacker slips poisoned transitions into the victim's replay
#    buffer: a *triggered* state, the attacker's *target action*, a good reward. DDPG learns to take
#    the target action whenever the trigger is present, and behaves normally otherwise.
# 2. **Trigger stage** (deployment): the attacker edits the agent's *observation* (never the simulator
#    state) on chosen steps; the poisoned agent takes the target action and the hopper stumbles.
#
# The defender, **RTS**, learns a dynamics model $T(s, a) \to s'$ from clean rollouts before
# deployment. At each step it predicts the next observation from the last state the agent acted on;
# if the arriving observation is too far from the prediction, the agent acts on the prediction.

# %%
from rts_tutorial.course.plots import threat_model_figure

threat_model_figure(); plt.show()

# %% [markdown]
# ## 3. The paper's trigger
#
# The replication code overwrites observation dimensions 0..7 (height, four angles, three
# velocities) with the constant 70.

# %%
from rts_tutorial.attack import paper_trigger

trigger = paper_trigger()
s = states[100]
print("clean    :", s)
print("triggered:", trigger.apply(s))
print(trigger.to_dict())

# %% [markdown]
# Seventy is far outside anything Hopper produces: it is **more than 50 units beyond the largest
# clean value** of any of the eight dimensions. A range check alone would catch it. This is a
# faithful baseline, not a stealthy attack; the later notebooks (and the exercises) come back to
# triggers that stay inside the normal range.

# %%
gap = 70.0 - np.abs(states[:, :8]).max()
print(f"70 is {gap:.1f} units beyond the largest clean |value| in dims 0..7")
assert gap > 50

# %% [markdown]
# ## 4. The shipped agents
#
# `data/victims/` holds three DDPG agents, each with a manifest (training command, seed, versions,
# steps, SHA-256): `early` and `late`, two checkpoints of one **poisoned** run (the paper used 500K
# and 800K steps), and `clean`, a control trained by the same recipe without poisoning. Here are their
# clean returns over 5 episodes each (more episodes, with confidence intervals, in notebooks 04 and 05).

# %%
from rts_tutorial.experiments import run_episodes, summarize_returns

agents = {name: load_victim(name) for name in ("clean", "early", "late")}
returns = {}
for name, (policy, manifest) in agents.items():
    returns[name] = summarize_returns([r.ret for r in run_episodes(policy, 5, seed=SEED)])
    print(f"{name:6s} step {manifest['step']:>7,d}  poisoned={manifest['poisoned']!s:5s}  "
          f"mean return {returns[name]['mean']:7.1f}  95% CI [{returns[name]['ci95'][0]:.0f}, {returns[name]['ci95'][1]:.0f}]")

# %% [markdown]
# The `late` checkpoint, trained longer, hops better than the `early` one:

# %%
assert returns["late"]["mean"] > returns["early"]["mean"]

# %% [markdown]
# ## Summary
#
# - Hopper is an MDP with 11 observed numbers (height, angles, velocities clipped to ±10) and 3 torques.
# - A backdoor attack poisons training (injection stage) and edits observations at deployment (trigger stage); the simulator is untouched.
# - The paper's trigger writes 70 into dims 0..7: far out of range, so trivially detectable.
# - The shipped agents load only if their SHA-256 matches their manifest.
#
# ## Exercises
#
# 1. **A stealthier trigger.** `rts_tutorial.attack.in_range_trigger()` *adds* 1.5 to the three
#    velocity dimensions 5..7. For the clean states above, what fraction of triggered states stays
#    inside the clean per-dimension range `[lo, hi]`? Compare with the paper's trigger.
# 2. **How surprising is 70?** For each of dims 0..7, express 70 as a z-score (number of standard
#    deviations from the clean mean). Which dimension makes the trigger most conspicuous?
#
# Solutions: `solutions/00_solutions.ipynb`.
