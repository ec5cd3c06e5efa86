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
# # 04 · The two-step attack: consecutive triggers and compounding errors
#
# **Learning goals.** After this notebook you can
# 1. explain why two consecutive triggered steps are harder for RTS than one: the second
#    prediction starts from a prediction;
# 2. measure the compounding on recorded episodes: the state the agent acted on and its action,
#    against the real ones, and the runs of flags that follow a burst;
# 3. state the central result from the full run, with its uncertainty, and explain it: the paper's
#    pattern (the dual objective rescues the single one) appears with the paper's dynamics recipe,
#    and not with the modern one;
# 4. read the paper's claims beside our verdicts;
# 5. state the limits of the defence plainly.
#
# **Prerequisites.** Notebooks 02 (the two recipes and objectives) and 03 (the RTS step, the
# operating point).
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import load_results
from rts_tutorial.course.notation import notation_table

s = load_results()["summary"]
display(Markdown(notation_table(["$s_t$", "$o_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$\\pi$", "$h$", "$\\lambda$"])))

# %% [markdown]
# ## 1. Why two steps are harder
#
# The attacker now triggers two consecutive steps, $t$ and $t+1$, every 20 steps (20-21, 40-41,
# ...). On the first, RTS hands the agent $x_t = p_t = T(x_{t-1}, a_{t-1})$, a prediction from a
# *real* state. On the second it must predict from its own prediction, with the action the agent
# took on it: $x_{t+1} = T(x_t, \pi(x_t))$. Errors compound. If $\pi(x_t)$ is off, the next
# prediction starts from the wrong place *and* with the wrong action, and the agent has acted twice
# in a row on states that are not the real one. And on the first clean step after the burst, the
# true $o_{t+2}$ is compared with $T(x_{t+1}, a_{t+1})$, a prediction two steps removed from
# reality: if it is off by more than $h$, a true observation is flagged too. The dual objective
# aims at the first problem: it trains $T$ so that $\pi(x_t) \approx \pi(s_t)$.
#
# ## 2. Recorded episodes (a demonstration)
#
# **Question.** What happens on the recovered steps? **Measurement:** 6 episodes of the `late`
# victim under the two-step attack, defender model seed 0, for each recipe and objective, at the
# paper's threshold. Six episodes and one model seed make a demonstration of the mechanism, not a
# result: the result is the full run's (section 3).
#
# First one episode of each objective with the paper's recipe, the setting in which the paper's
# pattern reproduces. Black: the real state; green: what the agent acted on; red bands: triggered
# steps; crosses: flagged steps.

# %%
from rts_tutorial.course import record_episodes
from rts_tutorial.course.flag_stats import longest_run
from rts_tutorial.course.plots import plot_trajectory

traces = {(r, d): record_episodes("late", "two-step", d, n=6, seed=SEED, recipe=r, operating_point="paper")
          for r in ("paper", "modern") for d in ("single", "dual")}
for d in ("single", "dual"):
    ep = traces["paper", d][0]
    print(f"paper recipe, {d}-objective RTS, plotted episode: {ep.length} steps, return {ep.ret:.0f}, "
          f"longest run of flags {longest_run(ep.trace['flagged'])[1]}")
    fig = plot_trajectory(ep.trace, dims=(0, 1, 5), max_steps=240)
    fig.suptitle(f"paper recipe, {d}-objective RTS, two-step attack, paper's threshold", y=1.02); plt.show()
lengths = {d: [e.length for e in traces["paper", d]] for d in ("single", "dual")}
print("paper recipe, episode lengths:", lengths)
clean_flags = {key: [e.flagged_clean for e in eps] for key, eps in traces.items()}  # flags on untriggered steps
print("flags on untriggered steps, per episode:", clean_flags)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.mean(lengths["single"]) < 0.5 * np.mean(lengths["dual"])  # live: direction (means 207-220 against 955-983 steps on 2 BLAS kernels and 2 thread counts of one CPU; 210 against 725 on another, where two of the six dual episodes fell early)
assert not any(v for key, flags in clean_flags.items() if key != ("paper", "single") for v in flags)  # live: direction (a count of zero)

