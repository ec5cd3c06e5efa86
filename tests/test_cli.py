"""The CLI: bad input exits with code 2 and a message naming the argument."""

import json

import pytest

from rts_tutorial.artifacts import save_weights
from rts_tutorial.cli import main
from rts_tutorial.integrity import record_hashes


@pytest.fixture
def fake_data(tmp_path, tiny_policy, monkeypatch):
    """A data dir with a tiny 'late' victim, so the CLI can be exercised without the shipped ones."""
    js = save_weights(
        tmp_path / "victims" / "late",
        tiny_policy.state_dict(),
        {"architecture": tiny_policy.describe(), "target_action": [-1, -1, -1]},
    )
    record_hashes(tmp_path, [js, js.with_suffix(".pt")])
    return tmp_path


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["evaluate", "--env-id", "NoSuchEnv-v0"], "--env-id='NoSuchEnv-v0'"),
        (["evaluate", "--attack", "single", "--period", "0"], "--period: expected an integer in [1,"),
        (["evaluate", "--attack", "single", "--period", "-2"], "got '-2'"),
        (["evaluate", "--attack", "two-step", "--burst", "30", "--period", "20"], "burst=30"),
        (["evaluate", "--attack", "sideways"], "--attack: invalid choice: 'sideways'"),
        (["evaluate", "--agent", "medium"], "--agent: invalid choice: 'medium'"),
        (["evaluate", "--attack", "single", "--trigger-dims", "0,11"], "trigger dims"),
        (["evaluate", "--trigger", "glitter"], "--trigger: invalid choice: 'glitter'"),
        (["evaluate", "--episodes", "0"], "--episodes: expected an integer in [1, 2147483647], got '0'"),
        (["train-victim", "--out", "x", "--env-id", "NoSuchEnv-v0"], "--env-id='NoSuchEnv-v0'"),
        (["evaluate", "--agent", "late", "--defender", "dual", "--episodes", "1"], "no modern defenders of late in"),
        (
            ["ship-victims", "--poisoned-runs", "no/such/run", "--clean-run", "no/such/run"],
            "--poisoned-runs='no/such/run'",
        ),
        (["select-checkpoints", "--run", "no/such/run"], "--run='no/such/run'"),
    ],
)
def test_bad_input_exits_2_with_a_clear_message(argv, needle, fake_data, capsys):
    assert main(argv + (["--data-dir", str(fake_data)] if argv[0] == "evaluate" else [])) == 2
    assert needle in capsys.readouterr().err


def test_missing_or_corrupted_artifact_exits_2(fake_data, capsys):
    assert main(["evaluate", "--agent", "early", "--data-dir", str(fake_data), "--episodes", "1"]) == 2
    assert "missing" in capsys.readouterr().err
    pt = fake_data / "victims" / "late.pt"
    pt.write_bytes(pt.read_bytes()[:-8] + b"tampered")
    assert main(["evaluate", "--agent", "late", "--data-dir", str(fake_data), "--episodes", "1"]) == 2
    assert "integrity check" in capsys.readouterr().err


def test_evaluate_json_has_the_documented_fields(fake_data, capsys):
    assert (
        main(
            [
                "evaluate",
                "--agent",
                "late",
                "--attack",
                "two-step",
                "--episodes",
                "2",
                "--seed",
                "5",
                "--data-dir",
                str(fake_data),
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    for key in (
        "agent",
        "attack",
        "burst",
        "episodes",
        "seed",
        "returns",
        "mean",
        "ci95",
        "triggered_steps",
        "target_action_distance",
        "flagged_steps",
        "defender",
    ):
        assert key in out
    assert out["burst"] == 2 and len(out["returns"]) == 2 and out["ci95"][0] <= out["mean"] <= out["ci95"][1]
    assert main(["evaluate", "--agent", "late", "--episodes", "1", "--data-dir", str(fake_data), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["target_action_distance"] is None


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["ablate", "--episodes", "1"], "--episodes"),
        (["ablate", "--workers", "0"], "--workers"),
        (["ablate", "--seed", "-3"], "--seed"),
        (["ablate", "--out", ""], "--out"),
        (["bench", "--episodes", "3"], "unrecognized arguments"),
        (["reproduce", "--quick", "--ship", "--out", "q"], "--ship=True"),
        (["reproduce", "--workers", "65"], "--workers"),
        (["evaluate", "--recipe", "ancient"], "--recipe: invalid choice"),
        (["evaluate", "--operating-point", "fpr=0.5", "--defender", "dual"], "--operating-point: invalid choice"),
        (["evaluate", "--operating-point", "fpr=0.001"], "--operating-point='fpr=0.001'"),
        (["evaluate", "--operating-point", "h=-1", "--defender", "dual"], "--operating-point: invalid choice: 'h=-1'"),
        # retired: the paper's threshold is --operating-point paper
        (["evaluate", "--paper-threshold"], "unrecognized arguments: --paper-threshold"),
        (["train-defenders", "--recipes", "paper,ancient"], "--recipes"),
        (["train-defenders", "--recipes", ""], "--recipes"),
        (["train-defenders", "--calibration-transitions", "5"], "--calibration-transitions"),
        (["seal-data", "--data-dir", "no/such/dir"], "--data-dir='no/such/dir'"),
    ],
)
def test_new_flags_refuse_bad_input(argv, needle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [], "nothing is written before the refusal"


def test_library_errors_are_shown_with_the_commands_flags():
    from rts_tutorial.cli import COMMANDS, message_for
    from rts_tutorial.errors import bad_value

    def shown(command, name, value, expected):
        return message_for(bad_value(name, value, expected), COMMANDS[command].spec)

    assert shown("evaluate", "model_seed", 7, "one with `defender` dual") == (
        "--model-seed=7 is invalid: expected one with --defender dual"
    )
    assert shown("reproduce", "out", "x", "a directory").startswith("--out='x' is invalid")
    assert shown("train-victim", "run_dir", "x", "a directory").startswith("--out='x' is invalid")  # an alias
    assert shown("train-victim", "every", 0, "more").startswith("--poison-every=0")  # a prefixed group
    assert shown("train-defenders", "model_seeds", [0, 0], "distinct").startswith("--seeds=[0, 0]")
    assert shown("evaluate", "nonesuch", 1, "`other`") == "nonesuch=1 is invalid: expected other"


def test_every_default_comes_from_the_config_dataclasses():
    from rts_tutorial.cli import COMMANDS, build_parser
    from rts_tutorial.commands.generate import config_of

    parser = build_parser()
    for name, command in COMMANDS.items():
        try:
            args = parser.parse_args([name])
        except SystemExit:  # a command with required options
            continue
        assert config_of(command.spec, args) == command.spec.config(), name


def test_the_train_defenders_command_line_is_generated_from_the_command_table():
    from rts_tutorial.config import DefenderConfig
    from rts_tutorial.defence.store import defender_stem
    from rts_tutorial.defence.training import _train_command

    shipped = json.loads(defender_stem("late", "dual", 0).with_suffix(".json").read_text())["command"]
    assert _train_command(("late",), DefenderConfig()) == shipped
