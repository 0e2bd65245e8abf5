"""Off-policy evaluation (pwdsim.offline): hand-worked numbers, brute-force checks of the
exact values and estimators, refusals, and the estimators against the simulator's truth.

The statistical tests run many simulated studies and compare rates with DERIVED tolerances,
given in each docstring."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pwdsim.offline import estimators as est
from pwdsim.offline.bounds import bernstein_lower, truncated_lower
from pwdsim.offline.evaluate import EvaluationError, evaluate_arrays, minimum_sessions
from pwdsim.offline.logged import Logged, simulate_logged
from pwdsim.offline.model import offline_model
from pwdsim.offline.policies import (
    TablePolicy,
    deterministic,
    logged_distributions,
    state_table,
    uniform,
)
from pwdsim.offline.values import exact_value, logged_model_values, one_step_widths
from pwdsim.profiles.check import load_profile
from pwdsim.sim.settings import Settings

SETTINGS = Settings()


@pytest.fixture(scope="module")
def one_step():
    return offline_model(load_profile("moderate"), SETTINGS)


@pytest.fixture(scope="module")
def sessions():
    return offline_model(load_profile("moderate-sessions"), SETTINGS)


def _range(m):
    return float(m.reward.min()), float(m.reward.max())


def _values(m, cand, logp, lg, pi, mu):
    return (logged_model_values(m, state_table(cand, m), lg, pi)
            + logged_model_values(m, state_table(logp, m), lg, mu))


# -- a one-step log worked by hand

# (action label, followed, outcome) of 12 one-step sessions at high engagement, logged under
# the uniform policy (each action 1/12); the candidate asks [1.0, M] every time.
HAND = [("[1.0, M]", 2), ("[0.4, M]", 3), ("[0.4, M]", 1), ("[1.0, E]", 2), ("[0.1, D]", 1),
        ("[0.7, M]", 4)] + [("[0.1, E]", 1)] * 6


def _hand_log(m):
    labels = [m.action_label(a) for a in range(m.n_actions)]
    action = np.array([[labels.index(a)] for a, _ in HAND])
    outcome = np.array([[o] for _, o in HAND])
    s = np.zeros_like(action)  # level high, state Q
    reward = m.reward[s, action, outcome]
    n = len(HAND)
    return Logged(action, outcome != 1, outcome, reward, np.full((n, 1), 1 / 12),
                  np.zeros((n, 1), dtype=np.int64), np.ones((n, 1), dtype=bool), m.rates,
                  m.difficulty)


def test_a_one_step_log_gives_the_hand_worked_estimates(one_step):
    """By hand: rewards RR at M = 2, IR = 0.5, NR at M = -0.4, NF = 0. Plain ratio 12 on the
    one [1.0, M] session: PDIS = WIS = 12 * 2 / 12 = 2, ESS 1. Pooled: a follow-up of M
    has probability (0.1 + 0.4 + 0.7 + 1.0) / 12 = 2.2 / 12 under the logging policy and 1
    under the candidate, so ratio 12 / 2.2 on sessions 1, 2 and 6; PDIS = (2 + 0.5 - 0.4) /
    2.2 = 0.954545..., WIS = (2 + 0.5 - 0.4) / 3 = 0.7, ESS 3. DR with the true model: at
    high, q = 0.63 * 2 + 0.22 * 0.5 - 0.15 * 0.4 = 1.31 = v, so DR = 1.31 + (12 / 2.2)
    (0.69 - 0.81 - 1.71) / 12 = 1.31 - 1.83 / 2.2."""
    m = one_step
    lg = _hand_log(m)
    cand = deterministic("engagement", [10, 10, 10], m.n_actions)
    logp = uniform("engagement", 3, m.n_actions)
    pi, mu = logged_distributions(cand, lg), logged_distributions(logp, lg)
    plain = est.ratios(lg, pi)
    pooled = est.ratios(lg, pi, mu)
    assert est.pdis(lg.reward, plain, lg.mask, 1.0).mean() == pytest.approx(2.0)
    assert est.wis(lg.reward, plain, lg.mask, 1.0)[0] == pytest.approx(2.0)
    assert est.effective_sample_size(plain, lg.mask) == pytest.approx(1.0)
    assert est.pdis(lg.reward, pooled, lg.mask, 1.0).mean() == pytest.approx(2.1 / 2.2)
    assert est.wis(lg.reward, pooled, lg.mask, 1.0)[0] == pytest.approx(0.7)
    assert est.effective_sample_size(pooled, lg.mask) == pytest.approx(3.0)
    q, v = logged_model_values(m, state_table(cand, m), lg, pi)
    assert q[:, 0][[0, 1, 5]] == pytest.approx([1.31] * 3)
    assert v[:, 0] == pytest.approx([1.31] * 12)
    dr = est.doubly_robust(lg.reward, pooled, lg.mask, 1.0, q, v).mean()
    assert dr == pytest.approx(1.31 - 1.83 / 2.2)
    twice = lg.subset(np.tile(np.arange(12), 2))  # 24 sessions, enough for the bounds
    pi, mu = logged_distributions(cand, twice), logged_distributions(logp, twice)
    ev = evaluate_arrays(twice, pi, mu=mu, reward_range=_range(m),
                         model_values=_values(m, cand, logp, twice, pi, mu))
    assert ev.ess == pytest.approx(6.0)
    assert ev.estimates["PDIS (pooled)"].value == pytest.approx(2.1 / 2.2)
    assert ev.estimates["DR (pooled)"].value == pytest.approx(1.31 - 1.83 / 2.2)
    assert ev.logged.value == pytest.approx((2 + 0.5 + 1 - 0.4) / 12)
    assert ev.estimates["PDIS"].value == pytest.approx(2.0)


# -- exact values, checked independently


def _brute_value(m, table, turns):
    """Every history of ``turns`` turns enumerated: sum over paths of probability x return."""
    def go(t, s):
        if t == turns:
            return 0.0
        total = 0.0
        for a in range(m.n_actions):
            pa = table[t, s, a]
            if pa == 0:
                continue
            for s2 in np.flatnonzero(m.transition[s, a]):
                total += pa * m.transition[s, a, s2] * (m.reward[s, a, s2]
                                                        + m.gamma * go(t + 1, s2))
        return total
    return sum(p * go(0, s) for s, p in enumerate(m.start) if p > 0)


def test_exact_values_equal_brute_force_and_the_oracle_machinery(sessions):
    from pwdsim.sim.exact.memoryless import policy_value
    from pwdsim.sim.model.session import compile_session

    short = dataclasses.replace(sessions, turns=2)
    rng = np.random.default_rng(0)
    p = rng.dirichlet(np.ones(12), size=(2, 5))
    policy = TablePolicy("outcome", p)
    assert exact_value(short, policy) == pytest.approx(
        _brute_value(short, state_table(policy, short), 2), rel=1e-12)
    # a deterministic last-outcome policy: as pwdsim.sim.exact.memoryless values it
    session = compile_session(load_profile("moderate-sessions"), SETTINGS)
    actions = np.array([11, 0, 10, 5, 9])
    det = deterministic("outcome", actions, 12)
    assert exact_value(sessions, det) == pytest.approx(
        float(policy_value(session, actions[None])[0]), rel=1e-12)


@given(st.integers(0, 2**31 - 1))
def test_vectorised_estimators_equal_a_loop(seed):
    """PDIS, WIS and DR on random arrays against their definitions written as loops."""
    rng = np.random.default_rng(seed)
    n, t_ = 6, 4
    r = rng.normal(size=(n, t_))
    rho = rng.exponential(size=(n, t_))
    mask = np.ones((n, t_), dtype=bool)
    q, v = rng.normal(size=(n, t_)), rng.normal(size=(n, t_))
    g = 0.9
    pd = np.zeros(n)
    dr = np.zeros(n)
    for i in range(n):
        w = 1.0
        for t in range(t_):
            before = w
            w *= rho[i, t]
            pd[i] += g**t * w * r[i, t]
            dr[i] += g**t * (w * (r[i, t] - q[i, t]) + before * v[i, t])
    assert est.pdis(r, rho, mask, g) == pytest.approx(pd)
    assert est.doubly_robust(r, rho, mask, g, q, v) == pytest.approx(dr)
    w = np.cumprod(rho, axis=1)
    wis = sum(g**t * (w[:, t] * r[:, t]).sum() / w[:, t].sum() for t in range(t_))
    assert est.wis(r, rho, mask, g)[0] == pytest.approx(wis)


# -- bounds


def test_bernstein_bound_matches_its_formula():
    x = np.array([0.0, 1.0, 0.5, 0.25, 0.75])
    expected = 0.5 - math.sqrt(2 * np.var(x, ddof=1) * math.log(40) / 5) - 7 * math.log(40) / 12
    assert bernstein_lower(x, 1.0, 0.05) == pytest.approx(expected)


def test_truncation_never_raises_the_bound_above_the_untruncated_values():
    """min(X, c) <= X: on values that the grid never truncates, the bound is the plain one."""
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 1, 500)
    bound, _ = truncated_lower(x, 0.0, 1.0, 0.05, 1)
    assert bound == pytest.approx(bernstein_lower(x, 1.0, 0.05))


# -- refusals


def test_a_log_without_propensities_is_refused(one_step):
    lg = _hand_log(one_step)
    lg = dataclasses.replace(lg, propensity=np.full(lg.action.shape, np.nan))
    pi = logged_distributions(uniform("engagement", 3, 12), lg)
    with pytest.raises(EvaluationError, match="no propensities"):
        evaluate_arrays(lg, pi, reward_range=_range(one_step))


def test_an_unsupported_candidate_is_refused_with_where(one_step):
    m = one_step
    logp = deterministic("engagement", [10, 10, 10], 12)  # always [1.0, M]
    lg = simulate_logged(m, logp, 50, np.random.default_rng(0))
    cand = deterministic("engagement", [11, 10, 10], 12)  # [1.0, D] at high
    pi, mu = logged_distributions(cand, lg), logged_distributions(logp, lg)
    first = int(np.flatnonzero(lg.level[:, 0] == 0)[0])
    with pytest.raises(EvaluationError, match=rf"session {first + 1} turn 1 it takes "
                       r"\[1.0, D\].*never does there") as info:
        evaluate_arrays(lg, pi, mu=mu, reward_range=_range(m),
                        action_names=[m.action_label(a) for a in range(12)])
    assert f"({int((lg.level[:, 0] == 0).sum())} logged turns like it)" in str(info.value)


def test_too_few_sessions_for_any_bound_is_refused(one_step):
    """Below 1 + 7 ln(2K/delta) / 3 sessions the range term alone exceeds the whole range."""
    m = one_step
    logp = uniform("engagement", 3, 12)
    need = minimum_sessions(0.05, 1)
    assert need == 10  # 1 + 7 ln(40) / 3 = 9.6
    lg = simulate_logged(m, logp, 4, np.random.default_rng(0))
    pi = logged_distributions(logp, lg)
    with pytest.raises(EvaluationError, match="4 sessions are too few for any bound"):
        evaluate_arrays(lg, pi, mu=pi, reward_range=_range(m))


# -- against the truth: many simulated studies


def _study(m, logp, cand, n, rng, model=True):
    lg = simulate_logged(m, logp, n, rng)
    pi, mu = logged_distributions(cand, lg), logged_distributions(logp, lg)
    widths = None
    if m.one_step:
        def dist(which, every):
            return logged_distributions(cand if which == "pi" else logp, every)
        widths = [one_step_widths(m, state_table(cand, m), state_table(logp, m), dist)]
    return evaluate_arrays(lg, pi, mu=mu, reward_range=_range(m),
                           model_values=_values(m, cand, logp, lg, pi, mu) if model else None,
                           dr_widths=widths)


STUDIES = 200


def test_intervals_cover_and_bounds_hold_over_simulated_studies(one_step):
    """200 studies of 1,000 one-step sessions (moderate, uniform logging; the candidate the
    best action per level). A 95% interval's coverage count is Binomial(200, 0.95) if the
    interval is right: sd sqrt(200 * 0.95 * 0.05) = 3.1, so 0.95 +- 3 sd is [0.904, 0.996]
    (the normal intervals are approximate; at 1,000 sessions their error is small). A
    (1 - delta) bound fails in at most delta of studies: the share below the truth is at
    least 0.95 - 3 sd = 0.904. The gain (0.55 a session) must be certified in at least 90%
    of studies (the power goal; measured 100%, docs/evaluate.md)."""
    m = one_step
    logp = uniform("engagement", 3, 12)
    cand = deterministic("engagement", [11, 10, 9], 12)
    truth = exact_value(m, cand)
    gain = truth - exact_value(m, logp)
    rng = np.random.default_rng(2026)
    cover = {k: 0 for k in ("PDIS (pooled)", "DR (pooled)", "WIS (pooled)", "PDIS")}
    below = {k: 0 for k in ("PDIS (pooled)", "DR (pooled)", "PDIS")}
    gain_below = certified = 0
    for _ in range(STUDIES):
        ev = _study(m, logp, cand, 1000, rng)
        for k in cover:
            e = ev.estimates[k]
            cover[k] += e.low <= truth <= e.high
        for k in below:
            below[k] += ev.estimates[k].lower <= truth
        gain_below += ev.gain.lower <= gain
        certified += ev.certified
    for k, c in cover.items():
        assert 0.904 <= c / STUDIES <= 0.996, (k, c)
    for k, c in below.items():
        assert c / STUDIES >= 0.904, (k, c)
    assert gain_below / STUDIES >= 0.904
    assert certified / STUDIES >= 0.9


@pytest.mark.parametrize("explore, estimator", [(0.9, "DR (pooled)"), (0.5, "WDR (pooled)")])
def test_doubly_robust_beats_weighted_importance_sampling_where_the_model_is_right(
        sessions, explore, estimator):
    """Sessions of 3 turns (moderate-sessions), logged under [1.0, M] with exploration; the
    candidate a different last-outcome policy; the model the true one. Over 100 studies of
    300 sessions the mean squared error of DR (exploration 0.9) and of weighted DR
    (exploration 0.5, where the weights are larger and plain DR, unbiased, pays for them in
    variance) must be below weighted importance sampling's. Measured, DR 0.45 against WIS
    0.78, and WDR 1.08 against 1.26: the test asks only for the ordering."""
    m = dataclasses.replace(sessions, turns=3)
    logp = deterministic("outcome", [10] * 5, 12, explore=explore)
    cand = deterministic("outcome", [11, 9, 10, 11, 9], 12)
    truth = exact_value(m, cand)
    rng = np.random.default_rng(7)
    err = {estimator: [], "WIS (pooled)": []}
    for _ in range(100):
        ev = _study(m, logp, cand, 300, rng)
        for k in err:
            err[k].append((ev.estimates[k].value - truth) ** 2)
    assert np.mean(err[estimator]) < np.mean(err["WIS (pooled)"])


# -- SPIBB


def test_spibb_is_never_worse_than_the_baseline_and_better_on_average():
    """40 simulated studies of 200 one-step sessions (moderate) logged under [0.7, M] with
    exploration 0.3; SPIBB (threshold 20) on the model fitted from each log. SPIBB promises
    the new policy at least the baseline with probability 1 - delta; with 40 studies a
    violation rate of delta = 0.05 would show at least one failure with probability 1 -
    0.95^40 = 0.87, so the test allows at most 40 * 0.05 + 3 sd (sd sqrt(40 * 0.05 * 0.95)
    = 1.4), i.e. 6 failures; measured 0. The mean gain must be positive (measured +0.15)."""
    from pwdsim.offline.refit import fitted_profile
    from pwdsim.offline.spibb import improve

    m = offline_model(load_profile("moderate"), SETTINGS)
    base = deterministic("engagement", [7, 7, 7], 12, explore=0.3)
    vb = exact_value(m, base)
    rng = np.random.default_rng(11)
    gains = []
    for _ in range(40):
        lg = simulate_logged(m, base, 200, rng)
        fitted = offline_model(fitted_profile(lg, m.levels, solver="scipy"), SETTINGS)
        gains.append(exact_value(m, improve(fitted, base, lg, 20).policy) - vb)
    gains = np.array(gains)
    assert (gains < -1e-12).sum() <= 6
    assert gains.mean() > 0


def test_spibb_keeps_the_baseline_where_pairs_are_rare(one_step):
    """With a threshold above every count, every pair is bootstrapped: the baseline comes
    back unchanged."""
    from pwdsim.offline.spibb import improve

    base = deterministic("engagement", [7, 7, 7], 12, explore=0.3)
    lg = simulate_logged(one_step, base, 50, np.random.default_rng(0))
    result = improve(one_step, base, lg, threshold=10**6)
    assert result.bootstrapped.all()
    assert np.array_equal(result.policy.probabilities, base.probabilities)


# -- the commands


def _write_policy(path, ident, kind, rule, explore=0.0):
    from pwdsim.policy.format import policy_text

    acts = [{"rate": r, "difficulty": d} for r in (0.1, 0.4, 0.7, 1.0)
            for d in ("easy", "moderate", "difficult")]
    doc = {"format": "pwdsim-policy", "version": 1, "id": ident, "kind": kind,
           "description": ident, "levels": ["high", "medium", "low"], "actions": acts,
           "turns": None, "explore": explore, "rule": rule, "provenance": {}}
    if kind == "engagement":
        doc["engagement_from"] = "engagement"
    path.write_text(policy_text(doc), encoding="utf-8")
    return path


def _write_log(path, m, lg, ref):
    import csv

    names = {2: "relevant", 3: "irrelevant", 4: "none"}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["person", "session", "turn", "engagement", "rate", "difficulty",
                    "followed_up", "response"] + (["policy", "propensity"] if ref else []))
        for i in range(lg.n_sessions):
            for t in range(lg.turns):
                r, d = m.actions[lg.action[i, t]]
                level = m.levels[lg.level[i, t]] if lg.level[i, t] >= 0 else ""
                row = ["p", i + 1, t + 1, level, r, d,
                       "true" if lg.followed[i, t] else "false",
                       names.get(int(lg.outcome[i, t]), "")]
                w.writerow(row + ([ref, repr(float(lg.propensity[i, t]))] if ref else []))


def test_evaluate_and_improve_through_the_command_line(run, tmp_path, one_step):
    import json

    from pwdsim.policy.format import load_policy

    m = one_step
    logp = _write_policy(tmp_path / "base.policy.json", "base", "engagement",
                         {"high": 7, "medium": 7, "low": 7}, explore=0.3)
    cand = _write_policy(tmp_path / "best.policy.json", "best", "engagement",
                         {"high": 11, "medium": 10, "low": 9})
    table = deterministic("engagement", [7, 7, 7], 12, explore=0.3)
    lg = simulate_logged(m, table, 400, np.random.default_rng(3))
    log = tmp_path / "log.csv"
    _write_log(log, m, lg, load_policy(logp).ref)
    result = run("evaluate", log, "--policy", cand, "--model", "moderate", "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["logging_policy"] == "base" and doc["headline"] == "DR (pooled)"
    assert doc["sessions"] == 400 and "verdict" in doc
    out = tmp_path / "new.policy.json"
    result = run("improve", log, "--baseline", logp, "--out", out)
    assert result.exit_code == 0, result.stderr
    assert "wrote" in result.stdout
    new = load_policy(out)
    assert len(new.probabilities(1, "Q", "high")) == 12
    # no propensities: refused with the reason, exit 1
    bare = tmp_path / "bare.csv"
    _write_log(bare, m, lg, None)
    result = run("evaluate", bare, "--policy", cand)
    assert result.exit_code == 1
    assert "no propensities" in result.stderr
    # engagement not recorded: an engagement policy and --model fit are refused, exit 1
    import csv

    with open(log, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        row["engagement"] = ""
    blind = tmp_path / "blind.csv"
    with open(blind, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    result = run("evaluate", blind, "--policy", cand)
    assert result.exit_code == 1
    assert "acts on the engagement level" in result.stderr and "has none recorded" in result.stderr


def test_the_fast_reader_gives_the_readers_arrays_and_defers_bad_logs_to_it(tmp_path, one_step):
    """The fast path (pwdsim.offline.fastlog) and the row-by-row reader give the same arrays
    on a clean log; a bad cell makes the fast path step aside, and the reader reports it at
    its line and column."""
    import pwdsim.offline.fastlog as fastlog
    from pwdsim.data.logs import LogError
    from pwdsim.offline.from_log import read_logged
    from pwdsim.policy.format import load_policy

    m = one_step
    logp = _write_policy(tmp_path / "base.policy.json", "base", "engagement",
                         {"high": 7, "medium": 7, "low": 7}, explore=0.3)
    lg = simulate_logged(m, deterministic("engagement", [7, 7, 7], 12, explore=0.3), 300,
                         np.random.default_rng(4))
    log = tmp_path / "log.csv"
    _write_log(log, m, lg, load_policy(logp).ref)
    fast = read_logged(log, SETTINGS, m.levels)
    assert fastlog.fast_columns(log, SETTINGS.rates, str(log)) is not None
    original = fastlog.fast_columns
    try:
        fastlog.fast_columns = lambda *a: None
        slow = read_logged(log, SETTINGS, m.levels)
    finally:
        fastlog.fast_columns = original
    for name in ("action", "outcome", "reward", "level", "mask", "followed"):
        assert np.array_equal(getattr(fast.logged, name), getattr(slow.logged, name)), name
    assert np.allclose(fast.logged.propensity, slow.logged.propensity)
    assert (fast.refs, fast.sha256, fast.logged.sessions) == (slow.refs, slow.sha256,
                                                              slow.logged.sessions)
    lines = log.read_text().splitlines()
    lines[5] = lines[5].replace(",none,", ",yes,") if ",none," in lines[5] else \
        lines[5].replace(",true,", ",maybe,").replace(",false,", ",maybe,")
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    assert fastlog.fast_columns(bad, SETTINGS.rates, str(bad)) is None
    with pytest.raises(LogError, match=r"bad.csv:6:"):
        read_logged(bad, SETTINGS, m.levels)
    lines = log.read_text().splitlines()
    lines[3] = lines[3].replace(",1,", ",2,", 1)  # session 3's only turn numbered 2
    order = tmp_path / "order.csv"
    order.write_text("\n".join(lines) + "\n")
    assert fastlog.fast_columns(order, SETTINGS.rates, str(order)) is None
    with pytest.raises(LogError, match=r"order.csv:4:3: error: turn: turn 2 out of order"):
        read_logged(order, SETTINGS, m.levels)


@pytest.mark.parametrize("name, explore", [("last-outcome", 0.0), ("myopic", 0.1),
                                           ("oracle", 0.05), ("[0.7, E]", 0.2)])
def test_exact_values_agree_with_the_policy_stages_independent_evaluation(sessions, name,
                                                                           explore):
    """Two implementations of the same backward induction, written apart (this stage's on
    tables over observations; pwdsim.policy.exact's on the policy file), must agree."""
    from pwdsim.offline.from_log import table_policy
    from pwdsim.policy import export_policy
    from pwdsim.policy.exact import exact_value as file_value
    from pwdsim.policy.format import parse_policy, policy_text

    doc = export_policy("moderate-sessions", SETTINGS, name, explore=explore)
    policy = parse_policy(policy_text(doc).encode())
    ours = exact_value(sessions, table_policy(policy, sessions))
    theirs = file_value(policy, load_profile("moderate-sessions"))
    assert ours == pytest.approx(float(theirs), rel=1e-12)


def test_doubly_robust_intervals_cover_in_sessions_and_every_bound_holds(sessions):
    """200 studies of 300 three-turn sessions (moderate-sessions), logged under the myopic
    actions with exploration 0.5, the candidate a last-outcome policy, DR with the true
    model. DR's 95% interval must cover at a rate within 3 binomial sd of 0.95 ([0.904,
    0.996], as above); every bound (PDIS, pooled PDIS, DR) must lie below the exact value in
    at least 0.904 of studies. (The importance sampling intervals under-cover here, 0.83 to
    0.87 measured: docs/evaluate.md, 'When not to trust an estimate'.)"""
    m = dataclasses.replace(sessions, turns=3)
    logp = deterministic("engagement", [11, 10, 9], 12, explore=0.5)
    cand = deterministic("outcome", [11, 9, 10, 11, 9], 12)
    truth = exact_value(m, cand)
    rng = np.random.default_rng(3)
    cover = 0
    below = {k: 0 for k in ("PDIS", "PDIS (pooled)", "DR (pooled)")}
    for _ in range(STUDIES):
        ev = _study(m, logp, cand, 300, rng)
        e = ev.estimates["DR (pooled)"]
        cover += e.low <= truth <= e.high
        for k in below:
            below[k] += ev.estimates[k].lower <= truth
    assert 0.904 <= cover / STUDIES <= 0.996
    assert all(c / STUDIES >= 0.904 for c in below.values()), below


def test_a_log_written_by_the_runtime_goes_through_evaluate_and_improve(run, tmp_path,
                                                                          sessions):
    """60 sessions with the robot runtime (myopic, exploration 0.1, the simulated person
    answering from the true model), evaluated (last-outcome candidate, fitted model) and
    improved unchanged; the improved policy loads in the runtime and plays a session."""
    import json

    from pwdsim.offline.model import split_parts
    from pwdsim.policy import export_policy
    from pwdsim.policy.format import policy_text
    from pwdsim.robot import Robot
    from pwdsim.sim.model.mdp import cumulative

    m = sessions
    myopic = tmp_path / "myopic.policy.json"
    myopic.write_text(policy_text(export_policy("moderate-sessions", SETTINGS, "myopic",
                                                explore=0.1)))
    cand = tmp_path / "last.policy.json"
    cand.write_text(policy_text(export_policy("moderate-sessions", SETTINGS, "last-outcome")))
    log = tmp_path / "runtime.csv"
    no, yes = split_parts(m)
    rng = np.random.default_rng(5)
    robot = Robot.load(myopic, seed=3, log=log)
    words = {2: "relevant", 3: "irrelevant", 4: "none"}
    for _ in range(60):
        s = int(np.searchsorted(cumulative(m.start), rng.random(), side="right"))
        session = robot.start_session(person="sim")
        for _ in range(m.turns):
            step = session.next(readings={"engagement": m.levels[s // 5]})
            part = yes if step.ask else no
            s = int(np.searchsorted(cumulative(part[s, step.action]), rng.random(),
                                    side="right"))
            session.record(words[s % 5] if step.ask else None)
        session.close()
    robot.close()
    result = run("evaluate", log, "--policy", cand, "--logged", myopic, "--model", "fit",
                 "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["sessions"] == 60 and doc["turns"] == 20 and doc["logging_policy"]
    out = tmp_path / "improved.policy.json"
    result = run("improve", log, "--baseline", myopic, "--out", out)
    assert result.exit_code == 0, result.stderr
    robot = Robot.load(out, seed=1)
    session = robot.start_session(person="sim")
    for _ in range(3):
        step = session.next(readings={"engagement": "high"})
        session.record("relevant" if step.ask else None)
    session.close()
    robot.close()


def test_refusals_for_missing_engagement_are_tested_with_their_messages(tmp_path, one_step):
    """A policy that sees engagement, on a log without it; --model fit on such a log."""
    from pwdsim.offline.from_log import evaluate_log
    from pwdsim.policy.format import load_policy

    m = one_step
    logp = _write_policy(tmp_path / "base.policy.json", "base", "constant", [1 / 12] * 12)
    cand = _write_policy(tmp_path / "best.policy.json", "best", "engagement",
                         {"high": 11, "medium": 10, "low": 9})
    const = _write_policy(tmp_path / "m.policy.json", "m", "constant", 10)
    lg = simulate_logged(m, uniform("engagement", 3, 12), 100, np.random.default_rng(1))
    blank = dataclasses.replace(lg, level=np.full(lg.level.shape, -1))
    log = tmp_path / "blank.csv"
    _write_log(log, m, blank, load_policy(logp).ref)
    with pytest.raises(EvaluationError, match="acts on the engagement level, and session 1 of p "
                       "turn 1 has none recorded"):
        evaluate_log(log, cand, logged_policy=logp)
    with pytest.raises(EvaluationError, match="--model fit needs the engagement recorded"):
        evaluate_log(log, const, logged_policy=logp, model="fit")


def test_plan_reports_power_rising_with_sessions(run, tmp_path):
    """--plan on the one-step pair of the coverage test: with 20 studies per size, DR's power
    at 1,000 sessions (measured 100% over 200) must exceed its power at 50 (0%): a gap no
    sampling error of 20 studies could close; its exact gain is the hand-checkable 0.552."""
    from pwdsim.offline.plan import plan_study

    logp = _write_policy(tmp_path / "uniform.policy.json", "uniform", "constant", [1 / 12] * 12)
    cand = _write_policy(tmp_path / "best.policy.json", "best", "engagement",
                         {"high": 11, "medium": 10, "low": 9})
    plan = plan_study(cand, logp, "moderate", studies=20, sizes=(50, 1000))
    assert plan.gain == pytest.approx(0.934333333 - 0.38225, abs=1e-6)
    (n50, _, _, dr50, _), (n1000, _, _, dr1000, _) = plan.rows
    assert (n50, n1000) == (50, 1000) and dr1000 > dr50
    result = run("evaluate", "--plan", "--policy", cand)
    assert result.exit_code == 1 and "--plan needs --baseline FILE and --profile" in result.stderr
