"""Learners on a profile with sensors: refused with the reason, never run as if the sensors
were not there; and ``compare``'s reference there is the optimum WITH the sensors."""

from __future__ import annotations

import pytest

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim.compare import hidden_value
from pwdsim.sim.exact.oracle import hidden_solution, session_references
from pwdsim.sim.exact.sensing import solve_sensing
from pwdsim.sim.model.sensing import sensor_specs, with_sensors
from pwdsim.sim.sensors import refuse_sensors
from pwdsim.sim.settings import Settings


@pytest.mark.parametrize("agent", ["q-learning", "belief", "psrl-belief", "random"])
def test_train_refuses_every_learner_on_an_every_turn_sensor(run, agent):
    result = run("train", "moderate-camera", "--agent", agent, "--seeds", "1", "--epochs", "1")
    assert result.exit_code == 1
    assert "sensor 'camera' read every turn" in result.stderr
    assert f"{agent} does not use readings yet" in result.stderr
    assert "Traceback" not in result.stderr + result.stdout


def test_compare_and_session_refuse_an_on_request_sensor_saying_none_can_look(run):
    for args in (["compare", "moderate-camera-eeg", "--agent", "sarsa,belief"],
                 ["session", "moderate-camera-eeg", "--agent", "sarsa", "--trained-for", "1"],
                 ["session", "moderate-camera-eeg", "--policy", "belief"]):
        result = run(*args, "--seeds", "1", "--epochs", "1") if args[0] == "compare" \
            else run(*args)
        assert result.exit_code == 1, args
        assert "sensor 'eeg' read on request" in result.stderr, args
        assert "cannot decide to look" in result.stderr, args


def test_a_profile_without_sensors_is_not_refused():
    refuse_sensors(pwdsim.load_profile("moderate-sessions"), "sarsa")  # no exception


def test_the_library_refusal_names_both_kinds():
    with pytest.raises(SettingsError, match="read on request.*read every turn"):
        refuse_sensors(pwdsim.load_profile("moderate-camera-eeg"), "ucb1")


def test_compares_reference_with_sensors_is_the_sensing_optimum():
    """Independent of ``sensing_value``: the sensing POMDP built and solved here from the
    profile's own sensors; and it differs from the blind optimum (the camera is worth ~1)."""
    settings = Settings()
    profile = pwdsim.load_profile("moderate-camera")
    session, _ = session_references(profile, settings)
    pomdp, blind = hidden_solution(session)
    with_camera = solve_sensing(with_sensors(pomdp, sensor_specs(profile)))
    value = hidden_value(profile, settings)
    assert value == pytest.approx(with_camera.lower, abs=1e-9)
    assert value > blind.lower + 0.5
    assert hidden_value(pwdsim.load_profile("moderate-sessions"), settings) == \
        pytest.approx(blind.lower, abs=1e-9)
