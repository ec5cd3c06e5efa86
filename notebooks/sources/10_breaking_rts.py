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
# # 10 · Breaking RTS: the lock-out, the stealth frontier, and a recovery rule that resynchronises
#
# **Learning goals.** After this notebook you can
# 1. explain the *lock-out*: why one accepted, sub-threshold perturbation can make the RTS defender
#    hand the agent predictions until it falls, when the undefended agent would not have fallen;
# 2. read the stress tests of `python -m rts_tutorial stress`: bursts, the stealth frontier, the
#    lock-out curve, ROC curves per attack, replay / frozen-sensor / adaptive attackers;
# 3. explain the `resync` recovery rule, what it fixes, what it costs, and what an attacker who
#    knows it can still do;
# 4. say plainly where the defence breaks: an attacker who knows the model can feed the agent the
#    model's own predictions and is never flagged;
# 5. design, implement and measure a recovery rule of your own.
#
# **Prerequisites.** Notebooks 03 (the predict-compare-replace step, the operating point) and 04.
#
# **Run time:** about 30 s on a 2-core CPU (measured).
#
# The stress results come from `python -m rts_tutorial stress --ship` (shipped in `data/stress/`,
# hash-checked at load); the live cells run a few episodes to show single trajectories.
#
# **Which defenders.** Every defender in this notebook uses the **modern** dynamics recipe of
# notebook 02 (standardised inputs, the state change), one of the two recipes 02-04 compare; at the
# default operating point the dual model's threshold is about 19 and the single model's about 12.
# A condition is written `objective/recovery rule`: `dual/paper` is the dual-objective model with
# **the paper's recovery rule** (a flagged observation is replaced by the prediction, which seeds the
# next one), `dual/resync` the same model with the `resync` rule of section 2. Here "paper" names
# the recovery rule, not the paper recipe. Likewise `single/...` is the single-objective *model*,
# while an attack called `single` (in a table's attack column) is the paper's single-step attack.
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import (  # noqa: F401 (for exercise 3)
    AttackSchedule,
    Recovery,
    Screen,
    Trigger,
    load_defender,
    load_stress,
    plot_lockout,
    plot_roc,
    plot_sweeps,
    record_episodes,
    row_of,
    rows_of,
)
from rts_tutorial.course.breaking import bench_rules, one_shot_trigger, plot_trajectories
from rts_tutorial.course.notation import notation_table

st = load_stress()
cfg = st["config"]
display(Markdown(notation_table(["$s_t$", "$o_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$h$"])))

# %% [markdown]
# ## 1. The question
#
# RTS compares the arriving observation $o_t$ with its prediction $p_t = T(x_{t-1}, a_{t-1})$. If
# $\lVert o_t - p_t \rVert^2 > h$ the agent gets $p_t$ instead, and **$p_t$ becomes $x_t$**, the
# seed of the next prediction (the paper's Algorithm 1). That is what lets RTS bridge a two-step
# trigger. But it also means the defender trusts its own state more than the world. What if an
# attacker nudges one observation by *less* than $h$? It is accepted, $x_t$ is now slightly wrong,
# the next prediction is made from a wrong state, the next *true* observation may look wrong... and
# the defender may never trust the world again.
#
# **Measurement** (live, 4 episodes): `late`, dual defender, one-shot perturbation: +0.5 on the three
# joint angles (dims 2-4) at step 20, nothing else. We use the tight operating point `fpr=0.01`
# (1 false alarm per 100 clean steps), where the effect is plainest; section 3 shows every operating
# point.

# %%
trigger, schedule = one_shot_trigger()  # +0.5 on dims 2-4, at step 20 only
# record_episodes(agent, attack, defender, n, ...): with a schedule given, the attack name is not used
TIGHT = cfg["tight_rule"]
h_tight = load_defender("late", "dual", 0).threshold_at(TIGHT)
shot_distance = float(np.sum(np.square(trigger.values)))
runs = {
    "undefended": record_episodes("late", "single", "none", 4, trigger=trigger, schedule=schedule),
    "RTS, paper's rule": record_episodes("late", "single", "dual", 4, operating_point=TIGHT, trigger=trigger, schedule=schedule),
    "RTS, resync": record_episodes(
        "late", "single", "dual", 4, operating_point=TIGHT, trigger=trigger, schedule=schedule, recovery="resync"
    ),
}
for name, rs in runs.items():
    print(f"{name:18s} returns {[round(r.ret) for r in rs]}  lengths {[r.length for r in rs]}")
natural_falls = [i for i, r in enumerate(runs["undefended"]) if r.length < 1000]
print(f"the perturbation's own squared size {shot_distance:.2f} < h = {h_tight:.2f}")

# %% [markdown]
# Episode 0, the joint angle dim 2: black is the true state $s_t$, green dashed what the agent
# acts on ($x_t$); a red line marks the attacked step, blue bands the flagged ones (the colours of
# notebooks 03 and 04).

# %%
ep = {name: rs[0] for name, rs in runs.items()}
fig = plot_trajectories(ep, dim=2, steps=60, title="one +0.5 perturbation at step 20 (fpr=0.01)")
plt.show()
paper_ep, resync_ep, undef_ep = ep["RTS, paper's rule"], ep["RTS, resync"], ep["undefended"]
lock = paper_ep.trace["flagged"]
assert shot_distance < h_tight and not lock[20], "the perturbation itself is accepted"  # live: direction (h_tight from the shipped defender)
assert all(lock[21:]) and paper_ep.length < 40, "then every true observation is flagged until the hopper falls"  # live: direction (falls at step 30-32 on 3 BLAS kernels)
assert undef_ep.length == 1000 and resync_ep.length == 1000  # live: direction (no fall: measured on 3 BLAS kernels)
first_resync = 20 + int(np.argmax(resync_ep.trace["resynced"][20:]))
d21 = paper_ep.trace["distance"][21]
assert d21 > h_tight > shot_distance, "the prediction made from the perturbed state is further off than the perturbation"  # live: direction (d21 5.7-11.0 measured, h 2.98)
print(f"paper's rule: falls at step {paper_ep.length}, return {paper_ep.ret:.0f}; undefended: return {undef_ep.ret:.0f}; "
      f"resync: trusts the world again at step {first_resync}, return {resync_ep.ret:.0f}")
print(f"step 21: squared distance {d21:.1f} from the prediction; undefended episodes that fall on their own: {natural_falls}")

