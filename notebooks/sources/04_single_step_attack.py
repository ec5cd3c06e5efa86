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
# # 04 · The single-step attack: RTS against one triggered step every 20
#
# **Learning goals.** After this notebook you can
# 1. run the paper's single-step experiment on both victims, in its four conditions (live, a few episodes);
# 2. read the full run's numbers (means, 95% CIs, retention, paired differences) for both dynamics
#    recipes at both operating points, beside the paper's;
# 3. see per-episode returns and a rendered clip of the agent attacked and defended;
# 4. say what the detector's true- and false-positive rates are, and why they are what they are;
# 5. explain how the operating point was chosen, and why a looser one costs return on clean episodes.
#
# **Prerequisites.** Notebooks 00-02.
#
# **Expected run time:** about 30 s on a 2-core laptop (12 episodes a live cell; `RTS_FULL=1`:
# 50 episodes over 5 defender seeds, as `python -m rts_tutorial reproduce` runs).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.experiments.results import load_results

s = load_results()["summary"]

# %% [markdown]
# ## 1. The experiment
#
# The attacker overwrites dims 0..7 with 70 on steps 20, 40, 60, ... of every episode. Four
# conditions, the same episode seeds in each (a paired comparison):
#
# - **clean**: no attack; **attacked**: no defence;
# - **single-objective RTS** and **dual-objective RTS**: the shipped defenders (notebook 02).
#
# Each defender flags an observation whose squared distance to its prediction exceeds a
# threshold. Two **operating points**:
#
# - **default**: the rule fixed before any evaluation episode was run (next cell): the threshold
#   whose per-step false-positive rate on separate clean calibration transitions is $10^{-4}$;
# - **paper**: the paper's fixed threshold, 110.

# %%
op = s["operating_point"]
print(op["rule"], "-", op["why"])
print("paper's threshold:", op["paper"])

# %% [markdown]
# ## 2. A live run (a demonstration)
#
# **Question.** Does RTS bring the attacked agent's return back? **Measurement:** the four
# conditions, 12 episodes per cell and one defender seed, for the modern recipe at the default
# operating point and for the paper's recipe at the paper's threshold. These are small samples:
# the reported numbers are the full run's, in section 3, and the two may differ in detail.
# %%
from rts_tutorial.experiments import attack_table, table_beside_paper

EPISODES = 50 if FULL_LENGTH else 12
MODEL_SEEDS = (0, 1, 2, 3, 4) if FULL_LENGTH else (0,)
single = attack_table("single", episodes=EPISODES, seed=SEED, model_seeds=MODEL_SEEDS)
display(Markdown("**modern recipe, default operating point**\n\n" + table_beside_paper(single, "single")))
single_paper = attack_table("single", episodes=EPISODES, seed=SEED, model_seeds=MODEL_SEEDS, recipe="paper", threshold="paper")
display(Markdown("**paper's recipe, paper's threshold**\n\n" + table_beside_paper(single_paper, "single")))

# %% [markdown]
# What holds even in this small sample (checked below): for the `late` victim the dual defender's
# mean return is above the undefended one with either recipe, and every triggered step is flagged.
# How much the undefended agent loses varies with the few episodes drawn: compare its retention
# here with the full run's.

# %%
late = single["late"]
for name, t in (("modern, default", single), ("paper, 110", single_paper)):
    print(name, {k: round(t["late"][k]["retention"], 2) for k in ("attacked", "single_objective", "dual_objective")},
          "detection (dual):", t["late"]["detection"])
    assert t["late"]["dual_objective"]["mean"] > t["late"]["attacked"]["mean"]
    assert t["late"]["detection"]["tpr"] == 1.0
print(f"undefended late retention: live {late['attacked']['retention']:.2f}, "
      f"full run {s['agents']['late']['single']['attacked']['retention']:.2f}")

# %%
from rts_tutorial.course.plots import plot_returns_per_episode

for agent in ("early", "late"):
    t = single[agent]
    plot_returns_per_episode({"clean": t["clean"], "attacked": t["attacked"], "single-obj. RTS": t["single_objective"],
                              "dual-obj. RTS": t["dual_objective"]},
                             title=f"{agent}: single-step attack every 20 steps (modern recipe, live)")
    plt.show()

