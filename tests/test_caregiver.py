"""The caregiver call and the safety limits (docs/caregiver.md).

Every exact number is checked against an independent computation: the visible LP against
every deterministic policy of a three-turn model and the best mixture of them (an LP over
policies, not over occupations); the hidden interval against the sequence-form LP over the
whole history tree of two- and three-turn models (every randomised history-dependent
policy); the call rule against a sum over every path; the validator's least low turns
against an LP of the same chain.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from conftest import ROOT, examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import pwdsim
from pwdsim.profiles.caregiver import least_low_turns, level_chains
from pwdsim.profiles.check import check_text
from pwdsim.sim.exact.call_rule import value_rule
from pwdsim.sim.exact.constrained import (
    LevelModel,
    constrained_plan,
    evaluate,
    least,
    level_model,
)
from pwdsim.sim.exact.constrained_hidden import pomdp_costs, solve_constrained_hidden
from pwdsim.sim.exact.oracle import references
from pwdsim.sim.model.caregiver import VISIT
from pwdsim.sim.model.pomdp import from_session
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.settings import Settings

SHIPPED = ROOT / "users" / "sessions" / "moderate-caregiver.yaml"
TEXT = SHIPPED.read_text(encoding="utf-8")
PLAIN = (ROOT / "users" / "sessions" / "moderate-sessions.yaml").read_text(encoding="utf-8")
MODERATE = (ROOT / "users" / "moderate.yaml").read_text(encoding="utf-8")
SECTIONS = TEXT[TEXT.index("caregiver:\n"):]
#: A small action set for the brute-force checks: rest or ask an easy question, or call.
SMALL = Settings(rates=(0.1, 1.0), difficulties=("easy",))


def _profile(text: str):
    report = check_text(text, "p.yaml")
    assert not report.errors, [d.format() for d in report.errors]
    return report.profile


def _turns(n: int, text: str = TEXT) -> str:
    return text.replace("turns: 20", f"turns: {n}")


def _where(text: str, needle: str) -> str:
    """``:LINE:COL:`` of the start of the last ``needle`` in ``text``."""
    at = text.rindex(needle)
    line = text.count("\n", 0, at) + 1
    col = at - (text.rfind("\n", 0, at) + 1) + 1
    return f":{line}:{col}:"


# ---- the format -----------------------------------------------------------------------------


def test_the_shipped_profile_validates_strictly(run):
    result = run("validate", SHIPPED, "--strict")
    assert result.exit_code == 0, result.stderr
    profile = pwdsim.load_profile(SHIPPED)
    assert profile.caregiver.comes == 0.9 and profile.safety.low_turns == 3
    assert "illustrative" in profile.caregiver.source


NO_FOLLOW_UP_BY_DIFFICULTY = """      no_follow_up:
        easy:      {high: 0.9, medium: 0.1}
        moderate:  {high: 0.9, medium: 0.1}
        difficult: {high: 0.8, medium: 0.2}"""


@pytest.mark.parametrize("make, needle, fragment", [
    (lambda: MODERATE + SECTIONS, "caregiver:", "a caregiver section needs sessions"),
    (lambda: MODERATE + SECTIONS[SECTIONS.index("safety:"):], "safety:",
     "a safety section needs sessions"),
    (lambda: TEXT.replace("comes: 0.9", "comes: 1.5"), "1.5", "it must be at most 1"),
    (lambda: TEXT.replace("comes: 0.9", "comes: 90%"), "90%", "write 0.9 for 90%"),
    (lambda: TEXT.replace("cost: 1.5", "cost: lots"), "lots", "expected a number"),
    (lambda: TEXT.replace("cost: 1.5", "cost: -1"), "-1", "it must be at least 0"),
    (lambda: TEXT.replace("  comes: 0.9", "  come: 0.9"), "come:", "did you mean 'comes'"),
    (lambda: TEXT.replace("after: {high: 0.6, medium: 0.4}", "after: {high: 0.6, medium: 0.3}"),
     "{high: 0.6, medium: 0.3}", "sum to 0.9, not 1"),
    (lambda: TEXT.replace("  after: {high: 0.6, medium: 0.4}", ""), "caregiver:",
     "missing required key 'after'"),
    (lambda: TEXT.replace("      no_follow_up: {high: 0.9, medium: 0.1}",
                          NO_FOLLOW_UP_BY_DIFFICULTY).replace(
        "  otherwise: {medium: 0.5, low: 0.5}  # the engagement after a call nobody answered\n",
        ""), "caregiver:", "the no_follow_up row of high depends on the difficulty"),
    (lambda: PLAIN + SECTIONS[SECTIONS.index("safety:"):] + "  calls: 1\n", "calls:",
     "there is no caregiver to call"),
    (lambda: TEXT.replace("low_turns: 3 ", "low_turns: 0.1 "), "low_turns:",
     "even a robot that sees engagement has at least 0.375"),
    (lambda: TEXT.replace("low_turns: 3 ", "low_turns: 0.5 ") + "  calls: 0\n", "low_turns:",
     "and at most 0 calls"),
    (lambda: TEXT.replace("low_turns: 3 ", "low_turns: yes "), "yes",
     "expected a number, found the text 'yes'"),
    (lambda: TEXT + "  calls: -2\n", "-2", "it must be at least 0"),
])
def test_every_caregiver_and_safety_mistake_is_an_error_at_its_line(run, write, make, needle,
                                                                     fragment):
    text = make()
    path = write(text, "bad.yaml")
    result = run("validate", path)
    assert result.exit_code == 1
    where = _where(text, needle)
    lines = [line for line in result.stderr.splitlines() if ": error: " in line]
    assert any(line.startswith(f"{path}{where}") and fragment in line for line in lines), (
        where, lines)


def test_the_validators_least_low_turns_is_the_lp_of_its_chain():
    """The Lagrangian dual (a ternary search over the calls' multiplier) against an LP over
    occupations of the same chain (rest or ask each difficulty, or call): equal."""
    for calls in (None, 0.0, 0.3, 1.0):
        text = TEXT if calls is None else TEXT + f"  calls: {calls}\n"
        text = text.replace("low_turns: 3 ", "low_turns: 20 ")
        profile = _profile(text)
        chains, call = level_chains(profile)
        n_e = len(profile.levels)
        model = LevelModel(chains.transpose(1, 0, 2), np.zeros((n_e, len(call))),
                           np.array(profile.dynamics.start.vector(profile.levels)),
                           {"low_turns": np.repeat(np.eye(n_e)[-1][:, None], len(call), axis=1),
                            "calls": np.repeat(call[None], n_e, axis=0)},
                           20, 1.0, profile.levels, tuple(range(len(call))))
        limits = {} if calls is None else {"calls": calls}
        assert least_low_turns(profile) == pytest.approx(least(model, "low_turns", limits),
                                                         abs=1e-7)


# ---- the compiled model ---------------------------------------------------------------------


def test_the_call_is_a_13th_action_and_leaves_the_follow_ups_bit_for_bit():
    profile = pwdsim.load_profile(SHIPPED)
    plain = pwdsim.load_profile("moderate-sessions")
    settings = Settings()
    care, base = compile_session(profile, settings), compile_session(plain, settings)
    assert care.n_actions == 13 and care.model.action_label(12) == "call"
    assert care.observations == ("Q", "NF", "RR", "IR", "NR", "CG")
    n_e = len(care.levels)
    old = (np.arange(n_e)[:, None] * 5 + np.arange(5)).ravel()
    new = (np.arange(n_e)[:, None] * 6 + np.arange(5)).ravel()
    assert np.array_equal(care.transition[0][np.ix_(new, range(12), new)],
                          base.transition[0][np.ix_(old, range(12), old)])
    assert np.array_equal(care.reward[np.ix_(new, range(12), new)],
                          base.reward[np.ix_(old, range(12), old)])
    assert (care.transition[0][:, :12][..., np.arange(n_e) * 6 + VISIT] == 0).all()
    # from every state, a visit's included, a follow-up is rewarded by its outcome alone
    assert all(np.array_equal(care.reward[s], care.reward[0]) for s in range(care.n_states))
    # the call: a visit 9 times in 10 (then after: high 0.6, medium 0.4), else otherwise
    for s in range(care.n_states):
        row = care.transition[0][s, 12].reshape(n_e, 6)
        assert row[:, VISIT] == pytest.approx([0.54, 0.36, 0.0])
        assert row[:, 1] == pytest.approx([0.0, 0.05, 0.05])
    assert (care.reward[:, 12] == -1.5).all()


def test_a_call_never_worth_it_leaves_the_oracle_as_without_a_caregiver():
    profile = _profile(TEXT.replace("cost: 1.5", "cost: 1000"))
    settings = Settings()
    care = references(compile_session(profile, settings))
    plain = references(compile_session(pwdsim.load_profile("moderate-sessions"), settings))
    assert care.oracle_value == pytest.approx(plain.oracle_value, abs=1e-12)
    assert (care.oracle_policy == plain.oracle_policy).all()


# ---- the constrained optimum with engagement visible ----------------------------------------


def _small(turns: int, text: str = TEXT):
    return compile_session(_profile(_turns(turns, text)), SMALL)


def _every_markov_policy(session):
    """Every deterministic policy of (turn, level) -> action of a small session, valued
    exactly by backward induction over its true states: (values, low turns, calls), (B,)."""
    n_e, n_o, n_a, t_ = len(session.levels), session.n_outcomes, session.n_actions, session.turns
    p, r = session.transition[0], session.reward
    er = (p * r).sum(axis=2)
    level = np.arange(session.n_states) // n_o
    low = (level == n_e - 1).astype(float)
    call = np.array([1.0 if a == session.actions[-1] else 0.0 for a in session.actions])
    policies = np.array(list(itertools.product(range(n_a), repeat=t_ * n_e))).reshape(-1, t_, n_e)
    b = len(policies)
    v, lows, calls = (np.zeros((b, session.n_states)) for _ in range(3))
    rows = np.arange(session.n_states)
    for t in range(t_ - 1, -1, -1):
        a = policies[:, t, level]  # (B, S)
        step = p[rows[None], a]  # (B, S, S)
        v = er[rows[None], a] + session.gamma * np.einsum("bst,bt->bs", step, v)
        lows = low[None] + np.einsum("bst,bt->bs", step, lows)
        calls = call[a] + np.einsum("bst,bt->bs", step, calls)
    return v @ session.start, lows @ session.start, calls @ session.start


def _best_mixture(values, counts: dict, limits: dict) -> float:
    """The best mixture of policies keeping ``limits``: an LP over the policies' weights."""
    names = list(limits)
    result = linprog(-values, A_ub=np.array([counts[n] for n in names]),
                     b_ub=[limits[n] for n in names], A_eq=np.ones((1, len(values))), b_eq=[1.0],
                     bounds=(0, None), method="highs")
    assert result.status == 0
    return -result.fun


@pytest.mark.parametrize("limits, gamma", [({"low_turns": 0.6}, 1.0), ({"low_turns": 0.9}, 1.0),
                                           ({"low_turns": 0.7, "calls": 0.2}, 1.0),
                                           ({"calls": 0.1}, 1.0), ({"low_turns": 0.7}, 0.8)])
def test_the_visible_lp_equals_the_best_mixture_of_every_deterministic_policy(limits, gamma):
    """With gamma below 1 the return is discounted and the counts are not."""
    session = compile_session(_profile(_turns(3)), SMALL.model_copy(update={"gamma": gamma}))
    values, lows, calls = _every_markov_policy(session)
    assert len(values) == 3 ** 9
    counts = {"low_turns": lows, "calls": calls}
    plan = constrained_plan(level_model(session), limits)
    assert plan.value == pytest.approx(_best_mixture(values, counts, limits), abs=1e-9)
    for name, limit in limits.items():
        assert plan.expected[name] <= limit + 1e-9
    assert len(plan.randomised) <= len(plan.active)
    value, expected, _ = evaluate(level_model(session), plan.policy)
    assert value == pytest.approx(plan.value, abs=1e-12)


def test_the_visible_lp_is_the_oracle_when_the_limit_is_slack():
    profile = pwdsim.load_profile(SHIPPED)
    session = compile_session(profile, Settings())
    free = constrained_plan(level_model(session), {})
    plan = constrained_plan(level_model(session), {"low_turns": free.expected["low_turns"] + 1})
    assert plan.value == pytest.approx(references(session).oracle_value, abs=1e-9)
    assert plan.multipliers["low_turns"] == 0 and plan.randomised == []


def test_the_multiplier_is_what_one_more_allowed_low_turn_is_worth():
    """The LP's value is piecewise linear in the limit; its dual is the slope of the piece."""
    model = level_model(compile_session(pwdsim.load_profile(SHIPPED), Settings()))
    plan = constrained_plan(model, {"low_turns": 3.0})
    h = 1e-4
    up = constrained_plan(model, {"low_turns": 3.0 + h}).value
    down = constrained_plan(model, {"low_turns": 3.0 - h}).value
    assert plan.multipliers["low_turns"] == pytest.approx((up - down) / (2 * h), rel=1e-5)
    assert plan.expected["low_turns"] == pytest.approx(3.0, abs=1e-9)


def test_an_infeasible_limit_says_the_least_possible(run, write):
    from pwdsim.errors import SettingsError

    model = level_model(compile_session(pwdsim.load_profile(SHIPPED), Settings()))
    with pytest.raises(SettingsError, match=r"at least 0\.470"):
        constrained_plan(model, {"low_turns": 0.4})


# ---- the constrained optimum with engagement hidden -----------------------------------------


def sequence_form_value(pomdp, limits: dict) -> float:
    """The constrained optimum over every randomised history-dependent policy, exactly: an LP
    over the realisation weights x(h, a) of the history tree (each history h an unnormalised
    joint P(level, outcomes so far | actions)), with sum_a x(root, a) = 1 and, for a history
    h reached by (h', a', o), sum_a x(h, a) = x(h', a'). Independent of the belief solver."""
    n_a = pomdp.reward.shape[1]
    costs = pomdp_costs(pomdp)
    nodes = [(0, pomdp.start.copy(), None)]  # (depth, joint, parent variable)
    frontier = [0]
    for depth in range(1, pomdp.horizon):
        nxt = []
        for i in frontier:
            _, joint, _ = nodes[i]
            for a in range(n_a):
                for o in range(pomdp.kernel.shape[2]):
                    child = joint @ pomdp.kernel[:, a, o, :]
                    if child.sum() > 1e-15:
                        nodes.append((depth, child, i * n_a + a))
                        nxt.append(len(nodes) - 1)
        frontier = nxt
    n = len(nodes) * n_a
    objective = np.zeros(n)
    counts = {name: np.zeros(n) for name in limits}
    a_eq = np.zeros((len(nodes), n))
    b_eq = np.zeros(len(nodes))
    for i, (depth, joint, parent) in enumerate(nodes):
        cols = slice(i * n_a, (i + 1) * n_a)
        objective[cols] = pomdp.gamma ** depth * (joint @ pomdp.reward)
        for name in limits:
            counts[name][cols] = joint @ costs[name]
        a_eq[i, cols] = 1.0
        if parent is None:
            b_eq[i] = 1.0
        else:
            a_eq[i, parent] = -1.0
    result = linprog(-objective, A_ub=np.array([counts[k] for k in limits]) if limits else None,
                     b_ub=[limits[k] for k in limits] if limits else None, A_eq=a_eq, b_eq=b_eq,
                     bounds=(0, None), method="highs")
    assert result.status == 0
    return -result.fun


@pytest.mark.parametrize("turns, settings, limits", [
    (2, Settings(), {"low_turns": 0.5}),
    (2, Settings(), {"low_turns": 0.55, "calls": 0.3}),
    (3, SMALL, {"low_turns": 0.8}),
    (3, SMALL, {"low_turns": 0.7, "calls": 0.4}),
    (3, SMALL.model_copy(update={"gamma": 0.8}), {"low_turns": 0.8}),
])
def test_the_hidden_interval_holds_the_exhaustive_constrained_value(turns, settings, limits):
    pomdp = from_session(compile_session(_profile(_turns(turns)), settings))
    exact = sequence_form_value(pomdp, limits)
    found = solve_constrained_hidden(pomdp, limits)
    assert found.feasible
    assert found.lower - 1e-9 <= exact <= found.upper + 1e-9, (found.lower, exact, found.upper)
    for name, limit in limits.items():
        assert found.counts[name] <= limit + 1e-9
    assert found.lower == pytest.approx(sum(w * p.value for w, p in
                                            zip(found.mixture, found.plans, strict=True)))


def test_a_blind_robot_that_cannot_keep_the_limit_is_told_apart():
    pomdp = from_session(compile_session(_profile(_turns(3)), SMALL))
    from pwdsim.sim.model.pomdp import Pomdp

    least_blind = -sequence_form_value(
        Pomdp(pomdp.kernel, -pomdp_costs(pomdp)["low_turns"], pomdp.start, pomdp.horizon, 1.0,
              pomdp.states, pomdp.actions, pomdp.observations), {})
    found = solve_constrained_hidden(pomdp, {"low_turns": least_blind - 0.05})
    assert not found.feasible and found.lower is None and found.upper is None
    lo, hi = found.least
    assert lo - 1e-9 <= least_blind <= hi + 1e-9


# ---- the care home's rule -------------------------------------------------------------------


def test_the_call_rule_equals_a_sum_over_every_path():
    session = compile_session(_profile(_turns(3)), Settings())
    base = np.array([10, 10, 10, 10, 0])  # [1.0, M] after Q, NF, RR, IR; [0.1, E] after NR
    p, r, n_o = session.transition[0], session.reward, session.n_outcomes
    for k in (1, 2):
        total = low = calls = 0.0
        for s0 in np.flatnonzero(session.start):
            stack = [(s0, 0, 0, session.start[s0], 0.0, 0.0, 0.0)]
            while stack:
                s, t, count, prob, ret, lows, made = stack.pop()
                if t == session.turns:
                    total, low, calls = total + prob * ret, low + prob * lows, calls + prob * made
                    continue
                o = s % n_o
                a = 12 if count >= k else base[0 if o == VISIT else o]
                for s2 in np.flatnonzero(p[s, a]):
                    nxt = min(count + 1, k) if s2 % n_o == 4 else 0
                    stack.append((s2, t + 1, nxt, prob * p[s, a, s2], ret + r[s, a, s2],
                                  lows + (s // n_o == 2), made + (a == 12)))
        rule = value_rule(session, base, k)
        assert (rule.value, rule.low_turns, rule.calls) == pytest.approx((total, low, calls),
                                                                         abs=1e-12)


# ---- the command line -----------------------------------------------------------------------


def test_solve_reports_the_safety_document_and_the_price_in_words(run):
    result = run("solve", SHIPPED, "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)["safety"]
    assert doc["limit"] == {"low_turns": 3.0}
    oracle, hidden = doc["oracle"], doc["hidden"]
    assert oracle["low_turns"] == pytest.approx(3.0) and oracle["multiplier"] > 0
    assert hidden["lower"] <= hidden["upper"]
    assert hidden["upper"] - hidden["lower"] <= 0.005 * abs(hidden["value"])
    assert hidden["low_turns"] <= 3.0 + 1e-9 and hidden["multiplier"] >= 0
    assert hidden["value"] <= oracle["value"] + 1e-9
    assert doc["unconstrained"]["oracle"]["value"] >= oracle["value"]
    assert [rule["k"] for rule in doc["rules"]] == [1, 2, 3]
    assert len(oracle["randomised"]) <= 1
    text = run("solve", SHIPPED)
    assert "keeping moderate-caregiver to at most 3 low turns a session costs" in \
        text.stdout.replace("\n", " ")


def test_show_and_new_cover_both_sections(run, tmp_path):
    shown = run("show", SHIPPED)
    assert "calling the caregiver: costs 1.5 points" in shown.stdout.replace("\n", " ")
    doc = json.loads(run("show", SHIPPED, "--json").stdout)
    assert doc["safety"] == {"low_turns": 3} and doc["caregiver"]["comes"] == 0.9
    for base in ("moderate", "mci", str(SHIPPED)):
        out = tmp_path / f"new-{len(base)}.yaml"
        assert run("new", "mrs-k", "--caregiver", "--from", base, "--out", out).exit_code == 0
        assert run("validate", out, "--strict").exit_code == 0
        profile = pwdsim.load_profile(out)
        assert profile.caregiver is not None and profile.safety is not None


def test_the_upper_bound_is_weak_duality_at_the_multiplier_it_reports():
    """Every lambda >= 0 gives U(lambda) + lambda * L above the exact constrained value (weak
    duality), and the reported upper bound is that sum at the reported lambda, no less than
    the exact value and within 1% of the lower bound on this model."""
    from pwdsim.sim.exact.constrained_hidden import LagrangianSolver

    pomdp = from_session(compile_session(_profile(_turns(3)), SMALL))
    limits = {"low_turns": 0.8}
    exact = sequence_form_value(pomdp, limits)
    solver = LagrangianSolver(pomdp, ["low_turns"])
    for lam in (0.0, 0.5, 1.0, 2.0, 4.0, 8.0):
        assert solver.upper(np.array([lam])) + lam * 0.8 >= exact - 1e-9
    found = solve_constrained_hidden(pomdp, limits, solver=solver)
    lam = found.multipliers["low_turns"]
    assert lam > 0
    assert found.upper == pytest.approx(solver.upper(np.array([lam])) + lam * 0.8, abs=1e-12)
    assert found.upper - found.lower <= 0.01 * abs(exact)


def test_what_does_not_know_the_call_says_so(run, tmp_path):
    simulated = run("simulate", SHIPPED, "--sessions", "1", "--out", tmp_path / "log.csv")
    assert simulated.exit_code == 1 and "no column for a call" in simulated.stderr
    assert not (tmp_path / "log.csv").exists()


# ---- properties -----------------------------------------------------------------------------


@st.composite
def caregivers(draw):
    """A caregiver section over the three levels, in text: cost, chance, and the two rows."""
    def row():
        w = [draw(st.integers(0, 4)) for _ in range(3)]
        if sum(w) == 0:
            w[0] = 1
        cut = [round(x / sum(w), 6) for x in w]
        cut[0] = round(1 - cut[1] - cut[2], 6)
        return "{" + ", ".join(f"{lvl}: {p!r}" for lvl, p in
                               zip(("high", "medium", "low"), cut, strict=True)) + "}"

    cost = draw(st.sampled_from([0, 0.5, 1.5, 4]))
    comes = draw(st.sampled_from([0, 0.3, 0.9, 1]))
    otherwise = draw(st.booleans())
    text = (f"caregiver:\n  cost: {cost}\n  comes: {comes}\n  after: {row()}\n"
            + (f"  otherwise: {row()}\n" if otherwise else ""))
    return text, draw(st.floats(0.5, 8.0))


@settings(max_examples=examples(15), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(caregivers())
def test_any_caregiver_compiles_to_distributions_and_its_limits_order_the_optima(drawn):
    """Every row of the compiled model is a distribution; the LP under a limit it can keep is
    at most the oracle, and the validator's least (any rate) is at most the LP's least (the
    experiment's rates), which is at most the oracle's own low turns."""
    section, limit = drawn
    profile = _profile(_turns(6, PLAIN) + section)
    session = compile_session(profile, Settings())
    assert np.allclose(session.transition.sum(axis=3), 1.0, atol=1e-12)
    model = level_model(session)
    free = constrained_plan(model, {})
    assert free.value == pytest.approx(references(session).oracle_value, abs=1e-9)
    floor = least(model, "low_turns")
    assert least_low_turns(profile) <= floor + 1e-9 <= free.expected["low_turns"] + 2e-9
    bound = max(limit, floor + 1e-6)
    plan = constrained_plan(model, {"low_turns": bound})
    assert plan.value <= free.value + 1e-9
    assert plan.expected["low_turns"] <= bound + 1e-9
    assert len(plan.randomised) <= 1


def test_solve_refuses_a_limit_the_experiments_rates_cannot_keep(run, write):
    """0.4 passes the validator (any rate from 0 keeps 0.375) but not the paper's rates (0.470)."""
    path = write(TEXT.replace("low_turns: 3 ", "low_turns: 0.4 "), "tight.yaml")
    assert run("validate", path).exit_code == 0
    result = run("solve", path)
    assert result.exit_code == 1
    assert "the least expected number of low turns a session under the rest is 0.470" in \
        result.stderr.replace("\n", " ")


def test_a_safety_limit_without_a_caregiver_is_kept_by_resting(run, write):
    path = write(PLAIN + "safety:\n  low_turns: 5\n", "safe.yaml")
    result = run("solve", path, "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)["safety"]
    assert doc["rules"] == [] and doc["oracle"]["calls"] == 0
    assert doc["hidden"]["low_turns"] <= 5 + 1e-9 and doc["hidden"]["calls"] == 0
    assert doc["hidden"]["lower"] <= doc["hidden"]["upper"] <= doc["unconstrained"]["hidden"][
        "upper"] + 1e-9
    assert "calls the caregiver" not in run("solve", path).stdout
