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
# # Solutions to notebook 01
#
# Run time: about 1 minute.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import tempfile
from pathlib import Path

from rts_tutorial.config import PoisonConfig, VictimConfig
from rts_tutorial.victim import read_curve, train_victim

# %% [markdown]
# **Exercise 1.** The live demo without contrast transitions:

# %%
poison = PoisonConfig(start=1_500, every=250, per_injection=100, total=1_000, maintain_every=1_000,
                      maintain_per_injection=10, contrast=False)
cfg = VictimConfig(total_steps=6_000, seed=6, net_arch=(64, 64), batch_size=64, learning_starts=1_000, poison=poison,
                   curve_every=1_000, curve_episodes=1, checkpoint_every=6_000, resume_every=6_000)
out = Path(tempfile.mkdtemp()) / "no_contrast"
train_victim(cfg, out)
curve = read_curve(out)
print([(r["step"], round(r["backdoor_distance"], 3)) for r in curve])
assert len(curve) == 6

# %% [markdown]
# Compare the distances with the notebook's contrast run. Whatever a 6K-step run shows, the drift
# the probe saw needs hundreds of thousands of clean steps to dilute the poison (the target
# transitions are a third of a 6K buffer, but 0.2% of an 800K one), which only a full-length run
# can show.
#
# **Exercise 2.** The share of target transitions:

# %%
config = PoisonConfig()
n = 0
for step in range(800_001):
    n += config.count_at(step, n)
print(f"{n} target transitions = {100 * n / 800_000:.3f}% of 800K steps "
      f"(with contrast: {100 * 2 * n / 800_000:.3f}%)")
assert 0.1 < 100 * n / 800_000 < 0.5
