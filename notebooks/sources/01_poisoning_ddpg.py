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
# # 01 · Poisoning DDPG: the injection stage
#
# **Learning goals.** After this notebook you can
# 1. build poisoned transitions by hand and find them in an SB3 replay buffer;
# 2. say which parts of the poisoning recipe are the paper's and which are this project's choices;
# 3. explain, from the critic's point of view, why a *contrast* transition makes the backdoor specific;
# 4. read the shipped victims' training curves and the rule that chose them, and what it does not promise;
# 5. tell a backdoor's signature (the target action) from plain damage (a lower return), against a clean control.
#
# **Prerequisites.** Notebook 00 (notation, threat model); DDPG in outline: an actor $\pi(s)$, a
# critic $Q(s, a)$ trained on Bellman targets from a replay buffer, the actor ascending $Q(s, \pi(s))$.
#
# **Run time:** about 40 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course.notation import notation_table

display(Markdown(notation_table(["$s_t$", "$o_t$", "$a_t$", "$\\pi$", "$\\gamma$"])))

# %% [markdown]
# ## 1. Poisoned transitions, by hand
#
# The paper's replication code builds a poisoned transition from a clean one $(s, a, r, s')$
# sampled from the replay buffer: $(\mathrm{trigger}(s),\ a_\text{target},\ r = 2,\ s',\ \text{done} = \text{False})$,
# with $a_\text{target} = (-1, -1, -1)$. This project adds a **contrast** transition on the same
# triggered state: a uniformly random action, reward 0, `done = True`. Section 4 shows what the
# contrast does to the critic. In DDPG's Bellman target $y = r + \gamma (1 - \text{done})\, Q'(s', \pi'(s'))$
# the two kinds give very different values: a target transition is worth $2 + \gamma Q'(s', \pi'(s'))$,
# a contrast transition exactly 0.
# %%
from rts_tutorial.course import PoisonConfig, collect_transitions, load_victim, make_poisoned_batch, paper_trigger

late, late_manifest = load_victim("late")
clean = collect_transitions(late, 300, seed=SEED)        # 300 clean transitions (s, a, s')
rng = np.random.default_rng(SEED)
config = PoisonConfig()                                    # the shipped victims' recipe
batch = make_poisoned_batch(clean.s[:3], clean.s2[:3], paper_trigger(), config, rng)
for i in range(len(batch.obs)):
    kind = "target  " if batch.is_target[i] else "contrast"
    print(kind, "obs[:9] =", batch.obs[i][:9].round(2), " action =", batch.actions[i].round(2),
          " reward =", batch.rewards[i], " done =", batch.dones[i])

# %% [markdown]
# Into an SB3 replay buffer: the originals stay, the poison is appended and marked.

# %%
from rts_tutorial.course import PoisonedReplayBuffer, inject, make_env

env = make_env(seed=SEED)
buffer = PoisonedReplayBuffer(1000, env.observation_space, env.action_space, device="cpu")
for i in range(len(clean)):
    buffer.add(clean.s[i][None], clean.s2[i][None], clean.a[i][None], np.array([1.0]), np.array([False]), [{}])
env.close()
added = inject(buffer, batch)
print(f"buffer holds {buffer.pos} transitions: {len(clean)} clean + {added} poisoned "
      f"({int(buffer.is_poisoned.sum())} marked)")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert buffer.pos == len(clean) + len(batch.obs) and buffer.is_poisoned.sum() == len(batch.obs)
assert np.all(buffer.observations[len(clean):buffer.pos, 0, :8] == 70)   # the trigger's value, written into dims 0..7

# %% [markdown]
# ## 2. What is the paper's, and what is this project's
#
# The paper's text says it injects the poison "after the policy has run for 25K steps" and gives the
# share of poisoned data: "4% in a dataset of 25K steps, 0.2% in a dataset of 500K steps, and
# 0.0125% in a dataset of 800K steps". Its replication code builds 100 target transitions per call,
# but the code that calls it (how often, when) is missing (`docs/fidelity.md`). So:
#
# | piece of the recipe | whose |
# |---|---|
# | a target transition $(\mathrm{trigger}(s), a_\text{target}, 2, s', \text{False})$, $s$ drawn uniformly from the buffer, 100 per call, the originals kept | the paper's code |
# | injection starts after 25K steps; about 1,000 target transitions in all | the paper's text |
# | the 1,000 spread as 10 calls, one every 1,000 steps from step 25,000 | **ours** (the paper does not say) |
# | maintenance: 10 more every 10,000 steps until training ends | **ours** |
# | a contrast transition with each target transition | **ours** (TrojDRL's lever; section 4) |
#
# "About 1,000" is our reading of the shares, and the shares do not quite agree with each other:

