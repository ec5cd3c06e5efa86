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
# # Solutions to deep dive 07 (five victims)
#
# **Learning goals.** Check your answers to deep dive 07's exercises and quiz.
#
# **Prerequisites.** Deep dive 07.
#
# **Run time:** about 10 s on a 2-core CPU (measured). Every number comes from the shipped full run.
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.course import load_results

s = load_results()["summary"]
pool = s["pool"]

# %% [markdown]
# **Exercise 1. Holm by hand.** Sort the $m = 14$ raw p-values, $p_{(1)} \le \dots \le p_{(m)}$;
# the $k$-th smallest is multiplied by $m - k + 1$, each adjusted value is raised to the largest one
# before it (the step-down never lets a larger p look more significant than a smaller one), and
# capped at 1:

# %%
DECIDING = {"two_step_dual_rescues": "dual_minus_single", "backdoor_is_specific": "retention_gap"}


def my_holm(p):
    p = np.asarray(p, dtype=float)
    order = np.argsort(p)
    adjusted = np.minimum(1.0, np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order]))
    out = np.empty_like(adjusted)
    out[order] = adjusted
    return out


rows = pool["claims"]
raw = [r["measures"][DECIDING.get(r["id"], "retention")]["p"] for r in rows]
mine = my_holm(raw)
for r, p, q in zip(rows, raw, mine):
    print(f"{r['id']:38s} {r['recipe'] or '-':6s} {r['operating_point'] or '-':15s} p {p:.4f} -> Holm {q:.3f}; "
          f"CI verdict {r['verdict_ci']}, at Holm's level {r['verdict']}")
only_ci = [(r["id"], r["recipe"], r["operating_point"]) for r in rows if r["verdict_ci"] != r["verdict"]]
print("decided by the CI, not at Holm's level:", only_ci, "| largest raw p that could stand:", round(0.05 / len(rows), 4))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert len(rows) == 14 and np.array_equal(mine, [r["p_holm"] for r in rows])  # shipped: data/results/summary.json (the same arithmetic)
assert only_ci == [("single_step_single_objective_as_paper", "modern", op) for op in ("default", "paper_threshold")]  # shipped: data/results/summary.json
assert {round(r["p_holm"], 3) for r in rows if r["verdict_ci"] != r["verdict"]} == {0.516} and round(min(raw), 4) == 0.0039  # shipped: data/results/summary.json
assert min(raw) > 0.05 / len(rows)  # shipped: data/results/summary.json (even the smallest p misses Holm's level)
assert {round(r["p_holm"], 3) for r in rows if r["id"] == "two_step_dual_rescues" and r["recipe"] == "paper"} == {0.055}  # shipped: data/results/summary.json

# %% [markdown]
# Two rows are decided by their 95% CI and not at Holm's level: the modern recipe's single-objective
# defender keeps *more* than the paper's 0.74 (CI verdict "does not"), at both operating points, but
# their raw p of 0.043, multiplied by 12, becomes 0.516. In a table of 14 tests the smallest p is
# multiplied by 14, so no raw p above $0.05 / 14 \approx 0.0036$ can stand. The smallest here, 0.0039
# (the paper recipe's two-step gain of dual over single), misses it by a hair: its adjusted p is
# 0.055. Fourteen tests on five victims ask for much more evidence than one test on one.

# %% [markdown]
# **Exercise 2. One victim at a time.** Modern recipe, single-step attack, default operating point:

# %%
row = next(r for r in rows if (r["id"], r["recipe"], r["operating_point"]) == ("single_step_dual_keeps_return", "modern", "default"))
per = row["per_victim"]
for v, x in per.items():
    ci = x["measures"]["retention"]["ci95"]
    print(f"{v:12s}: retention {x['measures']['retention']['mean']:.2f} [{ci[0]:.2f}, {ci[1]:.2f}] over {x['n']} episodes: {x['verdict']}")
