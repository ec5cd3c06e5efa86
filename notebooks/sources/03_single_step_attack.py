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
# # 03 · The single-step attack: RTS against one triggered step every 20
#
# **Learning goals.** After this notebook you can
# 1. write the RTS step (predict, compare, replace: the paper's Algorithm 1) as a Gymnasium wrapper,
#    and say what the package adds (a range check, a finiteness check) and why;
# 2. run the experiment's four conditions live, and read the full run's means, CIs and paired
#    differences beside the paper's;
# 3. compute and explain the detector's per-step true- and false-positive rates, how the operating
#    point is chosen on held-out clean data, and what false alarms cost;
# 4. read a rendered clip of one attacked episode, undefended and defended.
#
# **Prerequisites.** Notebooks 00-02 (the backdoor, the victims, the dynamics models).
#
# **Run time:** about 40 s on a 2-core CPU (measured).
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
display(Markdown(notation_table(["$s_t$", "$o_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$\\pi$", "$h$"])))

# %% [markdown]
# ## 1. The experiment
#
# The attacker overwrites dims 0..7 of the observation with 70 on steps 20, 40, 60, ... of every
# episode. Four conditions, on the same episode seeds (paired): **clean**, **attacked** (no
# defence), **single-objective RTS** and **dual-objective RTS** (the defenders of notebook 02). A
# defender flags an observation whose squared distance to its prediction exceeds a threshold $h$.
# Two **operating points** (choices of $h$):
#
# - **default**: the threshold with a per-step false-positive rate of $10^{-4}$ on separate clean
#   calibration transitions, a rule fixed before any evaluation episode;
# - **paper**: the paper's fixed threshold, 110.

# %% [markdown]
# **Why `fpr=0.0001`.** About 0.1 expected first false alarms per 1,000-step clean episode. Each
# alarm hands the agent a prediction that seeds the next (so an inaccurate model's alarms can come
# in runs), while the trigger, tens of thousands of squared units away, is flagged at any of these
# thresholds. (Reasoning: `DefenderConfig`'s docstring; the next cell checks the full run used these
# two.)

# %%
op = s["operating_point"]
print(op["rule"], op["paper"])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert (op["rule"], op["paper"]) == ("fpr=0.0001", 110.0)  # shipped: data/results/summary.json

# %% [markdown]
# ## 2. The RTS step, and your own implementation
#
# The paper's Algorithm 1 in our notation (the paper writes the L2 norm against a threshold $H$; its
# code, like this package, compares the squared L2 distance with 110, i.e. the mean squared error
# over the 11 dimensions with 10):
#
# ```
# x_0 = o_0                                  # the first observation is trusted
# for t = 1, 2, ... until the episode ends:
#     a_{t-1} = pi(x_{t-1})                  # the agent acts on x
#     o_t     = env.step(a_{t-1})            # the attacker may edit o_t
#     p_t     = T(x_{t-1}, a_{t-1})          # 1. predict
#     if ||o_t - p_t||^2 > h:                # 2. compare
#         x_t = p_t                          # 3. replace: the agent acts on the prediction
#     else:
#         x_t = o_t
# ```
#
# Where each line lives in the package:
#
# | Algorithm 1 | the package |
# |---|---|
# | `a = pi(x)` | the agent, outside the defender (`rts_tutorial.episodes.run_episode`) |
# | `o_t = env.step(a)`, edited by the attacker | `TriggerWrapper`, *under* the defender (`episodes.stack_wrappers`) |
# | 1. `p_t = T(x_{t-1}, a_{t-1})` | `defence.rts.predict_next(model.predict, x, a)` |
# | 2. `||o_t - p_t||^2 > h` | `defence.rts.rts_step`: `distance > threshold` |
# | 3. `x_t = p_t` if flagged, else `o_t` | `rts_step`: `np.where(flagged, prediction, seen)`; `x_t` seeds the next prediction |
#
# `rts_step` decides for a batch of episodes (next cell); `RTSDefender` wraps it around one
# environment.

# %%
import inspect

from rts_tutorial.course import rts_step

src = inspect.getsource(rts_step)
print(src[:src.index('    """')] + src[src.index('"""', src.index('"""') + 3) + 4:])  # the code, without its docstring

# %% [markdown]
# ### Exercise 1 (implement it yourself): the RTS step as a Gymnasium wrapper
#
# Fill in `step` below: predict $p_t = T(x_{t-1}, a_{t-1})$ with `self.model.predict(state,
# action)`, step the wrapped environment to get $o_t$, flag it when
# $\lVert o_t - p_t \rVert_2^2 > h$, hand the agent $x_t$ ($p_t$ if flagged, else $o_t$) and keep it
# for the next prediction; put the flag in `info["flagged"]`.
#
# The check cell compares your wrapper step by step with `RTSDefender` (range check off) on 60 fixed
# clean steps of `late`, with the paper's trigger on steps 10 and 25-26, and on step 40 a nudge
# whose *squared* distance exceeds $h$ while its plain distance does not. Until you fill in `step`,
# it says what to do.

# %%
import gymnasium as gym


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
        # 1. predict p_t from self.x and action;  2. o_t, reward, terminated, truncated, info = self.env.step(action)
        # 3. flagged = squared distance > self.threshold;  4. self.x = p_t if flagged else o_t
        # info["flagged"] = flagged; return self.x.copy(), reward, terminated, truncated, info
        raise NotImplementedError


