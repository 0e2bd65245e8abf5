"""The Gymnasium environments: Gymnasium's checker, the engine's distribution, learning through
the API, seeding, the vector API, and clear errors."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from conftest import ROOT
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from scipy import stats

import pwdsim
import pwdsim.gym
from pwdsim.errors import ProfileError, SettingsError
from pwdsim.gym import (
    ENV_ID,
    InvalidActionError,
    RepetitiveQuestionEnv,
    RepetitiveQuestionVectorEnv,
)
from pwdsim.gym.model import next_states
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.sim.model.mdp import QUESTION, compile_model, cumulative
from pwdsim.vocab import ENGAGEMENT_LEVELS

#: Two-sided false-alarm rate of each statistical test: tolerances are critical values at this
#: rate (as in tests/test_engine.py), not tuned to the seeds used.
FALSE_ALARM = 1e-4
Z = stats.norm.ppf(1 - FALSE_ALARM / 2)  # 3.89


def _env(profile="moderate", engagement="medium", **kwargs):
    return gymnasium.make(ENV_ID, profile=profile, engagement=engagement, **kwargs)


# ---- Gymnasium's own checker -----------------------------------------------------------------


@pytest.mark.parametrize("engagement", ENGAGEMENT_LEVELS)
@pytest.mark.parametrize("profile", list(builtin_profiles()))
def test_check_env_passes_without_warnings(profile, engagement):
    """pytest turns warnings into errors here, so any warning of the checker fails the test."""
    env = _env(profile, engagement)
    check_env(env.unwrapped)
    env.close()


def test_a_profile_may_be_a_name_a_path_or_a_profile_object():
    loaded = pwdsim.load_profile("mci")
    envs = [_env(spec, "low").unwrapped
            for spec in ("mci", ROOT / "users" / "mci.yaml", str(ROOT / "users" / "mci.yaml"), loaded)]
    for env in envs:
        assert np.array_equal(env.model.transition, envs[0].model.transition)
    check_env(_env(loaded, "low").unwrapped)


def test_the_environment_samples_the_engines_compiled_model():
    env = _env("severe", "high", rates=(0.5, 1.0)).unwrapped
    model = compile_model(pwdsim.load_profile("severe"), "high", pwdsim.Settings(rates=(0.5, 1.0)))
    assert np.array_equal(env.model.transition, model.transition)
    assert np.array_equal(env.model.reward, model.reward)
    assert np.array_equal(env.dynamics.cum, cumulative(model.transition))
    assert env.actions == model.actions and len(env.actions) == 6
    assert env.observation_space == gymnasium.spaces.Discrete(5)
    assert env.action_space == gymnasium.spaces.Discrete(6)
    assert env.states == ("Q", "NF", "RR", "IR", "NR")
    assert env.action_label(5) == "[1.0, D]"


# ---- the distribution of outcomes ------------------------------------------------------------


def _chi_square(counts: np.ndarray, p: np.ndarray) -> tuple[float, int]:
    """Pearson's statistic of ``counts`` (K,) against ``p`` (K,), over the cells of positive
    probability, and its degrees of freedom. Cells of probability 0 must be empty."""
    n = counts.sum()
    assert (counts[p == 0] == 0).all()
    expected = n * p[p > 0]
    assert expected.min() >= 5, "too few draws for the chi-square approximation"
    return float(((counts[p > 0] - expected) ** 2 / expected).sum()), int((p > 0).sum()) - 1


def test_a_fixed_action_gives_the_profiles_outcome_frequencies():
    """Each of the 12 actions, 2,500 episodes each through ``gymnasium.make``: the outcome
    counts against P[Q, a] of the compiled model. Under the null the sum of the 12 Pearson
    statistics is chi-square with the sum of their degrees of freedom (independent samples);
    it must stay below that distribution's 1 - FALSE_ALARM quantile. Every cell expects at
    least 5 draws (checked), the usual condition for the approximation. Rewards must be
    ``R[Q, a, outcome]`` and every episode ends after one step, terminated, not truncated."""
    env = _env("mci", "low")
    model = env.unwrapped.model
    n = 2_500
    env.reset(seed=20240611)
    chi2, df = 0.0, 0
    for a in range(model.n_actions):
        counts = np.zeros(model.n_states, dtype=np.int64)
        for _ in range(n):
            s, _ = env.reset()
            s2, r, terminated, truncated, info = env.step(a)
            counts[s2] += 1
            assert s == QUESTION and terminated and not truncated
            assert r == model.reward[QUESTION, a, s2]
            assert (info["rate"], info["difficulty"]) == model.actions[a]
        c, d = _chi_square(counts, model.transition[QUESTION, a])
        chi2, df = chi2 + c, df + d
    assert chi2 < stats.chi2.ppf(1 - FALSE_ALARM, df)


def test_the_vector_env_gives_the_same_frequencies():
    """The same test on the vector environment, 20,000 draws per action: sub-environment i
    always takes action i mod 12."""
    envs = gymnasium.make_vec(ENV_ID, num_envs=240, profile="moderate", engagement="high",
                              autoreset_mode=AutoresetMode.SAME_STEP)
    model = envs.unwrapped.model
    actions = np.arange(240) % model.n_actions
    envs.reset(seed=7)
    counts = np.zeros((model.n_actions, model.n_states), dtype=np.int64)
    for _ in range(1_000):
        _, rewards, terminated, _, info = envs.step(actions)
        outcome = info["final_obs"].astype(np.int64)
        assert terminated.all()
        assert np.array_equal(rewards, model.reward[QUESTION, actions, outcome])
        np.add.at(counts, (actions, outcome), 1)
    chi2, df = map(sum, zip(*(_chi_square(counts[a], model.transition[QUESTION, a])
                              for a in range(model.n_actions))))
    assert chi2 < stats.chi2.ppf(1 - FALSE_ALARM, df)


_row = st.lists(st.floats(0, 1), min_size=1, max_size=6).filter(lambda p: sum(p) > 0).map(
    lambda p: np.array(p) / sum(p))


@hsettings(max_examples=200, deadline=None)
@given(_row, st.lists(st.floats(0, 1, exclude_max=True), min_size=1, max_size=20))
def test_the_sampler_is_the_engines(p, us):
    """``next_states`` picks the outcome the compiled kernel's ``sample_row`` picks, for every
    draw, including draws exactly on a cumulative boundary."""
    from pwdsim.sim.engine.kernel import sample_row

    cum = cumulative(p[None, None, :])
    u = np.array(us + [float(c) for c in cum[0, 0] if c < 1])
    got = next_states(cum, np.zeros(u.size, dtype=np.int64), np.zeros(u.size, dtype=np.int64), u)
    assert got.tolist() == [sample_row(cum[0, 0], x) for x in u]
    assert (p[got] > 0).all()


# ---- learning through the API ----------------------------------------------------------------


def test_q_learning_through_the_vector_api_reaches_v_star():
    """The paper's Q-learner (epsilon 0.1, alpha 0.03, Q from 0, ties at random), one Q table
    per sub-environment, 100 sub-environments x 15,000 episodes through the vector API
    (same-step autoreset: every step is an episode). mci / high: Q*(1.0, D) = 2.55, 0.76 above
    the next action. As in tests/test_engine.py: a constant-step estimate of i.i.d. rewards of
    variance s^2 has stationary variance alpha / (2 - alpha) s^2, here s^2 = 0.82 * 9 + 0.18 *
    0.25 - 2.55^2 = 0.9225, sd 0.1185, so the gap is 6.4 sd and max_a Q(a) is the best action's
    estimate up to a negligible chance; its start-up bias (1 - alpha)^(about 13,000 updates)
    vanishes. The mean final V of N independent learners is then within Z sd / sqrt(N) of
    2.55, and every learner's greedy action is the optimum."""
    n, episodes = 100, 15_000
    envs = gymnasium.make_vec(ENV_ID, num_envs=n, profile="mci", engagement="high",
                              autoreset_mode="SameStep")
    model, settings = envs.unwrapped.model, envs.unwrapped.settings
    rng = np.random.default_rng(11)
    q = np.zeros((n, model.n_states, model.n_actions))
    rows = np.arange(n)
    s, _ = envs.reset(seed=12)
    for _ in range(episodes):
        q_s = q[rows, s]
        ties = q_s == q_s.max(axis=1, keepdims=True)
        greedy = np.argmax(ties * rng.random(q_s.shape), axis=1)
        explore = rng.random(n) < settings.epsilon
        a = np.where(explore, rng.integers(model.n_actions, size=n), greedy)
        s_next, r, terminated, truncated, info = envs.step(a)
        ended = terminated | truncated
        s2 = s_next.copy()
        s2[ended] = info["final_obs"][ended].astype(np.int64)
        target = r + settings.gamma * np.where(terminated, 0.0, q[rows, s2].max(axis=1))
        q[rows, s, a] += settings.alpha * (target - q[rows, s, a])
        s = s_next
    v_star = envs.unwrapped.solution().v_star
    sd = math.sqrt(settings.alpha / (2 - settings.alpha) * (0.82 * 9 + 0.18 * 0.25 - 2.55**2))
    final_v = q[:, QUESTION].max(axis=1)
    assert v_star == pytest.approx(2.55, abs=1e-12)
    assert abs(final_v.mean() - v_star) < Z * sd / math.sqrt(n)
    assert (q[:, QUESTION].argmax(axis=1) == model.actions.index((1.0, "difficult"))).all()