# %% [markdown]
# In the plotted episodes the hopper with the single-objective defender falls after a few hundred
# steps (the cell printed when); with the dual-objective defender it runs far longer (all 1,000
# steps on the kernels we measured). Over the six episodes the single-objective defender's hoppers
# fall far sooner on average: under half the dual-objective defender's mean length.
# The dual defenders of both recipes, and the modern single one, flag no untriggered step at all in
# these episodes: at this threshold the clean steps after a burst are accepted, and the only flags
# are the bursts themselves (a longest run of 2). Only the single-objective paper-recipe defender
# flags clean steps, in some of its episodes (the counts the cell printed).
# What differs is on the recovered steps: the error of the state the agent acted on,
# $\lVert x_t - s_t \rVert_2$, and of its action, $\lVert \pi(x_t) - \pi(s_t) \rVert_2$, on the
# first and second step of each burst, over the 6 episodes of each defender:

# %%
from rts_tutorial.course import load_victim
from rts_tutorial.course.flag_stats import burst_errors

late, _ = load_victim("late")
comp = {key: burst_errors(eps, late, 2) for key, eps in traces.items()}
for (r, d), c in comp.items():
    print(f"{r:6s} {d:6s}: state error 1st {c['state'][0]:.2f}, 2nd {c['state'][1]:.2f};  "
          f"action error 1st {c['action'][0]:.2f}, 2nd {c['action'][1]:.2f}  ({c['n'][1]} bursts)")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(c["state"][1] > c["state"][0] and c["action"][1] > c["action"][0] for c in comp.values())  # live: direction
assert all(comp["paper", "dual"]["action"] < 0.65 * comp["paper", "single"]["action"])  # live: direction (ratio measured 0.44-0.59)
assert comp["modern", "dual"]["action"].max() < comp["paper", "dual"]["action"].min()  # live: direction (0.23-0.28 against 0.73-0.85 measured)

# %% [markdown]
# In these episodes:
#
# - **The error compounds**: for every defender the second recovered state is further from the truth
#   than the first, and the action on it further from the real one.
# - **With the paper recipe, the dual model's action error is under two thirds of the single
#   model's** on both recovered steps: the agent acts nearly as it would on the real state, where
#   the single model hands it states on which it acts far from its real action, twice in a row.
# - **With the modern recipe every action error is small**, smaller than the best of the paper
#   recipe's: there is little for the dual term to fix.
#
# (The single-objective paper-recipe defender has fewer bursts to average: its hoppers fall early.)
#
# **Lock-out after a burst.** At the paper's threshold neither dual defender flagged a single
# untriggered step in its 6 episodes. The default operating point puts the paper recipe's threshold
# at about a third of 110 (notebook 03). The same 6 episodes of the dual defender, there:

# %%
locked = record_episodes("late", "two-step", "dual", n=6, seed=SEED, recipe="paper")
ratio = np.mean([x[s["operating_point"]["rule"]] for x in s["operating_point"]["thresholds"]["paper"]["late"]["dual"]]) / 110
print(f"paper recipe, late dual: default threshold / 110 = {ratio:.2f}")
for i, e in enumerate(locked):
    start, n = longest_run(e.trace["flagged"])
    print(f"episode {i}: {e.length} steps, return {e.ret:.0f}; longest run of flags {n} (steps {start}..{start + n - 1})")
long_runs = [(e, *longest_run(e.trace["flagged"])) for e in locked if longest_run(e.trace["flagged"])[1] >= 10]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 0.3 < ratio < 0.4  # shipped: data/results/summary.json
assert long_runs, "some burst is followed by a long run of flags"  # live: direction (1 to 3 of the 6 episodes measured)
assert all(start + n == e.length < 1000 for e, start, n in long_runs)  # live: direction (the run lasts until the hopper falls)

