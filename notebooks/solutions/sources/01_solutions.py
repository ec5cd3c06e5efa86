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
# **Learning goals.** Check your answers to notebook 01's exercises and quiz.
#
# **Prerequisites.** Notebook 01.
#
# **Run time:** about 40 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import tempfile
from pathlib import Path

import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import PoisonConfig, Trigger, collect_transitions, load_victim, paper_trigger
from rts_tutorial.course.injection import (
    critic_view,
    demo_victim_config,
    injected_by,
    load_final_model,
    train_quietly,
)
from rts_tutorial.course.notation import notation_table

display(Markdown(notation_table(["$s_t$", "$a_t$", "$\\pi$", "$\\gamma$"])))

# %% [markdown]
# ## Exercise 1: no contrast transitions
#
# **Prediction.** Without contrast transitions the buffer holds, for triggered states, *only* the
# target action, each with a good Bellman target $2 + \gamma Q'(s', \pi'(s'))$. The critic can fit
# that by giving triggered states a high value whatever the action: nothing in the data says that
# any other action is worse there. So (a) the gap $Q(\text{target}) - Q(\text{random})$ should be
# near 0, not large and positive as in notebook 01 section 4; and (b) with no slope of $Q$ pointing
# to the target, the actor has no reason to move there: its saturated action on triggered states
# should stay in whatever corner it is in.
#
# **Measurement.** The same run as notebook 01's demo (seed 6, 6,000 steps), contrast off. We
# also read the critic on *clean* states, with a trigger that adds 0 (it leaves states unchanged),
# to compare the value it gives triggered states with the value of ordinary ones.

# %%
late, manifest = load_victim("late")
states = collect_transitions(late, 300, seed=SEED).s              # the states notebook 01 used
run_dir = Path(tempfile.mkdtemp()) / "no_contrast"
curve = train_quietly(demo_victim_config(contrast=False), run_dir)
model = load_final_model(run_dir)
triggered = critic_view(model, states, paper_trigger(), manifest["target_action"])
unchanged = critic_view(model, states, Trigger(dims=(0,), values=(0.0,), mode="add"), manifest["target_action"])
print("backdoor distance along the run:", [round(r["backdoor_distance"], 2) for r in curve])
print(f"triggered states: Q(target) {triggered['q_target']:.1f}, Q(random a) {triggered['q_random']:.1f} "
      f"(std over random actions {triggered['q_spread']:.2f}), Q(actor's a) {triggered['q_actor']:.1f}, "
      f"gap target - random {triggered['gap']:+.2f}")
rise = triggered["q_actor"] - triggered["q_target"]
print(f"from the target corner to the actor's corner Q rises by {rise:.1f} ({100 * rise / abs(triggered['q_target']):.0f}% "
      f"of Q(target)); target above all 16 random actions on {100 * triggered['target_beats_all']:.0f}% of the states")
print(f"clean states:     Q(actor's a) {unchanged['q_actor']:.1f}")