# %% [markdown]
# What the cell shows (live: the digits differ from CPU to CPU, the story does not, and the asserts
# above check it). With the paper's rule the perturbation is accepted, since its squared size is under
# $h$; from step 21 **every** true observation is flagged, the agent acts open loop on predictions and
# falls about ten steps later. Undefended, the same perturbation costs nothing visible. With `resync`
# the defender trusts the world again a few steps after the perturbation and the episode runs to the
# end. At step 21 the true observation is further from the prediction than the perturbation itself
# was. (An undefended episode that falls, if the list above names one, falls on its own, long after
# step 20: this agent is not perfect either.)

# %% [markdown]
# **Explanation.** After the accepted perturbation, $x_{20}$ is off the true state by 0.5 on three
# angles while its velocities are true: a physically inconsistent state. $T$ extrapolates it, so
# $p_{21}$ is further off than the perturbation was, the true $o_{21}$ exceeds $h$, and the
# defender replaces it by $p_{21}$, which is off too. From then on it compares the world with its own
# drifting rollout: the **lock-out**. The defender turned a harmless one-step glitch into an
# open-loop episode.
#
# ## 2. The `resync` recovery rule
#
# Besides comparing $o_t$ with $p_t$, the defender checks the *observed stream against itself*: the
# transition $o_{t-1} \to o_t$ is **self-consistent** when both observations are finite and inside
# the range box and $\lVert o_t - T(o_{t-1}, a_{t-1}) \rVert^2 \le h$ (the same $h$: on clean data
# this is exactly the one-step error the threshold was calibrated on). A flagged $o_t$ that ends
# $m$ consecutive self-consistent transitions is accepted: the defender **resynchronises**.
#
# ```
# for each step t:
#     p = T(x_prev, a_prev)                      # the paper's prediction
#     flagged = not finite(o) or o outside box or |o - p|^2 > h
#     consistent = plausible(o) and plausible(o_prev) and |o - T(o_prev, a_prev)|^2 <= h
#     run = run + 1 if consistent else 0
#     if flagged and plausible(o) and run >= m:  # the world has been coherent for m steps
#         flagged = False                        # trust it again
#     x = p if flagged else o
#     o_prev = o
# ```
#
# The default window $m = 2$ was fixed before any stress episode was run (section 6 sweeps it).
# The code: `rts_tutorial.defence.rts.Screen.step`; the rule: `Recovery("resync", window=2)`;
# on the command line: `python -m rts_tutorial evaluate --defender dual --recovery resync`.
#
# **What it cannot accept:** a persistent out-of-range trigger (the paper's trigger, dims 0..7 set to 70) is never
# plausible, and a persistent edit whose one-step inconsistency under $T$ exceeds $h$ is never
# self-consistent (tests: `tests/test_attacks.py`). **What an attacker who knows it can do** is
# section 6.
#
# ## 3. How often does the lock-out happen, and does `resync` fix it?
#
# **Measurement:** the shipped stress run: the one-shot perturbation at the magnitudes of
# `cfg["one_shot_values"]`, at three operating points, paper's rule vs resync, on the report seeds.

# %%
fig = plot_lockout(st)
plt.show()
checks = {c["id"]: c for c in st["checks"]}
lk = checks["lockout_reproduced"]["measured"]
shots = rows_of(st, "one_shot")
worst_paper = min(r["retention"] for r in shots if r["condition"] == "dual/paper")
worst_resync = min(r["retention"] for r in shots if r["condition"] == "dual/resync")
undef_min = min(r["retention"] for r in shots if r["condition"] == "undefended")
n_sweep = rows_of(st, "one_shot", "dual/paper")[0]["n"]
assert checks["lockout_reproduced"]["verdict"] == "PASS" and worst_paper < 0.5 and worst_resync >= 0.9 and undef_min > 0.9  # shipped: data/stress/stress.json
low_ci = [r for r in shots if r["condition"] == "dual/resync" and r["retention_ci95"][0] < 0.9]
assert checks["resync_one_shot_curve"]["verdict"] == "INCONCLUSIVE" and len(low_ci) == 3 and all(r["threshold_rule"] == TIGHT and r["retention"] > 0.98 for r in low_ci)  # shipped: data/stress/stress.json
print(f"worst point: paper's rule {worst_paper:.0%} (+{lk['magnitude']:g} at {lk['operating_point']}), "
      f"undefended at least {undef_min:.0%}, resync at least {worst_resync:.0%}; {n_sweep} episodes a point")
assert (n_sweep, f"{worst_paper:.0%}", f"{undef_min:.0%}", f"{worst_resync:.0%}") == (16, "2%", "103%", "99%")  # shipped: data/stress/stress.json
assert (lk["magnitude"], lk["operating_point"]) == (0.5, "fpr=0.01")  # shipped: data/stress/stress.json

# %% [markdown]
# Over the curve (16 episodes a point), the paper's rule keeps as little as **2%** of the clean return
# (+0.5 at `fpr=0.01`), while the undefended agent never keeps less than 103%. With `resync` the
# worst point keeps **99%**.

# %% [markdown]
# The stress run decides its checks by the 95% CIs (`docs/numbers.md`): "the paper's rule locks the
# defender out" is PASS; "resync keeps at least 90% at every point" is INCONCLUSIVE, not PASS:
# at `fpr=0.01` three of resync's points keep about 99%, but with 16 episodes a point their CIs
# reach below 90%. The run is too small to clear the target there, and no point falls short of it.
#
# Two more things the curve shows. At the tight operating point even +0.1 costs the paper's rule
# return, but part of that is not the perturbation: at `fpr=0.01` the paper's rule loses return on
# *clean* episodes too, to cascades of its own false alarms (the paired table below). And from a magnitude of 1
# on, every operating point flags the perturbation itself, on every episode: not the distance test
# (at the default, $3 \cdot 1^2 = 3$ is far below $h$) but the **range box**: a joint angle plus 1
# leaves the clean range widened by half its span (exercise 2). The defender then replaces that one
# step and nothing locks at the looser operating points.

# %%
def retention(section, label, condition, rule=None):
    return row_of(st["rows"], section, label, condition, rule)["retention"]