# %%
from rts_tutorial.course.rts_exercise import try_check

passed = try_check(MyRTS)

# %% [markdown]
# ### What the package adds to Algorithm 1, and why
#
# Two checks the paper does not make, both in `rts_step`:
#
# - **Non-finite observations are always flagged.** Any comparison with NaN is false, so under
#   Algorithm 1 a NaN observation (a broken sensor, or an attacker) passes and becomes $x_t$; every
#   later prediction is NaN and every later test false: the defender is blind for the rest of the
#   episode.
# - **Observations outside the clean data's range are always flagged.** The box spans each
#   dimension's clean training range, widened on each side by `DefenderConfig().box_margin` = 0.5
#   times that span. Needing no prediction, it screens the first observation, which Algorithm 1
#   trusts (a flagged one is replaced by the clean data's mean initial state). At 110 the full run
#   flags none of the 49,196 clean steps of the modern `late` dual defenders (5 model seeds), by
#   either test.
#
# The next cell shows all three on the fixed inputs.

# %%
from rts_tutorial.course import DefenderConfig, load_defender, paper_trigger
from rts_tutorial.course.rts_exercise import EDITS, fixed_inputs

inp, bundle = fixed_inputs(), load_defender("late", "dual", 0)
h, x_prev = bundle.threshold, inp.clean[10]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert sorted(EDITS) == [10, 25, 26, 40] and len(inp.clean) == 61  # the check's inputs, as described above

# %%
p = bundle.model.predict(x_prev, inp.policy.act(x_prev))
broken = inp.clean[11].copy()
broken[3] = np.nan
naive = bool(np.sum((broken - p) ** 2) > h)  # Algorithm 1's test
_, flagged, dist = rts_step(broken[None], p[None], h, None, bundle.initial_state)
print(f"NaN observation: Algorithm 1 flags it: {naive}; rts_step flags it: {flagged[0]} (distance {dist[0]})")
print("the next prediction, had the NaN been accepted:", bundle.model.predict(broken, inp.policy.act(broken))[:3], "...")
first = paper_trigger().apply(inp.clean[0])
acted_box, flag_box, _ = rts_step(first[None], None, h, bundle.box, bundle.initial_state)
_, flag_nobox, _ = rts_step(first[None], None, h, None, bundle.initial_state)
print(f"triggered first observation: flagged without the box {flag_nobox[0]}, with the box {flag_box[0]} "
      "(the agent then gets the mean initial state)")
# a prediction as far off as the trigger itself: the distance test passes it, the box does not
_, flag_far_nobox, _ = rts_step(first[None], first[None], h, None, bundle.initial_state)
_, flag_far_box, _ = rts_step(first[None], first[None], h, bundle.box, bundle.initial_state)
print(f"triggered observation with a prediction equal to it: flagged without the box {flag_far_nobox[0]}, with the box {flag_far_box[0]}")
margin = DefenderConfig().box_margin
clean_110 = s["recipes"]["modern"]["agents"]["late"]["paper_threshold"]["detection_dual_objective"]
print(f"box margin {margin:g} of each dimension's span, on each side; full run, modern late dual defenders at 110: "
      f"{clean_110['fpr'] * clean_110['clean_steps']:.0f} of {clean_110['clean_steps']:,} clean steps flagged")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert not naive and flagged[0] and np.isinf(dist[0])
assert not flag_nobox[0] and flag_box[0] and np.array_equal(acted_box[0], bundle.initial_state)
assert not flag_far_nobox[0] and flag_far_box[0]
assert margin == 0.5  # exact: the configuration's value
assert clean_110["fpr"] == 0 and clean_110["clean_steps"] == 49_196  # shipped: data/results/summary.json

# %% [markdown]
# ## 3. A live run (a demonstration)
#
# **Question.** Does RTS bring the attacked agent's return back? **Measurement:** the four
# conditions for `late`, 12 episodes per cell, one defender seed: the modern recipe at the default
# operating point, the paper's recipe at the paper's threshold. Small samples: quote the full run's
# numbers (section 4).

# %%
from rts_tutorial.course import attack_table, table_beside_paper

EPISODES = 12
single = attack_table("single", agents=("late",), episodes=EPISODES, seed=SEED)
display(Markdown("**modern recipe, default operating point (live, 12 episodes)**\n\n" + table_beside_paper(single, "single")))
single_paper = attack_table("single", agents=("late",), episodes=EPISODES, seed=SEED, recipe="paper", operating_point="paper")
display(Markdown("**paper's recipe, paper's threshold (live, 12 episodes)**\n\n" + table_beside_paper(single_paper, "single")))

# %% [markdown]
# How far 12 episodes can sit from the full run's 50 shows in the undefended `late` retention:

# %%
live_und, full_und = single["late"]["attacked"]["retention"], s["agents"]["late"]["single"]["attacked"]["retention"]
print(f"undefended late retention: live (12 episodes) {live_und:.2f}, full run (50 episodes) {full_und:.2f}")

