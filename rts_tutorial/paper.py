"""The paper's reported numbers (Hopper), for side-by-side tables. Source: PROTOCOL.md / the paper.

These are the *paper's* figures, quoted; none of our results is hard-coded anywhere.
The paper's agents: ``early`` = 500K steps, ``late`` = 800K steps.
"""

PAPER_RETURNS = {
    "early": {"clean": 1523.09,
              "single": {"attacked": 1246.96, "single_objective": 1526.24, "dual_objective": 1515.84},
              "two-step": {"attacked": 112.08, "single_objective": 112.89, "dual_objective": 1340.88}},
    "late": {"clean": 2994.43,
             "single": {"attacked": 998.28, "single_objective": 2213.60, "dual_objective": 3112.66},
             "two-step": {"attacked": 63.84, "single_objective": 679.38, "dual_objective": 3084.50}},
}

#: The paper's "L2 distance" table; its code computed a per-dimension MSE over the first 20 steps
#: of one episode.
PAPER_MODEL_ERROR = {
    "early": {"state": {"single": 0.1715, "dual": 0.3125}, "action": {"single": 0.3525, "dual": 0.0796}},
    "late": {"state": {"single": 0.4099, "dual": 0.6304}, "action": {"single": 0.7043, "dual": 0.3941}},
}