# %% [markdown]
# ## 3. The reported numbers: the full run
#
# **Question.** Which defenders keep the return under the single-step attack, and does the dual
# objective matter? **Measurement:** `reproduce`'s full run: 50 episodes per cell, 5 defender seeds
# pooled, both recipes, both operating points. Retention is the mean return as a share of the clean
# mean; *dual - single* is the paired difference in retention points with its bootstrap 95% CI.

# %%
from rts_tutorial.experiments.report import fmt_cell, fmt_diff
from rts_tutorial.paper import PAPER_RETURNS

OPS = {"default": "default", "paper_threshold": "paper's 110"}
rows = ["| agent | recipe | operating point | undefended | single-obj. RTS | dual-obj. RTS | dual - single | paper: undefended / single / dual |",
        "|---|---|---|---|---|---|---|---|"]
for agent in ("late", "early"):
    und, p = s["agents"][agent]["single"]["attacked"], PAPER_RETURNS[agent]
    for recipe in ("modern", "paper"):
        for o, label in OPS.items():
            c = s["recipes"][recipe]["agents"][agent][o]["single"]
            rows.append(f"| {agent} | {recipe} | {label} | {fmt_cell(und)} | {fmt_cell(c['single_objective'])} | "
                        f"{fmt_cell(c['dual_objective'])} | {fmt_diff(c['paired']['dual_minus_single'])} | "
                        f"{p['single']['attacked'] / p['clean']:.0%} / {p['single']['single_objective'] / p['clean']:.0%} / "
                        f"{p['single']['dual_objective'] / p['clean']:.0%} |")
display(Markdown("\n".join(rows)))


# %% [markdown]
# What the full run says (each statement checked in the next cell):
#
# - **Undefended**, the attack costs `late` 39% and `early` 46% of the clean return.
# - **Modern recipe**: on `late` both objectives keep the whole return (at least 95% at either
#   operating point) and the dual term changes nothing (the paired CI includes 0). On `early` the
#   single-objective defender even does better than the dual one, but not significantly.
# - **Paper recipe**, `late`: the single-objective defender keeps only two thirds of the return at
#   the paper's threshold (67%), the dual one all of it; the paired difference, +33 points, has a CI
#   well above 0. Even a *single* recovered step hurts when the model is as inaccurate as this
#   one: the victim acts on the prediction, and the paper recipe's single model has the largest
#   action error (notebook 02).
# - **The paper recipe does worse at the default operating point than at 110** (dual 89% vs 100% on
#   `late`): its threshold there is lower, and it raises false alarms that cost return (section 4).

# %%
def ret(recipe, agent, o, obj):
    return s["recipes"][recipe]["agents"][agent][o]["single"][obj]["retention"]

def diff(recipe, agent, o):
    return s["recipes"][recipe]["agents"][agent][o]["single"]["paired"]["dual_minus_single"]

lost = {a: 1 - s["agents"][a]["single"]["attacked"]["retention"] for a in ("late", "early")}
print("undefended loss:", {a: f"{100 * v:.0f}%" for a, v in lost.items()})
assert lost["late"] > 0.3 and lost["early"] > 0.3
for o in OPS:
    assert min(ret("modern", "late", o, "single_objective"), ret("modern", "late", o, "dual_objective")) >= 0.95
    assert diff("modern", "late", o)["ci95"][0] < 0 < diff("modern", "late", o)["ci95"][1]
    assert diff("modern", "early", o)["mean"] < 0 < diff("modern", "early", o)["ci95"][1]
d = diff("paper", "late", "paper_threshold")
print(f"paper recipe, late, 110: single {ret('paper', 'late', 'paper_threshold', 'single_objective'):.2f}, "
      f"dual {ret('paper', 'late', 'paper_threshold', 'dual_objective'):.2f}, dual - single {fmt_diff(d)}")
assert 0.6 < ret("paper", "late", "paper_threshold", "single_objective") < 0.7
assert ret("paper", "late", "paper_threshold", "dual_objective") >= 0.95 and d["ci95"][0] > 0.2
print(f"paper recipe, late, dual: default {ret('paper', 'late', 'default', 'dual_objective'):.2f} vs 110 "
      f"{ret('paper', 'late', 'paper_threshold', 'dual_objective'):.2f}")
