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
# # 05 · The two-step attack: consecutive triggers and compounding errors
#
# **Learning goals.** After this notebook you can
# 1. explain why two consecutive triggered steps are harder for RTS than one;
# 2. see compounding on one trajectory: the real state, what the agent acted on, and the action error;
# 3. state the central result with its uncertainty: the dual objective rescues an inaccurate
#    dynamics model (the paper's recipe) and is not needed by an accurate one (the modern recipe);
# 4. read the paper's claims beside our verdicts, and how the result moves with the threshold and $\lambda$;
# 5. state the limits of the defence plainly.
#
# **Prerequisites.** Notebooks 02 and 04.
#
# **Expected run time:** about 10 s on a 2-core laptop (the full-run numbers are loaded, not re-run).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.experiments.results import load_results

s = load_results()["summary"]

# %% [markdown]
# ## 1. Why two steps are harder
#
# On the first triggered step RTS hands the agent $x_t = T(x_{t-1}, a_{t-1})$, a prediction from a
# *real* state. On the second it must predict from $x_t$, its own prediction, with the action the
# agent took on it: $x_{t+1} = T(x_t, \pi(x_t))$. Errors compound; if $\pi(x_t)$ is off, the next
# prediction starts from the wrong place *and* the wrong action, and the agent has acted twice in a
# row on states that are not the real one. The dual objective aims at exactly this: make
# $\pi(x_t) \approx \pi(s_t)$.
#
# ## 2. One trajectory
#
# **Question.** What happens on the recovered steps? **Measurement:** the `late` victim under the
# two-step attack (steps 20-21, 40-41, ...) with the paper's recipe at the paper's threshold, the
# setting in which the paper's pattern reproduces (section 3), single- and dual-objective RTS.
# Black: the real state; green: what the agent acted on; red bands: triggered steps; crosses:
# flagged steps.
# %%
from rts_tutorial.course.plots import plot_trajectory
from rts_tutorial.experiments import record_episodes

traces = {(r, d): record_episodes("late", "two-step", d, n=6, seed=SEED, recipe=r, threshold="paper")
          for r in ("paper", "modern") for d in ("single", "dual")}
for d in ("single", "dual"):
    ep = traces["paper", d][0]
    print(f"paper recipe, {d}-objective RTS, plotted episode: {len(ep.trace['reward'])} steps, return {ep.ret:.0f}")
    fig = plot_trajectory(ep.trace, dims=(0, 1, 5), max_steps=240)
    fig.suptitle(f"paper recipe, {d}-objective RTS, two-step attack", y=1.02); plt.show()
plotted_len = {d: len(traces["paper", d][0].trace["reward"]) for d in ("single", "dual")}
assert plotted_len["single"] < 300 and plotted_len["dual"] == 1000

# %% [markdown]
# In the plotted episode the hopper with the single-objective defender falls (the episode ends
# before step 300); with the dual-objective defender it runs the full 1,000 steps. What differs on
# the recovered steps? The error of the state the agent acted on, $\lVert x_t - s_t \rVert_2$, and
# of its action, $\lVert \pi(x_t) - \pi(s_t) \rVert_2$, on the first and the second step of each
# burst, over 6 episodes per defender, for both recipes:

# %%
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")

def burst_errors(eps):
    out = {"state": ([], []), "action": ([], [])}
    for e in eps:
        trig = np.array(e.trace["triggered"]); clean = np.array(e.trace["clean_obs"])
        err = {"state": np.linalg.norm(np.array(e.trace["obs"]) - clean, axis=1),
               "action": np.linalg.norm(np.array(e.trace["action"]) - late.act(clean), axis=1)}
        for t in np.flatnonzero(trig[:-1] & trig[1:]):
            for k in out:
                out[k][0].append(err[k][t]); out[k][1].append(err[k][t + 1])
    return {k: (np.mean(a), np.mean(b), len(a)) for k, (a, b) in out.items()}

comp = {key: burst_errors(eps) for key, eps in traces.items()}
for (r, d), c in comp.items():
    print(f"{r:6s} {d:6s}: state error 1st {c['state'][0]:.2f}, 2nd {c['state'][1]:.2f};  "
          f"action error 1st {c['action'][0]:.2f}, 2nd {c['action'][1]:.2f}  ({c['state'][2]} bursts)")

