"""The kernels' loops on episodes longer than the paper's one step, Q-learning's own and the
general one (which every other learner runs in, and Q-learning when forced): the return they
report is discounted, and the regret their choices forgo adds up with it to V*.

(A start state drawn at random each episode is tested in ``test_engine.py``.) The model is
small enough that the numbers the kernel reports follow by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from pwdsim.sim.model.mdp import DialogueModel
from pwdsim.sim.engine.replicas import run_replica
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.settings import Settings


def _model(transition, reward, terminal, start, max_steps) -> DialogueModel:
    n_states, n_actions = transition.shape[:2]
    return DialogueModel(
        states=tuple(f"s{i}" for i in range(n_states)),
        actions=tuple((1.0, "easy") for _ in range(n_actions)),
        transition=transition, reward=reward, terminal=np.array(terminal),
        start=np.array(start, dtype=np.float64), start_state=0, max_steps=max_steps,
        engagement="high", profile_name="by-hand",
    )


@pytest.mark.parametrize("general", [False, True], ids=["q-kernel", "general-kernel"])
@pytest.mark.parametrize(("gamma", "expected"), [(1.0, 3.0), (0.5, 2.0), (0.0, 1.0)])
def test_a_two_step_return_is_discounted(gamma, expected, general):
    """s0 -> s1 with reward 1 (either action), then s1 -> end with reward 2 for the first
    action and 0 for the second. V*(s0) = 1 + 2 gamma. An episode that takes the second action
    in s1 returns 1 and forgoes 2 gamma, and the kernel's choice regret counts exactly that
    (the gap 2, discounted by gamma at the second step), so in every epoch the mean return
    plus the mean choice regret is V*, whatever was chosen. An undiscounted return or regret
    would give 1 + 2 and 2 instead of 1 + 2 gamma and 2 gamma."""
    p = np.zeros((3, 2, 3))
    p[0, :, 1] = p[1, :, 2] = p[2, :, 2] = 1.0
    r = np.zeros((3, 2, 3))
    r[0, :, 1] = 1.0
    r[1, 0, 2] = 2.0
    model = _model(p, r, [False, False, True], [1.0, 0.0, 0.0], 2)
    # Q-learning exploring always (epsilon 1) chooses uniformly, as the paper's agent compiled;
    # in its own kernel and in the general one that every other learner runs in.
    settings = Settings(epsilon=1.0, gamma=gamma, epochs=4, episodes_per_epoch=50)
    run = run_replica(make_job(model, settings), replica_generator(3, 1), general=general)
    v_star = 1 + gamma * 2
    assert v_star == expected
    np.testing.assert_allclose(run.curves["average_return"] + run.curves["choice_regret"],
                               v_star, rtol=0, atol=1e-12)
    if gamma > 0:
        # a uniform choice in s1: about half the episodes forgo 2 gamma, none forgoes all
        regret = run.curves["choice_regret"]
        assert 0 < regret.min() and regret.max() < 2 * gamma
    else:
        assert (run.curves["choice_regret"] == 0).all()
