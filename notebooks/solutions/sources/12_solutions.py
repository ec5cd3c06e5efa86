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
# # Solutions to notebook 12 (the capstone)
#
# **Learning goals.** Check your answers to the capstone's exercises and quiz.
#
# **Prerequisites.** Notebook 12.
#
# **Run time:** about 20 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import DefenderConfig, OperatingPoint, Recovery, RTSDefender, load_defender, load_victim
from rts_tutorial.course.capstone import (
    LOCKOUT_RULE,
    defended_live,
    retention_rows,
    retention_table,
    shipped_live,
    student_model,
    student_thresholds,
)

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
# test already flags every triggered step (notebook 12's table), so the box can only change the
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
# off too (notebook 03).

# %%
for attack in attacks:
    a, b = rows["yours, Algorithm 1", attack], rows["yours + range check", attack]
    same = (a["detected"], a["untriggered_flags_per_episode"]) == (b["detected"], b["untriggered_flags_per_episode"])
    assert same and abs(a["mean"] - b["mean"]) < 1e-6   # live: direction (the box never fires on these episodes: same flags, same returns)

# %% [markdown]
# **Exercise 2. Resynchronise.** The `resync` recovery rule (notebook 10) accepts a flagged observation
# again once the observed stream has been self-consistent under $T$ for `window` steps. At `fpr=0.01`:

# %%
tight = {
    "yours, paper's recovery rule": defended_live(late, lambda env: RTSDefender(env, my_model, my_h[TIGHT_RATE]), EPISODES, SEED, ("clean", "one-shot")),
    "yours, resync": defended_live(late, lambda env: RTSDefender(env, my_model, my_h[TIGHT_RATE], recovery=Recovery("resync")), EPISODES, SEED, ("clean", "one-shot")),
}
rows2 = retention_rows({"undefended": runs["undefended"], **tight}, clean_mean)
display(Markdown(retention_table({k: v for k, v in rows2.items() if k[0] != "undefended"})))

# %% [markdown]
# **Answer.** On this machine, both (the table). Under the paper's recovery rule a flag hands the agent a
# prediction, the next prediction starts from it, and at a low threshold the next true observation is
# flagged again: the defender runs open loop until the hopper falls, on clean episodes (its own false
# alarms start it) and after the one-shot (an accepted edit starts it). `resync` checks the observed
# stream against itself and accepts it again after a few self-consistent steps, so the defender comes
# back. How much the paper's recovery rule loses with *your* model depends on the model and the machine
# (notebook 12 leaves it unasserted); that `resync` keeps most of the return is what the check below
# holds to. What it costs (notebook 10): an attacker who keeps the stream self-consistent is accepted too.

# %%
assert min(rows2["yours, resync", a]["retention"] for a in ("clean", "one-shot")) > 0.7   # live: direction (stress run, shipped dual/resync at fpr=0.01: 0.99 and 1.03)

# %% [markdown]
# **Exercise 3. More episodes.** A paired comparison whose CI straddles 0 is undecided, but there are two
# kinds. A *narrow* CI around 0 (say within $\pm 0.05$) already decides something: no difference larger
# than its half-width; more episodes would only shrink an effect nobody cares about. A *wide* one decides
# nothing yet. With paired differences of mean $\bar d$ and standard deviation $\sigma$ over $n$ episodes,
# a 95% CI's half-width is about $1.96\,\sigma/\sqrt n$ (a normal approximation; the tables use a
# bootstrap), so it excludes 0 when $n \ge (1.96\,\sigma/|\bar d|)^2$, if $\bar d$ and $\sigma$ stay what
# they are (a rough guess from a small sample). For every comparison of the tables above against the
# undefended agent:

# %%
for (who, attack), r in {**rows, **rows2}.items():
    d = r["vs_undefended"]
    if d is None:
        continue
    diffs = (np.array([e.ret for e in {**runs, **tight}[who][attack]]) - np.array([e.ret for e in runs["undefended"][attack]])) / clean_mean
    lo, hi = d["ci95"]
    if not lo <= 0 <= hi:
        verdict = "decided: a difference"
    elif hi - lo <= 0.1:
        verdict = f"decided: no difference beyond {max(-lo, hi):.2f}"
    else:
        verdict = f"undecided; about {int(np.ceil((1.96 * diffs.std(ddof=1) / abs(diffs.mean())) ** 2))} episodes might decide it"
    print(f"{who:30s} {attack:9s} {d['mean']:+.2f} [{lo:+.2f}, {hi:+.2f}]  {verdict}")

# %% [markdown]
# A difference that is exactly 0 on every episode (the shipped defender's one-shot row at the default
# operating point in notebook 12: nothing is flagged) is not undecided for want of episodes: the two
# conditions are the same episodes. To run more, raise `EPISODES` in notebook 12.
#
# ## Check your understanding: answers
#
# 1. A threshold chosen on the evaluation episodes is fitted to them: its false-positive rate on them is
#    then no estimate of the rate on new episodes, and a claim that it "flags no clean step" is true by
#    construction. Calibration episodes are never played by the evaluation (their own seed range).
# 2. (a) A false alarm on an untriggered step starts the lock-out: from then on the agent acts on
#    predictions from predictions until it falls, although every triggered step was flagged (the `fpr=0.01`
#    clean rows); (b) under the two-step attack the second recovered step is predicted
#    from the first prediction, and an inaccurate model's compounding error can be enough to fall
#    (notebook 04).
# 3. An operating point of higher rate flags more clean steps; under the paper's recovery rule each flag hands the agent a prediction
#    and makes the next check start from it, so false alarms come in runs, and a run long enough ends in
#    a fall.
