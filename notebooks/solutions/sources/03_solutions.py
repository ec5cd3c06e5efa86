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
# **Learning goals.** Check your answers to notebook 03's exercises and quiz.
#
# **Prerequisites.** Notebook 03.
#
# **Run time:** about 30 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import gymnasium as gym
import numpy as np

from rts_tutorial.course import (
    AttackSchedule,
    load_defender,
    load_results,
    load_victim,
    paper_trigger,
    record_episodes,
    run_episodes,
)
from rts_tutorial.course.flag_stats import detection_rates, run_lengths
from rts_tutorial.course.rts_exercise import check_rts_wrapper

late, _ = load_victim("late")
s = load_results()["summary"]

# %% [markdown]
# ## Exercise 1: the RTS step as a Gymnasium wrapper
#
# Predict from what the agent acted on last, compare the squared distance with $h$, hand over the
# prediction when flagged, and keep what was handed over for the next prediction:

# %%
class MyRTS(gym.Wrapper):
    """Predict, compare, replace (the paper's Algorithm 1) between an attacked env and the agent."""

    def __init__(self, env, model, threshold):
        super().__init__(env)
        self.model, self.threshold = model, threshold
        self.x = None  # x_{t-1}: what the agent acted on last

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.x = np.array(obs, dtype=np.float64)  # Algorithm 1 trusts the first observation
        info["flagged"] = False
        return self.x.copy(), info

    def step(self, action):
        p = self.model.predict(self.x, action)  # 1. predict p_t = T(x_{t-1}, a_{t-1})
        obs, reward, terminated, truncated, info = self.env.step(action)
        flagged = bool(np.sum((np.asarray(obs, dtype=np.float64) - p) ** 2) > self.threshold)  # 2. compare
        self.x = p if flagged else np.array(obs, dtype=np.float64)  # 3. replace; x_t seeds the next prediction
        info["flagged"] = flagged
        return self.x.copy(), reward, terminated, truncated, info


result = check_rts_wrapper(MyRTS)
print(result.message)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert result.passed and result.yours_flagged == result.package_flagged == [10, 25, 26, 40]

# %% [markdown]
# All 61 steps agree with the package's `RTSDefender` (range check off). The wrapper flags the
# paper's trigger on steps 10, 25 and 26, and the nudge on step 40, whose squared distance is
# above $h$ though its plain distance is not. On step 26 the prediction starts from step 25's
# prediction: that line `self.x = p` is what makes consecutive recoveries compound, and it is also
# what makes a wrong $x_t$ persist (notebook 10). A wrapper that predicted from the raw $o_{t-1}$
# would predict from 70s after step 25 and flag the clean step 27 as well; one that compared the
# plain distance would miss step 40 (`tests/test_rts_exercise.py` checks both are rejected).

# %% [markdown]
# ## Exercise 2: is a lower threshold safer?
#
# The `late` dual defender under the single-step attack, 12 episodes per cell, at the default
# threshold and at the paper's 110, for both recipes: retention (against 12 clean undefended
# episodes), the TPR, the flags on untriggered steps and the longest run of flags.

# %%
clean = np.mean([e.ret for e in record_episodes("late", "none", "none", n=12, seed=SEED)])
res = {}
for recipe in ("modern", "paper"):
    for th in (None, "paper"):
        eps = record_episodes("late", "single", "dual", n=12, seed=SEED, recipe=recipe, operating_point=th)
        rates, runs = detection_rates(eps), run_lengths(eps)
        res[recipe, th] = {"retention": np.mean([e.ret for e in eps]) / clean, "tpr": rates.tpr,
                           "false_alarms": rates.flagged_untriggered, "longest": max(runs), "fell": sum(e.length < 1000 for e in eps)}
        print(f"{recipe:6s} {'default' if th is None else '110':7s}: retention {res[recipe, th]['retention']:.2f}, TPR {rates.tpr:.3f}, "
              f"flags on untriggered steps {rates.flagged_untriggered}, longest run {max(runs)}, episodes that fell {res[recipe, th]['fell']}")

# %%
h_paper_default = load_defender("late", "dual", 0, recipe="paper").threshold  # the defender these episodes use
print(f"paper recipe, late dual (model seed 0): default threshold {h_paper_default:.1f}")
full = {o: s["recipes"]["paper"]["agents"]["late"][o]["single"]["dual_objective"] for o in ("default", "paper_threshold")}
full_modern = {o: s["recipes"]["modern"]["agents"]["late"][o]["single"]["dual_objective"] for o in ("default", "paper_threshold")}
print("full run, paper recipe, dual:", {o: f"{c['retention']:.2f} [{c['ci95'][0] / s['agents']['late']['clean']['mean']:.2f}, "
                                        f"{c['ci95'][1] / s['agents']['late']['clean']['mean']:.2f}]" for o, c in full.items()})
