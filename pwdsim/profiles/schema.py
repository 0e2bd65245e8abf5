"""The JSON Schema of the profile format (draft-07), for editors and other tools.

Generated from the pydantic models, so it can never disagree with what ``pwdsim validate``
accepts for types and keys; the modelling rules (which compare cells) are beyond a schema.
``docs/profile.schema.json`` is this output, kept in sync by a test.
"""

from __future__ import annotations

import json
from typing import Any

SCHEMA_ID = "urn:pwdsim:profile-schema:1"
DRAFT_07 = "http://json-schema.org/draft-07/schema#"


def profile_schema() -> dict[str, Any]:
    """The schema as a dict: ``$schema`` and ``$id`` first, definitions under ``definitions``."""
    from pwdsim.profiles.model import Profile

    body = Profile.model_json_schema(ref_template="#/definitions/{model}")
    definitions = body.pop("$defs", {})
    schema: dict[str, Any] = {
        "$schema": DRAFT_07,
        "$id": SCHEMA_ID,
        "title": "pwdsim user profile",
        **{k: v for k, v in body.items() if k != "title"},
    }
    if definitions:
        schema["definitions"] = definitions
    return schema


def profile_schema_text() -> str:
    """The schema as the text committed under docs/ (sorted keys kept as generated, 2-space
    indent, trailing newline)."""
    return json.dumps(profile_schema(), indent=2) + "\n"
