"""The compiled dialogue model: shapes, distributions, hand-computed values, bad settings."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.profiles.model import Profile
from pwdsim.sim.model.mdp import (
    IRRELEVANT,
    NO_FOLLOW_UP,
    NO_RESPONSE,
    QUESTION,
    RELEVANT,
    STATES,
    check_model,
    compile_model,
    cumulative,
    episode_horizon,
)
from pwdsim.sim.settings import Settings

USERS = ("unimpaired", "mci", "moderate", "severe")


@pytest.mark.parametrize("name", USERS)
def test_every_row_is_a_distribution(name):
    profile = pwdsim.load_profile(name)
    for level in profile.levels:
        model = compile_model(profile, level, Settings())
        assert model.transition.shape == (5, 12, 5)
        assert model.reward.shape == (5, 12, 5)
        assert model.terminal.shape == model.start.shape == (5,)
        np.testing.assert_allclose(model.transition.sum(axis=2), 1.0, rtol=0, atol=1e-12)
        assert (model.transition >= 0).all()
        assert model.start.sum() == 1.0 and model.start[QUESTION] == 1.0
        assert model.states == STATES and model.start_state == QUESTION
        assert model.max_steps == 1


def test_one_action_by_hand():
    """moderate, high engagement, action (0.7, moderate): rates 0.63 / 0.22 / 0.15 (Table IV)."""
    model = compile_model(pwdsim.load_profile("moderate"), "high", Settings())
    a = model.actions.index((0.7, "moderate"))
    assert a == 2 * 3 + 1  # rate-major: rate index 2, difficulty index 1
    p = model.transition[QUESTION, a]
    assert p[QUESTION] == 0.0
    assert p[NO_FOLLOW_UP] == pytest.approx(0.3, abs=1e-15)
    assert p[RELEVANT] == pytest.approx(0.7 * 0.63, abs=1e-15)
    assert p[IRRELEVANT] == pytest.approx(0.7 * 0.22, abs=1e-15)
    assert p[NO_RESPONSE] == pytest.approx(0.7 * 0.15, abs=1e-15)
    r = model.reward[QUESTION, a]
    assert r[[NO_FOLLOW_UP, RELEVANT, IRRELEVANT, NO_RESPONSE]] == pytest.approx([0, 2, 0.5, -0.4])
    assert model.action_label(a) == "[0.7, M]"


def test_actions_are_rate_major():
    model = compile_model(pwdsim.load_profile("mci"), "low", Settings())
    assert model.actions[:4] == ((0.1, "easy"), (0.1, "moderate"), (0.1, "difficult"), (0.4, "easy"))
    assert model.actions[-1] == (1.0, "difficult")


def test_terminal_states_absorb_with_no_reward():
    model = compile_model(pwdsim.load_profile("mci"), "high", Settings())
    for s in (NO_FOLLOW_UP, RELEVANT, IRRELEVANT, NO_RESPONSE):
        assert model.terminal[s]
        assert (model.transition[s, :, s] == 1.0).all()
        assert (model.reward[s] == 0).all()
    assert not model.terminal[QUESTION]


def test_arrays_are_read_only():
    model = compile_model(pwdsim.load_profile("mci"), "high", Settings())
    with pytest.raises(ValueError):
        model.transition[0, 0, 0] = 1.0


def test_cumulative_rows_end_in_exactly_one():
    p = np.array([[0.1, 0.2, 0.7 - 1e-16, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0]])
    cum = cumulative(p)
    assert cum[0, 2] == cum[0, 3] == cum[0, 4] == 1.0  # from the last positive entry on
    assert cum[1, 4] == 1.0 and cum[1, 0] == 0.0
    model = compile_model(pwdsim.load_profile("severe"), "low", Settings())
    assert (cumulative(model.transition)[..., -1] == 1.0).all()


def _broken(edit):
    """The mci / high model with ``edit(transition, reward, start)`` applied to copies."""
    model = compile_model(pwdsim.load_profile("mci"), "high", Settings())
    p, r, start = (np.array(x) for x in (model.transition, model.reward, model.start))
    edit(p, r, start)
    return dataclasses.replace(model, transition=p, reward=r, start=start)


def _a_row_sums_to_0_9(p, r, start):
    p[QUESTION, 3, RELEVANT] -= 0.1


def _a_row_has_a_negative_entry(p, r, start):
    p[QUESTION, 0] = [0.0, 1.2, -0.2, 0.0, 0.0]  # it still sums to 1


def _a_reward_is_infinite(p, r, start):
    r[QUESTION, 5, RELEVANT] = np.inf


def _a_reward_is_nan(p, r, start):
    r[QUESTION, 5, RELEVANT] = np.nan


def _the_start_sums_to_0_5(p, r, start):
    start[QUESTION] = 0.5


@pytest.mark.parametrize(("edit", "message"), [
    (_a_row_sums_to_0_9, "every row P"), (_a_row_has_a_negative_entry, "every row P"),
    (_a_reward_is_infinite, "rewards must be finite"), (_a_reward_is_nan, "rewards must be finite"),
    (_the_start_sums_to_0_5, "start must be a probability distribution"),
], ids=["row-sums-to-0.9", "negative-entry", "infinite-reward", "nan-reward", "start-sums-to-0.5"])
def test_check_model_refuses_arrays_that_are_not_an_mdp(edit, message):
    check_model(_broken(lambda p, r, s: None))  # the model as compiled passes
    with pytest.raises(ValueError, match=message):
        check_model(_broken(edit))


def test_horizon_rejects_cycles():
    p = np.zeros((2, 1, 2))
    p[0, 0, 1] = p[1, 0, 0] = 1.0
    with pytest.raises(ValueError, match="cycle"):
        episode_horizon(p, np.array([False, False]), np.array([1.0, 0.0]))


def _one_level_profile():
    rates = {"relevant": 0.5, "irrelevant": 0.2}
    return Profile.model_validate(
        {
            "name": "only-high",
            "cognition": "mci",
            "responses": {"high": {d: rates for d in ("easy", "moderate", "difficult")}},
        }
    )


def test_missing_level_is_a_settings_error():
    with pytest.raises(SettingsError, match="no 'low' engagement level; choose one of high"):
        compile_model(_one_level_profile(), "low", Settings())
    with pytest.raises(SettingsError, match="unknown engagement level"):
        compile_model(_one_level_profile(), "bored", Settings())


def test_importing_pwdsim_does_not_import_numba():
    code = (
        "import sys, pwdsim, pwdsim.sim.settings, pwdsim.profiles.model, pwdsim.sim.model.mdp, pwdsim.sim.exact.solve, "
        "pwdsim.sim.experiment, pwdsim.sim.stats, pwdsim.sim.learners, pwdsim.cli; "
        "print('numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         timeout=120)
    assert out.stdout.strip() == "False"
