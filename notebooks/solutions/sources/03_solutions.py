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
# # Solutions to notebook 03
#
# Run time: about 40 seconds.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.defence.tv_bound import tv_along_trace
from rts_tutorial.experiments import record_episodes
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
traces = {d: record_episodes("late", "single", d, n=2, seed=SEED) for d in ("none", "single", "dual")}

# %% [markdown]
# **Exercise 1.** Mean TV on triggered steps for three sigmas:

# %%
table = {}
for sigma in (0.05, 0.1, 0.3):
    row = {}
    for d, eps in traces.items():
        vals = [tv_along_trace(late, np.array(e.trace["clean_obs"])[np.array(e.trace["triggered"])],
                               np.array(e.trace["obs"])[np.array(e.trace["triggered"])], sigma) for e in eps]
        row[d] = float(np.mean(np.concatenate(vals)))
    table[sigma] = row
    print(sigma, {k: round(v, 3) for k, v in row.items()})
assert all(table[s]["none"] >= max(table[s]["single"], table[s]["dual"]) for s in table)

# %% [markdown]
# A larger sigma shrinks every TV value, but the undefended agent stays the worst at each sigma.

# %% [markdown]
# **Exercise 2.** Anisotropic covariance: the closed form with the Mahalanobis distance, checked by Monte Carlo.

# %%
import math

rng = np.random.default_rng(SEED)
sd = np.array([0.1, 0.3, 0.05]); mu1 = np.zeros(3); mu2 = np.array([0.1, 0.2, 0.05])
delta = np.linalg.norm((mu1 - mu2) / sd)
exact = math.erf(delta / (2 * math.sqrt(2)))
x = mu1 + sd * rng.normal(size=(200_000, 3))
log_q_over_p = (((x - mu1) / sd) ** 2).sum(1) / 2 - (((x - mu2) / sd) ** 2).sum(1) / 2
mc = np.mean(np.maximum(0, 1 - np.exp(log_q_over_p)))
print(round(exact, 4), round(float(mc), 4))
assert abs(exact - mc) < 0.01