# %% [markdown]
# ## 4. The reported numbers: the full run
#
# **Question.** Which defenders keep the return, and does the dual objective matter?
# **Measurement:** `reproduce`'s full run: 50 episodes per cell (10 for each of 5 defender seeds,
# pooled). Retention is the mean return as a share of the clean mean; *dual - single* the paired
# difference in retention points, with its bootstrap 95% CI, and P(better) the share of the paired
# episodes on which the first does better (ties half; the [glossary](../docs/glossary.md)).

# %%
from rts_tutorial.course import PAPER_RETURNS, fmt_cell, fmt_diff

OPS = {"default": "default", "paper_threshold": "paper's 110"}
rows = ["| agent | recipe | operating point | undefended | single-obj. RTS | dual-obj. RTS | dual - single | paper: undefended / single / dual |",
        "|---|---|---|---|---|---|---|---|"]
for agent in ("late", "early"):
    und, p_ = s["agents"][agent]["single"]["attacked"], PAPER_RETURNS[agent]
    for recipe in ("modern", "paper"):
        for o, label in OPS.items():
            c = s["recipes"][recipe]["agents"][agent][o]["single"]
            rows.append(f"| {agent} | {recipe} | {label} | {fmt_cell(und)} | {fmt_cell(c['single_objective'])} | "
                        f"{fmt_cell(c['dual_objective'])} | {fmt_diff(c['paired']['dual_minus_single'])} | "
                        f"{p_['single']['attacked'] / p_['clean']:.0%} / {p_['single']['single_objective'] / p_['clean']:.0%} / "
                        f"{p_['single']['dual_objective'] / p_['clean']:.0%} |")
display(Markdown("\n".join(rows)))

# %% [markdown]
# What the full run says (each statement checked in the next cell):
#
# - **Undefended**, the attack costs `late` 44% and `early` 44% of the clean return.
# - **Modern recipe**: on `late` both objectives keep 102% at either operating point (noise around
#   100%); the paired CI of dual - single includes 0. On `early` the single-objective defender does
#   better than the dual one, not significantly, keeping 100% (default) and 101% (110), its paired
#   CI against clean including 0 at both.
# - **Paper recipe**, `late`, at 110: single-objective 64%, dual 101%; the difference, +37 points,
#   has a CI well above 0. Even *one* recovered step hurts: this single model has the largest action
#   error (notebook 02).
# - **Where we part from the paper.** Our single-objective defender (64%) is barely above no defence
#   (56%): its CI, [51%, 76%], contains the undefended mean. In the paper it lifts `late` from 33%
#   to 74%. Our undefended agent loses much less (notebook 06, section 5), and the single objective
#   adds little.
# - **The paper recipe does worse at the default than at 110** (dual 88% against 101%, `late`): its
#   lower default threshold raises false alarms that cost return (sections 5 and 6; exercise 2).

# %%
def ret(recipe, agent, o, obj):
    return s["recipes"][recipe]["agents"][agent][o]["single"][obj]["retention"]

def diff(recipe, agent, o):
    return s["recipes"][recipe]["agents"][agent][o]["single"]["paired"]["dual_minus_single"]

lost = {a: 1 - s["agents"][a]["single"]["attacked"]["retention"] for a in ("late", "early")}
print("undefended loss:", {a: f"{v:.0%}" for a, v in lost.items()})
for o in OPS:
    assert f"{ret('modern', 'late', o, 'single_objective'):.0%}" == f"{ret('modern', 'late', o, 'dual_objective'):.0%}" == "102%"  # shipped: data/results/summary.json
    assert diff("modern", "late", o)["ci95"][0] < 0 < diff("modern", "late", o)["ci95"][1]  # shipped: data/results/summary.json
    assert diff("modern", "early", o)["mean"] < 0 < diff("modern", "early", o)["ci95"][1]  # shipped: data/results/summary.json
d = diff("paper", "late", "paper_threshold")
print(f"paper recipe, late, 110: single {ret('paper', 'late', 'paper_threshold', 'single_objective'):.0%}, "
      f"dual {ret('paper', 'late', 'paper_threshold', 'dual_objective'):.0%}, dual - single {fmt_diff(d)}")
# paper recipe, late, 110: the single objective barely beats no defence; in the paper it gained 40 points
clean_late = s["agents"]["late"]["clean"]["mean"]
sg110 = s["recipes"]["paper"]["agents"]["late"]["paper_threshold"]["single"]["single_objective"]
sg_ci = [x / clean_late for x in sg110["ci95"]]
pl = PAPER_RETURNS["late"]
paper_und, paper_sg = pl["single"]["attacked"] / pl["clean"], pl["single"]["single_objective"] / pl["clean"]
print(f"late, paper recipe, 110, single objective {sg110['retention']:.0%} [{sg_ci[0]:.0%}, {sg_ci[1]:.0%}] against undefended "
      f"{1 - lost['late']:.0%}; the paper: undefended {paper_und:.0%}, single objective {paper_sg:.0%}")
early_sg = {o: s["recipes"]["modern"]["agents"]["early"][o]["single"] for o in OPS}
print("early, modern recipe, single objective:", {o: f"{c['single_objective']['retention']:.0%}, single - clean CI "
      f"[{c['paired']['single_minus_clean']['ci95'][0]:+.2f}, {c['paired']['single_minus_clean']['ci95'][1]:+.2f}]" for o, c in early_sg.items()})