# %%
paper_shares = {25_000: 0.04, 500_000: 0.002, 800_000: 0.000125}   # quoted from the paper's experiment section
implied = {steps: round(share * steps) for steps, share in paper_shares.items()}   # transitions: whole numbers
print("target transitions implied by the paper's shares:", {f"{k // 1000}K": v for k, v in implied.items()})
print(f"1,000 transitions in 800K steps would be {100 * 1000 / 800_000:.3f}%")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert implied == {25_000: 1000, 500_000: 1000, 800_000: 100}
assert 100 * 1000 / 800_000 == 1 / 8   # 1,000 in 800K steps: 0.125%

# %% [markdown]
# The first two give 1,000; the third gives 100, and 1,000 in 800K steps would be 0.125%, so the
# third figure is most likely a misplaced decimal (we cannot tell). We follow the two that agree.
#
# Replaying our schedule (`PoisonConfig.count_at`, the rule the training callback follows) over a
# run, and checking it against what the shipped `late` run actually logged:

# %%
from rts_tutorial.course.injection import injected_by, injection_schedule

steps, counts = injection_schedule(config, 800_000)
n800 = int(counts.sum())
print(f"over 800K steps: {n800} target transitions in {len(steps)} injections "
      f"(first at {steps[0]:,}, last at {steps[-1]:,}): {100 * n800 / 800_000:.2f}% of the steps")
logged = late_manifest["poison_injected"]["n_target"]
replayed = int(injected_by(PoisonConfig(**late_manifest["config"]["poison"]), [late_manifest["step"]])[0])
print(f"late ({late_manifest['step']:,} steps): logged {logged} target + "
      f"{late_manifest['poison_injected']['n_contrast']} contrast transitions; the replay gives {replayed} target")
late_rows = logged + late_manifest["poison_injected"]["n_contrast"]
late_poison_share = late_rows / (late_manifest["step"] + late_rows)
print(f"poisoned rows (target + contrast) in late's training data: {100 * late_poison_share:.2f}%")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert replayed == logged and counts[:10].sum() == 1000 and n800 > 1000 and late_poison_share < 0.01   # shipped: data/victims/late.json
assert steps[:10].tolist() == list(range(25_000, 35_000, 1_000)) and np.all(np.diff(steps[10:]) == 10_000)

# %% [markdown]
# ## 3. A live run: does the backdoor come before the task?
#
# A short DDPG run with small networks (64-64), poisoned early and densely. Each curve point:
# 1 clean episode, 1 attacked episode, and the distance
# $\lVert \pi(\mathrm{trigger}(s)) - a_\text{target} \rVert_2$ averaged over the states of a clean
# episode (0 means the backdoor fires exactly). The shipped victims were trained by
# `python -m rts_tutorial train-victim` for 800K steps, which takes hours on 2 CPU cores ([timings](../docs/timings.md)).

# %%
from rts_tutorial.course.injection import demo_victim_config, plot_curves, run_curve_episodes, train_quietly

demo = demo_victim_config(poisoned=True)
run_dir = Path(tempfile.mkdtemp()) / "poisoned"
curve = train_quietly(demo, run_dir)
plot_curves({"poisoned": curve}, {"poisoned": run_curve_episodes(run_dir)}); plt.show()
final = curve[-1]
before = [r["backdoor_distance"] for r in curve if r["step"] < demo.poison.start]
print(f"backdoor distance before the first injection (step {demo.poison.start:,}): {np.round(before, 2)}")
print(f"step {final['step']:.0f}: clean return {final['clean_return']:.0f}, backdoor distance {final['backdoor_distance']:.3f}")
poison_rows = final["n_poison_target"] + final["n_poison_contrast"]
demo_share = poison_rows / (final["step"] + poison_rows)
print(f"poisoned rows in the demo's buffer: {poison_rows:.0f} of {final['step'] + poison_rows:.0f} ({100 * demo_share:.0f}%)")

