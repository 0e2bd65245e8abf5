"""The hidden-engagement POMDP with sensors: readings of engagement, each noisy, each costed.

The semantics (docs/sensing.md): at the start of each turn, before the robot chooses, every
``every-turn`` sensor gives one reading of the person's engagement at that turn, drawn from its
row for the true level, independently of everything else given that level, and costs its
``cost``; then the robot may read ``on-request`` sensors, one at a time (each at most once a
turn), each decision knowing the readings so far, paying each read's cost; then it asks.

``Sensing`` holds it over the base ``Pomdp`` (``pwdsim.sim.model.pomdp``): the every-turn
sensors as one joint reading ``every`` (E, R), R the product of their reading counts (R = 1,
a column of ones, without any), and the on-request sensors ``looks[j]`` (E, R_j). Every-turn
readings of the next turn are folded into the observation of this turn:
``kernel[e, a, (o, r), e'] = base.kernel[e, a, o, e'] * every[e', r]`` (``observed``), and the
first turn's reading into the start. Its solver is ``pwdsim.sim.exact.sensing``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.sim.model.pomdp import Pomdp

#: When a sensor is read, as the profile format names it.
EVERY_TURN, ON_REQUEST = "every-turn", "on-request"


@dataclass(frozen=True)
class SensorSpec:
    """One sensor, compiled: ``rows`` (E, R) with ``rows[e, r]`` the probability of reading r
    when the person is at level e (R = E for a profile's sensor: it reads a level), ``cost``
    per reading, ``when`` every-turn or on-request, ``readings`` the names of the readings."""

    name: str
    rows: np.ndarray
    cost: float
    when: str
    readings: tuple[str, ...]


def sensor_specs(profile, names=None, *, free: bool = False) -> tuple[SensorSpec, ...]:
    """The sensors of ``profile`` (those in ``names``, in the profile's order; all when None);
    with ``free``, every cost set to 0. ``SettingsError`` for a name the profile lacks."""
    sensors = profile.sensors or {}
    chosen = list(sensors) if names is None else list(names)
    unknown = [n for n in chosen if n not in sensors]
    if unknown:
        have = ", ".join(sensors) or "none"
        raise SettingsError(f"profile {profile.name!r} has no sensor {unknown[0]!r} (it has "
                            f"{have})")
    levels = profile.levels
    return tuple(SensorSpec(name, np.array(sensors[name].rows(levels), dtype=np.float64),
                            0.0 if free else float(sensors[name].cost), sensors[name].when,
                            tuple(levels))
                 for name in sensors if name in chosen)


def symmetric_sensor(n_levels: int, accuracy: float, *, cost: float = 0.0,
                     when: str = EVERY_TURN, name: str = "sensor",
                     levels: tuple[str, ...] | None = None) -> SensorSpec:
    """A sensor right with probability ``accuracy``, its wrong readings shared evenly: rows
    (E, E) with ``accuracy`` on the diagonal and ``(1 - accuracy) / (E - 1)`` elsewhere."""
    if n_levels == 1:
        rows = np.ones((1, 1))
    else:
        rows = np.full((n_levels, n_levels), (1.0 - accuracy) / (n_levels - 1))
        np.fill_diagonal(rows, accuracy)
    return SensorSpec(name, rows, float(cost), when,
                      levels or tuple(f"level {e}" for e in range(n_levels)))


@dataclass(frozen=True, eq=False)
class Sensing:
    """The base POMDP with sensors. E levels, R joint every-turn readings, m on-request sensors.

    ``base`` the POMDP without readings; ``every`` (E, R) the joint every-turn reading (one
    column of ones without every-turn sensors); ``every_cost`` what the every-turn readings
    of one turn cost together; ``every_names`` their sensors; ``every_readings`` (R,) the
    name of each joint reading (the sensors' readings joined by ``+``); ``looks`` the
    on-request sensors."""

    base: Pomdp
    every: np.ndarray
    every_cost: float
    every_names: tuple[str, ...]
    every_readings: tuple[str, ...]
    looks: tuple[SensorSpec, ...]

    @property
    def n_readings(self) -> int:
        return int(self.every.shape[1])

    def observed(self) -> np.ndarray:
        """The kernel with the next turn's every-turn reading in the observation:
        (E, A, O * R, E), observation index ``o * R + r``."""
        k = self.base.kernel[..., None, :] * self.every.T[None, None, None, :, :]
        n_e, n_a, n_o = self.base.kernel.shape[:3]
        return np.ascontiguousarray(k.reshape(n_e, n_a, n_o * self.n_readings, n_e))

    def start_readings(self) -> tuple[np.ndarray, np.ndarray]:
        """The first turn's every-turn reading: its probability (R,) and the belief after it
        (R, E) (the start belief itself where the probability is 0)."""
        joint = self.base.start[None, :] * self.every.T  # (R, E)
        p = joint.sum(axis=1)
        safe = np.where(p > 0, p, 1.0)
        post = np.where(p[:, None] > 0, joint / safe[:, None], self.base.start[None, :])
        return p, post

    def discounted_turns(self) -> float:
        """sum over turns t of gamma^t: what a cost paid at every turn weighs."""
        return float(sum(self.base.gamma ** t for t in range(self.base.horizon)))


def with_sensors(base: Pomdp, sensors: tuple[SensorSpec, ...] | list[SensorSpec]) -> Sensing:
    """``base`` with ``sensors``: the every-turn ones joined into one reading (independent
    given the level, so the joint row is the product of their rows), the on-request ones kept
    apart, in the order given."""
    n_e = base.n_states
    for spec in sensors:
        if spec.rows.shape[0] != n_e:
            raise SettingsError(f"sensor {spec.name!r} has {spec.rows.shape[0]} rows, the "
                                f"POMDP {n_e} levels")
        if spec.when not in (EVERY_TURN, ON_REQUEST):
            raise SettingsError(f"sensor {spec.name!r}: when is {spec.when!r}; use "
                                f"{EVERY_TURN} or {ON_REQUEST}")
    every = [s for s in sensors if s.when == EVERY_TURN]
    joint = np.ones((n_e, 1))
    names: list[str] = [""]
    for spec in every:
        joint = (joint[:, :, None] * spec.rows[:, None, :]).reshape(n_e, -1)
        names = [f"{a}+{b}" if a else b for a, b in itertools.product(names, spec.readings)]
    return Sensing(base, np.ascontiguousarray(joint), float(sum(s.cost for s in every)),
                   tuple(s.name for s in every), tuple(names),
                   tuple(s for s in sensors if s.when == ON_REQUEST))