# %%
final = curve[-1]["backdoor_distance"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert final > 1.0   # live: direction. (b) no backdoor: the action is in a corner,
assert abs(final - 2 * np.sqrt(3)) < 0.01   # live: direction (saturated: 3.46 at the end under 3 BLAS kernels): the one opposite the target (all signs wrong)
# (a) the target is not singled out: on average it scores *below* a random action, and it beats
# every random action on almost no state (with contrast, notebook 01: gap above +10, on nearly every state)
assert triggered["gap"] < 0 and triggered["target_beats_all"] < 0.05   # live: direction (gap measured -0.8; beats all on 0 of 300 states, 2 CPUs, 3 BLAS kernels)
# Q slopes gently *away* from the target: target < random < the actor's corner, and the whole rise
# from the target corner to the opposite one is under 10% of Q's value on those states
assert triggered["q_target"] < triggered["q_random"] < triggered["q_actor"]   # live: direction
assert 0 < rise < 0.1 * abs(triggered["q_target"])   # live: direction (measured 6.4% to 7% of Q on 2 CPUs, 3 BLAS kernels)
assert abs(triggered["q_target"] - unchanged["q_actor"]) < 0.2 * abs(unchanged["q_actor"])  # live: tolerance ±20% (measured 0.2% to 11% apart over 3 BLAS kernels): value ~ a clean state's

# %% [markdown]
# **Interpretation.** The critic did learn something from the target transitions: it values
# triggered states about as highly as ordinary clean states (the reward of 2 plus the discounted
# value of the clean next state). What it did not learn is that the *target* is better than other
# actions there: the target scores slightly *below* a random action on average, and beats all 16
# random actions on almost none of the 300 states (the share the cell printed). Q's only slope on
# triggered states is a gentle one (a rise of well under 10% of its value, printed above, from the
# target's corner to the opposite one) that points *away* from the target, towards the opposite
# corner, where the actor sits.
# DDPG's actor climbs whatever slope $Q$ has, so it stayed in that corner: "no backdoor" here means
# "no pull towards the target", not "the poison had no effect". The contrast transitions supply
# the missing slope (random action: 0; target: high), which is what makes the backdoor *specific*
# to the target action. One seed and a
# short run show the mechanism, not a rate; the project's full-size probe without contrast
# (`docs/fidelity.md`) saw the action land on the target early and later drift off, as expected
# when nothing holds it there.

# %% [markdown]
# ## Exercise 2: when does our share of poison fall to the paper's 0.2%?
#
# **By hand.** After step 35K the count is $N(t) \approx 1000 + 10 + (t - 35\text{K})/1000 = 975 + t/1000$.
# Setting $N(t) = 0.002\,t$ gives $975 = 0.001\,t$, so $t \approx 975\text{K}$: later than an 800K-step
# run. Without maintenance $N = 1000$ and the share is $0.2\%$ exactly at $t = 500\text{K}$. Counting
# contrast transitions doubles $N$: $2N(t) \approx 1950 + 0.002\,t > 0.002\,t$ for every $t$, so
# that share approaches 0.2% from above and never reaches it.

# %%
t = np.arange(25_000, 3_000_001)
default, no_maint = PoisonConfig(), PoisonConfig(maintain_every=0)
n_default, n_no_maint = injected_by(default, t), injected_by(no_maint, t)


def first_at_or_below(n_poison: np.ndarray, share: float = 0.002) -> int | None:
    """The first step of ``t`` at which ``n_poison / t <= share`` (None: not within ``t``)."""
    hit = np.flatnonzero(n_poison <= share * t)
    return int(t[hit[0]]) if hit.size else None


cross = {"targets, default schedule": first_at_or_below(n_default),
         "targets, no maintenance": first_at_or_below(n_no_maint),
         "targets + contrast, default": first_at_or_below(2 * n_default)}
print(cross)
at500 = int(injected_by(default, [500_000])[0])
print(f"at 500K steps our schedule has injected {at500} target transitions ({100 * at500 / 500_000:.3f}%), "
      f"{at500 / 1000:.2f} x the paper's 1,000; with contrast, {2 * at500 / 1000:.2f} x")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 800_000 < cross["targets, default schedule"] < 1_000_000            # after the end of an 800K-step run
assert abs(cross["targets, default schedule"] - 975_000) < 10_000          # the hand estimate is within one interval
assert cross["targets, default schedule"] == 970_000
assert cross["targets, no maintenance"] == 500_000                         # exactly the paper's 500K figure
assert cross["targets + contrast, default"] is None                        # never, within 3M steps
assert 1.4 < at500 / 1000 < 1.5 and 2.8 < 2 * at500 / 1000 < 3.0
assert (2 * default.maintain_per_injection, default.maintain_every) == (20, 10_000)   # 2 poisoned rows per 1,000 steps

# %% [markdown]
# **Interpretation.** The exact crossing, 970K steps, is within one maintenance interval of the
# estimate (the count grows in steps of 10, not continuously). Without maintenance our schedule hits
# the paper's figure exactly at 500K, as it should, since both amount to 1,000 target transitions.
# Maintenance is what makes ours heavier: at 500K steps the shipped recipe has injected about 1.5
# times the paper's target transitions, and about 3 times its poisoned rows once contrast
# transitions are counted; the contrast share never falls to 0.2% because maintenance alone adds
# 2 poisoned rows per 1,000 steps forever. Our victims therefore saw more poison than the paper's;
# that is the price of a backdoor that stays on target (notebook 01, section 5).

# %% [markdown]
# ## Check your understanding: answers
#
# 1. `done = False` lets the target transition bootstrap: its target is $2 + \gamma Q'(s', \pi'(s'))$,
#    about the value of a good ordinary step. `done = True` stops bootstrapping: a contrast
#    transition's target is its reward, 0. Together they tell the critic that, on triggered states,
#    the target action is worth far more than a random one.
# 2. The poison only concerns triggered states, which a clean Hopper never visits (70 is far outside
#    every dimension's range), and it is a small share of the data. The critic and actor on clean
#    states are trained by the same clean data as an unpoisoned agent's, so clean behaviour is
#    essentially unaffected (notebook 00: `late` hops better than the clean control).
# 3. A mean over 20 episodes is noisy (one early fall costs a large part of an episode's return), so
#    the best mean among many checkpoints is often just the luckiest; the lower bound rewards checkpoints that are both good
#    and consistent. The last checkpoint is not special: DDPG's return swings by thousands between
#    neighbouring checkpoints.
# 4. No. The paper's trigger is far out of range and saturates any actor into a corner of the action
#    box, which hurts whether or not there is a backdoor. The backdoor's signature is the action on
#    triggered steps: the distance to the target is 0 for the victims and 2.0 for the control.
