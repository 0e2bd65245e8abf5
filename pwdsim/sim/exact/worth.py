"""What a sensor is worth: the optimum with it against the optimum without and with perfect
sensing, and how accurate a sensor must be (docs/sensing.md).

- ``sensor_worth``: for each sensor of a profile alone, and for all together, the certified
  optimum with it (its costs paid; ``pwdsim.sim.exact.sensing``), its **worth** (that optimum
  minus the hidden optimum, the robot without sensors), its **worth if free** (the same with
  its costs set to 0), the **share** of the perfect-sensing gap (oracle - hidden) it closes,
  and, for an on-request sensor, how often the policy behind the lower bound reads it a
  session;
- ``accuracy_curve``: for a symmetric sensor (right with probability a, its wrong readings
  shared evenly) the optimum as a function of a, read at every turn and on request, the
  accuracy needed for 50% and 90% of the value of perfect sensing, and each accuracy's
  break-even cost for every-turn reading (its worth if free over the discounted turns: an
  every-turn sensor's cost is paid every turn, whatever happens, so it lowers the value by
  exactly cost x sum_t gamma^t).

Every value is exact (both bounds computed, no simulation); the value reported is the lower
bound, the value of a policy the robot can play.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from pwdsim.sim.exact.sensing import SensingSolution, solve_sensing
from pwdsim.sim.model.sensing import (
    EVERY_TURN,
    ON_REQUEST,
    SensorSpec,
    sensor_specs,
    symmetric_sensor,
    with_sensors,
)

#: The upper bound's resolution on the accuracy curve: its gap stays under 0.02% of the value
#: on the shipped profiles (against 0.1% asked), at a quarter of the grid of ``solve``.
CURVE_UPPER_RESOLUTION = 48


@dataclass(frozen=True)
class Worth:
    """One set of sensors. ``lower``/``upper`` the certified optimum with them (costs paid),
    ``value`` = ``lower``; ``worth`` = value - hidden; ``worth_if_free`` the same with costs
    0; ``share`` worth over (oracle - hidden) (NaN when that gap is 0); ``reads`` the
    expected reads a session of each on-request sensor, by name."""

    names: tuple[str, ...]
    lower: float
    upper: float
    worth: float
    worth_if_free: float
    share: float
    reads: dict[str, float] = field(default_factory=dict)

    @property
    def value(self) -> float:
        return self.lower


@dataclass(frozen=True)
class SensingWorth:
    """``none``/``none_upper`` the hidden optimum's interval, ``perfect`` the oracle's value;
    ``sensors`` each sensor alone, by name; ``all`` all of them together (None with one)."""

    none: float
    none_upper: float
    perfect: float
    sensors: dict[str, Worth]
    all: Worth | None


def _worth(names, solution: SensingSolution, free: SensingSolution, none: float,
           perfect: float, looks: Sequence[SensorSpec]) -> Worth:
    gap = perfect - none
    worth = solution.lower - none
    return Worth(tuple(names), solution.lower, solution.upper, worth, free.lower - none,
                 worth / gap if gap > 1e-12 else float("nan"),
                 {spec.name: float(r) for spec, r in zip(looks, solution.reads, strict=True)})


def sensor_worth(profile, pomdp, hidden, perfect: float,
                 solve: Callable = solve_sensing) -> SensingWorth:
    """The worth of each of ``profile``'s sensors and of all together, on ``pomdp`` (the
    profile's hidden-engagement POMDP; ``hidden`` its ``BeliefSolution``; ``perfect`` the
    oracle's value)."""
    groups = [[name] for name in profile.sensors]
    if len(groups) > 1:
        groups.append(list(profile.sensors))
    results: list[Worth] = []
    for names in groups:
        specs = sensor_specs(profile, names)
        sensing = with_sensors(pomdp, specs)
        solution = solve(sensing)
        free = solution if all(s.cost == 0 for s in specs) else solve(
            with_sensors(pomdp, sensor_specs(profile, names, free=True)))
        results.append(_worth(names, solution, free, hidden.lower, perfect, sensing.looks))
    alone = {w.names[0]: w for w in results[:len(profile.sensors)]}
    return SensingWorth(hidden.lower, hidden.upper, perfect, alone,
                        results[-1] if len(groups) > 1 else None)


@dataclass(frozen=True)
class CurvePoint:
    """One accuracy: the optimum read at every turn (``every``: lower, upper) and on request
    (``on_request``: lower, upper, reads a session), each with the curve's ``cost`` paid;
    ``break_even`` the every-turn cost per reading at which the sensor stops paying."""

    accuracy: float
    every: tuple[float, float]
    on_request: tuple[float, float]
    reads: float
    break_even: float


