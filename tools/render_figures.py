"""Render the course's shipped figures into notebooks/figures/ (frame of notebook 00, clip of notebook 03).

    python tools/render_figures.py

The clip shows one `late` episode under the paper's single-step attack (the trigger on steps 20,
40, 60, ...), undefended (left) and with the dual-objective RTS defender (right; modern recipe,
model seed 0, default operating point). Its episode seed is picked by a stated rule, searched
headless (no rendering) over the *selection* seed range, never a reported seed: the first seed on
which the undefended hopper falls after its second trigger (step > 40) and within the first
FALL_BY steps, and the defended one runs all 1,000 steps. The search and the choice are written
beside the clip (`late_single_step.json`), which notebook 03 reads and re-checks headless.

Rendering runs at about 9 frames/s on a 2-core CPU with EGL, so the clip keeps every EVERY-th
step (the marks cover the skipped steps) at a small size; it plays at FPS frames/s, about 3x
slower than real time. The camera follows the hopper (the Hopper XML's `track` camera).
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import imageio.v2 as imageio
import numpy as np
from PIL import Image, ImageDraw

from rts_tutorial.attack import AttackSchedule, TriggerWrapper, paper_trigger
from rts_tutorial.course.rendering import choose_backend, labelled_panels, render_episode, render_frame, save_gif
from rts_tutorial.defence import load_defender
from rts_tutorial.environment import make_env
from rts_tutorial.episodes import run_episode, stack_wrappers
from rts_tutorial.seeds import episode_seed
from rts_tutorial.victim import load_victim

FIGURES = Path(__file__).resolve().parent.parent / "notebooks" / "figures"
CLIP = FIGURES / "late_single_step.gif"
CHOICE = FIGURES / "late_single_step.json"
CLIP_STEPS, FALL_AFTER, FALL_BY, EVERY, FPS, SIZE, SEARCH = 240, 40, 200, 4, 10, (220, 165), 50
#: The colours :func:`~rts_tutorial.course.rendering.labelled_panels` marks triggered and flagged frames with.
MARKS = {"trigger": (220, 30, 30), "flag": (30, 160, 60)}
RULE = (
    f"the first selection-range episode seed (episode_seed('select', 0, i), i = 0, 1, ...) on which the "
    f"undefended hopper falls after step {FALL_AFTER} (its second trigger) and by step {FALL_BY}, and the "
    "defended one runs all 1,000 steps"
)


def attack(env: gym.Env) -> gym.Env:
    """The paper's single-step attack around ``env``."""
    return TriggerWrapper(env, paper_trigger(), AttackSchedule.named("single"))


def tracking(env: gym.Env) -> gym.Env:
    """Render ``env`` from the Hopper model's ``track`` camera, which follows the hopper."""
    base = env.unwrapped
    base.mujoco_renderer.camera_id = base.model.camera("track").id
    return env


def search(policy, dual) -> tuple[int, list[dict[str, int]]]:
    """Headless search for the clip's episode seed by :data:`RULE`; returns ``(index, rows searched)``."""
    rows = []
    for i in range(SEARCH):
        seed = episode_seed("select", 0, i)
        lengths = {}
        for name, wrap in (("undefended", None), ("defended", dual.wrap)):
            env = stack_wrappers(make_env(), paper_trigger(), AttackSchedule.named("single"), wrap)
            lengths[name] = run_episode(policy, env, seed).length
            env.close()
        rows.append(
            {
                "index": i,
                "seed": seed,
                "undefended_length": lengths["undefended"],
                "defended_length": lengths["defended"],
            }
        )
        print(f"seed {seed}: undefended {lengths['undefended']} steps, defended {lengths['defended']} steps")
        if FALL_AFTER < lengths["undefended"] <= FALL_BY and lengths["defended"] == 1000:
            return i, rows
    raise SystemExit(f"no episode seed among the first {SEARCH} satisfies: {RULE}")


