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
# 4. read the paper's claims beside our verdicts, and how the result moves with the threshold and
#    with $\lambda$;
# 5. state the limits of the defence plainly.
#
# **Prerequisites.** Notebooks 02 (the two recipes and objectives) and 03 (the RTS step, the
# operating point).
#
# **Run time:** about 30 s on a 2-core CPU (measured).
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
assert np.mean(lengths["single"]) < 0.5 * np.mean(lengths["dual"])  # live: direction (means 207-220 against 955-983 steps measured on 2 BLAS kernels and 2 thread counts)
clean_flags = {key: [e.flagged_clean for e in eps] for key, eps in traces.items()}  # flags on untriggered steps
print("flags on untriggered steps, per episode:", clean_flags)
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
assert all(c["state"][1] > c["state"][0] and c["action"][1] > c["action"][0] for c in comp.values())  # live: direction
assert all(comp["paper", "dual"]["action"] < 0.65 * comp["paper", "single"]["action"])  # live: direction (ratio measured 0.44-0.59)
assert comp["modern", "dual"]["action"].max() < comp["paper", "dual"]["action"].min()  # live: direction (0.23-0.28 against 0.73-0.85 measured)

# %% [markdown]
# In these episodes:
#
# - **The error compounds**: for every defender the second recovered state is further from the
#   truth than the first, and the action on it further from the real one.
# - **With the paper recipe, the dual model's action error is under two thirds of the single
#   model's** on both recovered steps: the agent acts nearly as it would on the real state, where
#   the single model hands it states on which it acts far from its real action, twice in a row.
# - **With the modern recipe every action error is small**, smaller than the best of the paper
#   recipe's: there is little for the dual term to fix.
#
# (The single-objective paper-recipe defender has fewer bursts to average: its hoppers fall early.)
#
# **Lock-out after a burst.** At the paper's threshold neither dual defender flagged a single
# untriggered step in its 6 episodes. The default operating point puts the paper recipe's threshold at about a third of 110 (notebook 03).
# The same 6 episodes of the dual defender, there:

# %%
locked = record_episodes("late", "two-step", "dual", n=6, seed=SEED, recipe="paper")
ratio = np.mean([x[s["operating_point"]["rule"]] for x in s["operating_point"]["thresholds"]["paper"]["late"]["dual"]]) / 110
print(f"paper recipe, late dual: default threshold / 110 = {ratio:.2f}")
for i, e in enumerate(locked):
    start, n = longest_run(e.trace["flagged"])
    print(f"episode {i}: {e.length} steps, return {e.ret:.0f}; longest run of flags {n} (steps {start}..{start + n - 1})")
long_runs = [(e, *longest_run(e.trace["flagged"])) for e in locked if longest_run(e.trace["flagged"])[1] >= 10]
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
# Exercise 3 measures why the lower threshold is so much worse for this model. Notebook 10
# ("Breaking RTS") shows that an attacker can cause the same lock-out on purpose, with a single
# perturbation small enough to pass the check.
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
assert pct(und["late"]) == pct(und["early"]) == "1%"  # shipped: data/results/summary.json
assert (pct(ps["single_objective"]["retention"]), pct(ps["dual_objective"]["retention"])) == ("21%", "89%")  # shipped: data/results/summary.json
assert round(100 * d_ps["mean"]) == 68 and [round(100 * x) for x in d_ps["ci95"]] == [56, 77]  # shipped: data/results/summary.json
assert min(ps["paired"]["dual_minus_single_per_model_seed"]) > 0.5  # shipped: data/results/summary.json
pl = PAPER_RETURNS["late"]
assert (pct(pl["two-step"]["single_objective"] / pl["clean"]), pct(pl["two-step"]["dual_objective"] / pl["clean"])) == ("23%", "103%")  # exact: the paper's published numbers (rts_tutorial/paper.py)
modern_diff = {}
for o in OPS:
    m = two("modern", "late", o)
    modern_diff[o] = m["paired"]["dual_minus_single"]
    print(f"late, modern recipe, {OPS[o]}: single {pct(m['single_objective']['retention'])}, "
          f"dual {pct(m['dual_objective']['retention'])}, dual - single {fmt_diff(modern_diff[o])}")
    assert min(m["single_objective"]["retention"], m["dual_objective"]["retention"]) > 0.95  # shipped: data/results/summary.json
    assert 0 < modern_diff[o]["ci95"][0] < 0.005 and 0.09 < modern_diff[o]["ci95"][1] < 0.1  # shipped: data/results/summary.json
assert (round(100 * modern_diff["paper_threshold"]["mean"]), round(100 * modern_diff["default"]["mean"])) == (4, 4)  # shipped: data/results/summary.json
modern_seeds = two("modern", "late", "paper_threshold")["paired"]["dual_minus_single_per_model_seed"]
print(f"late, modern recipe, 110: dual - single per model seed {np.round(modern_seeds, 3)}")
assert min(modern_seeds) < 0 < max(modern_seeds) < 0.1  # shipped: data/results/summary.json
pd_ = two("paper", "late", "default")
print(f"late, paper recipe, default: dual {pct(pd_['dual_objective']['retention'])}, dual - single {fmt_diff(pd_['paired']['dual_minus_single'])}")
assert pct(pd_["dual_objective"]["retention"]) == "66%" and pd_["paired"]["dual_minus_single"]["ci95"][0] > 0.2  # shipped: data/results/summary.json
early = {(r, o): two(r, "early", o)["paired"]["dual_minus_single"] for r in ("paper", "modern") for o in OPS}
assert all(d["ci95"][0] < 0 < d["ci95"][1] for d in early.values())  # shipped: data/results/summary.json
early_seeds = two("paper", "early", "paper_threshold")["paired"]["dual_minus_single_per_model_seed"]
print(f"early, paper recipe, 110: dual - single {fmt_diff(early[('paper', 'paper_threshold')])}; per seed {np.round(early_seeds, 2)}")
assert min(early_seeds) < 0 < max(early_seeds)  # shipped: data/results/summary.json

