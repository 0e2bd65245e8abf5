"""Many simulated dialogues at once, on Gymnasium's vector API: ``RepetitiveQuestionVectorEnv``.

One batch axis over N sub-environments, boolean masks instead of Python loops, and the same
``Dynamics`` and sampler (``pwdsim.gym.model.next_states``) as the single environment: a
sub-environment's outcomes have the single environment's distribution, drawn from one generator
for the whole batch (so not the same numbers as N seeded single environments).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from pwdsim.errors import SettingsError
from pwdsim.gym.model import (
    Dynamics,
    ModelAccess,
    check_actions,
    load_dynamics,
    next_states,
    start_states,
    unsupported_render_mode,
)


class RepetitiveQuestionVectorEnv(ModelAccess, VectorEnv):
    """``num_envs`` independent copies of ``RepetitiveQuestionEnv`` (see its docstring for the
    description, spaces, rewards and episode end), stepped together.

    ## Spaces

    ``observation_space``: ``MultiDiscrete([S] * num_envs)``, one dialogue state per
    sub-environment; ``action_space``: ``MultiDiscrete([A] * num_envs)``; the single spaces are
    ``single_observation_space`` and ``single_action_space``.

    ## Autoreset

    ``autoreset_mode`` (a ``gymnasium.vector.AutoresetMode`` or its value): ``NEXT_STEP``
    (Gymnasium's default) restarts an ended sub-environment on the next ``step``, ignoring its
    action there and returning reward 0; ``SAME_STEP`` restarts it in the step that ended it,
    returning the start state, with the ended step's observation in ``info["final_obs"]`` and
    its info in ``info["final_info"]`` (the paper's dialogues end after one step, so with
    ``SAME_STEP`` every step is a whole episode for every sub-environment); ``DISABLED`` leaves
    restarting to ``reset(options={"reset_mask": mask})``, and stepping an ended
    sub-environment is an error.

    ## Info

    As ``SyncVectorEnv`` arranges the single environment's: ``info["rate"]`` (N,) float64 and
    ``info["difficulty"]`` (N,) object, each with its mask (``info["_rate"]``, ...) of the
    sub-environments that took a step.

    ## Arguments

    ``num_envs``, then those of ``RepetitiveQuestionEnv`` (``profile``, ``engagement``,
    ``settings``, setting overrides), and ``autoreset_mode``.
    ``gymnasium.make_vec("pwdsim/RepetitiveQuestion-v0", num_envs=N, profile=...,
    engagement=...)`` builds one. ``reset(seed=...)`` takes one integer seed (or ``None``).
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, profile: Any, engagement: str, settings: Any = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        unsupported_render_mode(render_mode)
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) \
                or num_envs < 1:
            raise SettingsError(f"num_envs must be a whole number of at least 1, not {num_envs!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise SettingsError(
                f"unknown autoreset_mode {autoreset_mode!r}; use one of "
                f"{', '.join(m.value for m in AutoresetMode)} (gymnasium.vector.AutoresetMode)"
            ) from None
        self.dynamics: Dynamics = load_dynamics(profile, engagement, settings, overrides)
        model = self.dynamics.model
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = None
        self.single_observation_space = spaces.Discrete(model.n_states)
        self.single_action_space = spaces.Discrete(model.n_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rates = np.array([rate for rate, _ in model.actions], dtype=np.float64)
        self._difficulties = np.array([d for _, d in model.actions], dtype=object)
        self._states: np.ndarray | None = None
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._ended = np.zeros(self.num_envs, dtype=np.bool_)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start every sub-environment, or those of ``options["reset_mask"]`` (a bool array
        (N,)): the states (N,) int64 and an empty info. ``seed``: one int, or ``None``."""
        if seed is not None and not isinstance(seed, int | np.integer):
            raise SettingsError(f"seed must be one integer for all sub-environments (or None), "
                                f"not {type(seed).__name__}")
        super().reset(seed=seed)
        mask = self._reset_mask(options)
        if self._states is None:
            if not mask.all():
                raise gymnasium.error.ResetNeeded("the first reset() must reset every "
                                                  "sub-environment: give no reset_mask")
            self._states = np.empty(self.num_envs, dtype=np.int64)
        self._start(mask)
        return self._states.copy(), {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        """One step of every sub-environment: states (N,) int64, rewards (N,) float64,
        terminations and truncations (N,) bool, and the info. Draws one uniform number per
        sub-environment that steps, then one per restart whose start is uncertain."""
        model, n = self.model, self.num_envs
        a = check_actions(actions, n, model.n_actions)
        if self._states is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        if self.autoreset_mode == AutoresetMode.DISABLED and self._ended.any():
            raise gymnasium.error.ResetNeeded(
                f"sub-environments {np.flatnonzero(self._ended).tolist()[:10]} have ended and "
                "autoreset is disabled; reset them with reset(options={'reset_mask': mask})")
        restarting = self._ended if self.autoreset_mode == AutoresetMode.NEXT_STEP \
            else np.zeros(n, dtype=np.bool_)
        stepping = ~restarting
        rewards = np.zeros(n, dtype=np.float64)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)

        s, act = self._states[stepping], a[stepping]
        s2 = next_states(self.dynamics.cum, s, act, self.np_random.random(s.shape[0]))
        rewards[stepping] = model.reward[s, act, s2]
        self._states[stepping] = s2
        self._steps[stepping] += 1
        terminated[stepping] = model.terminal[s2]
        truncated[stepping] = ~terminated[stepping] & (self._steps[stepping] >= model.max_steps)
        ended = terminated | truncated

        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            final_obs = np.full(n, None, dtype=object)
            final_obs[ended] = self._states[ended].tolist()
            info = self._action_info(a, stepping & ~ended)
            info.update({"final_obs": final_obs, "_final_obs": ended.copy(),
                         "final_info": self._action_info(a, ended), "_final_info": ended.copy()})
            self._start(ended)
        else:
            info = self._action_info(a, stepping)
            self._ended = ended
        if restarting.any():
            self._start(restarting)
        return self._states.copy(), rewards, terminated, truncated, info

    # ---- helpers ---------------------------------------------------------------------------

    def _start(self, mask: np.ndarray) -> None:
        """Put the sub-environments of ``mask`` (N,) in start states."""
        self._states[mask] = start_states(self.dynamics, int(mask.sum()), self.np_random)
        self._steps[mask] = 0
        self._ended[mask] = False

    def _action_info(self, actions: np.ndarray, mask: np.ndarray) -> dict[str, Any]:
        """The per-step info of the sub-environments of ``mask``, arranged as
        ``SyncVectorEnv`` arranges single environments' infos (zeros or None elsewhere)."""
        if not mask.any():
            return {}
        rate = np.where(mask, self._rates[actions], 0.0)
        difficulty = np.full(self.num_envs, None, dtype=object)
        difficulty[mask] = self._difficulties[actions[mask]]
        return {"rate": rate, "_rate": mask.copy(), "difficulty": difficulty,
                "_difficulty": mask.copy()}

    def _reset_mask(self, options: dict[str, Any] | None) -> np.ndarray:
        """The sub-environments a reset restarts: all, or ``options["reset_mask"]``."""
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise SettingsError(f"reset() takes only the option 'reset_mask', not "
                                f"{', '.join(map(repr, options))}")
        if mask is None:
            return np.ones(self.num_envs, dtype=np.bool_)
        if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                and mask.shape == (self.num_envs,) and mask.any()):
            raise SettingsError(f"options['reset_mask'] must be a numpy bool array of shape "
                                f"({self.num_envs},) with at least one True value")
        return mask.copy()
