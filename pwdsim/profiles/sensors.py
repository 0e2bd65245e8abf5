"""The rules of a profile's ``sensors`` section that compare it with the rest of the profile.

The pydantic models (``pwdsim.profiles.model.Sensor``) check each row alone: its keys, its
numbers, its sum, the cost and the ``when``. These rules need the whole profile: sensors read
engagement in sessions, so the profile needs a ``dynamics`` section; every level of the
profile's responses needs its row in each sensor's ``reads``, and no row may be of, or read, a
level the profile has no responses for.
"""

from __future__ import annotations

import re
from typing import Any

from pwdsim.profiles.diagnostics import Diagnostic, Positions, dotted
from pwdsim.profiles.model import SENSOR_NAME
from pwdsim.vocab import ENGAGEMENT_LEVELS


def sensor_rules(profile: Any, positions: Positions, file: str) -> list[Diagnostic]:
    """Every problem of ``profile.sensors`` against the rest of ``profile`` (none without
    sensors)."""
    sensors = profile.sensors
    if sensors is None:
        return []
    found: list[Diagnostic] = []

    def error(path: tuple, message: str, *, at_key: bool = True) -> None:
        line, col = positions.of_key(path) if at_key else positions.of_value(path)
        found.append(Diagnostic(file, line, col, "error", dotted(path), message))

    if not sensors:
        error(("sensors",), "give at least one sensor, or remove the section")
        return found
    if profile.dynamics is None:
        error(("sensors",), "sensors read engagement as it changes in sessions; add a dynamics "
              "section (docs/sessions.md) or remove the sensors")
    have = set(profile.levels)
    levels_text = ", ".join(profile.levels)
    for name, sensor in sensors.items():
        if not re.fullmatch(SENSOR_NAME, name) or len(name) > 40:
            error(("sensors", name), "a sensor's name is letters, digits and '-' (at most 40), "
                  "starting with a letter or digit: camera, eeg, heart-rate")
        for level in ENGAGEMENT_LEVELS:
            row = getattr(sensor.reads, level)
            if row is None and level in have:
                error(("sensors", name, "reads"), f"missing the row of the {level} level; every "
                      f"level of responses ({levels_text}) needs a row: what the sensor reads "
                      f"when the person is at {level}", at_key=False)
            elif row is not None and level not in have:
                error(("sensors", name, "reads", level), f"the profile has no {level} "
                      f"responses; remove this row or add responses.{level}")
            elif row is not None:
                for target, p in row.given().items():
                    if p > 0 and target not in have:
                        error(("sensors", name, "reads", level, target),
                              f"reads {target}, a level the profile has no responses for (it "
                              f"has {levels_text}); set it to 0 or add responses.{target}")
    return found