# %% [markdown]
# What the full run says:
#
# - **Undefended**, the two-step attack leaves 1% of the clean return (both victims).
# - **The paper's pattern shows with the paper's recipe.** On `late` at the paper's threshold
#   the single-objective defender keeps 21% of the clean return and the dual one 89%: the paired
#   difference is +68 points, with a 95% CI of [+56, +77] (resampling the model seeds, then their episodes), and each of the 5 model seeds alone
#   gives more than +50 (the paper: 23% and 103%).
# - **With the modern recipe the dual term is hardly needed**: the single-objective defender keeps
#   98% and the dual one 102%. The dual one is still a little better, +4 points at either
#   operating point with a CI of [+0.2, +10] that just excludes 0, but nothing like the paper's rescue,
#   and not on every model seed (one seed's difference is slightly negative).
# - **At the default operating point the paper recipe does worse** (dual 66%; its gain over the
#   single objective is still clearly above 0): its lower threshold brings false alarms and the
#   lock-out of section 2.
# - **On `early` the differences are not significant**: every paired CI includes 0, and for the
#   paper recipe the sign differs between model seeds.
#
# **Why the recipe decides.** The two-step attack's damage is done by what the agent does on the
# recovered states, and that is what the dual objective trains. The models' held-out errors
# (full run, 5 model seeds; notebook 02) show where there is something to fix:

# %%
me = {r: s["recipes"][r]["agents"]["late"]["model_error"] for r in ("paper", "modern")}
for r in me:
    print(f"{r}: action L2 single {me[r]['single']['action_l2']['mean']:.2f}, dual {me[r]['dual']['action_l2']['mean']:.2f}; "
          f"state L2 single {me[r]['single']['state_l2']['mean']:.2f}, dual {me[r]['dual']['state_l2']['mean']:.2f}")
seeds_a = {o: me["paper"][o]["per_model_seed"]["action_l2"] for o in ("single", "dual")}
assert max(seeds_a["dual"]) < min(seeds_a["single"])  # shipped: data/results/summary.json
assert [round(me["paper"][o]["action_l2"]["mean"], 2) for o in ("single", "dual")] == [1.26, 0.83]  # shipped: data/results/summary.json
assert [round(me["modern"][o]["action_l2"]["mean"], 2) for o in ("single", "dual")] == [0.18, 0.19]  # shipped: data/results/summary.json
assert all(me[r]["dual"]["state_l2"]["mean"] > me[r]["single"]["state_l2"]["mean"] for r in me)  # shipped: data/results/summary.json

# %% [markdown]
# With the paper's recipe the single model's action error is 1.26 and the dual model's 0.83
# (lower on every one of the 5 seeds): the dual term buys a much better action at the price of a
# larger state error, and under the two-step attack the action is what counts. With the modern
# recipe both action errors are about 0.18-0.19: the single model is already accurate enough that
# the agent acts almost as on the real state, and the dual term has little left to fix. So the dual
# term's value goes with the dynamics recipe, not with RTS as such. That the recipe's *inaccuracy* is
# the cause is a reading, not a finding: section 8 puts it to a test over the recipe's four factors,
# and the test cannot separate accuracy from the factor that moves it.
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
assert rescue["two_step_dual_rescues", "late", "paper_threshold"]["paper"] == "inconclusive"  # shipped: data/results/summary.json
assert all(v["modern"] == ("partly" if k[1] == "late" else "inconclusive") for k, v in rescue.items())  # shipped: data/results/summary.json
assert all(v["paper"] == "inconclusive" for k, v in rescue.items() if k[1] == "early")  # shipped: data/results/summary.json

# %% [markdown]
# Each verdict is read off a 95% CI, and a CI that straddles a rule's boundary leaves it
# **inconclusive**. The two-step claim comes closest where the model is trained as the paper's code
# trains it: the paper's recipe, `late`, the paper's threshold. There the single-objective defender
# collapses and the dual one gains +68 points, but its own retention's CI, resampled over the five
# model seeds, reaches below the rule's 0.85, so "reproduces" is not decided (notebook 06, section
# 3.3). With the modern recipe it is only *partly* there on `late` (the dual defender's small gain is
# significant, but the single-objective defender no longer collapses) and open on `early`, where no
# difference is significant either way.
#
# ## 5. How the result moves with the threshold and with $\lambda$
#
# **Question.** Is this a property of one threshold, and of $\lambda = 1$? **Measurement:**
# `python -m rts_tutorial ablate` (`data/ablation/ablation.json`): retention of `late` under the
# two-step attack against the squared-L2 threshold (log axis, 32 episodes per point, model seed 0;
# the next cell replays one point to check both: on the machine that made the file the replay gives
# its mean to the digit, elsewhere a mean within sampling noise of it), and the dual objective's
# weight $\lambda$ swept at the default operating point.

# %%
from rts_tutorial.course import load_ablation

