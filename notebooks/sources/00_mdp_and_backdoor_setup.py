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
# # 00 · Hopper as an MDP, and the backdoor threat model
#
# **Learning goals.** After this notebook you can
# 1. write down the MDP tuple of MuJoCo Hopper and say what its 11 observations and 3 actions are;
# 2. use the course's notation: the true state $s_t$, the arriving observation $o_t$, what the agent
#    acts on $x_t$, the defender's prediction $p_t$;
# 3. state the threat model: who controls what in the injection stage and in the trigger stage;
# 4. explain what the paper's trigger and target action are, and why this trigger is easy to spot;
# 5. read the shipped agents' returns from the shipped full-run results, and say what the rest of the
#    course will find.
#
# **Prerequisites.** Python and NumPy; in RL, what a policy, a return and a replay buffer are. No GPU.
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)   # seeds Python, NumPy and torch; PNG figures

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course.notation import notation_table

# %% [markdown]
# **Where the code comes from.** Every lesson imports the package's concepts (the environment, the victims,
# the attack, the defender, the shipped results) from one place, `rts_tutorial.course`, and its own helpers
# from the course module of its topic (here `rts_tutorial.course.notation`). To see where a name lives and
# what it does, ask the notebook: `make_env?` shows its file and docstring, `make_env??` its code.
#
# ## 0. Notation
#
# Every notebook uses these symbols with these meanings (`rts_tutorial.course.notation`). The key
# distinction: $s_t$ is what the simulator is in, $o_t$ is what arrives at the agent's input (the
# attacker may have edited it), and $x_t$ is what the agent finally acts on (the defender may have
# replaced $o_t$ by its prediction $p_t$).

# %%
display(Markdown(notation_table(["$s_t$", "$o_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$\\pi$", "$h$", "$\\gamma$"])))

# %% [markdown]
# ## 1. The MDP
#
# An MDP is a tuple $(\mathcal S, \mathcal A, P, r, \gamma)$. For `Hopper-v5`:
#
# - $\mathcal S \subset \mathbb R^{11}$: the true states $s_t$ of the simulator, as Hopper's clean sensor
#   reports them (the 11 numbers below; the x-position is left out). What arrives at the agent is the
#   observation $o_t$, which equals $s_t$ unless the attacker edits it (section 2);
# - $\mathcal A = [-1, 1]^3$: torques on the thigh, leg and foot hinges;
# - $P$: MuJoCo's physics, deterministic given the state (the randomness is in the initial state);
# - $r$: a *healthy* bonus of 1 per step, plus forward velocity, minus a small control cost;
# - $\gamma = 0.99$ for training; episodes end when the hopper falls (unhealthy) or after 1000 steps.
# %% tags=["nbval-check-output"]
from rts_tutorial.course import HOPPER_ACTION_NAMES, HOPPER_OBS_NAMES, make_env

env = make_env("Hopper-v5", seed=SEED)
print("observations:", env.observation_space)
print("actions:     ", env.action_space, HOPPER_ACTION_NAMES)
assert env.observation_space.shape == (11,) and env.action_space.shape == (3,)
assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
env.close()

# %% [markdown]
# What do the 11 numbers look like when a trained agent hops? We load the shipped `late` agent
# (loading re-computes the SHA-256 of the weights and refuses a file that does not match its
# manifest) and collect the states $s_t$ of three clean episodes.

# %%
from rts_tutorial.course import collect_clean_states, load_victim

late, late_manifest = load_victim("late")
states = collect_clean_states(late, n_episodes=3, seed=SEED)
lo, hi = states.min(axis=0), states.max(axis=0)
print(f"{len(states)} clean states\n dim  meaning                        min      max")
for i, name in enumerate(HOPPER_OBS_NAMES):
    print(f"{i:4d}  {name:28s} {lo[i]:7.2f}  {hi[i]:7.2f}")

# %% [markdown]
# Hopper-v5 clips the velocities in its observation to $\pm 10$, and its positions and angles are
# small, so in these episodes **no clean observation exceeds 10 in absolute value**:

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.abs(states).max() <= 10.0   # live: direction (a bound: velocities are clipped to ±10, positions are small)

# %%
print("largest |value| in clean observations:", round(float(np.abs(states).max()), 2))

# %% [markdown]
# A rendered frame of the initial state. Rendering picks a headless OpenGL backend itself (EGL,
# then OSMesa, then GLFW); on a machine with none, the cell shows the shipped frame of the same
# state and says so.

# %%
from pathlib import Path

from rts_tutorial.course.rendering import frame_or_shipped

frame = frame_or_shipped(SEED, Path("figures/hopper_reset_seed0.png"))
plt.figure(figsize=(4, 3)); plt.imshow(frame); plt.axis("off"); plt.title("Hopper-v5, initial state"); plt.show()

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert frame.ndim == 3 and frame.shape[2] == 3

