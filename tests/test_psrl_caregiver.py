"""psrl-belief with the caregiver (docs/caregiver.md): its model of the call, and advice.

Exact where the maths gives it: the counts a session adds and the acting belief's filter are
checked against brute-force Bayes (every path of levels; the forward filter written here from
the drawn rows, not from the compiled kernel); with every turn advised by a sure caregiver it
plays the constrained oracle's policy, whatever it learns; on profiles without a caregiver its
numbers are those recorded before the call existed, bit for bit. The statistical test's
tolerance is derived in its docstring.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim.engine.replicas import run_replica
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.exact.constrained import constrained_plan, level_model
from pwdsim.sim.jobs import make_job
from pwdsim.sim.learners import psrl_belief as psrl
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.sensors import learner_observation
from pwdsim.sim.settings_file import load_settings, parse_advice

SHIPPED = "moderate-caregiver"


def _job(name=SHIPPED, advice=None, **overrides):
    settings = load_settings(agent="psrl-belief", **overrides,
                             **({"advice": parse_advice(advice)} if advice else {}))
    profile = pwdsim.load_profile(name)  # with sensors, the readings seen (as pwdsim train)
    session = compile_session(profile, settings,
                              observation=learner_observation(profile, settings))
    return make_job(session, settings), session


def _rows(flat, p, sampled: bool):
    """The model's rows, as numpy arrays: the posterior means (``sampled`` False) or the draw:
    responses (E, D, 3), dynamics (E, 4, D, E), start (E,), comes, after (E,), otherwise
    (E, E)."""
    e, d = p.n_levels, p.n_difficulties
    if sampled:
        resp = flat[p.s_resp:p.s_dyn].reshape(e, d, 3)
        dyn = flat[p.s_dyn:p.s_start].reshape(e, 4, d, e)
        start = flat[p.s_start:p.s_call]
        call = flat[p.s_call:p.s_call + 2 + e + e * e]
    else:
        resp = flat[p.resp:p.dyn].reshape(e, d, 3)
        dyn = flat[p.dyn:p.start].reshape(e, 4, d, e)
        start = flat[p.start:p.c_dir]
        call = flat[p.c_dir:p.acting]
    after = call[2:2 + e]
    otherwise = call[2 + e:].reshape(e, e)
    return (resp / resp.sum(2, keepdims=True), dyn / dyn.sum(3, keepdims=True),
            start / start.sum(), call[0] / call[:2].sum(), after / after.sum(),
            otherwise / otherwise.sum(1, keepdims=True))


def _likelihood(model, rates, diff, call, e, a, o):
    """P(outcome o | level e, action a), written from the rows."""
    resp, _, _, comes, _, _ = model
    if a == call:
        return comes if o == psrl.CG else (1 - comes if o == 0 else 0.0)
    return (1 - rates[a]) if o == 0 else rates[a] * resp[e, diff[a], o - 1]


def _next(model, diff, call, e, a, o):
    """P(next level | level e, action a, outcome o), (E,), written from the rows."""
    _, dyn, _, _, after, otherwise = model
    if a == call:
        return after if o == psrl.CG else otherwise[e]
    return dyn[e, o, diff[a]]


def _history(rng, p, n):
    """(n, 2) of (action, outcome): random follow-ups and calls, two visits and an unanswered
    call among them (not as many of each, so that counting one as the other shows)."""
    rows = [(p.call, psrl.CG), (p.call, psrl.CG), (p.call, 0)]
    for _ in range(n - 3):
        a = int(rng.integers(p.n_actions))
        rows.append((a, int(rng.choice([0, psrl.CG])) if a == p.call else int(rng.integers(4))))
    order = rng.permutation(n)
    return np.array(rows)[order]


def test_it_runs_on_a_caregiver_profile_and_its_model_has_the_call():
    """A caregiver profile trains (no refusal); its model has 13 actions, 5 outcomes (CG
    last), the call's known reward (no-follow-up minus cost) and flat priors on the call."""
    job, session = _job(epochs=2, episodes_per_epoch=20)
    p = job.params
    assert p.call == 12 == p.n_actions - 1 and p.n_outcomes == 5 and p.n_asked == 4
    flat = job.stats0.reshape(-1)
    reward = flat[p.reward:p.reward + p.n_actions * 5].reshape(p.n_actions, 5)
    assert reward[p.call, 0] == reward[p.call, psrl.CG] == -1.5
    assert (flat[p.c_dir:p.acting] == 1.0).all()
    np.testing.assert_array_equal(flat[p.prior:p.prior + p.posterior],
                                  flat[p.resp:p.resp + p.posterior])
    run = run_replica(job, replica_generator(0, 0))
    assert np.isfinite(run.curves["average_return"]).all()
    assert ((run.curves["low_turns"] >= 0) & (run.curves["low_turns"] <= 20)).all()


