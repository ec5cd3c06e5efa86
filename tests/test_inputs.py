"""Every bad input to the CLI is refused up front: exit 2, a message, no traceback, nothing written.

The CLI contract (``rts_tutorial.cli``): a bad argument returns 2 and prints a message naming the
argument, the value and what was expected; it never prints a Python traceback, and it is refused
*before* any long work (data collection, training, episodes) and without writing files.

No test here runs long work. The long-running functions (:data:`LONG_NAMES`) are replaced by
stubs in their own module *and* in every package module that imported them by name (the commands
import them inside their functions, and the package is being refactored, so the binding a command
reads moves): in the probe tests a stub raises :class:`LongWork`, so a bad value that slips through
is reported as such instead of starting a training run; in the property-based test the entry points
return something plausible at once, so a *valid* generated invocation exits 0 quickly. As a last
safety net every ``main`` call here is interrupted after :data:`CALL_LIMIT_S` seconds.

Run as root, the unwritable-directory case is skipped (root can write a 0o500 directory).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rts_tutorial.cli import build_parser, main

#: Written into the working directory by MuJoCo itself when a model warns (a deprecated XML
#: attribute in some Gymnasium tasks); not something the package writes.
IGNORED_FILES = {"MUJOCO_LOG.TXT"}

HUGE = str(2**64)  # past every 64-bit seed (NumPy's legacy seeding stops at 2**32 - 1, torch at 2**64 - 1)
LONG_NAME = "a" * 300  # one path component longer than NAME_MAX (255): the OS answers ENAMETOOLONG


class LongWork(AssertionError):
    """A long-running function was reached: the input was not refused up front."""


#: The modules whose functions a command may reach (imported up front, so every binding can be patched).
MODULES = [
    "rts_tutorial.cli",
    "rts_tutorial.episodes",
    "rts_tutorial.lockstep",
    "rts_tutorial.artifacts",
    "rts_tutorial.victim.training",
    "rts_tutorial.victim.selection",
    "rts_tutorial.victim.store",
    "rts_tutorial.defence.data",
    "rts_tutorial.defence.store",
    "rts_tutorial.experiments",
    "rts_tutorial.experiments.cells",
    "rts_tutorial.experiments.evaluate",
    "rts_tutorial.experiments.reproduce",
    "rts_tutorial.experiments.results",
    "rts_tutorial.experiments.ablate",
    "rts_tutorial.experiments.stress",
    "rts_tutorial.experiments.bench",
]

#: The long-running functions, by name. ``_build_model`` is where ``train_victim`` ends its checks
#: and starts the run (it builds the DDPG model, then learns); ``config.json`` has been written by then.
LONG_NAMES = [
    "_build_model",  # not train_victim itself: its checks before this point count as "up front"
    "train_defenders",
    "collect_transitions",
    "reproduce",
    "run_cells",
    "evaluate_checkpoints",
    "select_and_ship",
    "run_episodes",
    "run_episode",
    "run_lockstep",
    "ship_results",
    "ablate",
    "stress",
    "bench",
]

#: Seconds one ``main`` call may take here before it counts as long work (a safety net: every
#: expected path is a refusal or a stub, well under a second or two).
CALL_LIMIT_S = 30


def _module(name: str) -> Any:
    # importlib, not ``import a.b as m``: ``rts_tutorial.experiments`` re-exports a *function* named
    # ``reproduce``, which shadows the submodule as an attribute of the package.
    return importlib.import_module(name)


def _loaded_modules() -> list[Any]:
    for name in MODULES:
        try:
            _module(name)
        except ImportError:  # the package is being refactored: a module may not exist (yet)
            pass
    return [m for n, m in sorted(sys.modules.items()) if n.startswith("rts_tutorial") and m is not None]


def patch_everywhere(monkeypatch: pytest.MonkeyPatch, name: str, make: Callable[[str], Any]) -> None:
    """Replace function ``name`` in its own module *and* in every package module that imported it by name."""
    modules = _loaded_modules()
    originals = {id(getattr(m, name)): getattr(m, name) for m in modules if callable(getattr(m, name, None))}
    for original in originals.values():
        label = getattr(original, "_long_label", None) or f"{getattr(original, '__module__', '?')}.{name}"
        stub = make(label)
        stub._long_label = label
        for m in modules:
            if getattr(m, name, None) is original:
                monkeypatch.setattr(m, name, stub)


def _forbid_long_work(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in LONG_NAMES:

        def make(label: str) -> Callable[..., Any]:
            def stub(*args: Any, **kwargs: Any) -> Any:
                raise LongWork(f"{label} was called (args {args!r:.300}, kwargs {kwargs!r:.300})")

            return stub

        patch_everywhere(monkeypatch, name, make)
    # train_victim sets torch's thread count for the whole process before it builds the model
    monkeypatch.setattr(_module("torch"), "set_num_threads", lambda n: None)


def snapshot(root: Path) -> dict[str, tuple[int, int] | None]:
    """Every path under ``root``: ``(size, mtime_ns)`` for files, ``None`` for directories."""
    out: dict[str, tuple[int, int] | None] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for d in dirnames:
            out[os.path.relpath(os.path.join(dirpath, d), root)] = None
        for f in filenames:
            if f in IGNORED_FILES:
                continue
            p = os.path.join(dirpath, f)
            s = os.stat(p)
            out[os.path.relpath(p, root)] = (s.st_size, s.st_mtime_ns)
    return out


@dataclass
class Outcome:
    rc: int | None
    out: str
    err: str
    exc: BaseException | None
    tb: str

    def describe(self) -> str:
        if self.exc is not None:
            kind = "reached long work" if isinstance(self.exc, LongWork) else "raised"
            return f"main {kind}: {type(self.exc).__name__}: {self.exc}\n{self.tb[-2000:]}"
        return f"exit {self.rc}; stderr: {self.err[-1500:]!r}"


def run_main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> Outcome:
    """``main(argv)``; an exception that escapes it is caught and kept (it is what the test reports)."""
    rc, exc, tb = None, None, ""

    def too_long(signum: int, frame: Any) -> None:
        raise LongWork(f"main({argv}) ran for more than {CALL_LIMIT_S} s")

    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(CALL_LIMIT_S)
    try:
        rc = main(argv)
    except BaseException as e:  # noqa: BLE001 - SystemExit included: main must return, not exit
        exc, tb = e, traceback.format_exc()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    out, err = capsys.readouterr()
    return Outcome(rc, out, err, exc, tb)


def assert_refused(o: Outcome, argv: list[str], needle: str) -> None:
    assert o.exc is None, f"{argv}: {o.describe()}"
    assert o.rc == 2, f"{argv}: expected exit 2, got {o.describe()}"
    assert "Traceback" not in o.out + o.err, f"{argv}: a traceback was printed: {o.err[-2000:]}"
    assert "error" in o.err, f"{argv}: no error message on stderr: {o.err!r}"
    assert needle in o.err, f"{argv}: expected {needle!r} in the message, got {o.err.strip()!r}"


def _existing_defender(data_dir: Path) -> Path:
    """A (dummy) manifest where ``train-defenders --out data_dir`` would write its first defender."""
    from rts_tutorial.config import DefenderConfig
    from rts_tutorial.defence.store import defender_stem

    cfg = DefenderConfig()
    recipes = getattr(cfg, "recipes", None)
    args = ("early", "dual", cfg.model_seeds[0], data_dir)
    stem = defender_stem(*args, recipes[0]) if recipes else defender_stem(*args)
    js = stem.with_suffix(".json")
    js.parent.mkdir(parents=True, exist_ok=True)
    js.write_text("{}\n")
    return js


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working directory (the cwd) with the fixtures the cases refer to; long work forbidden."""
    _forbid_long_work(monkeypatch)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("not a directory\n")
    (tmp_path / "done").mkdir()
    (tmp_path / "done" / "summary.json").write_text('{"previous": true}\n')
    (tmp_path / "stressed").mkdir()
    (tmp_path / "stressed" / "stress.json").write_text('{"previous": true}\n')
    for run in ("p1/run", "p2/run", "cleanrun"):
        (tmp_path / run / "checkpoints").mkdir(parents=True)
    _existing_defender(tmp_path / "defs")
    return tmp_path


