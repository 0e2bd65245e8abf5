"""A fit's sensors: the reading rows it used, given (``fit --sensors PROFILE``) or estimated
(``fit --estimate-sensors NAMES``), with the counts and intervals of the estimated ones.

An estimated row is the posterior mean of its (expected) reading counts under a Dirichlet
prior of ``prior`` per reading, the fit's ``--prior`` (Jeffreys' 0.5 by default): the same
prior as the responses' and the dynamics', for the same reasons. It keeps every reading's
probability positive, which EM needs (a 0 in a reading row is a fixed point EM can never
leave, and a reading once given probability 0 at a level would rule that level out at every
turn it is seen); it is the reference prior of a multinomial, whose intervals are close to
95% confidence intervals; and it is weak: 0.5 of a reading per row against the hundreds of
turns behind each row of a log of a few dozen sessions. Each row's interval is the
equal-tailed 95% interval of the Dirichlet posterior's marginal, as for the responses
(``pwdsim.data.fit.credible``); for a fit over hidden engagement it takes the expected counts
as observed, so it is too narrow.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError


@dataclass
class SensorFit:
    """One sensor of a fit over L levels: ``rows`` (L, L), row e the reading's distribution
    at level e; for an estimated sensor, ``counts`` (L, L) its (expected) counts of (level,
    reading) and ``interval`` (L, L, 2) each probability's 95% interval; for a given one,
    None, and ``source`` the profile the rows came from. ``when``: the sensor's ``when`` (a
    given sensor's own; an estimated one's every-turn when its column is filled on every turn
    of the log, on-request otherwise); ``cost`` the given sensor's cost (None when
    estimated: a log does not say what a reading costs)."""

    name: str
    rows: np.ndarray
    estimated: bool
    when: str
    counts: np.ndarray | None = None
    interval: np.ndarray | None = None
    source: str | None = None
    cost: float | None = None


def estimated_fit(name: str, counts: np.ndarray, prior: float, every_turn: bool) -> SensorFit:
    """The ``SensorFit`` of a sensor whose rows are estimated from ``counts`` (L, L)."""
    from pwdsim.data.fit import credible
    from pwdsim.data.hidden import posterior_rows

    return SensorFit(name, posterior_rows(counts, prior), True,
                     "every-turn" if every_turn else "on-request", counts,
                     credible(counts, prior))


def given_fits(profile, levels: tuple[str, ...]) -> list[SensorFit]:
    """The ``SensorFit`` of each of ``profile``'s sensors, its rows over ``levels``."""
    return [SensorFit(name, np.array(s.rows(levels)), False, s.when, source=profile.name,
                      cost=float(s.cost))
            for name, s in profile.sensors.items()]


def check_estimated_names(names: tuple[str, ...], given: tuple[str, ...]) -> None:
    """``SettingsError`` unless ``names`` (``--estimate-sensors``) are distinct sensor names,
    none of them also given (``--sensors``) nor a column a log already has."""
    from pwdsim.data.logs import COLUMNS, POLICY_COLUMNS
    from pwdsim.profiles.model import SENSOR_NAME

    seen: set[str] = set()
    for name in names:
        if not re.fullmatch(SENSOR_NAME, name) or len(name) > 40:
            raise SettingsError(f"--estimate-sensors: {name!r} is not a sensor's name; a name "
                                "is letters, digits and '-' (at most 40), as the log's column "
                                "is headed: camera, eeg, heart-rate")
        if name.lower() in COLUMNS + POLICY_COLUMNS:
            raise SettingsError(f"--estimate-sensors: {name!r} is one of a log's own columns, "
                                "not a sensor's; name the columns that hold readings")
        if name.lower() in seen:
            raise SettingsError(f"--estimate-sensors names {name!r} twice; name each once")
        if name.lower() in (g.lower() for g in given):
            raise SettingsError(f"sensor {name!r} is both in --sensors (its rows given) and in "
                                "--estimate-sensors (its rows estimated); choose one")
        seen.add(name.lower())


def check_readings_levels(turns, levels: tuple[str, ...], names: tuple[str, ...],
                          display: str) -> None:
    """``SettingsError`` when a sensor reads a level the fit does not have (``levels``: those
    annotated, when some are): its row could not be written, and the reading's level would
    have no row to be evidence of."""
    from pwdsim.vocab import ENGAGEMENT_LEVELS

    if turns.readings is None:
        return
    for j, name in enumerate(names):
        seen = set()
        for r in turns.readings.values():
            seen |= {int(x) for x in np.unique(r[..., j]) if x >= 0}
        outside = [ENGAGEMENT_LEVELS[i] for i in sorted(seen)
                   if ENGAGEMENT_LEVELS[i] not in levels]
        if outside:
            raise SettingsError(
                f"{display}: sensor {name} reads {', '.join(outside)}, a level the fit does not "
                f"have (it fits {', '.join(levels)}, the levels annotated); annotate some turns "
                f"at {', '.join(outside)}, or leave the column out")


def every_turn(turns, j: int) -> bool:
    """Whether sensor ``j``'s column has a reading on every turn of ``turns``."""
    return all(bool((r[..., j] >= 0).all()) for r in turns.readings.values())