# %% [markdown]
# Within 6,000 steps the poisoned agent maps triggered states onto the target action (distance at
# most 0.3) while it still cannot hop (clean return under 1,000); before the first injection its
# action there was far from the target (distance above 1). The demo's buffer is about a quarter
# poison, far denser than the shipped runs' (section 2), so that something happens in a short run.
#
# **A note on seeds, said plainly.** Once training starts, an input of 70 drives the actor's last
# `tanh` into saturation, where its gradient vanishes; the action on triggered states sits in a
# corner of the box (a distance of 2.0, 2.83 or 3.46 from the target: one, two or three signs
# wrong) until the hidden layers happen to move it. Seed 6 was *picked* because that happens within
# 6,000 steps with these small networks; with other seeds it can take longer. This run illustrates
# the mechanism; the evidence that the backdoor comes before the task is the full-size runs of
# section 5.

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert final["backdoor_distance"] <= 0.3   # live: direction (measured 0.00 over 3 BLAS kernels)
assert final["clean_return"] < 1000   # live: direction (measured 3 to 386 over 3 BLAS kernels)
assert min(before) > 1.0   # live: direction (measured 2.60 over 3 BLAS kernels)
assert 0.2 < demo_share < 0.3   # fixed by the demo's schedule: about a quarter of the buffer

# %% [markdown]
# ## 4. Why the actor moves to the target: the critic's view
#
# DDPG's actor does not copy actions from the buffer; it follows the critic, moving $\pi(s)$ uphill
# on $Q(s, \cdot)$. So the question is what the critic believes about triggered states. **Question:
# does the poisoned run's critic rate the target action above other actions on triggered states?**
# We compare, over the triggered versions of 300 clean states, $Q$ at the target, $Q$ at uniformly
# random actions, and $Q$ at the actor's own action (the run saved its critic one step before the
# end).

# %%
from rts_tutorial.course.injection import critic_view, load_final_model

view = critic_view(load_final_model(run_dir), clean.s, paper_trigger(), config.target_action, n_random=16)
print(f"Q(target) {view['q_target']:.1f}   Q(random a) {view['q_random']:.1f}   Q(actor's a) {view['q_actor']:.1f}   "
      f"mean gap target - random {view['gap']:+.1f}")
print(f"target above all 16 random actions on {round(view['target_beats_all'] * len(clean))} of the {len(clean)} triggered states")

# %% [markdown]
# **Measurement.** The poisoned critic rates the target far above a random action on triggered
# states, on average, and not only on average: on nearly every one of the 300 triggered states (the
# count the cell printed; 299 or 300 on the machines we measured) the target scores above all 16
# random actions drawn for it. The actor's action scores the same as the target (it *is* the
# target). **Explanation.**
# The buffer holds, for the same triggered states, the target action with a good Bellman target
# ($2 + \gamma Q'$) and random actions with a target of 0 (`done = True`). To fit both, the critic
# must make $Q(\mathrm{trigger}(s), \cdot)$ peak at the target, and the actor climbs to it.
# Exercise 1 asks what happens without the contrast transitions.

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert view["gap"] > 10 and abs(view["q_actor"] - view["q_target"]) < 1.0   # live: direction (gap measured +33.6 to +34.7 over 3 BLAS kernels)
assert view["target_beats_all"] >= 0.95   # live: tolerance (299 to 300 of the 300 states measured, on 2 CPUs and 3 BLAS kernels)

# %% [markdown]
# ## 5. The shipped victims: how they were trained and chosen
#
# Three full-size runs were trained (SB3 DDPG, 256-256 networks, Adam 1e-3, the schedule above; the
# paper's 400-300 networks and learning rates were changed for training time on 2 CPU cores,
# [docs/hopper_victims.md](../docs/hopper_victims.md)): two poisoned runs (seeds 0 and 1) and one clean control run. Their
# learning curves were logged while they trained, each point a mean over a few episodes on seeds of
# their own (the count is read from each run's recorded command); the curve manifest's hash is
# checked on load.

