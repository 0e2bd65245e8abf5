"""The robot's commands through the CLI: export, show and validate of a policy file, schema
--policy, simulate --policy FILE; exit statuses and messages."""

from __future__ import annotations

import json

import jsonschema

from pwdsim.policy.schema import policy_schema


def test_export_show_validate(run, tmp_path):
    out = tmp_path / "m.policy.json"
    result = run("export", "moderate-sessions", "--policy", "myopic", "--out", out)
    assert result.exit_code == 0, result.stderr
    assert "engagement policy moderate-sessions-myopic" in result.stderr
    assert "moderate-sessions: 12.718 (backward induction" in " ".join(result.stderr.split())
    again = run("export", "moderate-sessions", "--policy", "myopic", "--out", out)
    assert again.exit_code != 0 and "already exists" in again.stderr
    shown = run("show", out, "--profile", "moderate-sessions", "--json")
    assert shown.exit_code == 0, shown.stderr
    doc = json.loads(shown.stdout)
    assert doc["kind"] == "engagement" and doc["requires"] == ["engagement"]
    assert abs(doc["value"]["value"] - 12.717566055237075) < 1e-9 and doc["value"]["exact"]
    table = run("show", out)
    assert table.exit_code == 0 and "[1.0, D]" in table.stdout
    valid = run("validate", out)
    assert valid.exit_code == 0 and "ok: policy moderate-sessions-myopic" in valid.stdout
    jsonschema.validate(json.loads(out.read_text()), json.loads(run("schema", "--policy").stdout))


def test_validate_a_bad_policy_names_its_place(run, tmp_path):
    bad = tmp_path / "bad.policy.json"
    bad.write_text('{\n  "format": "pwdsim-policy",\n  "version": 2\n}\n', encoding="utf-8")
    result = run("validate", bad)
    assert result.exit_code == 1
    assert f"{bad}:1:1: error: the field 'id' is missing" in result.stderr
    bad.write_text("[1, 2", encoding="utf-8")
    result = run("validate", bad, "--json")
    assert result.exit_code == 1 and json.loads(result.stdout)["policies"][0]["status"] == "error"


def test_export_refuses_what_it_cannot(run, tmp_path):
    result = run("export", "moderate", "--policy", "oracle", "--out", tmp_path / "x.json")
    assert result.exit_code == 1 and "has no dynamics" in result.stderr
    result = run("export", "moderate-sessions", "--out", tmp_path / "x.json")
    assert result.exit_code != 0 and "--policy or --agent" in result.stderr
    result = run("export", "moderate-sessions", "--policy", "[0.3, M]", "--out",
                 tmp_path / "x.json")
    assert result.exit_code == 1 and "is not oracle, myopic, belief" in result.stderr
    assert not (tmp_path / "x.json").exists()


def test_simulate_with_a_policy_file(run, tmp_path):
    policy = tmp_path / "c.policy.json"
    assert run("export", "mci-sessions", "--policy", "last-outcome", "--explore", "0.1",
               "--out", policy).exit_code == 0
    log = tmp_path / "log.jsonl"
    result = run("simulate", "mci-sessions", "--policy", policy, "--sessions", "3", "--out", log)
    assert result.exit_code == 0, result.stderr
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == 60 and all(r["policy"].startswith("mci-sessions-last-outcome@sha256:")
                                   for r in rows)
    assert {round(r["propensity"], 6) for r in rows} <= {round(0.9 + 0.1 / 12, 6),
                                                          round(0.1 / 12, 6)}


def test_the_schema_validates_what_it_should():
    schema = policy_schema()
    jsonschema.Draft7Validator.check_schema(schema)
    bad = {"format": "pwdsim-policy", "version": 1, "id": "x", "kind": "belief",
           "levels": ["high"], "actions": [{"rate": 1.0, "difficulty": "easy"}],
           "rule": {"alphas": [[[0.0]]], "choices": [[0]]}}
    errors = list(jsonschema.Draft7Validator(schema).iter_errors(bad))
    assert any("filter" in e.message for e in errors)  # a belief policy needs its filter


def test_a_caregiver_profile_is_refused_with_the_reason(run, tmp_path):
    result = run("export", "moderate-caregiver", "--policy", "belief", "--out",
                 tmp_path / "x.json")
    assert result.exit_code == 1 and "has a caregiver" in result.stderr
    policy = tmp_path / "m.policy.json"
    assert run("export", "moderate-sessions", "--policy", "oracle", "--out",
               policy).exit_code == 0
    shown = run("show", policy, "--profile", "moderate-caregiver")
    assert shown.exit_code == 1 and "without its caregiver section" in shown.stderr
