"""What every shipped manifest must hold: one JSON schema per kind, and the lengths that must agree.

:func:`rts_tutorial.integrity.validate` checks a manifest against :data:`SCHEMAS` (types, finite numbers,
required fields) and :data:`LENGTHS` (each listed array as long as its architecture says) before any value
is used.
"""

from __future__ import annotations

from typing import Any

from rts_tutorial.config import STORED_RECIPES

__all__ = ["SCHEMAS", "LENGTHS"]

_HEX64 = {"type": "string", "pattern": "^[0-9a-f]{64}$"}
_INT_POS = {"type": "integer", "minimum": 1}
_NUMS = {"type": "array", "items": {"type": "number"}}
_POS = {"type": "number", "exclusiveMinimum": 0}
_WIDTHS = {"type": "array", "items": _INT_POS, "minItems": 1}


def _defender(kind: str, required: list[str], properties: dict[str, Any], **thresholds: Any) -> dict[str, Any]:
    """The schema of a defender of ``kind``: the fields every defender has (its weights' file and hash, its
    threshold at the default operating point and per operating point, the range box, the initial state),
    plus ``required`` / ``properties`` of its own; ``thresholds`` adds keywords to the thresholds' object."""
    return {
        "type": "object",
        "required": ["file", "sha256", "kind", "threshold", "thresholds", "box_low", "box_high", "initial_state"]
        + required,
        "properties": {
            "file": {"type": "string"},
            "sha256": _HEX64,
            "kind": {"const": kind},
            "threshold": _POS,
            "thresholds": {"type": "object", **thresholds, "additionalProperties": _POS},
            **dict.fromkeys(("box_low", "box_high", "initial_state"), _NUMS),
            **properties,
        },
    }


SCHEMAS: dict[str, dict[str, Any]] = {
    "victim": {
        "type": "object",
        "required": ["file", "sha256", "architecture", "target_action"],
        "properties": {
            "file": {"type": "string"},
            "sha256": _HEX64,
            "target_action": _NUMS,
            "architecture": {
                "type": "object",
                "required": ["obs_dim", "act_dim", "hidden", "low", "high"],
                "properties": {
                    "obs_dim": _INT_POS,
                    "act_dim": _INT_POS,
                    "hidden": _WIDTHS,
                    "low": _NUMS,
                    "high": _NUMS,
                },
            },
        },
    },
    "rts_defender": _defender(
        "rts_defender",
        ["architecture", "target_fpr", "recipe"],
        {
            "target_fpr": {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1},
            "recipe": {"enum": list(STORED_RECIPES)},
            "architecture": {
                "type": "object",
                "required": ["obs_dim", "act_dim", "hidden", "normalize", "predict_delta"],
                "properties": {
                    "obs_dim": _INT_POS,
                    "act_dim": _INT_POS,
                    "hidden": {"type": "array", "items": _INT_POS},  # none: the linear baseline
                    "normalize": {"type": "boolean"},
                    "predict_delta": {"type": "boolean"},
                },
            },
        },
        minProperties=1,
    ),
    "ensemble_defender": _defender(
        "ensemble_defender",
        ["members", "floor", "ceiling"],
        {
            "members": {"type": "array", "minItems": 2, "items": {"type": "object", "required": ["seed", "sha256"]}},
            **dict.fromkeys(("floor", "ceiling"), _POS),
        },
    ),
    "activation_defender": _defender("activation_defender", ["victim_sha256"], {"victim_sha256": _HEX64}),
    "curves": {
        "type": "object",
        "required": ["files"],
        "properties": {
            "files": {
                "type": "object",
                "additionalProperties": {"type": "object", "required": ["sha256"], "properties": {"sha256": _HEX64}},
            }
        },
    },
}

#: Lengths that depend on other fields, per kind: (field, the architecture key it must match).
LENGTHS = {
    "victim": [("architecture.low", "act_dim"), ("architecture.high", "act_dim"), ("target_action", "act_dim")],
    "rts_defender": [("box_low", "obs_dim"), ("box_high", "obs_dim"), ("initial_state", "obs_dim")],
    "ensemble_defender": [],
    "activation_defender": [],
    "curves": [],
}