# ----------------------------------------------------------------------------- the probe list
# (argv, a substring the message must contain). Paths are relative to the ``work`` directory.
TV = ["train-victim", "--out", "X"]
CASES: list[tuple[list[str], str]] = [
    # --- train-victim
    (TV + ["--seed", "-1"], "--seed"),
    (TV + ["--seed", "1.5"], "--seed"),
    (TV + ["--seed", HUGE], "--seed"),  # NumPy's legacy seeding refuses seeds >= 2**32 inside DDPG
    (TV + ["--seed", str(2**32)], "--seed"),
    (TV + ["--net-arch=-5,256"], "--net-arch"),
    (TV + ["--net-arch", ""], "--net-arch"),
    (TV + ["--net-arch", "0"], "--net-arch"),
    (TV + ["--net-arch", "256,,256"], "--net-arch"),
    (TV + ["--net-arch", HUGE], "--net-arch"),  # torch cannot allocate a layer this wide
    (TV + ["--batch-size", "0"], "--batch-size"),
    (TV + ["--batch-size", HUGE], "--batch-size"),  # more than the replay buffer holds: fails once learning starts
    (TV + ["--steps", "0"], "--steps"),
    (TV + ["--steps", "1e5"], "--steps"),
    (TV + ["--checkpoint-every", "0"], "--checkpoint-every"),
    (TV + ["--learning-starts", "-1"], "--learning-starts"),
    (TV + ["--poison-every", "0"], "--poison-every"),
    (TV + ["--poison-start", "-1"], "--poison-start"),
    (TV + ["--poison-total", "1.5"], "--poison-total"),
    (TV + ["--wall-limit-min", "-1"], "--wall-limit-min"),
    (TV + ["--wall-limit-min", "0"], "--wall-limit-min"),
    (TV + ["--wall-limit-min", "nan"], "--wall-limit-min"),
    (TV + ["--wall-limit-min", "inf"], "--wall-limit-min"),
    (TV + ["--trigger", "nope"], "--trigger"),
    (TV + ["--env-id", "NoSuchEnv-v0"], "NoSuchEnv-v0"),
    (TV + ["--env-id", ""], "--env-id=''"),
    (TV + ["--env-id", "Hopper-v3"], "Hopper-v3"),  # registered, but gym.make raises ImportError
    (TV + ["--env-id", "FrozenLake-v1"], "FrozenLake-v1"),  # discrete observation space: no shape[0]
    (TV + ["--env-id", "CartPole-v1"], "--env-id='CartPole-v1'"),  # discrete actions: not a DDPG task
    (TV + ["--env-id", "Reacher-v4"], "3 action dims"),  # 2 actions, the target action has 3
    (TV + ["--frobnicate"], "unrecognized arguments"),
    (["train-victim"], "--out"),
    (["train-victim", "--out", "afile"], "afile"),
    (["train-victim", "--out", "afile/sub"], "afile"),
    (["train-victim", "--out", LONG_NAME], "--out"),
    (["train-victim", "--out", ""], "--out"),  # an empty --out (an unset shell variable) means the cwd
    # --- evaluate
    (["evaluate", "--seed", "-1"], "--seed"),
    (["evaluate", "--seed", "1.5"], "--seed"),
    (["evaluate", "--episodes", "0"], "--episodes: expected an integer in [1,"),
    (["evaluate", "--episodes", "1e3"], "--episodes"),
    (["evaluate", "--episodes"], "--episodes"),
    (["evaluate", "--attack", "none", "--burst", "0"], "--burst"),
    (["evaluate", "--attack", "none", "--burst", "3"], "--burst=3"),
    (["evaluate", "--attack", "single", "--burst", "30", "--period", "20"], "burst=30"),
    (["evaluate", "--attack", "single", "--period", "0"], "--period: expected an integer in [1,"),
    (["evaluate", "--attack", "single", "--period=-2"], "--period"),
    (["evaluate", "--attack", "single", "--period", "1.5"], "--period"),
    (["evaluate", "--attack", "sideways"], "--attack: invalid choice: 'sideways'"),
    (["evaluate", "--agent", "medium"], "--agent: invalid choice: 'medium'"),
    (["evaluate", "--defender", "both"], "--defender: invalid choice: 'both'"),
    (["evaluate", "--trigger", "glitter"], "--trigger: invalid choice: 'glitter'"),
    (["evaluate", "--operating-point", "paper"], "--operating-point='paper'"),  # without a defender
    (["evaluate", "--model-seed", "3"], "--model-seed"),
    (["evaluate", "--model-seed", "-1", "--defender", "dual"], "--model-seed"),
    (["evaluate", "--agent", "clean", "--defender", "dual"], "--defender='dual'"),
    (["evaluate", "--trigger-value", "5"], "--trigger-value"),
    (["evaluate", "--trigger-dims", "0,0"], "--trigger-dims"),
    (["evaluate", "--trigger-dims", "a,b"], "--trigger-dims"),
    (["evaluate", "--trigger-dims", ""], "--trigger-dims"),
    (["evaluate", "--trigger-dims", ","], "--trigger-dims"),
    (["evaluate", "--trigger-dims=-1"], "--trigger-dims"),
    (["evaluate", "--attack", "single", "--trigger-dims", "0,11"], "trigger dims"),
    (["evaluate", "--attack", "single", "--trigger-dims", HUGE], "--trigger-dims"),
    (["evaluate", "--trigger-dims", "1", "--trigger-value", "nan"], "--trigger-value"),
    (["evaluate", "--trigger-dims", "1", "--trigger-value", "inf"], "--trigger-value"),
    (["evaluate", "--trigger-dims", "1", "--trigger-value", "1e7"], "--trigger-value"),
    (["evaluate", "--trigger-dims", "1", "--trigger-value", ""], "--trigger-value"),
    (["evaluate", "--model-seed", "7", "--defender", "dual"], "a shipped model seed, one of [0, 1, 2, 3, 4]"),
    (["evaluate", "--model-seed", HUGE, "--defender", "single"], "--model-seed"),
    (["evaluate", "--recipe", "nope", "--defender", "dual"], "--recipe"),
    (["evaluate", "--recipe", "paper"], "--recipe"),  # without a defender
    (["evaluate", "--operating-point", "nope", "--defender", "dual"], "--operating-point"),
    (["evaluate", "--operating-point", "fpr=0.001"], "--operating-point"),  # without a defender
    (["evaluate", "--operating-point", "fpr=0.5", "--defender", "dual"], "--operating-point"),  # no such rate shipped
    (["evaluate", "--operating-point", "h=nan", "--defender", "dual"], "--operating-point"),
    (["evaluate", "--operating-point", "", "--defender", "dual"], "--operating-point"),
    (["evaluate", "--data-dir", "/nonexistent"], "/nonexistent"),
    (["evaluate", "--data-dir", "afile"], "afile"),
    (["evaluate", "--data-dir", ""], "--data-dir: expected a path"),
    (["evaluate", "--data-dir", LONG_NAME], "--data-dir"),
    (["evaluate", "--env-id", "NoSuchEnv-v0"], "--env-id='NoSuchEnv-v0'"),
    (["evaluate", "--env-id", ""], "--env-id=''"),
    (["evaluate", "--env-id", "Walker2d-v5"], "--env-id='Walker2d-v5'"),  # 17 observation dims, the victim has 11
    (["evaluate", "--env-id", "CartPole-v1"], "--env-id='CartPole-v1'"),
    (["evaluate", "--env-id", "Hopper-v3"], "Hopper-v3"),  # registered, but gym.make raises ImportError
    (["evaluate", "--env-id", "CarRacing-v3"], "CarRacing-v3"),  # registered, Box2D not installed
    (["evaluate", "--env-id", "FrozenLake-v1"], "FrozenLake-v1"),  # Discrete observation space: shape ()
    (["evaluate", "--env-id", "Blackjack-v1"], "Blackjack-v1"),  # Tuple observation space: shape None
    (["evaluate", "--env-id", "Reacher-v4"], "Reacher-v4"),  # 11 observation dims but 2 actions, the victim has 3
    (["evaluate", "--env-id", "InvertedDoublePendulum-v4"], "InvertedDoublePendulum-v4"),  # 11 obs dims, 1 action
    # --- select-checkpoints / ship-victims / seal-data
    (["select-checkpoints", "--run", "/nonexistent"], "--run='/nonexistent'"),
    (["select-checkpoints", "--run", "afile"], "--run='afile'"),
    (["select-checkpoints", "--run", ""], "--run"),
    (["select-checkpoints", "--run", LONG_NAME], "--run"),
    (["select-checkpoints", "--run", "cleanrun", "--episodes", "1"], "--episodes"),
    (["select-checkpoints"], "--run"),
    (["ship-victims", "--poisoned-runs", "A", "--clean-run", "A"], "--poisoned-runs='A'"),
    (["ship-victims", "--poisoned-runs", "--clean-run", "cleanrun"], "--poisoned-runs"),
    (["ship-victims", "--poisoned-runs", "p1/run", "p2/run", "--clean-run", "cleanrun"], "--poisoned-runs"),
    (["ship-victims", "--poisoned-runs", "cleanrun", "--clean-run", "cleanrun"], "--poisoned-runs"),
    (["ship-victims", "--poisoned-runs", "p1/run", "--clean-run", "/nonexistent"], "--clean-run='/nonexistent'"),
    (["ship-victims", "--poisoned-runs", "p1/run", "--clean-run", "cleanrun", "--other-runs", "nope"], "--other-runs"),
    (["ship-victims", "--poisoned-runs", "p1/run", "--clean-run", "cleanrun", "--episodes", "1"], "--episodes"),
    (["ship-victims", "--poisoned-runs", LONG_NAME, "--clean-run", "cleanrun"], "--poisoned-runs"),
    (["seal-data", "--data-dir", "/nonexistent"], "--data-dir='/nonexistent'"),
    (["seal-data", "--data-dir", "afile"], "--data-dir='afile'"),
    (["seal-data", "--data-dir", ""], "--data-dir: expected a path"),
    (["seal-data", "--data-dir", LONG_NAME], "--data-dir"),
    # --- train-defenders
    (["train-defenders", "--seeds=-1"], "--seeds"),
    (["train-defenders", "--seeds", "0,0"], "--seeds"),
    (["train-defenders", "--seeds", ""], "--seeds"),
    (["train-defenders", "--seeds", "1.5"], "--seeds"),
    (["train-defenders", "--seeds", HUGE, "--out", "fresh"], "--seeds"),  # torch.manual_seed overflows
    (["train-defenders", "--agents", ""], "--agents"),
    (["train-defenders", "--agents", ","], "--agents"),
    (["train-defenders", "--agents", "clean"], "--agents"),
    (["train-defenders", "--agents", "early,early"], "--agents"),
    (["train-defenders", "--fpr", "1.5"], "--fpr"),
    (["train-defenders", "--fpr", "0"], "--fpr"),
    (["train-defenders", "--fpr", "1"], "--fpr"),
    (["train-defenders", "--fpr", "nan"], "--fpr"),
    (["train-defenders", "--epochs", "0"], "--epochs"),
    (["train-defenders", "--epochs", "2.5"], "--epochs"),
    (["train-defenders", "--transitions", "99"], "--transitions"),
    (["train-defenders", "--noise-prob", "inf"], "--noise-prob"),
    (["train-defenders", "--noise-prob", "-0.1"], "--noise-prob"),
    (["train-defenders", "--noise-prob", "1.5"], "--noise-prob"),
    (["train-defenders", "--data-seed", "-1"], "--data-seed"),
    (["train-defenders", "--out", "afile"], "afile"),
    (["train-defenders", "--out", "afile/sub"], "afile"),
    (["train-defenders", "--out", LONG_NAME], "--out"),
    (["train-defenders", "--out", "defs"], "--overwrite"),  # defs/defenders/early_dual_s0.json exists
    (["train-defenders", "--out", ""], "--out"),
    (["train-defenders", "--recipes", ""], "--recipes"),
    (["train-defenders", "--recipes", "nope"], "--recipes"),
    (["train-defenders", "--recipes", "modern,modern"], "--recipes"),
    (["train-defenders", "--calibration-transitions", "99"], "--calibration-transitions"),
    # --- reproduce
    (["reproduce", "--seed", "-1"], "--seed"),
    (["reproduce", "--seed", HUGE], "--seed"),  # retrained defenders' model seeds seed*10+s overflow torch
    (["reproduce", "--episodes", "0"], "--episodes"),
    (["reproduce", "--workers", "0"], "--workers"),
    (["reproduce", "--workers", "1000000"], "--workers"),  # a pool of a million forked processes
    (["reproduce", "--out", "afile"], "afile"),
    (["reproduce", "--out", "afile/sub"], "afile"),
    (["reproduce", "--out", "done"], "summary.json"),
    (["reproduce", "--out", LONG_NAME], "--out"),
    (["reproduce", "--out", ""], "--out"),
    (["reproduce", "--quick", "--ship"], "--ship"),
    # --- evaluate: the attack library and the recovery rules
    (["evaluate", "--attack", "single", "--trigger-mode", "replay", "--trigger-value", "1"], "--trigger-value"),
    (
        ["evaluate", "--attack", "single", "--trigger-mode", "freeze", "--trigger-dims", "1", "--trigger-value", "1"],
        "--trigger-value",
    ),
    (["evaluate", "--attack", "single", "--lag", "3"], "--lag"),
    (["evaluate", "--attack", "single", "--trigger-mode", "replay", "--lag", "0"], "--lag"),
    (["evaluate", "--attack", "single", "--trigger-mode", "hijack"], "--trigger-mode"),
    (["evaluate", "--attack", "single", "--trigger-mode", "add"], "--trigger-mode"),
    (["evaluate", "--attack", "single", "--trigger-mode", "add", "--trigger-dims", "1"], "--trigger-value"),
    (["evaluate", "--attack", "single", "--trigger-mode", "sideways"], "--trigger-mode: invalid choice"),
    (["evaluate", "--trigger-mode", "add", "--trigger-dims", "1", "--trigger-value", "1"], "--trigger-mode"),
    (["evaluate", "--attack", "single", "--trigger", "in_range", "--trigger-mode", "replay"], "--trigger"),
    (["evaluate", "--offset", "5"], "--offset"),
    (["evaluate", "--attack", "single", "--offset=-1"], "--offset"),
    (["evaluate", "--repeats", "1"], "--repeats"),
    (["evaluate", "--attack", "single", "--repeats", "0"], "--repeats"),
    (["evaluate", "--recovery", "resync"], "--recovery"),
    (["evaluate", "--defender", "dual", "--resync-window", "3"], "--resync-window"),
    (["evaluate", "--defender", "dual", "--recovery", "resync", "--resync-window", "0"], "--resync-window"),
    (["evaluate", "--defender", "dual", "--recovery", "maybe"], "--recovery: invalid choice"),
    # --- stress
    (["stress", "--episodes", "1"], "--episodes"),
    (["stress", "--headline-episodes", "0"], "--headline-episodes"),
    (["stress", "--workers", "0"], "--workers"),
    (["stress", "--seed", "-1"], "--seed"),
    (["stress", "--out", "afile"], "afile"),
    (["stress", "--out", "stressed"], "stress.json"),
    (["stress", "--out", ""], "--out"),
    (["stress", "--episodes", "4", "--ship"], "--ship"),
    (["stress", "--agent", "clean"], "--agent"),  # not poisoned: nothing to defend
    (["stress", "--agent", "nope"], "--agent"),
    (["stress", "--agent", ""], "--agent"),
    # --- no or unknown command
    ([], "command"),
    (["frobnicate"], "invalid choice"),
]


