"""The fit of a profile to a log: the order-restricted estimate against scipy's PAVA and a
brute force, cvxpy against the fallback, the rules exactly as the checker reads them, the
round trip (coverage of the intervals over many seeds, the recommendation for large N), a log
that breaks the rules by chance, and the written profile with its provenance."""

from __future__ import annotations

import hashlib
import itertools
import json
import math

import numpy as np
import pytest
from conftest import examples
from hypothesis import example, given, settings
from hypothesis import strategies as st

from pwdsim.data.counts import count_rows
from pwdsim.data.fit import (
    Constraint,
    constraints,
    credible,
    fit_counts,
    fit_dynamics,
    isotonic,
    restricted_mle,
    rounded_rates,
    violated,
)
from pwdsim.data.fitted import fit_log
from pwdsim.data.logs import COLUMNS, log_text
from pwdsim.data.simulate import simulate_log
from pwdsim.profiles.check import check_data, load_profile
from pwdsim.profiles.diagnostics import Positions
from pwdsim.sim.settings import Settings
from pwdsim.sim.exact.solve import solve
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS, OUTCOMES

# ---- the rules, as the checker reads them ------------------------------------------------


def _profile_data(p: np.ndarray, levels) -> dict:
    return {"name": "x", "cognition": "moderate", "responses": {
        lvl: {d: {"relevant": float(p[e, j, 0]), "irrelevant": float(p[e, j, 1])}
              for j, d in enumerate(DIFFICULTIES)} for e, lvl in enumerate(levels)}}


TABLES = st.integers(1, 3).flatmap(lambda n_levels: st.lists(
    st.tuples(st.integers(0, 20), st.integers(0, 20), st.integers(0, 20)).filter(any),
    min_size=3 * n_levels, max_size=3 * n_levels))


@given(TABLES)
@settings(max_examples=examples(200))
def test_the_constraints_are_exactly_the_checkers_rules(cells):
    levels = ENGAGEMENT_LEVELS[:len(cells) // 3]
    p = np.array(cells, dtype=float)
    p = np.round(p / p.sum(axis=1, keepdims=True), 2)
    p[:, 2] = 1 - p[:, 0] - p[:, 1]
    p = p.reshape(len(levels), 3, 3)
    if (p[..., 2] < 0).any():
        return
    report = check_data(_profile_data(p, levels), Positions(), "x.yaml")
    rules = {d.rule for d in report.errors}
    mine = {c.rule for c, _ in violated(p.reshape(-1, 3), constraints(len(levels)), tol=1e-9)}
    assert rules == mine


# ---- the solver --------------------------------------------------------------------------


def _brute_isotonic(y, w, increasing):
    """The weighted isotonic fit by enumerating every split into consecutive blocks: the
    fit is block means; the best monotone one of least weighted squares wins."""
    n, best = len(y), None
    for cuts in itertools.product([False, True], repeat=n - 1):
        fit, start = np.empty(n), 0
        for i in range(n):
            if i == n - 1 or cuts[i]:
                fit[start:i + 1] = np.average(y[start:i + 1], weights=w[start:i + 1])
                start = i + 1
        steps = np.diff(fit) if increasing else -np.diff(fit)
        if (steps >= -1e-12).all():
            loss = float(w @ (y - fit) ** 2)
            if best is None or loss < best[0]:  # exact: a 1e-15 gain is a different fit
                best = (loss, fit)
    return best[1]


SERIES = st.integers(1, 6).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0, 1), min_size=n, max_size=n),
    st.lists(st.floats(0.1, 50), min_size=n, max_size=n), st.booleans()))


@given(SERIES)
@settings(max_examples=examples(100))
@example(series=([1.192092896e-07, 0.0], [1.0, 1.0], False))  # a brute force that tied pooling
def test_pava_equals_the_brute_force(series):
    y, w, increasing = (np.array(series[0]), np.array(series[1]), series[2])
    assert np.allclose(isotonic(y, w, increasing), _brute_isotonic(y, w, increasing),
                       atol=1e-9)


