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
# # Solutions to notebook 06
#
# **Learning goals.** Check your answers to notebook 06's exercises and quiz.
#
# **Prerequisites.** Notebook 06.
#
# **Run time:** about 10 s on a 2-core CPU (measured). Every number comes from the shipped full run.
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.course import load_results

s = load_results()["summary"]


def block(recipe, agent, op="paper_threshold"):
    return s["recipes"][recipe]["agents"][agent][op]


# %% [markdown]
# **Exercise 1. How many episodes?** The paired per-episode differences (dual-defended minus clean,
# in units of the clean mean) have a mean $\bar d$ and a standard deviation $\sigma$. A 95% CI's
# half-width is about $1.96\,\sigma/\sqrt{n}$, so its lower end reaches $0.90$ (in retention,
# $1 + \bar d - 1.96\,\sigma/\sqrt n \ge 0.90$) when
# $n \ge \left(1.96\,\sigma / (1 + \bar d - 0.90)\right)^2$. That treats the 50 episodes as
# independent, as the stored one-level bootstrap CI (`ci95_episodes`) does; the verdict's own CI
# (`ci95`) resamples the five model seeds first and is a little wider. First check the normal
# approximation against the one-level bootstrap at $n = 50$:

# %%
cell = block("modern", "early")["single"]
clean = np.array(s["agents"]["early"]["clean"]["returns"])
dual = np.array(cell["dual_objective"]["returns"])
d = (dual - clean) / clean.mean()
sigma, n0 = d.std(ddof=1), d.size
boot = cell["paired"]["dual_minus_clean"]["ci95_episodes"]
half_normal, half_boot = 1.96 * sigma / np.sqrt(n0), (boot[1] - boot[0]) / 2
n_needed = int(np.ceil((1.96 * sigma / (1 + d.mean() - 0.90)) ** 2))
print(f"n = {n0}: mean difference {d.mean():+.3f}, sigma {sigma:.3f}; CI half-width normal {half_normal:.3f}, "
      f"bootstrap {half_boot:.3f}")
