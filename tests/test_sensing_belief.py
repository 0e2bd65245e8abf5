"""``belief`` and ``psrl-belief`` with every-turn readings: the filters are Bayes' rule on
the readings (checked against sums over every path of levels), the limits hold (a sensor
that always reads the same changes nothing, a perfect one makes the belief a point mass),
and the camera helps psrl-belief."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import ROOT
from scipy import stats as scipy_stats

import pwdsim
from pwdsim.sim.exact.sensing import ReadingRobot, observed_belief, readings_solution
from pwdsim.sim.jobs import make_job
from pwdsim.sim.learners import belief as belief_learner
from pwdsim.sim.learners import psrl_belief as psrl
from pwdsim.sim.model.pomdp import from_session
from pwdsim.sim.model.readings import READINGS
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.settings import Settings

CAMERA = (ROOT / "users" / "sessions" / "moderate-camera.yaml").read_text()
ROWS = """      high:   {high: 0.8, medium: 0.15, low: 0.05}
      medium: {high: 0.15, medium: 0.7, low: 0.15}
      low:    {high: 0.05, medium: 0.2, low: 0.75}
"""
#: The camera's rows as the profile writes them (levels high, medium, low).
CAMERA_ROWS = np.array([[0.8, 0.15, 0.05], [0.15, 0.7, 0.15], [0.05, 0.2, 0.75]])
DEGENERATE = """      high:   {high: 1}
      medium: {high: 1}
      low:    {high: 1}
"""
IDENTITY = """      high:   {high: 1}
      medium: {medium: 1}
      low:    {low: 1}
"""


def camera_with(tmp_path, rows: str):
    """moderate-camera with the camera's rows replaced."""
    assert ROWS in CAMERA
    path = tmp_path / "camera.yaml"
    path.write_text(CAMERA.replace(ROWS, rows))
    return pwdsim.load_profile(path)


def _job(agent, profile=None, **overrides):
    settings = Settings(agent=agent, **overrides)
    profile = profile or pwdsim.load_profile("moderate-camera")
    session = compile_session(profile, settings, observation=READINGS)
    return make_job(session, settings), session


def brute_force(start, kernel, rows, readings, history):
    """The belief over the level at the turn after ``history`` by summing over every path of
    levels: P(e_0..e_n, readings, outcomes) = start(e_0) rows[e_0, r_0] prod_t
    K[e_t, a_t, o_t, e_t+1] rows[e_t+1, r_t+1]; ``kernel`` (E, A, 4, E) the POMDP without
    readings, ``readings`` (n + 1,), ``history`` (n, 2) of (action, outcome)."""
    n_e = len(start)
    final = np.zeros(n_e)
    for path in itertools.product(range(n_e), repeat=len(history) + 1):
        w = start[path[0]] * rows[path[0], readings[0]]
        for t, (a, o) in enumerate(history):
            w *= kernel[path[t], a, o, path[t + 1]] * rows[path[t + 1], readings[t + 1]]
        final[path[-1]] += w
    return final / final.sum()


def _random_readings(rng, n, rows):
    """n readings drawn from ``rows`` at a level drawn uniformly."""
    return [int(rng.choice(3, p=rows[rng.integers(3)])) for _ in range(n)]


def _outcome(rng, kernel, a):
    """An outcome (0..3) that action ``a`` can have (no follow-up only when its rate < 1)."""
    possible = np.flatnonzero(kernel[:, a].sum(axis=(0, 2)) > 0)
    return int(rng.choice(possible))


# ---- belief -----------------------------------------------------------------------------


def test_belief_filter_with_readings_is_bayes_over_level_paths():
    """Along random histories of 5 turns, the compiled filter (and the ReadingRobot's) equals
    the brute-force posterior over the 3^6 paths of levels, from the POMDP WITHOUT readings
    and the profile's rows; each choice is the solver's policy at that belief."""
    job, session = _job("belief")
    base = from_session(session.sensed.base)
    pomdp, solution = observed_belief(*readings_solution(session))
    p = job.params
    assert p.n_readings == 3 and p.n_outcomes == 12
    rng = np.random.default_rng(5)
    robot = ReadingRobot.from_solution(*readings_solution(session))
    for _ in range(8):
        q, stats = job.q0.copy(), job.stats0.copy()
        flat = stats.reshape(-1)
        readings = _random_readings(rng, 6, CAMERA_ROWS)
        robot.reset()
        robot.read(readings[0])
        history = []
        s = readings[0]  # Q with the first reading
        for t in range(5):
            a = belief_learner.select(q, stats, s, p, rng)
            b = flat[p.belief:p.belief + p.n_levels].copy()
            want = brute_force(base.start, base.kernel, CAMERA_ROWS, readings[:t + 1], history)
            np.testing.assert_allclose(b, want, atol=1e-12)
            np.testing.assert_allclose(robot.belief, want, atol=1e-12)
            assert a == solution.action(t, b) == robot.act(t)
            o, r = _outcome(rng, base.kernel, a), readings[t + 1]
            s = (o + 1) * 3 + r
            belief_learner.update(q, stats, 0, a, 0.0, s, False, p)
            robot.observe(a, o * 3 + r)
            history.append((a, o))


