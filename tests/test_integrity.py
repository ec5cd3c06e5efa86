"""Integrity of shipped data: the hash list covers every file, manifests are schema-checked,
loading never leaves the data directory, and every failure is a clear ArtifactError (CLI exit 2)."""

import json
import shutil

import pytest

from rts_tutorial.artifacts import DATA_DIR, seal_data
from rts_tutorial.cli import main
from rts_tutorial.defence import load_defender
from rts_tutorial.errors import ArtifactError
from rts_tutorial.integrity import SUMS_NAME, record_hashes
from rts_tutorial.victim import load_curves, load_victim


@pytest.fixture
def data_copy(tmp_path):
    """A copy of the shipped data directory (victims, one defender, curves) with its hash list."""
    for sub in ("victims", "curves"):
        shutil.copytree(DATA_DIR / sub, tmp_path / sub)
    (tmp_path / "defenders" / "modern").mkdir(parents=True)
    for suffix in (".pt", ".json"):
        shutil.copy(DATA_DIR / "defenders" / "modern" / f"late_dual_s0{suffix}", tmp_path / "defenders" / "modern")
    seal_data(tmp_path)
    return tmp_path


def test_every_shipped_file_is_in_the_hash_list():
    listed = {line.split("  ", 1)[1] for line in (DATA_DIR / SUMS_NAME).read_text().splitlines()}
    shipped = {p.relative_to(DATA_DIR).as_posix() for p in DATA_DIR.rglob("*") if p.is_file() and p.name != SUMS_NAME}
    assert shipped == listed


def test_a_raised_threshold_in_a_defender_manifest_is_refused(data_copy):
    assert load_defender("late", "dual", 0, data_copy).threshold < 110
    js = data_copy / "defenders" / "modern" / "late_dual_s0.json"
    m = json.loads(js.read_text())
    m["threshold"], m["box_low"], m["box_high"] = 1e9, [-1e9] * 11, [1e9] * 11
    js.write_text(json.dumps(m))
    with pytest.raises(ArtifactError, match="integrity check"):
        load_defender("late", "dual", 0, data_copy)


def test_swapped_victims_are_refused(data_copy):
    v = data_copy / "victims"
    for suffix in (".pt", ".json"):
        (v / f"late{suffix}").rename(v / f"tmp{suffix}")
        (v / f"early{suffix}").rename(v / f"late{suffix}")
        (v / f"tmp{suffix}").rename(v / f"early{suffix}")
    with pytest.raises(ArtifactError, match="integrity check"):
        load_victim("late", data_copy)


def test_a_data_dir_without_a_hash_list_is_refused(data_copy):
    (data_copy / SUMS_NAME).unlink()
    with pytest.raises(ArtifactError, match="SHA256SUMS is missing"):
        load_victim("late", data_copy)


BAD_MANIFESTS = {
    "a list": [],
    "architecture missing a key": lambda m: m["architecture"].pop("hidden"),
    "architecture of the wrong type": lambda m: m.update(architecture="256,256"),
    "threshold missing": lambda m: m.pop("threshold"),
    "threshold a string": lambda m: m.update(threshold="3.5"),
    "box of the wrong length": lambda m: m.update(box_low=m["box_low"][:5]),
    "NaN in the box": lambda m: m.update(box_low=[float("nan")] * 11),
    "a box upside down": lambda m: m.update(box_low=[x + 100 for x in m["box_high"]]),
}


@pytest.mark.parametrize("case", list(BAD_MANIFESTS) + ["a directory in place of the file", "non-UTF-8 bytes"])
def test_a_malformed_defender_manifest_is_a_clear_error(case, data_copy, capsys):
    js = data_copy / "defenders" / "modern" / "late_dual_s0.json"
    if case == "a directory in place of the file":
        js.unlink()
        js.mkdir()
    elif case == "non-UTF-8 bytes":
        js.write_bytes(b"\xff\xfe{" + js.read_bytes())
    else:
        m = json.loads(js.read_text())
        edit = BAD_MANIFESTS[case]
        m = edit if not callable(edit) else (edit(m), m)[1]
        js.write_text(json.dumps(m))
    if js.is_file():
        record_hashes(data_copy, [js])  # even a manifest the hash list vouches for is validated
    with pytest.raises(ArtifactError):
        load_defender("late", "dual", 0, data_copy)
    argv = ["evaluate", "--agent", "late", "--attack", "single", "--defender", "dual", "--episodes", "1"]
    assert main([*argv, "--data-dir", str(data_copy)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "Traceback" not in err


@pytest.mark.parametrize("name", ["../outside_curve.csv", "/etc/passwd_curve.csv", "sub/dir_curve.csv"])
def test_curve_manifest_names_never_leave_the_data_dir(name, data_copy):
    (data_copy.parent / "outside_curve.csv").write_text("step\n1\n")
    js = data_copy / "curves" / "manifest.json"
    m = json.loads(js.read_text())
    m["files"][name] = {"sha256": "0" * 64}
    js.write_text(json.dumps(m))
    record_hashes(data_copy, [js])
    with pytest.raises(ArtifactError, match="not a plain file name"):
        load_curves(data_copy)


def test_seal_data_refuses_a_file_that_fails_its_own_manifest(data_copy):
    pt = data_copy / "victims" / "early.pt"
    pt.write_bytes(pt.read_bytes() + b"x")
    before = (data_copy / SUMS_NAME).read_text()
    with pytest.raises(ArtifactError, match="integrity check"):
        seal_data(data_copy)
    assert (data_copy / SUMS_NAME).read_text() == before, "nothing is recorded when a file fails"


def test_sealing_the_shipped_data_again_gives_its_hash_list(tmp_path):
    """seal-data knows every kind of shipped file (victims, defenders, the ensemble baselines, outputs)."""
    copy = tmp_path / "data"
    shutil.copytree(DATA_DIR, copy)
    seal_data(copy)
    assert (copy / SUMS_NAME).read_text() == (DATA_DIR / SUMS_NAME).read_text()


@pytest.mark.parametrize(
    "spoil, says",
    [
        (lambda d: (d / "stress" / "stress_roc.png").write_bytes(b"junk"), "does not match"),
        (lambda d: (d / "stress" / "stray.json").write_text("{}"), "are not the manifest's"),
        (lambda d: (d / "stress" / "in_range_s1" / "stress.md").unlink(), "are not the manifest's"),
        (lambda d: (d / "stress" / "in_range_s1" / "deeper").mkdir(), "two levels inside"),
        (lambda d: (d / "factorial" / "manifest.json").unlink(), "no manifest.json"),
    ],
)
def test_sealing_refuses_an_output_folder_that_is_not_its_manifest(tmp_path, spoil, says):
    """A shipped output changed, added, removed or nested deeper is refused before anything is recorded."""
    copy = tmp_path / "data"
    shutil.copytree(DATA_DIR, copy, ignore=shutil.ignore_patterns("*.pt", "victims", "defenders", "curves"))
    before = (copy / SUMS_NAME).read_text()
    spoil(copy)
    with pytest.raises(ArtifactError, match=says):
        seal_data(copy)
    assert (copy / SUMS_NAME).read_text() == before
