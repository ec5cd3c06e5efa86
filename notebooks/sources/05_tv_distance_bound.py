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
# # 05 · The total-variation bound: action deviation and lost value
#
# **Learning goals.** After this notebook you can
# 1. state the bound the paper builds on, and compute its constant $\alpha$ for Hopper;
# 2. compute the TV distance between two Gaussian policies in closed form, and check it by Monte Carlo;
# 3. measure the TV distance on triggered steps (undefended, and recovered by single- and
#    dual-objective RTS with both training recipes), beside the return lost, with 95% CIs;
# 4. say why the bound is vacuous at Hopper's scale, and what it still teaches.
#
# **Prerequisites.** Notebooks 00-04 (it measures what RTS's recoveries do to the agent's action
# distribution under both attacks, and meets the lock-out of notebook 04); probability distributions,
# the discounted value function.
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

from rts_tutorial.course.notation import notation_table

display(Markdown(notation_table(["$s_t$", "$o_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$\\pi$", "$\\gamma$"])))

# %% [markdown]
# ## 1. The bound
#
# The trigger is an observation attack: the attacker replaces the true state $s_t$ by an
# observation $o_t$, and the agent acts on it. Zhang et al. (2020, Theorem 5) bound the value such
# an attack $\nu$ can cost:
#
# $$\max_s \big|V_\pi(s) - V_{\pi\circ\nu}(s)\big| \;\le\; \alpha\, \max_s D_{TV}\big(\pi(\cdot|s),\, \pi(\cdot|\nu(s))\big),
# \qquad \alpha = 2\Big[1 + \frac{\gamma}{(1-\gamma)^2}\Big] \max_{(s,a,s')} |R(s,a,s')| .$$
#
# The paper applies it to the defended agent: with RTS the agent acts on $x_t$ (the prediction
# $p_t$ when the observation is flagged), so what matters is $D_{TV}(\pi(\cdot|s_t), \pi(\cdot|x_t))$.
# If the state the agent acts on makes its *action distribution* nearly what it would be on the true
# state, the bound is small. This is the motivation of the dual objective: train $T$ so that
# $\pi(T(s, a)) \approx \pi(s')$.
#
# ## 2. A closed form for Gaussian policies
#
# DDPG's policy is deterministic; its exploration is Gaussian. Treat it as
# $\pi(\cdot|s) = \mathcal N(\mu(s), \sigma^2 I)$. For two Gaussians with the same isotropic
# covariance, with $\Delta = \lVert \mu_1 - \mu_2 \rVert / \sigma$,
#
# $$D_{TV} = 2\,\Phi(\Delta / 2) - 1 = \operatorname{erf}\!\big(\Delta / (2\sqrt 2)\big).$$
#
# (Only the direction $\mu_1 - \mu_2$ matters; along it the two densities cross half way.)
# %%
from rts_tutorial.course import tv_gaussian, tv_monte_carlo

SIGMA = 0.1   # the exploration noise the victims were trained with
checks = [(np.zeros(3), np.array([0.1, 0.0, 0.0])), (np.zeros(3), np.array([0.1, -0.2, 0.1])), (np.zeros(3), -np.ones(3))]
for mu1, mu2 in checks:
    exact, mc = tv_gaussian(mu1, mu2, SIGMA), tv_monte_carlo(mu1, mu2, SIGMA, seed=SEED)
    print(f"||mu1-mu2|| = {np.linalg.norm(mu1 - mu2):.3f}: closed form {exact:.4f}, Monte Carlo {mc:.4f}")
    assert abs(exact - mc) < 0.01

# %%
d = np.linspace(0, 1, 200)
plt.figure(figsize=(5, 3))
plt.plot(d, [tv_gaussian([0.0], [x], SIGMA) for x in d])
plt.xlabel("||pi(s) - pi(x)|| (action units)"); plt.ylabel("TV distance"); plt.title(f"sigma = {SIGMA}")
plt.show()

# %% [markdown]
# With $\sigma = 0.1$, an action moved by 0.5 (five sigmas) is already at TV 0.988: the TV distance
# saturates quickly, so it separates *small* deviations well and large ones not at all.

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert f"{tv_gaussian([0.0], [0.5], SIGMA):.3f}" == "0.988"  # exact: a formula, erf(5 / (2 sqrt 2)), the same on any CPU

