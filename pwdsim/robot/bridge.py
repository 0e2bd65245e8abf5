"""The bridge: a robot's software drives the runtime through a pipe, one JSON object a line.

In (one object a line; keys may be combined in one line, applied in this order)::

    {"session": "start", "person": "mrs-k", "id": "2026-12-18-am"}   id optional
    {"readings": {"engagement": "low", "camera": "low"}}              this turn's readings
    {"response": "relevant"}        relevant | irrelevant | none, or null: no follow-up asked
    {"session": "end"}

Out (one object a line, flushed)::

    {"event": "started", "session": ID, "person": P, "policy": "ID@sha256:HEX"}
    {"event": "action", "session", "turn", "action", "label", "rate", "difficulty", "ask",
     "propensity", "question", "topic", "reason", "engagement", "belief", "score"}
    {"event": "waiting", "for": "readings", "turn": N}   the policy needs this turn's readings
    {"event": "ended", "session": ID, "turns": N, "score": S}
    {"event": "error", "line": N, "error": "what is wrong; what to send instead"}

The bridge sends the next action as soon as it has what the policy needs: after ``start``
and after each ``response``, at once for a policy that needs no readings; else when the
turn's ``readings`` arrive (a robot declared with sensors always sends them). A bad line gets
an error line and changes nothing: the session goes on. The bridge stops only at the end of
its input, closing an open session (a turn chosen and not recorded is not logged). Its
schema is ``PROTOCOL_SCHEMA`` (docs/robot.md).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable

from pwdsim.errors import PwdsimError
from pwdsim.robot.runtime import Robot

KEYS = ("session", "person", "id", "readings", "response")

PROTOCOL_SCHEMA = {
    "$schema": "http://json-schema.org/draft-07/schema#",
    "title": "pwdsim robot bridge: one input line",
    "type": "object",
    "additionalProperties": False,
    "minProperties": 1,
    "properties": {
        "session": {"enum": ["start", "end"]},
        "person": {"type": "string"},
        "id": {"type": "string"},
        "readings": {"type": "object", "additionalProperties": {"type": ["string", "null"]}},
        "response": {"enum": ["relevant", "irrelevant", "none", None]},
    },
}


def serve(robot: Robot, lines: Iterable[str], send: Callable[[dict], None]) -> int:
    """Answer each line of ``lines`` with ``send``; the number of sessions played."""
    session = None
    played = 0

    def act(readings=None) -> None:
        policy = robot.policy
        needs = bool(policy.requires) or bool(robot.sensors)
        if needs and readings is None:
            send({"event": "waiting", "for": "readings", "turn": session.turn})
            return
        step = session.next(readings)
        send({"event": "action", **step.as_dict(), "score": session.score})

    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            try:
                message = json.loads(line)
            except ValueError as exc:
                raise PwdsimError(f"not JSON ({getattr(exc, 'msg', exc)}); send one object a "
                                  'line, such as {"response": "relevant"}') from None
            if not isinstance(message, dict) or not message:
                raise PwdsimError('send one object a line, such as {"session": "start"}')
            unknown = [k for k in message if k not in KEYS]
            if unknown:
                raise PwdsimError(f"unknown key {unknown[0]!r}; the keys are {', '.join(KEYS)}")
            verb = message.get("session")
            if verb not in (None, "start", "end"):
                raise PwdsimError(f'"session" is "start" or "end", not {verb!r}')
            if verb == "start":
                session = robot.start_session(str(message.get("person", "")), message.get("id"))
                played += 1
                send({"event": "started", "session": session.id, "person": session.person,
                      "policy": robot.policy.ref})
            elif session is None or session.closed:
                raise PwdsimError('no session is open; start one: {"session": "start", '
                                  '"person": "NAME"}')
            if "response" in message:
                session.record(message["response"])
                if verb != "end":
                    act(message.get("readings"))
            elif verb == "start" or ("readings" in message and verb != "end"):
                act(message.get("readings"))
            if verb == "end":
                turns = session.close()
                send({"event": "ended", "session": session.id, "turns": turns,
                      "score": session.score})
        except PwdsimError as exc:
            send({"event": "error", "line": number, "error": exc.lines()[0].removeprefix(
                "error: ")})
    if session is not None and not session.closed:
        turns = session.close()
        send({"event": "ended", "session": session.id, "turns": turns, "score": session.score,
              "note": "end of input"})
    return played


def run_bridge(robot: Robot, stdin, stdout) -> int:
    """``serve`` on text streams: lines read as they come, each answer written and flushed."""

    def send(obj: dict) -> None:
        stdout.write(json.dumps(obj) + "\n")
        stdout.flush()

    try:
        return serve(robot, iter(stdin.readline, ""), send)
    finally:
        robot.close()