def test_belief_with_readings_reports_each_first_readings_value():
    """q[r] is the value at the start's posterior after reading r, less nothing (cost 0):
    sum_r P(r) max q[r] is the solver's lower bound with the camera (14.620)."""
    job, session = _job("belief")
    sensing, solution = readings_solution(session)
    p_r, _ = sensing.start_readings()
    assert float(p_r @ job.q0[:3].max(axis=1)) == pytest.approx(solution.lower, abs=1e-9)
    assert solution.lower == pytest.approx(14.620, abs=5e-4)
    assert (job.q0[3:] == 0).all()


# ---- psrl-belief --------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["given", "learned"])
@pytest.mark.parametrize("seed", [0, 1])
def test_psrl_counts_with_readings_are_the_posterior_over_level_paths(mode, seed):
    """One session's counts with readings: each turn's factor gains P(r_t | e_t) (the given
    rows, or the learned Dirichlets' mean), and with learned rows the reading counts are
    P(e_t | session) at (e_t, r_t); all computed here by summing over the 3^5 paths."""
    job, session = _job("psrl-belief", psrl_readings=mode)
    p = job.params
    assert p.n_readings == 3 and bool(p.learn_readings) == (mode == "learned")
    rng = np.random.default_rng(seed)
    flat = job.stats0.reshape(-1).copy()
    flat[p.resp:p.acting] += rng.gamma(2.0, 3.0, size=p.acting - p.resp)
    if mode == "learned":
        flat[p.r_dir:p.r_dir + 9] += rng.gamma(2.0, 3.0, size=9)
        rows = flat[p.r_dir:p.r_dir + 9].reshape(3, 3)
        rows = rows / rows.sum(1, keepdims=True)
    else:
        rows = flat[p.r_every:p.r_every + 9].reshape(3, 3)
        np.testing.assert_array_equal(rows, CAMERA_ROWS)
    n = 5
    actions = rng.integers(p.n_actions, size=n)
    rates = np.array([r for r, _ in session.actions])
    history = np.column_stack([actions, [int(rng.integers(0 if rates[a] < 1 else 1, 4))
                                         for a in actions]])  # each outcome possible
    readings = rng.integers(3, size=n)
    flat[p.history:p.history + 2 * n] = history.ravel()
    flat[p.r_hist:p.r_hist + n] = readings
    e, d = p.n_levels, p.n_difficulties
    resp = flat[p.resp:p.dyn].reshape(e, d, 3)
    resp = resp / resp.sum(2, keepdims=True)
    dyn = flat[p.dyn:p.start].reshape(e, 4, d, e)
    dyn = dyn / dyn.sum(3, keepdims=True)
    start = flat[p.start:p.acting] / flat[p.start:p.acting].sum()
    rates = np.array([r for r, _ in session.actions])
    diff = flat[p.difficulty:p.difficulty + p.n_actions].astype(int)
    want_resp, want_start = np.zeros_like(resp), np.zeros(e)
    want_read, total = np.zeros((e, 3)), 0.0
    for path in itertools.product(range(e), repeat=n):
        w = start[path[0]]
        for t, (a, o) in enumerate(history):
            w *= (1 - rates[a]) if o == 0 else rates[a] * resp[path[t], diff[a], o - 1]
            w *= rows[path[t], readings[t]]
            if t + 1 < n:
                w *= dyn[path[t], o, diff[a], path[t + 1]]
        total += w
        want_start[path[0]] += w
        for t, (a, o) in enumerate(history):
            if o > 0:
                want_resp[path[t], diff[a], o - 1] += w
            want_read[path[t], readings[t]] += w
    before = flat.copy()
    psrl.learn_session(flat, p, p.history, n, p.resp, p.dyn, p.start, p.resp, p.dyn, p.start)
    added = flat - before
    np.testing.assert_allclose(added[p.resp:p.dyn].reshape(e, d, 3), want_resp / total,
                               atol=1e-12)
    np.testing.assert_allclose(added[p.start:p.acting], want_start / total, atol=1e-12)
    read = added[p.r_dir:p.r_dir + 9].reshape(3, 3)
    np.testing.assert_allclose(read, want_read / total if mode == "learned" else 0, atol=1e-12)