def _counts_over_paths(p, model, rates, diff, history, n, reading=None):
    """The counts one session of ``history`` (n turns of (action, outcome)) should add, by
    brute force: each path of levels weighted by the start row, each turn's likelihood (times
    ``reading(t, level)``, the turn's reading's probability there, when given) and the next
    level's row, its counts summed; returns them unnormalised, with the total weight."""
    e_n, d_n = p.n_levels, p.n_difficulties
    want = {"resp": np.zeros((e_n, d_n, 3)), "dyn": np.zeros((e_n, 4, d_n, e_n)),
            "start": np.zeros(e_n), "comes": np.zeros(2), "after": np.zeros(e_n),
            "otherwise": np.zeros((e_n, e_n))}
    total = 0.0
    for path in itertools.product(range(e_n), repeat=n):
        w = model[2][path[0]]
        for t, (a, o) in enumerate(history):
            w *= _likelihood(model, rates, diff, p.call, path[t], a, o)
            if reading is not None:
                w *= reading(t, path[t])
            if t + 1 < n:
                w *= _next(model, diff, p.call, path[t], a, o)[path[t + 1]]
        total += w
        want["start"][path[0]] += w
        for t, (a, o) in enumerate(history):
            if a == p.call:
                want["comes"][0 if o == psrl.CG else 1] += w
            elif o > 0:
                want["resp"][path[t], diff[a], o - 1] += w
            if t + 1 < n:
                if a == p.call and o == psrl.CG:
                    want["after"][path[t + 1]] += w
                elif a == p.call:
                    want["otherwise"][path[t], path[t + 1]] += w
                else:
                    want["dyn"][path[t], o, diff[a], path[t + 1]] += w
    return want, total


def _counts_added(flat, p, n):
    """What the compiled ``learn_session`` adds to ``flat`` for this session's n turns: the
    whole difference, and its blocks by name as ``_counts_over_paths`` has them."""
    e_n, d_n = p.n_levels, p.n_difficulties
    before = flat.copy()
    psrl.learn_session(flat, p, p.history, n, p.resp, p.dyn, p.start, p.resp, p.dyn, p.start)
    added = flat - before
    call = added[p.c_dir:p.acting]
    got = {"resp": added[p.resp:p.dyn].reshape(e_n, d_n, 3),
           "dyn": added[p.dyn:p.start].reshape(e_n, 4, d_n, e_n),
           "start": added[p.start:p.c_dir], "comes": call[:2], "after": call[2:2 + e_n],
           "otherwise": call[2 + e_n:].reshape(e_n, e_n)}
    return added, got


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_session_counts_with_the_call_are_the_posterior_over_level_paths(seed):
    """The counts one session with calls adds (a visit, an unanswered call, follow-ups) are
    the expectations, under the posterior mean, of each path of levels' counts: summed here
    over all 3^5 paths, the call's likelihood and next-level rows written from the rows."""
    job, session = _job()
    p = job.params
    rng = np.random.default_rng(seed)
    flat = job.stats0.reshape(-1).copy()
    flat[p.resp:p.acting] += rng.gamma(2.0, 3.0, size=p.acting - p.resp)  # a posterior
    n = 5
    history = _history(rng, p, n)
    flat[p.history:p.history + 2 * n] = history.ravel()
    model = _rows(flat, p, sampled=False)
    rates = np.array([r for r, _ in session.actions])
    diff = flat[p.difficulty:p.difficulty + p.n_actions].astype(int)
    want, total = _counts_over_paths(p, model, rates, diff, history, n)
    added, got = _counts_added(flat, p, n)
    for key in want:
        np.testing.assert_allclose(got[key], want[key] / total, atol=1e-12, err_msg=key)
    assert not (added[:p.resp] != 0).any() and not (added[p.acting:p.s_resp] != 0).any()