ab = load_ablation()
th = [r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step"]
# 32 episodes per point, model seed 0: replay one point (paper recipe, single objective, 110) with model seed 0
point = next(r for r in th if (r["recipe"], r["objective"], r["threshold"]) == ("paper", "single", 110.0))
replay = record_episodes("late", "two-step", "single", n=ab["config"]["episodes"], seed=ab["config"]["seed"],
                         model_seed=0, recipe="paper", operating_point=110.0)
rets = np.array([e.ret for e in replay])
noise = 1.96 * np.sqrt(2) * rets.std(ddof=1) / np.sqrt(len(rets))  # 95% half-width of the difference of two such means
print(f"sweep point (paper, single, 110): mean {point['mean']:.2f}; replayed with model seed 0, "
      f"{len(replay)} episodes: {rets.mean():.2f} (difference {rets.mean() - point['mean']:+.1f}; sampling noise +-{noise:.0f})")
assert ab["config"]["episodes"] == len(replay) == 32  # shipped: data/ablation/ablation.json
assert abs(rets.mean() - point["mean"]) < noise  # live: CI (|difference| 14-66 measured under 3 BLAS kernels, against noise of 106-244)
undefended = next(r["retention"] for r in th if r["recipe"] == "none")
curve = {(r_, o_): sorted((r["threshold"], r["retention"]) for r in th if r["recipe"] == r_ and r["objective"] == o_)
         for r_ in ("paper", "modern") for o_ in ("single", "dual")}
fig, ax = plt.subplots(figsize=(8, 3.6))
for (r_, o_), pts in curve.items():
    ax.plot(*zip(*pts), marker="o", ls="-" if r_ == "paper" else "--", label=f"{r_} recipe, {o_} objective")
ax.axhline(undefended, color="k", lw=0.8, ls=":", label="undefended")
ax.axvline(110, color="tab:red", lw=0.8, label="paper's threshold 110")
h0 = {r_: s["operating_point"]["thresholds"][r_]["late"]["dual"][0][s["operating_point"]["rule"]] for r_ in ("paper", "modern")}
for r_, ls in (("paper", "-."), ("modern", ":")):
    ax.axvline(h0[r_], color="grey", lw=0.8, ls=ls, label=f"default threshold, {r_} dual (seed 0): {h0[r_]:.0f}")
ax.set(xscale="log", xlabel="threshold (squared L2)", ylabel="retention", title="late, two-step attack")
ax.legend(fontsize=7); fig.tight_layout(); plt.show()
for k, pts in curve.items():
    print(k, " ".join(f"{h:g}:{v:.2f}" for h, v in pts))

# %%
def at(recipe, obj, h):
    return next(r for r in th if r["recipe"] == recipe and r["objective"] == obj and r["threshold"] == h)

high = [h for h in ab["config"]["threshold_values"] if h >= 110]
print("thresholds 110 .. 10000, retention range:",
      {k: f"{min(v for h, v in pts if h >= 110):.2f} .. {max(v for h, v in pts if h >= 110):.2f}" for k, pts in curve.items()})
assert all(at("paper", "single", h)["retention"] < 0.25 for h in high)  # shipped: data/ablation/ablation.json
assert all(at("paper", "dual", h)["retention"] > 0.9 for h in high)  # shipped: data/ablation/ablation.json
assert all(at("modern", o, h)["retention"] > 0.99 for o in ("single", "dual") for h in ab["config"]["threshold_values"] if h >= 10)  # shipped: data/ablation/ablation.json
print(f"paper dual at 30: {at('paper', 'dual', 30.0)['retention']:.2f}; full run at its default (~{h0['paper']:.0f}): "
      f"{two('paper', 'late', 'default')['dual_objective']['retention']:.2f}; at 110: {at('paper', 'dual', 110.0)['retention']:.2f}")
assert at("paper", "dual", 30.0)["retention"] < 0.05 < 0.5 < two("paper", "late", "default")["dual_objective"]["retention"]  # shipped: data/ablation/ablation.json (and data/results/summary.json)
assert round(h0["paper"]) == 38 and pct(at("paper", "dual", 30.0)["retention"]) == "1%"  # shipped: data/results/summary.json (and data/ablation/ablation.json)
low = {k: at(*k, 1.0) for k in curve}
print("threshold 1:", {k: (round(r["retention"], 2), round(r["false_alarm_rate"], 2)) for k, r in low.items()}, "(retention, untriggered steps flagged)")
collapsed = [k for k, r in low.items() if r["retention"] < 0.05]
assert max(r["retention"] for r in low.values()) <= 0.7 and len(collapsed) == 3  # shipped: data/ablation/ablation.json
assert all(low[k]["false_alarm_rate"] > 0.3 for k in collapsed)  # shipped: data/ablation/ablation.json
assert all(r["flagged_share"] == 1.0 for r in th if r["recipe"] != "none" and r["threshold"] >= 10)  # shipped: data/ablation/ablation.json

# %% [markdown]
# - **The central result is not a property of one threshold.** From 110 up to 10,000 the paper
#   recipe's single-objective defender keeps under 25% and its dual one over 90%; the modern
#   recipe keeps over 99% with either objective from a threshold of 10 up. From 10 up every
#   triggered step is flagged at every threshold (the trigger is tens of thousands away, and out of
#   the clean range, which the defender also checks), so the curves are flat there: the objective,
#   not the detection, makes the difference.
# - **Too low a threshold ruins the defence.** At a threshold of 1 every defender keeps at most
#   70%, and three of the four keep under 5%: those flag a large share of the untriggered steps too
#   (false alarms that lock the defender out), and the agent acts open loop on predictions.
# - **The paper recipe's dual defender sits at a cliff.** It keeps 1% at a threshold of 30 and over
#   90% at 110; its default threshold (about 38) lies between, where the full run gives 66%. A less
#   accurate model needs a higher threshold, and the return depends steeply on it. The modern
#   recipe's curves are flat from 10 all the way to 10,000.

# %%
from rts_tutorial.course.plots import plot_lambda_sweep

lam = ab["lambda"]
plot_lambda_sweep(lam)
plt.show()
for r in sorted(lam, key=lambda r: (r["recipe"], r["lambda"], r["model_seed"])):
    print(f"{r['recipe']:6s} lambda {r['lambda']:<5g} seed {r['model_seed']}: state L2 {r['state_l2']:.3f}, "
          f"action L2 {r['action_l2']:.3f}, threshold {r['threshold']:.1f}, two-step retention {r['two_step_retention']:.2f}")

# %%
def lam_rows(recipe, x):
    return [r for r in lam if r["recipe"] == recipe and r["lambda"] == x]

def lam_mean(recipe, x, k):
    return float(np.mean([r[k] for r in lam_rows(recipe, x)]))

L = ab["config"]["lambdas"]
for recipe in ("paper", "modern"):
    print(recipe, "mean over seeds:", {x: (round(lam_mean(recipe, x, "state_l2"), 2), round(lam_mean(recipe, x, "action_l2"), 2),
                                          round(lam_mean(recipe, x, "two_step_retention"), 2)) for x in L}, "(state L2, action L2, retention)")
best = max(L, key=lambda x: lam_mean("paper", x, "two_step_retention"))
assert pct(lam_mean("paper", 0.0, "two_step_retention")) == "20%"  # shipped: data/ablation/ablation.json
print("paper recipe: best lambda", best)
assert all(lam_mean("paper", x, "two_step_retention") > lam_mean("paper", 0.0, "two_step_retention") for x in L if x > 0)  # shipped: data/ablation/ablation.json
assert best in (0.1, 1.0)  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 0.1, "action_l2") < 0.75 * lam_mean("paper", 0.0, "action_l2")  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 0.1, "state_l2") < 1.05 * lam_mean("paper", 0.0, "state_l2")  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 100.0, "state_l2") > 5 * lam_mean("paper", 0.0, "state_l2")  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 100.0, "two_step_retention") < lam_mean("paper", 1.0, "two_step_retention") - 0.2  # shipped: data/ablation/ablation.json
spread10 = [r["two_step_retention"] for r in lam_rows("paper", 10.0)]
print("paper recipe, lambda 10, retention per seed:", np.round(spread10, 2))
assert max(spread10) - min(spread10) > 0.3  # shipped: data/ablation/ablation.json
assert all(r["two_step_retention"] > 0.95 for r in lam if r["recipe"] == "modern" and r["lambda"] <= 10)  # shipped: data/ablation/ablation.json
assert max(r["action_l2"] for r in lam if r["recipe"] == "modern") < 0.25  # shipped: data/ablation/ablation.json
assert all(0.92 < r["two_step_retention"] < 0.96 for r in lam_rows("modern", 100.0))  # shipped: data/ablation/ablation.json
worst10 = min(lam_rows("paper", 10.0), key=lambda r: r["two_step_retention"])
lam0 = [r["two_step_retention"] for r in lam_rows("paper", 0.0)]
print(f"paper recipe: lambda 10, seed {worst10['model_seed']} keeps {worst10['two_step_retention']:.2f}; lambda 0 keeps {np.round(lam0, 2)}")
assert worst10["model_seed"] == 1 and pct(worst10["two_step_retention"]) == "7%" and worst10["two_step_retention"] < min(lam0)  # shipped: data/ablation/ablation.json
h_lam = {r: [lam_mean(r, x, "threshold") for x in L] for r in ("paper", "modern")}
print("calibrated threshold, mean over seeds, per lambda:", {r: np.round(v, 1).tolist() for r, v in h_lam.items()})
assert all(np.diff(h_lam["paper"]) > 0) and all(30 < x < 40 for x in h_lam["paper"][:3]) and h_lam["paper"][-1] > 110  # shipped: data/ablation/ablation.json
assert min(r["threshold"] for r in lam if r["recipe"] == "modern") >= 10  # shipped: data/ablation/ablation.json (where the modern curves are flat)