def test_psrl_acting_filter_with_readings_is_bayes_under_its_drawn_model():
    """Its acting belief along a session equals the brute-force posterior under the model it
    drew (its kernel and rows), and the planner keeps a value for each first reading."""
    job, session = _job("psrl-belief")
    p = job.params
    q, stats = job.q0.copy(), job.stats0.copy()
    flat = stats.reshape(-1)
    rng = np.random.default_rng(11)
    readings = _random_readings(rng, 5, CAMERA_ROWS)
    a = psrl.select(q, stats, readings[0], p, rng)  # draws and plans
    kernel = flat[p.kernel:p.kernel + 3 * p.n_actions * 4 * 3].reshape(3, p.n_actions, 4, 3)
    rows = flat[p.r_every:p.r_every + 9].reshape(3, 3)
    start = flat[p.s_start:p.s_start + 3].copy()
    assert np.isfinite(q[:3]).all() and (q[:3] != 0).any() and (q[3:] == 0).all()
    history = []
    for t in range(4):
        want = brute_force(start, kernel, rows, readings[:t + 1], history)
        np.testing.assert_allclose(flat[p.acting:p.acting + 3], want, atol=1e-12)
        o, r = _outcome(rng, kernel, a), readings[t + 1]
        psrl.update(q, stats, 0, a, 0.0, (o + 1) * 3 + r, False, p)
        history.append((a, o))
        a = psrl.select(q, stats, (o + 1) * 3 + r, p, rng)


@pytest.mark.parametrize("agent", ["belief", "psrl-belief"])
def test_an_identity_sensor_makes_the_belief_a_point_mass(tmp_path, agent):
    """A perfect camera: after every reading the belief is the level read, whatever came
    before (the belief robot's and psrl-belief's with the rows given)."""
    job, session = _job(agent, camera_with(tmp_path, IDENTITY))
    p = job.params
    q, stats = job.q0.copy(), job.stats0.copy()
    flat = stats.reshape(-1)
    at = p.belief if agent == "belief" else p.acting
    select = belief_learner.select if agent == "belief" else psrl.select
    update = belief_learner.update if agent == "belief" else psrl.update
    kernel = from_session(session.sensed.base).kernel  # what the person can do
    rng = np.random.default_rng(2)
    level = int(rng.integers(3))
    a = select(q, stats, level, p, rng)
    for _ in range(6):
        np.testing.assert_array_equal(flat[at:at + 3], np.eye(3)[level])
        o = _outcome(rng, kernel[level:level + 1], a)
        level = int(rng.choice(np.flatnonzero(kernel[level, a, o] > 0)))
        update(q, stats, 0, a, 0.0, (o + 1) * 3 + level, False, p)
        a = select(q, stats, (o + 1) * 3 + level, p, rng)


@pytest.mark.parametrize("agent", ["belief", "psrl-belief"])
def test_a_sensor_that_always_reads_the_same_learns_as_no_sensor(tmp_path, agent):
    """Every reading 'high' whatever the level: the reading tells nothing, the engine draws
    the same next state from the same uniform (the cumulative sums gain only zeros), the
    filter multiplies by 1, the planner's extra observations have probability 0: the same
    actions, so the same returns, replica for replica and epoch for epoch, exactly."""
    from pwdsim.sim.experiment import train

    settings = Settings(agent=agent, seeds=3, epochs=4)
    with_camera = train(camera_with(tmp_path, DEGENERATE), settings, workers=1,
                        keep_curves=True)
    without = train(pwdsim.load_profile("moderate-sessions"), settings, workers=1,
                    keep_curves=True)
    a = with_camera.levels[0].per_replica["average_return"]
    b = without.levels[0].per_replica["average_return"]
    np.testing.assert_array_equal(a, b)


def test_psrl_with_the_camera_beats_psrl_without_on_a_small_budget():
    """32 replicas x 6 epochs each, each replica's mean return over its last 2 epochs (300
    independent sessions given its memory), with the camera against the same person
    without it. The camera is worth 0.996 a session to a robot that knows the numbers
    (14.620 against 13.624); the test asks only that the difference be positive at a
    false-alarm rate of 1e-4: Welch's t of the two sets of 32 replica means (near normal),
    one-sided, against the 1e-4 quantile of Student's t with 31 degrees of freedom (min(32,
    32) - 1: the conservative bound of Welch's degrees of freedom, whatever the two spreads).
    Power: 8 replicas measured a difference of 1.05 at t = 3.3, so 32 give t near 6.6, above
    the quantile's 4.0."""
    from pwdsim.sim.experiment import train

    settings = Settings(agent="psrl-belief", seeds=32, epochs=6)
    runs = [train(pwdsim.load_profile(name), settings, workers=1, keep_curves=True)
            for name in ("moderate-camera", "moderate-sessions")]
    last = [r.levels[0].per_replica["average_return"][:, -2:].mean(axis=1) for r in runs]
    t, _ = scipy_stats.ttest_ind(last[0], last[1], equal_var=False)
    assert t > scipy_stats.t.ppf(1 - 1e-4, 31), (t, [x.mean() for x in last])


