"""What a learner may do on a profile with sensors, said before any training.

No learner reads a sensor yet: every learner observes the last outcome (or, with
``--observe engagement``, the true level), never a reading, and none can decide to look. Run
on a profile with sensors, a learner would learn as if the sensors were not there, while the
profile says the robot has them: its numbers would answer a question nobody asked, and
silently. So training on such a profile is refused here, with the reason and what to do
instead; ``compare``'s reference on such a profile is the optimum WITH its sensors
(``sensing_value``), so the day a learner uses readings it is measured against the right
robot.
"""

from __future__ import annotations

from pwdsim.errors import SettingsError


def refuse_sensors(profile, what: str) -> None:
    """Raise ``SettingsError`` when ``profile`` has sensors: ``what`` (e.g. ``"q-learning"``,
    ``"the belief robot"``) cannot use them. Nothing for a profile without sensors."""
    sensors = getattr(profile, "sensors", None) or {}
    if not sensors:
        return
    looks = [n for n, s in sensors.items() if s.when == "on-request"]
    every = [n for n, s in sensors.items() if s.when == "every-turn"]
    reasons = []
    if looks:
        reasons.append(f"{_named(looks)} read on request, and {what} cannot decide to look "
                       "(no learner can yet)")
    if every:
        reasons.append(f"{_named(every)} read every turn, and {what} does not use readings "
                       "yet (it would learn as if the sensor were not there, and be measured "
                       "against a robot that has it)")
    raise SettingsError(
        f"profile {profile.name!r} has sensors: {'; '.join(reasons)}. `pwdsim solve "
        f"{profile.name}` gives the optimum with the sensors and what each is worth; to train, "
        "use the profile without its `sensors` section (docs/sensing.md)")


def _named(names: list[str]) -> str:
    return ("sensor " if len(names) == 1 else "sensors ") + ", ".join(repr(n) for n in names)


def sensing_value(profile, settings) -> float:
    """The certified optimum (lower bound: a playable policy's value) with all of
    ``profile``'s sensors, their costs paid (``pwdsim.sim.exact.sensing``), of its session as
    the person is at the end of training under ``settings`` (the last session's, for a person
    who declines: what ``compare`` measures the last epoch against); the hidden optimum for a
    profile without sensors."""
    from pwdsim.sim.exact.oracle import hidden_solution, session_references
    from pwdsim.sim.exact.sensing import solve_sensing
    from pwdsim.sim.model.sensing import sensor_specs, with_sensors

    from pwdsim.sim.model.session import final_session

    session, _ = session_references(profile, settings, "outcome")
    pomdp, hidden = hidden_solution(session, final_session(session, settings))
    if not profile.sensors:
        return float(hidden.lower)
    return float(solve_sensing(with_sensors(pomdp, sensor_specs(profile))).lower)