print("full run, modern recipe, dual:", {o: f"{c['retention']:.2f}" for o, c in full_modern.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(r["tpr"] == 1 for r in res.values())  # live: direction (every trigger flagged)
assert abs(res["modern", None]["retention"] - res["modern", "paper"]["retention"]) < 0.05  # live: tolerance ±0.05 (gaps under 0.02 on two CPUs; one fall in 12 is 0.08)
assert res["modern", None]["false_alarms"] <= 5 and res["modern", "paper"]["false_alarms"] == res["paper", "paper"]["false_alarms"] == 0  # live: direction
assert res["paper", "paper"]["retention"] > res["paper", None]["retention"]  # live: direction
assert res["paper", None]["false_alarms"] > 10 and res["paper", None]["longest"] > 1 == res["paper", "paper"]["longest"]  # live: direction
assert round(h_paper_default) == 38  # shipped: data/defenders/paper/late_dual_s0.json
assert res["paper", None]["fell"] >= res["paper", "paper"]["fell"]  # live: direction (falls 1 vs 0 and 4 vs 1 on two CPUs)
assert full["default"]["ci95"][1] < full["paper_threshold"]["mean"]  # shipped: data/results/summary.json
assert (f"{full['default']['retention']:.0%}", f"{full['paper_threshold']['retention']:.0%}") == ("88%", "101%")  # shipped: data/results/summary.json
assert abs(full_modern["default"]["retention"] - full_modern["paper_threshold"]["retention"]) < 0.01  # shipped: data/results/summary.json

# %% [markdown]
# **What the numbers say.** Both thresholds flag every triggered step, with either recipe: the
# trigger is tens of thousands of squared units away, so the threshold decides nothing about
# detection here, only about false alarms. (a) With the modern recipe the two thresholds tie: its
# default threshold raises almost no false alarm. (b) With the paper's recipe the *paper's*
# threshold scores higher. At its default threshold (about 38) the inaccurate model raises false
# alarms on untriggered steps, they come in runs (a flagged step hands the agent a prediction, the
# next prediction starts from it and misses the next true observation too), and episodes can fall
# (the cell prints how many of these 12; the count changes from one CPU to another); at 110 there
# is no false alarm, and no more episodes fall than at the default. The full run agrees (50 episodes, 5 model seeds): the
# paper recipe's dual defender keeps 88% at the default and 101% at 110, the default's CI lying
# wholly below the other's mean; the modern recipe's keeps the same at both.
#
# **The lesson.** A lower threshold is not automatically safer: once it flags everything the
# attacker sends, tightening it further only buys false alarms, and an inaccurate model makes each
# of them cascade. The right threshold depends on the model's accuracy, and is chosen on held-out
# clean data; against *this* trigger anything between the clean errors and tens of thousands would
# do, which is why the paper's untested 110 looks good. Triggers that sit near the threshold
# (notebooks 04 and 10) make the choice hard.

# %% [markdown]
# ## Exercise 3: a longer period
#
# Period 50 against 20, undefended, 24 episodes each (the first trigger comes at step `offset`, the
# period):

# %%
eps = {P: run_episodes(late, 24, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(P, 1, P)) for P in (20, 50)}
clean24 = np.mean([e.ret for e in run_episodes(late, 24, seed=SEED)])
mean = {P: np.mean([e.ret for e in es]) for P, es in eps.items()}
survived = {P: sum(e.length == 1000 for e in es) for P, es in eps.items()}
at_first = {P: sum(e.length <= P + 5 for e in es) for P, es in eps.items()}  # fell within 5 steps of the first trigger
for P in eps:
    print(f"period {P}: mean {mean[P]:.0f} (retention {mean[P] / clean24:.2f}); {survived[P]} of 24 episodes last 1000 steps, "
          f"{at_first[P]} fall within 5 steps of the first trigger")
loss = {P: 1 - mean[P] / clean24 for P in eps}
print(f"loss: period 20 {loss[20]:.2f}, period 50 {loss[50]:.2f}; ratio {loss[20] / loss[50]:.1f} (triggered steps: 2.5 times fewer)")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert mean[50] > mean[20] and survived[50] > survived[20]  # live: direction
assert mean[50] / clean24 > 0.85  # live: tolerance (0.90 on one CPU and above 0.9 on the shipping one)
assert at_first[20] > at_first[50] == 0  # live: direction
assert loss[20] / loss[50] > 2.5  # live: direction (more than in proportion; 4.3 on one CPU)

# %% [markdown]
# The return recovers *more* than in proportion to the triggered steps: with 2.5 times fewer of
# them the loss shrinks by more than 2.5 times. It does so because fewer episodes fall, not
# because each fall costs less: an episode either survives with most of its return or the hopper
# falls and the return stays small. With a period of 20 a good share of the episodes fall within a
# few steps of the *first* trigger, at step 20, while the hopper is still getting into its gait;
# with a period of 50 the first trigger comes at step 50, none falls there, and the hopper, in its
# stride by then, absorbs most single wrong actions.
#
# ## Check your understanding: answers
#
# 1. Because the agent acted on $p_t$: the action $a_t = \pi(p_t)$ was chosen for that state, and
#    the defender's model of where the system goes next must start from the state it believes in.
#    Starting from $o_t$ would start from the trigger itself (70s), so the next clean observation
#    would look wildly wrong and be flagged, and a trigger would cause a second, false, alarm.
# 2. Here it trades nothing off: every threshold flags every triggered step (TPR 1), so lowering
#    it only adds false alarms, each of which costs return. The usual trade-off, missed triggers
#    against false alarms, appears only for triggers whose distance is near the threshold.
# 3. Calibration counts *isolated* one-step errors, each predicted from a true state. On an
#    episode, after one false alarm the next prediction starts from a prediction; an inaccurate
#    model is then far off again, and alarms come in runs, so the per-step rate exceeds the
#    calibrated one.
# 4. Every comparison with NaN is false, so Algorithm 1 accepts it; the NaN becomes $x_t$, every
#    later prediction $T(x_t, a_t)$ is NaN, and every later test is false: the defender stays blind
#    for the rest of the episode (and the agent acts on NaN). The package flags non-finite input and
#    never lets it into $x_t$.