# ---- the faces ----------------------------------------------------------------------------


def test_session_plays_the_belief_robot_with_the_readings(run):
    """`pwdsim session --policy belief` on the camera: the solver's robot with the readings,
    its expected return the optimum with the camera; a session of a trained psrl-belief."""
    import json

    result = run("session", "moderate-camera", "--policy", "belief", "--json")
    assert result.exit_code == 0, result.stderr
    shown = json.loads(result.stdout)
    assert shown["expected_return"] == pytest.approx(14.620, abs=5e-4)
    assert "with the readings" in shown["policy"]
    result = run("session", "moderate-camera", "--agent", "psrl-belief", "--trained-for", "1")
    assert result.exit_code == 0, result.stderr


def test_a_last_outcome_policy_file_refuses_the_readings_saying_why(run, tmp_path):
    out = tmp_path / "camera.policy.json"
    result = run("export", "moderate-camera", "--agent", "q-learning", "--out", out)
    assert result.exit_code == 1
    assert "a policy file of q-learning has no readings" in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert not out.exists()


def test_the_exported_belief_policy_reads_the_camera_as_the_solvers_robot(run, tmp_path):
    """The file's filter lists the camera's rows; along random readings and outcomes its
    tracker (the robot runtime's code) chooses as the ReadingRobot of the solver, turn for
    turn, with the same belief."""
    from pwdsim.policy.format import TURN_OUTCOMES, load_policy

    out = tmp_path / "camera.policy.json"
    result = run("export", "moderate-camera", "--policy", "belief", "--out", out)
    assert result.exit_code == 0, result.stderr
    policy = load_policy(out)
    np.testing.assert_array_equal(policy.filter.sensors["camera"], CAMERA_ROWS)
    _, session = _job("belief")
    robot = ReadingRobot.from_solution(*readings_solution(session))
    base = from_session(session.sensed.base)
    rng = np.random.default_rng(4)
    levels = session.levels
    for _ in range(5):
        tracker = policy.tracker()
        robot.reset()
        r = int(rng.integers(3))
        robot.read(r)
        tracker.see({"camera": levels[r]})
        for t in range(session.turns):
            np.testing.assert_allclose(tracker.belief, robot.belief, atol=1e-12)
            a = robot.act(t)
            assert tracker.choice() == policy._belief_choice(t + 1, tracker.belief)
            assert max(range(policy.n_actions), key=lambda x: tracker.probabilities()[x]) == a
            o, r = _outcome(rng, base.kernel, a), int(rng.integers(3))
            robot.observe(a, o * 3 + r)
            tracker.advance(a, TURN_OUTCOMES[o])
            tracker.see({"camera": levels[r]})


def test_simulating_the_exported_policy_earns_the_optimum_with_the_camera(run, tmp_path):
    """`pwdsim simulate --policy FILE` gives the policy each turn's camera reading before it
    chooses: 2,000 sessions' mean return is the solver's 14.620 within 4.4 standard errors
    (the sessions are independent; the sample's own spread; a false alarm about 1e-5), and
    the log's camera column holds the readings. Blind, the same file earned 13.52 (8 standard
    errors below)."""
    import csv

    out, log = tmp_path / "camera.policy.json", tmp_path / "log.csv"
    assert run("export", "moderate-camera", "--policy", "belief", "--out", out).exit_code == 0
    result = run("simulate", "moderate-camera", "--sessions", "2000", "--policy", out,
                 "--out", log)
    assert result.exit_code == 0, result.stderr
    with log.open() as handle:
        rows = list(csv.DictReader(handle))
    values = {"easy": 1, "moderate": 2, "difficult": 3}
    totals: dict[str, float] = {}
    for row in rows:
        d = values[row["difficulty"]]
        reward = {"relevant": d, "irrelevant": 0.5, "none": -0.2 * d, "": 0.0}[row["response"]]
        totals[row["session"]] = totals.get(row["session"], 0.0) + reward
        assert row["camera"] in ("high", "medium", "low")
    returns = np.array(list(totals.values()))
    se = returns.std(ddof=1) / np.sqrt(returns.size)
    assert abs(returns.mean() - 14.620) <= 4.4 * se, (returns.mean(), se)


def test_compare_reports_both_belief_learners_against_the_optimum_with_the_camera(run):
    import json

    result = run("compare", "moderate-camera", "--agent", "belief,psrl-belief", "--seeds", "2",
                 "--epochs", "2", "--json")
    assert result.exit_code == 0, result.stderr
    row = json.loads(result.stdout)["rows"][0]
    assert row["hidden"] == pytest.approx(14.620, abs=5e-4)
    assert [x["agent"] for x in row["learners"]] == ["belief", "psrl-belief"]