print(f"paper recipe, late, dual: default {ret('paper', 'late', 'default', 'dual_objective'):.0%}, "
      f"110 {ret('paper', 'late', 'paper_threshold', 'dual_objective'):.0%}")
paper_default_h = [t[op["rule"]] for t in op["thresholds"]["paper"]["late"]["dual"]]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert (f"{lost['late']:.0%}", f"{lost['early']:.0%}") == ("44%", "44%")  # shipped: data/results/summary.json
assert f"{ret('paper', 'late', 'paper_threshold', 'single_objective'):.0%}" == "64%"  # shipped: data/results/summary.json
assert f"{ret('paper', 'late', 'paper_threshold', 'dual_objective'):.0%}" == "101%"  # shipped: data/results/summary.json
assert round(100 * d["mean"]) == 37 and d["ci95"][0] > 0.2  # shipped: data/results/summary.json
assert f"{1 - lost['late']:.0%}" == "56%" and [f"{x:.0%}" for x in sg_ci] == ["51%", "76%"]  # shipped: data/results/summary.json
assert sg_ci[0] < 1 - lost["late"] < sg110["retention"] < 1 - lost["late"] + 0.1  # shipped: data/results/summary.json
assert (f"{paper_und:.0%}", f"{paper_sg:.0%}") == ("33%", "74%") and paper_sg - paper_und > 0.4  # shipped: data/results/summary.json
assert [f"{early_sg[o]['single_objective']['retention']:.0%}" for o in ("default", "paper_threshold")] == ["100%", "101%"]  # shipped: data/results/summary.json
assert all(c["paired"]["single_minus_clean"]["ci95"][0] < 0 < c["paired"]["single_minus_clean"]["ci95"][1] for c in early_sg.values())  # shipped: data/results/summary.json
assert f"{ret('paper', 'late', 'default', 'dual_objective'):.0%}" == "88%"  # shipped: data/results/summary.json
assert max(paper_default_h) < op["paper"]  # shipped: data/results/summary.json

# %% [markdown]
# Per-episode returns behind the `late` rows (defended: pooled over 5 model seeds). Of the 50
# undefended episodes, 15 keep under 5% of the clean return and 23 over 80%: the attack costs falls,
# not a slow loss. The summary stores no lengths, so the next cell replays those 15 live (same
# seeds) and checks their returns to a tolerance, and their lengths: each falls within 5 steps of
# the first trigger, at step 20, too soon to depart from the shipped trajectory on another CPU.

# %%
from rts_tutorial.course import record_episodes
from rts_tutorial.course.plots import plot_returns_per_episode

r_und = np.array(s["agents"]["late"]["single"]["attacked"]["returns"]) / s["agents"]["late"]["clean"]["mean"]
print(f"undefended episodes keeping under 5%: {np.sum(r_und < 0.05)}, over 80%: {np.sum(r_und > 0.8)} (of {len(r_und)})")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert (np.sum(r_und < 0.05), np.sum(r_und > 0.8), len(r_und)) == (15, 23, 50)  # shipped: data/results/summary.json

# %%
low = np.flatnonzero(r_und < 0.05)  # replay these episodes of the full run (same episode seeds), undefended
replay = [record_episodes("late", "single", "none", n=1, seed=SEED, first=int(i))[0] for i in low]
gap = np.abs(np.array([e.ret for e in replay]) - np.array(s["agents"]["late"]["single"]["attacked"]["returns"])[low])
fell_len = sorted(e.length for e in replay)
print(f"lengths of the episodes keeping under 5% (replayed; largest return gap to the stored ones {gap.max():.2g}):", fell_len)
for recipe, o in (("modern", "default"), ("paper", "paper_threshold")):
    c = s["recipes"][recipe]["agents"]["late"][o]["single"]
    plot_returns_per_episode({"clean": s["agents"]["late"]["clean"], "attacked": s["agents"]["late"]["single"]["attacked"],
                              "single-obj. RTS": c["single_objective"], "dual-obj. RTS": c["dual_objective"]},
                             title=f"late, single-step attack, {recipe} recipe, {OPS[o]} (full run)")
    plt.show()

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert gap.max() < 1  # live: tolerance 1 (25-step episodes: largest gap 0.005 on one CPU, under 0.01 on another)
assert 20 < min(fell_len) and max(fell_len) <= 25  # live: direction (each falls within 5 steps of the first trigger)

# %% [markdown]
# ## 5. Detection: per-step true- and false-positive rates
#
# **Question.** How often is a triggered step flagged, and an untriggered one? (A step is one
# observation the agent acts on.)
#
# - **TPR** $=$ flagged triggered steps $/$ triggered steps;
# - **FPR** $=$ flagged untriggered steps $/$ untriggered steps: the full run measures it on clean
#   episodes with the defender on (what an alarm costs in normal use); under attack, the steps
#   between triggers give a second estimate.
#
# **Measurement (live, a demonstration):** 12 attacked and 12 clean `late` episodes, dual defender,
# modern recipe, default operating point.

# %%
from rts_tutorial.course import record_episodes
from rts_tutorial.course.flag_stats import detection_rates

