"""The four built-in users equal the paper's Tables II-V, number for number.

This file holds its own transcription of the tables (read off ../shared/paper/paper.tex), so
that a typo in users/*.yaml cannot agree with itself.
"""

from __future__ import annotations

import math

import pytest

import pwdsim
from pwdsim.profiles.builtin import builtin_profiles, data_dir

# (relevant, irrelevant, none) per engagement level, rows easy, moderate, difficult.
PAPER = {
    "unimpaired": {  # Table II
        "high": [(1, 0, 0), (1, 0, 0), (1, 0, 0)],
        "medium": [(0.95, 0, 0.05), (0.92, 0, 0.08), (0.90, 0, 0.10)],
        "low": [(0.90, 0, 0.10), (0.88, 0, 0.12), (0.85, 0, 0.15)],
    },
    "mci": {  # Table III
        "high": [(0.9, 0.1, 0), (0.86, 0.14, 0), (0.82, 0.18, 0)],
        "medium": [(0.83, 0.11, 0.06), (0.75, 0.15, 0.10), (0.68, 0.20, 0.12)],
        "low": [(0.75, 0.14, 0.11), (0.65, 0.16, 0.19), (0.50, 0.18, 0.32)],
    },
    "moderate": {  # Table IV
        "high": [(0.70, 0.20, 0.10), (0.63, 0.22, 0.15), (0.50, 0.23, 0.27)],
        "medium": [(0.60, 0.21, 0.19), (0.50, 0.25, 0.25), (0.30, 0.20, 0.50)],
        "low": [(0.35, 0.15, 0.50), (0.20, 0.13, 0.67), (0.08, 0.10, 0.82)],
    },
    "severe": {  # Table V
        "high": [(0.04, 0.08, 0.88), (0.02, 0.08, 0.90), (0.01, 0.04, 0.95)],
        "medium": [(0.02, 0.05, 0.93), (0.01, 0.04, 0.95), (0.005, 0.02, 0.975)],
        "low": [(0.01, 0.04, 0.95), (0, 0.02, 0.98), (0, 0.01, 0.99)],
    },
}


def test_the_four_paper_users_are_built_in_in_cognition_order():
    assert list(builtin_profiles()) == ["unimpaired", "mci", "moderate", "severe"]


@pytest.mark.parametrize("name", PAPER)
def test_numbers_equal_the_paper(name):
    profile = pwdsim.load_profile(name)
    assert profile.name == name and profile.cognition == name
    assert profile.levels == ("high", "medium", "low")
    for level, rows in PAPER[name].items():
        for got, want in zip(profile.table(level), rows):
            assert got == pytest.approx(want, abs=1e-12)
            assert math.fsum(got) == pytest.approx(1, abs=1e-12)


def test_the_built_ins_validate_together_with_only_the_papers_own_warnings():
    reports = pwdsim.check_paths(builtin_profiles().values())
    assert all(not r.errors for r in reports)
    warned = {(r.profile.name, d.where) for r in reports for d in r.warnings}
    # The paper's expectation that irrelevant responses rise as cognition falls is broken by
    # its own tables: mci against moderate at low engagement, moderate and difficult questions.
    assert warned == {
        ("moderate", "responses.low.moderate.irrelevant"),
        ("moderate", "responses.low.difficult.irrelevant"),
    }


@pytest.mark.parametrize("path", sorted(data_dir("users").glob("*.yaml")), ids=lambda p: p.stem)
def test_built_in_files_carry_the_schema_line(path):
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first == "# yaml-language-server: $schema=../docs/profile.schema.json"


def test_a_name_resolves_to_the_built_in_and_a_path_to_the_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert pwdsim.load_profile("mci").name == "mci"
    assert pwdsim.load_profile(data_dir("users") / "mci.yaml").name == "mci"
