"""Perturbed copies of a profile: plausible people near a given one, each valid as a profile.

Copy ``i`` (0-based) of a profile draws from its own generator,
``Generator(PCG64(SeedSequence(seed, spawn_key=(i,))))``, so that it depends only on the
recorded seed and its index, not on how many copies are made. A draw moves each cell's
``relevant`` and ``irrelevant`` rate by independent uniform amounts in ``[-spread, spread]``,
clips ``relevant`` to [0, 1] and ``irrelevant`` to [0, 1 - relevant] (a rate at a bound, the
unimpaired user's 1.0, stays inside: a copy's rate there is the bound with probability about
one half), and rounds both to ``DECIMALS`` places; ``none`` is the rest. Every draw is then
checked as any profile is (``pwdsim.profiles.check.check_data``: the schema and the paper's
rules, difficulty-order and engagement-order, with the profile's own waivers); a draw that
fails is thrown away and the copy draws again from the same generator, up to ``MAX_DRAWS``
times. So the copies are uniform draws from the box around the profile, restricted to the
profiles the paper's rules allow (rejection sampling: no repair that would bias them).

Only the response rates move; a profile's other sections (dynamics, waivers, clinical) are
kept as they are.
"""

from __future__ import annotations

from decimal import Decimal

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.vocab import DIFFICULTIES

#: Places a perturbed rate is rounded to (so that the copy's file reads as a hand-written one).
DECIMALS = 3

#: Draws a copy may take before it is refused. At spread 0.05 the paper's users take 1.4
#: (moderate) to about 800 (severe, whose rates sit close together) draws a copy on average
#: (docs/sweeps.md); 20,000 leaves severe a chance of e^-24 of being refused.
MAX_DRAWS = 20_000


def copy_generator(seed: int, i: int) -> np.random.Generator:
    """The generator of copy ``i`` of root seed ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy=int(seed),
                                                                      spawn_key=(int(i),))))


def perturbed_data(profile, spread: float, rng: np.random.Generator) -> dict:
    """One draw: ``profile``'s document with its rates moved (see the module's docstring)."""
    data = profile.model_dump(mode="json", exclude_none=True)
    levels = profile.levels
    moves = rng.uniform(-spread, spread, size=(len(levels), len(DIFFICULTIES), 2))
    for li, level in enumerate(levels):
        for di, difficulty in enumerate(DIFFICULTIES):
            relevant, irrelevant, _ = profile.level(level).rates(difficulty).triple()
            r = min(1.0, max(0.0, relevant + float(moves[li, di, 0])))
            r = round(r, DECIMALS)
            i = min(1.0 - r, max(0.0, irrelevant + float(moves[li, di, 1])))
            i = round(i, DECIMALS)
            if Decimal(repr(r)) + Decimal(repr(i)) > 1:  # rounding up past the bound
                i = float(1 - Decimal(repr(r)))
            data["responses"][level][difficulty] = {"relevant": r, "irrelevant": i}
    return data


def perturbed_copy(profile, name: str, spread: float, seed: int, i: int) -> tuple[dict, int]:
    """The document of copy ``i`` named ``name``, and the draws it took; ``SettingsError`` if
    none of ``MAX_DRAWS`` draws passes the checks."""
    from pwdsim.profiles.check import check_data
    from pwdsim.profiles.diagnostics import Positions

    rng = copy_generator(seed, i)
    for draw in range(1, MAX_DRAWS + 1):
        data = perturbed_data(profile, spread, rng)
        data["name"] = name
        data["description"] = (f"perturbed copy {i + 1} of {profile.name} (spread {spread:g}, "
                               f"seed {seed})")
        report = check_data(data, Positions(), name, profile.folder)
        if not report.errors:
            return data, draw
    raise SettingsError(f"no perturbed copy of {profile.name} with spread {spread:g} passed the "
                        f"paper's rules in {MAX_DRAWS:,} draws; use a smaller spread")


def copy_text(data: dict) -> str:
    """A copy's YAML text, as recorded and as the copy is read back from."""
    import yaml

    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