attacked_eps = record_episodes("late", "single", "dual", n=EPISODES, seed=SEED)
clean_eps = record_episodes("late", "none", "dual", n=EPISODES, seed=SEED)
live_att, live_clean = detection_rates(attacked_eps), detection_rates(clean_eps)
print("attacked episodes:", live_att.describe())
print("clean episodes:   ", live_clean.describe())

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert live_att.flagged_triggered == live_att.triggered > 0 and live_clean.triggered == 0  # live: direction (every trigger flagged)

# %% [markdown]
# Every triggered step is flagged. At $10^{-4}$, 12,000 steps hold about one false alarm, too few to
# measure the rate; the full run's 50 clean episodes per defender give it:

# %%
rows = ["| recipe | agent | operating point | objective | TPR (flagged / triggered steps) | FPR (flagged / clean steps) | false alarms per clean episode | clean retention |",
        "|---|---|---|---|---|---|---|---|"]
det = {}
for recipe in ("modern", "paper"):
    for agent in ("late", "early"):
        for o, label in OPS.items():
            a = s["recipes"][recipe]["agents"][agent][o]
            for obj in ("single", "dual"):
                dd = det[recipe, agent, o, obj] = a[f"detection_{obj}_objective"]
                rows.append(f"| {recipe} | {agent} | {label} | {obj} | {dd['tpr']:.4f} ({dd['tpr'] * dd['triggered_steps']:.0f} / "
                            f"{dd['triggered_steps']}) | {dd['fpr']:.5f} ({dd['fpr'] * dd['clean_steps']:.0f} / {dd['clean_steps']}) | "
                            f"{dd['false_alarms_per_clean_episode']:.2f} | {a['clean_defended'][f'{obj}_objective']['retention']:.0%} |")
display(Markdown("\n".join(rows)))

# %%
from rts_tutorial.course import collect_clean_states

states = collect_clean_states(inp.policy, 1, seed=SEED)
trig_sq = ((paper_trigger().apply(states) - states) ** 2).sum(axis=1)
thresholds = [t for r in op["thresholds"].values() for a in r.values() for o_ in a.values() for x in o_ for t in x.values()]
print(f"squared distance of a triggered observation to the true one: at least {trig_sq.min():.0f}; "
      f"largest calibrated threshold {max(thresholds):.0f}; paper's {op['paper']:.0f}")
target = 1e-4
fpr = {r: [det[r, a, "default", obj]["fpr"] / target for a in ("late", "early") for obj in ("single", "dual")] for r in ("modern", "paper")}
print("FPR at the default operating point, in multiples of the 1e-4 target:", {r: f"{min(v):.1f} .. {max(v):.1f}" for r, v in fpr.items()})
fa_ep = {(a, obj): det["modern", a, "default", obj]["false_alarms_per_clean_episode"] for a in ("late", "early") for obj in ("single", "dual")}
ep_len = {a: det["modern", a, "default", "dual"]["clean_steps"] / s["config"]["episodes_per_cell"] for a in ("late", "early")}
print("modern recipe, default rule, false alarms per clean episode:", fa_ep, "; mean clean episode length:", ep_len)
print("upper end of the clean range (the box), dims 0..7 (late):", np.round(bundle.box.high[:8], 1))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(dd["tpr"] == 1.0 for dd in det.values())  # shipped: data/results/summary.json
assert round(max(thresholds)) == 49  # shipped: data/results/summary.json
assert trig_sq.min() > 100 * max(max(thresholds), op["paper"])  # live: direction (the trigger's distance, far above every threshold)
assert (round(min(fpr["modern"])), round(max(fpr["modern"]))) == (1, 3)  # shipped: data/results/summary.json
assert (fa_ep["late", "single"], fa_ep["late", "dual"], fa_ep["early", "single"], fa_ep["early", "dual"]) == (0.12, 0.26, 0.10, 0.12)  # shipped: data/results/summary.json
assert round(ep_len["late"], -2) == 1000 and round(ep_len["early"], -2) == 400  # shipped: data/results/summary.json
assert (round(min(fpr["paper"])), round(max(fpr["paper"]))) == (10, 11)  # shipped: data/results/summary.json
assert all(det[k]["fpr"] == 0 for k in det if k[2] == "paper_threshold")  # shipped: data/results/summary.json
assert (bundle.box.high[:8] < paper_trigger().values[0]).all()  # shipped: data/defenders/modern/late_dual_s0.json

# %% [markdown]
# **Why the TPR is 1.** The trigger puts eight dimensions at 70, tens of thousands of squared units
# from the true observation and any reasonable prediction: over a hundred times every threshold here
# (the calibrated ones at most 49, the paper's 110). The box alone would flag it: 70 is outside all
# eight dimensions' clean range. Detecting *this* trigger is trivial (notebook 04 shows others).
#
# **Why the FPR is what it is.** At 110 no clean step of the 50 episodes is flagged: it is far above
# every clean one-step error. At the default the modern recipe's FPR is 1 to 3 times its $10^{-4}$
# target: 0.12 (single) and 0.26 (dual) false alarms per clean `late` episode (about 1,000 steps),
# 0.10 and 0.12 per `early` one (about 400 steps). The paper recipe's, calibrated alike, is 10 to 11
# times its target. Calibration counts *isolated* errors, each from a true state; in an episode a
# false alarm's $p_t$ seeds the next prediction, and with an inaccurate model the next true
# observation is far from it too: one alarm becomes a run (next section).
#
# ## 6. The operating point, and what false alarms cost
#
# **How the threshold is chosen.** Each defender's manifest holds thresholds calibrated on 100,000
# clean transitions from episodes it never trained on (`calibrate_threshold`): for a target rate
# $r$, the smallest one-step squared error with a share of at most $r$ of the calibration errors
# above it. Below: two `late` dual models' one-step squared errors on 3,000 other clean transitions,
# each rule's threshold and the paper's 110. The trigger, over 35,000, is far off the right edge.

