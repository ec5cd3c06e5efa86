"""The course's colours, one meaning each, shared by every figure (the lessons, the stress report): the
Okabe-Ito palette, which readers with any common colour-vision deficiency can tell apart.

Trajectories: the true state black, what the agent acted on bluish green (dashed), triggered steps vermillion,
flagged steps blue. Conditions: the undefended agent vermillion, the single-objective defender orange, the
dual-objective one blue, each with its own marker (:data:`OBJECTIVE_MARKERS`); the recovery rule is the line
style (``resync`` dashed). Dynamics recipes have hues of their own (:data:`RECIPE_COLOURS`), and so have lines
that stand for victims (:data:`VICTIM_COLOURS`). :data:`OKABE_ITO` is the colour cycle ``course.setup`` gives
matplotlib, so that a figure drawn without explicit colours is colour-blind safe too.
"""

from __future__ import annotations

__all__ = [
    "ACTED_ON",
    "FLAGGED",
    "OBJECTIVE_MARKERS",
    "OKABE_ITO",
    "RECIPE_COLOURS",
    "TRIGGERED",
    "TRUE_STATE",
    "VICTIM_COLOURS",
    "condition_style",
]

#: Okabe & Ito (2008), "Color Universal Design": orange, sky blue, bluish green, yellow, blue, vermillion,
#: reddish purple, black.
OKABE_ITO = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000")
_ORANGE, _SKY, _GREEN, _YELLOW, _BLUE, _VERMILLION, _PURPLE, _BLACK = OKABE_ITO

TRUE_STATE, ACTED_ON, TRIGGERED, FLAGGED = _BLACK, _GREEN, _VERMILLION, _BLUE

#: Colours for lines that stand for victims (not conditions): none of the conditions' colours, then greys.
VICTIM_COLOURS = (_PURPLE, _SKY, _GREEN, "#7F7F7F", _YELLOW, "#4D4D4D")

#: Colours for lines that stand for dynamics recipes (a sweep drawn once per recipe).
RECIPE_COLOURS = {"paper": _PURPLE, "modern": _SKY}

#: A condition's colour by its objective (``none``: undefended), beside the trajectory colours' meanings.
_OBJECTIVE_COLOURS = {"none": _VERMILLION, "undefended": _VERMILLION, "single": _ORANGE, "dual": _BLUE}

#: A condition's marker by its objective: the second cue beside the colour.
OBJECTIVE_MARKERS = {"none": "x", "undefended": "x", "single": "s", "dual": "o"}


def condition_style(condition: str) -> dict[str, object]:
    """Line style of a condition label such as ``dual/resync`` or ``undefended``: colour and marker by objective,
    the line style by recovery rule (``resync`` dashed), and the label itself.

    >>> condition_style("dual/resync")["color"], condition_style("dual/resync")["ls"]
    ('#0072B2', '--')
    >>> condition_style("undefended")["color"], condition_style("single/paper")["marker"]
    ('#D55E00', 's')
    """
    objective, _, recovery = condition.partition("/")
    colour = _OBJECTIVE_COLOURS.get(objective, "#7F7F7F")
    marker = OBJECTIVE_MARKERS.get(objective, "d")
    return {"color": colour, "ls": "--" if recovery == "resync" else "-", "marker": marker, "ms": 3, "label": condition}
