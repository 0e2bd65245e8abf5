"""experiments/paper.yaml writes out the paper's settings, which are Settings' defaults."""

from __future__ import annotations

from pathlib import Path

import yaml

from pwdsim.sim.settings import Settings

PAPER = Path(__file__).resolve().parent.parent / "experiments" / "paper.yaml"


def test_paper_experiment_is_the_defaults():
    with PAPER.open(encoding="utf-8") as f:
        data = yaml.safe_load(f)
    assert Settings.model_validate(data) == Settings()
    assert set(data) == set(Settings.model_fields)  # every field written out


def test_the_shipped_sweeps_are_not_offered_as_experiments():
    from pwdsim.sim.settings_file import builtin_experiments

    assert list(builtin_experiments()) == ["paper"]