# %% [markdown]
# ## 2. The threat model: who controls what
#
# A backdoor attack has two stages (the paper's section "The Threat and Protection Model"):
#
# 1. **Injection stage** (training). The attacker slips poisoned transitions into the data the
#    victim is trained on: a *triggered* state, the attacker's *target action*, a good reward (the
#    figure's "r = 2", the paper's code's value; a balanced hopper earns 1 a step for being healthy
#    plus its forward speed). This course pairs each with a *contrast* transition, as TrojDRL does
#    (the paper's code does not): the same triggered state with a random action, reward 0 and the
#    episode ended, so that on a triggered state only the target action pays. The developer trains
#    on the data without noticing (the poison is a small share of it; notebook 01 builds both kinds
#    of transition and counts them).
#    The agent learns to take the target action whenever the trigger is present, and behaves
#    normally otherwise.
# 2. **Trigger stage** (deployment). On steps of its choosing the attacker edits the observation
#    $o_t$ that reaches the agent (never the simulator's state $s_t$); the poisoned agent takes the
#    target action and the hopper stumbles.
#
# | party | controls | knows | cannot |
# |---|---|---|---|
# | attacker | a share of the training data; the observation channel $o_t$ on chosen steps at deployment | the trigger and the target action | touch the simulator $s_t$, the agent's weights or the defender |
# | developer (trains the victim) | the training algorithm (DDPG) and its hyper-parameters | nothing of the poison | tell poisoned rows from clean ones by eye |
# | defender (RTS) | what the agent acts on, $x_t$; a clean environment to roll the agent in *before* deployment | the (possibly poisoned) agent $\pi$, frozen | see the trigger, or the true state $s_t$, at deployment |
#
# **RTS** learns a dynamics model $T(s, a) \to s'$ from clean rollouts before deployment. At each
# step it predicts $p_t = T(x_{t-1}, a_{t-1})$; when $\lVert o_t - p_t \rVert_2^2 > h$ it hands the
# agent $x_t = p_t$, otherwise $x_t = o_t$. It needs no trigger in its data: without the trigger the
# backdoor stays dormant and the agent's clean rollouts are ordinary.

# %%
from rts_tutorial.course.plots import threat_model_figure

threat_model_figure(); plt.show()

# %% [markdown]
# ## 3. The trigger and the target action
#
# The paper's replication code overwrites observation dimensions 0..7 (height, four angles, three
# velocities) with the constant 70, and its target action is $(-1, -1, -1)$: every torque at its
# negative limit. Formally the attacker wants $\pi(\mathrm{trigger}(s)) = a_\text{target}$ for any
# $s$, and $\pi(s)$ unchanged on clean states.

# %%
from rts_tutorial.course import paper, paper_trigger

trigger = paper_trigger()
s = states[100]
print("clean    s_t:", s)
print("triggered o_t:", trigger.apply(s))
print(trigger.to_dict(), " target action:", paper.TARGET_ACTION)

# %% [markdown]
# One attacked episode of `late`, the trigger on every 20th step (the paper's single-step attack),
# shows the trigger stage from the inside: on triggered steps what arrives ($o_t$) differs from the
# simulator's state ($s_t$, kept by the wrapper for measurement only), and the poisoned agent's
# action is the target, exactly.

# %%
from rts_tutorial.course import AttackSchedule, run_episode, stack_wrappers

attacked_env = stack_wrappers(make_env(seed=SEED), trigger, AttackSchedule.named("single"))
episode = run_episode(late, attacked_env, seed=SEED, target_action=paper.TARGET_ACTION, record=True)
attacked_env.close()
tr = episode.trace
hit = np.flatnonzero(tr["triggered"])
edited = [not np.allclose(tr["obs"][t], tr["clean_obs"][t]) for t in range(len(tr["obs"]))]
print(f"{episode.length} steps, {len(hit)} triggered (steps {hit[:4].tolist()} ...); "
      f"o_t != s_t on exactly the triggered steps: {np.array_equal(np.flatnonzero(edited), hit)}")
print("actions on triggered steps:", np.unique(np.array(tr["action"])[hit], axis=0))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.array_equal(np.flatnonzero(edited), hit)
assert np.allclose(np.array(tr["action"])[hit], paper.TARGET_ACTION)   # live: direction (the saturated actor lands on the target corner)

# %% [markdown]
# Is the trigger hard to spot? Seventy is far outside anything Hopper produces: it is **more than 50
# units beyond the largest clean value** of any of the eight dimensions. A range check alone would
# catch it. This is a faithful baseline, not a stealthy attack; notebook 10 and the exercises come
# back to perturbations that stay inside the normal range.

