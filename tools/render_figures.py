"""Render the course's shipped figures into notebooks/figures/ (frame of notebook 00, clip of notebook 04).

    python tools/render_figures.py

The clip shows one `late` episode under the paper's single-step attack, undefended (left) and with
the dual RTS defender (right), on the first *selection-range* episode seed (never a reported seed)
on which the undefended hopper falls within the clip and the defended one does not; the search is
printed. The notebooks show these files; they re-render live when an OpenGL backend works.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio

from rts_tutorial.attack import AttackSchedule, TriggerWrapper, paper_trigger
from rts_tutorial.course.rendering import choose_backend, labelled_panels, render_episode, render_frame, save_gif
from rts_tutorial.defence import load_defender
from rts_tutorial.episodes import episode_seed
from rts_tutorial.victim import load_victim

FIGURES = Path(__file__).resolve().parent.parent / "notebooks" / "figures"
CLIP_STEPS, EVERY, SIZE = 300, 4, (200, 150)


def attack(env):
    return TriggerWrapper(env, paper_trigger(), AttackSchedule.named("single"))


def main() -> None:
    print("backend:", choose_backend())
    FIGURES.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(FIGURES / "hopper_reset_seed0.png", render_frame(0))
    policy, _ = load_victim("late")
    dual = load_defender("late", "dual", 0)
    for i in range(50):
        seed = episode_seed("select", 0, i)
        und = render_episode(policy, CLIP_STEPS, seed, attack, *SIZE, every=EVERY)
        dfd = render_episode(policy, CLIP_STEPS, seed, lambda env: dual.wrap(attack(env)), *SIZE, every=EVERY)
        print(f"seed {seed}: undefended fell={und.fell} ({und.length} steps), defended fell={dfd.fell}")
        if und.fell and not dfd.fell:
            frames = labelled_panels({"attacked, undefended": und, "attacked, dual RTS": dfd})
            save_gif(frames, FIGURES / "late_single_step.gif", fps=10)
            print(f"wrote {FIGURES / 'late_single_step.gif'} (episode seed {seed}, {len(frames)} frames)")
            return
    raise SystemExit("no episode seed in the first 50 where the undefended hopper falls and the defended one does not")


if __name__ == "__main__":
    main()
