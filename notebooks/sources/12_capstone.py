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
# # 12 · Deep dive: the capstone: your model, your wrapper, live attacks
#
# This lesson is *optional: a deep dive beyond the paper*. It stands on the core lessons and on deep dive
# 10 (the lock-out).
#
# **Learning goals.** After this notebook you can
# 1. put the pieces of the course together: the dynamics model you trained in notebook 02, behind the
#    RTS wrapper you wrote in notebook 03, with a threshold you calibrate yourself;
# 2. defend live episodes of the `late` victim against the paper's single- and two-step attacks and
#    against the one-shot perturbation that locks the paper's recovery rule out (notebook 10);
# 3. compare your defender with the shipped one on the same episodes (paired), with 95% CIs, and say
#    which differences the data decide.
#
# **Prerequisites.** Notebooks 02 (your model), 03 (your wrapper, Exercise 1), 04 (the two-step
# attack) and 10 (the lock-out). Run 02 first if you can: its last cell saves your model for this
# notebook; without it this notebook trains the same model the same way (about 10 s more).
#
# **Run time:** about 30 s on a 2-core CPU (measured). That is the longer path, without notebook 02's
# saved model (this notebook then trains one, about 10 s of it); with the saved model, about 30 s.
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import gymnasium as gym  # noqa: F401 - the MyRTS class you paste from notebook 03 subclasses gym.Wrapper
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course.notation import notation_table

display(Markdown(notation_table(["$o_t$", "$x_t$", "$p_t$", "$T$", "$h$"])))

# %% [markdown]
# ## 1. Your dynamics model
#
# Notebook 02 trained four models on its small data set of `late`'s transitions; its last cell saved the
# modern dual-objective one into `notebooks/my_work/`. The next cell loads it (and says so), or, when 02
# has not been run on this machine, trains the same model on the same data with the same seed. (If you
# ran 02 with `RTS_FULL=1`, yours was trained on the full 50,000 transitions: all the better.)

# %%
from rts_tutorial.course import load_victim
from rts_tutorial.course.capstone import student_model

late, _ = load_victim("late")
my_model, origin = student_model(late, SEED)
print("your model:", origin)

# %% [markdown]
# ## 2. Your threshold
#
# A threshold is chosen on clean data, never on attacked episodes: 10,000 transitions from fresh clean
# *calibration* episodes (seeds no evaluation uses), collected as the shipped defenders' were (the
# victim's own actions, with Gaussian action noise on 1% of the steps), and $h$ the squared error your model exceeds on a
# share `rate` of them. Two rates: the default operating point's $10^{-4}$, and the stress tests'
# second operating point, $10^{-2}$ (where notebook 10 showed the lock-out). (The shipped defenders
# used 100,000 transitions: at a rate of $10^{-4}$ on 10,000, exactly one error may exceed $h$, so $h$
# is the second-largest error and moves from machine to machine; notebook 02's last section shows why
# so rare a rate needs so many transitions.)

# %%
from rts_tutorial.course import DefenderConfig, OperatingPoint
from rts_tutorial.course.capstone import LOCKOUT_RULE, student_thresholds

DEFAULT_RATE, TIGHT_RATE = DefenderConfig().default_rate, OperatingPoint.of(LOCKOUT_RULE).rate
my_h = student_thresholds(my_model, late, (DEFAULT_RATE, TIGHT_RATE), seed=SEED)
print({f"fpr={r:g}": round(h, 2) for r, h in my_h.items()})
import inspect

from rts_tutorial.course import load_defender

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert my_h[TIGHT_RATE] < my_h[DEFAULT_RATE]   # live: direction (a higher rate is a lower threshold)

assert inspect.signature(student_thresholds).parameters["n"].default == 10_000   # exact: the helper's default
assert load_defender("late", "dual", 0).manifest["calibration_transitions"] == 100_000   # shipped: data/defenders/modern/late_dual_s0.json

# %% [markdown]
# ## 3. Your wrapper
#
# Paste your `MyRTS` class from notebook 03 (Exercise 1) into the next cell, replacing the line
# `MyRTS = None`. Until you do, the capstone uses `algorithm_1`: the package's wrapper with its range
# check off, the wrapper 03's check compared yours with. A wrapper that passes that check should give
# the same numbers below, up to rounding; at `fpr=0.01`, where one flag more or less
# changes a whole episode, some rows may differ.

# %%
MyRTS = None   # paste your class from notebook 03 here

# %%
from rts_tutorial.course.capstone import algorithm_1

wrapper_cls = MyRTS or algorithm_1
print("wrapper:", "yours" if MyRTS else "algorithm_1 (the reference; paste yours above)")