def _doc_example() -> str:
    text = (ROOT / "docs" / "gymnasium.md").read_text(encoding="utf-8")
    (code,) = re.findall(r"```python\n(.*?)```", text, re.S)[:1]
    return code


def test_the_doc_example_runs_and_learns(capsys):
    """The example of docs/gymnasium.md, with mci / high (gap 0.76) and 2 replicas of 3,000
    episodes: each learner's greedy action is the optimum (6.4 sd from the next, as above), and
    the printed V(Question) is within Z sd of V* = 2.55 for each (sd 0.1185 as above)."""
    code = _doc_example()
    small = {"PROFILE, ENGAGEMENT = ": '"mci", "high"', "REPLICAS = ": "2", "EPISODES = ": "3_000"}
    for prefix, value in small.items():
        code, count = re.subn(rf"^{re.escape(prefix)}.*$", prefix + value, code, flags=re.M)
        assert count == 1, prefix
    namespace: dict = {"__name__": "__main__"}
    exec(compile(code, "docs/gymnasium.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert "exact optimum [1.0, D], V* = 2.5500" in out
    assert "learned [1.0, D] (rate 1.0, difficult) in 100% of replicas" in out
    assert all(abs(v - 2.55) < Z * 0.1185 for v in namespace["values"])


# ---- seeding ---------------------------------------------------------------------------------


def _trajectory(env, seed, steps=200):
    out = [env.reset(seed=seed)[0]]
    actions = np.random.default_rng(0).integers(env.action_space.n, size=steps)
    for a in actions:
        s, r, terminated, truncated, _ = env.step(int(a))
        out.append((s, r))
        if terminated or truncated:
            out.append(env.reset()[0])
    return out


def test_the_same_seed_gives_the_same_trajectory():
    first = _trajectory(_env(), 5)
    assert _trajectory(_env(), 5) == first
    assert _trajectory(_env(), 6) != first


def test_the_vector_env_is_seeded_too():
    def run(seed):
        envs = gymnasium.make_vec(ENV_ID, num_envs=8, profile="moderate", engagement="low")
        out = [envs.reset(seed=seed)[0]]
        for t in range(20):
            out += list(envs.step(np.full(8, t % 12))[:2])
        return np.concatenate(out)

    assert np.array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


# ---- the vector API --------------------------------------------------------------------------


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_the_vector_env_arranges_outputs_as_sync_vector_env(mode):
    """Same keys, shapes, dtypes and masks as Gymnasium's own SyncVectorEnv over the single
    environment (values differ: one generator for the batch, not one per sub-environment)."""
    kwargs = {"profile": "moderate", "engagement": "medium"}
    ours = gymnasium.make_vec(ENV_ID, num_envs=3, autoreset_mode=mode, **kwargs)
    theirs = SyncVectorEnv([lambda: _env(**kwargs) for _ in range(3)], autoreset_mode=mode)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    assert ours.metadata["autoreset_mode"] == mode

    def shape(data):
        if isinstance(data, dict):
            return {k: shape(v) for k, v in data.items()}
        return (np.asarray(data).dtype, np.asarray(data).shape)

    for env in (ours, theirs):
        env.reset(seed=1)
    for actions in ([11, 0, 5], [2, 2, 2], [7, 8, 9]):
        a = np.array(actions)
        got, want = ours.step(a), theirs.step(a)
        assert [shape(x) for x in got] == [shape(x) for x in want]
        for key, value in got[4].items():
            if key.startswith("_"):
                assert np.array_equal(value, want[4][key]), key


def test_next_step_autoreset_restarts_with_reward_zero():
    envs = RepetitiveQuestionVectorEnv(4, "moderate", "high")
    envs.reset(seed=0)
    _, _, terminated, _, _ = envs.step(np.full(4, 11))
    assert terminated.all()
    s, r, terminated, truncated, info = envs.step(np.full(4, 11))
    assert (s == QUESTION).all() and (r == 0).all() and not (terminated | truncated).any()
    assert info == {}


def test_disabled_autoreset_needs_a_masked_reset():
    envs = RepetitiveQuestionVectorEnv(3, "moderate", "high", autoreset_mode="Disabled")
    envs.reset(seed=0)
    envs.step(np.array([0, 0, 0]))
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset_mask"):
        envs.step(np.array([0, 0, 0]))
    s, _ = envs.reset(options={"reset_mask": np.array([True, True, True])})
    assert (s == QUESTION).all()
    envs.step(np.array([0, 0, 0]))


# ---- clear errors ----------------------------------------------------------------------------


@pytest.mark.parametrize("action", [12, -1, 1.0, True, "3", None, np.array([1, 2])])
def test_an_invalid_action_is_a_clear_error(action):
    env = _env()
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"an action is an integer from 0 to 11"):
        env.step(action)
    assert issubclass(InvalidActionError, ValueError)
    env.step(np.int64(11))  # numpy integers are actions


@pytest.mark.parametrize("actions", [np.array([0, 12]), np.array([0.0, 1.0]), [1], [[0, 1]]])
def test_invalid_vector_actions_are_clear_errors(actions):
    envs = RepetitiveQuestionVectorEnv(2, "moderate", "high")
    envs.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"invalid action"):
        envs.step(actions)


