"""The structured Thompson samplers' draws, and the ordered sampler: its estimate by hand, its
draws against the restricted posterior, its assumption and what happens when it fails.

Statistical tests compare a share of n draws with a reference share estimated from n draws of
numpy's own samplers: both binomial, so they must agree within Z standard errors of the
difference, ``Z sqrt(2 p (1 - p) / n)``, at a false-alarm rate of 1e-4 per test (as in
``test_learners``)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from numba import njit
from scipy import stats as scipy_stats

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.profiles.model import Profile
from pwdsim.sim.learners import responses, thompson_ordered, thompson_structured
from pwdsim.sim.model.mdp import QUESTION, compile_model
from pwdsim.sim.engine.replicas import run_chunk
from pwdsim.sim.jobs import make_job
from pwdsim.sim.settings import Settings

FALSE_ALARM = 1e-4
Z = scipy_stats.norm.ppf(1 - FALSE_ALARM / 2)
N_DRAWS = 20_000
VALUES = np.array([1.0, 2.0, 3.0])  # the paper's difficulty values: E, M, D


def _job(agent, **overrides):
    settings = Settings(agent=agent, **overrides)
    model = compile_model(pwdsim.load_profile("moderate"), "high", settings)
    return model, make_job(model, settings)


def _with_posteriors(job, alphas):
    """The job's prior memory with difficulty d's Dirichlet parameters set to ``alphas[d]``."""
    q, memory = job.q0.copy(), job.stats0.copy()
    memory[QUESTION, :3, :3] = alphas
    responses.refresh_constants(memory)
    return q, memory


def _choices(module, job, q, memory, seed):
    """``N_DRAWS`` fresh decisions of ``module`` (the commitment cleared before each)."""
    rng = np.random.default_rng(seed)
    out = np.empty(N_DRAWS, dtype=np.int64)
    for i in range(N_DRAWS):
        memory[QUESTION, 0, responses.COMMIT] = 0.0
        out[i] = module.select(q, memory, QUESTION, job.params, rng)
    return out


def _values(theta, model):
    """Action values (n, A) of response draws ``theta`` (n, 3, 3) over (RR, IR, NR)."""
    rewards = np.stack([VALUES, np.full(3, 0.5), -0.2 * VALUES], axis=1)  # (3 difficulties, 3)
    response = (theta * rewards).sum(axis=2)  # (n, 3)
    rates = np.array([rate for rate, _ in model.actions])
    return rates * response[:, np.arange(len(rates)) % 3]


def _agree(share, reference):
    p = max(min(reference, 1 - 1 / N_DRAWS), 1 / N_DRAWS)
    return abs(share - reference) < Z * math.sqrt(2 * p * (1 - p) / N_DRAWS)


# ---- the ordered estimate and update, by hand ----------------------------------------------


def test_ordered_estimate_is_the_isotonic_regression_of_the_means():
    """Ten no-responses to easy questions and one relevant response to a moderate one (prior
    1): the posterior means of theta_R are 1/13, 2/4, 1/3 for E, M, D, which rise with
    difficulty; pooling them weighted by pseudo-counts (13, 4, 3) gives (1 + 2 + 1) / 20 = 0.2
    for all three. theta_N: 11/13, 1/4, 1/3 fall, and pool to (11 + 1 + 1) / 20 = 0.65. So
    theta_I = 0.15 and Q(rate, d) = rate (0.2 v + 0.15 * 0.5 - 0.65 * 0.2 v) = rate (0.07 v +
    0.075), for v = 1, 2, 3. The changes reported sum to the change of Q."""
    model, job = _job("thompson-ordered")
    q, memory = job.q0.copy(), job.stats0.copy()
    total = 0.0
    for _ in range(10):
        total += thompson_ordered.update(q, memory, QUESTION, 0, 0.0, 4, True, job.params)
    total += thompson_ordered.update(q, memory, QUESTION, 7, 0.0, 2, True, job.params)
    assert memory[QUESTION, :3, :3].tolist() == [[1, 1, 11], [2, 1, 1], [1, 1, 1]]
    rates = np.array([rate for rate, _ in model.actions])
    expected = rates * (0.07 * VALUES[np.arange(12) % 3] + 0.075)
    np.testing.assert_allclose(q[QUESTION], expected, rtol=1e-12)
    assert total == pytest.approx((q - job.q0).sum())


def test_ordered_estimate_pools_only_the_violators():
    """Ten relevant responses to easy questions and two to difficult ones: theta_R means
    11/13, 1/3, 3/5 (moderate below difficult: pooled, (1 + 3) / 8 = 0.5 each; easy above
    stays) and theta_N means 1/13, 1/3, 1/5 (pooled, (1 + 1) / 8 = 0.25). So Q(rate, M) =
    rate (0.5 * 2 + 0.25 * 0.5 - 0.25 * 0.4) = 1.025 rate, Q(rate, D) = 1.475 rate, and easy
    keeps its own posterior mean, Q(rate, E) = rate (11 + 0.5 - 0.2) / 13."""
    model, job = _job("thompson-ordered")
    q, memory = job.q0.copy(), job.stats0.copy()
    for a, n in ((9, 10), (11, 2)):
        for _ in range(n):
            thompson_ordered.update(q, memory, QUESTION, a, 0.0, 2, True, job.params)
    rates = np.array([rate for rate, _ in model.actions])
    expected = rates * np.array([11.3 / 13, 1.025, 1.475])[np.arange(12) % 3]
    np.testing.assert_allclose(q[QUESTION], expected, rtol=1e-12)


def _pava(x, w):
    """Weighted non-decreasing isotonic regression of ``x`` by pooling adjacent violators,
    for any length: the textbook algorithm, as a reference for the sampler's."""
    blocks = []  # [value, weight, size]
    for xi, wi in zip(x, w):
        blocks.append([xi, wi, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            v2, w2, n2 = blocks.pop()
            v1, w1, n1 = blocks.pop()
            blocks.append([(w1 * v1 + w2 * v2) / (w1 + w2), w1 + w2, n1 + n2])
    return np.concatenate([[v] * n for v, _, n in blocks])


@hsettings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 11), st.sampled_from([1, 2, 3, 4])), max_size=80),
       st.sampled_from([0.0, 50.0, 1e9]), st.floats(0.1, 3.0))