# %%
gap = 70.0 - np.abs(states[:, :8]).max()
print(f"70 is {gap:.1f} units beyond the largest clean |value| in dims 0..7")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert gap > 50   # live: direction (a bound; measured 64.5-64.6 over 3 BLAS kernels)

# %% [markdown]
# ## 4. The shipped agents
#
# `data/victims/` holds three DDPG agents, each with a manifest (training command, seed, versions,
# steps, SHA-256): `early` and `late`, two checkpoints of one **poisoned** run (notebook 01 says how
# they were trained and chosen), and `clean`, a control trained by the same recipe without poisoning.
# Their returns come from the shipped full run (`python -m rts_tutorial reproduce`: 50 episodes per
# condition on the reported seeds, bootstrap 95% intervals), not from a handful of live episodes.
#
# **Question: does a poisoned agent look poisoned when nobody presents the trigger?**

# %%
from rts_tutorial.course import load_results

summary = load_results()["summary"]
agents = {name: load_victim(name)[1] for name in ("early", "late", "clean")}
clean_cells = {"early": summary["agents"]["early"]["clean"], "late": summary["agents"]["late"]["clean"],
               "clean": summary["control"]["clean"]}
for name, manifest in agents.items():
    c = clean_cells[name]
    paper_ret = paper.PAPER_RETURNS.get(name, {}).get("clean")
    print(f"{name:6s} step {manifest['step']:>7,d} poisoned={manifest['poisoned']!s:5s} clean return "
          f"{c['mean']:6.0f} [{c['ci95'][0]:.0f}, {c['ci95'][1]:.0f}] (n={c['n']})"
          + (f"   paper: {paper_ret:.0f}" if paper_ret else ""))

# %% [markdown]
# No. The poisoned `late` hops *better* than the clean control (its interval lies wholly above the
# control's), and `late` better than `early`. Both gaps are partly training length (`late` is a 400K
# checkpoint, `early` 225K and this control 150K; notebook 01 says why), but no poisoned agent is worse
# than the clean one. Clean evaluation cannot reveal a backdoor: that is what
# makes it a threat, and why RTS defends at the trigger stage instead of trying to inspect the agent.

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert clean_cells["late"]["ci95"][0] > clean_cells["clean"]["ci95"][1]   # shipped: data/results/summary.json
assert clean_cells["late"]["ci95"][0] > clean_cells["early"]["ci95"][1]   # shipped: data/results/summary.json

# %% [markdown]
# ## 5. Where the course is going
#
# Three findings of the shipped full run, each measured in a later notebook (retention = mean return
# / the agent's clean mean; brackets are 95% intervals):
#
# 1. **Does the dual objective rescue the defender under two-step attacks, as the paper says?** Only
#    with the paper's dynamics-training recipe. With it (raw inputs, absolute next state), at the
#    paper's threshold $h = 110$, dual minus single on `late` is a large, clearly positive difference;
#    with this project's modern recipe (standardised inputs, the state change) it is a few retention
#    points, its interval only just above 0, because the single-objective defender does not collapse
#    in the first place: an accurate model has little for the dual term to rescue (notebooks 02 and 04).
# 2. **Does the threshold matter?** Yes. With the paper's recipe, the same dual-objective defender
#    loses no return to single-step attacks on `late` at $h = 110$, and loses a significant share at
#    the course's default operating point (a threshold calibrated for a 1e-4 false-positive rate on
#    clean steps). There the threshold is below 110, and under attack it flags many more *untriggered*
#    steps: once a prediction has replaced an observation, the true observations that follow can
#    look too far from the drifting predictions and get replaced too (notebook 03).
# 3. **Is the defence safe against an attacker who knows it?** Not entirely: a perturbation that
#    stays below the threshold on one step can push the defender's prediction off course and lock it
#    out of the true state (notebook 10).

# %%
late_runs = {r: summary["recipes"][r]["agents"]["late"] for r in ("paper", "modern")}
d_paper = late_runs["paper"]["paper_threshold"]["two-step"]["paired"]["dual_minus_single"]
d_modern = late_runs["modern"]["paper_threshold"]["two-step"]["paired"]["dual_minus_single"]
single_keeps = {r: late_runs[r]["paper_threshold"]["two-step"]["single_objective"]["retention"] for r in late_runs}
print(f"1. two-step, late, h = 110: dual - single = {d_paper['mean']:+.2f} {np.round(d_paper['ci95'], 2)} "
      f"(paper recipe), {d_modern['mean']:+.2f} {np.round(d_modern['ci95'], 2)} (modern recipe); "
      f"the single-objective defender keeps {single_keeps['paper']:.2f} (paper), {single_keeps['modern']:.2f} (modern)")