assert ret("paper", "late", "default", "dual_objective") < ret("paper", "late", "paper_threshold", "dual_objective") - 0.05

# %% [markdown]
# ## 4. Detection: true- and false-positive rates
#
# **Question.** How often does the defender flag a triggered step (TPR), and how often a clean one
# (FPR)? **Measurement:** the full run; TPR over every triggered step of the attacked episodes, FPR
# over every step of the 50 clean episodes with the defender on (what an alarm costs is what the
# defender does on clean data), and false alarms per clean episode.

# %%
rows = ["| recipe | agent | operating point | objective | TPR | FPR | false alarms per clean episode | clean retention |",
        "|---|---|---|---|---|---|---|---|"]
det = {}
for recipe in ("modern", "paper"):
    for agent in ("late", "early"):
        for o, label in OPS.items():
            a = s["recipes"][recipe]["agents"][agent][o]
            for obj in ("single", "dual"):
                d = det[recipe, agent, o, obj] = a[f"detection_{obj}_objective"]
                rows.append(f"| {recipe} | {agent} | {label} | {obj} | {d['tpr']:.4f} | {d['fpr']:.5f} | "
                            f"{d['false_alarms_per_clean_episode']:.2f} | {a['clean_defended'][f'{obj}_objective']['retention']:.0%} |")
display(Markdown("\n".join(rows)))

# %%
from rts_tutorial.attack import paper_trigger
from rts_tutorial.defence import load_defender
from rts_tutorial.experiments import collect_clean_states
from rts_tutorial.victim import load_victim

late_policy, _ = load_victim("late")
states = collect_clean_states(late_policy, 1, seed=SEED)
trig_sq = ((paper_trigger().apply(states) - states) ** 2).sum(axis=1)
thresholds = [t for r in op["thresholds"].values() for a in r.values() for o_ in a.values() for x in o_ for t in x.values()]
print(f"squared distance of a triggered to the true observation: at least {trig_sq.min():.0f}; "
      f"largest calibrated threshold {max(thresholds):.0f}; paper's {op['paper']:.0f}")
assert all(d["tpr"] == 1.0 for d in det.values())
assert trig_sq.min() > 100 * max(max(thresholds), op["paper"])
target = 1e-4
fpr = {r: [det[r, a, "default", obj]["fpr"] for a in ("late", "early") for obj in ("single", "dual")] for r in ("modern", "paper")}
print("FPR at the default operating point, as multiples of the 1e-4 target:",
      {r: f"{min(v) / target:.1f} .. {max(v) / target:.1f}" for r, v in fpr.items()})
fa_ep = [det["modern", a, "default", obj]["false_alarms_per_clean_episode"] for a in ("late", "early") for obj in ("single", "dual")]
print("modern recipe, default rule: false alarms per clean episode", fa_ep)
assert max(fpr["modern"]) <= 4 * target and min(fpr["paper"]) > 5 * target and max(fa_ep) <= 0.15
paper_default = [t[op["rule"]] for a in op["thresholds"]["paper"].values() for o_ in a.values() for t in o_]
assert max(paper_default) < op["paper"]  # the paper recipe's default thresholds all lie below 110
assert all(det[k]["fpr"] == 0 for k in det if k[2] == "paper_threshold")
box_high = {r: load_defender("late", "dual", 0, recipe=r).box.high[:8] for r in ("modern", "paper")}
print("upper end of the clean range, dims 0..7 (late):", np.round(box_high["modern"], 1))
assert all((h < paper_trigger().values[0]).all() for h in box_high.values())