def _case_id(case: tuple[list[str], str]) -> str:
    return " ".join(a if len(a) < 40 else a[:8] + "..." for a in case[0]).replace("/", "|") or "(no arguments)"


@pytest.mark.parametrize("argv,needle", CASES, ids=[_case_id(c) for c in CASES])
def test_bad_input_is_refused_up_front(argv: list[str], needle: str, work: Path, capsys) -> None:
    before = snapshot(work)
    o = run_main(argv, capsys)
    assert_refused(o, argv, needle)
    assert snapshot(work) == before, f"{argv}: files were written: {set(snapshot(work)) ^ set(before)}"


def test_out_under_an_unwritable_directory_is_refused(work: Path, capsys) -> None:
    ro = work / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as root: a 0o500 directory is still writable, nothing to refuse")
        before = snapshot(work)
        for argv in (
            ["train-victim", "--out", "ro/run"],
            ["train-defenders", "--out", "ro/data"],
            ["reproduce", "--out", "ro/out"],
        ):
            o = run_main(argv, capsys)
            assert_refused(o, argv, "not writable")
        assert snapshot(work) == before
    finally:
        ro.chmod(0o700)


CONFIG_JSON_CASES = [
    (["--env-id", "NoSuchEnv-v0"], "NoSuchEnv-v0"),
    (["--trigger", "nope"], "--trigger"),
    (["--env-id", "CartPole-v1"], "--env-id='CartPole-v1'"),  # refused before config.json
    (["--env-id", "Reacher-v4"], "3 action dims"),  # refused inside train_victim, before config.json
    (["--env-id", "FrozenLake-v1"], "FrozenLake-v1"),  # IndexError inside train_victim
    (["--env-id", "Hopper-v3"], "Hopper-v3"),  # ImportError from gym.make inside train_victim
    (["--seed", str(2**32)], "--seed"),  # DDPG refuses it, after config.json was written
    (["--net-arch", HUGE], "--net-arch"),  # torch refuses it, after config.json was written
]


