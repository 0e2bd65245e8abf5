"""Learners on a profile with sensors: refused with the reason, never run as if the sensors
were not there; and ``compare``'s reference there is the optimum WITH the sensors."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim.compare import hidden_value
from pwdsim.sim.exact.oracle import hidden_solution, session_references
from pwdsim.sim.exact.sensing import solve_sensing
from pwdsim.sim.model.sensing import sensor_specs, with_sensors
from pwdsim.sim.sensors import IGNORED, READINGS, refuse_sensors
from pwdsim.sim.settings import Settings


@pytest.mark.parametrize("agent", ["belief", "psrl-belief"])
def test_train_runs_the_belief_learners_on_an_every_turn_sensor(run, agent):
    """They filter on the readings now (tests/test_sensing_belief.py): no refusal."""
    result = run("train", "moderate-camera", "--agent", agent, "--seeds", "1", "--epochs", "1")
    assert result.exit_code == 0, result.stderr


def test_train_refuses_observing_engagement_on_a_profile_with_sensors(run):
    result = run("train", "moderate-camera", "--observe", "engagement", "--seeds", "1",
                 "--epochs", "1")
    assert result.exit_code == 1
    assert "--observe engagement sees the level itself" in result.stderr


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
    """On-request sensors always; every-turn ones only with the reason the caller gives (a
    policy file); none for the camera alone when every-turn readings are used."""
    with pytest.raises(SettingsError, match="read on request.*read every turn, and no file"):
        refuse_sensors(pwdsim.load_profile("moderate-camera-eeg"), "export", "no file")
    with pytest.raises(SettingsError, match="read on request") as caught:
        refuse_sensors(pwdsim.load_profile("moderate-camera-eeg"), "the belief robot")
    assert "read every turn" not in str(caught.value)
    refuse_sensors(pwdsim.load_profile("moderate-camera"), "the belief robot")  # reads it
    with pytest.raises(SettingsError, match="sensor 'camera' read every turn"):
        refuse_sensors(pwdsim.load_profile("moderate-camera"), "export", "no file")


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


# -- model-free learners observe the last outcome and the latest every-turn reading --------

CAMERA = (ROOT / "users" / "sessions" / "moderate-camera.yaml").read_text()
ROWS = """      high:   {high: 0.8, medium: 0.15, low: 0.05}
      medium: {high: 0.15, medium: 0.7, low: 0.15}
      low:    {high: 0.05, medium: 0.2, low: 0.75}
"""


def camera_with(tmp_path, rows: str, cost: float = 0.0):
    """moderate-camera with the camera's rows (and cost) replaced."""
    assert ROWS in CAMERA
    text = CAMERA.replace(ROWS, rows).replace("    cost: 0\n", f"    cost: {cost}\n")
    path = tmp_path / "camera.yaml"
    path.write_text(text)
    return pwdsim.load_profile(path)


def test_the_compiled_model_with_readings_is_a_distribution_everywhere():
    profile = pwdsim.load_profile("moderate-camera")
    session, _ = session_references(profile, Settings(), READINGS)
    assert session.transition.shape[1:] == (45, session.n_actions, 45)
    assert np.allclose(session.transition.sum(axis=-1), 1.0, atol=1e-12)
    assert (session.transition >= 0).all()
    assert session.start.sum() == pytest.approx(1.0, abs=1e-12)
    assert session.observe.max() == 14 and session.n_observations == 15


def test_the_observation_encoding_by_hand(tmp_path):
    """Two levels of the tiny case written out: state (e, o, r) = e*15 + o*3 + r, seen as
    o*3 + r (or o alone with --observe outcome); the reading drawn from the NEXT level's row;
    the start's reading from the start level's row; each turn pays the cost."""
    profile = camera_with(tmp_path, ROWS, cost=0.25)
    base, _ = session_references(profile, Settings(), "outcome")
    seen, _ = session_references(profile, Settings(), READINGS)
    blind, _ = session_references(profile, Settings(), IGNORED)
    rows = np.array([[0.8, 0.15, 0.05], [0.15, 0.7, 0.15], [0.05, 0.2, 0.75]])
    for e, o, r in [(0, 0, 0), (1, 2, 1), (2, 4, 2)]:
        s = e * 15 + o * 3 + r
        assert seen.observe[0, s] == o * 3 + r and seen.observe[7, s] == o * 3 + r
        assert blind.observe[3, s] == o
        assert seen.level_of(s) == profile.levels[e]
        for a in (0, 5):
            for e2, o2, r2 in [(0, 1, 2), (2, 3, 0), (1, 2, 1)]:
                s2 = e2 * 15 + o2 * 3 + r2
                assert seen.transition[0, s, a, s2] == pytest.approx(
                    base.transition[0, e * 5 + o, a, e2 * 5 + o2] * rows[e2, r2], abs=1e-15)
                assert seen.reward[s, a, s2] == pytest.approx(
                    base.reward[e * 5 + o, a, e2 * 5 + o2] - 0.25, abs=1e-15)
    for e in range(3):
        for r in range(3):
            assert seen.start[e * 15 + r] == pytest.approx(base.start[e * 5] * rows[e, r])
    assert seen.observations[4] == "NF/medium"
    assert blind.transition is not None and np.array_equal(blind.transition, seen.transition)