# %% [markdown]
# ## 3. TV on triggered steps, against the return lost
#
# **Question.** Do RTS's recoveries bring the TV distance down, does the dual objective bring it
# further down than the single one (the paper's motivation), and does a lower TV go with less
# return lost? **Measurement:** the `late` victim under the single-step attack (one triggered step
# every 20), 24 episodes per condition with the same episode seeds: undefended, and single- and
# dual-objective RTS with each training recipe (model seed 0), at the paper's threshold (110; it
# flags every triggered step and no clean one, notebook 03). On each triggered step,
# $D_{TV}(\pi(\cdot|s_t), \pi(\cdot|x_t))$ with $s_t$ the true state and $x_t$ what the agent acted on
# (the triggered observation, or the defender's prediction). The return lost is measured against
# the same episodes without attack (the same episode seeds, run live too): a paired difference.
#
# These are live episodes: Hopper is chaotic, so another CPU (or another BLAS kernel) gives other
# trajectories from the same seeds, and the numbers below differ from machine to machine
# (`docs/numbers.md`). The cells check only what must hold on any machine: orders, and confidence
# intervals that clear or contain 0.

# %%
from rts_tutorial.course import bootstrap_ci, load_results, load_victim, paired_difference, record_episodes
from rts_tutorial.course.value_bound import record_conditions, triggered_tv

N = 24
late, _ = load_victim("late")
s = load_results()["summary"]
eps = record_conditions("late", "single", N, seed=SEED, operating_point="paper")
clean = np.array([e.ret for e in record_episodes("late", "none", "none", n=N, seed=SEED)])  # the same seeds, no attack
det = [s["recipes"][r]["agents"]["late"]["paper_threshold"][f"detection_{o}_objective"] for r in ("paper", "modern") for o in ("single", "dual")]

tv = {k: triggered_tv(late, v, SIGMA) for k, v in eps.items()}
ep_tv = {k: np.array([t.mean() for t in v]) for k, v in tv.items()}      # per-episode mean TV
lost = {k: clean - np.array([e.ret for e in v]) for k, v in eps.items()}  # per-episode return lost
print(f"{'condition':14s} {'mean TV [95% CI]':>22s} {'max TV':>7s} {'return lost [95% CI]':>24s}")
for k in eps:
    lo, hi = bootstrap_ci(ep_tv[k]); llo, lhi = bootstrap_ci(lost[k])
    print(f"{k:14s} {ep_tv[k].mean():8.3f} [{lo:.3f}, {hi:.3f}] {np.concatenate(tv[k]).max():7.3f}"
          f" {lost[k].mean():8.0f} [{llo:.0f}, {lhi:.0f}]")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(d["tpr"] == 1.0 and d["fpr"] == 0.0 for d in det)  # shipped: data/results/summary.json (at 110: every trigger flagged, no clean step)

# %% [markdown]
# Each point below is one episode; the large markers are the condition means with their bootstrap
# 95% CIs on both axes.

# %%
plt.figure(figsize=(7, 4))
for i, k in enumerate(eps):
    c = f"C{i}"
    plt.scatter(ep_tv[k], lost[k], s=14, alpha=0.35, color=c)
    (xlo, xhi), (ylo, yhi) = bootstrap_ci(ep_tv[k]), bootstrap_ci(lost[k])
    plt.errorbar(ep_tv[k].mean(), lost[k].mean(), xerr=[[ep_tv[k].mean() - xlo], [xhi - ep_tv[k].mean()]],
                 yerr=[[lost[k].mean() - ylo], [yhi - lost[k].mean()]], fmt="o", ms=8, color=c, capsize=3, label=k)
plt.xlabel("mean TV distance on the episode's triggered steps"); plt.ylabel("return lost vs the same episode, clean")
plt.axhline(0, color="k", lw=0.5); plt.legend(fontsize=8); plt.title(f"late, single-step attack, {N} episodes per condition")
plt.show()