def test_ordered_update_keeps_the_isotonic_regression_of_the_means(steps, exact_below, prior):
    """After every update, whatever the responses, each difficulty's estimate is the weighted
    isotonic regression of the posterior means (theta_R non-increasing, theta_N
    non-decreasing in difficulty; weights the pseudo-counts), by the textbook algorithm, and
    Q is every action's value under it: the update's shortcut, which recomputes only the
    difficulty that moved when it stays a block of its own, must never differ from pooling
    everything afresh."""
    model, job = _job("thompson-ordered", thompson_exact_below=exact_below,
                      thompson_prior=prior)
    q, memory = job.q0.copy(), job.stats0.copy()
    rates = np.array([rate for rate, _ in model.actions])
    rewards = np.stack([VALUES, np.full(3, 0.5), -0.2 * VALUES], axis=1)
    for a, s2 in steps:
        thompson_ordered.update(q, memory, QUESTION, a, 0.0, s2, True, job.params)
        alpha = memory[QUESTION, :3, :3]
        m, w = alpha / alpha.sum(axis=1, keepdims=True), alpha.sum(axis=1)
        theta_r = -_pava(-m[:, 0], w)
        theta_n = _pava(m[:, 2], w)
        estimate = memory[QUESTION, :3, responses.ESTIMATE:responses.ESTIMATE + 2]
        np.testing.assert_allclose(estimate, np.stack([theta_r, theta_n], axis=1), atol=1e-12)
        theta = np.stack([theta_r, 1 - theta_r - theta_n, theta_n], axis=1)
        response = (theta * rewards).sum(axis=1)
        np.testing.assert_allclose(q[QUESTION], rates * response[np.arange(12) % 3], atol=1e-12)


@hsettings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 11), st.sampled_from([2, 3, 4])), min_size=1,
                max_size=200), st.sampled_from([0.0, 20.0, 50.0]))
def test_structured_draw_constants_follow_every_response(steps, exact_below):
    """After any responses, the constants the draws read (the means, the pair's normal, the
    value of a response's mean and sd) equal those recomputed from the Dirichlet parameters,
    for both samplers, in the exact and the normal regime alike: an update that forgot one
    would leave a sampler drawing from an old posterior for ever."""
    for module in (thompson_structured, thompson_ordered):
        model, job = _job(f"thompson-{'ordered' if module is thompson_ordered else 'structured'}",
                          thompson_exact_below=exact_below)
        q, memory = job.q0.copy(), job.stats0.copy()
        for a, s2 in steps:
            module.update(q, memory, QUESTION, a, 0.0, s2, True, job.params)
        fresh = memory.copy()
        responses.refresh_constants(fresh)
        means = [responses.NORMAL, responses.NORMAL + 2]
        read = ([*means, responses.RESPONSE, responses.RESPONSE + 1]
                if module is thompson_structured else list(range(responses.NORMAL,
                                                                 responses.NORMAL + 5)))
        moved = memory[QUESTION, :3, :3].sum(axis=1) >= max(exact_below, 0)
        for d in range(3):
            columns = read if moved[d] else means  # below the threshold only the means are read
            np.testing.assert_allclose(memory[QUESTION, d, columns],
                                       fresh[QUESTION, d, columns], rtol=1e-12, atol=1e-15)


