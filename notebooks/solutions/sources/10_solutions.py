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
# # Solutions to notebook 10 (Breaking RTS)
#
# **Goals.** A recovery rule of your own, measured; which check flags a large one-shot, and the
# distance test's boundary predicted from $h$; why the hijacker is invisible. **Prerequisites.** Notebook 10.
#
# **Run time:** about 30 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import math

import numpy as np

from rts_tutorial.course import load_stress
from rts_tutorial.course.breaking import BENCH_ATTACKS, bench_rules, one_shot_trigger

st = load_stress()
TIGHT = st["config"]["tight_rule"]

# %% [markdown]
# ## Exercise 1: bounded open loop
#
# After `limit` consecutive flags the defender accepts the next plausible observation (finite, in the
# range box), whatever its distance. It needs no model of the world's consistency, only a counter.


# %%
from rts_tutorial.course import AttackSchedule, Recovery, Screen, Trigger


class BoundedOpenLoop(Screen):
    """After ``limit`` consecutive flags, accept the next plausible observation."""

    limit = 3

    def start(self, seen):
        self.flag_run = np.zeros(len(seen), dtype=np.int64)
        return super().start(seen)

    def step(self, seen, actions, prediction=None):
        d = super().step(seen, actions, prediction)  # the paper's rule (it is given Recovery("paper"))
        accept = d.flagged & self.plausible(seen) & (self.flag_run >= self.limit)
        d.acted = np.where(accept[:, None], seen, d.acted)
        d.flagged, d.resynced = d.flagged & ~accept, d.resynced | accept
        self.flag_run = np.where(d.flagged, self.flag_run + 1, 0)
        self.x = d.acted
        return d


from rts_tutorial.course.recovery_exercise import check_recovery_rule

print(check_recovery_rule(BoundedOpenLoop).message)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert check_recovery_rule(BoundedOpenLoop).passed  # live: direction (the checker's fixed batches)

# %%
# attacks under which the rules differ: a persistent small offset on the joint angles (every step from
# 20 on), and the paper's trigger in bursts of 5 (every 20 steps)
persistent = (Trigger(dims=(2, 3, 4), values=(0.3,), mode="add", name="persistent"), AttackSchedule(1, 1, 20))
burst5 = (BENCH_ATTACKS["single"][0], AttackSchedule.named("single", burst=5))
attacks = {**BENCH_ATTACKS, "persistent": persistent, "burst5": burst5}
rules = {
    "paper": (Screen, Recovery("paper")),
    "resync": (Screen, Recovery("resync")),
    "bounded": (BoundedOpenLoop, Recovery("paper")),
}
bench = bench_rules(rules, attacks, episodes=8, operating_point=TIGHT)
table, accepted = bench["retention"], bench["accepted"]
for rule, row in table.items():
    print(f"{rule:10s}", "  ".join(f"{a} {v:.0%}" for a, v in row.items()))
print("share of steps accepted against the distance test:")
for rule, row in accepted.items():
    print(f"{rule:10s}", "  ".join(f"{a} {v:.1%}" for a, v in row.items()))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert table["paper"]["one-shot"] < 0.2 and table["bounded"]["one-shot"] > 0.8, "bounded open loop ends the lock-out"  # live: direction (2% against 93-111% on 3 BLAS kernels)
assert table["bounded"]["clean"] > table["paper"]["clean"], "and the false-alarm cascades of the fpr=0.01 threshold"  # live: direction (99-111% against 57-80%)
assert accepted["bounded"]["persistent"] > 0.05 and accepted["resync"]["persistent"] == 0  # live: direction (12.8% against none)
assert all(row["persistent"] < 0.2 for row in table.values()), "the persistent offset defeats every condition"  # live: direction (at most 11% measured)

# %% [markdown]
# **Interpretation.** Bounding the open loop ends the lock-out and the false-alarm cascades as `resync`
# does, with nothing to compute, and here it even bridges 5-step bursts of the paper's trigger (it
# replaces the 70s, which are never plausible, and accepts the world again after 3 flags). But it
# accepts *anything* plausible after `limit` flags: under the persistent +0.3 on the joint angles it
# accepts the attacked stream on a sizeable share of steps, which `resync` never does (that stream is
# not self-consistent under $T$). The retention does not show the difference here, because that
# offset defeats every condition, no defence included: when the world is misreported on every step,
# replacing runs open loop and accepting passes the lie on. What the rules differ in is what they
# trust: a rule that trusts the clock has given the attacker a timer to wait out; `resync` trusts
# only what $T$ finds coherent, and so is only as good as $T$.
#
# ## Exercise 2: which check flags the +1 one-shot?
#
# At the default operating point $h \approx 19$ and the perturbation's squared size is 3, so the
# distance test cannot be what flags it: the range box does (the joint angles' box is the clean range
# widened by half its span, and +1 leaves it).

# %%
from rts_tutorial.course import load_defender, record_episodes

