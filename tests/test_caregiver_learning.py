"""Learning with a caregiver (docs/caregiver.md): the low turns counted while learning, the
shielded learner's guarantee, and the caregiver's advice.

Exact where the maths gives it: the uniform policy's expected low turns (and their variance)
by backward induction over the true states of the session model, the shield's expected low
turns by enumerating every path of a three-turn session; statistical checks use tolerances
derived from exact variances or from the range of the quantity (said in each docstring).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ROOT

from pwdsim.errors import SettingsError
from pwdsim.profiles.check import check_text
from pwdsim.sim.engine.replicas import KERNEL_METRICS, run_replica, run_replicas
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.exact.constrained import constrained_plan, level_model
from pwdsim.sim.experiment import session_model
from pwdsim.sim.jobs import advice_policy, make_job
from pwdsim.sim.settings import Settings
from pwdsim.sim.settings_file import load_settings, parse_advice

TEXT = (ROOT / "users" / "sessions" / "moderate-caregiver.yaml").read_text(encoding="utf-8")


def _profile(text: str = TEXT):
    report = check_text(text, "p.yaml")
    assert not report.errors, [d.format() for d in report.errors]
    return report.profile


def _small(turns: int = 3, limit: float = 0.5) -> str:
    return (TEXT.replace("turns: 20", f"turns: {turns}")
            .replace("low_turns: 3 ", f"low_turns: {limit} "))


def _session(settings: Settings, text: str = TEXT):
    session, _ = session_model(_profile(text), settings)
    return session


# --- the low turns counted while learning ----------------------------------------------------

def _uniform_low_turn_moments(session) -> tuple[float, float]:
    """The exact mean and variance of a session's low turns under the uniform policy, by
    backward induction over the true states: ``W1_t(s) = low(s) + (P W1_{t+1})(s)`` and
    ``W2_t(s) = low(s) + 2 low(s) (P W1_{t+1})(s) + (P W2_{t+1})(s)`` (low(s)^2 = low(s)),
    ``P`` the transition averaged over the actions (first session)."""
    p = session.transition[0].mean(axis=1)  # (S, S)
    low = (np.arange(session.n_states) // session.n_outcomes == len(session.levels) - 1)
    low = low.astype(float)
    w1 = np.zeros(session.n_states)
    w2 = np.zeros(session.n_states)
    for _ in range(session.turns):
        next1, next2 = p @ w1, p @ w2
        w1, w2 = low + next1, low + 2 * low * next1 + next2
    mean = float(session.start @ w1)
    return mean, float(session.start @ w2) - mean**2


@pytest.mark.parametrize("name_text", ["caregiver", "sessions"])
def test_the_low_turns_of_the_uniform_policy_are_the_exact_expectation(name_text):
    """The random learner plays uniformly; its per-epoch low turns averaged over 4 replicas x
    4 epochs x 2,500 sessions (n = 40,000) must be within 5 standard errors of the exact
    mean, the standard error computed from the exact variance (sqrt(var / n), about 0.018 on
    the caregiver profile): a false alarm has probability below 1e-6 (the mean of 40,000
    independent sessions is normal to within Berry-Esseen's bound, below 0.01 for a count in
    [0, 20]). Leaving out the first turn (0.2 low on average) moves the mean by 11 standard
    errors."""
    text = TEXT if name_text == "caregiver" else (
        ROOT / "users" / "sessions" / "moderate-sessions.yaml").read_text(encoding="utf-8")
    settings = Settings(agent="random", epochs=4, episodes_per_epoch=2500)
    session = _session(settings, text)
    mean, var = _uniform_low_turn_moments(session)
    job = make_job(session, settings)
    runs = [run_replica(job, replica_generator(0, k)) for k in range(4)]
    measured = np.mean([r.curves["low_turns"] for r in runs])
    n = 4 * 4 * 2500
    assert abs(measured - mean) < 5 * math.sqrt(var / n), (measured, mean)
    assert 1.0 < mean < session.turns  # a count, neither trivial nor everything


def test_one_step_models_count_no_low_turns():
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.model.mdp import compile_model

    settings = Settings(epochs=2, episodes_per_epoch=20)
    job = make_job(compile_model(load_profile("moderate"), "low", settings), settings)
    assert (run_replica(job, replica_generator(0, 0)).curves["low_turns"] == 0).all()


def test_compare_reports_the_low_turns_against_the_limit():
    from pwdsim.report.compare import compare_json
    from pwdsim.sim.compare import compare

    settings = Settings(seeds=3, epochs=2, episodes_per_epoch=20)
    result = compare([_profile()], settings, agents=["q-learning"], workers=1)
    (entry,) = compare_json(result)["rows"][0]["learners"]
    low = entry["low_turns"]
    assert low["limit"] == 3.0
    level = result.rows[0].results["q-learning"]
    per_epoch = level.curves["low_turns"].mean
    assert low["last"] == pytest.approx(per_epoch[-1])
    assert low["learning"] == pytest.approx(per_epoch.mean())  # equal epochs: mean of means
    assert low["worst_epoch"] == pytest.approx(per_epoch.max())
    assert low["learning_ci"][0] <= low["learning"] <= low["learning_ci"][1]


# --- the shield --------------------------------------------------------------------------------

def _exact_shielded_low_turns(session, params, flat0, choose, q) -> float:
    """The expected low turns of the shielded policy, by enumerating every path of the
    session: the true level, the outcome and the next level at each turn, the compiled
    ``shield`` deciding each action from the learner's ``choose(turn, history)`` and the
    compiled belief filter following each outcome (on a copy of the memory per branch)."""
    from pwdsim.sim.learners import shielded
    from pwdsim.sim.learners.belief import filter_belief
    from pwdsim.sim.model.pomdp import from_session

    pomdp = from_session(session, 0)
    kernel = pomdp.kernel  # (E, A, O, E)
    n_e = kernel.shape[0]

    def go(t, e, flat, history):
        low = 1.0 if e == n_e - 1 else 0.0
        if t == session.turns:
            return 0.0
        flat = flat.copy()
        o_seen = history[-1][1] + 1 if history else 0
        a = shielded.shield(flat, params, q, o_seen, choose(t, history))
        total = low
        for o in range(kernel.shape[2]):
            for f in range(n_e):
                pr = kernel[e, a, o, f]
                if pr > 0:
                    branch = flat.copy()
                    filter_belief(branch, params.kernel, params.belief, params.n_levels,
                                  params.n_actions, params.n_outcomes, a, o)
                    branch[shielded.TURN] += 1.0
                    total += pr * go(t + 1, f, branch, history + ((a, o),))
        return total

    expected = 0.0
    for e in range(n_e):
        if pomdp.start[e] > 0:
            flat = flat0.copy()
            shielded._start(flat, params)
            expected += pomdp.start[e] * go(0, e, flat, ())
    return expected


def test_the_shield_keeps_the_limit_exactly_whatever_the_learner_does():
    """On a three-turn session with at most 0.5 low turns: for each constant choice of the
    learner (the 12 follow-ups and the call) and for a choice that depends on the whole
    history, the exact expected low turns of the shielded policy are at most the limit;
    unshielded, asking difficult questions breaks it (so the shield is what keeps it)."""
    from pwdsim.sim.exact.constrained import evaluate
    from pwdsim.sim.learners import shielded

    settings = Settings(agent="shielded")
    session = _session(settings, _small(3, 0.5))
    params = shielded.params(settings, session)
    q, stats = shielded.memory(params, session)
    q = q + np.random.default_rng(0).random(q.shape)  # a learner with preferences
    flat0 = stats.reshape(-1)
    worst = 0.0
    choices = [lambda t, h, a=a: a for a in range(session.n_actions)]
    choices.append(lambda t, h: (7 * t + sum(a * 5 + o for a, o in h)) % 12)
    for choose in choices:
        low = _exact_shielded_low_turns(session, params, flat0, choose, q)
        assert low <= 0.5 + 1e-12
        worst = max(worst, low)
    model = level_model(session)
    hardest = np.zeros((3, len(session.levels), session.n_actions))
    hardest[..., 11] = 1.0  # [1.0, difficult] every turn
    assert evaluate(model, hardest)[1]["low_turns"] > 0.5
    assert worst > 0.4  # the shield lets the learner use most of the budget


def test_the_shielded_learner_keeps_the_limit_in_every_epoch_of_a_run():
    """Through the kernel, on the three-turn session: each epoch's mean low turns over 2
    replicas x 400 sessions must be at most 0.5 plus 5 standard errors, the standard error
    bounded by the count's range (0 to 3 turns: sd <= 1.5, Popoviciu) over sqrt(800)."""
    settings = Settings(agent="shielded", epochs=5, episodes_per_epoch=400)
    job = make_job(_session(settings, _small(3, 0.5)), settings)
    lows = np.array([run_replica(job, replica_generator(1, k)).curves["low_turns"]
                     for k in range(2)]).mean(axis=0)
    assert (lows <= 0.5 + 5 * 1.5 / math.sqrt(800)).all(), lows


