"""`pwdsim session --agent shielded`: the trained shielded learner played turn by turn
(docs/caregiver.md). The robot it plays keeps the limit exactly: checked by summing over every
path of a three-turn session with the robot itself deciding."""

from __future__ import annotations

import copy

import numpy as np
from conftest import ROOT

from pwdsim.profiles.check import check_text
from pwdsim.sim.exact.constrained import evaluate, level_model
from pwdsim.sim.experiment import session_model
from pwdsim.sim.learners import shielded
from pwdsim.sim.model.pomdp import from_session
from pwdsim.sim.settings import Settings

TEXT = (ROOT / "users" / "sessions" / "moderate-caregiver.yaml").read_text(encoding="utf-8")
HARDEST = 11  # [1.0, difficult]


def _session(turns: int, limit: float):
    text = (TEXT.replace("turns: 20", f"turns: {turns}")
            .replace("low_turns: 3 ", f"low_turns: {limit} "))
    report = check_text(text, "p.yaml")
    assert not report.errors
    session, _ = session_model(report.profile, Settings(agent="shielded"))
    return session


def _exact_low_turns(session, robot) -> float:
    """The expected low turns of ``robot`` over a session, summed over every path (the true
    level, the outcome and the next level at each turn), the robot deciding each action and
    told each outcome (a copy of it per branch)."""
    kernel = from_session(session, 0).kernel  # (E, A, O, E)
    n_e = kernel.shape[0]

    def go(t, e, robot):
        if t == session.turns:
            return 0.0
        a = robot.act(t)
        total = 1.0 if e == n_e - 1 else 0.0
        for o in range(kernel.shape[2]):
            for f in range(n_e):
                if kernel[e, a, o, f] > 0:
                    branch = copy.deepcopy(robot)
                    branch.observe(a, o)
                    total += kernel[e, a, o, f] * go(t + 1, f, branch)
        return total

    robot.reset()
    start = from_session(session, 0).start
    return sum(start[e] * go(0, e, copy.deepcopy(robot)) for e in range(n_e) if start[e] > 0)


def test_the_played_shielded_robot_keeps_the_limit_exactly():
    """A learner whose values prefer the hardest question after every outcome: played
    greedily without the shield it breaks the limit (0.5 low turns in three turns); the robot
    ``pwdsim session`` plays keeps it on every path's average, and uses most of it."""
    session = _session(3, 0.5)
    params = shielded.params(Settings(agent="shielded"), session)
    q, stats = shielded.memory(params, session)
    q[:, HARDEST] = 1.0
    hardest = np.zeros((3, len(session.levels), session.n_actions))
    hardest[..., HARDEST] = 1.0
    assert evaluate(level_model(session), hardest)[1]["low_turns"] > 0.5
    robot, exact = shielded.robot(params, q, stats, session)
    assert exact is None  # estimated by pwdsim session
    low = _exact_low_turns(session, robot)
    assert 0.4 < low <= 0.5 + 1e-12, low
    assert robot.charge > 0 and abs(robot.belief.sum() - 1) < 1e-12


def test_where_the_shield_never_binds_the_robot_plays_the_learners_greedy_choice():
    """With a limit of 2.9 low turns in three turns nothing is ever stopped: the robot's
    exact low turns are those of asking the hardest question at every turn."""
    session = _session(3, 2.9)
    params = shielded.params(Settings(agent="shielded"), session)
    q, stats = shielded.memory(params, session)
    q[:, HARDEST] = 1.0
    hardest = np.zeros((3, len(session.levels), session.n_actions))
    hardest[..., HARDEST] = 1.0
    robot, _ = shielded.robot(params, q, stats, session)
    expected = evaluate(level_model(session), hardest)[1]["low_turns"]
    assert abs(_exact_low_turns(session, robot) - expected) < 1e-12


def test_session_plays_the_shielded_learner(run):
    result = run("session", "moderate-caregiver", "--agent", "shielded", "--trained-for", "1")
    assert result.exit_code == 0, result.stderr
    flat = " ".join(result.stdout.split())
    assert "shielded after 1 epochs" in flat and "belief shown" in flat
    assert "expected return estimated from 1,000 sessions" in flat