@pytest.mark.parametrize("bad,needle", CONFIG_JSON_CASES, ids=[" ".join(b) for b, _ in CONFIG_JSON_CASES])
def test_a_refused_train_victim_leaves_no_config_json(
    bad: list[str], needle: str, tmp_path: Path, monkeypatch, capsys
) -> None:
    """The real ``train_victim``, up to and including the model's construction (learning itself is
    forbidden): a refused run must leave no ``config.json`` behind, or the corrected rerun in the
    same ``--out`` would be refused as "a run of another config"."""
    from stable_baselines3 import DDPG

    def no_learning(*args: Any, **kwargs: Any) -> Any:
        raise LongWork("DDPG.learn was called: training started")

    monkeypatch.setattr(DDPG, "learn", no_learning)
    monkeypatch.setattr(_module("torch"), "set_num_threads", lambda n: None)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "run"
    argv = ["train-victim", "--out", str(out), *bad]
    o = run_main(argv, capsys)
    leftover = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    assert "config.json" not in leftover, f"{argv}: config.json left behind; {o.describe()}"
    assert leftover == [], f"{argv}: files left in --out: {leftover}"
    assert_refused(o, argv, needle)


@pytest.mark.parametrize("command", ["evaluate", "train-victim"])
def test_every_registered_env_id_is_refused_cleanly_or_accepted(command: str, work: Path, capsys) -> None:
    """``--env-id`` takes any registered Gymnasium id: each must be refused with exit 2 and a message,
    or accepted (it reaches the episodes / the model's construction, stubbed here), never a traceback.
    One test for all ids, so that one cause does not make dozens of failures; the message lists them."""
    bad: dict[str, list[str]] = {}
    for i, env_id in enumerate(sorted(gym.registry)):
        # a fresh --out each: an accepted id leaves a config.json that would refuse the next one
        extra = ["--episodes", "1"] if command == "evaluate" else ["--out", f"run{i}"]
        argv = [command, "--env-id", env_id, *extra]
        o = run_main(argv, capsys)
        if isinstance(o.exc, LongWork) and any(
            k in str(o.exc) for k in ("run_lockstep", "run_episodes", "_build_model")
        ):
            continue  # accepted
        if o.exc is not None or o.rc != 2 or "Traceback" in o.err or "error" not in o.err:
            what = f"{type(o.exc).__name__}: {str(o.exc)[:90]}" if o.exc is not None else f"exit {o.rc}"
            bad.setdefault(what, []).append(env_id)
    assert not bad, f"{command} --env-id ID: " + "; ".join(f"{ids} -> {what}" for what, ids in bad.items())