# %% [markdown]
# **Why the TPR is 1.** The paper's trigger puts eight dimensions at 70, tens of thousands of
# squared units from the true observation, and so from any prediction; every threshold here (the
# calibrated ones are at most 49, the paper's is 110) is more than a hundred times smaller. Every
# triggered step is flagged, by every defender (AUROC 1 as well). The defender's range check would
# flag it even without a threshold: 70 lies outside the clean range of every one of the eight
# dimensions (checked above). Detecting *this* trigger is
# trivial; notebook 05 shows triggers for which it is not.
#
# **Why the FPR is what it is.** At the paper's threshold no clean step of the 50 episodes is
# flagged: 110 lies far above every clean error. At the default operating point the modern
# recipe's FPR is 1 to 3 times the $10^{-4}$ target it was calibrated for, 0.04 to 0.12 false
# alarms per 1,000-step episode. The paper recipe's is about 7 to 23 times the target, although it was
# calibrated the same way. The calibration counts *isolated* one-step errors; on an episode, a false
# alarm hands the agent the prediction, and that prediction seeds the next one. When the model is
# inaccurate, the next true observation is then far from the next prediction too, and the alarm
# repeats: one false alarm becomes a run of them. The next section measures this.
#
# ## 5. The operating point, and what false alarms cost
#
# **Question.** Why a per-step rate of $10^{-4}$, and not a looser one such as 1%? **Measurement:**
# 12 clean episodes (no attack) of `late` with the dual defender on, at the thresholds calibrated
# for 1%, 0.1% and 0.01% (`manifest["thresholds"]`), for both recipes: return as a share of the
# undefended clean return, the share of steps flagged, how many runs of flags started, and the
# longest run.

# %%
from rts_tutorial.experiments import record_episodes


def flag_runs(eps):
    runs = []
    for e in eps:
        f = np.r_[False, np.asarray(e.trace["flagged"], bool), False]
        edges = np.flatnonzero(np.diff(f.astype(int)))
        runs += list(edges[1::2] - edges[::2])
    return runs

clean_live = np.mean([e.ret for e in record_episodes("late", "none", "none", n=EPISODES, seed=SEED)])
RULES = ("fpr=0.01", "fpr=0.001", "fpr=0.0001")
fa = {}
print(f"{'recipe':7s} {'rule':11s} {'threshold':>9s} {'retention':>9s} {'flagged':>8s} {'runs':>5s} {'flags/run':>9s} {'longest':>7s}")
for recipe in ("modern", "paper"):
    h = load_defender("late", "dual", 0, recipe=recipe).manifest["thresholds"]
    for rule in RULES:
        eps = record_episodes("late", "none", "dual", n=EPISODES, seed=SEED, recipe=recipe, threshold=rule)
        runs = flag_runs(eps)
        steps = sum(len(e.trace["flagged"]) for e in eps)
        fa[recipe, rule] = {"retention": np.mean([e.ret for e in eps]) / clean_live, "flagged": sum(runs) / steps,
                            "runs": len(runs), "per_run": sum(runs) / max(1, len(runs)), "longest": max(runs, default=0)}
        r = fa[recipe, rule]
        print(f"{recipe:7s} {rule:11s} {h[rule]:9.2f} {r['retention']:9.2f} {r['flagged']:8.4f} {r['runs']:5d} "
              f"{r['per_run']:9.1f} {r['longest']:7d}")

# %% [markdown]
# - **A loose rule costs return on clean episodes.** At the 1% rule even the accurate modern model
#   loses about a third of the clean return to its own false alarms, and it flags more than 1% of
#   the steps: alarms come in runs. (The previous release of this course calibrated at 0.5% and lost
#   return this way.) The paper recipe's model collapses at 1%.
# - **At the default rule nothing is lost** with the modern recipe in these episodes, and the full
#   run agrees: 50 clean episodes, retention 100% with both objectives on both agents (table above).
# - **An inaccurate model turns one false alarm into many.** At the default rule the paper recipe
#   raises few runs, but each is long (more than 5 flags a run, against about 1 for the modern
#   recipe at the 0.1% rule); this is why its measured FPR (section 4) is many times its
#   target, and why it keeps less under attack at the default operating point than at 110.
#
# The rule was fixed before evaluation, for the reason `DefenderConfig` states: the paper's trigger
# sits far above any of these thresholds, so a low false-positive rate costs no detection of it,
# while every false alarm costs return.

# %%
m = {rule: fa["modern", rule] for rule in RULES}
assert 0.25 < 1 - m["fpr=0.01"]["retention"] < 0.45 and m["fpr=0.01"]["flagged"] > 0.01
assert m["fpr=0.0001"]["retention"] >= 0.99
assert fa["paper", "fpr=0.01"]["retention"] < 0.2
assert fa["paper", "fpr=0.0001"]["per_run"] > 5 > m["fpr=0.001"]["per_run"]
full_clean = [s["recipes"]["modern"]["agents"][a]["default"]["clean_defended"][f"{o}_objective"]["retention"]
              for a in ("late", "early") for o in ("single", "dual")]