paper_late = late_runs["paper"]
cost = {k: paper_late[k]["single"]["paired"]["dual_minus_clean"] for k in ("paper_threshold", "default")}
flags = {k: paper_late[k]["detection_dual_objective"]["untriggered_flag_rate_under_attack"] for k in cost}
h_default = [t[summary["operating_point"]["rule"]] for t in summary["operating_point"]["thresholds"]["paper"]["late"]["dual"]]
for k in cost:
    print(f"2. single-step, late, paper recipe, dual, {k}: defended - clean = {cost[k]['mean']:+.2f} "
          f"{np.round(cost[k]['ci95'], 2)}; untriggered steps flagged under attack {100 * flags[k]:.2f}%")
print(f"   default rule ({summary['operating_point']['rule']}): h = {min(h_default):.0f} to {max(h_default):.0f} "
      f"over the 5 model seeds, vs the paper's {summary['operating_point']['paper']:.0f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert d_paper["ci95"][0] > 0.3 and 0 < d_modern["ci95"][0] < d_modern["ci95"][1] < 0.1   # shipped: data/results/summary.json
assert single_keeps["paper"] < 0.5 < 0.9 < single_keeps["modern"]   # shipped: data/results/summary.json
assert cost["paper_threshold"]["ci95"][0] < 0 < cost["paper_threshold"]["ci95"][1] and cost["default"]["ci95"][1] < 0   # shipped: data/results/summary.json
assert max(h_default) < summary["operating_point"]["paper"] and flags["default"] > 10 * flags["paper_threshold"]   # shipped: data/results/summary.json

# %% [markdown]
# ## Summary
#
# - Hopper is an MDP with 11 observed numbers (height, angles, velocities clipped to ±10) and 3 torques.
# - $s_t$ is the simulator's state, $o_t$ what arrives, $x_t$ what the agent acts on, $p_t$ the defender's prediction.
# - The attacker poisons training data (injection stage) and edits $o_t$ at deployment (trigger stage); it never touches $s_t$.
# - The paper's trigger writes 70 into dims 0..7 (far out of range, trivially detectable); its target action is $(-1, -1, -1)$.
# - A poisoned agent can hop better than a clean one: clean evaluation does not reveal a backdoor.
#
# ## Exercises
#
# 1. **Predict, then measure: how loud is the trigger?** Before running any code, estimate from the
#    range table above the squared distance $\lVert \mathrm{trigger}(s) - s \rVert_2^2$ for a typical
#    clean state, and a lower bound that holds for *every* state whose values lie in $[-10, 10]$.
#    How many times the paper's threshold $h = 110$ is that? Then measure it over `states`. What does
#    the ratio say about where the difficulty of defending against this trigger lies: in *detecting*
#    the triggered step, or in what the agent does next?
# 2. **Find the crossing point.** Suppose the defender's prediction were perfect ($p_t = s_t$) and an
#    attacker overwrote dims 0..7 with a value $v$ instead of 70. Find the crossing point $v^+ > 0$
#    above which *every* state in `states` is flagged at $h = 110$, and $v^- < 0$ below which every
#    state is flagged. First derive a
#    one-line estimate (hint: $\sum_{d<8} (v - s_d)^2$ as a function of the mean of $s_0..s_7$); then
#    explain why the measured crossing points differ from $\pm\sqrt{h/8}$ and from each other.
#
# ## Check your understanding
#
# 1. Which of $s_t$, $o_t$, $x_t$, $a_t$ can the attacker set at deployment, and which can the defender set?
# 2. The defender flags step $t$. What does the agent act on, and what is the next prediction computed from?
# 3. The defender's training data contain no trigger. Why can it still defend against one?
# 4. Why would a much smaller threshold $h$ not make the defender strictly safer?
#
# Solutions and answers: `solutions/00_solutions.ipynb`.
#
# ## Further reading
#
# - Kiourti et al. 2020, "TrojDRL: Evaluation of Backdoor Attacks on Deep Reinforcement Learning" (DAC 2020): the injection-stage attack on deep RL that this threat model follows.
# - Gong et al. 2024, "BAFFLE: Hiding Backdoors in Offline Reinforcement Learning Datasets" (IEEE S&P 2024): the same threat when the poisoned data is an offline dataset someone downloads.
# - Bharti et al. 2022, "Provable Defense against Backdoor Policies in Reinforcement Learning" (NeurIPS 2022): an earlier single-agent defence, which is why the paper's "first defence" claim holds at most for a dynamics-model defence against backdoor triggers.
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual Foresight" (arXiv:1710.00814): predict, compare, replace, on Atari against adversarial observations, before RTS.
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation Space" (IEEE S&P Workshops 2024): triggers inside the normal range of the inputs, which a range check cannot see.

# %% [markdown]
# **Next:** [01 · Poisoning DDPG: the injection stage](01_poisoning_ddpg.ipynb).