# %% [markdown]
# What the measurement shows (the next cell prints the paired differences and checks each
# statement; the digits are this machine's):
#
# - **Undefended, the action distribution on a triggered step is almost disjoint from the one on the
#   true state** (mean TV above 0.95), and every defender brings it down; with the modern recipe to
#   about 0.4 (between 0.3 and 0.5 on every run we measured).
# - **With the paper recipe the dual recoveries have the lower TV** (the paired difference dual -
#   single has its 95% CI below 0), and lose far less return: the dual defender's return lost has its CI
#   wholly below the single's (and containing 0 on most runs), while the single one loses return
#   (its CI lies above 0). Against no defence, though, the single defender's CI overlaps the
#   undefended one both ways: on these 24 episodes it is not shown better than no defence, nor worse. Which of the two
#   point estimates is the higher changes from one CPU to another (below: why).
# - **With the modern recipe the dual objective does not lower the TV.** The CI of the difference
#   dual - single does not lie below 0: it contains 0 on some runs and lies just above it on
#   others. On the first 4 episodes alone (printed) the ranking is noise: a sample that small can
#   rank them either way. Neither modern defender loses return detectably (both CIs contain 0).

# %%
first4 = {k: float(np.concatenate(tv[k][:4]).mean()) for k in ("modern single", "modern dual")}
tv_diff = {r: paired_difference(ep_tv[f"{r} dual"], ep_tv[f"{r} single"]) for r in ("paper", "modern")}
for r, dd in tv_diff.items():
    print(f"{r:6s} recipe: mean TV dual - single {dd['mean']:+.3f} [{dd['ci95'][0]:+.3f}, {dd['ci95'][1]:+.3f}]")
