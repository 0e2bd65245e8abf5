"""The POMDP with sensors and its certified solver (``pwdsim.sim.exact.sensing``).

Checked against independent computations: the exhaustive tree of every reading, look, action
and outcome for two and three turns (the interval holds it), and two limits that hold
exactly on every shipped session profile: a sensor whose rows are all the same tells nothing
(the hidden value), and a perfect every-turn sensor shows the level (the oracle's value, minus
its costs).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.sim.exact.belief import solve_pomdp
from pwdsim.sim.exact.oracle import session_references
from pwdsim.sim.exact.sensing import solve_sensing
from pwdsim.sim.model.pomdp import from_session
from pwdsim.sim.model.sensing import (
    EVERY_TURN,
    ON_REQUEST,
    SensorSpec,
    sensor_specs,
    symmetric_sensor,
    with_sensors,
)

SESSION_PROFILES = sorted(p.stem for p in (ROOT / "users" / "sessions").glob("*.yaml"))


def base_pomdp(name: str = "moderate-sessions", turns: int | None = None, actions=None):
    profile = pwdsim.load_profile(name)
    session, refs = session_references(profile, pwdsim.Settings())
    pomdp = from_session(session)
    if actions is not None:
        pomdp = dataclasses.replace(pomdp, kernel=np.ascontiguousarray(pomdp.kernel[:, actions]),
                                    reward=np.ascontiguousarray(pomdp.reward[:, actions]),
                                    actions=tuple(pomdp.actions[a] for a in actions))
    if turns is not None:
        pomdp = dataclasses.replace(pomdp, horizon=turns)
    return pomdp, refs


def tree(pomdp, sensors) -> float:
    """The optimum with ``sensors`` by the exhaustive history tree, written from the semantics
    alone (no alpha-vector, no grid): every every-turn reading, every order of looks, every
    action and outcome, by recursion on the exact belief (a node met twice, with the same
    belief to 12 digits, is computed once)."""
    every = [s for s in sensors if s.when == EVERY_TURN]
    looks = [s for s in sensors if s.when == ON_REQUEST]
    gamma, turns = pomdp.gamma, pomdp.horizon

    def start_of_turn(t: int, belief: np.ndarray) -> float:
        if t == turns:
            return 0.0
        return read_every(t, belief, 0) - sum(s.cost for s in every)

    def read_every(t, belief, k):
        if k == len(every):
            return decide(t, belief, frozenset())
        total = 0.0
        for r in range(every[k].rows.shape[1]):
            joint = belief * every[k].rows[:, r]
            p = joint.sum()
            if p > 0:
                total += p * read_every(t, joint / p, k + 1)
        return total

    seen: dict = {}

    def decide(t, belief, read):
        key = (t, tuple(np.round(belief, 12)), read)
        if key not in seen:
            seen[key] = decide_anew(t, belief, read)
        return seen[key]

    def decide_anew(t, belief, read):
        best = -np.inf
        for a in range(pomdp.kernel.shape[1]):
            q = float(belief @ pomdp.reward[:, a])
            for o in range(pomdp.kernel.shape[2]):
                joint = belief @ pomdp.kernel[:, a, o, :]
                p = joint.sum()
                if p > 0:
                    q += gamma * p * start_of_turn(t + 1, joint / p)
            best = max(best, q)
        for j, spec in enumerate(looks):
            if j in read:
                continue
            v = -spec.cost
            for r in range(spec.rows.shape[1]):
                joint = belief * spec.rows[:, r]
                p = joint.sum()
                if p > 0:
                    v += p * decide(t, joint / p, read | {j})
            best = max(best, v)
        return best

    return start_of_turn(0, pomdp.start)


def skewed(name: str, when: str, cost: float) -> SensorSpec:
    """An asymmetric three-level sensor: good at telling low from the rest."""
    rows = np.array([[0.7, 0.2, 0.1], [0.3, 0.5, 0.2], [0.05, 0.15, 0.8]])
    return SensorSpec(name, rows, cost, when, ("high", "medium", "low"))


@pytest.mark.parametrize("turns, actions, sensors", [
    (2, None, [skewed("cam", EVERY_TURN, 0.0)]),
    (2, None, [skewed("eeg", ON_REQUEST, 0.05)]),
    (2, [0, 4, 9, 11], [skewed("cam", EVERY_TURN, 0.1), skewed("eeg", ON_REQUEST, 0.02)]),
    (3, [0, 4, 9, 11], [skewed("cam", EVERY_TURN, 0.0)]),
    (3, [0, 4, 11], [skewed("eeg", ON_REQUEST, 0.01)]),
    (2, [0, 4, 11], [skewed("eeg", ON_REQUEST, 0.01), symmetric_sensor(3, 0.8, cost=0.005,
                                                                         when=ON_REQUEST)]),
])
def test_the_interval_holds_the_exhaustive_tree(turns, actions, sensors):
    pomdp, _ = base_pomdp(turns=turns, actions=actions)
    exact = tree(pomdp, sensors)
    solution = solve_sensing(with_sensors(pomdp, sensors))
    assert solution.lower <= exact + 1e-9 <= solution.upper + 2e-9
    assert solution.gap <= 1e-3 * abs(exact)


def test_the_looks_matter_in_the_tree_case():
    """The on-request case above is not trivial: reading is worth something there, and the
    solver's policy reads."""
    pomdp, _ = base_pomdp(turns=2, actions=[0, 4, 11])
    look = [skewed("eeg", ON_REQUEST, 0.01)]
    assert tree(pomdp, look) > tree(pomdp, []) + 1e-3
    solution = solve_sensing(with_sensors(pomdp, look))
    assert solution.reads[0] > 0.5


