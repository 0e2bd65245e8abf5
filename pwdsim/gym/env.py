"""The Gymnasium environment of one simulated person: ``RepetitiveQuestionEnv``."""

from __future__ import annotations

from typing import Any

import gymnasium
from gymnasium import spaces

from pwdsim.gym.model import (
    Dynamics,
    ModelAccess,
    check_action,
    load_dynamics,
    next_states,
    start_states,
    unsupported_render_mode,
)


class RepetitiveQuestionEnv(ModelAccess, gymnasium.Env[int, int]):
    """A person living with dementia asks a social robot a question; the robot answers and
    may ask a follow-up question (Yuan et al., sections II.A and II.B).

    ## Description

    The person asks a (repetitive) question. The robot answers it and then, with the chosen
    follow-up *rate*, asks a follow-up question of the chosen *difficulty*. The person answers
    relevantly, irrelevantly or not at all, with the probabilities their profile gives at their
    engagement level; without a follow-up the dialogue ends with no follow-up. The dynamics
    and rewards are the arrays of ``pwdsim.sim.model.mdp.compile_model(profile, engagement, settings)``,
    the model ``pwdsim train`` and ``pwdsim solve`` use, so a learner trained here can be set
    beside the engine's results and the exact optimum (``solution()``).

    ## Action Space

    ``Discrete(len(rates) * len(difficulties))``: the pairs (rate, difficulty) of the
    settings, rate-major. With the paper's settings 12 actions: 0 is (0.1, easy), 1 is
    (0.1, moderate), 2 is (0.1, difficult), 3 is (0.4, easy), ..., 11 is (1.0, difficult).
    ``actions[a]`` gives the pair of action ``a``, ``action_label(a)`` the paper's notation
    (``[1.0, D]``); each ``step`` also returns them in ``info``.

    ## Observation Space

    ``Discrete(len(states))``, the dialogue state, indices into ``states``: 0 ``Q`` (the person
    asks a question), 1 ``NF`` (no follow-up), 2 ``RR`` (relevant response), 3 ``IR``
    (irrelevant response), 4 ``NR`` (no response). Models with more states (multi-step
    dialogues) add indices after these.

    ## Starting State

    Drawn from the model's start distribution: ``Q`` with probability 1 in the paper's model
    (no random number is drawn then).

    ## Rewards

    On reaching an outcome, ``base + per_difficulty * value of the chosen difficulty``
    (``Settings.rewards``, ``Settings.difficulty_values``). With the paper's settings: NF 0,
    RR +d, IR +0.5, NR -0.2 d, where d is 1 (easy), 2 (moderate) or 3 (difficult).

    ## Episode End

    Terminated on reaching a terminal state (NF, RR, IR or NR): after one step in the paper's
    model. Truncated only if an episode were to outlast the model's longest possible episode
    (``model.max_steps``), which a well-formed model never does.

    ## Arguments

    ``profile``: a built-in name (``unimpaired``, ``mci``, ``moderate``, ``severe``), the path
    of a profile file, or a loaded ``pwdsim.Profile``. ``engagement``: ``high``, ``medium`` or
    ``low`` (a level the profile has). ``settings``: a ``pwdsim.Settings``, a mapping of its
    fields, or the path of an experiment file; ``None`` for the paper's defaults. Further
    keyword arguments override single settings (``rates=(0.5, 1.0)``). Only the settings of
    the model matter here (``rates``, ``difficulties``, ``difficulty_values``, ``rewards``; and
    ``gamma`` for ``solution()``); the learner's are the agent's business.

    ```python
    import gymnasium
    import pwdsim.gym

    env = gymnasium.make("pwdsim/RepetitiveQuestion-v0", profile="moderate", engagement="medium")
    ```

    Raises ``pwdsim.ProfileError`` for a profile that cannot be read, ``pwdsim.SettingsError``
    for a bad engagement level or setting; ``step`` raises ``InvalidActionError`` (a
    ``ValueError``) for an action outside the action space.

    ## Version History

    * v0: the paper's one-step dialogue.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, profile: Any, engagement: str, settings: Any = None,
                 render_mode: str | None = None, **overrides: Any) -> None:
        unsupported_render_mode(render_mode)
        self.dynamics: Dynamics = load_dynamics(profile, engagement, settings, overrides)
        model = self.dynamics.model
        self.observation_space = spaces.Discrete(model.n_states)
        self.action_space = spaces.Discrete(model.n_actions)
        self.render_mode = None
        self._state: int | None = None
        self._steps = 0
        self._ended = False

    # ---- the Gymnasium API ---------------------------------------------------------------

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        """Start a dialogue: the start state, and an empty info. ``options`` takes no keys."""
        super().reset(seed=seed)
        _no_options(options)
        self._state = start_states(self.dynamics, None, self.np_random)
        self._steps = 0
        self._ended = False
        return self._state, {}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Take action ``action``: the next state, its reward, whether the dialogue ended
        (terminated) or was cut (truncated), and ``info`` with the action's ``rate`` and
        ``difficulty``. Draws one uniform number from ``np_random``."""
        a = check_action(action, self.model.n_actions)
        s = self._state
        if s is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        if self._ended:
            raise gymnasium.error.ResetNeeded(
                "the dialogue has ended; call reset() to start the next one")
        model = self.model
        s2 = int(next_states(self.dynamics.cum, s, a, self.np_random.random()))
        self._state = s2
        self._steps += 1
        terminated = bool(model.terminal[s2])
        truncated = not terminated and self._steps >= model.max_steps
        self._ended = terminated or truncated
        rate, difficulty = model.actions[a]
        info = {"rate": float(rate), "difficulty": difficulty}
        return s2, float(model.reward[s, a, s2]), terminated, truncated, info


def _no_options(options: dict[str, Any] | None) -> None:
    if options:
        from pwdsim.errors import SettingsError

        raise SettingsError(f"reset() takes no options, not {', '.join(map(repr, options))}")