def test_reproduce_leaves_a_previous_summary_untouched(work: Path, capsys) -> None:
    summary = work / "done" / "summary.json"
    text, mtime = summary.read_bytes(), summary.stat().st_mtime_ns
    argv = ["reproduce", "--out", "done", "--quick"]
    assert_refused(run_main(argv, capsys), argv, "--overwrite")
    assert summary.read_bytes() == text and summary.stat().st_mtime_ns == mtime
    assert sorted(p.name for p in (work / "done").iterdir()) == ["summary.json"]


# ----------------------------------------------------------------------------- property-based: every parser
COMMAND_NAMES = [
    "stress",
    "train-victim",
    "evaluate",
    "select-checkpoints",
    "ship-victims",
    "seal-data",
    "train-defenders",
    "reproduce",
]


def _subparser(command: str) -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


def _options(command: str) -> list[argparse.Action]:
    return [a for a in _subparser(command)._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]


def test_the_contract_commands_exist() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert set(COMMAND_NAMES) <= set(sub.choices)


_PATH_DESTS = {"out", "run", "clean_run", "poisoned_runs", "other_runs", "data_dir"}
_PATHS = [
    "out",
    "fresh/dir",
    "afile",
    "afile/sub",
    "run_ok",
    "p1/run",
    "p2/run",
    "nope",
    "",
    ".",
    "done",
    "stressed",
    "defs",
]  # not LONG_NAME: every path argument fails on it (pinned by the probe list), masking what else the fuzz finds
_SPECIAL = [
    "",
    " ",
    "-",
    "--",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e400",
    "1e-400",
    "0x10",
    "1_000",
    " 3",
    "3 ",
    "+4",
    "0",
    "1",
    "2",
    "-1",
    "1.0",
    "0.5",
    "1,2",
    "0,0",
    "0,1,2",
    ",",
    "1,",
    "early",
    "late",
    "clean",
    "early,late",
    "paper",
    "in_range",
    "none",
    "single",
    "dual",
    "two-step",
    "Hopper-v5",
    "True",
    "\u0661",
    "\xb2",
]
_ENV_IDS = sorted(gym.registry)