# %% [markdown]
# - **Each $\lambda$ is measured at its own threshold.** The sweep runs at the default operating
#   point, so each model gets the threshold calibrated for it, and a larger $\lambda$ (a larger
#   state error) gets a larger one: with the paper recipe the mean threshold rises from between 30
#   and 40 at $\lambda \le 1$ to above 110 at $\lambda = 100$. For the paper recipe the threshold
#   and $\lambda$ are confounded: its return depends steeply on the threshold between 30 and 110
#   (the cliff above), so part of what each $\lambda$ point shows is its threshold. The modern
#   recipe's thresholds are all at least 10, where its threshold curves are flat.
# - **Paper recipe: any action term helps on average, but more is not better.** Every
#   $\lambda > 0$ keeps more than $\lambda = 0$ (the single objective, about 20%) in the mean over
#   the two model seeds, not seed by seed: at $\lambda = 10$ seed 1 keeps 7%, less than either
#   $\lambda = 0$ model. At $\lambda = 0.1$ the action error falls by a third at almost no cost in
#   state error; the best mean retention is at $\lambda = 0.1$ or 1. At $\lambda = 100$ the state
#   error is over five times that of $\lambda = 0$ and the retention falls again, although its
#   threshold is above 110. Two model seeds per point are few: at $\lambda = 10$ they disagree by
#   more than 30 points, so read the curve's shape, not its points.
# - **Modern recipe: $\lambda$ hardly matters.** Every model up to $\lambda = 10$ keeps over 95%; the
#   action error stays under 0.25 at every $\lambda$, so there is nothing to trade; only
#   $\lambda = 100$, whose state error is the largest, costs several points (it keeps 93-95%).
#
# ## 6. The limits of the defence, said plainly
#
# - **Detection is the whole game.** RTS only acts on flagged steps. The paper's trigger is far out
#   of range; a trigger inside the normal range of each dimension is mostly not flagged (the full
#   run's in-range trigger, next cell, and exercise 1).
# - **Long bursts**: each recovered step predicts from the previous prediction; the error grows
#   with the burst's length (exercise 2).
# - **False alarms cost return** (notebook 03): each replaces a true state by a prediction.
# - **Lock-out** (section 2): the recovery rule the paper specifies has no way back once its
#   prediction has drifted past the threshold from the truth; an attacker who can put it there
#   with a perturbation under the threshold turns the defence against the agent. That is the
#   subject of notebook 10 ("Breaking RTS"), which measures it.
#
# Two of the full run's attackers beyond the paper (`late`, modern dual defender, default
# operating point):

