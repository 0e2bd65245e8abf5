"""The JSON Schema (draft-07) of the policy file, for editors and other tools.

Written by hand from ``pwdsim.policy.format`` (its docstring is the reference); the rules a
schema cannot state (an action index within the action set, rows summing to 1, one rule a
turn, the filter's shape) are checked by ``load_policy``. ``docs/policy.schema.json`` is this
output, kept in sync by a test; exported policies are checked against it in the tests.
"""

from __future__ import annotations

import json
from typing import Any

from pwdsim.policy.format import FORMAT, KINDS, OUTCOMES, VERSION

SCHEMA_ID = "urn:pwdsim:policy-schema:1"
DRAFT_07 = "http://json-schema.org/draft-07/schema#"

_NUMBER = {"type": "number"}
_VECTOR = {"type": "array", "items": _NUMBER, "minItems": 1}


def policy_schema() -> dict[str, Any]:
    """The schema as a dict."""
    choice = {"description": "an action index, or a probability per action (summing to 1)",
              "oneOf": [{"type": "integer", "minimum": 0},
                        {"type": "array", "items": {"type": "number", "minimum": 0},
                         "minItems": 1}]}
    by_level = {"type": "object", "additionalProperties": {"$ref": "#/definitions/choice"},
                "minProperties": 1}

    def kind(name: str, rule: dict[str, Any], **more: Any) -> dict[str, Any]:
        then: dict[str, Any] = {"properties": {"rule": rule, **more}}
        if more:
            then["required"] = list(more)
        return {"if": {"properties": {"kind": {"const": name}}}, "then": then}

    return {
        "$schema": DRAFT_07,
        "$id": SCHEMA_ID,
        "title": "pwdsim policy",
        "description": "A robot's follow-up strategy exported by pwdsim (docs/robot.md).",
        "type": "object",
        "required": ["format", "version", "id", "kind", "levels", "actions", "rule"],
        "additionalProperties": False,
        "properties": {
            "format": {"const": FORMAT},
            "version": {"const": VERSION},
            "id": {"type": "string", "pattern": "^[A-Za-z0-9][A-Za-z0-9_.:-]*$"},
            "kind": {"enum": list(KINDS)},
            "description": {"type": "string"},
            "levels": {"type": "array", "items": {"type": "string", "minLength": 1},
                       "minItems": 1, "uniqueItems": True},
            "actions": {"type": "array", "minItems": 1, "items": {
                "type": "object", "additionalProperties": False,
                "required": ["rate", "difficulty"],
                "properties": {"rate": {"type": "number", "minimum": 0, "maximum": 1},
                               "difficulty": {"enum": ["easy", "moderate", "difficult"]}}}},
            "turns": {"oneOf": [{"type": "integer", "minimum": 1}, {"type": "null"}]},
            "explore": {"type": "number", "minimum": 0, "exclusiveMaximum": 1},
            "engagement_from": {"type": "string", "minLength": 1},
            "rule": {},
            "filter": {
                "type": "object", "additionalProperties": False,
                "required": ["start", "kernel"],
                "properties": {
                    "start": _VECTOR,
                    "kernel": {"type": "array", "items": {"type": "array", "items": {
                        "type": "array", "minItems": 4, "maxItems": 4, "items": _VECTOR}}},
                    "sensors": {"type": "object", "additionalProperties": {
                        "type": "array", "items": _VECTOR}}}},
            "provenance": {"type": "object", "properties": {
                "profile": {"type": "string"}, "profile_sha256": {"type": "string"},
                "settings": {"type": "object"}, "seed": {"type": ["integer", "null"]},
                "pwdsim": {"type": "string"}, "created": {"type": "string"},
                "source": {"type": "string"}}},
        },
        "allOf": [
            kind("constant", {"$ref": "#/definitions/choice"}),
            kind("last-outcome", {"type": "object", "additionalProperties": False,
                                  "required": list(OUTCOMES),
                                  "properties": {o: {"$ref": "#/definitions/choice"}
                                                 for o in OUTCOMES}}),
            kind("engagement", by_level),
            kind("turn-engagement", {"type": "array", "minItems": 1, "items": by_level}),
            kind("belief", {"type": "object", "additionalProperties": False,
                            "required": ["alphas", "choices"], "properties": {
                                "alphas": {"type": "array", "minItems": 1, "items": {
                                    "type": "array", "minItems": 1, "items": _VECTOR}},
                                "choices": {"type": "array", "items": {
                                    "type": "array", "items": {"$ref": "#/definitions/choice"}}}}},
                 filter={"type": "object"}),
        ],
        "definitions": {"choice": choice},
    }


def policy_schema_text() -> str:
    """The schema as the text committed under docs/ (2-space indent, trailing newline)."""
    return json.dumps(policy_schema(), indent=2) + "\n"