def test_the_acting_filter_with_the_call_is_bayes_rule_under_the_draw():
    """After a draw, along random histories with calls, the acting belief the compiled update
    leaves equals Bayes' rule written here from the drawn rows (not the compiled kernel):
    ``b'(f) ∝ sum_e b(e) P(o | e, a) P(f | e, a, o)``; and the drawn kernel's rows are
    distributions over (outcome, next level), the call's included."""
    job, session = _job()
    p = job.params
    rng = np.random.default_rng(5)
    q, stats = job.q0.copy(), job.stats0.copy()
    flat = stats.reshape(-1)
    psrl.draw_model(flat, p, rng)
    e_n = p.n_levels
    kernel = flat[p.kernel:p.expected].reshape(e_n, p.n_actions, p.n_outcomes, e_n)
    np.testing.assert_allclose(kernel.sum(axis=(2, 3)), 1.0, atol=1e-12)
    assert (kernel[:, :p.call, psrl.CG] == 0).all()  # a follow-up never brings the caregiver
    model = _rows(flat, p, sampled=True)
    rates = np.array([r for r, _ in session.actions])
    diff = flat[p.difficulty:p.difficulty + p.n_actions].astype(int)
    for _ in range(20):
        flat[psrl.TURN] = 0
        b = rng.dirichlet(np.ones(e_n))
        flat[p.acting:p.acting + e_n] = b
        for a, o in _history(rng, p, 6):
            joint = sum(b[e] * _likelihood(model, rates, diff, p.call, e, a, o)
                        * _next(model, diff, p.call, e, a, o) for e in range(e_n))
            if joint.sum() > 0:  # an impossible outcome (no follow-up at rate 1) keeps it
                b = joint / joint.sum()
            psrl.update(q, stats, 1, a, 0.0, o + 1, False, p)
            np.testing.assert_allclose(flat[p.acting:p.acting + e_n], b, atol=1e-12)


def test_a_sure_caregiver_at_every_turn_makes_it_play_the_constrained_oracle():
    """With rate and accuracy 1 the trust is C = 1 and the shaped choice is the suggestion,
    drawn from the constrained oracle's policy at the true turn and level: what it plays does
    not depend on what it learns or plans (two planner grids give the same returns, low turns
    and regret, bit for bit), and its mean return and low turns are the LP's exact ones
    within 5 standard errors (a session's return lies in [-30, 60] and its low turns in [0,
    20]: sd <= 45 and 10 by Popoviciu's bound, over sqrt(2 replicas x 2 epochs x 1,500))."""
    runs = []
    for grid in (4, 8):
        job, session = _job(advice="1,1", epochs=2, episodes_per_epoch=1500, psrl_grid=grid)
        runs.append([run_replica(job, replica_generator(3, k)) for k in range(2)])
    for a, b in zip(*runs, strict=True):
        for m in ("average_return", "low_turns", "choice_regret"):
            assert a.curves[m].tolist() == b.curves[m].tolist(), m
    plan = constrained_plan(level_model(session), session.limits)
    n = 2 * 2 * 1500
    ret = np.mean([r.curves["average_return"] for r in runs[0]])
    low = np.mean([r.curves["low_turns"] for r in runs[0]])
    assert abs(ret - plan.value) < 5 * 45 / math.sqrt(n)
    assert abs(low - plan.expected["low_turns"]) < 5 * 10 / math.sqrt(n)


def test_the_shaped_choice_follows_a_sure_caregiver_and_weighs_an_unsure_one():
    """``shaped_choice`` at its ends, from its formula: its own action when the suggestion is
    it; the suggestion when C = 1; with the posterior probability P that the suggestion is
    better, it follows with probability P C / (P C + (1 - P)(1 - C) / (A - 1)): checked as
    the frequency over 4,000 decisions within 4.5 binomial standard errors."""
    job, _ = _job(advice="0.2,0.9", epochs=1, episodes_per_epoch=5)
    p = job.params
    run = run_replica(job, replica_generator(0, 0))  # a posterior, a draw and a plan
    flat = run.stats.reshape(-1).copy()
    flat[psrl.TURN] = 3
    rng = np.random.default_rng(1)
    own = psrl.planned_action(flat, p)
    assert psrl.shaped_choice(flat, p, own, own, 0.5, rng) == own
    other = (own + 1) % p.n_actions
    assert psrl.shaped_choice(flat, p, own, other, 1.0, rng) == other
    for suggestion in range(p.n_actions):
        if suggestion == own:
            continue
        better = psrl.better_probability(flat, p, suggestion, own)
        assert 0.0 <= better <= 1.0
        c = 0.6
        follow = better * c / (better * c + (1 - better) * (1 - c) / (p.n_actions - 1))
        n = 4000
        hits = sum(psrl.shaped_choice(flat, p, own, suggestion, c, rng) == suggestion
                   for _ in range(n))
        assert abs(hits / n - follow) <= 4.5 * math.sqrt(max(follow * (1 - follow), 1e-4) / n)


