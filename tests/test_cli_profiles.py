"""The profile commands end to end: validate, show, schema, new, --version."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import ROOT
from test_bad_input import GOOD, problems

import pwdsim
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.schema import profile_schema_text

LOWER = (
    GOOD.replace("name: test", "name: lower")
    .replace("cognition: moderate", "cognition: severe")
    .replace("relevant: 0.70, irrelevant: 0.20", "relevant: 0.71, irrelevant: 0.19")
)


def test_version(run):
    result = run("--version")
    assert result.exit_code == 0 and result.stdout == f"pwdsim {pwdsim.__version__}\n"


def test_python_dash_m_runs_the_same_cli():
    done = subprocess.run([sys.executable, "-m", "pwdsim", "--version"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == f"pwdsim {pwdsim.__version__}"


def test_validate_without_arguments_uses_users_here_else_the_built_ins(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run("validate", "--json")
    assert result.exit_code == 0
    assert [f["profile"] for f in json.loads(result.stdout)["files"]] == list(builtin_profiles())
    (tmp_path / "users").mkdir()
    (tmp_path / "users" / "mine.yaml").write_text(GOOD)
    result = run("validate", "--json")
    assert [f["profile"] for f in json.loads(result.stdout)["files"]] == ["test"]


def test_validate_json_reports_every_diagnostic(run, write):
    result = run("validate", write(GOOD.replace("0.63", "63")), "--json")
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    assert report["ok"] is False
    (diagnostic,) = report["files"][0]["diagnostics"]
    assert diagnostic["line"] == 6 and diagnostic["where"] == "responses.high.moderate.relevant"
    assert "percentage" in diagnostic["message"]


def test_warnings_pass_unless_strict(run):
    assert run("validate", "mci", "moderate").exit_code == 0
    strict = run("validate", "mci", "moderate", "--strict")
    assert strict.exit_code == 1
    assert [line.split(": ")[1] for line in strict.stderr.splitlines()] == ["warning", "warning"]
    assert json.loads(run("validate", "mci", "moderate", "--strict", "--json").stdout)["ok"] is False


def test_lower_cognition_with_more_relevant_responses_is_an_error_in_a_cohort(run, write):
    higher = write(GOOD)  # moderate, easy questions answered relevantly 70% of the time
    lower = write(LOWER)  # severe, 71%: more relevant responses than the moderate user
    result = run("validate", higher, lower, "--cohort")
    assert result.exit_code == 1
    (found,) = [p for p in problems(result)]
    assert found[:2] == (5, 27) and "cognition-relevant" in found[2]
    assert result.stderr.startswith(str(lower))
    given_together = run("validate", higher, lower)  # not declared a cohort: a warning
    assert given_together.exit_code == 0
    assert given_together.stderr.startswith(f"{lower}:5:27: warning: ")


def test_breaking_difficulty_order_is_an_error_and_a_waiver_reports_it_instead(run, write):
    broken = GOOD.replace("relevant: 0.63, irrelevant: 0.22", "relevant: 0.75, irrelevant: 0.10")
    (line, col, message), = problems(run("validate", write(broken)))
    assert (line, col) == (6, 27) and "difficulty-order" in message and "waive" in message
    waived = broken + "waivers:\n  difficulty-order: Easy questions bore this person, who ignores them.\n"
    result = run("validate", write(waived))
    assert result.exit_code == 0
    assert "waived: waivers.difficulty-order: rule waived: Easy questions bore" in result.stderr


def test_a_waiver_needs_a_reason_and_a_known_rule(run, write):
    text = GOOD + "waivers:\n  difficulty-order: ok\n  engagment-order: Because it is so.\n"
    found = problems(run("validate", write(text)))
    assert [line for line, _, _ in found] == [9, 10]
    assert "too short" in found[0][2] and "did you mean 'engagement-order'" in found[1][2]


def test_show_json_fills_in_none(run):
    result = run("show", "moderate", "--json")
    assert result.exit_code == 0
    shown = json.loads(result.stdout)
    assert shown["name"] == "moderate" and shown["cognition"] == "moderate"
    assert shown["responses"]["high"]["difficult"] == {"relevant": 0.5, "irrelevant": 0.23, "none": 0.27}
    assert list(shown["responses"]) == ["high", "medium", "low"]


def test_show_prints_one_table_per_level(run):
    result = run("show", "severe")
    assert result.exit_code == 0
    for level in ("high", "medium", "low"):
        assert f"severe (severe), {level} engagement" in result.stdout
    assert "0.975" in result.stdout


def test_show_of_a_bad_file_is_exit_1_with_the_line(run, write):
    result = run("show", write(GOOD.replace("cognition: moderate", "cognition: mild")))
    assert result.exit_code == 1 and problems(result)[0][:2] == (2, 12)


def test_schema_is_draft_07_and_matches_docs(run):
    result = run("schema")
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    assert schema["$schema"] == "http://json-schema.org/draft-07/schema#"
    assert schema["$id"]
    assert "$defs" not in result.stdout
    committed = (ROOT / "docs" / "profile.schema.json").read_text(encoding="utf-8")
    assert committed == profile_schema_text(), "docs/profile.schema.json is stale: run pwdsim schema > docs/profile.schema.json"


def test_schema_accepts_the_built_ins_and_rejects_unknown_keys():
    import jsonschema
    import yaml

    schema = json.loads(profile_schema_text())
    for path in builtin_profiles().values():
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**yaml.safe_load(GOOD), "colour": "blue"}, schema)


@pytest.mark.parametrize("base", [None, *builtin_profiles()])
def test_new_writes_a_profile_that_validates_as_written(run, tmp_path, monkeypatch, base):
    monkeypatch.chdir(tmp_path)
    args = ["new", "alice"] + (["--from", base] if base else [])
    result = run(*args)
    assert result.exit_code == 0, result.stderr
    assert "wrote alice.yaml" in result.stderr
    text = (tmp_path / "alice.yaml").read_text()
    assert text.count("#") > 10, "the template explains itself"
    check = run("validate", "alice.yaml")
    assert check.exit_code == 0 and check.stderr == ""
    loaded = pwdsim.load_profile(tmp_path / "alice.yaml")
    source = pwdsim.load_profile(base or "moderate")
    assert loaded.name == "alice"
    assert all(loaded.table(l) == source.table(l) for l in source.levels)


def test_new_refuses_to_overwrite_and_a_bad_name(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "alice.yaml").write_text("keep me")
    refused = run("new", "alice")
    assert refused.exit_code == 1 and "already exists" in refused.stderr and "--force" in refused.stderr
    assert (tmp_path / "alice.yaml").read_text() == "keep me"
    assert run("new", "alice", "--force").exit_code == 0
    bad = run("new", "al ice")
    assert bad.exit_code == 1 and "not a valid profile name" in bad.stderr
    assert not list(tmp_path.glob(".*.tmp"))


def test_usage_errors_keep_exit_status_2(run):
    assert run("validate", "--no-such-option").exit_code == 2
    assert run("show").exit_code == 2


def test_validate_does_not_import_the_simulation():
    code = (
        "import sys; from typer.testing import CliRunner; from pwdsim.cli import app;"
        "r = CliRunner().invoke(app, ['validate']); assert r.exit_code == 0, r.output;"
        "print(sorted(m for m in ('numpy', 'numba', 'pwdsim.sim.experiment') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