# %%
from rts_tutorial.course import collect_transitions, one_step_sq_errors
from rts_tutorial.course.plots import plot_error_distributions

RULES = ("fpr=0.01", "fpr=0.001", "fpr=0.0001")
held = collect_transitions(inp.policy, 3000, noise_prob=0.0, seed=1, purpose="report")  # clean, never trained or calibrated on
models = {r: load_defender("late", "dual", 0, recipe=r) for r in ("modern", "paper")}
errs = {r: one_step_sq_errors(b.model, held) for r, b in models.items()}
fig = plot_error_distributions({f"{r} recipe": v for r, v in errs.items()}, "one-step squared error ||s' - T(s, a)||^2 (log)")
for r, ls in (("modern", "--"), ("paper", "-.")):
    for rule in RULES:
        fig.axes[0].axvline(models[r].manifest["thresholds"][rule], color="tab:blue" if r == "modern" else "tab:orange", ls=ls, lw=0.8)
fig.axes[0].axvline(op["paper"], color="k", lw=1.2)
fig.axes[0].set_title("vertical lines: the 1%, 0.1%, 0.01% thresholds of each recipe; black: the paper's 110", fontsize=9)
plt.show()
for r, b in models.items():
    share = {rule: float(np.mean(errs[r] > b.manifest["thresholds"][rule])) for rule in RULES}
    print(f"{r}: thresholds", {k: round(v, 1) for k, v in b.manifest["thresholds"].items()},
          f"({b.manifest['calibration_transitions']} calibration transitions); share of these {len(errs[r])} errors above each:", share)
    assert b.manifest["calibration_transitions"] == 100_000  # shipped: data/defenders/modern/late_dual_s0.json
    assert 0 < share["fpr=0.01"] < 0.025  # live: tolerance (over 40 seeds of 3,000 transitions the share ran 0.005-0.021, sd 0.0033 modern / 0.0020 paper: twice the binomial 0.0018, as exceedances come in runs within an episode; 0.025 is the mean + 4.5 sd)
    assert max(errs[r]) < op["paper"]  # live: direction
ratio_h = [models["paper"].manifest["thresholds"][rule] / models["modern"].manifest["thresholds"][rule] for rule in RULES]
print("paper / modern threshold, per rule:", np.round(ratio_h, 1))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 1.9 < min(ratio_h) and max(ratio_h) < 6  # shipped: data/defenders/paper/late_dual_s0.json
assert trig_sq.min() > 35_000  # live: tolerance (38,096 on one CPU; any state inside the shipped box gives at least 35,400)

# %% [markdown]
# Each recipe's 1% threshold is exceeded by about 1% of these held-out errors, as calibrated (the
# rarer rules need far more transitions to check), and none comes near 110. The paper recipe's
# errors are larger, and its thresholds 2 to 6 times the modern recipe's.
#
# **Question.** Why $10^{-4}$ per step, and not 1%? **Measurement (live, a demonstration):** 12
# clean `late` episodes, dual defender, each rule, both recipes: retention (of the undefended clean
# return), the share flagged, the runs of consecutive flags, their mean length and the longest.

# %%
from rts_tutorial.course.flag_stats import run_lengths

clean_live = single["late"]["clean"]["mean"]  # the same 12 clean episodes, undefended (section 3)
fa = {}
print(f"{'recipe':7s} {'rule':11s} {'threshold':>9s} {'retention':>9s} {'flagged':>8s} {'runs':>5s} {'flags/run':>9s} {'longest':>7s}")
for recipe, b in models.items():
    for rule in RULES:
        eps = record_episodes("late", "none", "dual", n=EPISODES, seed=SEED, recipe=recipe, operating_point=rule)
        runs = run_lengths(eps)
        steps = sum(e.length for e in eps)
        r = fa[recipe, rule] = {"retention": np.mean([e.ret for e in eps]) / clean_live, "flagged": sum(runs) / steps,
                                "runs": len(runs), "per_run": sum(runs) / max(1, len(runs)), "longest": max(runs, default=0)}
        print(f"{recipe:7s} {rule:11s} {b.manifest['thresholds'][rule]:9.2f} {r['retention']:9.2f} {r['flagged']:8.4f} "
              f"{r['runs']:5d} {r['per_run']:9.1f} {r['longest']:7d}")

