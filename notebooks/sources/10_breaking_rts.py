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
# # 10 · Deep dive: breaking RTS: the lock-out, the stealth frontier, and a recovery rule that resynchronises
#
# This lesson is *optional: a deep dive beyond the paper, standing on the core lessons alone*.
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
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# The stress results come from `python -m rts_tutorial stress --ship` (shipped in `data/stress/`,
# hash-checked at load); the live cells run a few episodes to show single trajectories.
#
# **Which defenders.** Every defender here uses the **modern** dynamics recipe of notebook 02; at the
# default operating point the dual model's threshold is about 19, the single model's about 12. A
# condition is written `objective/recovery rule`: `dual/paper` is the dual-objective model with
# **the paper's recovery rule** (a flagged observation is replaced by the prediction, which seeds the
# next one; "paper" names the rule, not the paper recipe), `dual/resync` the same model with the
# `resync` rule of section 2. `single/...` is the single-objective *model*; an attack called `single`
# is the paper's single-step attack.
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
# seed of the next prediction (the paper's Algorithm 1). That lets RTS bridge a two-step trigger, but
# the defender then trusts its own state more than the world. What if an attacker nudges one
# observation by *less* than $h$? It is accepted, $x_t$ is slightly wrong, the next prediction is
# made from a wrong state, the next *true* observation may look wrong... and the defender may never
# trust the world again.
#
# **Measurement** (live, 4 episodes): `late`, dual defender, one-shot perturbation: +0.5 on the three
# joint angles (dims 2-4) at step 20, nothing else, at the operating point `fpr=0.01` (1 false
# alarm per 100 clean steps), where the effect is plainest (section 3 shows every operating point).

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
first_resync = 20 + int(np.argmax(resync_ep.trace["resynced"][20:]))
d21 = paper_ep.trace["distance"][21]
print(f"paper's rule: falls at step {paper_ep.length}, return {paper_ep.ret:.0f}; undefended: return {undef_ep.ret:.0f}; "
      f"resync: trusts the world again at step {first_resync}, return {resync_ep.ret:.0f}")
