"""pwdsim's simulated people as Gymnasium environments, for any reinforcement-learning library.

Importing this package registers ``pwdsim/RepetitiveQuestion-v0`` with Gymnasium (1.x has no
entry-point plugins, so the import is what registers it)::

    import gymnasium
    import pwdsim.gym

    env = gymnasium.make("pwdsim/RepetitiveQuestion-v0", profile="moderate", engagement="medium")
    envs = gymnasium.make_vec("pwdsim/RepetitiveQuestion-v0", num_envs=64,
                              profile="moderate", engagement="medium")

``RepetitiveQuestionEnv`` (``pwdsim.gym.env``) documents the environment under Gymnasium's
headings; ``RepetitiveQuestionVectorEnv`` (``pwdsim.gym.vector``) is its batched form.
Both sample the engine's compiled model (``pwdsim.sim.model.mdp.compile_model``). Gymnasium is an
optional dependency: ``pip install '.[gym]'`` from a clone of pwdsim (the message of a
missing Gymnasium gives the command that works where pwdsim is installed).
"""

from __future__ import annotations

#: The Gymnasium versions this package is written for.
GYMNASIUM_REQUIREMENT = ">=1.0,<2"

from pwdsim.errors import install_command  # noqa: E402

try:
    import gymnasium
except ImportError as exc:
    raise ImportError(
        "pwdsim.gym needs Gymnasium 1.x, which is not installed; install it with "
        f"{install_command('gym')}", name=exc.name,
    ) from None

if int(gymnasium.__version__.split(".")[0]) != 1:
    raise ImportError(
        f"pwdsim.gym needs Gymnasium 1.x, but Gymnasium {gymnasium.__version__} is installed; "
        f"install a 1.x version with {install_command('gym')}"
    )

from pwdsim.gym.env import RepetitiveQuestionEnv  # noqa: E402
from pwdsim.gym.model import InvalidActionError  # noqa: E402
from pwdsim.gym.vector import RepetitiveQuestionVectorEnv  # noqa: E402

#: The id to give ``gymnasium.make`` and ``gymnasium.make_vec``.
ENV_ID = "pwdsim/RepetitiveQuestion-v0"

if ENV_ID not in gymnasium.registry:  # importing twice (or reloading) must not warn
    gymnasium.register(
        id=ENV_ID,
        entry_point="pwdsim.gym.env:RepetitiveQuestionEnv",
        vector_entry_point="pwdsim.gym.vector:RepetitiveQuestionVectorEnv",
        nondeterministic=False,
    )

__all__ = ["ENV_ID", "InvalidActionError", "RepetitiveQuestionEnv", "RepetitiveQuestionVectorEnv"]