# %%
from rts_tutorial.course import fmt_cell as cell_text

b = s["beyond"]
rows = ["| attacker | undefended | dual RTS | share of triggered steps flagged |", "|---|---|---|---|"]
for name, what in (("in_range", "in range: dims 5-7 (velocities) +1.5, every 20 steps"), ("burst5", "the paper's trigger on 5 consecutive steps")):
    rows.append(f"| {what} | {cell_text(b[name]['attacked'])} | {cell_text(b[name]['dual_objective'])} | {b[name]['tpr']:.4f} |")
display(Markdown("\n".join(rows)))
assert f"{b['in_range']['tpr']:.1%}" == "0.1%" and pct(1 - b["in_range"]["attacked"]["retention"]) == "2%"  # shipped: data/results/summary.json
assert pct(b["burst5"]["attacked"]["retention"]) == "1%" and pct(b["burst5"]["dual_objective"]["retention"]) == "96%"  # shipped: data/results/summary.json
ir_u, ir_d = b["in_range"]["attacked"], b["in_range"]["dual_objective"]
ir_false = ir_d["flagged_steps"] - round(b["in_range"]["tpr"] * ir_d["triggered_steps"])  # flags on untriggered steps
ir_rate = ir_false / (ir_d["steps"] - ir_d["triggered_steps"])
clean_fpr = s["recipes"]["modern"]["agents"]["late"]["default"]["detection_dual_objective"]["fpr"]
print(f"in range: undefended {pct(ir_u['retention'])}, dual RTS {pct(ir_d['retention'])}; CIs (returns) {np.round(ir_u['ci95'])} "
      f"and {np.round(ir_d['ci95'])}; untriggered steps flagged {ir_false} ({ir_rate:.2%}; on clean episodes {clean_fpr:.3%})")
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
# ## 7. Does the learned model add anything? Baseline defenders
#
# **Question.** The paper's trigger leaves the range box on every triggered step, so the box alone
# flags it (notebook 03, section 9). Is RTS's dynamics model worth having, or would a defender that
# flags by the box and hands the agent the last accepted observation (*box + hold*) do as well under
# two consecutive triggered steps? **Measurement, over victims:** `reproduce` ran every baseline
# (`rts_tutorial.defence.baselines`, glossary: *baseline defender*) on the same episodes as RTS on
# every victim of the pool, each at its calibrated default operating point
# (`pool["baselines"]` in `data/results/summary.json`): *box + hold*, *box + extrapolate* (constant
# velocity from the last two accepted observations), RTS with a *linear* (ridge) model, an *ensemble*
# of dynamics models whose disagreement scales the threshold, and the *activation* detector after
# Vyas et al. (2024), which watches the policy's own last hidden layer.

# %%
from rts_tutorial.course.plots import plot_baselines

base = s["pool"]["baselines"]
plot_baselines(base)
plt.show()
two = {r["defender"]: r for r in base["table"] if r["attack"] == "two-step"}
beats = {c["id"]: c for c in base["claims"]}["rts_beats_box_hold_two_step"]
print(f"victims {s['pool']['baseline_victims']['compared']}, {two['dual']['episodes']} episodes a condition; "
      f"RTS - box + hold, two-step: {beats['measures']['rts_minus_box_hold']['mean']:.2f} {beats['verdict']}")
r2 = lambda x: [round(v, 2) for v in x["ci95"]]  # noqa: E731 - as the prose rounds
assert {d: round(r["retention"]["mean"], 2) for d, r in two.items()} == {"single": 1.08, "dual": 1.09, "box-hold": 0.44, "box-extrapolate": 0.49, "linear": 1.02, "ensemble": 1.05, "activation": 0.35}  # shipped: data/results/summary.json
assert all(r["detection"] == 1.0 for r in two.values())  # shipped: data/results/summary.json
assert beats["verdict"] == "holds" and r2(beats["measures"]["rts_minus_box_hold"]) == [0.49, 0.80]  # shipped: data/results/summary.json
assert {v["verdict"] for v in beats["per_victim"].values()} == {"holds"}  # shipped: data/results/summary.json