COUNTS_2 = st.integers(2, 5).flatmap(lambda n: st.lists(
    st.tuples(st.integers(0, 30), st.integers(0, 30)), min_size=n, max_size=n))


@pytest.mark.parametrize("solver", ["cvxpy", "scipy"])
@given(COUNTS_2)
@settings(max_examples=examples(15))
def test_the_convex_program_is_pava_on_an_ordered_binomial(solver, counts):
    # A chain p[0] >= p[1] >= ... of binomial probabilities: its order-restricted MLE is the
    # weighted isotonic fit of the proportions, weights the trials (Robertson, Wright and
    # Dykstra 1988, ch. 1). The convex program must agree.
    w = np.array(counts, dtype=float) + 0.5
    rules = [Constraint(i, i + 1, 0, "chain") for i in range(len(w) - 1)]
    p = restricted_mle(w, rules, solver=solver)
    expected = isotonic(w[:, 0] / w.sum(axis=1), w.sum(axis=1), increasing=False)
    assert np.allclose(p[:, 0], expected, atol=1e-5 if solver == "cvxpy" else 2e-4)


CELLS = st.integers(1, 3).flatmap(lambda n: st.lists(
    st.tuples(st.integers(0, 40), st.integers(0, 40), st.integers(0, 40)),
    min_size=3 * n, max_size=3 * n))


def _objective(w, p):
    return float((w * np.log(p)).sum())