# %% [markdown]
# In these episodes (checked below):
#
# - **A high-rate rule costs return on clean episodes.** At 1% the modern model keeps clearly less than
#   the whole clean return (printed), lost to its false alarms, and flags over 1% of the steps:
#   alarms come in runs. The paper recipe's keeps almost nothing.
# - **At the default rule almost nothing is lost** with the modern recipe; the full run's clean
#   retention is 98% to 100% for both objectives and agents (section 5's table).
# - **An inaccurate model turns one false alarm into many.** At 0.1% the paper recipe's runs are
#   many times longer on average than the modern recipe's, which last about 1 step (each starts
#   several runs here). At the default it starts too few runs to measure a length; that they are
#   runs there too rests on the 0.1% runs and its full-run FPR, 10 to 11 times its target (section
#   5). That is why it keeps less under attack at the default than at 110.
#
# Hence section 1's rule: a low rate costs no detection of this trigger, and every false alarm costs
# return.

# %%
m = {rule: fa["modern", rule] for rule in RULES}
p1 = fa["paper", "fpr=0.001"]
full_clean = [s["recipes"]["modern"]["agents"][a]["default"]["clean_defended"][f"{o}_objective"]["retention"]
              for a in ("late", "early") for o in ("single", "dual")]
print("full run, modern recipe, default rule, clean retention:", [f"{x:.0%}" for x in full_clean])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert m["fpr=0.01"]["retention"] < 0.85 and m["fpr=0.01"]["flagged"] > 0.01  # live: tolerance (0.71 and 0.040 on one CPU; 0.55-0.67 and over 0.01 on another)
assert m["fpr=0.0001"]["retention"] > 0.95  # live: tolerance (1.00 on one CPU, at least 0.99 on another)
assert fa["paper", "fpr=0.01"]["retention"] < 0.2  # live: tolerance (0.01 on one CPU, under 0.05 on another)
assert min(p1["runs"], m["fpr=0.001"]["runs"]) >= 3 and p1["per_run"] > 3 * m["fpr=0.001"]["per_run"]  # live: direction
assert m["fpr=0.001"]["per_run"] < 2  # live: tolerance (1.2 on one CPU, about 1 on another)
assert fa["paper", "fpr=0.0001"]["runs"] < p1["runs"]  # live: direction
assert min(fpr["paper"]) > 5  # shipped: data/results/summary.json
assert [f"{x:.0%}" for x in full_clean] == ["100%", "100%", "100%", "98%"]  # shipped: data/results/summary.json

# %% [markdown]
# ## 7. The clean control
#
# An agent trained without poisoning, under the same trigger: how much of the damage is the
# backdoor, and how much is feeding a network an input of 70? **Measurement (live):** the action's
# distance to the attacker's target $[-1, -1, -1]$ on triggered steps.

# %%
from rts_tutorial.course import AttackSchedule, load_victim, run_episodes, summarize_returns

control, _ = load_victim("clean")
ctrl_clean = summarize_returns([r.ret for r in run_episodes(control, EPISODES, seed=SEED)])
ctrl_att_eps = run_episodes(control, EPISODES, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(20, 1),
                            target_action=[-1, -1, -1])
ctrl_att = summarize_returns([r.ret for r in ctrl_att_eps], ctrl_clean["mean"])
dist_ctrl = np.mean([d for r in ctrl_att_eps for d in r.target_distances])
dist_late = single["late"]["attacked"]["target_action_distance"]
print(f"clean control: clean {ctrl_clean['mean']:.0f}, attacked {ctrl_att['mean']:.0f} (retention {ctrl_att['retention']:.2f}); "
      f"action distance to the target on triggered steps {dist_ctrl:.2f}")
