"""The constrained optimum with engagement hidden and sensors read (docs/caregiver.md, "With
a sensor"): a caregiver profile with a camera.

Checked against independent computations: the interval against the sequence-form LP over the
whole history tree with readings (every every-turn reading, every look and its reading,
every action and outcome; every randomised history-dependent policy), written from the
semantics alone; and two limits that must hold exactly: a sensor whose rows are all the same
gives the interval without sensors, a perfect free every-turn sensor the visible LP's value.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from conftest import ROOT
from scipy.optimize import linprog
from scipy.sparse import coo_matrix

import pwdsim
from pwdsim.profiles.check import check_text
from pwdsim.sim.exact.constrained import constrained_plan, level_model
from pwdsim.sim.exact.constrained_hidden import (
    LagrangianSolver,
    pomdp_costs,
    solve_constrained_hidden,
)
from pwdsim.sim.exact.constrained_sensing import SensingLagrangianSolver
from pwdsim.sim.exact.oracle import session_references
from pwdsim.sim.model.caregiver import has_call
from pwdsim.sim.model.pomdp import from_session
from pwdsim.sim.model.sensing import (
    EVERY_TURN,
    ON_REQUEST,
    SensorSpec,
    symmetric_sensor,
    with_sensors,
)
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.settings import Settings

SHIPPED = ROOT / "users" / "sessions" / "moderate-caregiver-camera.yaml"
TEXT = SHIPPED.read_text(encoding="utf-8")
#: A small action set for the exhaustive checks: rest or ask an easy question, or call.
SMALL = Settings(rates=(0.1, 1.0), difficulties=("easy",))


def _pomdp(turns: int | None = None, settings: Settings | None = None):
    settings = settings or Settings()
    text = TEXT if turns is None else TEXT.replace("turns: 20", f"turns: {turns}")
    report = check_text(text, "p.yaml")
    assert not report.errors, [d.format() for d in report.errors]
    session = compile_session(report.profile, settings)
    return from_session(session), session


def skewed(name: str, when: str, cost: float) -> SensorSpec:
    """An asymmetric three-level sensor: good at telling low from the rest."""
    rows = np.array([[0.7, 0.2, 0.1], [0.3, 0.5, 0.2], [0.05, 0.15, 0.8]])
    return SensorSpec(name, rows, cost, when, ("high", "medium", "low"))


def sequence_form_with_readings(pomdp, sensors, limits: dict) -> float:
    """The constrained optimum with ``sensors`` over every randomised history-dependent
    policy, exactly: the sequence-form LP over the robot's information sets. An information
    set is what the robot knows before a decision (its past actions, outcomes, every-turn
    readings, and the looks of this turn with their readings), held as the unnormalised joint
    P(level, all it saw | its actions) (E,). Its choices are the actions and the looks not
    yet made this turn; the realisation weights x(I, c) satisfy sum_c x(I, c) = the weight of
    the choice that led to I (1 at the first turn's readings). A look j at I costs
    gamma^t c_j times I's probability; an action a earns gamma^t joint . reward[:, a] and counts
    joint . cost[:, a]; the every-turn sensors cost their sum at every turn, whatever happens.
    Written from the semantics (docs/sensing.md), independent of the solvers."""
    every = [s for s in sensors if s.when == EVERY_TURN]
    looks = [s for s in sensors if s.when == ON_REQUEST]
    n_a, n_o = pomdp.reward.shape[1], pomdp.kernel.shape[2]
    costs = pomdp_costs(pomdp)
    sets: list[tuple[int, np.ndarray, int | None, frozenset]] = []  # (turn, joint, parent, read)

    def readings(joint, parent, turn):
        """Every joint every-turn reading from ``joint``: an information set each."""
        joints = [joint]
        for spec in every:
            joints = [j * spec.rows[:, r] for j in joints for r in range(spec.rows.shape[1])]
        for j in joints:
            if j.sum() > 1e-15:
                sets.append((turn, j, parent, frozenset()))

    readings(pomdp.start.copy(), None, 0)
    choices: list[list[tuple[str, int]]] = []  # per set: ("act", a) or ("look", j)
    variables: dict[tuple[int, int], int] = {}  # (set, choice) -> its column
    i = 0
    while i < len(sets):  # sets grow as their children are met
        turn, joint, _, read = sets[i]
        choices.append([("act", a) for a in range(n_a)]
                       + [("look", j) for j in range(len(looks)) if j not in read])
        for k, (kind, x) in enumerate(choices[i]):
            var = variables[(i, k)] = len(variables)
            if kind == "look":
                for r in range(looks[x].rows.shape[1]):
                    child = joint * looks[x].rows[:, r]
                    if child.sum() > 1e-15:
                        sets.append((turn, child, var, read | {x}))
            elif turn + 1 < pomdp.horizon:
                for o in range(n_o):
                    readings(joint @ pomdp.kernel[:, x, o, :], var, turn + 1)
        i += 1
    n = len(variables)
    objective = np.zeros(n)
    counts = {name: np.zeros(n) for name in limits}
    rows, cols, vals = [], [], []  # the equalities, sparse: one row per information set
    b_eq = np.zeros(len(sets))
    for i, (turn, joint, parent, _) in enumerate(sets):
        for k, (kind, x) in enumerate(choices[i]):
            var = variables[(i, k)]
            rows.append(i), cols.append(var), vals.append(1.0)
            if kind == "look":
                objective[var] = -pomdp.gamma ** turn * looks[x].cost * joint.sum()
            else:
                objective[var] = pomdp.gamma ** turn * float(joint @ pomdp.reward[:, x])
                for name in limits:
                    counts[name][var] = float(joint @ costs[name][:, x])
        if parent is None:
            b_eq[i] = 1.0
        else:
            rows.append(i), cols.append(parent), vals.append(-1.0)
    a_eq = coo_matrix((vals, (rows, cols)), shape=(len(sets), n)).tocsr()
    result = linprog(-objective, A_ub=np.array([counts[k] for k in limits]),
                     b_ub=[limits[k] for k in limits], A_eq=a_eq, b_eq=b_eq,
                     bounds=(0, None), method="highs")
    assert result.status == 0
    paid = sum(s.cost for s in every) * sum(pomdp.gamma ** t for t in range(pomdp.horizon))
    return -result.fun - paid


@pytest.mark.parametrize("turns, settings, sensors, limits", [
    (2, Settings(), [skewed("cam", EVERY_TURN, 0.0)], {"low_turns": 0.5}),
    (2, Settings(), [skewed("cam", EVERY_TURN, 0.01)], {"low_turns": 0.55, "calls": 0.3}),
    (3, SMALL, [skewed("cam", EVERY_TURN, 0.0)], {"low_turns": 0.8}),
    (3, SMALL.model_copy(update={"gamma": 0.8}), [skewed("cam", EVERY_TURN, 0.0)],
     {"low_turns": 0.8}),
    (2, Settings(), [skewed("eeg", ON_REQUEST, 0.02)], {"low_turns": 0.5}),
    (2, Settings(), [skewed("eeg", ON_REQUEST, 0.01)], {"low_turns": 0.45}),
    (3, SMALL, [skewed("eeg", ON_REQUEST, 0.01)], {"low_turns": 0.8}),
    (2, Settings(), [skewed("cam", EVERY_TURN, 0.0), skewed("eeg", ON_REQUEST, 0.01)],
     {"low_turns": 0.5, "calls": 0.4}),
])
def test_the_interval_with_readings_holds_the_exhaustive_constrained_value(turns, settings,
                                                                           sensors, limits):
    pomdp, _ = _pomdp(turns, settings)
    exact = sequence_form_with_readings(pomdp, sensors, limits)
    blind = sequence_form_with_readings(pomdp, [], limits)
    assert exact > blind + 1e-3  # the readings matter here: the case is not the blind one
    found = solve_constrained_hidden(pomdp, limits,
                                     solver=SensingLagrangianSolver(with_sensors(pomdp, sensors),
                                                                    list(limits)))
    assert found.feasible
    assert found.lower - 1e-9 <= exact <= found.upper + 1e-9, (found.lower, exact, found.upper)
    for name, limit in limits.items():
        assert found.counts[name] <= limit + 1e-9
    assert found.lower == pytest.approx(sum(w * p.value for w, p in
                                            zip(found.mixture, found.plans, strict=True)))
    if any(s.when == ON_REQUEST for s in sensors):
        assert found.reads["eeg"] > 0.05  # the policy behind the lower bound reads


def test_the_exhaustive_lp_without_sensors_is_the_blind_one():
    """The LP above with no sensor is the constrained optimum without sensors, which the
    interval without sensors holds (a check of the check)."""
    pomdp, _ = _pomdp(2)
    exact = sequence_form_with_readings(pomdp, [], {"low_turns": 0.5})
    found = solve_constrained_hidden(pomdp, {"low_turns": 0.5})
    assert found.lower - 1e-9 <= exact <= found.upper + 1e-9


@pytest.mark.parametrize("limits", [{"low_turns": 3.0}, {"low_turns": 3.0, "calls": 1.0}])
def test_an_uninformative_sensor_gives_the_interval_without_sensors(limits):
    pomdp, _ = _pomdp()
    flat = SensorSpec("flat", np.tile([0.5, 0.3, 0.2], (3, 1)), 0.0, EVERY_TURN, pomdp.states)
    blind = solve_constrained_hidden(pomdp, limits, None, LagrangianSolver(pomdp, list(limits)))
    found = solve_constrained_hidden(
        pomdp, limits, None, SensingLagrangianSolver(with_sensors(pomdp, [flat]), list(limits)))
    assert found.lower == pytest.approx(blind.lower, abs=1e-9)
    assert found.upper == pytest.approx(blind.upper, abs=1e-9)
    for name in ("low_turns", "calls"):
        assert found.counts[name] == pytest.approx(blind.counts[name], abs=1e-9)
    for name in limits:
        assert found.multipliers[name] == pytest.approx(blind.multipliers[name], abs=1e-6)


@pytest.mark.parametrize("limits", [{"low_turns": 3.0}, {"low_turns": 5.0},
                                    {"low_turns": 3.0, "calls": 1.0}])
def test_a_perfect_free_every_turn_sensor_gives_the_visible_lps_value(limits):
    """Seeing every level exactly, the robot is the oracle under the limits: both ends equal
    the visible LP's value, and the bound's multipliers the LP's. (Column generation is run to
    a tight tolerance: its default stops within 1e-4 of the value.)"""
    pomdp, session = _pomdp()
    visible = constrained_plan(level_model(session), limits)
    perfect = symmetric_sensor(3, 1.0, levels=pomdp.states)
    found = solve_constrained_hidden(
        pomdp, limits, None, SensingLagrangianSolver(with_sensors(pomdp, [perfect]), list(limits)),
        improvement=1e-9)
    assert found.lower == pytest.approx(visible.value, abs=1e-6)
    assert found.upper == pytest.approx(visible.value, abs=1e-6)
    for name in limits:
        assert found.multipliers[name] == pytest.approx(visible.multipliers[name], abs=1e-4)


def test_the_shipped_profile_reports_the_optimum_with_its_camera():
    """``solve``'s document and text: the interval with the camera is certified, keeps the
    limit, lies between the blind robot's and the seeing one's, and its gap is within 0.5% of
    the value; what the camera saves is the difference of the two prices; the sensing worth
    is of the robot that may call."""
    from rich.console import Console

    from pwdsim.report.optimum import optimum_json, optimum_view
    from pwdsim.sim.exact.optimum import optimum

    found = optimum(pwdsim.load_profile("moderate-caregiver-camera"), Settings())
    document = json.loads(json.dumps(optimum_json(found)))
    safety = document["safety"]
    sensed, blind = safety["with_sensors"], safety["hidden"]
    assert sensed["sensors"] == ["camera"] and sensed["feasible"]
    assert sensed["lower"] <= sensed["upper"] <= sensed["lower"] * 1.005
    assert blind["upper"] < sensed["lower"] < safety["oracle"]["value"]
    assert sensed["low_turns"] <= 3 + 1e-9
    free = sensed["unconstrained"]
    assert free["lower"] <= free["upper"]
    assert free["value"] > safety["unconstrained"]["hidden"]["value"]
    assert sensed["price"] == pytest.approx(free["value"] - sensed["value"])
    assert sensed["saves"]["price"] == pytest.approx(safety["price"]["hidden"] - sensed["price"])
    assert sensed["saves"]["calls"] == pytest.approx(blind["calls"] - sensed["calls"])
    assert document["sensing"]["sensors"]["camera"]["value"] > blind["value"]
    console = Console(width=400, color_system=None, record=True, file=io.StringIO())
    console.print(optimum_view(found, Settings()))
    text = console.export_text()
    assert "with camera (sees outcomes and readings), constrained" in text
    assert "hidden (sees outcomes, no sensor), constrained" in text
    assert (f"with the camera, the robot that cannot see engagement earns {sensed['value']:.3f} "
            "under the limit") in text
    assert f"the camera saves {sensed['saves']['price']:.2f} points of the limit's price" in text


def test_a_limit_no_blind_robot_can_keep_is_kept_with_the_camera():
    """At most 1.1 low turns: the blind robot's certified least is above it, so no blind robot
    keeps it; with the camera a mixture keeps it, and solve says both."""
    from pwdsim.report.caregiver import sensed_words
    from pwdsim.sim.exact.safety import safety_references

    report = check_text(TEXT.replace("low_turns: 3 ", "low_turns: 1.1 "), "p.yaml")
    profile = report.profile
    session, _ = session_references(profile, Settings())
    from pwdsim.sim.exact.oracle import hidden_solution

    refs = safety_references(profile, Settings(), session, hidden_solution(session)[1])
    assert not refs.hidden.feasible and refs.hidden.upper is None
    assert refs.hidden.least[0] > 1.1
    sensed = refs.sensed.hidden
    assert sensed.feasible and sensed.counts["low_turns"] <= 1.1 + 1e-9
    assert sensed.lower <= sensed.upper < refs.oracle.value
    assert "a limit no robot without the camera can keep" in sensed_words(profile, refs)


def test_the_sensing_worth_of_a_caregiver_profile_offers_the_call():
    from pwdsim.sim.exact.oracle import hidden_solution

    profile = pwdsim.load_profile("moderate-caregiver-camera")
    session, _ = session_references(profile, Settings())
    pomdp, _ = hidden_solution(session)
    assert has_call(pomdp) and has_call(session)