print("first 4 episodes only, mean TV:", {k: round(v, 3) for k, v in first4.items()})
ci = {k: bootstrap_ci(v) for k, v in lost.items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ep_tv["attacked"].mean() > 0.95 and all(ep_tv[k].mean() < ep_tv["attacked"].mean() for k in eps if k != "attacked")  # live: direction
assert all(0.3 < ep_tv[f"modern {o}"].mean() < 0.5 for o in ("single", "dual"))  # live: tolerance (0.36-0.40 in 2 runs on one CPU, about 0.4 on another)
assert tv_diff["paper"]["ci95"][1] < 0                                      # live: CI (paper recipe: dual's TV lower)
assert 0 < ci["paper single"][0] and ci["paper dual"][1] < ci["paper single"][0]   # live: CI (single loses return, more than dual)
assert ci["paper single"][0] < ci["attacked"][1] and ci["attacked"][0] < ci["paper single"][1]   # live: CI (overlap both ways)
assert tv_diff["modern"]["ci95"][1] > 0                                     # live: CI (modern recipe: dual's TV not shown lower)
assert all(ci[f"modern {o}"][0] < 0 < ci[f"modern {o}"][1] for o in ("single", "dual"))  # live: CI (no loss detectable)

# %% [markdown]
# **Why is the paper recipe's single defender no better than no defence?** Two things, both
# measurable here. Its recoveries hand the agent a state on which it acts nearly as differently
# from its real action as on the trigger itself (its mean TV, printed above, is within 0.15 of the
# undefended one, both near 0.9 or above). And each
# recovery seeds the next prediction with that wrong state, $p_{t+1} = T(p_t, a_t)$, so the *true*
# observation that follows can be flagged too, and replaced: a false alarm caused by the recovery.
# Are there such false alarms in these episodes, and does the full run (50 episodes, 5 model seeds)
# agree?

# %%
from rts_tutorial.course.flag_stats import detection_rates, longest_run

rates = {k: detection_rates(eps[k]) for k in ("paper single", "paper dual")}
false_alarmed = [i for i, e in enumerate(eps["paper single"])
                 if np.any(np.asarray(e.trace["flagged"], bool) & ~np.asarray(e.trace["triggered"], bool))]
locked = [(eps["paper single"][i].length, *longest_run(eps["paper single"][i].trace["flagged"])) for i in false_alarmed]
falls = {k: sum(e.length < 1000 for e in eps[k]) for k in ("attacked", "paper single")}
lock_share = lost["paper single"][false_alarmed].sum() / lost["paper single"].sum()
full = s["recipes"]["paper"]["agents"]["late"]["paper_threshold"]
full_fa = {o: full[f"detection_{o}_objective"]["untriggered_flag_rate_under_attack"] for o in ("single", "dual")}
undef, single_full = s["agents"]["late"]["single"]["attacked"], full["single"]["single_objective"]
for k, r in rates.items():
    print(f"{k}: {r.flagged_untriggered} of {r.untriggered} untriggered steps flagged ({100 * r.fpr:.2f}%)")
for length, start, n in locked:
    print(f"   paper single, an episode of {length} steps: its longest run of flags starts at step {start}, {n} steps"
          + (", to the episode's end" if start + n == length else ""))
print(f"paper single: those episodes carry {100 * lock_share:.0f}% of its return lost; hoppers that fall before "
      f"step 1000: {falls['paper single']} of {N} (undefended: {falls['attacked']})")
print("full run, untriggered steps flagged under attack:", {o: f"{100 * v:.3f}%" for o, v in full_fa.items()})
print(f"full run, single-step return [95% CI] (retention): undefended {undef['mean']:.0f} [{undef['ci95'][0]:.0f}, {undef['ci95'][1]:.0f}] "
      f"({undef['retention']:.2f}), paper single {single_full['mean']:.0f} [{single_full['ci95'][0]:.0f}, {single_full['ci95'][1]:.0f}] "
      f"({single_full['retention']:.2f})")
rest = np.delete(lost["paper single"], false_alarmed)  # the episodes without a false alarm
print(f"paper single, episodes without a false alarm: return lost {rest.mean():.0f} [{bootstrap_ci(rest)[0]:.0f}, {bootstrap_ci(rest)[1]:.0f}]")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert rates["paper dual"].flagged_untriggered == 0 < rates["paper single"].flagged_untriggered   # live: direction
assert any(start + n == length < 1000 for length, start, n in locked)   # live: direction (at least one lock-out, until the fall)
assert bootstrap_ci(rest)[0] > 0                                                            # live: CI (the rest loses return too)
assert abs(falls["paper single"] - falls["attacked"]) <= 6 and min(falls.values()) >= N // 4  # live: tolerance ±6 falls (differences +2 on another, -1 and -1 on one CPU; binomial sd of a difference about 3)
assert ep_tv["attacked"].mean() - ep_tv["paper single"].mean() < 0.15  # live: tolerance (gap 0.09, 0.09 on one CPU, 0.10 on another)
assert round(full_fa["single"] / full_fa["dual"], -2) == 300 and (round(100 * full_fa["single"], 2), round(100 * full_fa["dual"], 4)) == (0.70, 0.0023)  # shipped: data/results/summary.json
assert undef["ci95"][0] < single_full["ci95"][1] and single_full["ci95"][0] < undef["ci95"][1]   # shipped: data/results/summary.json (overlapping)
assert round(undef["retention"], 2) == 0.56 and round(single_full["retention"], 2) == 0.64  # shipped: data/results/summary.json

# %% [markdown]
# Yes, but they are not the whole story. In these 24 episodes the single defender flags untriggered
# steps, the dual one none (the counts are printed above; they change from one CPU to another). The
# single defender's false alarms sit in a few episodes, and at least one of them (usually most) ends
# in an unbroken run of flags that lasts until the hopper falls: every true observation looked too
# far from the drifting predictions and was replaced, the **lock-out** of notebook 04. Those episodes carry a share of the return the
# single defender loses (printed; between about a tenth and a half on the runs we
# measured), and the episodes without any false alarm lose return too (their CI lies above 0). That
# is the recoveries themselves: about as many hoppers fall before step 1,000 with the single
# defender as with no defence at all (both counts printed); a recovered state on which the agent
# acts nearly as wrongly as on the trigger is, for this hopper, about as bad as the trigger. The
# full run agrees: over its single- and two-step attacks together, its
# single defenders flag untriggered steps under attack about 300 times as often as the dual ones
# (0.70% against 0.0023%), and never on clean episodes; its single-step retention, 0.64 for the
# single defender against 0.56 undefended, is a slightly better point estimate, and the intervals
# overlap, as they do on these 24 episodes. The single defender flags every trigger, and still does
# not protect the return.

# %% [markdown]
# **Explanation.** The dual objective lowers the TV only where it lowers the action error. With the
# paper recipe it does: the shipped dual models' held-out action error is 34% below the single
# models' on `late` (notebook 02), and here the recovered actions follow. With the modern recipe
# the single model's action error is already small and the dual term buys none (held-out action L2
# 0.184 single, 0.185 dual, mean over 5 seeds): there is nothing for the TV to show but noise, and a
# 4-episode sample can put either defender ahead.
#
# Two more things the table says. The **return is not a function of the mean TV**: at a mean TV
# of about 0.4 the modern defenders lose nothing detectable, because one step in 20 is recovered
# with a small action error and the policy corrects it on the clean steps that follow. And the
# **maximum TV is 1 in every condition** (above 0.999; the table prints 1.000): each of them has at
# least one recovered step whose action is many sigmas from the real one.

# %%
me = s["recipes"]["modern"]["agents"]["late"]["model_error"]
pme = s["recipes"]["paper"]["agents"]["late"]["model_error"]
max_tv = {k: float(np.concatenate(v).max()) for k, v in tv.items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert (round(me["single"]["action_l2"]["mean"], 3), round(me["dual"]["action_l2"]["mean"], 3)) == (0.184, 0.185)  # shipped: data/results/summary.json
assert round(100 * (1 - pme["dual"]["action_l2"]["mean"] / pme["single"]["action_l2"]["mean"])) == 34  # shipped: data/results/summary.json
assert all(m > 0.999 for m in max_tv.values())  # live: tolerance (1.000 in every condition on every run measured)

# %% [markdown]
# ## 4. The constant $\alpha$ for Hopper, and why the bound is vacuous here
#
# **Question.** How large is the right-hand side of the bound for Hopper, and is it smaller than
# anything the value could lose anyway? **Measurement.** Hopper-v5's reward per step is a healthy
# bonus of 1 plus the forward velocity minus a small control cost; it is unbounded in principle,
# so we take the largest $|r|$ over every step recorded above, a *lower* bound on
# $\max|R|$ (a larger one only makes $\alpha$ larger). The victims were trained with $\gamma = 0.99$.
# Any two values of the same MDP differ by at most $2\max|R|/(1-\gamma)$ (each lies in
# $[-\max|R|/(1-\gamma), \max|R|/(1-\gamma)]$): a bound above that says nothing.

# %%
from rts_tutorial.course.value_bound import sa_mdp_alpha, value_range

GAMMA = 0.99
r_max = float(max(np.abs(e.trace["reward"]).max() for v in eps.values() for e in v))
alpha, v_range = sa_mdp_alpha(r_max, GAMMA), value_range(r_max, GAMMA)
print(f"max |r| seen: {r_max:.2f};  gamma / (1 - gamma)^2 = {GAMMA / (1 - GAMMA) ** 2:,.0f};  alpha = {alpha:,.0f};  "
      f"value range 2 max|R| / (1 - gamma) = {v_range:,.0f}")
for k in eps:
    print(f"{k:14s} bound with the max TV: {alpha * max_tv[k]:9,.0f}   with the mean TV: {alpha * ep_tv[k].mean():9,.0f}")
print(f"for scale: the clean undiscounted return of an episode is about {clean.mean():,.0f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.isclose(alpha / v_range, (1 + GAMMA / (1 - GAMMA) ** 2) * (1 - GAMMA))  # the ratio: gamma alone, 99.01
assert all(alpha * max_tv[k] > 98.9 * v_range for k in eps)             # live: tolerance (max TV 1.000 on every run measured: factor 99.01)
assert all(alpha * ep_tv[k].mean() > 25 * v_range for k in eps)         # live: tolerance (smallest factor 35.6, 38.0 on one CPU; above 30 on another)
assert 6 < r_max < 7 and 1.2e5 < alpha < 1.4e5 and 1200 < v_range < 1400   # live: tolerance (max|r| 6.42, 6.41 on one CPU; 6.3-6.8 on another)

# %% [markdown]
# With $\gamma = 0.99$, $\alpha = 2(1 + 9{,}900)\max|R| \approx 19{,}800\max|R|$, while no two values
# can differ by more than $200\max|R|$ (a value is a *discounted* sum, so a few hundred steps count; an
# episode's return is the undiscounted sum of 1,000, hence returns of 3,000 beside values of at most
# about 1,300). With the largest $|r|$ the cell measured (printed; between 6
# and 7 on every run we measured) that is an $\alpha$ between 120,000 and 140,000
# against a value range between 1,200 and 1,400. Since every condition's maximum TV is 1, the bound
# promises about $\alpha$ itself: **the bound is vacuous here**, for the defended agents as for the
# undefended one, by a factor of about 99; it stays vacuous even if the mean TV replaced the max
# (factor above 25). The factor does not depend on the reward scale: both sides are proportional to
# $\max|R|$, and their ratio, $(1-\gamma)[1 + \gamma/(1-\gamma)^2] = 99.01$, is set by $\gamma$ alone.
#
# **What it still teaches.**
#
# - **What to protect**: the value lost is controlled by how far the *action distribution* moves,
#   not by how far the state moves. A recovery is good if the agent acts on it as it would on the
#   truth; that is exactly the dual objective's extra term.
# - **The worst step counts**: it is a max over states, so one badly recovered state (e.g. the
#   second of a two-step burst, notebook 04) decides it, however good the average.
# - **Why long horizons make per-step guarantees weak**: $\alpha$ grows like $1/(1-\gamma)^2$, so a
#   per-step TV must be tiny for the bound to bind (Exercise 1 finds how tiny).
#
# ## 5. What the bound promises, and what it does not
#
# - It is a **worst-case** statement over states: a small TV *everywhere* implies a small value
#   loss; it does not predict the return lost in an episode (section 3: the modern defenders lose
#   nothing detectable at a mean TV near 0.4).
# - It treats the attack as a fixed map; a recovery that compounds over steps changes the states
#   visited, which the one-step TV does not capture.
# - It is silent on **detection**: a trigger the defender does not flag reaches the agent unchanged.
#
# ## Summary
#
# - For Gaussian policies with equal covariance, $D_{TV} = \operatorname{erf}(\Delta / 2\sqrt 2)$;
#   with $\sigma = 0.1$ it saturates by half an action unit.
# - The paper's trigger moves the action by many sigmas (TV near 1); RTS recoveries bring the mean
#   TV down. The dual objective lowers it further only with the paper recipe, where it also lowers
#   the action error; with the modern recipe it does not, and small samples can rank either first.
# - For Hopper at $\gamma = 0.99$, $\alpha$ is over $10^5$: the bound is about 99 times the largest
#   possible value difference. It motivates the dual objective; it guarantees nothing here.
#
# ## Exercises
#
# 1. **When would the bound say something?** Find the largest TV for which
#    $\alpha \cdot D_{TV}$ is below the value range $2\max|R|/(1-\gamma)$, and show that it does not
#    depend on the reward scale. Turn it into an action deviation at $\sigma = 0.1$ (invert the
#    closed form). What share of the recovered triggered steps of each defended condition meet it,
#    and would the bound then bind? How does the answer change at $\gamma = 0.9$?
# 2. **Why does the TV hide the dual model's improvement?** With the paper recipe, compare the
#    *action distance* $\lVert\pi(s_t) - \pi(x_t)\rVert$ on recovered steps of the single and the dual
#    defender with their TVs: by what factor does each shrink? Explain the difference from the shape
#    of the TV curve, and say which of the two numbers you would report for a defence, and why.
#
# ## Check your understanding
#
# 1. Why does the bound depend on the action *distribution*, and what must we assume to speak of a
#    TV distance for a deterministic DDPG policy?
# 2. Why does one badly recovered state decide the bound, however good the others are?
# 3. The bound is vacuous for Hopper. Name two things it still tells a defence designer.
# 4. Why does a lower mean TV not guarantee a lower return lost (or the reverse)?
#
# Solutions and answers: `solutions/05_solutions.ipynb`.
#
# ## Further reading
#
# - Zhang et al. 2020, "Robust Deep Reinforcement Learning against Adversarial Perturbations on
#   State Observations" (NeurIPS 2020): the SA-MDP and Theorem 5, the source of the TV bound and of
#   $\alpha$.
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): the same predict-compare-replace idea, on Atari, before RTS.
# - Xiong et al. 2022, "Defending Observation Attacks in Deep Reinforcement Learning via Detection
#   and Denoising" (ECML PKDD 2022): detect-and-denoise on MuJoCo, judged by return, not by a bound.
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation
#   Space" (IEEE S&P Workshops 2024): in-distribution triggers, for which the action-level view of
#   this notebook matters more than the state-level distance the detector uses.

# %% [markdown]
# **Next:** [06 · The reproduction report](06_reproduction_report.ipynb).