DEGENERATE = """      high:   {high: 1}
      medium: {high: 1}
      low:    {high: 1}
"""


@pytest.mark.parametrize("agent", ["q-learning", "sarsa"])
def test_a_sensor_that_always_reads_the_same_learns_as_no_sensor(tmp_path, agent):
    """A sensor whose rows are all the same point mass tells nothing: every reading is
    'high', so the learner sees o * 3 + 0 where it saw o, the engine draws the same next
    state from the same uniform (the cumulative sums gain only zeros), and the training is
    the same draw for draw: every curve equal to the profile without the sensor."""
    from pwdsim.sim.experiment import train

    settings = Settings(agent=agent, seeds=3, epochs=4)
    with_camera = train(camera_with(tmp_path, DEGENERATE), settings, workers=1)
    without = train(pwdsim.load_profile("moderate-sessions"), settings, workers=1)
    a, b = with_camera.levels[0].curves, without.levels[0].curves
    for metric in ("average_return", "cumulative_regret"):
        assert np.allclose(a[metric].mean, b[metric].mean, rtol=0, atol=1e-9), metric


@pytest.mark.parametrize("agent", ["q-learning", "shielded"])
def test_with_a_caregiver_a_sensor_that_always_reads_the_same_learns_as_no_sensor(
        tmp_path, agent):
    """The readings and the caregiver's call together: moderate-caregiver with the same
    uninformative camera trains draw for draw as moderate-caregiver alone (returns, regret
    and the low turns counted against the safety limit), by the argument above: the
    outcomes CG included, each state gains one reading that is always 'high'."""
    from pwdsim.sim.experiment import train

    text = (ROOT / "users" / "sessions" / "moderate-caregiver.yaml").read_text()
    sensors = CAMERA[CAMERA.index("sensors:"):].replace(ROWS, DEGENERATE)
    path = tmp_path / "caregiver-camera.yaml"
    path.write_text(text.rstrip() + "\n" + sensors)
    settings = Settings(agent=agent, seeds=3, epochs=4)
    with_camera = train(pwdsim.load_profile(path), settings, workers=1)
    without = train(pwdsim.load_profile("moderate-caregiver"), settings, workers=1)
    a, b = with_camera.levels[0], without.levels[0]
    for metric in ("average_return", "cumulative_regret", "low_turns"):
        assert np.allclose(a.curves[metric].mean, b.curves[metric].mean, rtol=0,
                           atol=1e-9), metric


def test_observe_outcome_ignores_an_uninformative_sensor(tmp_path):
    """With --observe outcome the readings are drawn but not seen; with rows all equal
    (uniform) the next (level, outcome) block of the cumulative sums is the same as without
    the sensor, so the same uniform picks the same block: the same training up to the
    rounding of the sums (1e-9)."""
    from pwdsim.sim.experiment import train

    uniform = DEGENERATE.replace("{high: 1}", "{high: 0.25, medium: 0.5, low: 0.25}")
    settings = Settings(agent="q-learning", seeds=3, epochs=4, observe="outcome")
    with_camera = train(camera_with(tmp_path, uniform), settings, workers=1)
    without = train(pwdsim.load_profile("moderate-sessions"), settings, workers=1)
    a, b = with_camera.levels[0].curves, without.levels[0].curves
    assert np.allclose(a["average_return"].mean, b["average_return"].mean, atol=1e-9)


def test_compare_on_the_camera_names_the_optimum_with_it(run):
    import json

    text = run("compare", "moderate-camera", "--agent", "q-learning", "--seeds", "2",
               "--epochs", "2")
    assert text.exit_code == 0, text.stderr
    assert "optimum with camera (engagement hidden) 14.620" in " ".join(text.stdout.split())
    result = run("compare", "moderate-camera", "--agent", "q-learning", "--seeds", "2",
                 "--epochs", "2", "--json")
    row = json.loads(result.stdout)["rows"][0]
    assert row["sensors"] == ["camera"] and row["hidden"] == pytest.approx(14.620, abs=5e-4)


def test_the_command_line_default_sees_the_readings_and_observe_outcome_does_not(run):
    """Through the CLI's settings (rebuilt per learner): default = readings, given outcome =
    ignored; the two trainings differ (a fault where the default was lost made them equal)."""
    import json

    outs = []
    for extra in ([], ["--observe", "outcome"]):
        result = run("compare", "moderate-camera", "--agent", "q-learning", "--seeds", "2",
                     "--epochs", "3", "--json", *extra)
        assert result.exit_code == 0, result.stderr
        outs.append(json.loads(result.stdout)["rows"][0]["learners"][0]["regret_mean"])
    assert outs[0] != outs[1]