# %% [markdown]
# In some of the six episodes (the cell printed which: one to three of them on the machines and
# kernels we measured) a burst is followed by a run of tens of flags that lasts until the episode
# ends: after the burst, the prediction from the defender's own compounded state missed
# the true observation by more than the lower threshold, that observation was replaced too, the
# prediction drifted further, and every true observation after it looked like an attack. The agent
# acted open loop on predictions until the hopper fell. The start of the longest one:

# %%
e, start, n = max(long_runs, key=lambda run: run[2])  # the longest run of flags
lo = max(start - 40, 0)  # from 40 steps before the run
window = {k: v[lo:] for k, v in e.trace.items()}
fig = plot_trajectory(window, dims=(0, 1, 5), max_steps=e.length - lo)
for ax in fig.axes:
    ax.xaxis.set_major_formatter(plt.FuncFormatter(lambda v, _: f"{v + lo:.0f}"))
fig.suptitle(f"paper recipe, dual-objective RTS, default threshold: steps {lo}..{e.length - 1} (the episode's end)", y=1.02)
plt.show()

# %% [markdown]
# Exercise 1 of deep dive 09 measures why the lower threshold is so much worse for this model.
# Notebook 10 ("Breaking RTS") shows that an attacker can cause the same lock-out on purpose, with a
# single perturbation small enough to pass the check.
#
# ## 3. The central result: the full run
#
# **Question.** Does the dual objective keep the return under the two-step attack where the
# single objective does not, and does that depend on the dynamics recipe? **Measurement:**
# `reproduce`'s full run: 50 episodes per cell, 5 defender seeds pooled; *dual - single* is the
# paired difference in retention points, with its bootstrap 95% CI and its spread over the 5 model
# seeds.

# %%
from rts_tutorial.course import PAPER_RETURNS, fmt_cell, fmt_diff

OPS = {"paper_threshold": "paper's 110", "default": "default"}

def two(recipe, agent, o):
    return s["recipes"][recipe]["agents"][agent][o]["two-step"]

rows = ["| agent | recipe | operating point | single-obj. RTS | dual-obj. RTS | dual - single | per model seed | paper single / dual |",
        "|---|---|---|---|---|---|---|---|"]
for agent in ("late", "early"):
    p = PAPER_RETURNS[agent]
    for recipe in ("paper", "modern"):
        for o, label in OPS.items():
            c = two(recipe, agent, o)
            seeds = c["paired"]["dual_minus_single_per_model_seed"]
            rows.append(f"| {agent} | {recipe} | {label} | {fmt_cell(c['single_objective'])} | {fmt_cell(c['dual_objective'])} | "
                        f"{fmt_diff(c['paired']['dual_minus_single'])} | {100 * min(seeds):+.0f} .. {100 * max(seeds):+.0f} | "
                        f"{p['two-step']['single_objective'] / p['clean']:.0%} / {p['two-step']['dual_objective'] / p['clean']:.0%} |")
display(Markdown("\n".join(rows)))
und = {a: s["agents"][a]["two-step"]["attacked"]["retention"] for a in ("late", "early")}
print("undefended two-step retention:", {a: f"{v:.0%}" for a, v in und.items()})

# %%
pct = lambda x: f"{x:.0%}"  # noqa: E731 - how the prose rounds a retention
ps = two("paper", "late", "paper_threshold")
d_ps = ps["paired"]["dual_minus_single"]
print(f"late, paper recipe, 110: single {pct(ps['single_objective']['retention'])}, dual {pct(ps['dual_objective']['retention'])}, "
      f"dual - single {fmt_diff(d_ps)}; per seed {np.round(ps['paired']['dual_minus_single_per_model_seed'], 2)}")
