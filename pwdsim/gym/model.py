"""What the Gymnasium environments step through: the engine's compiled model, and its sampler.

Both environments (``pwdsim.gym.env`` and ``pwdsim.gym.vector``) are built here from the same
arguments, over ``pwdsim.sim.model.mdp.compile_model``: the probabilities and rewards an agent meets
through Gymnasium are the arrays the engine and the exact solver read, not a copy of them.
Also the checks both apply to their arguments and actions, and the read-only view of the model
both offer (``ModelAccess``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike
from typing import Any

import gymnasium
import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.model.mdp import DialogueModel, compile_model, cumulative


class InvalidActionError(gymnasium.error.InvalidAction, ValueError):
    """An action outside the action space was given to ``step``."""


@dataclass(frozen=True, eq=False)
class Dynamics:
    """A compiled model with the arrays its environments sample from. S states, A actions.

    ``model``: the engine's ``DialogueModel``; ``settings``: the ``Settings`` it was compiled
    with; ``cum`` (S, A, S): cumulative rows of ``model.transition``, each ending in exactly 1.0
    (``pwdsim.sim.model.mdp.cumulative``, the engine's own rule); ``start_cum`` (S,): the same for
    ``model.start``; ``fixed_start``: the start state when it is certain (then starting draws
    no random number, as in the engine), else -1.
    """

    model: DialogueModel
    settings: Any
    cum: np.ndarray
    start_cum: np.ndarray
    fixed_start: int


def resolve_settings(settings: Any = None, overrides: Mapping[str, Any] | None = None):
    """The ``Settings`` of an environment: ``settings`` (a ``Settings``, a mapping of fields,
    or the path of an experiment file; ``None`` for the paper's defaults), overlaid by
    ``overrides`` (keyword arguments naming ``Settings`` fields).

    Raises ``SettingsError``, one line per mistake, naming the setting.
    """
    from pydantic import ValidationError

    from pwdsim.profiles.diagnostics import Positions, from_validation_error
    from pwdsim.sim.settings import Settings
    from pwdsim.sim.settings_file import load_settings

    if isinstance(settings, Settings) and not overrides:
        return settings
    if settings is None:
        base: dict[str, Any] = {}
    elif isinstance(settings, Settings):
        base = settings.model_dump()
    elif isinstance(settings, Mapping):
        base = dict(settings)
    elif isinstance(settings, str | PathLike):
        base = load_settings(settings).model_dump()  # errors name the file and line
    else:
        raise SettingsError(
            f"settings must be a pwdsim.Settings, a mapping of its fields or the path of an "
            f"experiment file, not {type(settings).__name__}"
        )
    data = {**base, **dict(overrides or {})}
    try:
        return Settings.model_validate(data)
    except ValidationError as exc:
        diagnostics = from_validation_error(
            exc, file="<settings>", data=data, positions=Positions(), model=Settings,
            settings=True,
        )
    raise SettingsError(problems=[
        f"error: setting {d.where}: {d.message}" if d.where else f"error: settings: {d.message}"
        for d in diagnostics
    ])


def load_dynamics(profile: Any, engagement: Any, settings: Any = None,
                  overrides: Mapping[str, Any] | None = None) -> Dynamics:
    """The ``Dynamics`` of ``profile`` (a built-in name, a path, or a loaded ``Profile``) at
    ``engagement`` under ``resolve_settings(settings, overrides)``.

    Raises ``ProfileError`` for a profile that cannot be read or is invalid, ``SettingsError``
    for a bad engagement level or setting.
    """
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.model import Profile

    if not isinstance(profile, str | PathLike | Profile):
        raise SettingsError(
            f"profile must be a built-in name ({_builtin_names()}), the path of a profile file "
            f"or a loaded pwdsim Profile, not {type(profile).__name__}"
        )
    resolved = resolve_settings(settings, overrides)
    model = compile_model(load_profile(profile), engagement, resolved)
    certain = np.flatnonzero(model.start == 1.0)
    return Dynamics(
        model=model,
        settings=resolved,
        cum=_frozen(cumulative(model.transition)),
        start_cum=_frozen(cumulative(model.start)),
        fixed_start=int(certain[0]) if certain.size else -1,
    )


def next_states(cum: np.ndarray, states, actions, u) -> np.ndarray:
    """The next states after ``actions`` in ``states``, for uniform draws ``u`` in [0, 1): for
    each, the first ``j`` with ``u < cum[s, a, j]``, the engine's rule (``pwdsim.sim.engine.kernel.
    sample_row``). ``cum``: (S, A, S); ``states``, ``actions``, ``u``: one shape (N,) or ();
    returns int64 of that shape.

    Counting the entries ``<= u`` of a non-decreasing row that ends in exactly 1.0 gives that
    first index, for a whole batch at once.
    """
    rows = cum[states, actions]
    return (np.asarray(u)[..., None] >= rows).sum(axis=-1, dtype=np.int64)


def start_states(dynamics: Dynamics, n: int | None, rng: np.random.Generator):
    """``n`` start states (an int64 array (n,)), or one (an ``int``) when ``n`` is ``None``.
    Draws nothing from ``rng`` when the start is certain, else one uniform per state."""
    if dynamics.fixed_start >= 0:
        if n is None:
            return dynamics.fixed_start
        return np.full(n, dynamics.fixed_start, dtype=np.int64)
    u = rng.random() if n is None else rng.random(n)
    drawn = (np.asarray(u)[..., None] >= dynamics.start_cum).sum(axis=-1, dtype=np.int64)
    return int(drawn) if n is None else drawn


class ModelAccess:
    """What an environment is, read-only, for agents and reports: the compiled model, its
    settings, the names of states and actions, and the exact optimum. Needs ``self.dynamics``."""

    dynamics: Dynamics

    @property
    def model(self) -> DialogueModel:
        """The engine's compiled ``pwdsim.sim.model.mdp.DialogueModel`` this environment samples."""
        return self.dynamics.model

    @property
    def settings(self):
        """The ``pwdsim.Settings`` the model was compiled with."""
        return self.dynamics.settings

    @property
    def states(self) -> tuple[str, ...]:
        """The name of each observation, by index (``Q``, ``NF``, ``RR``, ``IR``, ``NR``)."""
        return self.model.states

    @property
    def actions(self) -> tuple[tuple[float, str], ...]:
        """The (rate, difficulty) of each action, by index."""
        return self.model.actions

    def action_label(self, action: int) -> str:
        """Action ``action`` the way the paper writes it, e.g. ``[1.0, D]``."""
        return self.model.action_label(check_action(action, self.model.n_actions))

    def solution(self):
        """The exact optimum of this model (``pwdsim.sim.exact.solve.Solution``): ``q`` (A,) is
        Q*(start, a), ``v_star`` the optimal V(Question), with the settings' ``gamma``."""
        from pwdsim.sim.exact.solve import solution_of

        return solution_of(self.model, float(self.settings.gamma))


def check_action(action: Any, n_actions: int) -> int:
    """``action`` as an ``int``, if it is an integer (or a 0-d integer array) in
    ``0..n_actions-1``; else ``InvalidActionError``. A bool is not an action."""
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action.item()
    if isinstance(action, bool) or not isinstance(action, int | np.integer) \
            or not 0 <= action < n_actions:
        raise InvalidActionError(
            f"invalid action {action!r} ({type(action).__name__}): an action is an integer "
            f"from 0 to {n_actions - 1}, the index of a (rate, difficulty) pair in env.actions")
    return int(action)


def check_actions(actions: Any, n_envs: int, n_actions: int) -> np.ndarray:
    """``actions`` as an int64 array (n_envs,), if it is one integer action per environment;
    else ``InvalidActionError`` naming the first bad one."""
    array = np.asarray(actions)
    if array.shape != (n_envs,) or not (np.issubdtype(array.dtype, np.integer)
                                         and array.dtype != np.bool_):
        raise InvalidActionError(
            f"invalid actions: expected {n_envs} integer actions (an array of shape "
            f"({n_envs},)), got {'dtype ' + str(array.dtype) + ', ' if array.size else ''}"
            f"shape {array.shape}")
    bad = np.flatnonzero((array < 0) | (array >= n_actions))
    if bad.size:
        raise InvalidActionError(
            f"invalid action {array[bad[0]]!r} for environment {bad[0]} ({bad.size} invalid in "
            f"all): an action is an integer from 0 to {n_actions - 1}, the index of a "
            "(rate, difficulty) pair in env.actions")
    return array.astype(np.int64, copy=False)


def unsupported_render_mode(render_mode: str | None) -> None:
    """Raise ``SettingsError`` unless ``render_mode`` is ``None``: nothing here renders."""
    if render_mode is not None:
        raise SettingsError(f"render_mode {render_mode!r} is not supported: these environments "
                            "do not render; leave render_mode unset")


def _builtin_names() -> str:
    from pwdsim.profiles.builtin import builtin_profiles

    return ", ".join(builtin_profiles())


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