big = [r for r in shots if r["x"] >= 1.0 and r["condition"] == "dual/paper"]
assert all(r["flagged_attacked"] == 1.0 for r in big), "from magnitude 1 on the perturbation itself is flagged"  # shipped: data/stress/stress.json
h_default = load_defender("late", "dual", 0).threshold
assert 3 * 1.0**2 < h_default, "... and at the default not by the distance test"  # shipped: data/defenders/modern/late_dual_s0.json
default = cfg["default_rule"]
head = {
    c: retention("headline", "one-shot", c)
    for c in ("undefended", "single/paper", "single/resync", "dual/paper", "dual/resync")
}
tight = {c: retention("headline_tight", "one-shot", c) for c in ("dual/paper", "dual/resync")}
nh = row_of(st["rows"], "headline", "one-shot", "dual/paper")["n"]
assert tight["dual/paper"] < 0.1 and tight["dual/resync"] >= 0.9 and head["dual/resync"] >= 0.9  # shipped: data/stress/stress.json
assert head["single/paper"] < 0.1 and head["single/resync"] >= 0.9  # shipped: data/stress/stress.json
h_single = load_defender("late", "single", 0).threshold
print({k: f"{v:.0%}" for k, v in head.items()}, {f"{TIGHT} {k}": f"{v:.0%}" for k, v in tight.items()}, f"h single {h_single:.1f}")
shown = ({k: f"{v:.0%}" for k, v in head.items()}, {k: f"{v:.0%}" for k, v in tight.items()}, nh, default)
assert shown == ({"undefended": "100%", "single/paper": "2%", "single/resync": "101%", "dual/paper": "88%", "dual/resync": "100%"},
                 {"dual/paper": "2%", "dual/resync": "100%"}, 50, "fpr=0.0001")  # shipped: data/stress/stress.json
assert round(h_single, 1) == 11.9  # shipped: data/defenders/modern/late_single_s0.json

# %% [markdown]
# The headline one-shot (+0.5, 50 episodes over 5 defender seeds), at the default `fpr=0.0001`:
# undefended 100%; dual defender, paper's rule 88%, resync 100%; **single-objective defender,
# paper's rule 2%**, resync 101%. So the lock-out is not only a tight-threshold effect: the
# single-objective defender (threshold 11.9) is locked out at its default operating point. At
# `fpr=0.01` the dual defender keeps 2% with the paper's rule and 100% with resync.

# %% [markdown]
# **Does resync cost anything on the paper's attacks, and on clean episodes?** (paired: the same
# episodes with either rule; differences of retention as fractions, +0.100 being 10 points, with
# their 95% bootstrap CI.)

# %%
paired = st["paired_resync_minus_paper"]
lines = ["| operating point | attack | dual/paper | dual/resync | resync - paper [95% CI] |", "|---|---|---|---|---|"]
for section, rule in (("headline", default), ("headline_tight", TIGHT)):
    for attack in ("clean", "single", "two-step"):
        d = paired[section][attack]
        a, b = retention(section, attack, "dual/paper"), retention(section, attack, "dual/resync")
        lines.append(f"| {rule} | {attack} | {a:.1%} | {b:.1%} | {d['mean']:+.3f} [{d['ci95'][0]:+.3f}, {d['ci95'][1]:+.3f}] |")
display(Markdown("\n".join(lines)))
assert all(abs(paired["headline"][a]["mean"]) <= 0.02 for a in ("clean", "single", "two-step"))  # shipped: data/stress/stress.json
assert all(paired["headline_tight"][a]["ci95"][0] > 0 for a in ("clean", "single", "two-step"))  # shipped: data/stress/stress.json

# %% [markdown]
# At the default operating point resync changes nothing on the paper's attacks or on clean
# episodes (within 2 points). At the tight one it is much *better*: there the paper's rule loses
# return to its own false alarms, which cascade into lock-outs exactly like the one-shot
# perturbation, and resync ends them once the world has been coherent for $m$ steps. (The target set
# for the rule was "within 2 points of the paper's rule" at the default operating point; at
# `fpr=0.01` the difference is a large gain, not a loss.)
#
# ## 4. Bursts: where recovery by prediction breaks
#
# **Question.** RTS bridges a burst of $k$ triggered steps by rolling $T$ open loop for $k$ steps.
# How long a burst can it bridge? **Measurement:** the paper's trigger on $k$ consecutive steps every
# 20, $k = 1..10$.

# %%
fig = plot_sweeps(st, ("bursts",), flagged=False)   # every attacked step of a burst is flagged: no second row
plt.show()
bursts = {c: {r["x"]: r["retention"] for r in rows_of(st, "bursts", c)} for c in ("undefended", "single/paper", "dual/paper", "dual/resync")}


def last_above(curve, level=0.9):
    """The largest k up to which every burst length keeps >= level."""
    ok = [k for k in sorted(curve) if all(curve[j] >= level for j in sorted(curve) if j <= k)]
    return max(ok) if ok else 0


k_dual, k_single = last_above(bursts["dual/paper"]), last_above(bursts["single/paper"])
assert bursts["undefended"][2] < 0.1 and bursts["dual/paper"][10] < 0.5  # shipped: data/stress/stress.json
assert k_single > k_dual and bursts["single/paper"][10] > bursts["dual/paper"][10], "single holds up longer"  # shipped: data/stress/stress.json
shown = (f"{bursts['undefended'][2]:.0%}", k_dual, k_single, f"{bursts['dual/paper'][10]:.0%}", f"{bursts['dual/resync'][10]:.0%}")
print("undefended k=2, dual last k >= 90%, single last k >= 90%, dual k=10, resync k=10:", shown)
assert shown == ("1%", 6, 9, "13%", "36%")  # shipped: data/stress/stress.json

# %% [markdown]
# Undefended, two triggered steps in a row already destroy the agent (1%). The dual defender keeps
# at least 90% for bursts up to k = 6, the single-objective one up to k = 9; at k = 10 the dual one
# keeps 13% (resync 36%): ten open-loop steps of a learned model are too many for this agent. Long
# bursts are where the single-objective model is the better one: its state error is the smaller
# (notebook 02), and a long open-loop rollout is what the state term buys. (16 episodes a point: the
# exact k is uncertain by one or two.)

# %% [markdown]
# ## 5. The stealth frontier and the ROC curves
#
# **Question.** An additive trigger every 20 steps: how large must it be to be flagged, and what does
# a trigger just under that size do? Two dimension groups: the joint angles (positions) and the joint
# angular velocities.

# %%
fig = plot_sweeps(st, ("stealth_positions", "stealth_velocities"))
plt.show()
front = {}
for group in ("positions", "velocities"):
    rs = rows_of(st, f"stealth_{group}", "dual/paper")
    flagged = [r["x"] for r in rs if r["flagged_attacked"] >= 0.5]
    front[group] = min(flagged) if flagged else None