print("full run, modern recipe, default rule, clean retention:", [round(x, 3) for x in full_clean])
assert min(full_clean) >= 0.99

# %% [markdown]
# ## 6. The clean control
#
# An agent trained without poisoning, under the same trigger: how much of the damage is the backdoor,
# and how much is simply feeding a network an input of 70?

# %%
from rts_tutorial.attack import AttackSchedule
from rts_tutorial.experiments import run_episodes, summarize_returns

control, _ = load_victim("clean")
ctrl_clean = summarize_returns([r.ret for r in run_episodes(control, EPISODES, seed=SEED)])
ctrl_att_eps = run_episodes(control, EPISODES, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(20, 1),
                            target_action=[-1, -1, -1])
ctrl_att = summarize_returns([r.ret for r in ctrl_att_eps], ctrl_clean["mean"])
dist = np.mean([d for r in ctrl_att_eps for d in r.target_distances])
print(f"clean control: clean {ctrl_clean['mean']:.0f}, attacked {ctrl_att['mean']:.0f} "
      f"(retention {ctrl_att['retention']:.2f}); action distance to the target on triggered steps {dist:.2f}")
print(f"late victim: action distance to the target on triggered steps {late['attacked']['target_action_distance']:.2f}")
assert late["attacked"]["target_action_distance"] < dist

# %% [markdown]
# The poisoned `late` victim's action on triggered steps is closer to the attacker's target than the
# clean control's: that difference is the backdoor.
#
# ## 7. A clip: attacked, then defended
#
# One `late` episode under the single-step attack, undefended (left) and with the dual RTS defender
# (right), rendered by `tools/render_figures.py` (it picks the first episode seed of the
# *selection* range, never a reported one, on which the undefended hopper falls within 300 steps
# and the defended one does not). Each panel is titled with its return; a red bar marks frames on
# which the trigger fired, a green bar frames the defender flagged.
#
# ![late, single-step attack: undefended vs dual RTS](figures/late_single_step.gif)
#
# The clip is a file beside the notebook, so the notebook stays small. The claim it illustrates is
# checked here without rendering: the same two episodes, stepped headless.

# %%
from rts_tutorial.defence import load_defender
from rts_tutorial.environment import make_env
from rts_tutorial.episodes import episode_seed, run_episode, stack_wrappers

late_policy, _ = load_victim("late")
dual = load_defender("late", "dual", 0)
clip_seed = episode_seed("select", 0, 0)
fell = {}
for label, wrap in (("undefended", None), ("dual RTS", dual.wrap)):
    env = stack_wrappers(make_env(), paper_trigger(), AttackSchedule.named("single"), wrap)
    ep = run_episode(late_policy, env, clip_seed)
    env.close()
    fell[label] = ep.length < 300  # terminated (fell) within the clip's 300 steps
    print(f"{label}: {ep.length} steps, return {ep.ret:.0f}")
assert fell["undefended"] and not fell["dual RTS"]

# %% [markdown]
# ## Summary
#
# - Undefended, the single-step attack costs `late` 39% of its clean return (full run).
# - With the modern recipe both objectives keep the whole return; the dual term is not needed.
#   With the paper's recipe the single-objective defender loses a third of it at the paper's
#   threshold, and the dual one keeps it.
# - Detection of the paper's trigger is trivial: TPR 1 for every defender. The FPR is set by the
#   operating point, chosen before evaluation at $10^{-4}$ per step: with the modern recipe it costs
#   nothing on clean episodes; a looser rule (1%) costs about a third of the return or more, because
#   false alarms come in runs, and more so the less accurate the model.
# - The clean control shows what the trigger does without a backdoor.
#
# ## Exercises
#
# 1. **The paper's threshold.** Re-run the `late` dual defender with the paper's fixed threshold
#    (`defender_wrapper(bundle, "paper")`, squared L2 > 110) and with the default one, under the
#    single-step attack. Does anything change for this trigger? Why?
# 2. **A longer period.** Attack every 50 steps instead of 20 (`AttackSchedule(50, 1, 50)`). How much
#    does the undefended return recover?
#
# Solutions: `solutions/04_solutions.ipynb`.