@dataclass(frozen=True)
class AccuracyCurve:
    """``points`` by accuracy; ``none`` the hidden optimum, ``perfect`` the oracle's; ``cost``
    per reading; ``needed[kind][share]`` the accuracy at which the sensor read ``kind``
    (``every-turn``, ``on-request``) first recovers ``share`` (0.5, 0.9) of the value of
    perfect sensing (linear between points; None if it never does on the curve)."""

    points: list[CurvePoint]
    none: float
    perfect: float
    cost: float
    turns: int
    needed: dict[str, dict[float, float | None]]


def _needed(accuracies: np.ndarray, values: np.ndarray, target: float) -> float | None:
    above = np.flatnonzero(values >= target - 1e-12)
    if not len(above):
        return None
    k = int(above[0])
    if k == 0:
        return float(accuracies[0])
    a0, a1, v0, v1 = accuracies[k - 1], accuracies[k], values[k - 1], values[k]
    return float(a0 + (a1 - a0) * (target - v0) / (v1 - v0)) if v1 > v0 else float(a1)


def accuracy_curve(pomdp, hidden: float, perfect: float, accuracies: Sequence[float],
                   cost: float = 0.0, *, upper_resolution: int = CURVE_UPPER_RESOLUTION,
                   progress: Callable[[int, int], None] | None = None) -> AccuracyCurve:
    """The optimum with a symmetric sensor at each of ``accuracies`` (every-turn and
    on-request, ``cost`` a reading), on ``pomdp`` (its hidden optimum ``hidden``, its oracle's
    value ``perfect``); ``progress(done, total)`` after each accuracy."""
    n = pomdp.n_states
    weight = float(sum(pomdp.gamma ** t for t in range(pomdp.horizon)))
    points = []
    for k, a in enumerate(accuracies):
        every = solve_sensing(with_sensors(pomdp, [symmetric_sensor(n, a, levels=pomdp.states)]),
                              upper_resolution=upper_resolution)
        look = solve_sensing(with_sensors(pomdp, [symmetric_sensor(
            n, a, cost=cost, when=ON_REQUEST, levels=pomdp.states)]),
            upper_resolution=upper_resolution)
        paid = cost * weight
        points.append(CurvePoint(float(a), (every.lower - paid, every.upper - paid),
                                 (look.lower, look.upper), float(look.reads[0]),
                                 max(0.0, (every.lower - hidden) / weight)))
        if progress is not None:
            progress(k + 1, len(accuracies))
    xs = np.array([p.accuracy for p in points])
    needed: dict[str, dict[float, float | None]] = {}
    for kind, values in ((EVERY_TURN, np.array([p.every[0] for p in points])),
                         (ON_REQUEST, np.array([p.on_request[0] for p in points]))):
        needed[kind] = {share: _needed(xs, values, hidden + share * (perfect - hidden))
                        for share in (0.5, 0.9)}
    return AccuracyCurve(points, hidden, perfect, float(cost), pomdp.horizon, needed)


def profile_sensor_worth(profile, settings, session=None, refs=None) -> SensingWorth:
    """``sensor_worth`` of a profile with dynamics and sensors under ``settings`` (its first
    session's POMDP, under progression). ``session`` and ``refs``: the profile's
    ``session_references`` when the caller has them already (``pwdsim solve``: the hidden
    solution is then the one it solved, not solved again)."""
    from pwdsim.sim.exact.oracle import hidden_solution, session_references

    if session is None or refs is None:
        session, refs = session_references(profile, settings)
    pomdp, hidden = hidden_solution(session)
    return sensor_worth(profile, pomdp, hidden, refs.oracle_value)


def accuracies_between(low: float, high: float, steps: int) -> list[float]:
    """``steps`` accuracies evenly from ``low`` to ``high`` (both included; one: ``high``)."""
    if steps == 1:
        return [float(high)]
    return [float(a) for a in np.linspace(low, high, steps)]


def profile_accuracy_curve(profile, settings, accuracies: Sequence[float], cost: float = 0.0,
                           progress: Callable[[int, int], None] | None = None) -> AccuracyCurve:
    """``accuracy_curve`` on a profile with dynamics (its own sensors, if any, are not used:
    the curve is of a symmetric sensor). ``SettingsError`` for an accuracy outside
    [1 / levels, 1] or a negative cost."""
    from pwdsim.errors import SettingsError
    from pwdsim.sim.exact.oracle import hidden_solution, session_references

    session, refs = session_references(profile, settings)
    n = len(session.levels)
    bad = [a for a in accuracies if not (1.0 / n - 1e-9 <= a <= 1.0)]
    if bad:
        raise SettingsError(f"accuracy {bad[0]:g} is outside {1 / n:.3f}..1: with {n} levels, "
                            f"a sensor right less often than 1/{n} reads worse than a guess")
    if not (cost >= 0 and np.isfinite(cost)):
        raise SettingsError(f"cost {cost:g} must be a number from 0")
    pomdp, hidden = hidden_solution(session)
    return accuracy_curve(pomdp, hidden.lower, refs.oracle_value, accuracies, cost,
                          progress=progress)