def yours(h):
    return lambda env: wrapper_cls(env, my_model, h)


# %% [markdown]
# ## 4. Live episodes: the paper's attacks and the lock-out
#
# Every condition plays the same 5 episode seeds (a paired comparison): the undefended agent, your
# defender, and the shipped dual-objective defender of `late` (modern recipe, model seed 0, with its range
# box), each at the default operating point; and, at `fpr=0.01`, your defender and the
# shipped one on the clean episodes and under the one-shot. The columns:
#
# - **retention**: mean return over the undefended clean mean, with a percentile-bootstrap 95% CI over
#   the 5 episodes (optimistic at so few: read a narrow CI from 5 episodes with care);
# - **triggered steps flagged**: the share of the attacked steps the defender replaced;
# - **untriggered flags / episode**: flags on steps the attacker did not touch: false alarms, and the
#   runs of flags that follow once the defender has lost the true state;
# - **vs undefended**: the paired difference in retention points, with its CI.
#
# Your defender runs through the Gymnasium wrapper, one episode at a time; the others in lockstep (the
# same episodes, batched).

# %%
from rts_tutorial.course import load_defender
from rts_tutorial.course.capstone import defended_live, retention_rows, retention_table, shipped_live

EPISODES = 5
shipped = load_defender("late", "dual", 0)
runs = {
    "undefended": shipped_live(late, None, EPISODES, SEED),
    "yours": defended_live(late, yours(my_h[DEFAULT_RATE]), EPISODES, SEED),
    "shipped": shipped_live(late, shipped.defence(), EPISODES, SEED),
    f"yours @{LOCKOUT_RULE}": defended_live(late, yours(my_h[TIGHT_RATE]), EPISODES, SEED, ("clean", "one-shot")),
    f"shipped @{LOCKOUT_RULE}": shipped_live(late, shipped.defence(LOCKOUT_RULE), EPISODES, SEED, ("clean", "one-shot")),
}
clean_mean = float(np.mean([e.ret for e in runs["undefended"]["clean"]]))
rows = retention_rows(runs, clean_mean)
display(Markdown(retention_table(rows)))

# %%
from rts_tutorial.course.plots import plot_retention_by_attack

plot_retention_by_attack(rows, clean_mean, f"late, {EPISODES} paired episodes per bar, grouped by attack")
plt.show()

# %% [markdown]
# **What the data decide, on any machine** (the cell after this one checks each):
#
# - **Your defender flags every triggered step of the paper's attacks.** The trigger writes 70 into
#   eight dimensions whose clean values stay within a few units (the shipped defender's range box ends
#   below 11 on every one of them): its squared distance to any prediction inside that range is in the
#   tens of thousands, far above either threshold.
# - **Under the two-step attack your defender keeps far more than no defence**: the undefended agent
#   keeps about 1% of its clean return, yours more than half of it, and the paired difference's CI lies
#   above 0. A model trained for seconds on notebook 02's small data set is mostly enough against this
#   trigger; it is less accurate than the shipped ones, and on some machines an episode still falls
#   after a run of false alarms (compare its untriggered flags with the shipped defender's).
# - **The one-shot costs the undefended agent nothing**, and at the default operating point neither
#   defender flags it: a +0.5 edit of three joint angles has a squared size of 0.75, far under both
#   default thresholds.
# - **At `fpr=0.01` the one-shot locks the shipped defender out**: it keeps under 10%,
#   as in the shipped stress run (`data/stress/stress.json`: 0.017), where the undefended agent keeps
#   everything, and it keeps less than the same defender on the same clean episodes (paired). The
#   one-shot is not flagged: it is *accepted*, so $x_t$ leaves the true state; the next true observation
#   is then far from the prediction made from it and is flagged, and from there the defender predicts from
#   its own predictions and never accepts the real stream again. At that operating point clean episodes
#   cost return too: a per-step rate of $10^{-2}$ alone means about 10 false alarms an episode, and each
#   can start the same run of flags.
#
# How *your* defender does at `fpr=0.01` depends on your model and this machine's
# digits: read it off the table, and compare its clean row with its one-shot row before you blame the
# attacker.

# %%
from rts_tutorial.course import load_stress, paired_difference, paper_trigger
from rts_tutorial.course.capstone import CAPSTONE_ATTACKS

for attack in ("single", "two-step"):
    assert rows["yours", attack]["detected"] >= 1.0   # live: direction (every triggered step flagged)
box_top = shipped.box.high[list(paper_trigger().dims)]
for who in ("yours", "shipped"):
    assert rows[who, "one-shot"]["detected"] <= 0.0   # live: direction (0.75 plus a one-step error, far under h)