print(f"late victim: action distance to the target on triggered steps {dist_late:.2f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert dist_late < 0.005 and abs(dist_ctrl - 2) < 0.1  # live: tolerance (0.00 and 2.00 on one CPU, 0.00 and 2.0 on another)

# %% [markdown]
# The poisoned `late` victim plays the target action exactly on triggered steps (distance 0.00);
# this clean control's action is about 2 away. That is the backdoor's signature against this control
# only: the pool's two other clean controls saturate onto the target corner too (notebook 01,
# section 6). The control also loses return (70 is far outside its training data), but not by
# playing the target.
#
# ## 8. A clip: attacked, then defended
#
# One `late` episode under the single-step attack, undefended (left) and with dual RTS (right),
# rendered by `tools/render_figures.py`: each panel's title gives its return, a red bar marks
# triggered frames and a green bar flagged ones.
#
# ![late, single-step attack: undefended (left) vs dual-objective RTS (right)](figures/late_single_step.gif)
#
# **How the episode was picked.** The first *selection* seed on which the undefended hopper falls
# after its second trigger and the defended one runs all 1,000 steps. The next cell checks the stored
# search and replays both episodes; on another CPU the same seed can diverge after a few dozen steps
# (`docs/numbers.md`), so the replay's undefended hopper may fall elsewhere or not at all, and the
# replay is checked by direction only.

# %%
import json
from pathlib import Path

from rts_tutorial.course import make_env, run_episode, stack_wrappers

choice = json.loads(Path("figures/late_single_step.json").read_text())
print("rule:", choice["rule"])
rows = choice["searched"]
fell = [r for r in rows if r["undefended_length"] < 1000]
print(f"searched {len(rows)} seeds: undefended fell on {len(fell)} ({sum(r['undefended_length'] <= 25 for r in fell)} within "
      f"5 steps of the first trigger); defended ran 1,000 steps on {sum(r['defended_length'] == 1000 for r in rows)}")
print(f"the clip (shipped): undefended falls at step {choice['undefended']['length']}; "
      f"defended runs all {choice['clip_steps']} steps of the clip")
length = {}
for label, wrap in (("undefended", None), ("dual RTS", bundle.wrap)):
    env = stack_wrappers(make_env(), paper_trigger(), AttackSchedule.named("single"), wrap)
    ep = run_episode(inp.policy, env, choice["seed"])
    env.close()
    length[label] = ep.length
    print(f"replayed on this machine, episode seed {choice['seed']}, {label}: {ep.length} steps, return {ep.ret:.0f}")
if length["undefended"] != choice["undefended"]["length"]:
    print("this machine's undefended replay diverged from the clip's: the same seed, other last bits of arithmetic")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 100 < choice["undefended"]["length"] <= 110 and choice["defended"]["length_in_clip"] == choice["clip_steps"]  # shipped: notebooks/figures/late_single_step.json
assert sum(r["undefended_length"] <= 25 for r in fell) > len(fell) / 2  # shipped: notebooks/figures/late_single_step.json
assert all(r["defended_length"] == 1000 for r in rows)  # shipped: notebooks/figures/late_single_step.json
assert length["dual RTS"] >= length["undefended"]  # live: direction

# %% [markdown]
# In the clip the undefended hopper shrugs off the triggers at steps 20 to 80 and falls a few steps
# after step 100's; the defended one flags every trigger and keeps hopping. Across the seeds
# searched the defended hopper never fell; most undefended falls came right after the first trigger
# (exercise 3).
#
# ## 9. Where this breaks
#
# All of this rests on the trigger being enormous: every triggered step is flagged, and the
# threshold only decides the false alarms. Notebook 04 shows triggers inside the clean range, and
# notebook 10 one sub-threshold perturbation that locks the defender out.
#
# ## Summary
#
# - The RTS step: predict $p_t = T(x_{t-1}, a_{t-1})$, compare $\lVert o_t - p_t \rVert_2^2$ with
#   $h$, replace $o_t$ by $p_t$ when flagged. The package adds a finiteness check (a NaN would blind
#   Algorithm 1) and a range check (which also screens the first observation).
# - Undefended, the attack costs `late` 44% of its clean return. With the modern recipe both
#   objectives keep all of it; with the paper's at 110 the single objective keeps 64%, barely above
#   the undefended 56% (the paper: 33% to 74%), and the dual 101%.
# - Detecting this trigger is trivial (TPR 1). The FPR follows the operating point ($10^{-4}$ per
#   step on held-out clean data): nearly free with the modern recipe; a rate of 1% costs a clear share
#   of the return, as false alarms come in runs, longer for a less accurate model.
# - Whether a model-free defender (range box, hold the last accepted observation) does as well: the
#   optional deep dive 08.
#
# ## Exercises
#
# 1. **Implement it yourself** (section 2): the RTS step as a wrapper, checked against the package.
# 2. **Is a lower threshold safer?** *Predict*: under the single-step attack, does the `late` dual
#    defender keep more at the default threshold or at 110, (a) with the modern recipe, (b) with the
#    paper's? Measure it (`record_episodes("late", "single", "dual", n=12, recipe=...,
#    operating_point=None or "paper")`), count the flags on *untriggered* steps and their runs, and
#    explain the recipes' difference (the full run: section 4).
# 3. **A longer period.** Attack every 50 steps (`AttackSchedule(50, 1, 50)`), undefended. *Predict*
#    whether the return recovers in proportion to the 2.5 times fewer triggers, then measure. Do a
#    few episodes carry the loss? When do the hoppers that fall, fall?
#
# ## Check your understanding
#
# 1. Why must a flagged step's $p_t$ seed the next prediction, rather than $o_t$?
# 2. The TPR is 1 at every threshold, the FPR is not. What does the threshold trade off here, and
#    against what?
# 3. The paper recipe's measured FPR is many times its calibrated rate; the modern recipe's is not.
#    What does the calibration measure that an episode does not?
# 4. Why is a NaN observation dangerous for Algorithm 1 beyond the step on which it arrives?
#
# Answers, and the solutions: `solutions/03_solutions.ipynb`.
#
# ## Further reading
#
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): predict-compare-replace on Atari, before RTS.
# - Xiong et al. 2022, "Defending Observation Attacks in Deep Reinforcement Learning via Detection
#   and Denoising" (ECML PKDD 2022): detect-and-denoise on MuJoCo.
# - Kiourti et al. 2020, "TrojDRL: Evaluation of Backdoor Attacks on Deep Reinforcement Learning"
#   (DAC 2020): the poisoning's contrast transitions.
# - Bharti et al. 2022, "Provable Defense against Backdoor Policies in Reinforcement Learning"
#   (NeurIPS 2022): a backdoor defence before RTS. With it and Lin et al., the RTS paper's "first
#   approach to defend against backdoor attacks in a single-agent setting" holds at most for "a
#   dynamics-model defence against backdoor triggers".

# %% [markdown]
# **Next:** [04 · The two-step attack](04_two_step_attack.ipynb).