@pytest.mark.parametrize("name", SESSION_PROFILES)
def test_an_uninformative_sensor_gives_the_hidden_value(name):
    pomdp, _ = base_pomdp(name)
    hidden = solve_pomdp(pomdp)
    flat = SensorSpec("flat", np.tile([0.5, 0.3, 0.2][:pomdp.n_states], (pomdp.n_states, 1))
                      / sum([0.5, 0.3, 0.2][:pomdp.n_states]), 0.0, EVERY_TURN,
                      pomdp.states)
    solution = solve_sensing(with_sensors(pomdp, [flat]))
    assert solution.lower == pytest.approx(hidden.lower, abs=1e-6)
    assert solution.upper == pytest.approx(hidden.upper, abs=1e-6)


@pytest.mark.parametrize("name", SESSION_PROFILES)
def test_a_perfect_every_turn_sensor_gives_the_oracles_value(name):
    pomdp, refs = base_pomdp(name)
    perfect = symmetric_sensor(pomdp.n_states, 1.0)
    solution = solve_sensing(with_sensors(pomdp, [perfect]))
    assert solution.lower == pytest.approx(refs.oracle_value, abs=1e-6)
    assert solution.upper == pytest.approx(refs.oracle_value, abs=1e-6)
    costly = solve_sensing(with_sensors(pomdp, [symmetric_sensor(pomdp.n_states, 1.0,
                                                                 cost=0.1)]))
    assert costly.lower == pytest.approx(refs.oracle_value - pomdp.horizon * 0.1, abs=1e-6)


def test_two_every_turn_sensors_are_one_joint_reading():
    pomdp, _ = base_pomdp()
    a, b = symmetric_sensor(3, 0.7, cost=0.01), skewed("b", EVERY_TURN, 0.02)
    joint = with_sensors(pomdp, [a, b])
    assert joint.every.shape == (3, 9) and joint.every_cost == pytest.approx(0.03)
    np.testing.assert_allclose(joint.every.sum(axis=1), 1.0)
    np.testing.assert_allclose(joint.every[:, 3 * 1 + 2], a.rows[:, 1] * b.rows[:, 2])


def test_the_shipped_sensors_add_value_and_the_eeg_is_read():
    profile = pwdsim.load_profile("moderate-camera-eeg")
    pomdp, refs = base_pomdp("moderate-camera-eeg")
    hidden = solve_pomdp(pomdp).lower
    camera = solve_sensing(with_sensors(pomdp, sensor_specs(profile, ["camera"])))
    both = solve_sensing(with_sensors(pomdp, sensor_specs(profile)))
    assert hidden < camera.lower <= both.lower <= both.upper < refs.oracle_value
    assert both.gap <= 1e-3 * both.lower
    assert 0 < both.reads[0] < 20
    with pytest.raises(pwdsim.SettingsError, match="no sensor 'sonar'"):
        sensor_specs(profile, ["sonar"])


# ---- the commands ---------------------------------------------------------------------------


def test_solve_reports_the_worth_of_each_sensor_in_json(run):
    import json

    result = run("solve", "moderate-camera-eeg", "--json")
    assert result.exit_code == 0, result.stderr
    document = json.loads(result.stdout)
    sensing = document["sensing"]
    hidden = document["session"]["hidden"]["value"]
    assert sensing["none"] == hidden and sensing["perfect"] == document["session"]["oracle"]["value"]
    camera, eeg, both = sensing["sensors"]["camera"], sensing["sensors"]["eeg"], sensing["all"]
    for w in (camera, eeg, both):
        assert w["lower"] <= w["upper"] <= w["lower"] * 1.001
        assert w["worth"] == pytest.approx(w["value"] - hidden)
        assert w["share_of_perfect"] == pytest.approx(w["worth"] / (sensing["perfect"] - hidden))
    assert camera["worth"] == camera["worth_if_free"]  # the camera is free
    assert eeg["worth_if_free"] > eeg["worth"] > 0 and eeg["reads_per_session"]["eeg"] > 0
    assert both["sensors"] == ["camera", "eeg"] and both["value"] >= camera["value"]
    assert "reads_per_session" not in camera
    text = run("solve", "moderate-camera-eeg")
    assert "what each sensor is worth" in text.stdout and "all:" in text.stdout