print(f"step 21: squared distance {d21:.1f} from the prediction; undefended episodes that fall on their own: {natural_falls}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert shot_distance < h_tight and not lock[20], "the perturbation itself is accepted"  # live: direction (h_tight from the shipped defender)
assert all(lock[21:]) and paper_ep.length < 40, "then every true observation is flagged until the hopper falls"  # live: direction (falls at step 30-32 on 3 BLAS kernels)
assert undef_ep.length == 1000 and resync_ep.length == 1000  # live: direction (no fall: measured on 3 BLAS kernels)
assert d21 > h_tight > shot_distance, "the prediction made from the perturbed state is further off than the perturbation"  # live: direction (d21 5.7-11.0 measured, h 2.98)

# %% [markdown]
# What the cell shows (live: the digits differ from CPU to CPU, the story does not; the asserts check
# it). With the paper's rule the perturbation is accepted (its squared size is under $h$); from step
# 21 **every** true observation is flagged, and the agent acts open loop on predictions and falls
# about ten steps later. Undefended, the perturbation costs nothing visible. With `resync` the
# defender trusts the world again a few steps later and the episode runs to the end. At step 21 the
# true observation is further from the prediction than the perturbation was. (An undefended episode
# the list names, if any, falls on its own, long after step 20.)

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
low_ci = [r for r in shots if r["condition"] == "dual/resync" and r["retention_ci95"][0] < 0.9]
print(f"worst point: paper's rule {worst_paper:.0%} (+{lk['magnitude']:g} at {lk['operating_point']}), "
      f"undefended at least {undef_min:.0%}, resync at least {worst_resync:.0%}; {n_sweep} episodes a point")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert checks["lockout_reproduced"]["verdict"] == "PASS" and worst_paper < 0.5 and worst_resync >= 0.9 and undef_min > 0.9  # shipped: data/stress/stress.json
assert checks["resync_one_shot_curve"]["verdict"] == "INCONCLUSIVE" and len(low_ci) == 3 and all(r["threshold_rule"] == TIGHT and r["retention"] > 0.98 for r in low_ci)  # shipped: data/stress/stress.json
assert (n_sweep, f"{worst_paper:.0%}", f"{undef_min:.0%}", f"{worst_resync:.0%}") == (16, "2%", "103%", "99%")  # shipped: data/stress/stress.json
assert (lk["magnitude"], lk["operating_point"]) == (0.5, "fpr=0.01")  # shipped: data/stress/stress.json


# %% [markdown]
# Over the curve (16 episodes a point), the paper's rule keeps as little as **2%** of the clean return
# (+0.5 at `fpr=0.01`), while the undefended agent never keeps less than 103%. With `resync` the
# worst point keeps **99%**.

# %% [markdown]
# The stress run decides its checks by the 95% CIs (`docs/numbers.md`): "the paper's rule locks the
# defender out" is PASS; "resync keeps at least 90% at every point" is INCONCLUSIVE: at `fpr=0.01`
# three of resync's points keep about 99%, but with 16 episodes a point their CIs reach below 90%:
# too few to clear the target there, and no point falls short of it.
#
# At `fpr=0.01` even +0.1 costs the paper's rule return, partly not through the
# perturbation: at `fpr=0.01` it loses return on *clean* episodes too, to cascades of its own false
# alarms (the paired table below). And from a magnitude of 1 on, every operating point flags the
# perturbation itself, on every episode: not the distance test (at the default, $3 \cdot 1^2 = 3$ is
# far below $h$) but the **range box**: a joint angle plus 1 leaves the clean range widened by half
# its span (exercise 2). The defender replaces that one step and nothing locks at the lower rates.

# %%
def retention(section, label, condition, rule=None):
    return row_of(st["rows"], section, label, condition, rule)["retention"]


big = [r for r in shots if r["x"] >= 1.0 and r["condition"] == "dual/paper"]
h_default = load_defender("late", "dual", 0).threshold
default = cfg["default_rule"]
head = {
    c: retention("headline", "one-shot", c)
    for c in ("undefended", "single/paper", "single/resync", "dual/paper", "dual/resync")
}
tight = {c: retention("headline_tight", "one-shot", c) for c in ("dual/paper", "dual/resync")}
nh = row_of(st["rows"], "headline", "one-shot", "dual/paper")["n"]
h_single = load_defender("late", "single", 0).threshold

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(r["flagged_attacked"] == 1.0 for r in big), "from magnitude 1 on the perturbation itself is flagged"  # shipped: data/stress/stress.json
assert 3 * 1.0**2 < h_default, "... and at the default not by the distance test"  # shipped: data/defenders/modern/late_dual_s0.json
assert tight["dual/paper"] < 0.1 and tight["dual/resync"] >= 0.9 and head["dual/resync"] >= 0.9  # shipped: data/stress/stress.json
assert head["single/paper"] < 0.1 and head["single/resync"] >= 0.9  # shipped: data/stress/stress.json

# %%
print({k: f"{v:.0%}" for k, v in head.items()}, {f"{TIGHT} {k}": f"{v:.0%}" for k, v in tight.items()}, f"h single {h_single:.1f}")
shown = ({k: f"{v:.0%}" for k, v in head.items()}, {k: f"{v:.0%}" for k, v in tight.items()}, nh, default)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert shown == ({"undefended": "100%", "single/paper": "2%", "single/resync": "101%", "dual/paper": "88%", "dual/resync": "100%"},
                 {"dual/paper": "2%", "dual/resync": "100%"}, 50, "fpr=0.0001")  # shipped: data/stress/stress.json
assert round(h_single, 1) == 11.9  # shipped: data/defenders/modern/late_single_s0.json

# %% [markdown]
# The headline one-shot (+0.5, 50 episodes over 5 defender seeds), at the default `fpr=0.0001`:
# undefended 100%; dual defender, paper's rule 88%, resync 100%; **single-objective defender,
# paper's rule 2%**, resync 101%. So the lock-out is not only an effect of a low threshold: the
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

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(abs(paired["headline"][a]["mean"]) <= 0.02 for a in ("clean", "single", "two-step"))  # shipped: data/stress/stress.json
assert all(paired["headline_tight"][a]["ci95"][0] > 0 for a in ("clean", "single", "two-step"))  # shipped: data/stress/stress.json

# %% [markdown]
# At the default operating point resync changes nothing on the paper's attacks or on clean
# episodes (within 2 points, the target set for the rule). At `fpr=0.01` it is much *better*: the
# paper's rule loses return to its own false alarms, which cascade into lock-outs like the one-shot
# perturbation, and resync ends them once the world has been coherent for $m$ steps.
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
shown = (f"{bursts['undefended'][2]:.0%}", k_dual, k_single, f"{bursts['dual/paper'][10]:.0%}", f"{bursts['dual/resync'][10]:.0%}")
print("undefended k=2, dual last k >= 90%, single last k >= 90%, dual k=10, resync k=10:", shown)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert bursts["undefended"][2] < 0.1 and bursts["dual/paper"][10] < 0.5  # shipped: data/stress/stress.json
assert k_single > k_dual and bursts["single/paper"][10] > bursts["dual/paper"][10], "single holds up longer"  # shipped: data/stress/stress.json
assert shown == ("1%", 6, 9, "13%", "36%")  # shipped: data/stress/stress.json

# %% [markdown]
# Undefended, two triggered steps in a row already destroy the agent (1%). The dual defender keeps
# at least 90% for bursts up to k = 6, the single-objective one up to k = 9; at k = 10 the dual one
# keeps 13% (resync 36%): ten open-loop steps of a learned model are too many for this agent. Long
# bursts favour the single-objective model: its state error is the smaller (notebook 02), and a long
# open-loop rollout is what the state term buys. (16 episodes a point: the exact k is uncertain by
# one or two.)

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
shown = (front, *(f"{x:.0%}" for x in (low["dual/paper"]["flagged_attacked"], low["undefended"]["retention"],
                                          low["dual/paper"]["retention"], low["dual/resync"]["retention"])))
print("frontier (positions, velocities); +0.25 on the angles: flagged, undefended, dual/paper, dual/resync:", shown)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(v is not None for v in front.values())  # shipped: data/stress/stress.json
assert low["dual/paper"]["flagged_attacked"] < 0.05  # shipped: data/stress/stress.json
assert low["dual/paper"]["retention"] < 0.5 * low["undefended"]["retention"] < low["dual/resync"]["retention"]  # shipped: data/stress/stress.json
assert shown == ({"positions": 1.0, "velocities": 4.0}, "2%", "68%", "5%", "69%")  # shipped: data/stress/stress.json
half = {c: row_of(st["rows"], "stealth_positions", "+0.5", c)["retention"] for c in ("undefended", "dual/resync")}
assert (f"{half['dual/resync']:.0%}", f"{half['undefended']:.0%}") == ("22%", "43%")  # shipped: data/stress/stress.json

# %% [markdown]
# Half or more of the attacked steps are flagged from a value of **1** on the joint angles (there
# the range box does it, as in section 3) and **4** on the velocities. Below that, most attacked
# steps arrive unflagged: a backdoor whose trigger lives there is not stopped by RTS. Worse, a small
# periodic nudge of the joint angles (+0.25, 2% of its steps flagged) leaves the undefended agent 68%
# but the defended one 5% (resync 69%): the lock-out again, every 20 steps. At +0.5 resync too keeps
# less than no defence (22% against 43%).

# %%
fig = plot_roc(st)
plt.show()
au = {k: v["auroc"] for k, v in st["roc"].items() if k.split(":")[0] in ("headline", "attackers", "adaptive")}
display(Markdown("\n".join(["| attack | AUROC of the distance score |", "|---|---|"] + [f"| {k} | {v:.3f} |" for k, v in au.items()])))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert au["headline:one-shot"] < 0.99 < au["headline:single"]  # shipped: data/stress/stress.json

# %% [markdown]
# The paper's trigger is trivially separable (AUROC 1), and so, per step, are most other attacks: a
# high AUROC says only that attacked steps score *higher* than clean ones, not above the operating
# threshold (the stealth frontier above is what distance and box together let through). The one-shot
# perturbations sit lower. The hijacker has AUROC 0: its distances are *below* every clean step's (it
# is too perfect; exercise 3), so a "larger is suspicious" threshold never fires on it.
# The rate axis is logarithmic; the stored curves reach down only to a few in a thousand (the dots).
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
aw = {c: row_of(st["rows"], "adaptive", "aware_one_shot", c, TIGHT)["retention"] for c in ("dual/paper", "dual/resync")}
relock = {
    c: row_of(st["rows"], "adaptive", "relock", c, default)["retention"] for c in ("undefended", "dual/paper", "dual/resync")
}
nudge = row_of(st["rows"], "adaptive", "hijack_nudge", "dual/paper", default)
pct = lambda d: {k: f"{v:.0%}" for k, v in d.items()}  # noqa: E731

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(r["flagged_attacked"] == 0 and r["retention"] < 0.1 for r in hij.values())  # shipped: data/stress/stress.json
assert ta["undefended"] > 0.9 > ta["dual/resync"] > ta["dual/paper"]  # shipped: data/stress/stress.json
assert window_ta[1] > window_ta[2] > window_ta[4]  # shipped: data/stress/stress.json
assert aw["dual/paper"] < 0.1 and aw["dual/resync"] > 0.9  # shipped: data/stress/stress.json
assert relock["dual/paper"] < relock["dual/resync"] and relock["undefended"] < 0.2  # shipped: data/stress/stress.json
assert nudge["flagged_attacked"] > 0.5 and nudge["retention"] < 0.1  # shipped: data/stress/stress.json

# %%
shown = ({f"{r['retention']:.0%}" for r in hij.values()}, pct(ta), f"{window_ta[1]:.0%}", f"{window_ta[4]:.0%}", pct(aw), pct(relock),
         f"{nudge['flagged_attacked']:.0%}", f"{nudge['retention']:.0%}")
print(shown)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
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
#   predictions, so none is flagged, and the agent acts on the model's open-loop rollout until it
#   falls. No rule that judges observations by $T$ can tell a stream made with $T$ from the world;
#   only an independent signal could (a second sensor, the reward, physical limits on how fast the
#   true state can change). Its cost: full knowledge of $T$ and write access to every observation.
# - **The box-aware attacker makes the defender itself the weapon.** Almost every perturbation is
#   accepted (a few percent are flagged); the defender then flags the next true observations and
#   hands the agent wrong predictions for about $m$ steps (resync) or longer (the paper's rule), at
#   the wrong moment enough to fall, while the undefended agent shrugs the perturbations off.
#   `resync` loses less (76% against 57%), and less the smaller its window (table below), but with
#   16 episodes over 2 defender seeds a cell their 95% intervals overlap: a direction, not a measured
#   gap. A smaller window also trusts an incoherent stream sooner.
# - **The aware one-shot** is the lock-out at its most precise: at `fpr=0.01` it destroys the paper's
#   rule and resync undoes it. **The re-lock attacker** does as much damage without any defender
#   (13%). At the default point resync is no worse than no defence (13% too), the paper's rule worse;
#   at `fpr=0.01` it does re-lock resync (5%, against 13% undefended, intervals apart). The baseline
#   defenders of deep dive 08 fare no better, on the same episodes: dual RTS 2%, box +
#   hold 13%, the ensemble 7% (`stress --with-baselines`); none has a signal that an attacker who
#   knows the threshold and the box cannot stay under.
# - **The nudged hijacker** drifts the defender's state a little further each step; its fake
#   observations end up outside the range box and are flagged, too late: the agent falls anyway.
# - **The frozen sensor is never flagged at the default operating point, and of the two attacks
#   that know nothing it is the more damaging** (next cell). For 5 steps in every 20 the observation
#   repeats the last one. Each repeat is compared with a prediction made from the previous, equally
#   frozen, observation, so its distance is one step of Hopper's motion, far below $h$: RTS tests
#   whether an observation is *consistent with the state it holds*, not whether time has passed. The
#   agent falls in every episode, with RTS or without (16 of 16), and with RTS sooner: it keeps 2%
#   of the return, against 5% undefended. The distance does rank frozen steps above clean ones
#   (AUROC 0.996, section 5), so a much lower threshold would flag some, at the price of its own
#   false alarms; a direct test asks whether the stream changes as a moving body must. **The
#   replay** attacker shows a 20-step-old observation, inconsistent with the state: 95% of its steps
#   are flagged and the defender helps (84% with the paper's rule, 104% with resync, against 47%
#   undefended).

# %%
frozen = {c: row_of(st["rows"], "attackers", "freeze5", c) for c in ("undefended", "dual/paper", "dual/resync")}
replay = {c: row_of(st["rows"], "attackers", "replay", c) for c in ("undefended", "dual/paper", "dual/resync")}
print({c: f"retention {r['retention']:.0%}, flagged {r['flagged_attacked']:.1%} of attacked steps" for c, r in frozen.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(r["flagged_attacked"] == 0 and r["retention"] < 0.1 for r in frozen.values())  # shipped: data/stress/stress.json
assert frozen["dual/paper"]["retention_ci95"][1] < frozen["undefended"]["retention_ci95"][0]  # shipped: data/stress/stress.json
assert all(r["fell"] == 1.0 and r["n"] == 16 for r in frozen.values())  # shipped: data/stress/stress.json
assert [f"{frozen[c]['retention']:.0%}" for c in ("dual/paper", "undefended")] == ["2%", "5%"]  # shipped: data/stress/stress.json
assert round(st["roc"]["attackers:freeze5"]["auroc"], 3) == 0.996  # shipped: data/stress/stress.json
assert [f"{replay[c]['retention']:.0%}" for c in replay] == ["47%", "84%", "104%"] and f"{replay['dual/paper']['flagged_attacked']:.0%}" == "95%"  # shipped: data/stress/stress.json

# %%
relock_tight = {c: row_of(st["rows"], "adaptive", "relock", c, TIGHT) for c in ("undefended", "dual/resync")}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert relock_tight["dual/resync"]["retention_ci95"][1] < relock_tight["undefended"]["retention_ci95"][0]  # shipped: data/stress/stress.json
assert [f"{relock_tight[c]['retention']:.0%}" for c in relock_tight] == ["13%", "5%"]  # shipped: data/stress/stress.json
assert [round(100 * row_of(st["rows"], "baselines", "relock", c)["retention"]) for c in ("dual/paper", "box-hold", "ensemble")] == [2, 13, 7]  # shipped: data/stress/stress.json

# %%
box_ci = {c: row_of(st["rows"], "attackers", "box_aware", c)["retention_ci95"] for c in ("dual/paper", "dual/resync")}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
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
# ## 7. The stress run's checks
#
# Each check is decided by its CI. "Within 2 points" is two-sided, so it fails at `fpr=0.01`, where
# `resync` keeps far *more* than the paper's rule; "loses at most 2 points" is its one-sided half.

# %%
from rts_tutorial.course import StressConfig, stress_checks, stress_table

display(Markdown(stress_table(st)))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert stress_checks(st["rows"], st["paired_resync_minus_paper"], StressConfig()) == st["checks"]

# %% [markdown]
# ## Summary
#
# - The paper's recovery rule trusts its own state over the world: one accepted nudge can lock the
#   defender out for the rest of the episode (sections 1 and 3); `resync` gives the world back after
#   $m$ self-consistent observations, at the price of trusting a coherent stream sooner.
# - Recovery by prediction breaks when bursts grow longer than the model can roll out (section 4).
# - An attacker who knows $h$ and the box can stay unflagged, and then the defence itself does the
#   damage; one who writes the defender's own predictions is never flagged, nor at the default
#   operating point is a frozen sensor (section 6). Those two need a signal that does not come from
#   $T$; against the box-aware attacker resync and a small window help, without closing the gap.
# - Below the stealth frontier (section 5) an additive trigger arrives mostly unflagged, and a small
#   periodic nudge does more damage with the defender than without.
# - A backdoor planted with a trigger inside the range, the paper's open problem, is deep dive 11.
#
# Worked answers to the exercises are in `solutions/10_solutions.ipynb`.
#
# ## Exercises
#
# **Exercise 1 (implement and measure).** Design your own recovery rule and measure it against the
# lock-out and the paper's attacks. Subclass `Screen` (its docstring says how: batches `(n, obs_dim)`;
# reset your per-row state in `start` after `super().start`; change the `Decision` of `super().step`;
# accept only what `self.plausible` allows; set `self.x`). The checker names the first requirement
# your class breaks. A suggestion: *bounded open loop*: after $L$ consecutive flags, accept the next plausible observation
# whatever its distance. Run `bench_rules({...})` at `fpr=0.01` with the paper's rule and `resync`
# beside yours, and compare both the retention and the `accepted` shares. Then find an attack under
# which your rule accepts attacked observations that `resync` does not.

# %%
class BoundedOpenLoop(Screen):
    """Your rule: after `limit` consecutive flags, accept the next observation (fill in `step`)."""

    limit = 3

    def step(self, seen, actions, prediction=None):
        raise NotImplementedError("exercise 1: write the bounded-open-loop rule (see the solutions)")


from rts_tutorial.course.recovery_exercise import try_check

if try_check(BoundedOpenLoop):
    mine = bench_rules({"bounded": (BoundedOpenLoop, Recovery("paper"))}, episodes=8, operating_point=TIGHT)
    print(mine["retention"], mine["accepted"])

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
# 2. Why does an operating point of *higher rate* (a lower threshold) make lock-outs *more* likely?
# 3. `resync` trusts a flagged observation after $m$ self-consistent steps. Name an attack this makes
#    easier than under the paper's rule.
# 4. Why is the hijacker's distance score exactly the squared size of its nudge (while it stays in
#    the box)?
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

# %% [markdown]
# **Next:** [11 · Deep dive: backdoors the detector was not built for](11_other_backdoors.ipynb) (optional).