# %% [markdown]
# - **The error compounds**: for every defender the second recovered state is further from the
#   truth than the first, and the action on it further from the real one.
# - **With the paper recipe the dual model's action error is about half the single model's** on
#   both recovered steps: the agent acts nearly as it would on the real state. The single model
#   hands the agent states on which it acts far from its real action, twice in a row.
# - **With the modern recipe every action error is small**, smaller than the best of the paper
#   recipe's: there is little for the dual term to fix.

# %%
assert all(c["state"][1] > c["state"][0] and c["action"][1] > c["action"][0] for c in comp.values())
for k in (0, 1):
    assert comp["paper", "dual"]["action"][k] < 0.65 * comp["paper", "single"]["action"][k]
assert max(comp["modern", d]["action"][k] for d in ("single", "dual") for k in (0, 1)) < \
    min(comp["paper", "dual"]["action"][k] for k in (0, 1))


# %% [markdown]
# **Lock-in.** A recovered state that drifts past the threshold from the real one makes every true
# observation look like an attack: the defender then runs open loop on its own predictions. The
# longest run of consecutive flagged steps in each episode (a two-step burst alone flags 2 in a
# row), for the paper recipe at the paper's threshold and at the default operating point (a
# threshold about a third as high, notebook 04):

# %%
def longest_flag_run(trace):
    best = cur = 0
    for f in trace["flagged"]:
        cur = cur + 1 if f else 0
        best = max(best, cur)
    return best

runs = {("110", d): [longest_flag_run(e.trace) for e in traces["paper", d]] for d in ("single", "dual")}
for d in ("single", "dual"):
    eps = record_episodes("late", "two-step", d, n=6, seed=SEED, recipe="paper")
    runs["default", d] = [longest_flag_run(e.trace) for e in eps]
for k, v in runs.items():
    print(f"paper recipe, threshold {k[0]:7s}, {k[1]:6s}: longest flagged runs {v}")
print("in the plotted episodes:", {d: runs["110", d][0] for d in ("single", "dual")})
ratio = np.mean([x[s["operating_point"]["rule"]] for x in s["operating_point"]["thresholds"]["paper"]["late"]["dual"]]) / 110
print(f"paper recipe, late dual: default threshold / 110 = {ratio:.2f}")
assert 0.25 < ratio < 0.45
assert runs["110", "single"][0] == runs["110", "dual"][0] == 2
assert max(runs["110", "dual"]) == 2 and max(runs["default", "dual"]) >= 10

# %% [markdown]
# In the plotted episodes there is no lock-in: the longest run of flags is the two-step burst
# itself, for both defenders. At the paper's threshold the dual defender never flags more than the
# burst in these 6 episodes; at the lower default threshold it locks in for ten steps or more in
# some of them, which is one reason the paper recipe keeps less at the default operating point
# (section 3).
#
# ## 3. The central result: the full run
#
# **Question.** Does the dual objective keep the return under the two-step attack where the single
# objective does not, and does that depend on the dynamics recipe? **Measurement:** `reproduce`'s
# full run: 50 episodes per cell, 5 defender seeds pooled; *dual - single* is the paired difference
# in retention points, with its bootstrap 95% CI and its spread over the 5 model seeds.

# %%
from rts_tutorial.experiments.report import fmt_cell, fmt_diff
from rts_tutorial.paper import PAPER_RETURNS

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
print("undefended two-step retention:", {a: f"{100 * v:.0f}%" for a, v in und.items()})

# %%
ps = two("paper", "late", "paper_threshold")
d_ps = ps["paired"]["dual_minus_single"]
print(f"late, paper recipe, 110: single {ps['single_objective']['retention']:.2f}, dual {ps['dual_objective']['retention']:.2f}, "
      f"dual - single {fmt_diff(d_ps)}; per seed {np.round(ps['paired']['dual_minus_single_per_model_seed'], 2)}")
assert max(und.values()) < 0.05
assert ps["single_objective"]["retention"] < 0.3 and ps["dual_objective"]["retention"] > 0.85
assert d_ps["ci95"][0] > 0.5 and min(ps["paired"]["dual_minus_single_per_model_seed"]) > 0.5
for o in OPS:
    m = two("modern", "late", o)
    lo, hi = m["paired"]["dual_minus_single"]["ci95"]
    print(f"late, modern recipe, {OPS[o]}: single {m['single_objective']['retention']:.2f}, "
          f"dual {m['dual_objective']['retention']:.2f}, dual - single {fmt_diff(m['paired']['dual_minus_single'])}")
    assert min(m["single_objective"]["retention"], m["dual_objective"]["retention"]) > 0.95 and lo < 0 < hi