@given(CELLS)
@settings(max_examples=examples(15))
def test_cvxpy_and_the_fallback_agree(cells):
    w = np.array(cells, dtype=float) + 0.5
    rules = constraints(len(w) // 3)
    a, b = restricted_mle(w, rules, solver="cvxpy"), restricted_mle(w, rules, solver="scipy")
    assert not violated(a, rules, tol=1e-7) and not violated(b, rules, tol=1e-7)
    assert np.allclose(a.sum(axis=1), 1) and np.allclose(b.sum(axis=1), 1)
    # The same optimum: objectives within 1e-6 of the total weight, numbers within 1e-3.
    assert abs(_objective(w, a) - _objective(w, b)) <= 1e-6 * w.sum()
    assert np.abs(a - b).max() < 1e-3


def test_data_that_keep_the_rules_are_not_moved():
    w = np.array([[8, 1, 1], [6, 2, 2], [4, 3, 3]], dtype=float)
    assert np.array_equal(restricted_mle(w, constraints(1)), w / 10)


def test_a_violation_is_pooled_as_the_likelihood_says():
    # Only the relevant chain breaks (easy 4/10 < moderate 6/10); pooling the two cells
    # keeps none increasing, so the optimum pools them: relevant 0.5 in both, and the rest
    # split as the pooled data: irrelevant (3 + 2) / 20, none (3 + 2) / 20.
    w = np.array([[4, 3, 3], [6, 2, 2], [1, 1, 8]], dtype=float)
    p = restricted_mle(w, constraints(1), solver="cvxpy")
    assert np.allclose(p[:2], [[0.5, 0.25, 0.25]] * 2, atol=1e-6)
    assert np.allclose(p[2], w[2] / 10, atol=1e-6)


def test_the_rounded_numbers_keep_the_rules():
    rng = np.random.default_rng(0)
    for _ in range(200):
        w = rng.integers(0, 30, size=(9, 3)) + 0.5
        p = restricted_mle(w, constraints(3), solver="cvxpy").reshape(3, 3, 3)
        r = rounded_rates(p)
        assert not violated(r.reshape(-1, 3), constraints(3), tol=1e-12)
        assert np.allclose(r.sum(axis=-1), 1) and (r >= 0).all() and np.abs(r - p).max() < 2e-4


def test_rounding_does_not_turn_a_solvers_1e_10_into_a_broken_rule():
    # Rounding is monotone, so only a solver's tiny violation across a rounding boundary can
    # break a rule once rounded: 0.50005 - 1e-10 and + 1e-10 round to 0.5 and 0.5001.
    fitted = np.array([[[0.50005 - 1e-10, 0.2, 0.29995 + 1e-10],
                        [0.50005 + 1e-10, 0.2, 0.29995 - 1e-10],
                        [0.3, 0.2, 0.5]]])
    r = rounded_rates(fitted)
    assert not violated(r.reshape(-1, 3), constraints(1), tol=1e-12)
    assert np.allclose(r.sum(axis=-1), 1)


def test_rounding_keeps_engagement_order_across_a_solvers_1e_10():
    """The same across levels: the lower level's no-response rate 2e-10 below the higher's,
    across a rounding boundary (0.50005 + 1e-10 rounds up, - 1e-10 down), still no lower
    once rounded."""
    level = [[0.5, 0.2, 0.3], [0.4, 0.3, 0.3], [0.3, 0.19995 - 1e-10, 0.50005 + 1e-10]]
    lower = [[0.5, 0.2, 0.3], [0.4, 0.3, 0.3], [0.3, 0.19995 + 1e-10, 0.50005 - 1e-10]]
    fitted = np.array([level, lower])
    assert np.round(fitted[:, 2, 2], 4).tolist() == [0.5001, 0.5]  # what naive rounding gives
    r = rounded_rates(fitted)
    assert not violated(r.reshape(-1, 3), constraints(2), tol=1e-12)
    assert np.allclose(r.sum(axis=-1), 1)


def test_the_dynamics_rows_are_posterior_means_and_no_follow_up_pools_difficulties():
    """Two levels, prior 0.5 per next level. High, after no follow-up asked at moderate, went
    to low 4 times: the no-follow-up row, one for every difficulty (none was asked), is (0.5,
    4.5) / 5 = (0.1, 0.9). After a relevant answer to a difficult question high stayed 3
    times: (3.5, 0.5) / 4 = (0.875, 0.125) for difficult, and the prior alone, (0.5, 0.5),
    for easy. The start: high 2, low 0 -> (2.5, 0.5) / 3."""
    t = np.zeros((2, 4, 3, 2))
    t[0, 0, 1, 1] = 4
    t[0, 1, 2, 0] = 3
    rows = fit_dynamics(t, np.array([2.0, 0.0]), ("high", "low"), 0.5, 2)
    assert rows["engagement"]["high"]["no_follow_up"] == {"high": 0.1, "low": 0.9}
    assert rows["engagement"]["high"]["relevant"]["difficult"] == {"high": 0.875, "low": 0.125}
    assert rows["engagement"]["high"]["relevant"]["easy"] == {"high": 0.5, "low": 0.5}
    assert rows["start"] == {"high": 0.8333, "low": 0.1667}


def test_the_intervals_are_the_dirichlet_marginals():
    from scipy.stats import beta

    lo, hi = credible(np.array([7.0, 2.0, 1.0]), 0.5)[0]
    assert (lo, hi) == (beta.ppf(0.025, 7.5, 4.0), beta.ppf(0.975, 7.5, 4.0))


# ---- the round trip ----------------------------------------------------------------------

TRUE = "moderate"


def _counts(profile, n: int, seed: int):
    return count_rows(simulate_log(profile, Settings(seed=seed), n))


def test_the_intervals_cover_the_true_numbers_95_percent_of_the_time():
    # 100 seeds x 3,000 one-step sessions of the paper's moderate user under the random policy
    # (about 180 answered follow-ups a cell): the interval tested is the one reported, the
    # Dirichlet posterior's, before the constraint (the constrained numbers are not
    # intervals). Each seed gives 27 indicators (9 cells x 3 probabilities). The 3 of one
    # cell are dependent; their sum has variance at most 9 x 0.95 x 0.05 (perfect
    # correlation), the 9 cells and the seeds are independent. So the share covered has sd at
    # most sqrt(9 x 0.0475 x 900) / 2700 = 0.0073 around the true coverage; Jeffreys'
    # interval at n ~ 180 covers 95% to within 0.01. Bounds: 0.95 +- (4 sd + 0.01).
    profile = load_profile(TRUE)
    truth = np.array([profile.table(lvl) for lvl in profile.levels])
    covered = []
    for seed in range(100):
        counts = _counts(profile, 3_000, seed)
        interval = credible(counts.responses, 0.5)
        covered.append((interval[..., 0] <= truth) & (truth <= interval[..., 1]))
    share = float(np.mean(covered))
    assert 0.95 - 0.04 < share < 0.95 + 0.04, share


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_for_large_n_the_fitted_recommendation_is_the_true_one(seed):
    # N = 100,000 one-step sessions: about 6,000 answered follow-ups a cell; the estimated
    # Q of [1.0, D] has sd about 0.023, a difference of two about 0.03, against the smallest
    # gap between the best difficulty and the next of this user, 0.128 (low engagement, E
    # against M): more than 4 sd.
    profile, settings_ = load_profile(TRUE), Settings()
    fitted = fit_counts(_counts(profile, 100_000, seed))
    levels = fitted.levels
    assert levels == profile.levels
    data = _profile_data(rounded_rates(fitted.fitted), levels)
    report = check_data(data, Positions(), "fit.yaml")
    assert not report.errors
    best = [s.optimal for s in solve(report.profile, settings_)]
    assert best == [s.optimal for s in solve(profile, settings_)]


# ---- a log that breaks the rules by chance ------------------------------------------------

CHANCE = [  # high engagement, 5 follow-ups per difficulty: relevant 2, 4, 1 of 5
    *[("relevant" if i < 2 else "none", "easy") for i in range(5)],
    *[("relevant" if i < 4 else "irrelevant", "moderate") for i in range(5)],
    *[("relevant" if i < 1 else "none", "difficult") for i in range(5)],
]


def _chance_log(tmp_path):
    path = tmp_path / "chance.csv"
    lines = [",".join(COLUMNS)] + [f"k,{i + 1},1,high,1.0,{d},true,{r}"
                                   for i, (r, d) in enumerate(CHANCE)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_log_that_breaks_the_rules_by_chance_is_fitted_to_one_that_keeps_them(tmp_path):
    path = _chance_log(tmp_path)
    result = fit_log(path, name="k", cognition="moderate", settings=Settings())
    fit = result.fit
    assert [(c.rule, OUTCOMES[c.k], fit.cell(c.small)) for c, _ in fit.broken] == [
        ("difficulty-order", "relevant", ("high", "moderate")),
        ("difficulty-order", "none", ("high", "easy"))]
    assert math.isclose(fit.broken[0][1], 0.4)  # 4/5 - 2/5
    assert not violated(fit.fitted.reshape(-1, 3), constraints(1), tol=1e-9)
    assert {(lvl, d) for lvl, d, *_ in fit.moved()} == {("high", "easy"), ("high", "moderate")}
    assert fit.thin() == [("high", "easy"), ("high", "moderate"), ("high", "difficult")]
    assert ((fit.fitted > 0) & (fit.fitted < 1)).all()
    # By hand: a cell's likelihood factorises into none against a response (nu), and
    # relevant against irrelevant given a response. Pooling easy and moderate in nu alone,
    # nu = (3.5 + 0.5) / 13 = 4/13, and splitting each cell's 9/13 as its own responses
    # (easy 2.5 : 0.5, moderate 4.5 : 1.5) keeps relevant falling (0.577 > 0.519): that
    # feasible point is the relaxation's optimum, hence the fit.
    assert np.allclose(fit.fitted[0, :2], [[9 / 13 * 5 / 6, 9 / 13 / 6, 4 / 13],
                                           [9 / 13 * 3 / 4, 9 / 13 / 4, 4 / 13]], atol=1e-5)
    assert np.allclose(fit.fitted[0, 2], fit.smoothed[0, 2], atol=1e-5)
    assert result.profile.levels == ("high",)


def test_the_report_says_what_broke_and_what_moved(run, tmp_path):
    path = _chance_log(tmp_path)
    out = tmp_path / "k.yaml"
    result = run("fit", path, "--name", "k", "--cognition", "moderate", "--out", out)
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    assert ("high engagement: the relevant rate of moderate questions is 0.400 above easy's "
            "[difficulty-order]") in text
    assert "the constraint moved (from the unconstrained estimate):" in text
    assert "high easy relevant: 0.385 -> 0.577 (+0.192)" in text
    assert "high moderate none: 0.077 -> 0.308 (+0.231)" in text
    assert "thin cells" in text and "high easy; high moderate; high difficult" in text
    assert "the fitted profile's optimal follow-up: high engagement [1.0, " in text
    assert run("validate", out).exit_code == 0
    document = json.loads(run("fit", path, "--name", "k", "--cognition", "moderate", "--out",
                              out, "--force", "--json").stdout)
    assert [b["rule"] for b in document["broken"]] == ["difficulty-order"] * 2
    assert document["cells"][0]["counts"] == {"relevant": 2, "irrelevant": 0, "none": 3}
    assert document["interval"].startswith("equal-tailed, of the Dirichlet posterior before")


# ---- the written profile -----------------------------------------------------------------


def test_the_written_profile_validates_and_records_its_provenance(run, tmp_path):
    log = tmp_path / "sessions.csv"
    assert run("simulate", "users/sessions/moderate-sessions.yaml", "--sessions", "60",
               "--out", log).exit_code == 0
    out = tmp_path / "fitted.yaml"
    result = run("fit", log, "--name", "mrs-k", "--cognition", "moderate", "--out", out,
                 "--prior", "1")
    assert result.exit_code == 0, result.output
    assert run("validate", out).exit_code == 0
    profile = load_profile(out)
    prov = profile.provenance
    assert (prov.log, prov.prior, prov.pwdsim) == ("sessions.csv", 1, "0.1.0")
    assert prov.sha256 == hashlib.sha256(log.read_bytes()).hexdigest()
    from pwdsim.data.logs import read_log

    counts = count_rows(read_log(log, Settings().rates).rows())
    for e, lvl in enumerate(ENGAGEMENT_LEVELS):
        for j, d in enumerate(DIFFICULTIES):
            assert [prov.counts[lvl][d][o] for o in OUTCOMES] == list(counts.responses[e, j])
    assert profile.dynamics is not None and profile.dynamics.turns == 20
    assert "# n=" in out.read_text()


def test_a_log_without_engagement_is_fitted_by_em_with_the_caveat(run, tmp_path):
    log = tmp_path / "hidden.csv"
    rows = [r._replace(engagement=None) for r in simulate_log(load_profile(TRUE), Settings(), 300)]
    log.write_text(log_text(rows))
    out = tmp_path / "k.yaml"
    result = run("fit", log, "--name", "k", "--cognition", "moderate", "--out", out)
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    assert "fitted by EM over the hidden level" in text
    assert "not identified by the data alone" in text and "too narrow" in text
    assert run("validate", out).exit_code == 0
    counts = load_profile(out).provenance.counts
    total = sum(v for lvl in counts.values() for d in lvl.values() for v in d.values())
    assert math.isclose(total, sum(r.followed_up for r in rows), rel_tol=1e-9)
    assert any(isinstance(v, float) and not v.is_integer()
               for lvl in counts.values() for d in lvl.values() for v in d.values())


def _session_turns(n: int, blank_every: int):
    from pwdsim.data.hidden import turns_of

    rows = list(simulate_log(load_profile("users/sessions/moderate-sessions.yaml"),
                             Settings(seed=3), n))
    if blank_every:
        rows = [r._replace(engagement=None) if i % blank_every else r
                for i, r in enumerate(rows)]
    return rows, turns_of(iter(rows))


def test_em_on_an_annotated_log_is_the_counting_fit():
    # Every level known: the E-step's expected counts are the counts, exactly, and one
    # M-step gives the annotated fit's numbers.
    from pwdsim.data.hidden import em

    rows, turns = _session_turns(30, 0)
    counts = count_rows(iter(rows))
    result = em(turns, counts.levels, 0.5)
    assert np.allclose(result.responses, counts.responses)
    assert np.allclose(result.start, counts.start)
    assert np.allclose(result.transitions, counts.transitions)
    assert np.allclose(result.p, fit_counts(counts).fitted, atol=1e-5)
    # the start and the dynamics rows are the posterior means of the counts (prior 0.5 each),
    # the no-follow-up row pooled over the difficulties (nothing was asked)
    index = [ENGAGEMENT_LEVELS.index(lvl) for lvl in counts.levels]
    start = counts.start[index]
    assert np.allclose(result.pi, (start + 0.5) / (start + 0.5).sum(), rtol=0, atol=1e-12)
    pooled = counts.transitions[np.ix_(index, [0], range(3), index)][:, 0].sum(axis=1)
    for j in range(3):
        assert np.allclose(result.dynamics[:, 0, j],
                           (pooled + 0.5) / (pooled + 0.5).sum(axis=-1, keepdims=True),
                           rtol=0, atol=1e-12)


def test_em_never_lowers_the_objective():
    from pwdsim.data.hidden import em

    _, turns = _session_turns(30, 2)  # every other turn's engagement blank
    objective = np.array(em(turns, ENGAGEMENT_LEVELS, 0.5).objective)
    assert len(objective) > 3
    # Each step maximises the expected complete-data objective (a GEM step); the cvxpy
    # M-step is exact to about 1e-6 of the total weight (~600 here), hence the slack.
    assert (np.diff(objective) >= -1e-6 * 600).all()


def test_without_cvxpy_the_fallback_fits_and_says_so(monkeypatch, tmp_path):
    import sys

    monkeypatch.setitem(sys.modules, "cvxpy", None)  # import cvxpy now raises ImportError
    result = fit_log(_chance_log(tmp_path), name="k", cognition="moderate", settings=Settings())
    assert result.fit.solver == "scipy"
    from pwdsim.errors import DependencyError

    with pytest.raises(DependencyError, match=r"the 'fit' extra: pip install"):
        restricted_mle(np.array([[1.0, 1, 1], [2, 1, 1], [1, 1, 1]]), constraints(1),
                       solver="cvxpy")


def test_a_bad_prior_or_cognition_is_an_error(run, tmp_path):
    log = _chance_log(tmp_path)
    bad = run("fit", log, "--name", "k", "--cognition", "mild", "--out", tmp_path / "a.yaml")
    assert bad.exit_code == 1 and "--cognition 'mild' is not one of" in bad.stderr
    bad = run("fit", log, "--name", "k", "--cognition", "mci", "--prior", "-1", "--out",
              tmp_path / "a.yaml")
    assert bad.exit_code == 1 and "--prior must be a non-negative number" in bad.stderr
    assert not (tmp_path / "a.yaml").exists()


def test_a_simulated_log_round_trips_through_the_text(tmp_path):
    profile = load_profile(TRUE)
    rows = list(simulate_log(profile, Settings(seed=4), 500))
    path = tmp_path / "log.csv"
    path.write_text(log_text(rows))
    from pwdsim.data.logs import read_log

    assert np.array_equal(count_rows(read_log(path, Settings().rates).rows()).responses,
                          count_rows(iter(rows)).responses)


def test_em_over_one_level_puts_every_follow_up_there():
    # One level annotated, the rest blank: every turn is that level, and EM's expected counts
    # are all the follow-ups' counts (an exact case: the chain has one state).
    from pwdsim.data.hidden import em

    rows, _ = _session_turns(10, 0)
    rows = [r._replace(engagement="high" if i == 0 else None) for i, r in enumerate(rows)]
    from pwdsim.data.hidden import turns_of

    result = em(turns_of(iter(rows)), ("high",), 0.5)
    pooled = count_rows(iter([r._replace(engagement="high") for r in rows])).responses[0]
    assert np.allclose(result.responses[0], pooled) and len(result.objective) == 2
