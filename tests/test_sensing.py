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