h_default = load_defender("late", "dual", 0).threshold
box = load_defender("late", "dual", 0).box
trig1, sched = one_shot_trigger(1.0)
ep1 = record_episodes("late", "single", "dual", 1, trigger=trig1, schedule=sched)[0]
seen20 = ep1.trace["seen"][20]
print(f"step 20: distance {ep1.trace['distance'][20]:.2f} vs h {h_default:.2f}; in the box: {bool(box.contains(seen20))}")
print("joint angles seen:", seen20[2:5], "box high:", box.high[2:5])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ep1.trace["flagged"][20] and ep1.trace["distance"][20] < h_default and not box.contains(seen20)  # live: direction (distance 3.23 against h 19.45 on 3 BLAS kernels)

# %% [markdown]
# At `fpr=0.01` the distance test alone flags the one-shot once $3v^2 + e > h$, with $e$ the small
# prediction error of a clean step: $v^* \approx \sqrt{h/3}$. The distance is recorded whether or not
# the box flags, so the prediction can be tested on the distances themselves.

# %%
h = load_defender("late", "dual", 0).threshold_at(TIGHT)
v_star = math.sqrt(h / 3)
d = {}
for v in (0.9 * v_star, 1.1 * v_star):
    trig, sched = one_shot_trigger(v)
    rs = record_episodes("late", "single", "dual", 4, operating_point=TIGHT, trigger=trig, schedule=sched)
    d[v] = [r.trace["distance"][20] for r in rs]
print(f"h = {h:.2f}, v* = {v_star:.3f}; distances at step 20: " + "; ".join(f"v={v:.2f}: {np.round(x, 2)}" for v, x in d.items()))
lo, hi = d

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(x < h for x in d[lo]) and all(x > h for x in d[hi])  # live: direction (2.44-2.64 and 3.63-3.84 against h 2.98 on 3 BLAS kernels)

# %% [markdown]
# **Interpretation.** Just under $v^*$ the perturbation passes the distance test (and, on these
# joints, would still have to pass the box); just over it, it is flagged. The lock-out lives in the
# band of perturbations small enough to pass both checks and large enough to put $x_t$ off the true
# state; the box caps how large an undetected edit on a dimension can be, which is why every aware
# attacker of the stress run is capped by it too.
#
# ## Exercise 3: the hijacker
#
# From step 20 the hijacker writes $p_t$, the defender's own prediction. The distance the defender
# computes is $\lVert o_t - p_t \rVert^2 = 0$ for every hijacked step, so nothing is flagged, under any
# recovery rule built on $T$ (resync's self-consistency check compares the stream with $T$ too, and a
# stream made with $T$ is perfectly consistent).

# %%
from rts_tutorial.course import rows_of

hijack = Trigger(dims=(), mode="hijack")
ep = record_episodes("late", "single", "dual", 1, trigger=hijack, schedule=AttackSchedule(1, 1, 20), recovery="resync")[0]
clean = record_episodes("late", "none", "dual", 1)[0]
d_hij = [x for x, t in zip(ep.trace["distance"], ep.trace["triggered"]) if t]
d_clean = [x for x in clean.trace["distance"] if x is not None]
print(f"hijacked: {len(d_hij)} steps, max distance {max(d_hij):.2e}, flagged {ep.flagged}; fell at step {ep.length}")
print(f"clean episode: smallest distance {min(d_clean):.2e} over {len(d_clean)} steps")
nudge = [r for r in rows_of(st, "adaptive", "dual/paper") if r["label"] == "hijack_nudge"][0]
print(f"nudged hijacker (stress run): flagged on {nudge['flagged_attacked']:.0%} of its steps, retention {nudge['retention']:.0%}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ep.length < 1000, "never flagged, and still the agent falls"  # live: direction (falls at step 53 on 3 BLAS kernels)
assert min(d_clean) > 1e-6, "a clean step is never predicted exactly: a too-perfect stream is itself a signal"  # live: direction (smallest 0.9e-3 to 1.2e-3 measured)
assert nudge["retention"] < 0.1  # shipped: data/stress/stress.json

# %% [markdown]
# **Interpretation.** A naive hijacker is *too* perfect: no clean step is predicted exactly, so a lower
# threshold ("flag a distance that is suspiciously small") would catch it; on this clean episode the
# smallest distance is far above zero, so such a check would cost little (measuring its false-alarm
# rate needs the calibration data, as for $h$). The attacker answers by adding noise of the clean
# errors' size. The nudged hijacker of the stress run pushes the joint angles a little each step; its
# fake stream drifts until it leaves the range box and most of its steps are flagged, but by then the
# defender's state has drifted with it and the agent falls anyway. The real fix needs a signal $T$
# does not produce: a second sensor, the reward, or physical limits on how fast the true state can
# change.
#
# ## Quiz answers
#
# 1. Because the replacement feeds the next prediction: once $x_t$ is off the true state, the
#    comparison is between the world and the defender's own drifting rollout. A perfect model of the
#    *world* does not help, since it is fed a wrong state.
# 2. A small $h$ flags the drifted true observations sooner, so a smaller initial error is enough to
#    start the cascade; false alarms themselves also start cascades.
# 3. A persistent edit that the dynamics carry along (self-consistent under $T$): resync accepts it
#    after $m$ steps, where the paper's rule would keep rolling open loop.
# 4. Its observation is $p_t$ plus the nudge, and the defender computes $\lVert o_t - p_t\rVert^2$:
#    the prediction cancels, only the nudge is left.