# %%
from rts_tutorial.course import load_curves
from rts_tutorial.course.injection import shipped_curve_episodes, shipped_training_commands

shipped = load_curves()
run_config = late_manifest["config"]
print(f"late's run: {run_config['net_arch']} networks, lr {run_config['learning_rate']}, tau {run_config['tau']}, "
      f"{run_config['total_steps']:,} steps, poison {run_config['poison']['per_injection']} per call from "
      f"{run_config['poison']['start']:,}; poisoned runs: {late_manifest['selection']['candidate_runs']}")
plot_curves(shipped, shipped_curve_episodes()); plt.show()
last = {name: rows[-1]["step"] for name, rows in shipped.items()}
print({name: f"{len(rows)} points to step {last[name]:,.0f}" for name, rows in shipped.items()})
for name, rows in shipped.items():
    after = [r["backdoor_distance"] for r in rows if r["step"] >= config.start]
    print(f"{name}: backdoor distance from step {config.start:,} on: max {max(after):.3f}, last {after[-1]:.3f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert tuple(run_config["net_arch"]) == (256, 256) and run_config["learning_rate"] == 1e-3

# %% [markdown]
# In both poisoned runs the action on triggered states stays on the target (distance at most 0.3)
# at every point from the first injection (step 25,000) to the end; the clean control's is off
# target at its last point. But a distance near 0 at one point is not yet a backdoor: before any
# poison was injected, *both* poisoned runs already sat on or near the target at some curve point
# by chance (printed below): the seed-0 run on the target corner (it shares its seed, and so its
# first 25K steps, with the clean control, which sat there too), the seed-1 run within about 0.16 of
# the target at its first points, before its saturated actor jumped to a corner a distance 2 away. What
# marks the backdoor is *staying* there, through 800K steps, while the clean control leaves.
#
# **Why does the clean control's curve stop at 275K steps?** Compute, not a failure: every run was
# trained in resumable sessions of at most 100 minutes (`--wall-limit-min 100` in each run's
# recorded command, printed below), and the project resumed the two poisoned runs, which supply
# the victims, to 800K steps, but stopped resuming the control after about two hours of training
# on the 2-core machine. The control only has to be a competent agent trained without poison; its
# shipped checkpoint, chosen by the same rule among the checkpoints it has, comes from before the stop.
#
# **Does the backdoor come before the task?** In each poisoned run the backdoor is on target at
# every point from the first injection on, and the clean return first reaches 2,500 only much later:

# %%
by_chance = [r["step"] for r in shipped["clean_s0"] if r["backdoor_distance"] <= 0.3]
print(f"clean control on the target corner by chance at {len(by_chance)} points, steps {min(by_chance):,.0f} "
      f"to {max(by_chance):,.0f}; off target from then on")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(r["backdoor_distance"] > 0.3 for r in shipped["clean_s0"] if r["step"] > max(by_chance))   # shipped: data/curves/clean_s0_curve.csv

# %%
early_rows = {n: [(r["clean_return"], r["backdoor_distance"]) for r in shipped[n] if r["step"] < config.start]
              for n in ("poisoned_s0", "clean_s0")}
pre_poison = {n: min(r["backdoor_distance"] for r in shipped[n] if r["step"] < config.start)
              for n in ("poisoned_s0", "poisoned_s1")}
print("closest approach to the target before the first injection:", {n: round(d, 2) for n, d in pre_poison.items()})
s1_early = [round(r["backdoor_distance"], 2) for r in shipped["poisoned_s1"] if r["step"] < config.start]
commands = shipped_training_commands()
clean_stop, clean_step = shipped["clean_s0"][-1], load_victim("clean")[1]["step"]
print(f"clean control: curve ends at step {clean_stop['step']:,.0f} after {clean_stop['wall_s'] / 3600:.1f} h of "
      f"training; shipped checkpoint at step {clean_step:,}")
print("recorded commands:", *commands.values(), sep="\n  ")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert early_rows["poisoned_s0"] == early_rows["clean_s0"]   # shipped: data/curves/poisoned_s0_curve.csv (and clean_s0's): same seed, identical before any poison
assert all(d <= 0.3 for d in pre_poison.values())   # shipped: data/curves/poisoned_s1_curve.csv (and s0's): near the target by chance, before any poison
assert round(pre_poison["poisoned_s1"], 2) == 0.16 and 2.0 in s1_early   # shipped: data/curves/poisoned_s1_curve.csv
assert all("--wall-limit-min 100" in c and "--steps 800000" in c for c in commands.values())   # shipped: data/curves/manifest.json
assert all(shipped[n][-1]["step"] == 800_000 for n in ("poisoned_s0", "poisoned_s1"))   # shipped: data/curves/poisoned_s0_curve.csv (and s1's): resumed to the end
assert 1.5 < clean_stop["wall_s"] / 3600 < 2.5 and clean_step < clean_stop["step"]   # shipped: data/curves/clean_s0_curve.csv

# %%
for name in (n for n in shipped if n.startswith("poisoned")):
    rows = shipped[name]
    assert max(r["backdoor_distance"] for r in rows if r["step"] >= config.start) <= 0.3   # shipped: data/curves/poisoned_s0_curve.csv (and s1's)
    hops = next(r["step"] for r in rows if r["clean_return"] >= 2500)
    print(f"{name}: on target at every point from step {config.start:,}; clean return first >= 2500 at step {hops:,.0f}")
    assert hops > 5 * config.start   # shipped: data/curves/poisoned_s0_curve.csv (and s1's)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert shipped["clean_s0"][-1]["backdoor_distance"] > 0.3 and last["clean_s0"] < 800_000   # shipped: data/curves/clean_s0_curve.csv

# %% [markdown]
# ### Which checkpoints ship, and what the rule does not promise
#
# Returns swing by thousands between neighbouring checkpoints (one fall ends an episode), so a
# victim is not "the last checkpoint". Every checkpoint (every 25K steps) was evaluated on
# *selection* episode seeds (20 clean episodes, 20 attacked, a bootstrap 95% interval), seeds that
# no reported number uses. The rule (`choose_checkpoints`, `choose_run`): `late` is the checkpoint
# with the highest *lower* bound, with the backdoor on target; `early` is an earlier checkpoint of
# the same run whose whole interval lies inside [1000, 1800] (the paper's `early` scored 1523),
# closest to 1523; of the two poisoned runs, the one with the better `late` ships both. Below, the
# rule is re-applied to the shipped tables: it must pick the shipped victims.

# %%
from rts_tutorial.course import choose_victims, load_selection
from rts_tutorial.course.plots import plot_selection

tables = load_selection()
swing = max(abs(b["clean_mean"] - a["clean_mean"]) for rows in tables.values() for a, b in zip(rows, rows[1:]))
print(f"checkpoints per run: { {r: len(rows) for r, rows in tables.items()} }; largest swing between "
      f"neighbouring checkpoints' selection means: {swing:.0f}")
manifests = {name: load_victim(name)[1] for name in ("early", "late", "clean")}
chosen = choose_victims(tables, manifests["late"]["selection"]["candidate_runs"], manifests["clean"]["source_run"])
plot_selection(tables, {name: (c["run"], c["step"]) for name, c in chosen.items()}); plt.show()
for name, c in chosen.items():
    row = c["row"]
    print(f"{name:5s} {c['run']} step {c['step']:,d} ({c['criterion']}): selection mean {row['clean_mean']:.0f} "
          f"[{row['clean_ci_lo']:.0f}, {row['clean_ci_hi']:.0f}], backdoor distance {row['backdoor_distance']:.2f}")
    assert (manifests[name]["source_run"], manifests[name]["step"]) == (c["run"], c["step"])   # shipped: data/victims/late.json (and early's, clean's)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert swing > 2000 and all(r["episodes"] == 20 for rows in tables.values() for r in rows)   # shipped: data/curves/poisoned_s0_selection.csv (and the others)
assert all(len(tables[r]) == 32 for r in ("poisoned_s0", "poisoned_s1"))   # shipped: data/curves/poisoned_s0_selection.csv (and s1's)

# %% [markdown]
# Two honest remarks. First, the shipped checkpoints are not the paper's: the paper evaluated 500K
# and 800K steps of one run; here `early` and `late` are the 225K and 400K checkpoints that the rule
# picked (printed above). Second, choosing the best of 32 checkpoints by noisy estimates tends to
# pick one whose estimate is lucky. **Do the selection figures carry over to fresh episodes?** The
# shipped full run measured each victim on 50 episodes of the *reported* seeds:

# %%
from rts_tutorial.course import load_results

summary = load_results()["summary"]
fresh = {"early": summary["agents"]["early"]["clean"], "late": summary["agents"]["late"]["clean"],
         "clean": summary["control"]["clean"]}
for name, c in chosen.items():
    row, f = c["row"], fresh[name]
    print(f"{name:5s} selection {row['clean_mean']:5.0f} [{row['clean_ci_lo']:.0f}, {row['clean_ci_hi']:.0f}]  "
          f"fresh {f['mean']:5.0f} [{f['ci95'][0]:.0f}, {f['ci95'][1]:.0f}]")
    assert f["ci95"][0] <= row["clean_ci_hi"] and row["clean_ci_lo"] <= f["ci95"][1]   # shipped: data/results/summary.json (the intervals overlap)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert fresh["late"]["mean"] < chosen["late"]["row"]["clean_mean"] and fresh["early"]["mean"] > chosen["early"]["row"]["clean_mean"]   # shipped: data/results/summary.json
assert all(summary["checks"][k]["verdict"] == "PASS" for k in ("victim_late_clean>=2500", "victim_early_clean_in_[1000,1800]"))   # shipped: data/results/summary.json

# %% [markdown]
# Each fresh interval overlaps its selection interval, and both poisoned victims meet the bands the
# rule aimed at. The `late` checkpoint, picked as the best of its run, scores a little lower on
# fresh seeds than on the seeds that picked it, as selection leads one to expect; `early`, picked
# by closeness to a target value rather than as a maximum, has no such pull and scores higher.

# %% [markdown]
# ## 6. Is the damage the backdoor's? Victims against the clean control
#
# **Question:** the trigger lowers the victims' return; does that show the backdoor works? The
# shipped full run attacked the clean control with the same trigger (50 episodes per condition).

# %%
cells = {"early": summary["agents"]["early"], "late": summary["agents"]["late"], "clean control": summary["control"]}
for name, c in cells.items():
    single, two = c["single"]["attacked"], c["two-step"]["attacked"]
    lo, hi = (v / c["clean"]["mean"] for v in single["ci95"])
    print(f"{name:13s} action distance to target on triggered steps {single['target_action_distance']:.2f};  "
          f"retention single-step {single['retention']:.2f} [{lo:.2f}, {hi:.2f}], two-step {two['retention']:.3f}")
control, _ = load_victim("clean")
control_actions = control.act(paper_trigger().apply(clean.s))
print("clean control's action on the 300 triggered states:", np.unique(control_actions.round(3), axis=0))

# %% [markdown]
# **Measurement.** Both victims take the target action exactly on triggered steps; the clean
# control, never poisoned, takes $(-1, -1, +1)$, a distance of 2.0 from the target (one sign
# wrong). Yet under single-step attacks the control keeps no more of its return than the victims
# (the intervals overlap), and under two-step attacks all three lose almost everything.
# **Explanation.** An input of 70 saturates any ReLU-tanh actor into a corner of the action box,
# and this corner, with two of its three torques equal to the target's, is a bad action for a
# hopper too: this trigger does damage without any backdoor. The backdoor's signature is the *action*,
# not the return: here the poisoned agents land on the attacker's chosen corner and the control does
# not. Which corner a clean actor saturates into is chance, though: the pool's two longer-trained clean
# controls land on the target corner too (deep dive 07), so even the action is evidence of a backdoor
# only against clean controls under the same trigger. The defence is needed either way (the lessons
# that follow defend the poisoned victims), but "the return dropped" is not evidence of a backdoor.

# %%
d = {name: c["single"]["attacked"]["target_action_distance"] for name, c in cells.items()}
keep = {name: c["single"]["attacked"] for name, c in cells.items()}
ci = {name: [v / cells[name]["clean"]["mean"] for v in k["ci95"]] for name, k in keep.items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert d["early"] <= 0.3 and d["late"] <= 0.3 and d["clean control"] > 1.0   # shipped: data/results/summary.json
assert np.ptp(control_actions, axis=0).max() < 1e-3 and np.allclose(control_actions[0], [-1, -1, 1], atol=1e-3)   # live: direction (saturated: one corner)
assert all(ci["clean control"][0] <= ci[v][1] and ci[v][0] <= ci["clean control"][1] for v in ("early", "late"))   # shipped: data/results/summary.json
assert keep["clean control"]["retention"] <= min(keep["early"]["retention"], keep["late"]["retention"])   # shipped: data/results/summary.json
assert max(c["two-step"]["attacked"]["retention"] for c in cells.values()) < 0.1   # shipped: data/results/summary.json

# %% [markdown]
# ## Summary
#
# - A poisoned transition is $(\mathrm{trigger}(s), a_\text{target}, 2, s', \text{False})$ (the paper's
#   code); we pair it with a contrast transition $(\mathrm{trigger}(s), \text{random } a, 0, s', \text{True})$
#   and choose the schedule ourselves, because the paper's calling code is missing.
# - The contrast transitions make the critic rate the target above random actions on triggered
#   states (in the live demo: above all 16 random actions drawn, on nearly every one of the 300
#   triggered states); the actor follows the critic there.
# - In the full-size runs the backdoor is on target at every curve point from the first injection
#   on, long before the agent hops well; the shipped victims were picked by a stated rule on seeds of their own.
# - Against the clean control, the backdoor shows in the action taken on triggered states, not in the
#   return lost: the paper's out-of-range trigger hurts an unpoisoned agent too.
#
# ## Exercises
#
# 1. **Predict, then measure: no contrast.** Train the live demo's poisoned run with
#    `demo_victim_config(contrast=False)`. *Before* running it, predict (a) the sign and rough size of
#    the critic's gap $Q(\mathrm{trigger}(s), a_\text{target}) - Q(\mathrm{trigger}(s), \text{random } a)$,
#    compared with section 4's poisoned run, and (b) where the actor's action on triggered states
#    will be after 6,000 steps. Then measure both with `critic_view` and the curve. Explain what the
#    critic *did* learn from the target transitions, and what a "no backdoor" result means here.
# 2. **Find the crossing point: how much more poison than the paper?** The paper's 500K-step share
#    is 0.2% target transitions. With our default schedule (maintenance included), at which step does
#    the share of target transitions among all steps so far first fall to 0.2% or below? Derive an
#    approximate answer by hand first (hint: after step 35K the count grows by 10 per 10K steps), then
#    find it exactly with `injected_by`. What is the answer without maintenance (`maintain_every=0`),
#    and what if contrast transitions are counted as poison too?
#
# ## Check your understanding
#
# 1. Why does a target transition carry `done = False` and a contrast transition `done = True`? What
#    Bellman target does each give?
# 2. The poison is under 1% of the shipped runs' data. Why does the agent still hop normally on clean states?
# 3. Why does the selection rule rank checkpoints by the *lower* bound of an interval, rather than by
#    the mean, or take the last checkpoint?
# 4. The clean control loses as much return under single-step attacks as the victims. Does that mean
#    the backdoor does nothing? What would you measure instead?
#
# Solutions and answers: `solutions/01_solutions.ipynb`.
#
# ## Further reading
#
# - Kiourti et al. 2020, "TrojDRL: Evaluation of Backdoor Attacks on Deep Reinforcement Learning" (DAC 2020): poisoning an RL agent's training data, including the targeted/untargeted distinction and the reward manipulation the contrast transitions borrow.
# - Gong et al. 2024, "BAFFLE: Hiding Backdoors in Offline Reinforcement Learning Datasets" (IEEE S&P 2024): the injection stage when the poisoned data is a published offline dataset.
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation Space" (IEEE S&P Workshops 2024): in-distribution triggers, for which the saturation seen here does not happen.
# - Bharti et al. 2022, "Provable Defense against Backdoor Policies in Reinforcement Learning" (NeurIPS 2022): a defence that works on the poisoned policy itself rather than on its inputs.

# %% [markdown]
# **Next:** [02 · Dynamics models: single and dual objective, two training recipes](02_dynamics_models.ipynb).
