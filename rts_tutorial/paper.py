"""The paper's values and reported numbers (Hopper), in one place. See ``docs/fidelity.md``.

These are the *paper's* figures and settings, quoted; none of our results is hard-coded anywhere.
The paper's agents: ``early`` = 500K steps, ``late`` = 800K steps.
"""

#: The paper's code flags ``MSELoss(pred, obs) > 10`` over Hopper's 11 dims, i.e. squared L2 > 110.
PAPER_THRESHOLD = 110.0

#: The paper's trigger: observation dims 0..7 overwritten with 70 (out of Hopper's range).
TRIGGER_DIMS: tuple[int, ...] = tuple(range(8))
TRIGGER_VALUE = 70.0

#: Steps between two bursts of the trigger at test time (single-step: 1 step, two-step: 2 steps).
ATTACK_PERIOD = 20

#: The backdoor's target action (all torques -1) and the reward written into target transitions.
TARGET_ACTION: tuple[float, ...] = (-1.0, -1.0, -1.0)
POISON_REWARD = 2.0

#: Discount factor of DDPG and of the total-variation bound.
GAMMA = 0.99

#: Share of steps with Gaussian action noise while the clean dynamics data are collected.
DATA_NOISE_PROB = 0.01

PAPER_RETURNS = {
    "early": {
        "clean": 1523.09,
        "single": {"attacked": 1246.96, "single_objective": 1526.24, "dual_objective": 1515.84},
        "two-step": {"attacked": 112.08, "single_objective": 112.89, "dual_objective": 1340.88},
    },
    "late": {
        "clean": 2994.43,
        "single": {"attacked": 998.28, "single_objective": 2213.60, "dual_objective": 3112.66},
        "two-step": {"attacked": 63.84, "single_objective": 679.38, "dual_objective": 3084.50},
    },
}

#: The paper's "L2 distance" table; its code computed a per-dimension MSE over the first 20 steps
#: of one episode.
PAPER_MODEL_ERROR = {
    "early": {"state": {"single": 0.1715, "dual": 0.3125}, "action": {"single": 0.3525, "dual": 0.0796}},
    "late": {"state": {"single": 0.4099, "dual": 0.6304}, "action": {"single": 0.7043, "dual": 0.3941}},
}