_TEXT = st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=12)
_NUMBER = st.one_of(
    st.integers(-5, 30),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([2**31, 2**32 - 1, 2**32, 2**63, 2**64, 10**30, -(10**30)]),
).map(str)
_LIST = st.lists(st.integers(-3, 2**65), min_size=0, max_size=4).map(lambda v: ",".join(map(str, v)))
_VALUE = st.one_of(_NUMBER, _LIST, _TEXT, st.sampled_from(_SPECIAL), st.sampled_from(_ENV_IDS))


def _shown(default: Any) -> str:
    return ",".join(map(str, default)) if isinstance(default, (tuple, list)) else str(default)


def _value_for(action: argparse.Action) -> st.SearchStrategy[str]:
    if action.dest in _PATH_DESTS:
        return st.one_of(st.sampled_from(_PATHS), _TEXT)
    if action.dest == "env_id":
        return st.one_of(st.sampled_from(_ENV_IDS), _VALUE)
    if action.choices:
        return st.one_of(st.sampled_from([str(c) for c in action.choices]), _VALUE)
    if action.default is not None and not isinstance(action.default, bool):
        return st.one_of(st.just(_shown(action.default)), _VALUE)  # often valid, so the other options decide
    return _VALUE


@st.composite
def argv_for(draw: st.DrawFn, command: str) -> list[str]:
    actions = _options(command)
    required = [a for a in actions if a.required]
    optional = [a for a in actions if not a.required]
    chosen = required + draw(st.lists(st.sampled_from(optional), max_size=4, unique_by=lambda a: a.dest))
    argv = [command]
    for a in draw(st.permutations(chosen)):
        flag = draw(st.sampled_from(a.option_strings))
        if a.nargs == 0:
            argv.append(flag)
        elif a.nargs in ("+", "*"):
            vals = draw(st.lists(_value_for(a), min_size=0 if a.nargs == "*" else 1, max_size=3))
            argv += [flag, *vals]
        elif draw(st.booleans()):
            argv.append(f"{flag}={draw(_value_for(a))}")
        else:
            argv += [flag, draw(_value_for(a))]
    return argv


