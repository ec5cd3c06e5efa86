"""Write the course notebooks from tools/nbXX.py (then execute them with tools/execute_notebooks.sh)."""

import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from nbtools import build  # noqa: E402

NAMES = {"nb00": "00_mdp_and_backdoor_setup", "nb01": "01_poisoning_ddpg", "nb02": "02_dynamics_models",
         "nb03": "03_tv_distance_bound", "nb04": "04_single_step_attack", "nb05": "05_two_step_attack"}

if __name__ == "__main__":
    root = Path(__file__).resolve().parent.parent / "notebooks"
    which = sys.argv[1:] or list(NAMES)
    for mod in which:
        m = importlib.import_module(mod)
        build(m.CELLS, str(root / f"{NAMES[mod]}.ipynb"))
        build(m.SOLUTIONS, str(root / "solutions" / f"{NAMES[mod][:2]}_solutions.ipynb"))
        print("wrote", NAMES[mod])