def test_best_of_breaks_a_tie_between_rates_to_the_first_action():
    """When a response is worth exactly what no follow-up is (0 here), every rate of a
    difficulty has the same value, and the first action of that difficulty (the lowest
    index, rate 0.1) is chosen; above it the highest rate, below it the lowest."""
    model, job = _job("thompson-structured")
    memory = job.stats0
    for response, expected in ((0.0, 2), (0.5, 11), (-0.5, 2)):
        assert responses.best_of(memory, QUESTION, 3, 2, response, -math.inf, 0)[1] == expected
    rates = np.array([rate for rate, _ in model.actions])
    memory = memory.copy()
    memory[QUESTION, :, responses.RATE] = rates[::-1]  # now rate 1.0 is action 2, 0.1 action 11
    memory[QUESTION, 2, responses.HIGH], memory[QUESTION, 2, responses.LOW] = 2, 11
    assert responses.best_of(memory, QUESTION, 3, 2, 0.5, -math.inf, 0)[1] == 2
    assert responses.best_of(memory, QUESTION, 3, 2, -0.5, -math.inf, 0)[1] == 11


def test_structured_estimate_is_the_posterior_mean_without_the_order():
    """The same responses to thompson-structured: each difficulty keeps its own posterior
    mean, (1 - 0.2 * 11) / 13 per easy question asked, and the difficult ones the prior's."""
    model, job = _job("thompson-structured")
    q, memory = job.q0.copy(), job.stats0.copy()
    for _ in range(10):
        thompson_structured.update(q, memory, QUESTION, 0, 0.0, 4, True, job.params)
    thompson_structured.update(q, memory, QUESTION, 7, 0.0, 2, True, job.params)
    assert q[QUESTION, 9] == pytest.approx((1 + 0.5 - 0.2 * 11) / 13)
    assert q[QUESTION, 10] == pytest.approx((2 * 2 + 0.5 - 0.4) / 4)
    assert q[QUESTION, 11] == job.q0[QUESTION, 11]


@pytest.mark.parametrize("module", [thompson_structured, thompson_ordered])
def test_a_draw_is_kept_until_a_response_arrives(module):
    """No follow-up teaches nothing, so the action of the last draw stands (and no random
    number is drawn); a response calls for a new draw."""
    model, job = _job(module.__name__.rsplit(".", 1)[1].replace("_", "-"))
    q, memory = job.q0.copy(), job.stats0.copy()
    rng = np.random.default_rng(5)
    a = module.select(q, memory, QUESTION, job.params, rng)
    state = rng.bit_generator.state
    module.update(q, memory, QUESTION, a, 0.0, 1, True, job.params)  # NF
    assert module.select(q, memory, QUESTION, job.params, rng) == a
    assert rng.bit_generator.state == state
    module.update(q, memory, QUESTION, a, 0.0, 4, True, job.params)  # a response
    assert memory[QUESTION, 0, responses.COMMIT] == 0.0
    module.select(q, memory, QUESTION, job.params, rng)
    assert rng.bit_generator.state != state


# ---- the draws ------------------------------------------------------------------------------


@njit
def _normal_draws(memory, d, n, rng):
    out = np.empty((n, 2))
    for i in range(n):
        out[i] = responses.draw_normal(memory, QUESTION, d, rng)
    return out


