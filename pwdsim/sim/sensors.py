"""What a learner may do on a profile with sensors, said before any training.

Model-free learners (``q-learning``, ``sarsa``, ...) on a profile with every-turn sensors
observe the last outcome and the latest readings (``pwdsim.sim.model.readings``: observation
``o * R + r``), unless ``--observe outcome`` is given: then the readings are drawn and their
costs paid but not seen. What cannot be done yet is refused here, with the reason, rather
than run as if the sensors were not there: on-request sensors (no learner can decide to
look), ``belief`` and ``psrl-belief`` (their filters do not take readings yet), and
``--observe engagement`` (the visible-state reference has nothing to read). ``compare``'s
reference on such a profile is the optimum WITH its sensors (``sensing_value``).
"""

from __future__ import annotations

from pwdsim.errors import SettingsError
from pwdsim.sim.model.readings import IGNORED, READINGS

__all__ = ["IGNORED", "READINGS", "learner_observation", "refuse_sensors", "sensing_value"]


def learner_observation(profile, settings, what: str | None = None) -> str:
    """The observation to compile ``profile``'s session with for learner ``what`` (default
    ``settings.agent``): ``settings.observe`` without sensors; with every-turn sensors,
    ``READINGS`` unless ``observe`` was given as ``outcome`` (then ``IGNORED``). Raises
    ``SettingsError``, saying why, for what cannot use the profile's sensors."""
    sensors = getattr(profile, "sensors", None) or {}
    if not sensors or profile.dynamics is None:
        return settings.observe
    what = settings.agent if what is None else what
    looks = [n for n, s in sensors.items() if s.when == "on-request"]
    every = [n for n, s in sensors.items() if s.when == "every-turn"]
    given = "observe" in settings.model_fields_set
    reasons = []
    if looks:
        reasons.append(f"{_named(looks)} read on request, and {what} cannot decide to look "
                       "(no learner can yet)")
    if given and settings.observe == "engagement":
        reasons.append("--observe engagement sees the level itself: it has nothing to read")
    elif _models_sessions(what):
        reasons.append(f"{_named(every)} read every turn, and {what} does not use readings "
                       "yet (its filter would run as if the sensor were not there, and be "
                       "measured against a robot that has it)")
    if reasons:
        raise SettingsError(
            f"profile {profile.name!r} has sensors: {'; '.join(reasons)}. `pwdsim solve "
            f"{profile.name}` gives the optimum with the sensors and what each is worth; "
            "model-free learners (q-learning, sarsa, ...) train on every-turn sensors; to "
            "train otherwise, use the profile without its `sensors` section (docs/sensing.md)")
    return IGNORED if given and settings.observe == "outcome" else READINGS


def refuse_sensors(profile, what: str) -> None:
    """Raise ``SettingsError`` when ``profile`` has sensors that ``what`` (e.g. ``"the
    belief robot"``, a policy that reads no sensor) would run as if absent. Nothing for a
    profile without sensors."""
    sensors = getattr(profile, "sensors", None) or {}
    if not sensors:
        return
    looks = [n for n, s in sensors.items() if s.when == "on-request"]
    every = [n for n, s in sensors.items() if s.when == "every-turn"]
    reasons = []
    if looks:
        reasons.append(f"{_named(looks)} read on request, and {what} cannot decide to look")
    if every:
        reasons.append(f"{_named(every)} read every turn, and {what} does not use readings yet")
    raise SettingsError(
        f"profile {profile.name!r} has sensors: {'; '.join(reasons)}. `pwdsim solve "
        f"{profile.name}` gives the optimum with the sensors and what each is worth; to run "
        f"{what}, use the profile without its `sensors` section (docs/sensing.md)")


def _models_sessions(name: str) -> bool:
    from pwdsim.sim.learners import load as load_learner

    return bool(getattr(load_learner(name), "SESSIONS", False))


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
