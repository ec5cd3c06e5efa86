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
# # Solutions to notebook 00
#
# Run time: about 20 seconds.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.attack import in_range_trigger, paper_trigger
from rts_tutorial.experiments import collect_clean_states
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
states = collect_clean_states(late, n_episodes=3, seed=SEED)
lo, hi = states.min(0), states.max(0)


# %% [markdown]
# **Exercise 1.** Fraction of triggered states inside the clean range, for each trigger:

# %%
def inside(x):
    return np.all((x >= lo) & (x <= hi), axis=1).mean()

frac = {t.name: inside(t.apply(states)) for t in (paper_trigger(), in_range_trigger())}
print(frac)
assert frac["paper"] == 0.0 and frac["in_range"] > frac["paper"]

# %% [markdown]
# None of the paper-triggered states is in range; a share of the in-range ones is, so a range check no longer suffices.

# %% [markdown]
# **Exercise 2.** z-scores of the value 70:

# %%
mu, sd = states.mean(0), states.std(0)
z = (70 - mu[:8]) / sd[:8]
for d, v in enumerate(z):
    print(d, round(float(v), 1))
assert z.min() > 10
print("most conspicuous dimension:", int(np.argmax(z)))
