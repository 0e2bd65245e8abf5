"""What a learner may do on a profile with sensors, said before any training.

Every learner of sessions on a profile with every-turn sensors observes the last outcome and
the latest readings (``pwdsim.sim.model.readings``: observation ``o * R + r``), unless
``--observe outcome`` is given: then the readings are drawn and their costs paid but not
seen. Model-free learners (``q-learning``, ``sarsa``, ...) keep a table over those
observations; ``belief`` and ``psrl-belief`` take each reading as evidence in their belief
filter and plan with the readings. What cannot be done yet is refused here, with the
reason, rather than run as if the sensors were not there: on-request sensors (no learner
decides to look yet: it would need the solver's look decisions in its own planner), and
``--observe engagement`` (the visible-state reference has nothing to read). ``compare``'s
reference on such a profile is the optimum WITH its sensors (``sensing_value``).
"""

from __future__ import annotations

from pwdsim.errors import SettingsError
from pwdsim.sim.model.readings import IGNORED, READINGS

__all__ = ["IGNORED", "READINGS", "learner_observation", "refuse_sensors", "sensing_value"]

#: Why no learner reads an on-request sensor yet.
NO_LOOKS = ("no learner can yet: its planner would need the solver's look decisions, "
            "`pwdsim solve` has them")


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
    given = "observe" in settings.model_fields_set
    reasons = []
    if looks:
        reasons.append(f"{_named(looks)} read on request, and {what} cannot decide to look "
                       f"({NO_LOOKS})")
    if given and settings.observe == "engagement":
        reasons.append("--observe engagement sees the level itself: it has nothing to read")
    if reasons:
        raise SettingsError(
            f"profile {profile.name!r} has sensors: {'; '.join(reasons)}. `pwdsim solve "
            f"{profile.name}` gives the optimum with the sensors and what each is worth; "
            "every learner of sessions trains on every-turn sensors; to train otherwise, use "
            "the profile without its on-request sensors (docs/sensing.md)")
    return IGNORED if given and settings.observe == "outcome" else READINGS


def refuse_sensors(profile, what: str, every_turn: str | None = None) -> None:
    """Raise ``SettingsError`` when ``profile`` has sensors that ``what`` (e.g. ``"the
    belief robot"``) would run as if absent: on-request sensors always (it cannot decide to
    look); every-turn sensors only when ``every_turn`` says why ``what`` cannot use them
    (None: it reads them). Nothing for a profile without sensors."""
    sensors = getattr(profile, "sensors", None) or {}
    looks = [n for n, s in sensors.items() if s.when == "on-request"]
    every = [n for n, s in sensors.items() if s.when == "every-turn"]
    reasons = []
    if looks:
        reasons.append(f"{_named(looks)} read on request, and {what} cannot decide to look")
    if every and every_turn is not None:
        reasons.append(f"{_named(every)} read every turn, and {every_turn}")
    if not reasons:
        return
    raise SettingsError(
        f"profile {profile.name!r} has sensors: {'; '.join(reasons)}. `pwdsim solve "
        f"{profile.name}` gives the optimum with the sensors and what each is worth; to run "
        f"{what}, use the profile without those sensors (docs/sensing.md)")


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