def captioned(frames: list[np.ndarray], every: int) -> list[np.ndarray]:
    """Add a strip under each frame: the step shown, and what the red and green bars mean."""
    out = []
    for i, frame in enumerate(frames):
        img = Image.new("RGB", (frame.shape[1], frame.shape[0] + 40), (255, 255, 255))
        img.paste(Image.fromarray(frame), (0, 0))
        draw = ImageDraw.Draw(img)
        y = frame.shape[0] + 2
        draw.text((4, y), f"step {i * every}", fill=(0, 0, 0))
        draw.rectangle([64, y + 2, 74, y + 10], fill=MARKS["trigger"])
        draw.text((78, y), "trigger fired", fill=(0, 0, 0))
        draw.rectangle([168, y + 2, 178, y + 10], fill=MARKS["flag"])
        draw.text((182, y), "defender flagged", fill=(0, 0, 0))
        draw.text((4, y + 13), f"both attacked on steps 20, 40, 60, ...; 1 frame = {every} steps", fill=(0, 0, 0))
        draw.text((4, y + 25), "the returns count the steps shown", fill=(0, 0, 0))
        out.append(np.asarray(img))
    return out


def few_colours(frames: list[np.ndarray], n: int = 32) -> list[np.ndarray]:
    """Map every frame onto one palette of ``n`` colours (the marks' exact colours kept), so the GIF stays small."""
    exact = [MARKS["trigger"], MARKS["flag"], (0, 0, 0), (255, 255, 255)]
    sample = Image.fromarray(np.concatenate(frames[::5], axis=0)).quantize(n - len(exact), Image.Quantize.MEDIANCUT)
    colours = list(sample.getpalette()[: 3 * (n - len(exact))]) + [v for c in exact for v in c]
    palette = Image.new("P", (1, 1))
    palette.putpalette(colours + [0] * (768 - len(colours)))
    return [
        np.asarray(Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE).convert("RGB"))
        for f in frames
    ]


def main() -> None:
    print("backend:", choose_backend())
    FIGURES.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(FIGURES / "hopper_reset_seed0.png", render_frame(0))
    policy, _ = load_victim("late")
    dual = load_defender("late", "dual", 0)
    index, rows = search(policy, dual)
    chosen = rows[-1]
    seed = chosen["seed"]
    und = render_episode(policy, CLIP_STEPS, seed, lambda e: attack(tracking(e)), *SIZE, every=EVERY)
    dfd = render_episode(policy, CLIP_STEPS, seed, lambda e: dual.wrap(attack(tracking(e))), *SIZE, every=EVERY)
    if und.length != chosen["undefended_length"] or not und.fell or dfd.fell:
        raise SystemExit(
            "the rendered episodes differ from the headless search; the clip would not show what it claims"
        )
    frames = captioned(labelled_panels({"undefended": und, "dual-objective RTS": dfd}), EVERY)
    save_gif(few_colours(frames), CLIP, fps=FPS)
    choice = {
        "rule": RULE,
        "agent": "late",
        "attack": "single",
        "defender": {"objective": "dual", "recipe": "modern", "model_seed": 0, "threshold": "default"},
        "index": index,
        "seed": seed,
        "searched": rows,
        "clip_steps": CLIP_STEPS,
        "every": EVERY,
        "fps": FPS,
        "frames": len(frames),
        "undefended": {"length": und.length, "fell": und.fell, "return_in_clip": round(und.ret, 1)},
        "defended": {
            "length_in_clip": dfd.length,
            "fell": dfd.fell,
            "return_in_clip": round(dfd.ret, 1),
            "flagged_frames": int(sum(dfd.flagged)),
            "triggered_frames": int(sum(dfd.triggered)),
        },
        "made_by": "python tools/render_figures.py",
    }
    CHOICE.write_text(json.dumps(choice, indent=1) + "\n")
    print(
        f"wrote {CLIP.name} ({CLIP.stat().st_size // 1024} KB, episode seed {seed}, {len(frames)} frames)",
        f"and {CHOICE.name}",
    )


if __name__ == "__main__":
    main()