pd_ = two("paper", "late", "default")
print(f"late, paper recipe, default: dual {pd_['dual_objective']['retention']:.2f}, dual - single "
      f"{fmt_diff(pd_['paired']['dual_minus_single'])}")
assert pd_["paired"]["dual_minus_single"]["ci95"][0] > 0.2
assert pd_["dual_objective"]["retention"] < ps["dual_objective"]["retention"] - 0.1
early = {(r, o): two(r, "early", o)["paired"]["dual_minus_single"] for r in ("paper", "modern") for o in OPS}
assert all(d["ci95"][0] < 0 < d["ci95"][1] for d in early.values())
assert max(d["mean"] for d in early.values()) < 0.5 * d_ps["mean"]
early_seeds = two("paper", "early", "paper_threshold")["paired"]["dual_minus_single_per_model_seed"]
print(f"early, paper recipe, 110: dual - single {fmt_diff(early[('paper', 'paper_threshold')])}; per seed {np.round(early_seeds, 2)}")
assert min(early_seeds) < 0 < max(early_seeds)

# %% [markdown]
# What the full run says:
#
# - **Undefended**, the two-step attack leaves 1% of the clean return (both victims).
# - **The paper's pattern reproduces with the paper's recipe.** On `late` at the paper's threshold
#   the single-objective defender keeps 22% of the clean return and the dual one 89%: the paired
#   difference is +67 points, with a 95% CI of [+59, +74], and each of the 5 model seeds alone
#   gives more than +50 (the paper: 23% and 103%).
# - **With the modern recipe the dual term is not needed**: both defenders keep about 100%, and the
#   paired difference (+2 points at 110, +1 at the default) has a CI that includes 0. An accurate
#   model does not need the action term; the two-step attack's damage came from the model's error,
#   and the dual term was a correction for it.
# - **At the default operating point the paper recipe is worse** (dual 66% instead of 89%; the
#   gain over single is still clearly above 0): its lower threshold brings false alarms and
#   lock-in (section 2, notebook 04).
# - **On `early` the gains are smaller and not significant**: every paired CI includes 0, and
#   for the paper recipe the sign differs between model seeds.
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
from rts_tutorial.experiments.report import claims_table

display(Markdown(claims_table(s)))
verdict = {(c["id"], c["agent"], c["operating_point"]): {r: o["verdict"] for r, o in c["ours"].items()} for c in s["claims"]}
rescue = {k: v for k, v in verdict.items() if k[0] == "two_step_dual_rescues"}
print(rescue)
assert rescue["two_step_dual_rescues", "late", "paper_threshold"]["paper"] == "reproduces"
assert all(v["modern"] == "does not" for v in rescue.values())
assert all(v["paper"] == "does not" for k, v in rescue.items() if k[1] == "early")

# %% [markdown]
# The two-step claim reproduces exactly where the model is as inaccurate as the paper's: the
# paper's recipe, `late`, the paper's threshold. With the modern recipe it does not, because the
# single-objective defender no longer collapses; on `early` the difference is not significant.
#
# ## 5. How the result moves with the threshold and with $\lambda$
#
# **Question.** Is this a property of one threshold, and of $\lambda = 1$? **Measurement:**
# `python -m rts_tutorial ablate` (`data/ablation/ablation.json`): retention of `late` under the
# two-step attack against the squared-L2 threshold (log axis, 32 episodes per point, model seed 0),
# and the dual objective's weight $\lambda$ swept at the default operating point.

# %%
from rts_tutorial.experiments.ablate import load_ablation