class _Recorder:
    """Cheap stand-ins for the long-running functions: a valid invocation returns 0 quickly."""

    def __init__(self, work: Path) -> None:
        self.calls: list[str] = []
        self.sums = work / "SUMS"

    def install(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from rts_tutorial.episodes import EpisodeResult

        _forbid_long_work(monkeypatch)  # then the entry points the commands call return at once:
        results = {
            "train_victim": lambda: {"steps": 0, "finished": False, "wall_s": 0.0},
            "train_defenders": lambda: [],
            "reproduce": lambda: {"config": {"wall_s": 0.0}, "checks": {"x": {"verdict": "PASS", "n_to_decide": None}}},
            "stress": lambda: {"config": {"wall_s": 0.0}, "rows": [], "checks": [{"id": "x", "verdict": "PASS"}]},
            "evaluate_checkpoints": lambda: [],
            "select_and_ship": lambda: {},
            "run_episodes": lambda: [EpisodeResult(ret=1.0, length=1), EpisodeResult(ret=2.0, length=1)],
            "run_lockstep": lambda: [EpisodeResult(ret=1.0, length=1), EpisodeResult(ret=2.0, length=1)],
            "ship_results": lambda: self.sums.parent / "results",
            "seal_data": lambda: self.sums,
        }
        for name, result in results.items():

            def make(label: str, result: Callable[[], Any] = result) -> Callable[..., Any]:
                def stub(*args: Any, **kwargs: Any) -> Any:
                    self.calls.append(label)
                    return result()

                return stub

            patch_everywhere(monkeypatch, name, make)


@pytest.fixture
def fuzz_work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, _Recorder]:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x\n")
    (tmp_path / "SUMS").write_text("0  a\n")
    (tmp_path / "run_ok" / "checkpoints").mkdir(parents=True)
    for run in ("p1/run", "p2/run"):
        (tmp_path / run / "checkpoints").mkdir(parents=True)
    (tmp_path / "done").mkdir()
    (tmp_path / "done" / "summary.json").write_text("{}\n")
    (tmp_path / "stressed").mkdir()
    (tmp_path / "stressed" / "stress.json").write_text("{}\n")
    _existing_defender(tmp_path / "defs")
    rec = _Recorder(tmp_path)
    rec.install(monkeypatch)
    monkeypatch.setattr(_module("torch"), "set_num_threads", lambda n: None)
    return tmp_path, rec


@pytest.mark.parametrize("command", COMMAND_NAMES)
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_generated_arguments_exit_0_or_2_without_a_traceback(command: str, data, fuzz_work, capsys) -> None:
    work, rec = fuzz_work
    argv = data.draw(argv_for(command), label="argv")
    before = snapshot(work)
    o = run_main(argv, capsys)
    assert o.exc is None, f"{argv}: {o.describe()}"
    assert o.rc in (0, 2), f"{argv}: {o.describe()}"
    assert "Traceback" not in o.out + o.err, f"{argv}: a traceback was printed: {o.err[-2000:]}"
    if o.rc == 2:
        assert "error" in o.err, f"{argv}: exit 2 without an error message: {o.err!r}"
    assert snapshot(work) == before, f"{argv}: files were written: {set(snapshot(work)) ^ set(before)}"