print(f"retention {1 + d.mean():.3f}; episodes needed for the lower end to reach 0.90: {n_needed}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert abs(d.mean() - cell["paired"]["dual_minus_clean"]["mean"]) < 1e-5  # shipped: data/results/summary.json (the summary's pairing)
assert abs(half_normal - half_boot) < 0.05 * half_boot  # shipped: data/results/summary.json
assert n_needed == 81 and n_needed < 2 * n0 and round(d.mean(), 3) == -0.024  # shipped: data/results/summary.json

# %% [markdown]
# The normal approximation's half-width is within 5% of the bootstrap's, so the method is sound.
# With this run's mean and spread the rule would need about 80 paired episodes (81: under twice as
# many) to call the row *reproduces* (a few more, as the seed -> episode CI is wider): the
# *inconclusive* reflects this run's power, not a measured loss,
# since the point estimate (2.4 points below the clean return) is well inside its CI, which
# includes 0. The estimate assumes the mean
# stays put; with more episodes it would move too, which is why the rule asks for the CI.

# %% [markdown]
# **Exercise 2. One model, not five.** Per model seed (10 episodes each), paper recipe, `late`,
# $h = 110$, two-step attack:

# %%
t = block("paper", "late")["two-step"]
cm = s["agents"]["late"]["clean"]["mean"]
per = {k: {o: t[f"{o}_objective"]["per_model_seed"][k] / cm for o in ("single", "dual")}
       for k in t["dual_objective"]["per_model_seed"]}
gain = t["paired"]["dual_minus_single_per_model_seed"]
for (k, r), g in zip(per.items(), gain):
    ok = r["dual"] >= 0.85 and r["single"] <= 0.50
    print(f"model seed {k}: single {r['single']:.2f}, dual {r['dual']:.2f}, dual - single {g:+.2f}: "
          f"{'meets' if ok else 'misses'} the retention conditions")
meets = sum(r["dual"] >= 0.85 and r["single"] <= 0.50 for r in per.values())

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(r["single"] <= 0.50 for r in per.values()) and min(gain) > 0.5  # shipped: data/results/summary.json
assert meets == 4 and min(r["dual"] for r in per.values()) < 0.8  # shipped: data/results/summary.json
assert round(t["dual_objective"]["retention"], 2) == 0.89  # shipped: data/results/summary.json (the pooled retention)


# %% [markdown]
# Every seed rescues the agent: the single-objective defender collapses with all five models and
# the dual one gains more than 50 points with each. But only 4 of the 5 dual models keep 85%, and
# the worst keeps under 80%. Pooling averages the models' quality away: a deployer who trains one
# model gets one draw from this spread, and the pooled 89% is the average draw, not a guarantee
# (with 10 episodes per seed, the spread itself is uncertain).

# %% [markdown]
# **Exercise 3. A claim the table does not test.** The rule, written first: *the quantity* is the
# paired difference dual - single under the single-step attack at $h = 110$ (how much the dual
# objective adds); *better on the longer-trained agent* means `late`'s difference exceeds
# `early`'s. **Reproduces:** `late`'s CI lies above 0 and entirely above `early`'s CI; **partly:**
# `late`'s CI lies above 0 and its mean exceeds `early`'s; **does not:** otherwise.

# %%
def verdict_more_steps(recipe):
    late = block(recipe, "late")["single"]["paired"]["dual_minus_single"]
    early = block(recipe, "early")["single"]["paired"]["dual_minus_single"]
    if late["ci95"][0] > 0 and late["ci95"][0] > early["ci95"][1]:
        return "reproduces", late, early
    return ("partly" if late["ci95"][0] > 0 and late["mean"] > early["mean"] else "does not"), late, early

verdicts = {}
for recipe in s["recipes"]:
    v, late, early = verdict_more_steps(recipe)
    verdicts[recipe] = v
    print(f"{recipe:6s}: late {late['mean']:+.2f} [{late['ci95'][0]:+.2f}, {late['ci95'][1]:+.2f}], "
          f"early {early['mean']:+.2f} [{early['ci95'][0]:+.2f}, {early['ci95'][1]:+.2f}]: {v}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert verdicts == {"paper": "reproduces", "modern": "does not"}  # shipped: data/results/summary.json
assert round(block("paper", "late")["single"]["paired"]["dual_minus_single"]["mean"], 2) == 0.37  # shipped: data/results/summary.json
assert 0 < block("paper", "early")["single"]["paired"]["dual_minus_single"]["ci95"][0]  # shipped: data/results/summary.json

# %% [markdown]
# With the paper recipe the sentence holds: the dual objective adds more than a third of the clean
# return on `late` (+0.37) and about a tenth on `early` (+0.12, its CI above 0 too but entirely
# below `late`'s). With the modern recipe it fails, because
# the single-objective defender already keeps everything on `late`: the dual term has nothing left
# to correct there. And `late` and `early` differ in more than "steps in a trajectory" (clean
# return, sensitivity to the trigger), so even the *reproduces* does not isolate the paper's reason.

# %% [markdown]
# ## Check your understanding: answers
#
# 1. **Accurate model, fewer claims reproduced.** Two of the paper's claims are about a *weakness*
#    of the single-objective model (it collapses under two-step attacks; it gives the agent states
#    it acts on wrongly). An accurate model does not have that weakness, so with it those claims
#    are only *partly* there, or open (on `early` the two-step one is open: its CI includes 0). The
#    defence works *better* with the modern recipe; the paper's explanation of *why* the dual term
#    helps is what needs the weakness, and whether the paper recipe's inaccuracy is that weakness,
#    deep dive 09's factorial cannot establish.
# 2. **`early`, single-step, *inconclusive*.** The rule reads the whole CI: "reproduces" needs its
#    lower end at least 0.90, "partly" at least 0.85. `early`'s returns vary a lot from episode to
#    episode (a fall costs most of an episode), so 50 episodes leave the CI reaching below 0.85;
#    exercise 1: about 80 would do.
# 3. **Lower threshold, lower return.** A lower $h$ flags more *clean* observations. Each flag
#    hands the agent the prediction $p_t$ instead of $o_t$, and the next prediction is made from
#    it; with an inaccurate $T$ the prediction drifts, the true observations that follow look far
#    from it and are flagged too (lock-out), and the agent acts open loop for a while.
# 4. **1% without defence.** The clean control, which has no backdoor and does not act at the
#    target, also keeps under 10% under the same trigger: the trigger (values of 70 where the
#    velocities never leave $\pm 10$) throws any actor off. The evidence for the backdoor is the
#    poisoned agents' action on triggered steps (at the target) against the control's (far from it).
# 5. **Errors, number for number.** No. The paper's "L2 distance" is, in its code, a per-dimension
#    MSE over the first 20 steps of one episode; ours is the L2 norm over all held-out transitions.
#    Only the direction of the single-vs-dual difference can be compared.
