"""The compiled enumeration of memoryless policies (``best_memoryless_compiled``), which
values a caregiver profile's 13^6 last-outcome policies for ``pwdsim solve``: checked against
the plain enumerations (every policy valued by ``policy_value``; ``best_memoryless``'s numpy
enumeration)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.profiles.check import check_text
from pwdsim.sim.exact.memoryless import best_memoryless, best_memoryless_compiled, policy_value
from pwdsim.sim.exact.oracle import session_references
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.settings import Settings

TEXT = (ROOT / "users" / "sessions" / "moderate-caregiver.yaml").read_text(encoding="utf-8")


#: A caregiver worth calling (free, always comes, the person highly engaged after): the best
#: rule calls, so the action after CG matters.
FREE_CALL = (TEXT.replace("cost: 1.5 ", "cost: 0 ").replace("comes: 0.9 ", "comes: 1 ")
             .replace("after: {high: 0.6, medium: 0.4}", "after: {high: 1}"))


@pytest.mark.parametrize("turns, gamma, text", [(3, 1.0, TEXT), (4, 0.8, TEXT),
                                                (6, 1.0, FREE_CALL), (7, 0.95, FREE_CALL)],
                         ids=["3-turns", "4-turns-discounted", "free-call-6", "free-call-7"])
def test_on_a_small_caregiver_model_it_is_the_best_of_every_policy(turns, gamma, text):
    """Rest, ask easy or call (3 actions), six observations: all 3^6 = 729 policies valued
    one by one."""
    report = check_text(text.replace("turns: 20", f"turns: {turns}"), "p.yaml")
    assert not report.errors
    session = compile_session(report.profile, Settings(rates=(0.1, 1.0), difficulties=("easy",),
                                                       gamma=gamma))
    assert session.n_actions == 3 and session.n_outcomes == 6
    every = np.array(list(itertools.product(range(3), repeat=6)))  # the last varies fastest
    values = policy_value(session, every)
    best, tails = best_memoryless_compiled(session, tails=True)
    # every continuation's value with its best first action: every policy checked
    np.testing.assert_allclose(tails, values.reshape(3, -1).max(axis=0), rtol=0, atol=1e-12)
    assert best.count == 729
    assert best.value == pytest.approx(values.max(), abs=1e-12)
    assert policy_value(session, best.policy[None])[0] == pytest.approx(best.value, abs=1e-12)
    assert (best.policy == best_memoryless(session).policy).all()
    if text is FREE_CALL:
        assert 2 in best.policy[1:5]  # it calls, so CG is reached and its action counts


@pytest.mark.parametrize("name", ["moderate-sessions", "moderate-caregiver"])
def test_it_agrees_with_the_numpy_enumeration_on_the_shipped_profiles(name):
    session, _ = session_references(pwdsim.load_profile(name), Settings())
    compiled, plain = best_memoryless_compiled(session), best_memoryless(session)
    assert compiled.value == pytest.approx(plain.value, abs=1e-12)
    assert (compiled.policy == plain.policy).all() and compiled.count == plain.count


def test_solve_reports_the_best_last_outcome_robot_of_a_caregiver_profile():
    from pwdsim.report.sessions import session_json
    from pwdsim.sim.exact.oracle import hidden_references

    session, refs = session_references(pwdsim.load_profile("moderate-caregiver"), Settings())
    hidden = hidden_references(session)
    rule = session_json(session, refs, hidden)["last_outcome"]
    assert [p["observation"] for p in rule["policy"]] == ["Q", "NF", "RR", "IR", "NR", "CG"]
    assert rule["policies_valued"] == 13**6
    assert rule["value"] <= hidden.solution.lower + 1e-9