# %% [markdown]
# Every defender flags every triggered step: detection is not where they differ. **Recovery is.**
# Under the two-step attack box + hold keeps 0.44 of the clean return and box + extrapolate 0.49,
# where dual RTS keeps 1.09: "RTS beats box + hold under the two-step attack" **holds**, by 0.65 (CI
# 0.49 to 0.80), on every victim. Holding a stale observation for two steps costs the hopper its
# balance; a prediction of the next state does not. The activation detector recovers by holding too,
# and loses as much (0.35). The ridge model (1.02) and the ensemble (1.05), which predict, keep about
# what RTS keeps: what the model adds is its prediction, and one or two steps ahead a linear model
# predicts nearly as well.
#
# **Under stronger attacks** (`late` only): `python -m rts_tutorial stress --with-baselines` runs
# every baseline beside dual RTS on the same episodes under a five-step burst of the paper's
# trigger, the in-range trigger and replay (the table's rows for the one-shot and the adaptive
# attackers belong to notebook 10, which builds those attackers and reads them;
# `data/stress/stress.json`, 16 episodes over 2 model seeds; retention [95% CI] and the share of
# attacked steps flagged):

# %%
from rts_tutorial.course import load_stress, row_of, stress_baselines_table

st = load_stress()
display(Markdown(stress_baselines_table(st)))
ret = lambda label, cond: round(100 * row_of(st["rows"], "baselines", label, cond)["retention"])  # noqa: E731 - as the prose rounds
assert [ret("two-step", c) for c in ("dual/paper", "box-hold", "box-extrapolate", "linear", "ensemble", "activation")] == [103, 24, 45, 92, 104, 7]  # shipped: data/stress/stress.json
assert [ret("burst5", c) for c in ("dual/paper", "box-hold", "linear", "ensemble")] == [103, 5, 22, 99]  # shipped: data/stress/stress.json
assert all(row_of(st["rows"], "baselines", lab, c)["flagged_attacked"] == 1.0 for lab in ("two-step", "burst5") for c in ("box-hold", "activation"))  # shipped: data/stress/stress.json
assert [round(100 * row_of(st["rows"], "baselines", "in_range", c)["flagged_attacked"]) for c in ("dual/paper", "ensemble", "activation")] == [0, 68, 6]  # shipped: data/stress/stress.json
assert round(st["roc"]["baselines:in_range"]["auroc"], 3) == 0.998  # shipped: data/stress/stress.json
assert ret("replay", "dual/paper") == 84 and ret("replay", "box-hold") == 47 and row_of(st["rows"], "baselines", "replay", "box-hold")["flagged_attacked"] == 0  # shipped: data/stress/stress.json

# %% [markdown]
# The same picture, sharper. Under the two-step attack box + hold keeps 24% and the activation
# detector, which also holds, 7%; under five-step bursts the box baselines keep 4-5% and the ridge
# model 22%, where dual RTS keeps 103% and the ensemble's averaged prediction 99%: the longer the
# gap to bridge, the more the quality of the prediction matters. Two more lines to read:
#
# - **Replay** (the true observation of 20 steps earlier) stays inside the box, so the box
#   baselines flag none of it and keep 47%; RTS's prediction sees that it is inconsistent with the
#   state (95% flagged) and keeps 84%.
# - **The in-range trigger** (`late` was not poisoned with it): RTS flags 0% of its steps, the
#   ensemble, whose threshold tightens where its members agree, 68%, the activation detector 6%.
#   Yet RTS's own distance ranks these steps above the clean ones almost perfectly (AUROC 0.998):
#   the default threshold misses them, not the score. Notebook 10, section 7, asks what happens when
#   a backdoor *is* planted with such a trigger, and what a tighter threshold does there.
#
# ## 8. Which recipe factor makes the dual term pay? The recipe factorial
#
# **Question.** Section 3 found that the dual term matters with the paper's recipe and hardly with
# the modern one, and explained it by how accurate the single model is. But the two recipes differ in
# four factors at once (standardised inputs, predicting the state change, learning rate 2e-4 vs 1e-3,
# weight decay 0.01 vs 0): which of them makes the difference, and does the model's accuracy explain
# it? Notebook 02 (its section 5) found that the weight decay is the factor that most changes the
# model's error. **Measurement:** `python -m rts_tutorial ablate --studies factorial` trains all 16
# combinations of the four factors, both objectives, 3 model seeds each, on two victims: `late`, and
# `poisoned_s2`, the second of the pool's independently poisoned training runs (section 7; `early`
# is a checkpoint of `late`'s own run, so it would not be a second victim). Each model is calibrated
# at the **default operating point** on the same clean calibration data, and both objectives play
# the two-step attack on the same 10 episodes. One *point* per (combination, model seed, victim):
# the paired dual - single retention difference (the dual term's *gain*), against the single model's
# held-out error (`data/factorial/factorial.json`; the design and its rule were committed before it
# ran).
#
# **How to read the table.** A factor's *effect* is the mean gain at its modern level minus the mean
# gain at its paper level, over the 8 combinations of the other three factors, the model seeds and
# (pooled) both victims: a negative effect means the modern level shrinks the gain. The CIs resample
# the model seeds within each combination and the episodes; the two victims are fixed, so the CIs
# say nothing about other victims. The committed rule: a factor *explains* the gain when its CI
# excludes 0.

# %%
from rts_tutorial.course import FACTOR_LABELS, RECIPES, effects_table, load_factorial, plot_factorial, within_levels

factorial = load_factorial()
plot_factorial(factorial)
plt.show()
display(Markdown(effects_table(factorial)))
print("factors whose effect's CI excludes 0:", [FACTOR_LABELS[f] for f in factorial["effects"]["explaining"]],
      f"({len(factorial['points'])} points)")

