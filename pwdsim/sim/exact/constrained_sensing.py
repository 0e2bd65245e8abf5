"""The constrained optimum with engagement hidden and sensors read: the certified interval of
``pwdsim.sim.exact.constrained_hidden``, on the POMDP with readings of
``pwdsim.sim.model.sensing``.

The robot sees the outcomes and the readings (every-turn sensors as observations, on-request
sensors as look decisions at the start of a turn) and must keep the safety limits in
expectation. The duality is the same as without sensors: for multipliers ``lambda >= 0``, the
POMDP with readings whose reward is ``r - sum_k lambda_k c_k`` (``c_k`` a turn's count of
limit k, undiscounted; the readings' costs paid as in ``r``) is an ordinary POMDP with
readings, and the sensing solver (``pwdsim.sim.exact.sensing.solve_sensing``, given that
reward as its ``Objective``) bounds it:

- **lower bound**: its point-based plan, each alpha-vector carrying the plan's reward and
  counts beside its Lagrangian value (``Objective.parts``), so the plan's value, low turns,
  calls and reads are exact; ``solve_constrained_hidden``'s column generation mixes such
  plans once a session into the best mixture that keeps every limit (a policy the robot can
  play);
- **upper bound**: ``min over lambda of U(lambda) + lambda . L``, ``U`` the sensing solver's
  Freudenthal bound of the Lagrangian optimum (weak duality: for a policy that keeps the
  limits, ``R <= R - lambda . (C - L) <= U(lambda) + lambda . L``).

The belief points are ``constrained_hidden``'s (the grid of ``RESOLUTION`` and the beliefs the
base POMDP reaches in ``REACH_DEPTH`` turns) with the start's posteriors after the readings,
so that a sensor whose rows are all the same gives ``constrained_hidden``'s interval.
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.exact.constrained_hidden import (
    REACH_DEPTH,
    RESOLUTION,
    SEARCH_RESOLUTION,
    UPPER_RESOLUTION,
    Counts,
    Plan,
)
from pwdsim.sim.exact.sensing import FINE_READINGS, Objective, LayeredUpper, belief_points
from pwdsim.sim.model.sensing import Sensing


class SensingLagrangianSolver(Counts):
    """Both bounds of the Lagrangian relaxations of a POMDP with readings (``sensing``), for
    any multipliers; the belief points and the upper bound's grids are built once.
    ``resolution`` and ``upper_resolution`` as ``LagrangianSolver``'s; past ``FINE_READINGS``
    joint every-turn readings both upper grids are halved (as ``solve_sensing``'s)."""

    def __init__(self, sensing: Sensing, names: list[str], resolution: int = RESOLUTION,
                 upper_resolution: int = UPPER_RESOLUTION,
                 search_resolution: int = SEARCH_RESOLUTION):
        super().__init__(sensing.base, names)
        if REACH_DEPTH != 2:  # pragma: no cover - belief_points reaches two turns
            raise AssertionError("belief_points reaches two turns; REACH_DEPTH changed")
        self.sensing, self.kernel = sensing, sensing.observed()
        self.points = belief_points(sensing, resolution)
        coarse = sensing.n_readings > FINE_READINGS
        self.resolutions = {"search": search_resolution // (2 if coarse else 1),
                            "final": upper_resolution // (2 if coarse else 1)}
        self._grids: dict[str, LayeredUpper] = {}

    def objective(self, lam: np.ndarray) -> Objective:
        """The Lagrangian objective at ``lam``: its reward in turn units (a count at turn t
        weighs ``lam / gamma^t``, so that the counts are undiscounted), the components carried
        the reward (in a session's units, the readings' costs paid) and each count."""
        sensing, base = self.sensing, self.sensing.base
        t_, m = base.horizon, len(sensing.looks)
        w = self.reward_weight
        weighed = np.tensordot(lam, self.costs[self.limited], axes=1)  # (E, A), a session's
        reward = w * base.reward[None] - weighed[None] / self.scale[:, None, None]
        look_cost = np.array([s.cost for s in sensing.looks], dtype=np.float64)
        every = sensing.every_cost * sensing.discounted_turns()
        parts = np.concatenate([(self.scale[:, None, None] * base.reward[None])[:, None],
                                np.broadcast_to(self.costs, (t_, *self.costs.shape))], axis=1)
        part_looks = np.zeros((t_, parts.shape[1], m))
        part_looks[:, 0, :] = -self.scale[:, None] * look_cost[None, :]
        return Objective(reward, np.broadcast_to(w * look_cost, (t_, m)), w * every, parts,
                         part_looks, np.concatenate([[every], np.zeros(len(self.counted))]))

    def plan(self, lam: np.ndarray) -> Plan:
        """The point-based plan of the Lagrangian POMDP with readings at ``lam``, with its exact
        value, counts and reads."""
        from pwdsim.sim.exact.sensing import solve_sensing

        solution = solve_sensing(self.sensing, objective=self.objective(lam), points=self.points,
                                 upper=False)
        parts = solution.parts
        return Plan(float(parts[0]),
                    {n: float(parts[1 + i]) for i, n in enumerate(self.counted)},
                    dict(zip(self.names, map(float, lam), strict=True)),
                    {s.name: float(r) for s, r in zip(self.sensing.looks, solution.reads,
                                                      strict=True)})

    def upper(self, lam: np.ndarray, which: str = "final") -> float:
        """``U(lam)``: the sensing solver's upper bound of the Lagrangian optimum on grid
        ``which`` (``"search"`` or ``"final"``)."""
        if self.sensing.base.horizon == 0:
            return 0.0
        objective = self.objective(lam)
        if which not in self._grids:
            self._grids[which] = LayeredUpper(self.sensing, self.kernel, self.resolutions[which],
                                        objective)
        else:
            self._grids[which].backup(objective)
        return self._grids[which].start()