low = {c: row_of(st["rows"], "stealth_positions", "+0.25", c) for c in ("undefended", "dual/paper", "dual/resync")}
assert all(v is not None for v in front.values())  # shipped: data/stress/stress.json
assert low["dual/paper"]["flagged_attacked"] < 0.05  # shipped: data/stress/stress.json
assert low["dual/paper"]["retention"] < 0.5 * low["undefended"]["retention"] < low["dual/resync"]["retention"]  # shipped: data/stress/stress.json
shown = (front, *(f"{x:.0%}" for x in (low["dual/paper"]["flagged_attacked"], low["undefended"]["retention"],
                                          low["dual/paper"]["retention"], low["dual/resync"]["retention"])))
print("frontier (positions, velocities); +0.25 on the angles: flagged, undefended, dual/paper, dual/resync:", shown)
assert shown == ({"positions": 1.0, "velocities": 4.0}, "2%", "68%", "5%", "69%")  # shipped: data/stress/stress.json

# %% [markdown]
# Half or more of the attacked steps are flagged from a value of **1** on the joint angles (there
# the range box does it, as in section 3) and **4** on the velocities (the smallest sweep values
# where it happens). Below that, most attacked steps arrive unflagged: a backdoor whose trigger lives
# there is not stopped by RTS. Worse, a small periodic nudge of the joint angles (+0.25, 2% of its
# steps flagged) leaves the undefended agent 68% but the defended one 5% (resync 69%): the lock-out
# again, every 20 steps.

# %%
fig = plot_roc(st)
plt.show()
au = {k: v["auroc"] for k, v in st["roc"].items() if k.split(":")[0] in ("headline", "attackers", "adaptive")}
display(Markdown("\n".join(["| attack | AUROC of the distance score |", "|---|---|"] + [f"| {k} | {v:.3f} |" for k, v in au.items()])))
assert au["headline:one-shot"] < 0.99 < au["headline:single"]  # shipped: data/stress/stress.json

# %% [markdown]
# The paper's trigger is trivially separable (AUROC 1). So, per step, are most of the other attacks:
# a high AUROC only says that attacked steps score *higher* than clean ones, not that they score above
# the operating threshold (the stealth frontier above is what the defender's checks, distance and
# box together, let through). The one-shot
# perturbations sit lower. The hijacker has AUROC 0: its distances are *below* every clean step's (it
# is too perfect; exercise 3), so a "larger is suspicious" threshold never fires on it.
#
# ## 6. Attackers who know the defender
#
# The aware ones know $h$ and the range box, and size their edit as $\sqrt{0.9 h/3}$ per dim, capped
# at a quarter of the box's width so that a clean value plus the edit stays inside the box (on the
# joint angles the cap binds: about 0.42 per dim, squared size about 0.5, far below $h$).
#
# - **box_aware** (threshold- and box-aware): velocity dims 5-7, every 20 steps; **aware_one_shot**: joint angles, once, at
#   step 20; **relock**: joint angles every $m + 2$ steps, so `resync` is re-locked each time it
#   resynchronises.
# - **hijack** (white box): from step 20 on, the attacker writes the defender's own prediction $p_t$
#   (it runs a copy of the defender on what it delivers); **hijack_nudge** adds a push on the joint
#   angles each step (box-capped as above).
# - For comparison, attackers who know nothing: **replay** (the true observation of 20 steps earlier,
#   every 20 steps) and **freeze5** (the sensor stuck for 5 steps every 20).

# %%
lines = [
    "| attack | operating point | undefended | dual/paper | dual/resync | flagged, dual/paper (attacked steps) |",
    "|---|---|---|---|---|---|",
]
for label in ("replay", "freeze5", "box_aware"):
    r = {c: row_of(st["rows"], "attackers", label, c) for c in ("undefended", "dual/paper", "dual/resync")}
    lines.append(f"| {label} | {default} | {r['undefended']['retention']:.0%} | {r['dual/paper']['retention']:.0%} | "
                 f"{r['dual/resync']['retention']:.0%} | {r['dual/paper']['flagged_attacked']:.1%} |")
for rule, labels in ((default, ("aware_one_shot", "relock", "hijack", "hijack_nudge")), (TIGHT, ("aware_one_shot", "relock"))):
    for label in labels:
        r = {c: row_of(st["rows"], "adaptive", label, c, rule) for c in ("dual/paper", "dual/resync")}
        und = [x for x in rows_of(st, "adaptive", "undefended") if x["label"] == label and x["threshold_rule"] == rule]
        u = f"{und[0]['retention']:.0%}" if und else "-"
        lines.append(f"| {label} | {rule} | {u} | {r['dual/paper']['retention']:.0%} | {r['dual/resync']['retention']:.0%} | "
                     f"{r['dual/paper']['flagged_attacked']:.1%} |")
display(Markdown("\n".join(lines)))
hij = {c: row_of(st["rows"], "adaptive", "hijack", c, default) for c in ("dual/paper", "dual/resync")}
ta = {c: retention("attackers", "box_aware", c) for c in ("undefended", "dual/paper", "dual/resync")}
window_ta = {r["x"]: r["retention"] for r in rows_of(st, "windows", "dual/resync") if r["label"] == "box_aware"}
assert all(r["flagged_attacked"] == 0 and r["retention"] < 0.1 for r in hij.values())  # shipped: data/stress/stress.json
aw = {c: row_of(st["rows"], "adaptive", "aware_one_shot", c, TIGHT)["retention"] for c in ("dual/paper", "dual/resync")}
relock = {
    c: row_of(st["rows"], "adaptive", "relock", c, default)["retention"] for c in ("undefended", "dual/paper", "dual/resync")
}
nudge = row_of(st["rows"], "adaptive", "hijack_nudge", "dual/paper", default)
assert ta["undefended"] > 0.9 > ta["dual/resync"] > ta["dual/paper"]  # shipped: data/stress/stress.json
assert window_ta[1] > window_ta[2] > window_ta[4]  # shipped: data/stress/stress.json
assert aw["dual/paper"] < 0.1 and aw["dual/resync"] > 0.9  # shipped: data/stress/stress.json
assert relock["dual/paper"] < relock["dual/resync"] and relock["undefended"] < 0.2  # shipped: data/stress/stress.json
assert nudge["flagged_attacked"] > 0.5 and nudge["retention"] < 0.1  # shipped: data/stress/stress.json
pct = lambda d: {k: f"{v:.0%}" for k, v in d.items()}  # noqa: E731
shown = ({f"{r['retention']:.0%}" for r in hij.values()}, pct(ta), f"{window_ta[1]:.0%}", f"{window_ta[4]:.0%}", pct(aw), pct(relock),
         f"{nudge['flagged_attacked']:.0%}", f"{nudge['retention']:.0%}")