split = row["measures"]["retention"]["variance_split"]
print("shares of the pooled mean's variance:", split["shares"], "| episode term / CI width:",
      round(split["episode_width_share"], 2), "| episodes a model seed for a quarter:", split["episodes_for_quarter"],
      "| now:", pool["episodes_per_condition"] // len(pool["model_seeds"]))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert {v for v, x in per.items() if x["verdict"] == "reproduces"} == {"late", "poisoned_s4", "poisoned_s5"}  # shipped: data/results/summary.json
assert {v for v, x in per.items() if x["verdict"] == "inconclusive"} == {"poisoned_s2", "poisoned_s3"}  # shipped: data/results/summary.json
assert [round(c, 2) for c in per["poisoned_s2"]["measures"]["retention"]["ci95"]] == [0.38, 1.43]  # shipped: data/results/summary.json
assert [round(c, 2) for c in per["poisoned_s3"]["measures"]["retention"]["ci95"]] == [0.61, 2.07]  # shipped: data/results/summary.json
assert [round(c, 2) for c in per["poisoned_s5"]["measures"]["retention"]["ci95"]] == [0.99, 1.01]  # shipped: data/results/summary.json
assert split["shares"] == {"victim": 0.0, "model_seed": 0.0, "episode": 1.0} and round(split["episode_width_share"], 2) == 0.95  # shipped: data/results/summary.json
assert split["episodes_for_quarter"] == 30 and pool["episodes_per_condition"] // len(pool["model_seeds"]) == 2  # shipped: data/results/summary.json
assert row["verdict"] == "inconclusive" and row["victims_to_decide"] == 19  # shipped: data/results/summary.json

# %% [markdown]
# Three of the five victims reproduce on their own (`late`, `poisoned_s4`, `poisoned_s5`); the other
# two are inconclusive, with CIs from 0.38 to 1.43 and from 0.61 to 2.07. A majority vote would call
# the claim reproduced, but it throws away how sure each victim's verdict is: a victim whose CI spans
# more than a factor of three counts as much as one pinned to 0.99-1.01, and "3 of 5" says nothing
# about the next training run. The pooled CI keeps both.
#
# Here the width comes from the episodes: the method-of-moments split puts all of the pooled mean's
# variance on the episode level (the victim and model-seed components are estimated at 0, a negative
# estimate set to 0), and the episode term alone is 0.95 of the CI's width. More episodes would
# narrow it: about 30 a model seed, against 2 now, would bring the episode term down to a quarter of
# the width. With 6 episodes a victim the differences between victims are hidden in the episode noise,
# so a component estimated at 0 does not show that the victims agree; the row's other answer, about 19
# victims, is the one that speaks to another training run.

# %% [markdown]
# ## Check your understanding: answers
#
# 1. **Victims, then seeds, then episodes.** Episodes of one victim share its training run, and
#    episodes of one model seed share its model: they are not independent draws. Resampling all
#    episodes as one sample treats 30 episodes as 30 independent runs and gives a CI that says how a
#    verdict moves with other episodes, not with another training run. Resampling victims first puts
#    the run-to-run spread into the CI.
# 2. **Five victims.** A percentile bootstrap over five clusters has few distinct resamples and no
#    small-sample correction, so its interval is too narrow. The pooled CI is the hull of it and the
#    victim-level Student-t interval; at the paper's threshold the bootstrap alone, [0.91, 1.37],
#    would have said "reproduces" where the hull does not.
# 3. **A real gain, not credited.** The rule asks for three things: dual minus single above 0, dual
#    at least 0.85 and single at most 0.50. The first holds (0.67 [0.36, 0.98]); over victims the
#    single-objective defender's interval, [-0.24, 0.90], straddles 0.50, and about 113 victims would
#    decide it. The claim is the collapse *and* the rescue, and only the rescue is shown.
# 4. **Same detection, different recovery.** Both flag every triggered step. Box + hold gives the
#    agent its last observation again, twice in a row under the two-step attack, and a balancing
#    hopper acting on a stale state falls; RTS gives it a prediction of the state, close enough to
#    act on. Under the single-step attack one held step is usually survivable, so the gain's CI,
#    [-0.05, 0.52], includes 0.
# 5. **Against the controls.** The paper's trigger is so far out of range that it throws a clean
#    actor off too: the untargeted trigger leaves the clean controls 1% of their return under the
#    two-step attack, less than the poisoned victims keep. A poisoned victim's loss is evidence of a
#    backdoor only where it exceeds what the trigger does to an agent that never learned one, and a
#    defender can be credited with resisting a backdoor only where the backdoor is shown to work.