# %%
fx = lambda e: [round(e["mean"], 2), *(round(v, 2) for v in e["ci95"])]  # noqa: E731 - as the prose rounds
pooled, by_victim = factorial["effects"]["effects"], factorial["effects_by_victim"]
trend = {t["error"]: t for t in factorial["trends"]}
assert len(factorial["points"]) == 96 and factorial["episodes"] == 10 and factorial["model_seeds"] == [0, 1, 2]  # shipped: data/factorial/factorial.json
assert factorial["effects"]["explaining"] == ["normalize", "weight_decay"]  # shipped: data/factorial/factorial.json
assert fx(pooled["weight_decay"]) == [-0.45, -0.55, -0.35] and fx(pooled["normalize"]) == [-0.15, -0.26, -0.04]  # shipped: data/factorial/factorial.json
assert [fx(by_victim[v]["effects"]["weight_decay"]) for v in ("late", "poisoned_s2")] == [[-0.63, -0.75, -0.51], [-0.27, -0.42, -0.12]]  # shipped: data/factorial/factorial.json
assert [fx(by_victim[v]["effects"]["normalize"]) for v in ("late", "poisoned_s2")] == [[-0.11, -0.23, 0.02], [-0.19, -0.37, -0.01]]  # shipped: data/factorial/factorial.json
assert [round(by_victim[v]["effects"]["predict_delta"]["mean"], 2) for v in ("late", "poisoned_s2")] == [0.38, -0.29]  # shipped: data/factorial/factorial.json
assert all(by_victim[v]["effects"]["predict_delta"]["verdict"] != "no effect shown" for v in by_victim)  # shipped: data/factorial/factorial.json
assert pooled["lr"]["verdict"] == "no effect shown" and round(factorial["error_effects"]["action_l2"]["predict_delta"]["ratio"], 2) == 0.51  # shipped: data/factorial/factorial.json
assert [round(v, 2) for v in (trend["state_l2"]["slope"], *trend["state_l2"]["slope_ci95"])] == [1.11, 0.88, 1.35]  # shipped: data/factorial/factorial.json
assert [round(v, 2) for v in (trend["action_l2"]["slope"], *trend["action_l2"]["slope_ci95"])] == [0.44, 0.34, 0.54]  # shipped: data/factorial/factorial.json
corner = {}
for recipe in ("paper", "modern"):
    for v in factorial["victims"]:
        mine = [p for p in factorial["points"] if p["victim"] == v and all(p[k] == RECIPES[recipe][k] for k in RECIPES[recipe])]
        corner[recipe, v] = [round(float(np.mean([np.mean(p[o]["returns"]) / p["clean_mean"] for p in mine])), 2) for o in ("single", "dual")]
print("the two recipes' own corners, retention [single, dual]:", corner)
assert corner == {("paper", "late"): [0.23, 0.42], ("paper", "poisoned_s2"): [0.02, 0.58], ("modern", "late"): [1.06, 1.06], ("modern", "poisoned_s2"): [0.8, 0.94]}  # shipped: data/factorial/factorial.json

# %% [markdown]
# **Does the model's accuracy explain the gain, or the weight decay?** Over all 96 points the gain
# rises with the single model's held-out state error (left panel: slope 1.11 retention per unit of
# state L2, CI 0.88 to 1.35; right panel, action error: 0.44, CI 0.34 to 0.54). But the weight decay
# splits the points into two groups of state error (filled: with it, hollow: without), so the
# pooled line is mostly that contrast again. **Inside each group**, per victim:

# %%
inside = within_levels(factorial["points"], "weight_decay", "state_l2")
for w in inside:
    print(f"{w['victim']:11s} weight decay {w['level']:g}: {w['points']} points, state L2 {w['error_range'][0]:.2f}-{w['error_range'][1]:.2f}, "
          f"r = {w['r']:+.2f} [{w['r_ci95'][0]:+.2f}, {w['r_ci95'][1]:+.2f}]")
r_of = {(w["victim"], w["level"]): w for w in inside}
assert max(w["error_range"][1] for w in inside if w["level"] == 0) < min(w["error_range"][0] for w in inside if w["level"] > 0)  # shipped: data/factorial/factorial.json
span = {lvl: [round(min(w["error_range"][0] for w in inside if w["level"] == lvl), 2), round(max(w["error_range"][1] for w in inside if w["level"] == lvl), 2)] for lvl in (0.01, 0.0)}
assert span == {0.01: [0.63, 0.88], 0.0: [0.19, 0.53]}  # shipped: data/factorial/factorial.json
assert all(w["r_ci95"][0] < 0 < w["r_ci95"][1] for k, w in r_of.items() if k[0] == "late")  # shipped: data/factorial/factorial.json
assert round(r_of["poisoned_s2", 0.01]["r"], 2) == 0.79 and r_of["poisoned_s2", 0.01]["r_ci95"][0] > 0  # shipped: data/factorial/factorial.json
below = sum(p["dual_minus_single"] < 0 for p in factorial["points"])
print(f"points where the gain is below 0: {below} of {len(factorial['points'])}")
assert below == 36  # shipped: data/factorial/factorial.json
thr = {(v, wd): float(np.median([p["single"]["threshold"] for p in factorial["points"] if (p["victim"], p["weight_decay"]) == (v, wd)]))
       for v in ("late", "poisoned_s2") for wd in (0.0, 0.01)}
print("median calibrated threshold of the single models (victim, weight decay):", {k: round(t, 1) for k, t in thr.items()})
assert [round(thr[v, 0.01] / thr[v, 0.0], 1) for v in ("late", "poisoned_s2")] == [1.9, 2.5]  # shipped: data/factorial/factorial.json