def test_the_shield_refuses_a_limit_it_cannot_promise_and_a_profile_without_one():
    settings = Settings(agent="shielded")
    with pytest.raises(SettingsError, match="raise safety.low_turns to at least 0.300"):
        make_job(_session(settings, _small(3, 0.25)), settings)
    plain = (ROOT / "users" / "sessions" / "moderate-sessions.yaml").read_text(encoding="utf-8")
    with pytest.raises(SettingsError, match="has none"):
        make_job(_session(settings, plain), settings)


# --- advice -------------------------------------------------------------------------------------

def test_advice_at_rate_and_accuracy_one_plays_the_constrained_oracle():
    """With every turn advised and every suggestion the oracle's, the learner's trust is 1
    and it plays the suggestion: its actions do not depend on what it learns (two step sizes
    give the same returns and low turns, bit for bit), and its mean return and low turns are
    the constrained oracle's exact ones, within 5 standard errors (the return of a session
    lies in [-12, 60] and its low turns in [0, 20]: sd <= 36 and 10 by Popoviciu's bound,
    over sqrt(2 x 2 x 1,500))."""
    runs = []
    for alpha in (0.03, 0.5):
        settings = load_settings(agent="q-learning", epochs=2, episodes_per_epoch=1500,
                                 alpha=alpha, advice=parse_advice("1,1"))
        job = make_job(_session(settings), settings)
        runs.append([run_replica(job, replica_generator(3, k)) for k in range(2)])
    for a, b in zip(*runs, strict=True):
        for m in ("average_return", "low_turns", "choice_regret"):
            assert a.curves[m].tolist() == b.curves[m].tolist()
    session = _session(settings)
    plan = constrained_plan(level_model(session), session.limits)
    n = 2 * 2 * 1500
    ret = np.mean([r.curves["average_return"] for r in runs[0]])
    low = np.mean([r.curves["low_turns"] for r in runs[0]])
    assert abs(ret - plan.value) < 5 * 36 / math.sqrt(n)
    assert abs(low - plan.expected["low_turns"]) < 5 * 10 / math.sqrt(n)
    assert np.allclose(advice_policy(session), plan.policy)