def test_stepping_out_of_order_is_a_clear_error():
    env = RepetitiveQuestionEnv("moderate", "high")
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        env.step(0)
    env.reset(seed=0)
    env.step(0)
    with pytest.raises(gymnasium.error.ResetNeeded, match="ended"):
        env.step(0)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"engagement": "hi"}, SettingsError, "unknown engagement level 'hi'; use one of high"),
        ({"alpha": 2}, SettingsError, r"setting alpha: "),
        ({"alfa": 0.1}, SettingsError, r"alfa"),
        ({"rates": (0.5, 0.5)}, SettingsError, "rates must not repeat"),
        ({"settings": 3}, SettingsError, "settings must be a pwdsim.Settings"),
        ({"settings": "nosuch.yaml"}, SettingsError, "nosuch.yaml"),
        ({"profile": "nosuch"}, ProfileError, "give a built-in profile name: unimpaired"),
        ({"profile": 3}, SettingsError, "profile must be a built-in name"),
    ],
)
def test_invalid_settings_are_clear_errors(kwargs, error, message):
    args = {"profile": "moderate", "engagement": "medium", **kwargs}
    with pytest.raises(error, match=message) as info:
        gymnasium.make(ENV_ID, **args)
    text = str(info.value)  # one plain line, not pydantic's report of the validation error
    assert "\n" not in text and "validation error" not in text and "input_value" not in text, text
    with pytest.raises(error, match=message):
        gymnasium.make_vec(ENV_ID, num_envs=2, **args)


