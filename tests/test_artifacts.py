import json

import pytest
import torch

from rts_tutorial.artifacts import load_weights, save_weights
from rts_tutorial.errors import ArtifactError
from rts_tutorial.victim import load_policy


def test_roundtrip_and_no_overwrite(tmp_path, tiny_policy):
    stem = tmp_path / "agent"
    save_weights(stem, tiny_policy.state_dict(), {"architecture": tiny_policy.describe(), "seed": 3})
    pol, man = load_policy(stem)
    assert man["seed"] == 3 and len(man["sha256"]) == 64 and "torch" in man["versions"]
    x = torch.randn(4, 11)
    assert torch.allclose(pol(x), tiny_policy(x))
    with pytest.raises(ArtifactError, match="refusing to overwrite"):
        save_weights(stem, tiny_policy.state_dict(), {})


def test_tampered_artifact_is_refused(tmp_path, tiny_policy):
    stem = tmp_path / "agent"
    save_weights(stem, tiny_policy.state_dict(), {"architecture": tiny_policy.describe()})
    data = bytearray((tmp_path / "agent.pt").read_bytes())
    data[-20] ^= 0xFF
    (tmp_path / "agent.pt").write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match="integrity check"):
        load_weights(stem)


def test_missing_pieces_are_clear_errors(tmp_path, tiny_policy):
    with pytest.raises(ArtifactError, match="manifest .* is missing"):
        load_weights(tmp_path / "nothing")
    stem = tmp_path / "agent"
    save_weights(stem, tiny_policy.state_dict(), {"architecture": tiny_policy.describe()})
    (tmp_path / "agent.pt").unlink()
    with pytest.raises(ArtifactError, match="weights .* are missing"):
        load_weights(stem)
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ArtifactError, match="not valid JSON"):
        load_weights(tmp_path / "bad")


class Evil:
    """Stands for any object a hostile pickle could carry."""


def test_pickled_objects_are_not_loaded(tmp_path):
    """A .pt holding an arbitrary pickled object (right hash, hostile content) is refused."""
    import hashlib

    torch.save({"x": Evil()}, tmp_path / "evil.pt")
    digest = hashlib.sha256((tmp_path / "evil.pt").read_bytes()).hexdigest()
    (tmp_path / "evil.json").write_text(json.dumps({"sha256": digest}))
    with pytest.raises(ArtifactError, match="could not be read safely"):
        load_weights(tmp_path / "evil")
