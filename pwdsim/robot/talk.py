"""The rehearsal: a caregiver plays the person in a terminal, and sees what the robot asks.

Each turn the robot chooses (``pwdsim.robot.runtime``, logged like any session), the screen
shows the question it asks, why (the last outcome, the engagement given or the belief) and
the probability of that action; the caregiver types what the person did: ``r`` (relevant),
``i`` (irrelevant), ``n`` (no answer), or Enter when no follow-up was asked; ``q`` stops. A
policy that conditions on engagement first asks for the level (``h``, ``m``, ``l`` or the
level's name). With a simulated person beside (``person``: ``SimulatedPerson`` of
``pwdsim.policy.play``), each turn also shows how that person would answer. Input comes from
``read`` (a line at a time, None at its end), so a pipe drives it as a keyboard does.
"""

from __future__ import annotations

from collections.abc import Callable

from pwdsim.report.robot import recorded_text, turn_view

KEYS = {"r": "relevant", "i": "irrelevant", "n": "none", "": None}
STOP = ("q", "quit")


def rehearse(robot, show: Callable, read: Callable[[str], str | None], person=None,
             who: str = "rehearsal") -> int:
    """One rehearsed session; the number of turns recorded. ``show`` prints a renderable or
    a line, ``read(prompt)`` returns the next line typed (None at the end of input)."""
    policy = robot.policy
    session = robot.start_session(who)
    show(f"rehearsing {policy.id} ({policy.kind}); type r, i, n, or Enter for no follow-up; "
         "q to stop")
    turns = policy.turns or 20
    try:
        while session.turn <= turns:
            readings = None
            if policy.requires:
                level = _level(policy.levels, show, read)
                if level is None:
                    break
                readings = {policy.engagement_from: level}
            step = session.next(readings)
            beside = None
            if person is not None:
                p = person.responses(step.action)
                beside = (f"if asked: relevant {p['relevant']:.0%}, irrelevant "
                          f"{p['irrelevant']:.0%}, no answer {p['none']:.0%}")
            show(turn_view(step, beside=beside))
            response = _response(show, read)
            if response is STOP:
                break
            recorded = session.record(response)
            if person is not None:
                person.observe(step.action, recorded.outcome)
            show(recorded_text(recorded))
    finally:
        done = session.close()
    score = "" if session.score is None else f", score {session.score:+.1f}"
    show(f"the session ended after {done} turn{'s' if done != 1 else ''}{score}")
    return done


def _level(levels, show, read) -> str | None:
    short = {lvl[0]: lvl for lvl in levels}
    while True:
        line = read(f"engagement now ({', '.join(levels)})? ")
        if line is None or line.strip().lower() in STOP:
            return None
        text = line.strip().lower()
        if text in levels or text in short:
            return short.get(text, text)
        show(f"type one of {', '.join(levels)} (or its first letter), or q to stop")


def _response(show, read):
    while True:
        line = read("the person's response (r, i, n, Enter: no follow-up)? ")
        if line is None:
            return STOP
        text = line.strip().lower()
        if text in STOP:
            return STOP
        if text in KEYS or text in ("relevant", "irrelevant", "none"):
            return KEYS.get(text, text)
        show("type r (relevant), i (irrelevant), n (no answer), Enter (no follow-up), or q")

