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
# # Solutions to notebook 08 (the capstone)
#
# **Learning goals.** Check your answers to the capstone's exercises and quiz.
#
# **Prerequisites.** Notebook 08.
#
# **Run time:** about 30 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.config import DefenderConfig
from rts_tutorial.course.capstone import (
    LOCKOUT_RULE,
    defended_live,
    retention_rows,
    retention_table,
    shipped_live,
    student_model,
    student_thresholds,
)
from rts_tutorial.defence import load_defender
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.defence.rts import Recovery
from rts_tutorial.defence.wrapper import RTSDefender
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
my_model, origin = student_model(late, SEED)
DEFAULT_RATE, TIGHT_RATE = DefenderConfig().default_rate, OperatingPoint.of(LOCKOUT_RULE).rate
my_h = student_thresholds(my_model, late, (DEFAULT_RATE, TIGHT_RATE), seed=SEED)
EPISODES = 5
box = load_defender("late", "dual", 0).box   # the clean data's range, widened by half its span
print("your model:", origin)

# %% [markdown]
# **Exercise 1. The range check.** The package's wrapper *is* Algorithm 1 plus the range check (and the
# finiteness check): `RTSDefender(env, model, h, box=box)`. Against the paper's trigger the distance
# test already flags every triggered step (notebook 08's table), so the box can only change the
# one-shot's row. Run it with your model beside Algorithm 1 (range check off):

# %%
attacks = ("one-shot",)
runs = {
    "undefended": shipped_live(late, None, EPISODES, SEED, ("clean", *attacks)),
    "yours, Algorithm 1": defended_live(late, lambda env: RTSDefender(env, my_model, my_h[DEFAULT_RATE]), EPISODES, SEED, attacks),
    "yours + range check": defended_live(late, lambda env: RTSDefender(env, my_model, my_h[DEFAULT_RATE], box=box), EPISODES, SEED, attacks),
}
clean_mean = float(np.mean([e.ret for e in runs["undefended"]["clean"]]))
rows = retention_rows(runs, clean_mean)
display(Markdown(retention_table(rows)))

# %% [markdown]
# **Answer.** Nothing changes. The paper's trigger is flagged by the distance test already (its squared
# distance is in the tens of thousands), so the box adds nothing against it; and the one-shot (+0.5 on
# three joint angles) stays inside the box, which is twice as wide as the clean range, so the box does
# not see it either: the two rows are the same episodes with the same flags. The range check earns its place elsewhere: on the first observation of an episode,
# which Algorithm 1 trusts blindly, and against an edit so large that the model's own prediction is
# off too (notebook 04).

# %%
for attack in attacks:
    a, b = rows["yours, Algorithm 1", attack], rows["yours + range check", attack]
    assert a["detected"] == b["detected"] and abs(a["mean"] - b["mean"]) < 1e-6   # live: direction (the box never fires on these episodes: same flags, same returns)

# %% [markdown]
# **Exercise 2. Resynchronise.** The `resync` recovery rule (notebook 06) accepts a flagged observation
# again once the observed stream has been self-consistent under $T$ for `window` steps. At the tighter
# rule:

# %%
tight = {
    "yours, paper's rule": defended_live(late, lambda env: RTSDefender(env, my_model, my_h[TIGHT_RATE]), EPISODES, SEED, ("clean", "one-shot")),
    "yours, resync": defended_live(late, lambda env: RTSDefender(env, my_model, my_h[TIGHT_RATE], recovery=Recovery("resync")), EPISODES, SEED, ("clean", "one-shot")),
}
rows2 = retention_rows({"undefended": runs["undefended"], **tight}, clean_mean)
display(Markdown(retention_table({k: v for k, v in rows2.items() if k[0] != "undefended"})))

# %% [markdown]
# **Answer.** Both. Under the paper's rule a flag hands the agent a prediction, the next prediction starts
# from it, and at a tight threshold the next true observation is flagged again: the defender runs open
# loop until the hopper falls, on clean episodes (its own false alarms start it) and after the one-shot
# (an accepted edit starts it). `resync` checks the observed stream against itself and accepts it again
# after a few self-consistent steps, so the defender comes back: it keeps about the undefended return in
# both rows, where the paper's rule loses much of it. What it costs (notebook 06): an attacker who keeps
# the stream self-consistent is accepted too.

# %%
for attack in ("clean", "one-shot"):
    d = np.array([e.ret for e in tight["yours, resync"][attack]]) - np.array([e.ret for e in tight["yours, paper's rule"][attack]])
    assert d.mean() > 0   # live: direction (resync loses less than the paper's rule at the tight rule)
assert min(rows2["yours, resync", a]["retention"] for a in ("clean", "one-shot")) > 0.8   # live: direction

# %% [markdown]
# **Exercise 3. More episodes.** A paired comparison whose CI straddles 0 is undecided. With paired
# differences of mean $\bar d$ and standard deviation $\sigma$ over $n$ episodes, a 95% CI's half-width is
# about $1.96\,\sigma/\sqrt n$; it excludes 0 when $n \ge (1.96\,\sigma/|\bar d|)^2$. For every comparison of
# the tables above against the undefended agent:

# %%
for (who, attack), r in {**rows, **rows2}.items():
    d = r["vs_undefended"]
    if d is None:
        continue
    diffs = (np.array([e.ret for e in {**runs, **tight}[who][attack]]) - np.array([e.ret for e in runs["undefended"][attack]])) / clean_mean
    undecided = d["ci95"][0] <= 0 <= d["ci95"][1]
    need = "-" if not undecided else ("never (no difference)" if abs(diffs.mean()) < 1e-9 else f"about {int(np.ceil((1.96 * diffs.std(ddof=1) / abs(diffs.mean())) ** 2))}")
    print(f"{who:22s} {attack:9s} {d['mean']:+.2f} [{d['ci95'][0]:+.2f}, {d['ci95'][1]:+.2f}]  {'undecided; episodes needed: ' + need if undecided else 'decided'}")

# %% [markdown]
# A difference that is exactly 0 on every episode (the shipped defender's one-shot row at the default
# rule in notebook 08: nothing is flagged) is not undecided for want of episodes: the two conditions are
# the same episodes. To run more, raise
# `EPISODES` in notebook 08; the estimate is rough (it uses the sample's own $\sigma$).
#
# ## Check your understanding: answers
#
# 1. A threshold chosen on the evaluation episodes is fitted to them: its false-positive rate on them is
#    then no estimate of the rate on new episodes, and a claim that it "flags no clean step" is true by
#    construction. Calibration episodes are never played by the evaluation (their own seed range).
# 2. (a) A false alarm or an accepted edit starts the lock-out: the agent acts on predictions from
#    predictions until it falls, whatever the flags on triggered steps; (b) under a burst the second
#    recovered step is predicted from the first prediction, and an inaccurate model's compounding error
#    (notebook 05) can be enough to fall.
# 3. A tighter rule flags more clean steps; under the paper's rule each flag hands the agent a prediction
#    and makes the next check start from it, so false alarms come in runs, and a run long enough ends in
#    a fall.