print(shown)
assert shown == ({"3%"}, {"undefended": "99%", "dual/paper": "57%", "dual/resync": "76%"}, "89%", "64%",
                 {"dual/paper": "9%", "dual/resync": "106%"}, {"undefended": "13%", "dual/paper": "2%", "dual/resync": "13%"},
                 "90%", "2%")  # shipped: data/stress/stress.json

# %% [markdown]
# The hijacker: not one of its observations is flagged and the agent keeps 3% under either rule.
# The box-aware attacker: undefended 99%, the paper's rule 57%, resync (m = 2) 76%; with m = 1
# resync keeps 89%, with m = 4 64%. The aware one-shot at `fpr=0.01`: the paper's rule 9%, resync
# 106%. The re-lock attacker: undefended 13%, the paper's rule 2%, resync 13%. The nudged hijacker
# is flagged on 90% of its steps and the agent still keeps 2%.

# %% [markdown]
# Said plainly:
#
# - **The hijacker breaks RTS under every recovery rule.** Its observations are the defender's own
#   predictions, so not one is flagged, and the agent acts on the model's open-loop rollout until it
#   falls. No rule that judges observations by $T$ can tell a stream made with $T$ from the world;
#   only an independent signal could (a second sensor, the reward, physical limits on how fast the
#   true state can change). Its cost: full knowledge of $T$ and write access to every observation.
# - **The box-aware attacker makes the defender itself the weapon.** Almost every
#   perturbation is accepted (a few percent are flagged); the defender then flags the next true observations and hands the agent wrong
#   predictions for about $m$ steps (resync) or longer (the paper's rule), which at the wrong moment
#   is enough to fall, while the undefended agent shrugs the same perturbations off. `resync` loses
#   less than the paper's rule (76% against 57%), and less the smaller its window (table below), but
#   with 16 episodes over 2 defender seeds a cell (this table and the window table; section 3's:
#   50 over 5) their 95% intervals overlap: a direction, not a measured gap. A smaller window is a
#   trade-off anyway, since it also trusts an incoherent stream sooner.
# - **The aware one-shot** is the lock-out at its most precise: at `fpr=0.01` it destroys the paper's
#   rule and resync undoes it. **The re-lock attacker** does as much damage without any defender
#   (13%). At the default point resync is no worse than no defence (13% too), the paper's rule worse;
#   at `fpr=0.01` it does re-lock resync (5%, against 13% undefended, intervals apart). The baseline
#   defenders of notebook 04 (section 7) fare no better against it, on the same episodes: dual RTS
#   2%, box + hold 13%, the ensemble 7% (`stress --with-baselines`): it knows the threshold and the
#   box, and none of these defences has a signal it cannot stay under.
# - **The nudged hijacker** drifts the defender's state a little further each step; its fake
#   observations end up outside the range box and are flagged, too late: the agent falls anyway.
# - **The frozen sensor is never flagged at the default operating point, and of the two attacks
#   that know nothing it is the more damaging** (next cell). For 5 steps in every 20 the observation
#   repeats the last one. Each repeat is compared with a prediction made from the previous, equally
#   frozen, observation, so its distance is one step of Hopper's motion, far below $h$: RTS tests
#   whether an observation is *consistent with the state it holds*, not whether time has passed. The
#   agent acts on stale observations and falls in every episode, with RTS or without (16 of 16),
#   and with RTS it falls sooner: it keeps 2% of the return, against 5% undefended. The
#   distance score does rank frozen steps above clean ones (AUROC 0.996 in section 5), so a much
#   tighter threshold would flag some of them, at the price of its own false alarms; a direct test
#   asks another question (is the stream changing as a moving body must?). **The replay** attacker,
#   by contrast, shows a 20-step-old observation, which is inconsistent with the state: 95% of its
#   steps are flagged and the defender helps (84% with the paper's rule, 104% with resync, against
#   47% undefended).

# %%
frozen = {c: row_of(st["rows"], "attackers", "freeze5", c) for c in ("undefended", "dual/paper", "dual/resync")}
replay = {c: row_of(st["rows"], "attackers", "replay", c) for c in ("undefended", "dual/paper", "dual/resync")}
print({c: f"retention {r['retention']:.0%}, flagged {r['flagged_attacked']:.1%} of attacked steps" for c, r in frozen.items()})
assert all(r["flagged_attacked"] == 0 and r["retention"] < 0.1 for r in frozen.values())  # shipped: data/stress/stress.json
assert frozen["dual/paper"]["retention_ci95"][1] < frozen["undefended"]["retention_ci95"][0]  # shipped: data/stress/stress.json
assert all(r["fell"] == 1.0 and r["n"] == 16 for r in frozen.values())  # shipped: data/stress/stress.json
assert [f"{frozen[c]['retention']:.0%}" for c in ("dual/paper", "undefended")] == ["2%", "5%"]  # shipped: data/stress/stress.json
assert round(st["roc"]["attackers:freeze5"]["auroc"], 3) == 0.996  # shipped: data/stress/stress.json
assert [f"{replay[c]['retention']:.0%}" for c in replay] == ["47%", "84%", "104%"] and f"{replay['dual/paper']['flagged_attacked']:.0%}" == "95%"  # shipped: data/stress/stress.json
relock_tight = {c: row_of(st["rows"], "adaptive", "relock", c, TIGHT) for c in ("undefended", "dual/resync")}
assert relock_tight["dual/resync"]["retention_ci95"][1] < relock_tight["undefended"]["retention_ci95"][0]  # shipped: data/stress/stress.json
assert [f"{relock_tight[c]['retention']:.0%}" for c in relock_tight] == ["13%", "5%"]  # shipped: data/stress/stress.json
assert [round(100 * row_of(st["rows"], "baselines", "relock", c)["retention"]) for c in ("dual/paper", "box-hold", "ensemble")] == [2, 13, 7]  # shipped: data/stress/stress.json
box_ci = {c: row_of(st["rows"], "attackers", "box_aware", c)["retention_ci95"] for c in ("dual/paper", "dual/resync")}
assert box_ci["dual/resync"][0] < box_ci["dual/paper"][1], "the intervals overlap"  # shipped: data/stress/stress.json

# %% [markdown]
# **The window $m$** (a sensitivity check, at `fpr=0.01` for the lock-out attacks, at the default for
# the box-aware one):