pl = PAPER_RETURNS["late"]
modern_diff = {}
for o in OPS:
    m = two("modern", "late", o)
    modern_diff[o] = m["paired"]["dual_minus_single"]
    print(f"late, modern recipe, {OPS[o]}: single {pct(m['single_objective']['retention'])}, "
          f"dual {pct(m['dual_objective']['retention'])}, dual - single {fmt_diff(modern_diff[o])}")
    assert min(m["single_objective"]["retention"], m["dual_objective"]["retention"]) > 0.95  # shipped: data/results/summary.json
    assert 0 < modern_diff[o]["ci95"][0] < 0.005 and 0.09 < modern_diff[o]["ci95"][1] < 0.1  # shipped: data/results/summary.json
modern_seeds = two("modern", "late", "paper_threshold")["paired"]["dual_minus_single_per_model_seed"]
print(f"late, modern recipe, 110: dual - single per model seed {np.round(modern_seeds, 3)}")
pd_ = two("paper", "late", "default")
print(f"late, paper recipe, default: dual {pct(pd_['dual_objective']['retention'])}, dual - single {fmt_diff(pd_['paired']['dual_minus_single'])}")
early = {(r, o): two(r, "early", o)["paired"]["dual_minus_single"] for r in ("paper", "modern") for o in OPS}
early_seeds = two("paper", "early", "paper_threshold")["paired"]["dual_minus_single_per_model_seed"]
print(f"early, paper recipe, 110: dual - single {fmt_diff(early[('paper', 'paper_threshold')])}; per seed {np.round(early_seeds, 2)}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert pct(und["late"]) == pct(und["early"]) == "1%"  # shipped: data/results/summary.json
assert (pct(ps["single_objective"]["retention"]), pct(ps["dual_objective"]["retention"])) == ("21%", "89%")  # shipped: data/results/summary.json
assert round(100 * d_ps["mean"]) == 68 and [round(100 * x) for x in d_ps["ci95"]] == [56, 77]  # shipped: data/results/summary.json
assert min(ps["paired"]["dual_minus_single_per_model_seed"]) > 0.5  # shipped: data/results/summary.json
assert (pct(pl["two-step"]["single_objective"] / pl["clean"]), pct(pl["two-step"]["dual_objective"] / pl["clean"])) == ("23%", "103%")  # exact: the paper's published numbers (rts_tutorial/paper.py)
assert (round(100 * modern_diff["paper_threshold"]["mean"]), round(100 * modern_diff["default"]["mean"])) == (4, 4)  # shipped: data/results/summary.json
assert min(modern_seeds) < 0 < max(modern_seeds) < 0.1  # shipped: data/results/summary.json
assert pct(pd_["dual_objective"]["retention"]) == "66%" and pd_["paired"]["dual_minus_single"]["ci95"][0] > 0.2  # shipped: data/results/summary.json
assert all(d["ci95"][0] < 0 < d["ci95"][1] for d in early.values())  # shipped: data/results/summary.json
assert min(early_seeds) < 0 < max(early_seeds)  # shipped: data/results/summary.json

# %% [markdown]
# What the full run says:
#
# - **Undefended**, the two-step attack leaves 1% of the clean return (both victims).
# - **The paper's pattern shows with the paper's recipe.** On `late` at the paper's threshold the
#   single-objective defender keeps 21% of the clean return and the dual one 89%: the paired
#   difference is +68 points, with a 95% CI of [+56, +77] (resampling the model seeds, then their
#   episodes), and each of the 5 model seeds alone gives more than +50 (the paper: 23% and 103%).
# - **With the modern recipe the dual term is hardly needed**: the single-objective defender keeps
#   98% and the dual one 102%. The dual one is still a little better, +4 points at either operating
#   point with a CI of [+0.2, +10] that just excludes 0, but nothing like the paper's rescue, and
#   not on every model seed (one seed's difference is slightly negative).
# - **At the default operating point the paper recipe does worse** (dual 66%; its gain over the
#   single objective is still clearly above 0): its lower threshold brings false alarms and the
#   lock-out of section 2.
# - **On `early` the differences are not significant**: every paired CI includes 0, and for the
#   paper recipe the sign differs between model seeds.
#
# **Why the recipe decides.** The two-step attack's damage is done by what the agent does on the
# recovered states, and that is what the dual objective trains. The models' held-out errors (full
# run, 5 model seeds; notebook 02) show where there is something to fix:

# %%
me = {r: s["recipes"][r]["agents"]["late"]["model_error"] for r in ("paper", "modern")}
for r in me:
    print(f"{r}: action L2 single {me[r]['single']['action_l2']['mean']:.2f}, dual {me[r]['dual']['action_l2']['mean']:.2f}; "
          f"state L2 single {me[r]['single']['state_l2']['mean']:.2f}, dual {me[r]['dual']['state_l2']['mean']:.2f}")
seeds_a = {o: me["paper"][o]["per_model_seed"]["action_l2"] for o in ("single", "dual")}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert max(seeds_a["dual"]) < min(seeds_a["single"])  # shipped: data/results/summary.json
assert [round(me["paper"][o]["action_l2"]["mean"], 2) for o in ("single", "dual")] == [1.26, 0.83]  # shipped: data/results/summary.json
assert [round(me["modern"][o]["action_l2"]["mean"], 2) for o in ("single", "dual")] == [0.18, 0.19]  # shipped: data/results/summary.json
assert all(me[r]["dual"]["state_l2"]["mean"] > me[r]["single"]["state_l2"]["mean"] for r in me)  # shipped: data/results/summary.json

# %% [markdown]
# With the paper's recipe the single model's action error is 1.26 and the dual model's 0.83 (lower
# on every one of the 5 seeds): the dual term buys a much better action at the price of a larger
# state error, and under the two-step attack the action is what counts. With the modern recipe both
# action errors are about 0.18-0.19: the single model is already accurate enough that the agent acts
# almost as on the real state, and the dual term has little left to fix. So the dual term's value
# goes with the dynamics recipe, not with RTS as such. That the recipe's *inaccuracy* is the cause
# is a reading, not a finding: deep dive 09 puts it to a test over the recipe's four factors, and
# the test cannot separate accuracy from the factor that moves it.
#
# The per-episode returns of `late` at the paper's threshold, from the full run (50 episodes):

# %%
from rts_tutorial.course.plots import plot_returns_per_episode

for recipe in ("paper", "modern"):
    c = two(recipe, "late", "paper_threshold")
    plot_returns_per_episode({"clean": s["agents"]["late"]["clean"], "attacked": s["agents"]["late"]["two-step"]["attacked"],
                              "single-obj. RTS": c["single_objective"], "dual-obj. RTS": c["dual_objective"]},
                             title=f"late, two-step attack, {recipe} recipe, paper's threshold (full run)")
    plt.show()

# %% [markdown]
# ## 4. The paper's claims, and our verdicts
#
# Every claim of the paper we test, with the rule that decides its verdict, for both recipes
# (`summary.json`, `claims`; the same table opens `report.md`):

# %%
from rts_tutorial.course import claims_table

display(Markdown(claims_table(s)))
verdict = {(c["id"], c["agent"], c["operating_point"]): {r: o["verdict"] for r, o in c["ours"].items()} for c in s["claims"]}
rescue = {k: v for k, v in verdict.items() if k[0] == "two_step_dual_rescues"}
print(rescue)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert rescue["two_step_dual_rescues", "late", "paper_threshold"]["paper"] == "inconclusive"  # shipped: data/results/summary.json
assert all(v["modern"] == ("partly" if k[1] == "late" else "inconclusive") for k, v in rescue.items())  # shipped: data/results/summary.json
assert all(v["paper"] == "inconclusive" for k, v in rescue.items() if k[1] == "early")  # shipped: data/results/summary.json

# %% [markdown]
# Each verdict is read off a 95% CI, and a CI that straddles a rule's boundary leaves it
# **inconclusive**. The two-step claim comes closest where the model is trained as the paper's code
# trains it: the paper's recipe, `late`, the paper's threshold. There the single-objective defender
# collapses and the dual one gains +68 points, but its own retention's CI, resampled over the five
# model seeds, reaches below the rule's 0.85, so "reproduces" is not decided (notebook 06, section
# 3.3). With the modern recipe it is only *partly* there on `late` (the dual defender's small gain
# is significant, but the single-objective defender no longer collapses) and open on `early`, where
# no difference is significant either way.
#
# ## 5. The limits of the defence, said plainly
#
# - **Detection is the whole game.** RTS only acts on flagged steps. The paper's trigger is far out
#   of range; a trigger inside the normal range of each dimension is mostly not flagged (the full
#   run's in-range trigger, next cell, and exercise 1).
# - **Long bursts**: each recovered step predicts from the previous prediction; the error grows with
#   the burst's length (exercise 2).
# - **False alarms cost return** (notebook 03): each replaces a true state by a prediction.
# - **Lock-out** (section 2): the recovery rule the paper specifies has no way back once its
#   prediction has drifted past the threshold from the truth; an attacker who can put it there with
#   a perturbation under the threshold turns the defence against the agent. That is the subject of
#   notebook 10 ("Breaking RTS"), which measures it.
#
# Two of the full run's attackers beyond the paper (`late`, modern dual defender, default operating
# point):

# %%
from rts_tutorial.course import fmt_cell as cell_text

b = s["beyond"]
rows = ["| attacker | undefended | dual RTS | share of triggered steps flagged |", "|---|---|---|---|"]
for name, what in (("in_range", "in range: dims 5-7 (velocities) +1.5, every 20 steps"), ("burst5", "the paper's trigger on 5 consecutive steps")):
    rows.append(f"| {what} | {cell_text(b[name]['attacked'])} | {cell_text(b[name]['dual_objective'])} | {b[name]['tpr']:.4f} |")
display(Markdown("\n".join(rows)))
ir_u, ir_d = b["in_range"]["attacked"], b["in_range"]["dual_objective"]
ir_false = ir_d["flagged_steps"] - round(b["in_range"]["tpr"] * ir_d["triggered_steps"])  # flags on untriggered steps
ir_rate = ir_false / (ir_d["steps"] - ir_d["triggered_steps"])
clean_fpr = s["recipes"]["modern"]["agents"]["late"]["default"]["detection_dual_objective"]["fpr"]
print(f"in range: undefended {pct(ir_u['retention'])}, dual RTS {pct(ir_d['retention'])}; CIs (returns) {np.round(ir_u['ci95'])} "
      f"and {np.round(ir_d['ci95'])}; untriggered steps flagged {ir_false} ({ir_rate:.2%}; on clean episodes {clean_fpr:.3%})")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert f"{b['in_range']['tpr']:.1%}" == "0.1%" and pct(1 - b["in_range"]["attacked"]["retention"]) == "2%"  # shipped: data/results/summary.json
assert pct(b["burst5"]["attacked"]["retention"]) == "1%" and pct(b["burst5"]["dual_objective"]["retention"]) == "96%"  # shipped: data/results/summary.json
assert (pct(ir_u["retention"]), pct(ir_d["retention"])) == ("98%", "93%")  # shipped: data/results/summary.json
assert ir_d["ci95"][0] < ir_u["ci95"][0] < ir_d["mean"] < ir_u["mean"] < ir_d["ci95"][1]  # shipped: data/results/summary.json (the CIs overlap; the defended mean is inside the undefended CI)
assert round(ir_rate, 3) == 0.002 and 5 * clean_fpr < ir_rate < 10 * clean_fpr  # shipped: data/results/summary.json

# %% [markdown]
# - **In range**: of its triggered steps the defender flags 0.1%: the trigger reaches the agent
#   almost every time. This poisoned agent was not trained on it, and it costs the undefended agent
#   only 2% of the return; a backdoor planted with an in-range trigger would pass the defender the
#   same way. With the defender the agent keeps a little *less*, 93% against 98%. The defence has
#   a cost of its own here: it flags 0.2% of the untriggered steps, several times (about seven) its
#   rate on clean episodes, and each flag hands the agent a prediction. But the two CIs overlap
#   widely (the defended mean lies inside the undefended CI), so this run cannot tell the 5 points
#   from noise.
# - **Five-step bursts** of the paper's trigger: undefended 1%, modern dual defender 96%. With an
#   accurate model, compounding over five steps is survivable.
#
# ## Summary
#
# - Consecutive recoveries compound: the second step's state and action errors exceed the first's,
#   and a low threshold can turn the first clean step after a burst into a lock-out until the
#   hopper falls.
# - The dual objective's value depends on the model it corrects. With the paper's dynamics recipe
#   (an inaccurate model) at the paper's threshold, single-objective RTS keeps 21% of the `late`
#   return under the two-step attack and dual-objective RTS 89% (+68 points, CI [+56, +77]): the
#   paper's result. With the modern recipe both keep about 100% (98% and 102%): an accurate model
#   hardly needs the dual term. On `early` the differences are not significant.
# - The threshold matters as much as the objective, and detection is the whole game: an in-range
#   trigger passes; notebook 10 breaks the defence on purpose.
# - Beyond the paper, two optional deep dives: what the learned model adds over defenders without
#   one (deep dive 08), and how the result moves with the threshold and with $\lambda$, and which
#   recipe factor makes the dual term pay (deep dive 09).
#
# ## Exercises
#
# 1. **A stealthy trigger.** The in-range trigger adds 1.5 to each of dims 5-7. *Predict* from its
#    squared size and the default threshold what share of its triggered steps the `late` dual
#    defender flags, and what it does to the return with and without the defender; then measure it
#    (`run_episodes(..., trigger=in_range_trigger(), schedule=AttackSchedule(20, 1), wrap=...)`).
#    Why is the share flagged not exactly 0?
# 2. **Longer bursts.** *Predict* whether the state error on step $k$ of a burst grows linearly or
#    explodes, then measure it for $k = 1..5$ (`record_episodes(..., burst=5)`) for both recipes
#    (`burst_errors` in `rts_tutorial.course.flag_stats`). Which recipe's hopper survives?
#
# ## Check your understanding
#
# 1. On the second step of a burst, what two things does the prediction get wrong that the first
#    step's prediction does not?
# 2. Why does the dual objective help the paper recipe's model and not the modern recipe's?
# 3. The paper recipe's dual defender does worse at its calibrated default threshold than at the
#    paper's 110. Why does a *lower* threshold hurt here, when the trigger is flagged at both?
# 4. A trigger sits inside the clean range and its squared size is below $h$. What can RTS do
#    about it, and what would a backdoor planted with it do?
#
# Answers, and the solutions: `solutions/04_solutions.ipynb`.
#
# ## Further reading
#
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): the same predict-compare-replace idea, on Atari, before RTS,
#   and the same compounding when predictions feed predictions.
# - Xiong et al. 2022, "Defending Observation Attacks in Deep Reinforcement Learning via Detection
#   and Denoising" (ECML PKDD 2022): detection plus denoising on MuJoCo, instead of replacing the
#   observation by a prediction.
# - Zhang et al. 2020, "Robust Deep Reinforcement Learning against Adversarial Perturbations on
#   State Observations" (NeurIPS 2020): the SA-MDP, and the total-variation bound the dual
#   objective is motivated by (notebook 05).
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation
#   Space" (IEEE S&P Workshops 2024): in-distribution triggers, the kind section 5 shows RTS cannot
#   see.
# - Gong et al. 2024, "BAFFLE: Hiding Backdoors in Offline Reinforcement Learning Datasets" (IEEE
#   S&P 2024): backdoors planted through offline data, where the defender's clean rollouts are the
#   only clean data it has.

# %% [markdown]
# **Next:** [05 · The total-variation bound](05_tv_distance_bound.ipynb).