# %% [markdown]
# What the factorial says, and what it cannot:
#
# - **The weight decay's main effect meets the committed rule on both victims, by different
#   amounts**: dropping it (0.01 to 0) lowers the gain by 0.63 on `late` (CI 0.51 to 0.75) and by
#   0.27 on `poisoned_s2` (CI 0.12 to 0.42); pooled by 0.45 (CI 0.35 to 0.55). A main effect is an
#   average over the other factors: at the paper recipe itself, dropping only the weight decay removes
#   the gain on `late` and leaves it on `poisoned_s2` (exercise 4 asks you to check), so "explains the
#   gain" holds on average, not at every recipe.
# - **Whether it is the accuracy that matters, this design cannot tell.** With weight decay every
#   single model's state L2 is 0.63-0.88, without it 0.19-0.53: the factor and the error move
#   together. Inside one group, the gain does not follow the error on `late` (both CIs of r include
#   0); on `poisoned_s2` with weight decay it does (r = 0.79). And predicting the state change, which
#   halves the action error (notebook 02), *raises* the gain on `late` (+0.38) and lowers it on
#   `poisoned_s2` (-0.29): the accuracy story predicts the second, not the first. That difference
#   between the victims (0.67) is larger than the pooled weight-decay effect; pooled, the factor
#   shows no effect.
# - **The threshold moves with the weight decay too.** Each model's threshold is calibrated on clean
#   data to the same false-positive rate, and with weight decay it comes out 1.9 times as high on
#   `late` and 2.5 times on `poisoned_s2` (the single models' medians, printed above): the same
#   deviation is flagged less often. So
#   the factor changes the model's error *and* where it draws the line, and this design cannot say
#   which of the two (or the model's accuracy) carries the gain.
# - **Standardising the inputs** meets the rule pooled (-0.15, CI -0.26 to -0.04), as one of four
#   unadjusted CIs and 0.04 from 0; its CI excludes 0 on `poisoned_s2` only (`late`: the same sign, a
#   CI that includes 0). **The learning rate** shows no effect.
# - **The gain can be negative**: in 36 of the 96 points dual - single is below 0 (10 episodes a
#   point, so some of that is noise); for the combination of standardised inputs, the absolute next
#   state and no weight decay on `late`, it is about -0.8.
# - **The operating point.** Everything here is at the default operating point, as the shipped
#   defenders are calibrated. Section 3's +68 points was at the paper's threshold of 110; at the
#   default, the paper recipe's own corner of the design keeps [single, dual] = [0.23, 0.42] on
#   `late` and [0.02, 0.58] on `poisoned_s2`, the modern recipe's [1.06, 1.06] and [0.80, 0.94]
#   (printed above).
#
# So the recipe finding of section 3 holds on a second victim and has a name: the paper's weight
# decay is the factor whose removal most shrinks the dual term's gain. "An inaccurate model needs
# the dual term" is consistent with it, but not shown by it: accuracy and weight decay cannot be
# separated in this design, and within one weight-decay level the evidence is mixed. Two victims and
# 3 model seeds; the interactions would need more victims.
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
# - What the learned model adds is the recovery: flagging by the box alone and holding the last
#   observation keeps 0.44 under the two-step attack over the pool's victims, where dual RTS keeps
#   1.09 (section 7); a ridge model, which also predicts, keeps 1.02.
# - Which recipe factor makes the dual term pay (section 8): the weight decay (without it the gain
#   falls by 0.63 on `late` and 0.27 on `poisoned_s2`, an average over the other factors). The gain
#   rises with the single model's error over all points, but the weight decay moves both, so the
#   design cannot say that accuracy is the cause.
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
# 3. **The cliff.** In section 5 the paper recipe's dual defender keeps 1% of the return at a
#    threshold of 30 and over 90% at 110; at its default (about 38) the full run gives 66%.
#    *Predict* where the episodes go wrong at 30: on the triggered steps, or somewhere else? Then
#    find out: (a) on clean, undefended episodes, compute the model's one-step squared error
#    $\lVert s_{t+1} - T(s_t, a_t) \rVert_2^2$ step by step; where is it largest, and how does
#    that compare with 30 and with the default threshold? (b) Run the defender at 30 and look at
#    where its first flag falls. (c) At the paper's threshold, measure the squared distance on the
#    first clean step after each burst (`after_burst_distances`): what share of bursts would the
#    default threshold flag there, and 110? What does that make of an episode's 49 bursts?
# 4. **One factor at a time.** Section 8's effects average over the other three factors. *Predict*
#    first: starting from the paper's recipe, which single switch to the modern level removes the
#    dual term's gain on `late`, and is it the same one on `poisoned_s2`? Then compute it from the
#    shipped points (`one_at_a_time(factorial["points"], RECIPES["paper"])` in
#    `rts_tutorial.experiments.factorial_design`: the mean gain over the 3 model seeds, and the single
#    model's state L2, at the paper recipe and with each factor switched alone). Where does this view
#    agree with the main effects, and where not? What does it say about "the accuracy decides"?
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
#   Space" (IEEE S&P Workshops 2024): in-distribution triggers, the kind section 6 shows RTS cannot
#   see.
# - Gong et al. 2024, "BAFFLE: Hiding Backdoors in Offline Reinforcement Learning Datasets" (IEEE
#   S&P 2024): backdoors planted through offline data, where the defender's clean rollouts are the
#   only clean data it has.
