"""The learners that track hidden engagement: belief (knows the numbers) and psrl-belief."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import stats as scipy_stats

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim.model.pomdp import update
from pwdsim.sim.exact.belief import solve_pomdp
from pwdsim.sim.experiment import train
from pwdsim.sim.learners import belief as belief_learner
from pwdsim.sim.learners import psrl_belief as psrl
from pwdsim.sim.exact.oracle import hidden_solution
from pwdsim.sim.engine.replicas import KERNEL_METRICS, run_chunk
from pwdsim.sim.jobs import make_job
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.settings import Settings


def _session(name="moderate-sessions", **overrides):
    settings = Settings(**overrides)
    return compile_session(pwdsim.load_profile(name), settings,
                           observation=settings.observe), settings


def _job(agent, name="moderate-sessions", **overrides):
    session, settings = _session(name, agent=agent, **overrides)
    return make_job(session, settings), session


# ---- belief: the exact filter and the certified policy -------------------------------------


def test_belief_filter_is_bayes_rule_and_its_choice_the_solutions():
    """Along random histories (any outcome, even an impossible one, which leaves the belief
    alone in both), the compiled filter equals pwdsim.sim.model.pomdp.update to rounding, and each
    choice is BeliefSolution.action at that belief."""
    job, session = _job("belief")
    pomdp, solution = hidden_solution(session)
    rng = np.random.default_rng(7)
    q, stats = job.q0.copy(), job.stats0.copy()
    p = job.params
    flat = stats.reshape(-1)
    for _ in range(30):
        b = pomdp.start.copy()
        for t in range(session.turns):
            s = 0 if t == 0 else 1 + int(rng.integers(4))
            if t > 0:
                np.testing.assert_allclose(flat[p.belief:p.belief + p.n_levels], b, atol=1e-12)
            a = belief_learner.select(q, stats, s, p, rng)
            assert a == solution.action(t, flat[p.belief:p.belief + p.n_levels])
            o = int(rng.integers(4))
            b, _ = update(pomdp, b, a, o)
            belief_learner.update(q, stats, s, a, 0.0, o + 1, t == session.turns - 1, p)
        assert flat[belief_learner.TURN] == 0  # a session's end resets the turn


def test_belief_reports_its_first_question_and_value():
    job, session = _job("belief")
    pomdp, solution = hidden_solution(session)
    assert job.q0[0].max() == pytest.approx(solution.lower, abs=1e-9)
    assert int(np.argmax(job.q0[0])) == solution.action(0, pomdp.start)
    assert (job.q0[1:] == 0).all()


def test_belief_return_is_the_solvers_value():
    """Mean session return over 4 replicas x 5 epochs x 150 sessions against the solver's
    interval [lower, upper] (re-choosing the best vector at the actual belief earns at least
    ``lower``; no policy earns more than ``upper``). The 20 epoch means are independent
    averages of 150 independent sessions (it learns nothing), so (mean - value) / (sd /
    sqrt(20)) is Student t with 19 degrees of freedom: a false alarm at 1e-4."""
    session, settings = _session(agent="belief", seeds=4, epochs=5)
    _, solution = hidden_solution(session)
    run = train(pwdsim.load_profile("moderate-sessions"), settings, keep_curves=True)
    means = run.levels[0].per_replica["average_return"].ravel()
    se = means.std(ddof=1) / np.sqrt(means.size)
    t = scipy_stats.t.ppf(1 - 1e-4 / 2, means.size - 1)
    assert solution.lower - t * se <= means.mean() <= solution.upper + t * se


def test_session_learners_refuse_what_they_cannot_do():
    with pytest.raises(SettingsError, match="observe: outcome"):
        _job("belief", observe="engagement")
    with pytest.raises(SettingsError, match="observe: outcome"):
        _job("psrl-belief", observe="engagement")


# ---- psrl-belief: the posterior, the draws, the planner ------------------------------------


def _history(rng, job, n):
    """A random session prefix of ``n`` turns: (n, 2) of (action, outcome 0..3)."""
    return np.column_stack([rng.integers(job.params.n_actions, size=n), rng.integers(4, size=n)])


def _means(flat, p):
    e, d = p.n_levels, p.n_difficulties
    resp = flat[p.resp:p.dyn].reshape(e, d, 3)
    dyn = flat[p.dyn:p.start].reshape(e, 4, d, e)
    start = flat[p.start:p.acting]
    return (resp / resp.sum(2, keepdims=True), dyn / dyn.sum(3, keepdims=True),
            start / start.sum())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_session_counts_are_the_posterior_over_level_paths(seed):
    """The counts one session adds are the expectations, under the posterior mean, of the
    counts of each path of levels: computed here by summing over all 3^5 paths."""
    job, session = _job("psrl-belief")
    p = job.params
    rng = np.random.default_rng(seed)
    flat = job.stats0.reshape(-1).copy()
    flat[p.resp:p.acting] += rng.gamma(2.0, 3.0, size=p.acting - p.resp)  # a posterior
    n = 5
    history = _history(rng, job, n)
    flat[p.history:p.history + 2 * n] = history.ravel()
    resp, dyn, start = _means(flat, p)
    rates = np.array([r for r, _ in session.actions])
    diff = flat[p.difficulty:p.difficulty + p.n_actions].astype(int)
    e_n = p.n_levels
    want_resp = np.zeros_like(resp)
    want_dyn = np.zeros_like(dyn)
    want_start = np.zeros(e_n)
    total = 0.0
    for path in itertools.product(range(e_n), repeat=n):
        w = start[path[0]]
        for t, (a, o) in enumerate(history):
            w *= (1 - rates[a]) if o == 0 else rates[a] * resp[path[t], diff[a], o - 1]
            if t + 1 < n:
                w *= dyn[path[t], o, diff[a], path[t + 1]]
        total += w
        want_start[path[0]] += w
        for t, (a, o) in enumerate(history):
            if o > 0:
                want_resp[path[t], diff[a], o - 1] += w
            if t + 1 < n:
                want_dyn[path[t], o, diff[a], path[t + 1]] += w
    before = flat.copy()
    psrl.learn_session(flat, p, p.history, n, p.resp, p.dyn, p.start, p.resp, p.dyn, p.start)
    e, d = p.n_levels, p.n_difficulties
    added = flat - before
    np.testing.assert_allclose(added[p.resp:p.dyn].reshape(e, d, 3), want_resp / total,
                               atol=1e-12)
    np.testing.assert_allclose(added[p.dyn:p.start].reshape(e, 4, d, e), want_dyn / total,
                               atol=1e-12)
    np.testing.assert_allclose(added[p.start:p.acting], want_start / total, atol=1e-12)


def test_prior_is_centred_on_the_builtin_user_of_the_cognition():
    job, session = _job("psrl-belief", psrl_prior_strength=40.0)
    p = job.params
    flat = job.stats0.reshape(-1)
    user = pwdsim.load_profile("moderate")  # moderate-sessions' cognition
    resp = flat[p.resp:p.dyn].reshape(p.n_levels, p.n_difficulties, 3)
    for e, level in enumerate(session.levels):
        np.testing.assert_allclose(resp[e], 1.0 + 40.0 * np.array(user.table(level)))
    assert (flat[p.dyn:p.acting] == 1.0).all()  # dynamics and start: flat
    flat0 = _job("psrl-belief", psrl_prior_strength=0.0)[0].stats0.reshape(-1)
    assert (flat0[p.resp:p.acting] == 1.0).all()


def test_draws_are_models_and_the_planner_nearly_the_solvers():
    """A drawn model's kernel rows are distributions; on the true model the compiled planner's
    value at the start belief (the value of a policy it can play) lies in the exact solver's
    interval, or below it by at most 0.01% (its coarser grid), never above."""
    job, session = _job("psrl-belief")
    p = job.params
    flat = job.stats0.reshape(-1).copy()
    psrl.draw_model(flat, p, np.random.default_rng(3))
    kernel = flat[p.kernel:p.expected].reshape(p.n_levels, p.n_actions, 4, p.n_levels)
    np.testing.assert_allclose(kernel.sum(axis=(2, 3)), 1.0, atol=1e-12)
    pomdp, solution = hidden_solution(session)
    flat[p.kernel:p.expected] = pomdp.kernel.ravel()
    flat[p.expected:p.grid] = pomdp.reward.ravel()
    e = p.n_levels
    flat[p.grid + (p.n_points - 1) * e:p.grid + p.n_points * e] = pomdp.start
    flat[p.s_start:p.s_start + e] = pomdp.start  # as draw_model leaves them
    q = np.zeros_like(job.q0)
    psrl.plan(flat, p, q)
    assert q[0].max() <= solution.upper + 1e-9
    assert q[0].max() >= solution.lower * (1 - 1e-4)
    # and the robot made of it plays what the compiled select plays
    _, planned = psrl.sampled_pomdp(p, flat, session)
    assert planned.lower == pytest.approx(q[0].max(), abs=1e-9)


def test_draws_follow_the_doubling_schedule():
    """Without the count criterion, draws at a session's start once the turns seen have
    doubled: 20-turn sessions, 40 of them, draw at 0, 20, 40, 80, 160, 320 and 640 turns: 7
    draws."""
    job, _ = _job("psrl-belief", epochs=1, episodes_per_epoch=40, psrl_count_resample=0)
    chunk = run_chunk(job, 0, 1)
    assert chunk.final_action.shape == (1,)
    from pwdsim.sim.engine.replicas import run_replica
    from pwdsim.sim.engine.seeding import replica_generator

    run = run_replica(job, replica_generator(0, 0))
    flat = run.stats.reshape(-1)
    assert flat[psrl.DRAWS] == 7
    assert flat[psrl.SEEN] == 800 and flat[psrl.STORED] == 40


def _due_memory(**overrides):
    job, _ = _job("psrl-belief", **overrides)
    p = job.params
    flat = job.stats0.copy().reshape(-1)
    flat[psrl.DRAWS], flat[psrl.DRAWN_AT], flat[psrl.SEEN] = 3, 100, 150  # turns not doubled
    flat[p.asked:p.asked + 3] = [60, 30, 60]
    flat[p.asked_at:p.asked_at + 3] = [40, 15, 45]
    return flat, p


def test_a_draw_is_due_when_the_turns_or_a_difficultys_turns_have_doubled():
    """TSDE's two criteria (docs/hidden.md), each at its boundary: the turns seen at least
    ``psrl_resample`` times those at the last draw; some difficulty's turns more than
    ``psrl_count_resample`` times theirs (strictly, as in TSDE, so that a difficulty never
    asked does not make every session a draw); and the first session always."""
    flat, p = _due_memory()
    assert not psrl.due(flat, p)  # 150 < 200; 60 < 80, 30 = 2 x 15 (not more), 60 < 90
    flat[p.asked + 1] = 31
    assert psrl.due(flat, p)
    flat[p.asked + 1] = 30
    flat[psrl.SEEN] = 200
    assert psrl.due(flat, p)
    flat[psrl.SEEN] = 199
    flat[p.asked_at + 2], flat[p.asked + 2] = 0, 1  # first asked since the draw
    assert psrl.due(flat, p)
    flat[p.asked + 2] = 0
    assert not psrl.due(flat, p)
    flat[psrl.DRAWS] = 0
    assert psrl.due(flat, p)
    off, p_off = _due_memory(psrl_count_resample=0)
    off[p_off.asked + 1] = 1000
    assert not psrl.due(off, p_off)
    three, p3 = _due_memory(psrl_count_resample=3)  # its own factor, not psrl_resample's
    three[p3.asked + 1] = 45
    assert not psrl.due(three, p3)
    three[p3.asked + 1] = 46
    assert psrl.due(three, p3)


def test_draws_add_the_count_criterion_and_count_each_difficulty():
    """With the count criterion, the same 40 sessions draw at least the 7 of the turns'
    doubling and at most 3 more per doubling of each difficulty's turns (from 1 to at most
    800: 10 each, and a first ask), each difficulty's turns are those of the sessions kept
    that asked it, and those recorded at the last draw add up to the turns seen then."""
    job, _ = _job("psrl-belief", epochs=1, episodes_per_epoch=40)
    from pwdsim.sim.engine.replicas import run_replica
    from pwdsim.sim.engine.seeding import replica_generator

    p = job.params
    flat = run_replica(job, replica_generator(0, 0)).stats.reshape(-1)
    asked, at = flat[p.asked:p.asked + 3], flat[p.asked_at:p.asked_at + 3]
    assert asked.sum() == flat[psrl.SEEN] == 800
    played = flat[p.sessions:p.sessions + 40 * 2 * p.n_turns].reshape(40, p.n_turns, 2)[..., 0]
    difficulty = flat[p.difficulty:p.difficulty + p.n_actions][played.astype(int)]
    np.testing.assert_array_equal(asked, np.bincount(difficulty.astype(int).ravel(),
                                                     minlength=3))
    assert (at <= asked).all() and at.sum() == flat[psrl.DRAWN_AT]
    assert 7 < flat[psrl.DRAWS] <= 7 + 3 * 11


@pytest.mark.parametrize("agent", ["belief", "psrl-belief"])
def test_replicas_are_seeded_and_prefix_stable(agent):
    job, session = _job(agent, epochs=3, episodes_per_epoch=20, seeds=3)
    three, again, two = run_chunk(job, 0, 3), run_chunk(job, 0, 3), run_chunk(job, 0, 2)
    for m in KERNEL_METRICS:
        assert np.array_equal(three.curves[m], again.curves[m])
        assert np.array_equal(three.curves[m][:2], two.curves[m])
    other = run_chunk(make_job(session, Settings(agent=agent, epochs=3, episodes_per_epoch=20,
                                                 seed=1)), 0, 3)
    assert not np.array_equal(other.curves["average_return"], three.curves["average_return"])


def test_psrl_learns_the_person():
    """After 20 epochs of one replica, its last 5 epochs (750 sessions) earn more than 12.0:
    the flat-prior learner, which cannot tell the levels apart, earns about 10, and the
    belief-space optimum is 13.624. A session's return has a standard deviation near 6 (the
    belief robot's 1,000 sessions in docs/hidden.md: 13.948 +- 0.381), so 750 sessions' mean
    has one near 0.22, and 12.0 is 5 of them below the learner's measured 13.1 to 13.3 from
    epoch 10 on. The posterior mean model is not the profile's (hidden levels are identified
    only as far as the data tell them apart: docs/hidden.md), so its numbers are not checked,
    only that it predicts the most asked question's outcome as the person gives it:
    P(relevant | moderate question) at the start belief within 0.05."""
    job, session = _job("psrl-belief", epochs=20, seeds=1)
    from pwdsim.sim.engine.replicas import run_replica
    from pwdsim.sim.engine.seeding import replica_generator

    run = run_replica(job, replica_generator(0, 0))
    assert run.curves["average_return"][-5:].mean() > 12.0
    p = job.params
    resp, _, start = _means(run.stats.reshape(-1), p)
    truth = np.array([pwdsim.load_profile("moderate-sessions").table(lvl)
                      for lvl in session.levels])
    true_start = hidden_solution(session)[0].start
    assert start @ resp[:, 1, 0] == pytest.approx(true_start @ truth[:, 1, 0], abs=0.05)


def test_session_command_shows_a_trained_learners_belief(run):
    result = run("session", "moderate-sessions", "--agent", "psrl-belief", "--trained-for", "2",
                 "--json")
    assert result.exit_code == 0, result.output
    import json

    document = json.loads(result.stdout)
    first = document["turns"][0]["belief"]
    assert len(first) == 3 and sum(first) == pytest.approx(1.0)
    assert "estimated from 1,000 sessions" in document["policy"]


def test_planner_grid_of_every_resolution():
    for resolution in (1, 3, 8):
        job, _ = _job("psrl-belief", psrl_grid=resolution)
        p = job.params
        grid = job.stats0.reshape(-1)[p.grid:p.grid + p.n_points * p.n_levels]
        grid = grid.reshape(p.n_points, p.n_levels)
        np.testing.assert_allclose(grid.sum(axis=1), 1.0)
        assert len(np.unique(grid[:-1], axis=0)) == p.n_points - 1
        assert np.allclose(grid[:-1] * resolution, np.round(grid[:-1] * resolution))


def test_solver_value_is_what_belief_solves():
    session, _ = _session()
    pomdp, solution = hidden_solution(session)
    assert solution.lower == pytest.approx(solve_pomdp(pomdp).lower, abs=1e-12)


def test_compare_defaults_to_the_learners_that_run_on_the_profiles():
    from pwdsim.sim.compare import default_agents

    sessions = default_agents([pwdsim.load_profile("moderate-sessions")])
    one_step = default_agents([pwdsim.load_profile("moderate")])
    both = default_agents([pwdsim.load_profile("moderate"), pwdsim.load_profile("mci-sessions")])
    assert {"belief", "psrl-belief", "q-learning"} <= set(sessions)
    assert not {"thompson", "thompson-structured", "thompson-ordered"} & set(sessions)
    assert not {"belief", "psrl-belief"} & set(one_step) and "thompson" in one_step
    assert set(both) == set(sessions) & set(one_step)


def test_compare_reports_the_gap_to_the_hidden_optimum():
    from pwdsim.report.compare import compare_json
    from pwdsim.sim.compare import compare

    profile = pwdsim.load_profile("moderate-sessions")
    comparison = compare([profile], Settings(seeds=2, epochs=2), agents=("belief",))
    row = compare_json(comparison)["rows"][0]
    _, solution = hidden_solution(_session()[0])
    assert row["hidden"] == pytest.approx(solution.lower)
    entry = row["learners"][0]
    assert entry["hidden_gap"] == pytest.approx(row["hidden"] - entry["last_return"])
    low, high = entry["hidden_gap_ci"]
    assert low <= entry["hidden_gap"] <= high
