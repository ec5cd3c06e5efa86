"""The course's notebook side: set-up, figures (:mod:`.plots`) and rendered clips (:mod:`.rendering`).

:func:`setup` seeds everything and sets PNG figures; it does not touch rendering, which picks its
OpenGL backend itself when a frame is first asked for.
"""

from __future__ import annotations

import os
import random

import numpy as np

__all__ = ["setup", "FULL_LENGTH"]

#: Set ``RTS_FULL=1`` to run notebooks at full length (full training); off by default.
FULL_LENGTH = os.environ.get("RTS_FULL", "0") == "1"


def setup(seed: int = 0) -> int:
    """Seed Python, NumPy and torch; one torch thread; PNG figures; quiet progress bars. Returns ``seed``.

    :param seed: the notebook's seed.
    """
    import torch

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    try:
        from IPython import get_ipython

        ip = get_ipython()
        if ip is not None:
            ip.run_line_magic("matplotlib", "inline")
            ip.run_line_magic("config", "InlineBackend.figure_formats = ['png']")
    except ImportError:
        pass
    np.set_printoptions(precision=3, suppress=True)
    return seed
