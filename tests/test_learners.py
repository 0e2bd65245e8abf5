"""The learners beyond the paper: each update against a hand computation, the posteriors
against their closed form, SARSA's generality, and the structured sampler's assumption."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from numba import njit
from scipy import stats as scipy_stats

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.profiles.model import Profile
from pwdsim.sim.learners import (
    LEARNER_NAMES,
    names_for,
    epsilon_decay,
    expected_sarsa,
    load,
    posterior,
    sarsa,
    thompson,
    thompson_structured,
    ucb1,
)
from pwdsim.sim.model.mdp import QUESTION, DialogueModel, compile_model, episode_horizon
from pwdsim.sim.engine.replicas import KERNEL_METRICS, run_chunk, run_replica
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.settings import Settings
from pwdsim.sim.exact.solve import solution_of

#: Two-sided false-alarm rate of each statistical test below; tolerances are Z standard errors.
FALSE_ALARM = 1e-4
Z = scipy_stats.norm.ppf(1 - FALSE_ALARM / 2)  # 3.89


def _model(user="moderate", level="high", **overrides):
    settings = Settings(**overrides)
    return compile_model(pwdsim.load_profile(user), level, settings), settings


# ---- updates by hand --------------------------------------------------------------------------


def test_sarsa_update_waits_for_the_next_action_then_completes():
    """Two steps, A = 2: (s0, a1, r 1) -> s1, then (s1, a0, r 2) -> terminal. With alpha 0.5,
    gamma 0.9 and Q[0, 1] = 0.4, Q[1, 0] = 1.0: the first update only records the transition;
    the second first completes it, Q[0, 1] += 0.5 (1 + 0.9 * 1.0 - 0.4) = 0.75 -> 1.15, using
    Q[1, 0] before its own change, then Q[1, 0] += 0.5 (2 - 1) -> 1.5."""
    p = sarsa.Params(epsilon=0.1, alpha=0.5, gamma=0.9)
    q = np.zeros((3, 2))
    q[0, 1], q[1, 0] = 0.4, 1.0
    memory = np.zeros((3, 2, sarsa.N_STATS))
    assert sarsa.update(q, memory, 0, 1, 1.0, 1, False, p) == 0.0
    assert q[0, 1] == 0.4 and memory[1, 0].tolist() == [1 + 0 * 2 + 1, 1.0]
    change = sarsa.update(q, memory, 1, 0, 2.0, 2, True, p)
    assert q[0, 1] == pytest.approx(1.15) and q[1, 0] == pytest.approx(1.5)
    assert change == pytest.approx(0.75 + 0.5)
    assert memory[1, 0, 0] == 0.0  # nothing waits any more


def test_expected_sarsa_update_uses_the_policy_expectation():
    """Q[s'] = (1, 3, 3, 0), epsilon 0.2: pi puts 0.2 / 4 on each action and 0.8 / 2 on each
    tied greedy one, so E[Q(s', .)] = 0.05 * 7 + 0.8 * 3 = 2.75; with r = 1, gamma 0.5, alpha
    0.1 and Q[0, 2] = 1: Q[0, 2] += 0.1 (1 + 1.375 - 1) = 0.1375."""
    p = expected_sarsa.Params(epsilon=0.2, alpha=0.1, gamma=0.5)
    q = np.zeros((3, 4))
    q[1] = [1.0, 3.0, 3.0, 0.0]
    q[0, 2] = 1.0
    assert expected_sarsa.expected_value(q, 1, 0.2) == pytest.approx(2.75)
    assert expected_sarsa.update(q, np.zeros((3, 4, 0)), 0, 2, 1.0, 1, False, p) == pytest.approx(0.1375)
    assert q[0, 2] == pytest.approx(1.1375)


@pytest.mark.parametrize("module", [epsilon_decay, ucb1])
def test_sample_average_update(module):
    """Rewards 1, 2 and 6 of one action on terminal steps: Q is their mean, 3, and the count 3."""
    p = module.Params(*(1.0,) * len(module.Params._fields))
    q, memory = np.zeros((2, 3)), np.zeros((2, 3, 1))
    for r in (1.0, 2.0, 6.0):
        module.update(q, memory, 0, 1, r, 1, True, p)
    assert q[0, 1] == pytest.approx(3.0) and memory[0, 1, 0] == 3.0 and q[0, 0] == 0.0


def test_epsilon_decay_explores_with_probability_min_1_c_over_t():
    """After 99 decisions in s, the 100th explores with probability c / 100 = 0.3 (c = 30):
    over n decisions the share of exploring ones is binomial, within Z sd of 0.3. Greedy is
    action 2; an exploring decision is uniform over 4, so the share of non-greedy actions is
    0.3 * 3 / 4."""
    p = epsilon_decay.Params(scale=30.0, gamma=1.0)
    q = np.array([[0.0, 0.0, 1.0, 0.0]])
    memory = np.zeros((1, 4, 1))
    memory[0, 2, 0] = 99.0
    rng = np.random.default_rng(5)
    n = 40_000
    other = sum(epsilon_decay.select(q, memory, 0, p, rng) != 2 for _ in range(n))
    share = 0.3 * 3 / 4
    assert abs(other / n - share) < Z * math.sqrt(share * (1 - share) / n)


def test_ucb1_tries_each_action_then_maximises_the_bound():
    """Untried actions first, in index order. Then with counts (1, 4), means (0.5, 0.6),
    width 2 and c 2, t = 5: the bounds are 0.5 + 2 sqrt(2 ln 5 / 1) = 4.088 and 0.6 +
    2 sqrt(2 ln 5 / 4) = 2.394: action 0."""
    p = ucb1.Params(c=2.0, width=2.0, gamma=1.0)
    q, memory = np.zeros((1, 2)), np.zeros((1, 2, 1))
    assert ucb1.select(q, memory, 0, p, None) == 0
    memory[0, 0, 0] = 1
    assert ucb1.select(q, memory, 0, p, None) == 1
    memory[0, :, 0] = (1, 4)
    q[0] = (0.5, 0.6)
    assert ucb1.select(q, memory, 0, p, None) == 0
    memory[0, :, 0] = (40, 4)  # 0.5 + 2 sqrt(2 ln 44 / 40) = 1.37 < 0.6 + 1.95
    assert ucb1.select(q, memory, 0, p, None) == 1
    # counts (2, 8), t = 10, means (0.5, 1.3): 0.5 + 2 sqrt(2 ln 10 / 2) = 3.535 > 1.3 + 2 sqrt(2
    # ln 10 / 8) = 2.817: action 0; without the width the bonuses 1.517 and 0.759 give 2.017 <
    # 2.059, action 1
    memory[0, :, 0] = (2, 8)
    q[0] = (0.5, 1.3)
    assert ucb1.select(q, memory, 0, p, None) == 0


def test_ucb1_width_is_the_reward_range():
    model, settings = _model()
    assert ucb1.params(settings, model).width == pytest.approx(3.0 - (-0.6))
    with pytest.raises(SettingsError, match="ucb1"):
        ucb1.params(settings)


# ---- Thompson sampling: posteriors and draws against their closed forms -------------------------


@pytest.mark.parametrize("shape", [0.3, 1.0, 2.5, 40.0, 3000.0])
def test_gamma_variates_follow_the_gamma_distribution(shape):
    """Kolmogorov-Smirnov test of 20,000 variates against Gamma(shape, 1), at FALSE_ALARM;
    and the prepared variant gives the same numbers from the same stream."""
    @njit
    def draw(rng, shape, n, out):
        for i in range(n):
            out[i] = posterior.gamma_variate(rng, shape)

    @njit
    def draw_prepared(rng, shape, n, out):
        d, c = posterior.gamma_constants(shape)
        for i in range(n):
            out[i] = posterior.gamma_prepared(rng, shape, d, c)

    n = 20_000
    x, y = np.empty(n), np.empty(n)
    draw(np.random.default_rng(11), shape, n, x)
    draw_prepared(np.random.default_rng(11), shape, n, y)
    assert scipy_stats.kstest(x, scipy_stats.gamma(shape).cdf).pvalue > FALSE_ALARM
    np.testing.assert_array_equal(x, y)


def test_thompson_posterior_is_the_dirichlet_of_prior_plus_counts():
    """After outcomes NF x3, RR x5, IR x1, NR x0 of action 11 ([1.0, D]) with prior 1 the
    posterior is Dirichlet(4, 6, 2, 1) over (NF, RR, IR, NR), and Q is its mean value:
    (4 * 0 + 6 * 3 + 2 * 0.5 + 1 * -0.6) / 13. Other actions keep the prior mean
    (0 + 3 + 0.5 - 0.6) / 4 = 0.725 (for [1.0, D])."""
    model, settings = _model(agent="thompson")
    job = make_job(model, settings)
    q, memory = job.q0.copy(), job.stats0.copy()
    assert q[QUESTION, 11] == pytest.approx(0.725)
    for s2, k in ((1, 3), (2, 5), (3, 1)):
        for _ in range(k):
            thompson.update(q, memory, QUESTION, 11, 0.0, s2, True, job.params)
    assert memory[QUESTION, 11, :5].tolist() == [0, 4, 6, 2, 1]
    assert q[QUESTION, 11] == pytest.approx((18 + 1 - 0.6) / 13)
    assert q[QUESTION, 10] == pytest.approx((0 + 2 + 0.5 - 0.4) / 4)


def _thompson_with(alpha, **overrides):
    """Plain thompson's job and memory with the Dirichlet parameters of actions 10 and 11 set
    to ``alpha[a]`` over (NF, RR, IR, NR), and every other action near-certainly NF (value
    about 0, so never chosen against these two)."""
    model, settings = _model(agent="thompson", **overrides)
    job = make_job(model, settings)
    q, memory = job.q0.copy(), job.stats0.copy()
    for a, counts in alpha.items():
        memory[QUESTION, a, 1:5] = counts
    memory[QUESTION, :10, 1:5] = [1e6, 1, 1, 1]
    thompson.refresh_constants(memory)
    return model, job, q, memory


def _share_of_11(job, q, memory, n, seed):
    rng = np.random.default_rng(seed)
    chosen = np.array([thompson.select(q, memory, QUESTION, job.params, rng) for _ in range(n)])
    assert set(np.unique(chosen)) <= {10, 11}
    return (chosen == 11).mean()


def test_thompson_draws_are_dirichlet_draws():
    """Below ``thompson_exact_below`` pseudo-counts (here 46 and 38, under 50) the draws are
    exact: the share of decisions choosing [1.0, D] equals P(value of a Dirichlet draw for it
    > the other's), estimated from scipy's Dirichlet sampler; the two shares are binomial, and
    must agree within Z combined sd."""
    alpha = {10: [1, 25, 8, 12], 11: [1, 14, 8, 15]}  # over NF, RR, IR, NR
    model, job, q, memory = _thompson_with(alpha)
    n = 20_000
    p_thompson = _share_of_11(job, q, memory, n, seed=3)
    scipy_rng = np.random.default_rng(4)
    rewards = model.reward[QUESTION]
    values = {a: scipy_stats.dirichlet(alpha[a]).rvs(n, random_state=scipy_rng) @ rewards[a, 1:5]
              for a in alpha}
    p_closed = (values[11] > values[10]).mean()
    assert 0.2 < p_closed < 0.8  # both actions matter
    sd = math.sqrt(2 * p_closed * (1 - p_closed) / n)
    assert abs(p_thompson - p_closed) < Z * sd


def test_thompson_normal_draws_have_the_dirichlet_value_moments():
    """From ``thompson_exact_below`` pseudo-counts on, an action's value is drawn from the
    normal with the Dirichlet value's mean and variance: for alpha over (NF, RR, IR, NR) with
    m = alpha / alpha_0 and rewards R, mean = m.R and var = (m.R^2 - mean^2) / (alpha_0 + 1)
    (the variance of a linear function of a Dirichlet vector). Checked exactly on the memory,
    then the share of decisions for [1.0, D] against numpy normal draws with those moments
    (binomial, Z combined sd)."""
    alpha = {10: [1, 47, 8, 12], 11: [1, 30, 12, 18]}  # 68 and 61 pseudo-counts
    model, job, q, memory = _thompson_with(alpha)
    rewards = model.reward[QUESTION]
    base = 5 * model.n_states
    moments = {}
    for a, counts in alpha.items():
        m = np.array(counts) / sum(counts)
        mean = m @ rewards[a, 1:5]
        sd = math.sqrt((m @ rewards[a, 1:5] ** 2 - mean**2) / (sum(counts) + 1))
        assert memory[QUESTION, a, base + thompson.MEAN] == pytest.approx(mean, rel=1e-12)
        assert memory[QUESTION, a, base + thompson.SD] == pytest.approx(sd, rel=1e-9)
        moments[a] = mean, sd
    n = 20_000
    p_thompson = _share_of_11(job, q, memory, n, seed=5)
    z = np.random.default_rng(6).standard_normal((2, n))
    draws = {a: moments[a][0] + moments[a][1] * z[i] for i, a in enumerate(alpha)}
    p_normal = (draws[11] > draws[10]).mean()
    assert 0.2 < p_normal < 0.8
    sd = math.sqrt(2 * p_normal * (1 - p_normal) / n)
    assert abs(p_thompson - p_normal) < Z * sd


def test_thompson_skips_only_actions_that_cannot_win():
    """An action drawn exactly is drawn only when its ceiling (its best outcome's reward)
    reaches the best value drawn so far. With [1.0, D] near-certain at about 1.45 (normal
    regime) and [1.0, E] wide (exact, ceiling 1), no decision may choose [1.0, E], and the
    choices use one normal per decision and no gamma variate: the generator's state after n
    decisions equals that after n standard normals."""
    model, settings = _model(agent="thompson")
    job = make_job(model, settings)
    q, memory = job.q0.copy(), job.stats0.copy()
    memory[QUESTION, :, 1:5] = [1e6, 1, 1, 1]
    memory[QUESTION, 9, 1:5] = [1, 2, 1, 1]  # [1.0, E]: 5 pseudo-counts, exact
    memory[QUESTION, 11, 1:5] = [1, 5000, 2300, 2700]  # [1.0, D]: about 1.45
    thompson.refresh_constants(memory)
    rng, twin = np.random.default_rng(9), np.random.default_rng(9)
    n = 2000
    chosen = [thompson.select(q, memory, QUESTION, job.params, rng) for _ in range(n)]
    assert set(chosen) == {11}
    twin.standard_normal(11 * n)  # actions 0-8 and 10-11 are all in the normal regime
    assert rng.random() == twin.random()


def test_thompson_bootstraps_on_the_next_state_on_two_steps():
    """On two steps an action's outcomes include a non-terminal state, whose value moves with
    Q: then Q[s, a] is the posterior mean of R + gamma V(s') with V(s') = max Q[s'] read when
    it updates, by hand: from the start, action 0 seen to reach the middle twice and to end
    in T1 once, with prior 1 on each state some action leads to from the start (M, T1, T2):
    (3 (0.2 + 0.9 V(M)) + 2 * 1.0 + 1 * 0) / 6."""
    model = _two_step_model()
    settings = Settings(agent="thompson", gamma=0.9)
    job = make_job(model, settings)
    q, memory = job.q0.copy(), job.stats0.copy()
    q[1] = [0.5, 0.8]  # V(M) = 0.8
    for s2 in (1, 2, 1):
        thompson.update(q, memory, 0, 0, 0.0, s2, False, job.params)
    assert q[0, 0] == pytest.approx((3 * (0.2 + 0.9 * 0.8) + 2 * 1.0) / 6)
    run = run_replica(make_job(model, settings.model_copy(update={"epochs": 3})),
                      replica_generator(0, 0))
    assert np.isfinite(run.q).all()


def test_thompson_bootstrapped_moments_follow_the_next_state_value():
    """When an outcome is not terminal its worth R + gamma V(s') moves with Q, so the value's
    moments are computed at the draw: for alpha (30, 20, 10) over (M, T1, T2) after action 0
    from the start, w = (0.2 + 0.9 V(M), 1.0, 0), m = alpha / 60: mean = m.w, sd =
    sqrt(m.(w - mean)^2 / 61), ceiling = max w; and again after V(M) changes."""
    model = _two_step_model()
    job = make_job(model, Settings(agent="thompson", gamma=0.9))
    q, memory = job.q0.copy(), job.stats0.copy()
    memory[0, 0, 1:4] = [30, 20, 10]
    thompson.refresh_constants(memory)
    m = np.array([30, 20, 10]) / 60
    for v_middle in (0.8, 2.5):
        q[1] = [v_middle, v_middle - 1]
        w = np.array([0.2 + 0.9 * v_middle, 1.0, 0.0])
        mean = m @ w
        got = thompson.live_moments(q, memory, 0, 0, 0.9)
        assert got == pytest.approx((mean, math.sqrt(m @ (w - mean) ** 2 / 61), w.max()),
                                    rel=1e-12)


@hsettings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 11), st.integers(1, 4)), min_size=1, max_size=120),
       st.floats(0.2, 3.0))
def test_thompson_running_moments_stay_those_of_the_posterior(steps, prior):
    """After any outcomes, each action's kept pseudo-count, mean, sd and ceiling (kept as sums
    while counts arrive) equal those recomputed from its Dirichlet parameters, and Q is the
    mean: the sums cannot drift from the posterior they summarise."""
    model, settings = _model(agent="thompson", thompson_prior=prior)
    job = make_job(model, settings)
    q, memory = job.q0.copy(), job.stats0.copy()
    for a, s2 in steps:
        thompson.update(q, memory, QUESTION, a, 0.0, s2, True, job.params)
    kept = memory[QUESTION].copy()
    fresh = memory.copy()
    thompson.refresh_constants(fresh)
    base = 5 * model.n_states
    for k in (thompson.TOTAL, thompson.MEAN, thompson.SD, thompson.CEILING):
        np.testing.assert_allclose(kept[:, base + k], fresh[QUESTION, :, base + k], rtol=1e-12)
    np.testing.assert_allclose(q[QUESTION], kept[:, base + thompson.MEAN], rtol=1e-12)


def test_thompson_bootstrapped_draws_use_the_moments_of_the_moment():
    """On two steps with the normal regime everywhere (``thompson_exact_below`` 0), the share
    of start decisions for action 0 (whose worth moves with V(M)) equals that of numpy normal
    draws with ``live_moments``' mean and sd against action 1's (binomial, Z combined sd),
    for a V(M) that makes the two close."""
    model = _two_step_model()
    job = make_job(model, Settings(agent="thompson", gamma=0.9, thompson_exact_below=0))
    q, memory = job.q0.copy(), job.stats0.copy()
    memory[0, 0, 1:4] = [12, 6, 2]
    memory[0, 1, 1:4] = [1, 1, 14]
    thompson.refresh_constants(memory)
    q[1] = [0.1, 0.0]  # V(M) = 0.1: action 0 worth about 0.47, action 1 about 0.44
    n = 20_000
    rng = np.random.default_rng(12)
    share = np.mean([thompson.select(q, memory, 0, job.params, rng) == 0 for _ in range(n)])
    (m0, sd0, _), (m1, sd1, _) = (thompson.live_moments(q, memory, 0, a, 0.9) for a in (0, 1))
    z = np.random.default_rng(13).standard_normal((2, n))
    reference = np.mean(m0 + sd0 * z[0] > m1 + sd1 * z[1])
    assert 0.2 < reference < 0.8
    assert abs(share - reference) < Z * math.sqrt(2 * reference * (1 - reference) / n)


def test_structured_posterior_pools_every_rate_of_a_difficulty():
    """Responses RR, RR, NR to difficult questions asked at rates 1.0 and 0.4, and one step
    without a follow-up: the difficult questions' posterior (row 2 of the memory) is
    Dirichlet(3, 1, 2) over (RR, IR, NR) (prior 1) and every difficult action's Q is rate * (3
    * 3 + 0.5 - 2 * 0.6) / 6; NF teaches nothing; easy and moderate actions keep the prior."""
    model, settings = _model(agent="thompson-structured")
    job = make_job(model, settings)
    q, memory = job.q0.copy(), job.stats0.copy()
    p = job.params
    for a, s2 in ((11, 2), (5, 2), (11, 4), (8, 1)):
        thompson_structured.update(q, memory, QUESTION, a, 0.0, s2, True, p)
    assert memory[QUESTION, :3, :3].tolist() == [[1, 1, 1], [1, 1, 1], [3, 1, 2]]
    for rate_index, rate in enumerate(settings.rates):
        difficult = rate_index * 3 + 2
        assert q[QUESTION, difficult] == pytest.approx(rate * (9 + 0.5 - 1.2) / 6)
        assert q[QUESTION, difficult - 1] == job.q0[QUESTION, difficult - 1]
        assert q[QUESTION, rate_index * 3] == pytest.approx(rate * (1 + 0.5 - 0.2) / 3)


# ---- on one step, SARSA and Expected SARSA are Q-learning -----------------------------------


@pytest.mark.parametrize("agent", ["sarsa", "expected-sarsa"])
def test_on_one_step_sarsa_variants_are_q_learning_bit_for_bit(agent):
    model, settings = _model("mci", "low", agent=agent, epochs=5, episodes_per_epoch=60)
    mine = run_replica(make_job(model, settings), replica_generator(2, 9))
    paper = run_replica(make_job(model, settings.model_copy(update={"agent": "q-learning"})),
                        replica_generator(2, 9))
    for m in KERNEL_METRICS:
        assert mine.curves[m].tolist() == paper.curves[m].tolist(), m
    assert mine.q.tolist() == paper.q.tolist()


# ---- on two steps they are not: each against a plain-Python reference ----------------------


def _two_step_model() -> DialogueModel:
    """States 0 (start), 1 (middle), 2-4 terminal; two actions. From 0: action 0 reaches the
    middle with 0.7 (reward 0.2) else ends in 2 (reward 1); action 1 ends in 3 (reward 0.5).
    From 1: action 0 ends in 4 with reward 2 w.p. 0.5, else in 2 with reward -1; action 1 ends
    in 3 with reward 0.4."""
    n_s, n_a = 5, 2
    p, r = np.zeros((n_s, n_a, n_s)), np.zeros((n_s, n_a, n_s))
    p[0, 0, 1], p[0, 0, 2], p[0, 1, 3] = 0.7, 0.3, 1.0
    r[0, 0, 1], r[0, 0, 2], r[0, 1, 3] = 0.2, 1.0, 0.5
    p[1, 0, 4], p[1, 0, 2], p[1, 1, 3] = 0.5, 0.5, 1.0
    r[1, 0, 4], r[1, 0, 2], r[1, 1, 3] = 2.0, -1.0, 0.4
    terminal = np.array([False, False, True, True, True])
    for s in (2, 3, 4):
        p[s, :, s] = 1.0
    start = np.eye(n_s)[0]
    return DialogueModel(("S", "M", "T1", "T2", "T3"), ((1.0, "easy"), (1.0, "difficult")), p, r,
                         terminal, start, 0, episode_horizon(p, terminal, start), "high", "two-step")


def _reference(agent, model, settings, rng, episodes):
    """Textbook SARSA / Expected SARSA / Q-learning, with the engine's draws."""
    cum = make_job(model, settings).tables.cum[0]
    q = [[0.0, 0.0] for _ in range(model.n_states)]
    eps, alpha, gamma = settings.epsilon, settings.alpha, settings.gamma

    def choose(s):
        if rng.random() < eps:
            return min(int(rng.random() * 2), 1)
        best = max(q[s])
        tied = [a for a in range(2) if q[s][a] == best]
        return tied[0] if len(tied) == 1 else tied[min(int(rng.random() * len(tied)), len(tied) - 1)]

    for _ in range(episodes):
        s = 0
        a = choose(s)
        while True:
            u, s2 = rng.random(), 0
            while u >= cum[s, a, s2]:
                s2 += 1
            r = model.reward[s, a, s2]
            if model.terminal[s2]:
                q[s][a] += alpha * (r - q[s][a])
                break
            if agent == "sarsa":
                a2 = choose(s2)
                q[s][a] += alpha * (r + gamma * q[s2][a2] - q[s][a])
            else:
                best = max(q[s2])
                target = (eps * sum(q[s2]) / 2 + (1 - eps) * best) if agent == "expected-sarsa" else best
                q[s][a] += alpha * (r + gamma * target - q[s][a])
                a2 = choose(s2)
            s, a = s2, a2
    return np.array(q)


@pytest.mark.parametrize(("agent", "general"), [
    ("sarsa", False), ("expected-sarsa", False), ("q-learning", False), ("q-learning", True)],
    ids=["sarsa", "expected-sarsa", "q-learning", "q-learning-general"])
def test_on_two_steps_each_learner_is_its_textbook_self(agent, general):
    """The engine's run equals a plain-Python textbook implementation drawing the same stream,
    to rounding (SARSA chooses a' before updating, as Sutton and Barto's box does); and the
    three learners end with different values, so each really runs its own update. Q-learning
    also in the general kernel, where its update is ``tabular.q_update`` (its own kernel has
    the update written out)."""
    model = _two_step_model()
    settings = Settings(agent=agent, epsilon=0.3, alpha=0.2, gamma=0.9, epochs=4,
                        episodes_per_epoch=50)
    run = run_replica(make_job(model, settings), replica_generator(1, 0), general=general)
    expected = _reference(agent, model, settings, replica_generator(1, 0), 200)
    np.testing.assert_allclose(run.q, expected, rtol=0, atol=1e-12)
    others = [a for a in ("sarsa", "expected-sarsa", "q-learning") if a != agent]
    for other in others:
        alt = run_replica(make_job(model, settings.model_copy(update={"agent": other})),
                          replica_generator(1, 0))
        assert not np.allclose(alt.q, run.q), other


def test_thompson_runs_on_two_steps_and_structured_refuses():
    model = _two_step_model()
    run = run_replica(make_job(model, Settings(agent="thompson", epochs=3)), replica_generator(0, 0))
    assert np.isfinite(run.q).all()
    with pytest.raises(SettingsError, match="one-step dialogue"):
        make_job(model, Settings(agent="thompson-structured"))


# ---- the structured sampler's assumption, and what happens when it fails ---------------------


def _tiring_person(settings) -> DialogueModel:
    """A person who answers easy questions well when asked rarely (rates 0.1 and 0.4: always
    relevant) and stops answering when asked often (rates 0.7 and 1.0: never responds), and
    never answers moderate or difficult ones. Q*(0.4, E) = 0.4 is optimal; (0.1, E) = 0.1 next;
    every action at rate 0.7 or 1.0 is negative. The responses depend on the rate."""
    base = compile_model(pwdsim.load_profile("moderate"), "high", settings)
    p = np.array(base.transition)
    for a, (rate, difficulty) in enumerate(base.actions):
        p[QUESTION, a, 1:] = 0.0
        p[QUESTION, a, 1] = 1 - rate
        good = difficulty == "easy" and rate <= 0.4
        p[QUESTION, a, 2 if good else 4] = rate
    return dataclasses.replace(base, transition=p)


def test_structured_sampler_is_fooled_when_responses_depend_on_the_rate():
    """thompson-structured values (rate, d) as rate * v_d, linear in the rate, so it can only
    ever recommend the highest or lowest rate: never the optimal (0.4, E). That holds in every
    replica, whatever the draws. Plain thompson, which assumes nothing, finds (0.4, E) in every
    one of these replicas (a fixed-seed check, not a statistical bound)."""
    settings = Settings(seeds=12, epochs=20)
    model = _tiring_person(settings)
    optimal = model.actions.index((0.4, "easy"))
    structured = run_chunk(make_job(model, settings.model_copy(update={"agent": "thompson-structured"})),
                           0, settings.seeds)
    plain = run_chunk(make_job(model, settings.model_copy(update={"agent": "thompson"})), 0, settings.seeds)
    assert (structured.final_action != optimal).all()
    assert not structured.correct.any()
    assert np.isinf(structured.optimal_epoch).all()
    assert (plain.final_action == optimal).all()


# ---- every learner: determinism and invariants (hypothesis) ---------------------------------


#: The learners of the paper's one-step model (belief and psrl-belief refuse it: see
#: test_session_learners_refuse_one_step; their own tests are in test_belief_learners.py).
ONE_STEP = names_for("one-step")


def test_session_learners_refuse_one_step():
    assert set(LEARNER_NAMES) - set(ONE_STEP) == {"belief", "psrl-belief", "shielded"}
    for agent in ("belief", "psrl-belief", "shielded"):
        model, settings = _model("mci", "medium", agent=agent, epochs=1, episodes_per_epoch=1)
        with pytest.raises(SettingsError, match="has no dynamics.*moderate-sessions"):
            make_job(model, settings)


@pytest.mark.parametrize("agent", ONE_STEP)
def test_every_learner_is_seeded_and_prefix_stable(agent):
    model, settings = _model("mci", "medium", agent=agent, epochs=4, episodes_per_epoch=30, seeds=5)
    job = make_job(model, settings)
    five, again, two = run_chunk(job, 0, 5), run_chunk(job, 0, 5), run_chunk(job, 0, 2)
    for m in KERNEL_METRICS:
        assert np.array_equal(five.curves[m], again.curves[m])
        assert np.array_equal(five.curves[m][:2], two.curves[m])
    other = run_chunk(make_job(model, settings.model_copy(update={"seed": 1})), 0, 5)
    assert not np.array_equal(other.curves["average_return"], five.curves["average_return"])


_probability = st.floats(0, 1, allow_nan=False)


@st.composite
def _cases(draw):
    rows = {}
    for d in ("easy", "moderate", "difficult"):
        rel = draw(_probability)
        rows[d] = {"relevant": rel, "irrelevant": (1 - rel) * draw(_probability)}
    profile = Profile.model_validate({"name": "h", "cognition": "mci", "responses": {"high": rows}})
    settings = Settings(agent=draw(st.sampled_from(ONE_STEP)), epochs=3,
                        episodes_per_epoch=draw(st.integers(1, 30)),
                        thompson_prior=draw(st.floats(0.05, 5)),
                        epsilon_decay_scale=draw(st.floats(0.5, 500)))
    return profile, settings, draw(st.integers(0, 2**32))


@hsettings(max_examples=40, deadline=None)
@given(_cases())
def test_learner_invariants(case):
    """On one step each learner's Q is an average of rewards (a convex combination, for the
    constant-step ones, with 0; a posterior mean, for the Thompson ones), so it stays in the
    hull of 0 and the rewards; the changes it reports sum to Q_end - Q_start; its choice
    regret is at most the largest gap, and, for the learners that count their choices, it is
    exactly the gaps of the actions chosen, summed: sum_a n_a (V* - Q*(a)); the Thompson
    counts add up to the episodes (with a follow-up, for the structured one)."""
    profile, settings, seed = case
    model = compile_model(profile, "high", settings)
    job = make_job(model, settings)
    run = run_replica(job, np.random.default_rng(seed))
    r = model.reward[QUESTION]
    lo, hi = min(0.0, r.min()), max(0.0, r.max())
    slack = 1e-9 * (1 + max(abs(lo), abs(hi)))
    assert (run.q[QUESTION] >= lo - slack).all() and (run.q[QUESTION] <= hi + slack).all()
    total = run.curves["sum_updates"].sum()
    scale = 1 + run.curves["sum_abs_updates"].sum()
    assert total == pytest.approx((run.q - job.q0).sum(), abs=1e-9 * scale)
    assert (run.curves["choice_regret"] <= job.tables.gap.max() + 1e-12).all()
    episodes = settings.epochs * settings.episodes_per_epoch
    chosen = None  # how often each action was chosen, where the learner counts
    if settings.agent == "thompson":
        chosen = (run.stats - job.stats0)[QUESTION, :, :5].sum(axis=1)
        assert chosen.sum() == pytest.approx(episodes)
    if settings.agent in ("epsilon-decay", "ucb1"):
        chosen = run.stats[QUESTION, :, 0]
        assert chosen.sum() == episodes
    if chosen is not None:
        q_star = solution_of(model, settings.gamma).q  # the gaps, from the solver itself
        forgone = settings.episodes_per_epoch * run.curves["choice_regret"].sum()
        assert forgone == pytest.approx((chosen * (q_star.max() - q_star)).sum(), rel=1e-9,
                                        abs=1e-9)


LEARNERS_DOC = (ROOT / "docs" / "learners.md").read_text(encoding="utf-8")


def test_every_registered_learner_loads_and_documents_its_prior_or_step():
    for name in LEARNER_NAMES:
        module = load(name)
        # how it chooses and how it learns (its step or its prior), and a row in the docs
        doc = module.__doc__.lower()
        assert "behaviour" in doc and ("update" in doc or "prior" in doc), name
        assert f"| `{name}` |" in LEARNERS_DOC, f"docs/learners.md has no row for {name}"
        assert callable(module.params) and hasattr(module, "Params")


def test_discounted_ucb_forgets_at_its_rate_and_bounds_like_ucb1():
    """By hand, on the paper's one step (every outcome ends the episode): after rewards 1, 3
    for action 0 and 2 for action 1, with delta 0.5, the counts are (0.5^2 + 1, 0.5) and action
    0's estimate the discounted mean (0.25 x 1 + 3) / 1.25 = 2.6 of its rewards (its first
    reward weighted by the two decisions since). Choices follow UCB1's rule on those counts."""
    from pwdsim.sim.learners import ucb_discounted

    model = compile_model(pwdsim.load_profile("moderate"), "high", Settings())
    params = ucb_discounted.params(Settings(ucb_discount=0.5), model)
    assert params.delta == 0.5 and params.width == pytest.approx(3.6)
    q = np.zeros((model.n_states, model.n_actions))
    stats = np.zeros((*q.shape, 1))
    for a, r in ((0, 1.0), (1, 2.0), (0, 3.0)):
        ucb_discounted.update(q, stats, QUESTION, a, r, 1, True, params)
    assert stats[QUESTION, 0, 0] == pytest.approx(0.5 * 0.5 + 1.0)
    assert stats[QUESTION, 1, 0] == pytest.approx(0.5)
    # step 1: n0 = 1, q0 = 1; step 2: n0 = 0.5, n1 = 1, q1 = 2; step 3: n0 = 1.25, q0 += (3 - 1) / 1.25
    assert q[QUESTION, 0] == pytest.approx(1.0 + 2.0 / 1.25)
    assert q[QUESTION, 1] == pytest.approx(2.0)
    rng = np.random.default_rng(0)
    assert ucb_discounted.select(q, stats, QUESTION, params, rng) == 2  # untried first
    stats[QUESTION, :, 0] = 1.0
    stats[QUESTION, 5, 0] = 0.01  # rarely tried lately: the largest bonus
    assert ucb_discounted.select(q, stats, QUESTION, params, rng) == 5
