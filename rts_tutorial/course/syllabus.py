"""The course's lessons in reading order: the core path (the paper) and the optional deep dives.

The files in ``notebooks/`` are numbered in this order, so that JupyterLab's file list is the reading
order. The core path teaches the paper in its own order, one lesson a lab (at most about
:data:`CORE_WORDS` words of prose); each deep dive is optional, stands on the core lessons alone, and
holds at most about :data:`DEEP_DIVE_WORDS`. Every lesson ends with a ``**Next:**`` line naming the
lesson after it (:func:`next_line`). ``tests/test_course_shape.py`` holds the notebooks to all of this.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

__all__ = [
    "CORE_WORDS",
    "DEEP_DIVE_WORDS",
    "LESSONS",
    "Lesson",
    "lesson",
    "next_line",
    "prose_words",
]

#: The most words of markdown prose a core lesson holds (about 90 minutes with its exercises).
CORE_WORDS = 2_500
#: The most words of markdown prose a deep dive holds.
DEEP_DIVE_WORDS = 3_000


@dataclass(frozen=True)
class Lesson:
    """One notebook of the course.

    :param stem: its file name in ``notebooks/`` without ``.ipynb`` (the number is its place).
    :param title: what it teaches, as its heading says after the number.
    :param part: ``"core"`` (the paper, in order) or ``"deep dive"`` (optional, beyond the paper).
    """

    stem: str
    title: str
    part: Literal["core", "deep dive"]

    @property
    def number(self) -> str:
        """The two digits its file name starts with."""
        return self.stem[:2]


#: Every lesson, in reading order.
LESSONS: tuple[Lesson, ...] = (
    Lesson("00_mdp_and_backdoor_setup", "Hopper as an MDP, and the backdoor threat model", "core"),
    Lesson("01_poisoning_ddpg", "Poisoning DDPG: the injection stage", "core"),
    Lesson("02_dynamics_models", "Dynamics models: single and dual objective, two training recipes", "core"),
    Lesson("03_single_step_attack", "The single-step attack", "core"),
    Lesson("04_two_step_attack", "The two-step attack", "core"),
    Lesson("05_tv_distance_bound", "The total-variation bound", "core"),
    Lesson("06_reproduction_report", "The reproduction report", "core"),
    Lesson("07_victim_pool", "Deep dive: five victims, and what their statistics decide", "deep dive"),
    Lesson("08_baselines", "Deep dive: does the learned model add anything? Baseline defenders", "deep dive"),
    Lesson("09_recipe_factorial", "Deep dive: which recipe factor makes the dual term pay?", "deep dive"),
    Lesson("10_breaking_rts", "Deep dive: breaking RTS", "deep dive"),
    Lesson("11_other_backdoors", "Deep dive: backdoors the detector was not built for", "deep dive"),
    Lesson("12_capstone", "Deep dive: the capstone", "deep dive"),
)


def lesson(stem: str) -> Lesson:
    """The lesson of a notebook stem.

    :param stem: e.g. ``"03_single_step_attack"``.
    :raises KeyError: naming the stem and the lessons there are.
    """
    for one in LESSONS:
        if one.stem == stem:
            return one
    raise KeyError(f"no lesson {stem!r}; the lessons are {[one.stem for one in LESSONS]}")


def next_line(stem: str) -> str:
    """The ``**Next:**`` line a lesson ends with: a link to the lesson after it, or the end of the course.

    :param stem: the lesson's stem.
    """
    i = [one.stem for one in LESSONS].index(lesson(stem).stem)
    if i + 1 == len(LESSONS):
        return "**Next:** this is the last lesson; the project's pages are listed in [the README](../README.md)."
    after = LESSONS[i + 1]
    optional = " (optional)" if after.part == "deep dive" else ""
    return f"**Next:** [{after.number} · {after.title}]({after.stem}.ipynb){optional}."


_FENCE = re.compile(r"```.*?```", re.S)
_DISPLAY_MATH = re.compile(r"\$\$.*?\$\$", re.S)
_INLINE_MATH = re.compile(r"\$[^$\n]+\$")
_TABLE_ROW = re.compile(r"^\s*\|.*$", re.M)


def prose_words(markdown: str) -> int:
    """The words of prose in a lesson's markdown: fenced code, maths and table rows left out.

    :param markdown: the markdown cells' text, joined.
    """
    text = _TABLE_ROW.sub(" ", _INLINE_MATH.sub(" ", _DISPLAY_MATH.sub(" ", _FENCE.sub(" ", markdown))))
    return len(re.findall(r"[A-Za-z0-9][\w'’.,;:-]*", text))