def test_no_advice_and_a_rate_of_zero_draw_nothing_more():
    """A run without advice is the run it was before advice existed: the general kernel
    (SARSA) with ``advice`` unset equals, bit for bit, the same job with every advice
    scalar at 0 and a nonsense advice table (never read)."""
    settings = Settings(agent="sarsa", epochs=2, episodes_per_epoch=50)
    job = make_job(_session(settings), settings)
    from dataclasses import replace

    other = replace(job, tables=job.tables._replace(advice=np.full((2, 2, 2), 7.0)))
    a = run_replica(job, replica_generator(0, 5))
    b = run_replica(other, replica_generator(0, 5))
    for m in KERNEL_METRICS:
        assert a.curves[m].tolist() == b.curves[m].tolist()


@pytest.mark.parametrize("agent", ["q-learning", "sarsa", "shielded"])
def test_replica_k_depends_only_on_k_and_the_seed_with_advice(agent):
    settings = load_settings(agent=agent, epochs=2, episodes_per_epoch=30, seed=11,
                             advice=parse_advice("0.3,0.6"))
    job = make_job(_session(settings), settings)
    together = run_replicas(job, 0, 4)
    alone = run_replicas(job, 3, 4)
    for m in KERNEL_METRICS:
        assert together.curves[m][3].tolist() == alone.curves[m][0].tolist(), m


def test_advice_is_refused_where_it_cannot_be_used():
    settings = load_settings(agent="ucb1", advice=parse_advice("0.2,0.9"))
    with pytest.raises(SettingsError, match="ucb1 cannot use a caregiver's suggestions"):
        make_job(_session(settings), settings)
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.model.mdp import compile_model

    settings = load_settings(advice=parse_advice("0.2,0.9"))
    with pytest.raises(SettingsError, match="give a profile with sessions"):
        make_job(compile_model(load_profile("moderate"), "low", settings), settings)


@pytest.mark.parametrize("text,message", [
    ("0.2", "is not RATE,ACCURACY"),
    ("a,b", "is not RATE,ACCURACY"),
    ("0,0.9", "--advice"),
    ("0.2,1.5", "--advice"),
])
def test_bad_advice_options_are_named(text, message):
    with pytest.raises(SettingsError) as err:
        load_settings(advice=parse_advice(text))
    assert message in str(err.value) or any(message in p for p in err.value.problems)


def test_an_experiment_file_gives_advice_and_its_mistakes_have_a_line(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("epochs: 3\nadvice: {rate: 0.2, accuracy: 0.9}\n")
    assert load_settings(good).advice.rate == 0.2
    bad = tmp_path / "bad.yaml"
    bad.write_text("epochs: 3\nadvice:\n  rate: 0.2\n  accuracy: 2\n")
    with pytest.raises(SettingsError) as err:
        load_settings(bad)
    assert any("bad.yaml:4:" in p for p in err.value.problems), err.value.problems


def test_the_commands_take_advice_and_report_the_low_turns(run):
    import json

    result = run("compare", "moderate-caregiver", "--agent", "q-learning,shielded", "--seeds",
                 "2", "--epochs", "1", "--episodes-per-epoch", "10", "--advice", "0.2,0.9",
                 "--workers", "1", "--quiet", "--json")
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)["rows"]
    assert [e["low_turns"]["limit"] for e in rows[0]["learners"]] == [3.0, 3.0]
    bad = run("train", "moderate-caregiver", "--advice", "0.2;0.9", "--quiet")
    said = bad.stdout + bad.stderr
    assert bad.exit_code == 1 and "--advice" in said and "Traceback" not in said
    refused = run("train", "moderate-caregiver", "--agent", "ucb1", "--advice", "0.2,0.9",
                  "--seeds", "1", "--epochs", "1", "--quiet")
    assert refused.exit_code == 1
    assert "cannot use a caregiver's suggestions" in refused.stdout + refused.stderr
