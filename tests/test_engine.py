"""The compiled kernel and learners: sampling, a scalar reference, convergence, invariants."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from scipy import stats

import pwdsim
from pwdsim.profiles.model import Profile
from pwdsim.sim.engine.kernel import sample_row
from pwdsim.sim.model.mdp import QUESTION, DialogueModel, check_model, compile_model
from pwdsim.sim.engine.replicas import KERNEL_METRICS, run_chunk, run_replica
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.settings import Settings
from pwdsim.sim.exact.solve import solution_of

#: Two-sided false-alarm rate of each statistical test below: the tolerances are the normal
#: or chi-square critical values at this rate, not tuned to the seeds used.
FALSE_ALARM = 1e-4
Z = stats.norm.ppf(1 - FALSE_ALARM / 2)  # 3.89


def _model(user="moderate", level="medium", **overrides):
    settings = Settings(**overrides)
    return compile_model(pwdsim.load_profile(user), level, settings), settings


def test_sampled_outcomes_match_the_profile():
    """Chi-square goodness of fit of 20,000 sampled outcomes per action (12 actions, outcomes
    NF/RR/IR/NR), against P[Q, a]. The sum of the 12 statistics is chi-square with sum of
    (cells with positive probability - 1) degrees of freedom under the null; it must stay
    below that distribution's 1 - FALSE_ALARM quantile. Cells of probability 0 must get 0.

    The outcomes are drawn by the kernel's rule (``sample_row``: the first ``j`` with ``u <
    cum[j]``) on the job's own rows; that its loop applies the same rule to the same draws is
    what the bit-for-bit comparison with the scalar reference below checks."""
    model, _ = _model("mci", "low")
    cum = make_job(model, Settings()).tables.cum[0]  # (S, A, S): one slice, one-step
    rng = np.random.default_rng(20240611)
    n = 20_000
    chi2, df = 0.0, 0
    for a in range(model.n_actions):
        draws = [sample_row(cum[QUESTION, a], u) for u in rng.random(n)]
        counts = np.bincount(draws, minlength=model.n_states)
        p = model.transition[QUESTION, a]
        assert (counts[p == 0] == 0).all()
        expected = n * p[p > 0]
        chi2 += float(((counts[p > 0] - expected) ** 2 / expected).sum())
        df += int((p > 0).sum()) - 1
    assert chi2 < stats.chi2.ppf(1 - FALSE_ALARM, df)


# ---- a scalar pure-Python reference that draws the same stream -------------------------------


def _greedy(q_row, rng):
    best = max(q_row)
    tied = [a for a, v in enumerate(q_row) if v == best]
    if len(tied) == 1:
        return tied[0]
    return tied[min(int(rng.random() * len(tied)), len(tied) - 1)]


def reference_replica(model, settings, rng):
    """Plain-Python Q-learning / random learner on ``model``: same draws, same arithmetic.
    The start state is drawn by one ``rng.random()`` per episode unless it is certain; the
    reported V(start) is sum_s start[s] max_a q[s, a] (V(Question) when the start is certain)."""
    n_a = model.n_actions
    cum = make_job(model, settings).tables.cum[0].tolist()
    gap = make_job(model, settings).tables.gap[0, 0].tolist()  # V*(s) - Q*(s, a), stationary
    reward = model.reward.tolist()
    terminal = model.terminal.tolist()
    start = model.start.tolist()
    last = max(j for j, p in enumerate(start) if p > 0)  # from here on 1.0, as in mdp.cumulative
    start_cum = [1.0 if j >= last else sum(start[: j + 1]) for j in range(len(start))]
    certain = start.index(1.0) if 1.0 in start else None
    report = model.start_state
    q = [[0.0] * n_a for _ in range(model.n_states)]
    alpha, gamma, eps = float(settings.alpha), float(settings.gamma), float(settings.epsilon)
    out = {m: [] for m in KERNEL_METRICS}
    greedy = []
    for _ in range(settings.epochs):
        seen = 0.0  # V(start) as the learner sees it: sum_s start[s] max q[s]
        for s0, p0 in enumerate(start):
            if p0 > 0:
                seen += p0 * max(q[s0])
        out["v_question"].append(seen)
        total = updates = absolute = forgone = 0.0
        for _ in range(settings.episodes_per_epoch):
            s, ret, discount = certain, 0.0, 1.0
            if certain is None:
                u, s = rng.random(), 0
                while u >= start_cum[s]:
                    s += 1
            while not terminal[s]:
                if settings.agent == "random":
                    a = min(int(rng.random() * n_a), n_a - 1)
                elif rng.random() < eps:
                    a = min(int(rng.random() * n_a), n_a - 1)
                else:
                    a = _greedy(q[s], rng)
                u, s2 = rng.random(), 0
                while u >= cum[s][a][s2]:
                    s2 += 1
                r = reward[s][a][s2]
                target = r
                if not terminal[s2]:
                    target += gamma * max(q[s2])
                change = alpha * (target - q[s][a])
                q[s][a] += change
                updates += change
                absolute += abs(change)
                ret += discount * r
                forgone += discount * gap[s][a]
                discount *= gamma
                s = s2
            total += ret
        out["average_return"].append(total / settings.episodes_per_epoch)
        out["sum_updates"].append(updates)
        out["sum_abs_updates"].append(absolute)
        out["choice_regret"].append(forgone / settings.episodes_per_epoch)
        out["low_turns"].append(0.0)  # a one-step model has no low turns to count
        greedy.append(int(np.argmax(q[report])))
    return out, greedy, q


#: The learners the scalar reference knows, each with the kernel it runs in: Q-learning in its
#: own (``q_kernel``) and, forced, in the general one, where every other learner runs, so that
#: the general kernel is held to the reference with a learner that learns.
REFERENCE_CASES = pytest.mark.parametrize(
    ("agent", "general"), [("q-learning", False), ("q-learning", True), ("random", False)],
    ids=["q-learning", "q-learning-general", "random"])


@REFERENCE_CASES
def test_kernel_equals_scalar_reference_bit_for_bit(agent, general):
    model, settings = _model("moderate", "high", agent=agent, epochs=6, episodes_per_epoch=40)
    run = run_replica(make_job(model, settings), replica_generator(7, 3), general=general)
    out, greedy, q = reference_replica(model, settings, replica_generator(7, 3))
    for m in KERNEL_METRICS:
        assert run.curves[m].tolist() == out[m], m
    assert run.greedy.tolist() == greedy
    assert run.q.tolist() == q


# ---- a random start state ---------------------------------------------------------------------


def two_start_model(p_first: float) -> DialogueModel:
    """A hand-built model whose start is random: two question states, the first with
    probability ``p_first``, each ended by either of two actions in one terminal state, with
    reward 1 from the first and 0 from the second, so that an episode's return says where it
    started. Its metrics report the first state."""
    transition = np.zeros((3, 2, 3))
    transition[:, :, 2] = 1.0
    reward = np.zeros((3, 2, 3))
    reward[0, :, 2] = 1.0
    model = DialogueModel(
        states=("Q1", "Q2", "end"), actions=((0.5, "easy"), (1.0, "easy")),
        transition=transition, reward=reward, terminal=np.array([False, False, True]),
        start=np.array([p_first, 1.0 - p_first, 0.0]), start_state=0, max_steps=1,
        engagement="high", profile_name="two starts",
    )
    check_model(model)
    return model


def test_a_random_start_state_is_drawn_with_the_start_probabilities():
    """Over n = 20 x 500 episodes the share starting in the first state is the mean return;
    it is Binomial(n, p)/n, so it must lie within Z standard errors sqrt(p (1 - p) / n) of
    p = 0.3 (a start always in the first state gives 1, always in the second 0)."""
    p, settings = 0.3, Settings(agent="random", epochs=20, episodes_per_epoch=500)
    job = make_job(two_start_model(p), settings)
    assert job.scalars.fixed_start == -1, "a random start is drawn, not fixed"
    run = run_replica(job, replica_generator(11, 0))
    n = settings.epochs * settings.episodes_per_epoch
    share = float(run.curves["average_return"].mean())
    assert abs(share - p) < Z * math.sqrt(p * (1 - p) / n)


@REFERENCE_CASES
def test_kernel_with_a_random_start_equals_the_scalar_reference_bit_for_bit(agent, general):
    model = two_start_model(0.3)
    settings = Settings(agent=agent, epochs=5, episodes_per_epoch=30)
    run = run_replica(make_job(model, settings), replica_generator(5, 2), general=general)
    out, greedy, q = reference_replica(model, settings, replica_generator(5, 2))
    for m in KERNEL_METRICS:
        assert run.curves[m].tolist() == out[m], m
    assert run.greedy.tolist() == greedy and run.q.tolist() == q
    assert all(0 < r < 1 for r in out["average_return"]), "each epoch starts in both states"


# ---- convergence, within derived tolerances --------------------------------------------------


def test_random_learner_return_is_the_mean_of_q_star():
    """Under uniform actions every episode's return is i.i.d. with mean mean_a Q*(a) and
    variance sigma^2 = E[r^2] - mean^2 (r over the mixture of the 12 actions' outcomes), so the
    mean over N replicas x E epochs x 150 episodes has standard error sigma / sqrt(N E 150):
    the tolerance is Z of them (Z at FALSE_ALARM)."""
    model, settings = _model("moderate", "medium", agent="random", seeds=40, epochs=20)
    chunk = run_chunk(make_job(model, settings), 0, settings.seeds)
    p, r = model.transition[QUESTION], model.reward[QUESTION]
    mean = (p * r).sum() / model.n_actions
    sigma = math.sqrt((p * r**2).sum() / model.n_actions - mean**2)
    n = settings.seeds * settings.epochs * settings.episodes_per_epoch
    q_star = solution_of(model, settings.gamma).q
    assert mean == pytest.approx(q_star.mean(), abs=1e-14)
    assert abs(chunk.curves["average_return"].mean() - mean) < Z * sigma / math.sqrt(n)


def test_q_learning_v_question_converges_to_max_q_star():
    """mci / high: Q*(1.0, D) = 2.55, 0.76 above the next action. A constant-step estimate
    Q <- Q + alpha (r - Q) of i.i.d. rewards of variance s^2 has stationary variance
    alpha / (2 - alpha) s^2 (the weights alpha (1-alpha)^k have squares summing to that); here
    s^2 = 0.82 * 9 + 0.18 * 0.25 - 2.55^2 = 0.9225, so its sd is 0.1185 and the gap is 6.4 sd:
    max_a Q(a) is the best action's estimate up to a negligible chance. After 15,000 episodes
    its start-up bias (1 - alpha)^(about 13,000) vanishes. The mean final V of N independent
    replicas is then within Z sd / sqrt(N) of 2.55."""
    model, settings = _model("mci", "high", seeds=200)
    chunk = run_chunk(make_job(model, settings), 0, settings.seeds)
    q_star = solution_of(model, settings.gamma).q
    variance = 0.82 * 9 + 0.18 * 0.25 - 2.55**2
    sd = math.sqrt(settings.alpha / (2 - settings.alpha) * variance)
    assert q_star.max() == pytest.approx(2.55, abs=1e-12)
    assert abs(chunk.final_v.mean() - q_star.max()) < Z * sd / math.sqrt(settings.seeds)
    assert (chunk.final_action == int(np.argmax(q_star))).all()


# ---- invariants of the learners (hypothesis) -------------------------------------------------

_probability = st.floats(0, 1, allow_nan=False)
_reward = st.floats(-5, 5, allow_nan=False).map(lambda x: round(x, 3))


@st.composite
def _cases(draw):
    rows = {}
    for d in ("easy", "moderate", "difficult"):
        rel = draw(_probability)
        rows[d] = {"relevant": rel, "irrelevant": (1 - rel) * draw(_probability)}
    profile = Profile.model_validate(
        {"name": "h", "cognition": "mci", "responses": {"high": rows}}
    )
    outcome = st.fixed_dictionaries({"base": _reward, "per_difficulty": _reward})
    settings = Settings(
        agent=draw(st.sampled_from(["q-learning", "random"])),
        alpha=draw(st.floats(0.001, 1.0)),
        epsilon=draw(_probability),
        epochs=3,
        episodes_per_epoch=draw(st.integers(1, 30)),
        rewards=draw(st.fixed_dictionaries({k: outcome for k in (
            "no_follow_up", "relevant", "irrelevant", "none")})),
    )
    return profile, settings, draw(st.integers(0, 2**32))


@hsettings(max_examples=60, deadline=None)
@given(_cases())
def test_learner_invariants(case):
    """On one-step episodes with alpha <= 1 each update is a convex combination of the old
    estimate and a reward, so Q stays in the hull of its start (0) and the rewards; the
    changes summed over the run equal Q_end - Q_start summed over actions (up to rounding)."""
    profile, settings, seed = case
    model = compile_model(profile, "high", settings)
    run = run_replica(make_job(model, settings), np.random.default_rng(seed))
    r = model.reward[QUESTION]
    lo, hi = min(0.0, r.min()), max(0.0, r.max())
    slack = 1e-12 * (1 + max(abs(lo), abs(hi)))
    assert (run.q[QUESTION] >= lo - slack).all() and (run.q[QUESTION] <= hi + slack).all()
    assert (run.q[model.terminal] == 0).all()
    total = run.curves["sum_updates"].sum()
    scale = 1 + run.curves["sum_abs_updates"].sum()
    assert total == pytest.approx(run.q.sum(), abs=1e-12 * scale)
    assert (run.curves["sum_abs_updates"] >= np.abs(run.curves["sum_updates"])).all()
    assert run.greedy[-1] == int(np.argmax(run.q[QUESTION]))  # the greedy action at the end


def test_a_learner_edit_drops_the_cached_code(tmp_path):
    """numba checks only each function's own file, but the learners are compiled into the
    kernel and call one another: every cache folder is dropped when the sources change, and
    kept when they do not; a damaged fingerprint or an unwritable folder raises nothing."""
    from pwdsim.sim.jit import FINGERPRINT, drop_stale_cache

    source = tmp_path / "learner.py"
    source.write_text("x = 1\n")
    folders = [tmp_path / "pwdsim", tmp_path / "learners"]
    cached = []
    for folder in folders:
        folder.mkdir()
        cached += [folder / "kernel.run_epochs-42.py311.nbi", folder / "posterior.g-9.py311.1.nbc"]
    other = folders[0] / "notes.txt"
    for path in [*cached, other]:
        path.write_bytes(b"machine code")
    assert drop_stale_cache(folders, [source])  # no fingerprint yet: dropped
    assert not any(p.exists() for p in cached) and other.exists()
    assert all((folder / FINGERPRINT).exists() for folder in folders)
    for path in cached:
        path.write_bytes(b"machine code")
    assert not drop_stale_cache(folders, [source])  # unchanged sources: kept
    assert all(p.exists() for p in cached)
    source.write_text("x = 2\n")
    assert drop_stale_cache(folders, [source])  # an edited learner: dropped everywhere
    assert not any(p.exists() for p in cached)
    (folders[0] / FINGERPRINT).write_bytes(b"\xff\xfe not text")
    assert not drop_stale_cache(folders, [source])  # damaged: rewritten, nothing to drop
    unwritable = tmp_path / "file"
    unwritable.write_text("")
    assert drop_stale_cache([unwritable / "cache"], [source]) is False


def test_the_first_compiled_module_imported_drops_a_stale_cache(tmp_path):
    """Whichever compiled module a process imports first (here a learner's helper, not the
    kernel), numba's cached code of older sources is gone before anything can load it. Run on
    a copy of the package, so the test never touches the real cache."""
    import shutil
    import subprocess
    import sys

    import pwdsim
    from pwdsim.sim.jit import FINGERPRINT

    copy = tmp_path / "pwdsim"
    shutil.copytree(Path(pwdsim.__file__).parent, copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    cache = copy / "sim" / "learners" / "__pycache__"
    cache.mkdir()
    stale = cache / "tabular.q_update-21.py311.1.nbc"
    stale.write_bytes(b"machine code of an older tabular.py")
    (cache / FINGERPRINT).write_bytes(b"0" * 64)
    script = "import pwdsim.sim.learners.tabular, pwdsim; print(pwdsim.__file__)"
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str(copy / "__init__.py")
    assert not stale.exists()
    assert (cache / FINGERPRINT).read_bytes() != b"0" * 64