def test_advice_at_ninety_percent_lowers_its_regret_on_a_small_budget():
    """On moderate-sessions (the caregiver's policy is the oracle's: no limits), 2 epochs of
    50 sessions, 40 replicas an arm: the cumulative regret with advice at rate 0.5 and
    accuracy 0.9 is lower than without. Tolerance: the difference of the means minus 3.09
    standard errors (Welch, from the replicas' own variances) must be above 0; were advice
    not to lower the regret, that would happen with probability at most 0.1% (the normal
    approximation of a mean of 40 independent replicas). Measured when written: 450 (se 10)
    against 398 (se 8)."""
    regrets = []
    for advice in (None, "0.5,0.9"):
        job, _ = _job("moderate-sessions", advice=advice, epochs=2, episodes_per_epoch=50,
                      seed=3)
        regrets.append(np.array([run_replica(job, replica_generator(3, k))
                                 .curves["choice_regret"].sum() * 50 for k in range(40)]))
    none, advised = regrets
    d = none.mean() - advised.mean()
    se = math.sqrt(none.var(ddof=1) / none.size + advised.var(ddof=1) / advised.size)
    assert d - 3.09 * se > 0, (none.mean(), advised.mean(), se)


#: psrl-belief's curves on profiles without a caregiver, recorded (float.hex) from the code
#: before the call and advice existed: 2 epochs of 30 sessions, seed 7, replica 1.
RECORDED = {
    "moderate-sessions": {
        "average_return": ["0x1.2206d3a06d3a1p+3", "0x1.83d70a3d70a3ep+3"],
        "choice_regret": ["0x1.a2a9bb3d3b23dp+2", "0x1.460cc7b8e75e7p+2"],
        "low_turns": ["0x1.b000000000000p+3", "0x1.8eeeeeeeeeeefp+3"]},
    "severe-sessions": {
        "average_return": ["-0x1.6666666666666p-1", "-0x1.7ae147ae147afp-2"],
        "choice_regret": ["0x1.c61891e044c1cp-2", "0x1.efaf8df5181f9p-3"],
        "low_turns": ["0x1.1555555555555p+2", "0x1.c000000000000p+1"]},
}


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_profiles_without_a_caregiver_give_the_numbers_they_gave(name):
    job, _ = _job(name, epochs=2, episodes_per_epoch=30, seed=7)
    assert job.params.call == -1 and job.params.n_outcomes == 4 and job.params.draws == 0
    run = run_replica(job, replica_generator(7, 1))
    for metric, values in RECORDED[name].items():
        assert [x.hex() for x in run.curves[metric].tolist()] == values, metric


# ---- with every-turn readings ----------------------------------------------------------------

CAMERA_CAREGIVER = "moderate-caregiver-camera"


def test_it_runs_with_the_call_and_the_camera_together():
    """moderate-caregiver-camera: the call's CG and the camera's three readings in one model
    (5 outcomes times 3 readings in the planner's scratch), the given rows the profile's, and a
    short training gives finite returns and low turns within [0, 20]."""
    job, session = _job(CAMERA_CAREGIVER, epochs=2, episodes_per_epoch=20)
    p = job.params
    assert p.call == p.n_actions - 1 and p.n_outcomes == 5 and p.n_readings == 3
    assert p.r_hist - p.r_g == p.n_actions * 5 * 3 * p.n_points * p.n_levels
    flat = job.stats0.reshape(-1)
    np.testing.assert_array_equal(flat[p.r_every:p.r_every + 9].reshape(3, 3),
                                  session.sensed.every)
    run = run_replica(job, replica_generator(0, 0))
    assert np.isfinite(run.curves["average_return"]).all()
    assert ((run.curves["low_turns"] >= 0) & (run.curves["low_turns"] <= 20)).all()


@pytest.mark.parametrize("seed", [0, 1])
def test_session_counts_with_the_call_and_readings_are_the_posterior_over_level_paths(seed):
    """As the test without readings, each turn's factor times the camera's row at the path's
    level and the turn's reading: the counts of responses, dynamics, start and the call's rows
    against the sum over all 3^5 paths."""
    job, session = _job(CAMERA_CAREGIVER)
    p = job.params
    rng = np.random.default_rng(seed)
    flat = job.stats0.reshape(-1).copy()
    flat[p.resp:p.acting] += rng.gamma(2.0, 3.0, size=p.acting - p.resp)
    n = 5
    history = _history(rng, p, n)
    readings = rng.integers(3, size=n)
    flat[p.history:p.history + 2 * n] = history.ravel()
    flat[p.r_hist:p.r_hist + n] = readings
    every = session.sensed.every
    model = _rows(flat, p, sampled=False)
    rates = np.array([r for r, _ in session.actions])
    diff = flat[p.difficulty:p.difficulty + p.n_actions].astype(int)
    want, total = _counts_over_paths(p, model, rates, diff, history, n,
                                     lambda t, e: every[e, readings[t]])
    _, got = _counts_added(flat, p, n)
    for key in want:
        np.testing.assert_allclose(got[key], want[key] / total, atol=1e-12, err_msg=key)