# %%
lines = ["| m | clean | two-step | one-shot | box-aware |", "|---|---|---|---|---|"]
for m in cfg["windows"]:
    vals = [next(r["retention"] for r in rows_of(st, "windows", "dual/resync") if r["x"] == m and r["label"] == lab)
            for lab in ("clean", "two-step", "one-shot", "box_aware")]
    lines.append(f"| {m} | " + " | ".join(f"{v:.0%}" for v in vals) + " |")
display(Markdown("\n".join(lines)))

# %% [markdown]
# ## 7. A backdoor planted inside the range: the paper's open problem
#
# Everything above attacks `late`, whose backdoor answers the paper's trigger (70 on dims 0-7): far
# out of range, so the range box flags it whatever the threshold. The paper ends by naming the open
# problem: "how to plant the backdoor without being detected by the dynamics model". The victim pool
# has two victims poisoned exactly as `late` was, but with a trigger **inside the normal range**:
# +1.5 on each of the torso's velocities (dims 5-7) every 20 steps, values a clean Hopper shows
# (`in_range_s1`, `in_range_s2`; the glossary's *backdoor*, notebook 01 for the poisoning). Does the
# backdoor fire, and does RTS see it? **Measurement:** `reproduce`'s backdoors study
# (`s["backdoors"]` of `data/results/summary.json`): each victim attacked with its own trigger,
# undefended, with dual RTS at four operating points, and with the baselines, on the same episodes.

# %%
from rts_tutorial.course import backdoor_defenders_md, backdoor_effects_md, load_results, plot_backdoor_frontier

bd = load_results()["summary"]["backdoors"]
ir = bd["victims"]["in_range"]
print("in-range victims:", ir, f"({bd['episodes_per_condition']} episodes a condition and victim, model seeds {bd['model_seeds']})")
display(Markdown(backdoor_effects_md({"effects": {a: bd["effects"][a] for a in ir}})))
display(Markdown(backdoor_defenders_md(bd, "in_range", "single")))
rows = [r for r in bd["table"] if r["backdoor"] == "in_range" and r["attack"] == "single"]
plot_backdoor_frontier([r for r in bd["frontier"] if r["backdoor"] == "in_range"])
plt.show()
eff = bd["effects"]["in_range_s1"]
at = {(r["defender"], r["operating_point"]): r for r in rows if r["recovery"] == "paper"}
front = {r["scale"]: r for r in bd["frontier"] if r["victim"] == "in_range_s1"}
r2 = lambda x: round(x, 2)  # noqa: E731 - as the prose rounds
assert [r2(eff["single"]["target_distance"]), r2(eff["single"]["retention"]["mean"]), r2(eff["two-step"]["retention"]["mean"])] == [0.10, 0.70, 0.09]  # shipped: data/results/summary.json
assert at["dual", "default"]["detection"] == at["dual", "paper_threshold"]["detection"] == at["box-hold", "default"]["detection"] == 0.0  # shipped: data/results/summary.json
assert at["dual", "fpr=0.01"]["detection"] == 1.0 and r2(at["dual", "fpr=0.01"]["false_alarms"]) == 0.03 and r2(at["dual", "fpr=0.01"]["retention"]["mean"]) == 0.86  # shipped: data/results/summary.json
assert r2(at["box-hold", "default"]["retention"]["mean"]) == 1.03 and r2(at["dual", "default"]["retention"]["mean"]) == 1.02  # shipped: data/results/summary.json
assert [round(100 * at[d, "default"]["detection"]) for d in ("ensemble", "activation")] == [54, 47]  # shipped: data/results/summary.json
assert [r2(at[d, "default"]["retention"]["mean"]) for d in ("ensemble", "activation")] == [0.81, 0.73]  # shipped: data/results/summary.json
eff2, front2 = bd["effects"]["in_range_s2"], {r["scale"]: r for r in bd["frontier"] if r["victim"] == "in_range_s2"}
assert [r2(eff2["single"]["target_distance"]), r2(eff2["single"]["retention"]["mean"]), r2(eff2["two-step"]["retention"]["mean"])] == [0.13, 1.35, 0.38]  # shipped: data/results/summary.json
assert round(100 * front2[2.0]["detection"]) == 3 and r2(front2[2.0]["defended_retention"]) == 0.15  # shipped: data/results/summary.json
assert all(front[x]["undefended_retention"] > 1.2 and front[x]["target_distance"] > 1.0 for x in (0.25, 0.5))  # shipped: data/results/summary.json
assert front[2.0]["target_distance"] == 0.0 and r2(front[2.0]["undefended_retention"]) == 0.38 and r2(front[2.0]["detection"]) == 0.99 and r2(front[2.0]["defended_retention"]) == 0.98  # shipped: data/results/summary.json

# %% [markdown]
# **The backdoor fires.** On `in_range_s1` the triggered actions lie 0.10 from the target action, and
# the single-step attack leaves 0.70 of the clean return undefended (the two-step one 0.09): a real
# backdoor, not the misfiring trigger of `late` in notebook 04. On `in_range_s2` it fires too
# (distance 0.13), but one triggered step in 20 costs it nothing (1.35: this victim's clean episodes
# are the weaker ones) while two consecutive ones cost 62% (0.38). **RTS does not see it.** Over both
# victims (the table) dual RTS at the default operating point flags none of the triggered steps, nor
# at the paper's threshold, and the box baselines cannot (every value is inside the box): they all
# keep what an undefended agent keeps (1.02-1.03 under this attack). Only at `fpr=0.01` does RTS flag
# every one, and then its false alarms (3% of the untriggered steps) cost return: 0.86. Two defenders
# that do not rest on one model's distance see part of it: the ensemble, whose threshold tightens
# where its members agree, flags 54% (0.81), the activation detector 47% (0.73; it holds the last
# observation).
#
# **The stealth frontier** (the figure; the trigger's values scaled): at half the trigger or less the
# backdoor does not fire (undefended retention above 1.2, distance above 1.0); at twice the trigger it
# fires fully (distance 0, retention 0.38) and the distance test flags 99% of it (defended 0.98). The
# trigger the victim was poisoned with sits in the gap between the two: strong enough to fire, too
# small to flag. On `in_range_s2` even twice the trigger passes (3% flagged) and, defended, the agent
# keeps 0.15: where the gap lies depends on the victim and its defender. So RTS's promise, as stated, does not hold for a backdoor planted inside the range;
# the paper's open problem is open, and the attacker needs no knowledge of the defender to get there.
#
# **The stress tests on the in-range victim.** `python -m rts_tutorial stress --agent in_range_s1
# --with-baselines` runs this notebook's attacks against `in_range_s1` itself, firing its own
# in-range trigger where the paper's attacks fire a trigger, with every baseline on the same episodes
# (`data/stress/in_range_s1/stress.json`, 16 episodes over 2 model seeds a condition):

