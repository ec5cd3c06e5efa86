"""The course's colours, one meaning each, shared by every figure (notebooks 03-10, the stress report).

Trajectories: the true state black, what the agent acted on green (dashed), triggered steps red, flagged
steps blue. Conditions: the undefended agent red, the single-objective defender orange, the dual-objective
one blue; the ``resync`` recovery rule is drawn dashed in its objective's colour. Lines that stand for
victims use colours of their own (:data:`VICTIM_COLOURS`).
"""

from __future__ import annotations

__all__ = ["TRUE_STATE", "ACTED_ON", "TRIGGERED", "FLAGGED", "VICTIM_COLOURS", "RECIPE_COLOURS", "condition_style"]

TRUE_STATE, ACTED_ON, TRIGGERED, FLAGGED = "k", "tab:green", "tab:red", "tab:blue"

#: Colours for lines that stand for victims (not conditions): none of the conditions' or trajectories' colours.
VICTIM_COLOURS = ("tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink", "tab:grey")

#: Colours for lines that stand for dynamics recipes (a sweep drawn once per recipe).
RECIPE_COLOURS = {"paper": "tab:purple", "modern": "tab:brown"}

#: A condition's colour by its objective (``none``: undefended), beside the trajectory colours' meanings.
_OBJECTIVE_COLOURS = {"none": "tab:red", "undefended": "tab:red", "single": "tab:orange", "dual": "tab:blue"}


def condition_style(condition: str) -> dict[str, object]:
    """Line style of a condition label such as ``dual/resync`` or ``undefended``: colour by objective, dashed
    for ``resync``, a marker, and the label itself.

    >>> condition_style("dual/resync")["color"], condition_style("dual/resync")["ls"]
    ('tab:blue', '--')
    >>> condition_style("undefended")["color"]
    'tab:red'
    """
    objective, _, recovery = condition.partition("/")
    colour = _OBJECTIVE_COLOURS.get(objective, "tab:grey")
    return {"color": colour, "ls": "--" if recovery == "resync" else "-", "marker": "o", "ms": 3, "label": condition}