def test_the_acting_filter_with_the_call_and_readings_is_bayes_rule_under_the_draw():
    """A session's acting belief, the first reading and then each turn's outcome (visits and
    unanswered calls among them) and next reading, equals Bayes' rule written here from the
    drawn rows and the camera's: ``b'(f) ∝ sum_e b(e) P(o | e, a) P(f | e, a, o) every[f,
    r]``; and the planner keeps a value for each first reading."""
    job, session = _job(CAMERA_CAREGIVER)
    p = job.params
    rng = np.random.default_rng(7)
    q, stats = job.q0.copy(), job.stats0.copy()
    flat = stats.reshape(-1)
    every = session.sensed.every
    for _ in range(5):
        r = int(rng.integers(3))
        psrl.select(q, stats, r, p, rng)  # a session starts: draws and plans the first time
        assert np.isfinite(q[:3]).all() and (q[:3] != 0).any() and (q[3:] == 0).all()
        model = _rows(flat, p, sampled=True)
        rates = np.array([x for x, _ in session.actions])
        diff = flat[p.difficulty:p.difficulty + p.n_actions].astype(int)
        b = model[2] * every[:, r]
        b = b / b.sum()
        np.testing.assert_allclose(flat[p.acting:p.acting + 3], b, atol=1e-12)
        for a, o in _history(rng, p, 6):
            r = int(rng.integers(3))
            joint = sum(b[e] * _likelihood(model, rates, diff, p.call, e, a, o)
                        * _next(model, diff, p.call, e, a, o) for e in range(3)) * every[:, r]
            if joint.sum() > 0:
                b = joint / joint.sum()
            psrl.update(q, stats, 0, a, 0.0, (o + 1) * 3 + r, False, p)
            np.testing.assert_allclose(flat[p.acting:p.acting + 3], b, atol=1e-12)


def test_with_the_call_a_camera_that_always_reads_the_same_learns_as_no_camera(tmp_path):
    """moderate-caregiver with a camera that reads 'high' at every level trains as
    moderate-caregiver, replica for replica, exactly: the reading tells nothing, the filter
    multiplies by 1, the planner's observations (outcome, reading) other than 'high' have
    probability 0, CG's included, so it chooses the same, and the engine draws the same."""
    from pwdsim.sim.experiment import train
    from pwdsim.sim.settings import Settings

    camera = (ROOT / "users" / "sessions" / "moderate-camera.yaml").read_text()
    rows = camera[camera.index("    reads:\n") + len("    reads:\n"):camera.index("    cost:")]
    degenerate = ("      high:   {high: 1}\n      medium: {high: 1}\n"
                  "      low:    {high: 1}\n")
    text = (ROOT / "users" / "sessions" / "moderate-caregiver.yaml").read_text()
    path = tmp_path / "caregiver-camera.yaml"
    path.write_text(text.rstrip() + "\n" + camera[camera.index("sensors:"):].replace(
        rows, degenerate))
    settings = Settings(agent="psrl-belief", seeds=3, epochs=4)
    with_camera = train(pwdsim.load_profile(path), settings, workers=1, keep_curves=True)
    without = train(pwdsim.load_profile(SHIPPED), settings, workers=1, keep_curves=True)
    for metric in ("average_return", "low_turns"):
        np.testing.assert_array_equal(with_camera.levels[0].per_replica[metric],
                                      without.levels[0].per_replica[metric])


def test_advice_with_readings_is_refused_saying_why():
    """Advice on a profile with every-turn sensors: refused when the job is made (the
    reason: the readings, not a learner that sees engagement) and by psrl-belief's
    ``params`` itself; the same advice without sensors makes a job."""
    settings = load_settings(agent="psrl-belief", advice=parse_advice("0.2,0.9"))
    for name in ("moderate-camera", CAMERA_CAREGIVER):
        session = compile_session(pwdsim.load_profile(name), settings, observation="readings")
        with pytest.raises(SettingsError, match="every-turn sensors"):
            make_job(session, settings)
        with pytest.raises(SettingsError, match="advice"):
            psrl.params(settings, session)
    plain = compile_session(pwdsim.load_profile("moderate-sessions"), settings)
    assert make_job(plain, settings).params.draws == psrl.ADVICE_DRAWS
