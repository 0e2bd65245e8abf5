"""The bridge (``pwdsim robot``) driven from a separate process through a pipe, as a robot's
software drives it; the rehearsal (``pwdsim talk``) fed from a pipe; a killed runtime's log."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

import pwdsim
from pwdsim.data.logs import read_log
from pwdsim.policy.export import export_policy
from pwdsim.policy.format import load_policy, policy_text
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.exact.oracle import hidden_solution, session_references
from pwdsim.sim.play import play, reference_policy

from conftest import ROOT

RESPONSE = {"NF": None, "RR": "relevant", "IR": "irrelevant", "NR": "none"}
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


class Bridge:
    """``pwdsim robot`` in its own process: ``send`` a line, ``read`` the answer."""

    def __init__(self, *args):
        self.proc = subprocess.Popen([sys.executable, "-m", "pwdsim", "robot", *map(str, args)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, env=ENV, bufsize=1)

    def send(self, obj) -> dict:
        self.proc.stdin.write((obj if isinstance(obj, str) else json.dumps(obj)) + "\n")
        self.proc.stdin.flush()
        return self.read()

    def read(self) -> dict:
        line = self.proc.stdout.readline()
        assert line, self.proc.stderr.read()
        return json.loads(line)

    def finish(self) -> tuple[str, str]:
        out, err = self.proc.communicate(timeout=60)
        return out, err


def policy_file(tmp_path, kind, **kw):
    path = tmp_path / f"{kind.strip('[]').replace(', ', '-')}.policy.json"
    path.write_text(policy_text(export_policy("moderate-sessions", pwdsim.Settings(), kind, **kw)),
                    encoding="utf-8")
    return path


@pytest.mark.parametrize("kind", ["belief", "oracle"])
def test_the_bridge_plays_the_simulators_policy(kind, tmp_path):
    settings = pwdsim.Settings()
    session, refs = session_references(pwdsim.load_profile("moderate-sessions"), settings)
    act, robot = None, None
    if kind == "belief":
        from pwdsim.sim.exact.belief import BeliefRobot

        robot = BeliefRobot(*hidden_solution(session))
    else:
        act = reference_policy(session, refs, kind)
    path = policy_file(tmp_path, kind)
    bridge = Bridge(path, "--log", tmp_path / "log.jsonl", "--seed", 4)
    sensed = kind == "oracle"
    for k in range(12):
        turns = play(session, act, replica_generator(4, k), number=k, robot=robot)
        started = bridge.send({"session": "start", "person": "sim", "id": str(k + 1)})
        assert started["event"] == "started" and started["policy"] == load_policy(path).ref
        answer = bridge.read()
        if sensed:
            assert answer == {"event": "waiting", "for": "readings", "turn": 1}
        for i, turn in enumerate(turns):
            if sensed:
                answer = bridge.send({"readings": {"engagement": turn.engagement}})
            assert answer["event"] == "action", answer
            assert (answer["rate"], answer["difficulty"]) == (turn.rate, turn.difficulty)
            assert answer["propensity"] == 1.0 and answer["turn"] == i + 1
            line = {"response": RESPONSE[turn.outcome]}
            if i == len(turns) - 1:
                line["session"] = "end"
            answer = bridge.send(line)
            if sensed and i < len(turns) - 1:
                assert answer == {"event": "waiting", "for": "readings", "turn": i + 2}
        assert answer["event"] == "ended" and answer["turns"] == 20
    bridge.finish()
    rows = list(read_log(tmp_path / "log.jsonl", settings.rates).rows())
    assert len(rows) == 12 * 20


def test_a_bad_line_gets_an_error_and_the_session_goes_on(tmp_path):
    bridge = Bridge(policy_file(tmp_path, "last-outcome"), "--log", tmp_path / "log.csv")
    assert bridge.send('{"session": "start", "person": "mrs-k"')["event"] == "error"
    assert bridge.send({"response": "relevant"})["error"].startswith("no session is open")
    assert bridge.send({"session": "start", "person": "mrs-k"})["event"] == "started"
    first = bridge.read()
    assert first["event"] == "action" and first["turn"] == 1
    bad = bridge.send("this is not json")
    assert bad["event"] == "error" and bad["line"] == 4 and "not JSON" in bad["error"]
    assert "unknown response 'yes'" in bridge.send({"response": "yes"})["error"]
    assert "unknown key 'answer'" in bridge.send({"answer": "relevant"})["error"]
    assert "waiting for its response" in bridge.send({"readings": {}})["error"]
    second = bridge.send({"response": "relevant"})
    assert second["event"] == "action" and second["turn"] == 2
    out, _ = bridge.finish()  # closes its input
    ended = json.loads(out.splitlines()[-1])
    assert ended["event"] == "ended" and ended["turns"] == 1 and ended["note"] == "end of input"
    assert bridge.proc.returncode == 0
    assert len(list(read_log(tmp_path / "log.csv", (0.1, 0.4, 0.7, 1.0)).rows())) == 1


def test_a_killed_bridge_leaves_every_recorded_turn(tmp_path):
    """SIGKILL mid-session, with a turn in flight: the log holds every recorded turn, and the
    next robot appends to it."""
    log = tmp_path / "log.csv"
    path = policy_file(tmp_path, "belief", explore=0.1)
    bridge = Bridge(path, "--log", log)
    bridge.send({"session": "start", "person": "mrs-k", "id": "1"})
    bridge.read()
    for _ in range(7):
        assert bridge.send({"response": "irrelevant"})["event"] == "action"
    bridge.proc.send_signal(signal.SIGKILL)
    bridge.proc.wait(timeout=30)
    for stream in (bridge.proc.stdin, bridge.proc.stdout, bridge.proc.stderr):
        stream.close()
    rows = list(read_log(log, (0.1, 0.4, 0.7, 1.0)).rows())
    assert [r.turn for r in rows] == list(range(1, 8))  # the 8th was in flight
    policy = load_policy(path)
    assert policy.propensities([r._asdict() for r in rows]) == [r.propensity for r in rows]
    again = Bridge(path, "--log", log)
    again.send({"session": "start", "person": "mrs-k", "id": "2"})
    again.read()
    again.send({"response": None, "session": "end"})
    again.finish()
    assert len(list(read_log(log, (0.1, 0.4, 0.7, 1.0)).rows())) == 8


def test_a_cut_line_is_dropped_when_the_log_is_opened_again(tmp_path):
    from pwdsim.robot import Robot

    log = tmp_path / "log.csv"
    path = policy_file(tmp_path, "[1.0, M]")
    robot = Robot.load(path, log=log)
    s = robot.start_session("a", "1")
    for _ in range(3):
        s.next()
        s.record("relevant")
    robot.close()
    with open(log, "ab") as f:
        f.write(b"a,1,4,,1.0,mod")  # a power cut mid-write
    robot = Robot.load(path, log=log)
    assert robot.notes and "incomplete last line" in robot.notes[0]
    robot.close()
    assert len(list(read_log(log, (0.1, 0.4, 0.7, 1.0)).rows())) == 3


def test_a_second_runtime_on_the_same_log_is_refused_and_the_first_loses_nothing(tmp_path):
    """A second runtime opening a log that a live one writes would cut the live one's line in
    flight as "incomplete" and mix two robots' turns: it is refused with one line, and the
    first one's turns are all kept; once the first closes, the log opens again."""
    from pwdsim.errors import PolicyError
    from pwdsim.robot import Robot

    log = tmp_path / "log.csv"
    path = policy_file(tmp_path, "[1.0, M]")
    first = Robot.load(path, log=log)
    s = first.start_session("a", "1")
    s.next()
    s.record("relevant")
    with pytest.raises(PolicyError, match="another robot runtime is writing this log"):
        Robot.load(path, log=log)
    s.next()
    s.record("irrelevant")
    first.close()
    again = Robot.load(path, log=log)
    again.close()
    assert len(list(read_log(log, (0.1, 0.4, 0.7, 1.0)).rows())) == 2