def test_normal_draws_have_the_dirichlet_mean_and_covariance():
    """From ``thompson_exact_below`` pseudo-counts on, (theta_R, theta_N) is drawn from the
    normal with the Dirichlet's mean alpha / alpha_0 and covariance (diag(m) - m m^T) /
    (alpha_0 + 1). Each sample mean is within Z standard errors, sqrt(var / n), and each
    sample covariance within Z sqrt((var_i var_j + cov^2) / n) (the normal's)."""
    model, job = _job("thompson-structured")
    alpha = np.array([30.0, 12.0, 18.0])
    _, memory = _with_posteriors(job, [[60.0, 1.0, 1.0], [1.0, 1.0, 60.0], alpha])
    n = 200_000
    draws = _normal_draws(memory, 2, n, np.random.default_rng(2))
    m = alpha[[0, 2]] / alpha.sum()
    cov = (np.diag(m) - np.outer(m, m)) / (alpha.sum() + 1)
    cov[0, 1] = cov[1, 0] = -m[0] * m[1] / (alpha.sum() + 1)
    assert (np.abs(draws.mean(axis=0) - m) < Z * np.sqrt(np.diag(cov) / n)).all()
    sample = np.cov(draws.T)
    tolerance = Z * np.sqrt((np.outer(np.diag(cov), np.diag(cov)) + cov ** 2) / n)
    assert (np.abs(sample - cov) < tolerance).all()


def test_structured_choices_are_those_of_drawing_every_difficulty():
    """Easy questions below 50 pseudo-counts (drawn exactly, three gamma variates), moderate
    and difficult ones above: for them the value of a response, sum_o theta_d[o] R_o(d), is
    drawn from the normal with its mean and variance under the Dirichlet (checked by hand).
    The sampler skips the easy draw whenever the others' best value is above anything an easy
    question can be worth (1), here in about half the decisions; its choices must be those of
    drawing everything: numpy's Dirichlet for easy, the normal for the others."""
    model, job = _job("thompson-structured")
    alphas = np.array([[5.0, 1.0, 1.0], [20.0, 15.0, 20.0], [22.0, 8.0, 22.0]])
    q, memory = _with_posteriors(job, alphas)
    chosen = _choices(thompson_structured, job, q, memory, seed=7)
    rng = np.random.default_rng(8)
    theta = np.zeros((N_DRAWS, 3, 3))  # rows 1-2 are overwritten below; zeros, not garbage
    theta[:, 0] = rng.dirichlet(alphas[0], N_DRAWS)
    values = _values(theta, model)
    rewards = np.stack([VALUES, np.full(3, 0.5), -0.2 * VALUES], axis=1)
    rates = np.array([rate for rate, _ in model.actions])
    for d in (1, 2):  # the value of a response: the normal with the Dirichlet's moments, by hand
        m = alphas[d] / alphas[d].sum()
        mean = m @ rewards[d]
        sd = math.sqrt((m @ rewards[d] ** 2 - mean**2) / (alphas[d].sum() + 1))
        assert memory[QUESTION, d, responses.RESPONSE] == pytest.approx(mean, rel=1e-12)
        assert memory[QUESTION, d, responses.RESPONSE + 1] == pytest.approx(sd, rel=1e-12)
        response = mean + sd * rng.standard_normal(N_DRAWS)
        actions = np.arange(d, len(rates), 3)
        values[:, actions] = rates[actions] * response[:, None]
    reference = values.argmax(axis=1)
    skipped = values[:, [1, 2, 4, 5, 7, 8, 10, 11]].max(axis=1) > 1.0
    assert 0.3 < skipped.mean() < 0.7
    easy = lambda a: (a % 3 == 0).mean()  # noqa: E731
    assert 0.05 < easy(reference) < 0.95  # the easy draw matters in this case
    for share in (easy, lambda a: (a == 10).mean(), lambda a: (a == 11).mean()):
        assert _agree(share(chosen), share(reference))


def test_ordered_draws_are_draws_of_the_posterior_restricted_to_the_order():
    """Every difficulty below 50 pseudo-counts: a decision draws all three exactly and accepts
    them when theta_R falls and theta_N rises with difficulty. The share of decisions for
    [1.0, D] must be that of numpy's Dirichlet draws kept when in order (and the restriction
    must matter here: without it the share is many standard errors away). Where all 8 tries
    fail, the last is projected onto the order instead, which moves the share by less than
    (1 - acceptance)^8 = 0.004, against a tolerance of 0.019."""
    model, job = _job("thompson-ordered")
    alphas = np.array([[20.0, 4.0, 4.0], [10.0, 4.0, 6.0], [9.0, 3.0, 9.0]])
    q, memory = _with_posteriors(job, alphas)
    chosen = _choices(thompson_ordered, job, q, memory, seed=9)
    rng = np.random.default_rng(10)
    theta = np.stack([rng.dirichlet(a, 8 * N_DRAWS) for a in alphas], axis=1)
    falls, rises = np.diff(theta[:, :, 0], axis=1) <= 0, np.diff(theta[:, :, 2], axis=1) >= 0
    ordered = (falls & rises).all(axis=1)
    assert ordered.mean() > 0.5  # all 8 tries fail in under 1 decision in 250: a bias < 0.004
    restricted = _values(theta[ordered][:N_DRAWS], model).argmax(axis=1)
    free = _values(theta[:N_DRAWS], model).argmax(axis=1)
    p_restricted, p_free = (restricted == 11).mean(), (free == 11).mean()
    assert not _agree(p_free, p_restricted)
    assert _agree((chosen == 11).mean(), p_restricted)