def test_a_profile_without_sensors_solves_as_before(run):
    import json

    document = json.loads(run("solve", "moderate-sessions", "--json").stdout)
    assert "sensing" not in document
    pomdp, _ = base_pomdp()
    assert document["session"]["hidden"]["value"] == solve_pomdp(pomdp).lower


def test_the_accuracy_curve_command(run, tmp_path):
    import json

    out = tmp_path / "curve.png"
    result = run("sensors", "moderate-sessions", "--accuracy", "0.5..1.0", "--steps", "2",
                 "--cost", "0.02", "--out", out, "--json")
    assert result.exit_code == 0, result.stderr
    curve = json.loads(result.stdout)
    assert out.stat().st_size > 1000
    first, last = curve["points"]
    assert [first["accuracy"], last["accuracy"]] == [0.5, 1.0]
    paid = 0.02 * 20
    assert last["every_turn"]["value"] == pytest.approx(curve["perfect"] - paid, abs=1e-6)
    assert last["break_even_cost"] == pytest.approx((curve["perfect"] - curve["none"]) / 20,
                                                    abs=1e-6)
    assert first["every_turn"]["lower"] <= last["every_turn"]["lower"]
    assert curve["accuracy_needed"]["every-turn"]["0.5"] is not None
    again = run("sensors", "moderate-sessions", "--steps", "1", "--out", out)
    assert again.exit_code == 1 and "already exists" in again.stderr


@pytest.mark.parametrize("args, status, fragment", [
    (("moderate-sessions", "--accuracy", "0.2..1"), 1, "accuracy 0.2 is outside 0.333..1"),
    (("moderate-sessions", "--accuracy", "high"), 2, "is not an accuracy"),
    (("moderate", "--steps", "1"), 1, "has no dynamics section"),
    (("moderate-sessions", "--steps", "1", "--out", "curve.gif"), 1, "figure format"),
])
def test_the_accuracy_curve_refuses_bad_input(run, args, status, fragment):
    result = run("sensors", *args)
    assert result.exit_code == status
    assert fragment in result.stderr


def play_value(solution, pomdp) -> float:
    """The expected return of the solver's policy (``SensingSolution.decide``) played along
    every branch of the history tree: its readings, its looks, its actions, every outcome."""
    sensing = solution.sensing
    looks = sensing.looks

    def turn(t, belief):
        if t == pomdp.horizon:
            return 0.0
        total = -sensing.every_cost
        for r in range(sensing.n_readings):
            joint = belief * sensing.every[:, r]
            p = joint.sum()
            if p > 0:
                total += p * act(t, joint / p, 0)
        return total

    def act(t, belief, mask):
        choice = solution.decide(t, belief, mask)
        if choice < 0:
            j = -choice - 1
            total = -looks[j].cost
            for r in range(looks[j].rows.shape[1]):
                joint = belief * looks[j].rows[:, r]
                p = joint.sum()
                if p > 0:
                    total += p * act(t, joint / p, mask | (1 << j))
            return total
        total = float(belief @ pomdp.reward[:, choice])
        for o in range(pomdp.kernel.shape[2]):
            joint = belief @ pomdp.kernel[:, choice, o, :]
            p = joint.sum()
            if p > 0:
                total += pomdp.gamma * p * turn(t + 1, joint / p)
        return total

    return turn(0, pomdp.start)


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@st.composite
def random_sensor(draw, name):
    rows = np.array([[draw(st.floats(0.05, 1.0)) for _ in range(3)] for _ in range(3)])
    rows /= rows.sum(axis=1, keepdims=True)
    when = draw(st.sampled_from([EVERY_TURN, ON_REQUEST]))
    cost = draw(st.sampled_from([0.0, 0.01, 0.1]))
    return SensorSpec(name, rows, cost, when, ("high", "medium", "low"))


@settings(max_examples=8, deadline=None)
@given(first=random_sensor("a"), second=random_sensor("b"), two=st.booleans())
def test_random_sensors_the_interval_holds_the_tree_and_the_policy_plays_its_value(first,
                                                                                   second, two):
    """Any sensors (random rows, costs, kinds), two turns, three actions: the interval holds
    the exhaustive tree's optimum, and the policy the solver returns, played along every
    branch, earns at least its lower bound (and no more than the optimum)."""
    pomdp, _ = base_pomdp(turns=2, actions=[0, 4, 11])
    sensors = [first, second] if two else [first]
    exact = tree(pomdp, sensors)
    solution = solve_sensing(with_sensors(pomdp, sensors))
    assert solution.lower <= exact + 1e-9 <= solution.upper + 2e-9
    played = play_value(solution, pomdp)
    assert solution.lower - 1e-9 <= played <= exact + 1e-9