one_shot = CAPSTONE_ATTACKS["one-shot"].trigger
tight = f"shipped @{LOCKOUT_RULE}"
shot_vs_clean = paired_difference([e.ret for e in runs[tight]["one-shot"]], [e.ret for e in runs[tight]["clean"]], scale=clean_mean)
print(f"{tight}: one-shot - clean, paired: {shot_vs_clean['mean']:+.2f} [{shot_vs_clean['ci95'][0]:+.2f}, {shot_vs_clean['ci95'][1]:+.2f}]")
st = load_stress()
shipped_lockout = next(r for r in st["rows"] if r["section"] == "one_shot" and r["condition"] == "dual/paper" and r["x"] == 0.5 and r["threshold_rule"] == LOCKOUT_RULE)
print(f"shipped stress run, dual/paper at {LOCKOUT_RULE}, one-shot +0.5: retention {shipped_lockout['retention']:.3f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.all(box_top < 11) and np.sum((70 - box_top) ** 2) > 1e4 > max(my_h.values())   # shipped: data/defenders/modern/late_dual_s0.json
assert rows["undefended", "two-step"]["retention"] < 0.1   # live: direction (shipped runs: 0.01)
assert rows["yours", "two-step"]["vs_undefended"]["ci95"][0] > 0 and rows["yours", "two-step"]["vs_undefended"]["mean"] > 0.5   # live: CI (lower end 0.95 default kernels, 0.49 Prescott, with a model trained on one CPU)
assert rows["undefended", "one-shot"]["retention"] > 0.9   # live: direction (shipped stress run: 1.00)
assert np.isclose(sum(v**2 for v in one_shot.values), 0.75) and min(my_h[DEFAULT_RATE], shipped.threshold) > 10 * 0.75   # exact: 3 x 0.5^2; live: direction for h
assert rows[tight, "one-shot"]["retention"] < 0.1 and rows[tight, "one-shot"]["vs_undefended"]["ci95"][1] < 0   # live: CI
assert shot_vs_clean["ci95"][1] < 0   # live: CI (the one-shot, not the operating point alone)
assert round(shipped_lockout["retention"], 3) == 0.017   # shipped: data/stress/stress.json

# %% [markdown]
# ## Summary
#
# - The whole defence is three small pieces: a dynamics model trained on clean rollouts, a threshold
#   calibrated on other clean rollouts, and a wrapper that predicts, compares and replaces. Yours,
#   trained in seconds, flags every triggered step of the paper's attacks, and under the two-step attack
#   keeps far more of the return than no defence, as the shipped one does.
# - The paper's trigger is easy: anything that flags a 70 stops it. What separates defenders is what
#   happens after a flag, or after an edit they accept: at a high-rate operating point the paper's recovery
#   rule feeds predictions to predictions, and one unflagged one-shot is enough to lock it out.
# - Paired episodes and CIs decide what 5 episodes can decide (two-step vs no defence, the shipped
#   lock-out) and leave the rest to more episodes.
#
# ## Exercises
#
# 1. **Add the range box to your wrapper** (notebook 03, "What the package adds"): flag any
#    observation outside the clean data's range box (build one with `ObservationBox.from_data` from
#    `rts_tutorial.defence.rts` on clean transitions, or borrow the shipped defender's `.box`). Which
#    rows of the table change, if any, and why?
# 2. **Resynchronise.** Wrap your model in the package's `RTSDefender` with
#    `recovery=Recovery("resync")` (`rts_tutorial.defence.rts`) at `fpr=0.01` and
#    re-run its two rows. Does it escape the lock-out on clean episodes, under the one-shot, or both?
# 3. **More episodes.** Which of the table's comparisons are still undecided at 5 episodes? Pick one,
#    estimate from its CI how many episodes would decide it, and run them.
#
# ## Check your understanding
#
# 1. Why must the threshold be calibrated on episodes the evaluation never plays?
# 2. Your defender flags every triggered step and the agent still falls: name two ways that happens.
# 3. Why does an operating point of higher rate cost return on *clean* episodes under the paper's recovery rule?
#
# Solutions and answers: `solutions/12_solutions.ipynb`.
#
# ## Further reading
#
# - Chen, Gong, Wang and Hou, "Recover Triggered States: Protect Model Against Backdoor Attack in
#   Reinforcement Learning": the defence this course reproduces.
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual Foresight"
#   (arXiv:1710.00814): predict, compare, replace, on Atari, before RTS.

# %% [markdown]
# **Next:** this is the last lesson; the project's pages are listed in [the README](../README.md).