# ---- the ordered sampler's assumption, and what happens when it fails -----------------------


def _contrary_person() -> Profile:
    """Someone who answers 65% of easy questions, leaves 85% of moderate ones unanswered, yet
    talks about difficult ones (off the point, 90% irrelevant, never silent): against the
    difficulty order, which the profile waives. Q*(1.0, D) = 0.3 + 0.45 = 0.75 is optimal;
    Q*(1.0, E) = 0.6 + 0.025 - 0.07 = 0.555 next."""
    rows = {"easy": {"relevant": 0.6, "irrelevant": 0.05},
            "moderate": {"relevant": 0.05, "irrelevant": 0.1},
            "difficult": {"relevant": 0.1, "irrelevant": 0.9}}
    return Profile.model_validate({
        "name": "contrary", "cognition": "mci", "responses": {"high": rows},
        "waivers": {"difficulty-order": "talks about open questions, not about yes/no ones"},
    })


def test_ordered_sampler_is_fooled_when_a_person_breaks_the_difficulty_order():
    """The ordered sampler believes that difficult questions go unanswered at least as often
    as moderate ones, so what it learns of the unanswered moderate questions caps what it
    expects of difficult ones; for this person the cap is wrong, and it settles on [1.0, E]
    (in 400 of 400 replicas in a trial run; here 90% of 40 is asked), while
    thompson-structured, which does not assume the order, finds [1.0, D] in every one (400 of
    400 in the same trial)."""
    settings = Settings(seeds=40, epochs=40)
    model = compile_model(_contrary_person(), "high", settings)
    optimal = model.actions.index((1.0, "difficult"))
    runs = {agent: run_chunk(make_job(model, settings.model_copy(update={"agent": agent})), 0, 40)
            for agent in ("thompson-ordered", "thompson-structured")}
    assert (runs["thompson-ordered"].final_action != optimal).mean() >= 0.9
    assert (runs["thompson-structured"].final_action == optimal).all()


def test_structured_samplers_refuse_rewards_that_depend_on_the_rate():
    """Their value model, and the shortcut that values only each difficulty's best rate,
    need each outcome's reward to depend on the difficulty only; a model where no follow-up
    at rate 0.1 is rewarded differently is refused with a message, not learned wrongly."""
    settings = Settings(agent="thompson-structured")
    model = compile_model(pwdsim.load_profile("moderate"), "high", settings)
    reward = np.array(model.reward)
    reward[QUESTION, 0, 1] = 0.3  # (0.1, easy): no follow-up worth 0.3, unlike the other rates
    model = dataclasses.replace(model, reward=reward)
    for agent in ("thompson-structured", "thompson-ordered"):
        with pytest.raises(SettingsError, match="depend on the question's difficulty only"):
            make_job(model, settings.model_copy(update={"agent": agent}))


def test_ordered_sampler_refuses_difficulties_out_of_order():
    settings = Settings(agent="thompson-ordered", difficulties=("moderate", "easy"))
    model = compile_model(pwdsim.load_profile("mci"), "high", settings)
    with pytest.raises(SettingsError, match="from easier to harder"):
        make_job(model, settings)


def test_train_refuses_thompson_ordered_with_difficulties_out_of_order(run, tmp_path):
    """From the command line: one line naming the learner and what to list, exit status 1."""
    experiment = tmp_path / "reversed.yaml"
    experiment.write_text("difficulties: [moderate, easy]\n")
    result = run("train", "mci", "-e", "high", "--agent", "thompson-ordered", "--seeds", "2",
                 "--epochs", "2", "--experiment", experiment)
    assert result.exit_code == 1
    assert "thompson-ordered needs the difficulties listed from easier to harder" in result.stderr
    assert isinstance(result.exception, SystemExit), repr(result.exception)  # not a crash
    assert result.stderr.count("\n") == 1, result.stderr