def test_talk_from_a_pipe(tmp_path):
    path = policy_file(tmp_path, "belief")
    keys = "r\ni\nn\nx\n\nr\nq\n"
    out = subprocess.run([sys.executable, "-m", "pwdsim", "talk", str(path), "--profile",
                          "moderate-sessions", "--log", str(tmp_path / "t.csv")],
                         input=keys, capture_output=True, text=True, env=ENV, timeout=120)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "turn 1: the robot asks a moderate follow-up [1.0, M]" in text
    assert "why: belief high 0.50 medium 0.30 low 0.20" in text
    assert "the simulated person: if asked: relevant" in text
    assert "type r (relevant), i (irrelevant)" in text  # the x
    assert "the session ended after 5 turns" in text
    rows = list(read_log(tmp_path / "t.csv", (0.1, 0.4, 0.7, 1.0)).rows())
    assert [r.response for r in rows] == ["relevant", "irrelevant", "none", None, "relevant"]


def test_talk_asks_for_the_level_of_an_engagement_policy(tmp_path):
    path = policy_file(tmp_path, "oracle")
    out = subprocess.run([sys.executable, "-m", "pwdsim", "talk", str(path)],
                         input="l\nr\nmedium\n\n", capture_output=True, text=True, env=ENV,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert "why: turn 1, engagement low" in out.stdout
    assert "why: turn 2, engagement medium" in out.stdout
    assert "the session ended after 2 turns" in out.stdout