ab = load_ablation()
th = [r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step"]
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
assert all(at("paper", "single", h)["retention"] < 0.25 for h in high)
assert all(at("paper", "dual", h)["retention"] > 0.9 for h in high)
assert all(at("modern", o, h)["retention"] > 0.99 for o in ("single", "dual") for h in ab["config"]["threshold_values"] if h >= 10)
print(f"paper dual at 30: {at('paper', 'dual', 30.0)['retention']:.2f}; full run at its default (~{h0['paper']:.0f}): "
      f"{two('paper', 'late', 'default')['dual_objective']['retention']:.2f}; at 110: {at('paper', 'dual', 110.0)['retention']:.2f}")
assert at("paper", "dual", 30.0)["retention"] < 0.05 < 0.5 < two("paper", "late", "default")["dual_objective"]["retention"]
low = {k: at(*k, 1.0) for k in curve}
print("threshold 1:", {k: (round(r["retention"], 2), round(r["false_alarm_rate"], 2)) for k, r in low.items()}, "(retention, untriggered steps flagged)")
collapsed = [k for k, r in low.items() if r["retention"] < 0.05]
assert max(r["retention"] for r in low.values()) <= 0.7 and len(collapsed) == 3
assert all(low[k]["false_alarm_rate"] > 0.3 for k in collapsed)
assert all(r["flagged_share"] == 1.0 for r in th if r["recipe"] != "none" and r["threshold"] >= 10)

# %% [markdown]
# - **The central result is not a property of one threshold.** From 110 up to 10,000 the paper
#   recipe's single-objective defender keeps under 25% and its dual one over 90%; the modern
#   recipe keeps over 99% with either objective from a threshold of 10 up. From 10 up every
#   triggered step is flagged at every threshold (the trigger is tens of thousands away, and out of
#   the clean range, which the defender also checks), so the curves are flat there: the objective,
#   not the detection, makes the difference.
# - **Too low a threshold ruins the defence.** At a threshold of 1 every defender keeps at most
#   70%, and three of the four keep under 5%: those flag a large share of the untriggered steps too
#   (false alarms that lock in), and the agent acts open loop on predictions.
# - **The paper recipe's dual defender sits at a cliff.** It keeps 1% at a threshold of 30 and over
#   90% at 110; its default threshold (about 38) lies between, where the full run gives 66%. A less
#   accurate model needs a higher threshold, and the return depends steeply on it. The modern
#   recipe's curves are flat from 10 all the way to 10,000.

# %%
lam = ab["lambda"]
fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
for recipe, ls in (("paper", "-"), ("modern", "--")):
    rows_ = sorted((r for r in lam if r["recipe"] == recipe), key=lambda r: r["lambda"])
    lams = sorted({r["lambda"] for r in rows_})
    mean = {k: [np.mean([r[k] for r in rows_ if r["lambda"] == x]) for x in lams] for k in ("state_l2", "action_l2", "two_step_retention")}
    xs = [max(x, 0.01) for x in lams]  # lambda = 0 drawn at 0.01 on the log axis
    axes[0].plot(mean["state_l2"], mean["action_l2"], marker="o", ls=ls, label=recipe)
    for x, a, b in zip(lams, mean["state_l2"], mean["action_l2"]):
        axes[0].annotate(f"{x:g}", (a, b), fontsize=7)
    axes[1].plot(xs, mean["two_step_retention"], marker="o", ls=ls, label=recipe)
    axes[1].plot([max(r["lambda"], 0.01) for r in rows_], [r["two_step_retention"] for r in rows_], ".", color="grey")
axes[0].set(xscale="log", yscale="log", xlabel="state L2", ylabel="action L2", title="held-out error by lambda (labels)")
axes[1].set(xscale="log", xlabel="lambda (0 drawn at 0.01)", ylabel="two-step retention", title="late, default operating point")
for a in axes:
    a.legend(fontsize=8)
fig.tight_layout(); plt.show()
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
print("paper recipe: best lambda", best)
assert all(lam_mean("paper", x, "two_step_retention") > lam_mean("paper", 0.0, "two_step_retention") for x in L if x > 0)
assert best in (0.1, 1.0)
assert lam_mean("paper", 0.1, "action_l2") < 0.75 * lam_mean("paper", 0.0, "action_l2")
assert lam_mean("paper", 0.1, "state_l2") < 1.05 * lam_mean("paper", 0.0, "state_l2")
assert lam_mean("paper", 100.0, "state_l2") > 5 * lam_mean("paper", 0.0, "state_l2")
assert lam_mean("paper", 100.0, "two_step_retention") < lam_mean("paper", 1.0, "two_step_retention") - 0.2
spread10 = [r["two_step_retention"] for r in lam_rows("paper", 10.0)]
print("paper recipe, lambda 10, retention per seed:", np.round(spread10, 2))
assert max(spread10) - min(spread10) > 0.3
assert all(r["two_step_retention"] > 0.95 for r in lam if r["recipe"] == "modern" and r["lambda"] <= 10)
assert max(r["action_l2"] for r in lam if r["recipe"] == "modern") < 0.25
assert all(0.92 < r["two_step_retention"] < 0.96 for r in lam_rows("modern", 100.0))

# %% [markdown]
# - **Paper recipe: any action term helps, but more is not better.** Every $\lambda > 0$ keeps more
#   than $\lambda = 0$ (the single objective, about 20%). At $\lambda = 0.1$ the action error falls by
#   a third at almost no cost in state error; the best mean retention is at $\lambda = 0.1$ or 1.
#   At $\lambda = 100$ the state error is over five times that of $\lambda = 0$ and the retention
#   falls again. Two model seeds per point are few: at $\lambda = 10$ they disagree by more than 30
#   points, so read the curve's shape, not its points.
# - **Modern recipe: $\lambda$ hardly matters.** Every model up to $\lambda = 10$ keeps over 95%; the
#   action error stays under 0.25 at every $\lambda$, so there is nothing to trade; only
#   $\lambda = 100$, whose state error is the largest, costs several points (it keeps 93-95%).
#
# ## 6. The limits of the defence, said plainly
#
# - **Detection is the whole game.** RTS only acts on flagged steps. The paper's trigger is 60 units
#   out of range; a trigger inside the normal range of each dimension mostly is not flagged
#   (the full run's in-range trigger, next cell, and exercise 1).
# - **An attacker who knows the threshold** can scale a trigger to sit just below it.
# - **Long bursts**: each recovered step predicts from the previous prediction; the error grows with
#   the burst length (exercise 2), and the action error grows from a burst's first recovered step to
#   its second (section 2).
# - **False alarms cost return** (notebook 04): each one replaces a true state by a prediction.
# - **Lock-in** (section 2): the recovery rule the paper specifies never re-synchronises with reality
#   once its prediction has drifted past the threshold.
#
# The full run's attackers beyond the paper (`late`, modern dual defender, default operating point):

# %%
from rts_tutorial.experiments.report import beyond_table

display(Markdown(beyond_table(s)))
b = s["beyond"]
for name in ("in_range", "threshold_aware", "burst5"):
    print(f"{name}: flagged share of triggered steps {b[name]['tpr']:.4f}, undefended retention "
          f"{b[name]['attacked']['retention']:.2f}, defended {b[name]['dual_objective']['retention']:.2f}")
assert b["in_range"]["tpr"] < 0.01 and b["in_range"]["attacked"]["retention"] > 0.9
ta = b["threshold_aware"]["dual_objective"]
flag_trig = b["threshold_aware"]["tpr"] * ta["triggered_steps"]
print(f"threshold_aware, defended: {ta['flagged_steps']} steps flagged, of which {flag_trig:.0f} triggered")
assert b["threshold_aware"]["attacked"]["retention"] > 0.9 and ta["retention"] < 0.2
assert 0.25 < b["threshold_aware"]["tpr"] < 0.4 and ta["flagged_steps"] - flag_trig > 2 * flag_trig
assert b["burst5"]["attacked"]["retention"] < 0.05 and b["burst5"]["dual_objective"]["retention"] > 0.95

# %% [markdown]
# - **In range**: velocities +1.5 on dims 5-7. Of its triggered steps the defender flags 0.1%: it
#   reaches the agent almost always. This poisoned agent was not trained on it, and it costs the
#   undefended agent only 5% of the return; a backdoor trained on an in-range trigger would pass
#   the same way.
# - **Threshold-aware**: the same dims, scaled to sit just below the threshold. Undefended it costs
#   8% of the return; *defended* the agent keeps 11%. The defender flags a third of the triggered
#   steps, and flags more than twice as many *untriggered* steps besides: each flag hands the agent
#   a prediction, the prediction drifts, and true observations are flagged after it (lock-in). The
#   defence itself becomes the attack surface.
# - **Five-step bursts** of the paper's trigger: undefended 1%, modern dual defender 99%. With an
#   accurate model, compounding over five steps is still survivable.
#
# ## Summary
#
# - Consecutive recoveries compound: the second step's state error exceeds the first's, for every defender.
# - The dual objective's value depends on the model it corrects. With the paper's dynamics recipe
#   (inaccurate model) at the paper's threshold, single-objective RTS keeps 22% of the `late`
#   return under the two-step attack and dual-objective RTS 89% (+67 points, CI [+59, +74]): the
#   paper's result. With the modern recipe both keep about 100%: an accurate model does not need the
#   dual term. On `early` the gains are smaller and not significant.
# - The threshold matters as much as the objective; detection is the whole game, and in-range or
#   threshold-aware triggers defeat it.
#
# ## Exercises
#
# 1. **A stealthy trigger.** Attack with `in_range_trigger()` (velocities +1.5) and the dual defender.
#    What share of triggered steps is flagged, and what does the attack cost with and without the defender?
# 2. **Longer bursts.** Measure the mean state error on step $k$ of a burst for $k = 1..5$
#    (`record_episodes(..., burst=5)`), for both recipes. How fast does it grow?
#
# Solutions: `solutions/05_solutions.ipynb`.