def test_render_modes_are_refused():
    """(``gymnasium.make`` warns first, by itself, that the mode is not in ``render_modes``.)"""
    with pytest.raises(SettingsError, match="render_mode 'human' is not supported"):
        RepetitiveQuestionEnv("moderate", "high", render_mode="human")
    with pytest.raises(SettingsError, match="render_mode 'human' is not supported"):
        RepetitiveQuestionVectorEnv(2, "moderate", "high", render_mode="human")


def test_settings_objects_mappings_and_overrides_combine():
    base = pwdsim.Settings(rates=(0.2, 1.0), difficulties=("easy",))
    env = _env(settings=base, rewards={"no_follow_up": {"base": -1.0}}).unwrapped
    assert env.actions == ((0.2, "easy"), (1.0, "easy"))
    assert env.model.reward[QUESTION, 0, 1] == -1.0
    assert _env(settings={"rates": [1.0]}).unwrapped.actions == (
        (1.0, "easy"), (1.0, "moderate"), (1.0, "difficult"))
    assert _env(settings=base).unwrapped.settings is base


def test_reset_options_are_checked():
    with pytest.raises(SettingsError, match="takes no options"):
        _env().reset(options={"state": 2})
    envs = RepetitiveQuestionVectorEnv(2, "moderate", "high")
    with pytest.raises(SettingsError, match="reset_mask"):
        envs.reset(options={"reset_mask": [True, False]})


# ---- the optional dependency -----------------------------------------------------------------


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, check=False, timeout=120)


def test_without_gymnasium_the_import_says_what_to_install():
    result = _python("import sys; sys.modules['gymnasium'] = None; import pwdsim.gym")
    assert result.returncode == 1
    assert "pwdsim.gym needs Gymnasium 1.x" in result.stderr
    assert "install it with pip install '.[gym]'" in result.stderr  # run in the clone: ROOT


def test_nothing_else_imports_gymnasium():
    result = _python("import sys, pwdsim.cli, pwdsim.sim.experiment, pwdsim.sim.exact.solve; "
                     "print('gymnasium' in sys.modules)")
    assert result.stdout.strip() == "False", result.stderr


def test_importing_again_registers_once():
    import importlib

    importlib.reload(pwdsim.gym)  # a second registration would warn, and warnings are errors
    assert gymnasium.spec(ENV_ID).vector_entry_point.endswith(":RepetitiveQuestionVectorEnv")