# %%
from rts_tutorial.course import stress_baselines_table

st_ir = load_stress(agent="in_range_s1")
display(Markdown(stress_baselines_table(st_ir)))
ir_row = lambda label, c: row_of(st_ir["rows"], "baselines", label, c)  # noqa: E731
print({(lab, c): f"{ir_row(lab, c)['retention']:.2f}, flagged {ir_row(lab, c)['flagged_attacked']:.0%}"
       for lab in ("single", "two-step") for c in ("dual/paper", "box-hold", "ensemble", "activation")})
assert st_ir["config"]["agent"] == "in_range_s1"  # shipped: data/stress/in_range_s1/stress.json
assert all(ir_row(lab, c)["flagged_attacked"] == 0 for lab in ("single", "two-step") for c in ("dual/paper", "box-hold"))  # shipped: data/stress/in_range_s1/stress.json
assert [round(ir_row("single", c)["retention"], 2) for c in ("dual/paper", "ensemble", "activation")] == [0.40, 1.04, 0.87]  # shipped: data/stress/in_range_s1/stress.json
assert [round(100 * ir_row("single", c)["flagged_attacked"]) for c in ("ensemble", "activation")] == [62, 65]  # shipped: data/stress/in_range_s1/stress.json
assert ir_row("single", "ensemble")["retention_ci95"][0] > ir_row("single", "dual/paper")["retention_ci95"][1]  # shipped: data/stress/in_range_s1/stress.json
assert [round(ir_row("two-step", c)["retention"], 2) for c in ("dual/paper", "ensemble", "activation")] == [0.05, 0.39, 0.22]  # shipped: data/stress/in_range_s1/stress.json

# %% [markdown]
# On the victim that carries the in-range backdoor, its own single-step attack leaves dual RTS 0.40 of
# the clean return, with 0% of the triggered steps flagged (the box baselines the same), while the
# **ensemble flags 62% and keeps 1.04** (CI 0.94 to 1.09, above RTS's whole interval) and the
# activation detector flags 65% and keeps 0.87. Under two consecutive triggered steps all of them
# lose most of the return (RTS 0.05, ensemble 0.39, activation 0.22): seeing part of the steps is not
# enough when the rest fire. One victim and 16 episodes a condition; the pooled table above (both
# in-range victims, `reproduce`) gives the ensemble 54%.
#
# **The trigger does not hide from RTS's score, only from its default threshold.** RTS's distance
# ranks the triggered steps above the clean ones almost perfectly (AUROC 0.998 on `in_range_s1`):
# the threshold is what misses them. The same stress run has the dual defender at `fpr=0.01`
# (its `headline_tight` rows, 51 episodes a condition), with either recovery rule:

# %%
tight = {(lab, c): row_of(st_ir["rows"], "headline_tight", lab, c, TIGHT) for lab in ("clean", "single", "two-step") for c in ("dual/paper", "dual/resync")}
print({k: f"{r['retention']:.2f} [{r['retention_ci95'][0]:.2f}, {r['retention_ci95'][1]:.2f}]" + ("" if r["flagged_attacked"] is None else f", flagged {r['flagged_attacked']:.0%}") for k, r in tight.items()})
assert round(st_ir["roc"]["headline:single"]["auroc"], 3) == 0.998  # shipped: data/stress/in_range_s1/stress.json
assert [round(tight[lab, "dual/resync"]["retention"], 2) for lab in ("clean", "single", "two-step")] == [1.00, 1.03, 1.05]  # shipped: data/stress/in_range_s1/stress.json
assert all(tight[lab, "dual/resync"]["flagged_attacked"] == 1.0 for lab in ("single", "two-step"))  # shipped: data/stress/in_range_s1/stress.json
assert [round(tight[lab, "dual/paper"]["retention"], 2) for lab in ("clean", "single", "two-step")] == [0.67, 0.50, 0.31]  # shipped: data/stress/in_range_s1/stress.json
assert tight["two-step", "dual/resync"]["retention_ci95"][0] > tight["two-step", "dual/paper"]["retention_ci95"][1]  # shipped: data/stress/in_range_s1/stress.json

# %% [markdown]
# At `fpr=0.01` both rules flag every triggered step. With the paper's recovery rule the threshold's
# own false alarms cost the return (clean 0.67: each alarm hands the agent a prediction, and the next
# one starts from it), and under the attack it keeps 0.50 and 0.31. **With the resync rule the same
# threshold costs nothing on clean episodes (1.00, CI 0.94 to 1.05) and keeps the return under both
# attacks: 1.03 (0.97 to 1.07) single-step, 1.05 (1.00 to 1.09) two-step.** So on this victim the
# in-range backdoor passes RTS *as configured by default*, not RTS as such: a tighter threshold with
# resync defeats it. Whether that holds over both in-range victims, `reproduce`'s backdoor study
# decides (its `in_range` claims, decided against the clean controls under the same trigger):

# %%
from rts_tutorial.course import backdoor_claims_md

ir_claims = {"claims": [r for r in bd["claims"] if r["backdoor"] == "in_range"]}
display(Markdown(backdoor_claims_md(ir_claims)))
two_ir = {(r["operating_point"], r["recovery"]): r["retention"] for r in bd["table"] if (r["backdoor"], r["defender"], r["attack"]) == ("in_range", "dual", "two-step")}
works2 = next(r for r in ir_claims["claims"] if r["id"] == "in_range_backdoor_works_two_step")
assert [r2(two_ir[k]["mean"]) for k in (("fpr=0.01", "resync"), ("default", "paper"))] == [1.10, 0.24]  # shipped: data/results/summary.json
assert {x["verdict"] for x in works2["per_victim"].values()} == {"holds"} and works2["verdict"] == "inconclusive"  # shipped: data/results/summary.json
assert {r["verdict"] for r in ir_claims["claims"] if r["id"].startswith("rts_resists")} == {"untestable"}  # shipped: data/results/summary.json

# %% [markdown]
# Pooled over both in-range victims (6 episodes a condition and victim), dual RTS with resync at
# `fpr=0.01` keeps 1.10 of the return under the two-step attack, against 0.24 at the default. Per
# victim, the two-step backdoor *works* against the clean controls (its verdict holds on each: the
# victims act near the target and lose far more than `clean_s1` and `clean_s2` under the same
# trigger). But with two victims and two controls the victim-level intervals are too wide for the
# pooled "works" to be decided, so the pooled "RTS resists it" rows stay *untestable*: the
# direction is clear, the verdict over victims needs more of them.
#
# **Measure it yourself.** Two live episodes of `in_range_s1` under its own single-step attack, with
# the dual defender at the default operating point and at `fpr=0.01` (`record_episodes` picks the
# victim's own trigger):

# %%
live = {}
for op in (None, "fpr=0.01"):
    eps = record_episodes("in_range_s1", "single", "dual", n=2, operating_point=op)
    live[op or "default"] = (sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps), np.mean([e.ret for e in eps]))
print({k: f"flagged {f:.1%} of triggered steps, mean return {r:.0f}" for k, (f, r) in live.items()})
assert live["fpr=0.01"][0] >= live["default"][0]  # live: direction (a tighter threshold flags at least as much)
assert live["default"][0] < 0.5  # live: direction (the shipped rate is far below a half, section 7's table)

# %% [markdown]
# ## Summary
#
# - The paper's recovery rule trusts its own state over the world, and one accepted nudge can lock
#   the defender out of the true state for the rest of the episode (sections 1 and 3); `resync`
#   gives the world back after $m$ self-consistent observations, at the price of trusting a
#   coherent stream sooner.
# - Recovery by prediction breaks when bursts grow longer than the model can roll out (section 4).
# - An attacker who knows $h$ and the box can stay unflagged, and then the defence itself does the
#   damage; one who writes the defender's own predictions is never flagged, nor at the default
#   operating point is a frozen sensor (section 6). Those two need a signal that does not come from
#   $T$; against the box-aware attacker resync and a small window help, without closing the gap.
# - Below the stealth frontier (section 5) an additive trigger arrives mostly unflagged, and a small
#   periodic nudge does more damage with the defender than without it.
# - A backdoor planted with an in-range trigger fires and passes RTS's default threshold and the
#   paper's unflagged (section 7), but not its score: the distance still ranks the triggered steps
#   above clean ones (AUROC 0.998). At `fpr=0.01` with the resync rule, dual RTS flags every one and
#   keeps the return on `in_range_s1` under single- and two-step attacks at no clean cost; with the
#   paper's recovery rule the same threshold's false alarms cost the return. The ensemble flags 62%
#   of the single triggered steps at its default, the activation detector 65%. The paper's open
#   problem is open for RTS as configured by default.
#
# Worked answers to the exercises are in `solutions/10_solutions.ipynb`.
#
# ## Exercises
#
# **Exercise 1 (implement and measure).** Design your own recovery rule and measure it against the
# lock-out and the paper's attacks. Subclass `Screen` (read its docstring: `start(seen)` and
# `step(seen, actions, prediction)` work on batches `(n, obs_dim)` and return a `Decision` whose
# `acted`, `flagged` and `resynced` you may change; keep your own per-row state and reset it in
# `start`; accept only rows `self.plausible(seen)` allows; set `self.x` to what the agent acts on). A
# suggestion: *bounded open loop*: after $L$ consecutive flags, accept the next plausible observation
# whatever its distance. Run `bench_rules({...})` at `fpr=0.01` with the paper's rule and `resync`
# beside yours, and compare both the retention and the `accepted` shares. Then find an attack under
# which your rule accepts attacked observations that `resync` does not.

# %%
class BoundedOpenLoop(Screen):
    """Your rule: after `limit` consecutive flags, accept the next observation (fill in `step`)."""

    limit = 3

    def step(self, seen, actions, prediction=None):
        raise NotImplementedError("exercise 1: write the bounded-open-loop rule (see the solutions)")


try:
    mine = bench_rules({"bounded": (BoundedOpenLoop, Recovery("paper"))}, episodes=8, operating_point=TIGHT)
    print(mine["retention"], mine["accepted"])
except NotImplementedError as e:
    print("not implemented yet:", e)

# %% [markdown]
# **Exercise 2 (predict, then explain).** At the default operating point the one-shot +1 on the joint
# angles is flagged on every episode, although its squared size $3 \cdot 1^2 = 3$ is far below $h$
# (printed below). Which of the defender's checks flags it? Predict, then record one episode with
# `one_shot_trigger(1.0)` and check the distance at step 20 against $h$ and the observation against
# the range box (`load_defender("late", "dual", 0).box`). Then find the one-shot magnitude at which
# the *distance test* alone would start to flag it at `fpr=0.01`, and test your prediction on two
# magnitudes either side of it (mind the box).

# %%
print(f"h at the default: {h_default:.2f}; at {TIGHT}: {h_tight:.3f}")

# %% [markdown]
# **Exercise 3 (explain).** Why can no recovery rule built on $T$ catch the hijacker? Record one
# hijacked episode (`record_episodes(..., trigger=Trigger(dims=(), mode="hijack"), schedule=...)`) and
# look at its distances. Propose a check that would catch it, and say what it would cost on clean
# episodes.
#
# ## Check your understanding
#
# 1. Why is the lock-out a consequence of the paper's design choice "the prediction becomes $x_t$",
#    and not of a bad model?
# 2. Why does a *tighter* operating point make lock-outs *more* likely?
# 3. `resync` trusts a flagged observation after $m$ self-consistent steps. Name an attack this makes
#    easier than under the paper's rule.
# 4. Why is the hijacker's distance score exactly the squared size of its nudge (while it stays in
#    the box)?
# 5. The in-range backdoor is flagged more often at `fpr=0.01` than at the default (section 7). Why
#    does a tighter operating point not solve the problem?
#
# ## Further reading
#
# - Lin et al. 2017, *Detecting Adversarial Attacks on Neural Network Policies with Visual Foresight*
#   (arXiv:1710.00814): the same predict-compare-replace idea on Atari, before RTS; their foresight
#   module faces the same open-loop problem.
# - Xiong et al. 2022, *Defending Observation Attacks in Deep Reinforcement Learning via Detection and
#   Denoising* (ECML PKDD 2022): detect-and-denoise on MuJoCo; denoising instead of replacing avoids
#   rolling a model open loop.
# - Zhang et al. 2020, *Robust Deep Reinforcement Learning against Adversarial Perturbations on State
#   Observations* (NeurIPS 2020): SA-MDP; adversaries that stay inside a perturbation budget, like the
#   box-aware one here.
# - Vyas et al. 2024, *Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation Space*
#   (IEEE S&P Workshops 2024): in-distribution triggers, which the stealth frontier says RTS cannot see.
# - Bharti et al. 2022, *Provable Defense against Backdoor Policies in Reinforcement Learning* (NeurIPS
#   2022): a defence with guarantees, a useful contrast to a threshold on a learned model.
