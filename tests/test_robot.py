"""The robot runtime plays exactly what the simulator's policies play, logs what fit reads, and
refuses what it cannot do (pwdsim.robot.runtime).

The simulator stands in for the person: each session is played by ``pwdsim.sim.play.play``
with the simulator's own policy (the oracle's and myopic tables, ``BeliefRobot``, the best
memoryless table, a constant action, a trained learner's greedy choice), and the runtime,
loaded from the exported file, is told the same outcomes (and, for policies that condition on
engagement, the true level as its reading): it must choose the same action at every turn,
with the probability the file gives it."""

from __future__ import annotations

import subprocess
import sys

import pytest

import pwdsim
from pwdsim.data.logs import read_log
from pwdsim.data.simulate import simulate_policy
from pwdsim.errors import PolicyError
from pwdsim.policy.export import export_policy
from pwdsim.policy.format import load_policy, policy_text
from pwdsim.robot import Robot
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.exact.oracle import hidden_references, hidden_solution, session_references
from pwdsim.sim.play import constant_policy, greedy_policy, play, reference_policy, trained_q

PROFILES = ["unimpaired-sessions", "mci-sessions", "moderate-sessions", "severe-sessions",
            "moderate-declining"]
REFERENCES = ["oracle", "myopic", "belief", "last-outcome", "[0.4, D]"]
SESSIONS = 40
RESPONSE = {"NF": None, "RR": "relevant", "IR": "irrelevant", "NR": "none"}


def native(session, refs, kind):
    """The simulator's own policy: (act, robot) as ``play`` takes them."""
    if kind == "belief":
        from pwdsim.sim.exact.belief import BeliefRobot

        return None, BeliefRobot(*hidden_solution(session))
    if kind == "last-outcome":
        table = hidden_references(session).memoryless.policy
        return (lambda t, s: int(table[s % 5])), None
    if kind in ("oracle", "myopic"):
        return reference_policy(session, refs, kind), None
    return constant_policy(session, kind), None


def write_policy(tmp_path, document, name="p"):
    path = tmp_path / f"{name}.policy.json"
    path.write_text(policy_text(document), encoding="utf-8")
    return path


def check_plays_alike(session, act, robot_ref, policy_path, tmp_path, seed=3, n=SESSIONS):
    """Play n sessions with the simulator's policy and drive the runtime with their outcomes;
    the same action at every turn, and its propensity the file's probability."""
    policy = load_policy(policy_path)
    robot = Robot.load(policy_path, seed=seed, log=tmp_path / "log.csv")
    for k in range(n):
        turns = play(session, act, replica_generator(seed, k), number=k, robot=robot_ref)
        live = robot.start_session("sim", str(k + 1))
        for turn in turns:
            readings = {"engagement": turn.engagement} if policy.requires else None
            step = live.next(readings)
            assert (step.rate, step.difficulty) == (turn.rate, turn.difficulty), (k, turn.turn)
            assert step.propensity == 1.0
            live.record(RESPONSE[turn.outcome])
        live.close()
    robot.close()
    return tmp_path / "log.csv"


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("kind", REFERENCES)
def test_the_runtime_plays_the_simulators_policy(profile, kind, tmp_path):
    settings = pwdsim.Settings()
    session, refs = session_references(pwdsim.load_profile(profile), settings)
    act, robot_ref = native(session, refs, kind)
    path = write_policy(tmp_path, export_policy(profile, settings, kind))
    log = check_plays_alike(session, act, robot_ref, path, tmp_path,
                            n=SESSIONS if profile == "moderate-sessions" else 10)
    rows = list(read_log(log, settings.rates).rows())
    assert len(rows) == session.turns * (SESSIONS if profile == "moderate-sessions" else 10)
    assert {r.policy for r in rows} == {load_policy(path).ref}


@pytest.mark.parametrize("observe", ["outcome", "engagement"])
def test_a_trained_learner_plays_as_the_simulator_plays_it(observe, tmp_path):
    settings = pwdsim.Settings(epochs=3, seeds=1, observe=observe, seed=5)
    session, _ = session_references(pwdsim.load_profile("moderate-sessions"), settings, observe)
    from pwdsim.sim.jobs import make_job

    act = greedy_policy(session, trained_q(make_job(session, settings), settings.seed))
    path = write_policy(tmp_path, export_policy("moderate-sessions", settings,
                                                agent="q-learning"))
    check_plays_alike(session, act, None, path, tmp_path, n=10)


@pytest.mark.parametrize("kind", ["myopic", "belief", "last-outcome"])
def test_exploration_draws_as_simulate_draws_them(kind, tmp_path):
    """With explore 0.2 the runtime and ``pwdsim simulate --policy`` make the same choices on
    the same seed, and each logged propensity is the file's probability of that action."""
    settings = pwdsim.Settings(seed=11)
    profile = pwdsim.load_profile("moderate-sessions")
    path = write_policy(tmp_path, export_policy(profile, settings, kind, explore=0.2))
    policy = load_policy(path)
    rows = list(simulate_policy(policy, profile, settings, 15))
    robot = Robot.load(path, seed=11, log=tmp_path / "run.jsonl")
    explored = 0
    for k in range(15):
        live = robot.start_session("sim", str(k + 1))
        tracker = policy.tracker()
        for row in (r for r in rows if r.session == str(k + 1)):
            readings = {"engagement": row.engagement} if policy.requires else None
            step = live.next(readings)
            assert (step.rate, step.difficulty) == (row.rate, row.difficulty)
            tracker.see(readings)
            probs = tracker.probabilities()
            assert step.propensity == row.propensity == probs[step.action]
            explored += step.propensity < 0.5
            response = row.response if row.followed_up else None
            live.record(response)
            tracker.advance(step.action, {None: "NF", "relevant": "RR", "irrelevant": "IR",
                                          "none": "NR"}[response])
        live.close()
    robot.close()
    assert explored > 0  # some turns explored (probability 0.2 * 11/12 a turn)
    logged = list(read_log(tmp_path / "run.jsonl", settings.rates).rows())
    assert [r.propensity for r in logged] == [r.propensity for r in rows]
    for k in range(15):
        mine = [r._asdict() for r in logged if r.session == str(k + 1)]
        assert policy.propensities(mine) == [r["propensity"] for r in mine]


def test_fit_reads_the_runtimes_log(tmp_path):
    from pwdsim.data.counts import count_rows

    settings = pwdsim.Settings()
    profile = pwdsim.load_profile("moderate-sessions")
    session, refs = session_references(profile, settings)
    path = write_policy(tmp_path, export_policy(profile, settings, "[0.7, M]", explore=0.5))
    log = tmp_path / "log.csv"
    robot = Robot.load(path, seed=1, log=log)
    for k in range(5):
        live = robot.start_session("mrs-k", str(k + 1))
        for _ in range(20):
            step = live.next()
            live.record("relevant" if step.ask else None)
        live.close()
    robot.close()
    reader = read_log(log, settings.rates)
    rows = list(reader.rows())
    counts = count_rows(rows)
    assert len(rows) == 100 and not reader.notes
    assert counts is not None


def test_out_of_order_calls_are_refused_and_the_session_goes_on(tmp_path):
    path = write_policy(tmp_path, export_policy("moderate-sessions", pwdsim.Settings(),
                                                "last-outcome"))
    robot = Robot.load(path, log=tmp_path / "log.csv")
    live = robot.start_session("mrs-k")
    with pytest.raises(PolicyError, match="ask for one first"):
        live.record("relevant")
    live.next()
    with pytest.raises(PolicyError, match="waiting for its response"):
        live.next()
    with pytest.raises(PolicyError, match="unknown response 'yes'"):
        live.record("yes")
    with pytest.raises(PolicyError, match="still open"):
        robot.start_session("someone")
    live.record("none")
    assert live.next().turn == 2
    live.close()
    with pytest.raises(PolicyError, match="closed"):
        live.next()
    robot.close()
    assert len(list(read_log(tmp_path / "log.csv", (0.1, 0.4, 0.7, 1.0)).rows())) == 1


def test_a_blind_robot_is_refused_an_engagement_policy(tmp_path):
    path = write_policy(tmp_path, export_policy("moderate-sessions", pwdsim.Settings(),
                                                "oracle"))
    with pytest.raises(PolicyError, match="conditions on the engagement level.*blind robot"):
        Robot.load(path, sensors=())
    with pytest.raises(PolicyError, match="camera"):
        Robot.load(path, sensors=("camera",))
    live = Robot.load(path).start_session("mrs-k")
    with pytest.raises(PolicyError, match="no reading 'engagement'"):
        live.next()
    assert live.next({"engagement": "low"}).label == "[0.1, E]"


def test_questions_are_of_the_difficulty_and_never_repeated(tmp_path):
    from pwdsim.robot.questions import EXAMPLE_PERSON, load_questions

    bank = load_questions(["general", EXAMPLE_PERSON])
    path = write_policy(tmp_path, export_policy("moderate-sessions", pwdsim.Settings(),
                                                "[1.0, D]"))
    live = Robot.load(path, questions=["general", EXAMPLE_PERSON]).start_session("mrs-k")
    asked = []
    n_difficult = sum(q.difficulty == "difficult" for q in bank)
    for _ in range(n_difficult + 2):
        step = live.next()
        asked.append(step.question)
        live.record("relevant")
    texts = {q.text: q for q in bank}
    assert all(texts[q].difficulty == "difficult" for q in asked[:n_difficult])
    assert len(set(asked[:n_difficult])) == n_difficult and asked[n_difficult:] == [None, None]


def test_the_runtime_imports_neither_numba_nor_scipy(tmp_path):
    path = write_policy(tmp_path, export_policy("moderate-sessions", pwdsim.Settings(),
                                                "belief", explore=0.1))
    code = (
        "import sys\n"
        "from pwdsim.robot import Robot\n"
        f"r = Robot.load({str(path)!r}, log={str(tmp_path / 'l.csv')!r}, questions=['general'])\n"
        "s = r.start_session('x')\n"
        "for _ in range(20):\n"
        "    st = s.next(); s.record('relevant' if st.ask else None)\n"
        "s.close()\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'scipy', 'pydantic')"
        " or m.startswith('pwdsim.sim'))\n"
        "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_the_log_reader_checks_the_propensity(tmp_path):
    from pwdsim.data.logs import LogError

    log = tmp_path / "log.csv"
    log.write_text("person,session,turn,rate,difficulty,followed_up,response,policy,propensity\n"
                   "a,1,1,1.0,easy,true,relevant,p@sha256:00,0.5\n"
                   "a,1,2,1.0,easy,true,relevant,p@sha256:00,0\n", encoding="utf-8")
    reader = read_log(log, (0.1, 0.4, 0.7, 1.0))
    rows = reader.rows()
    first = next(rows)
    assert (first.policy, first.propensity) == ("p@sha256:00", 0.5)
    with pytest.raises(LogError, match=r"log.csv:3:9: error: propensity: '0' is not a "
                                       "probability above 0"):
        next(rows)
    assert not reader.notes  # the policy columns are known, not "ignored"


def test_question_bank_mistakes_name_their_place(tmp_path):
    from pwdsim.robot.questions import QuestionsError, load_questions

    bank = tmp_path / "q.yaml"
    bank.write_text("person: mrs-k\n"
                    "questions:\n"
                    "  - {difficulty: easy, topic: garden, text: \"Roses?\"}\n"
                    "  - {difficulty: hard, topic: garden, text: \"Why?\"}\n"
                    "  - {difficulty: easy, topic: garden, text: \"Roses?\"}\n"
                    "  - {difficulty: easy, topic: garden, txt: \"Tulips?\"}\n"
                    "colour: green\n", encoding="utf-8")
    with pytest.raises(QuestionsError) as caught:
        load_questions([bank])
    lines = caught.value.lines()
    assert f"{bank}:4:18: error: questions.1.difficulty: unknown difficulty 'hard'; use easy, " \
           "moderate, difficult" in lines
    assert f"{bank}:5:45: error: questions.2.text: this question is already in the bank; ask " \
           "it once" in lines
    assert any(line.startswith(f"{bank}:6:") and "unknown key 'txt'" in line for line in lines)
    assert any(line.startswith(f"{bank}:7:1:") and "unknown key 'colour'" in line
               for line in lines)
    with pytest.raises(QuestionsError, match="no such file"):
        load_questions([tmp_path / "none.yaml"])


def test_a_trained_psrl_belief_robot_plays_as_the_simulator_plays_it(tmp_path):
    """psrl-belief's exported file (its last drawn model's alpha-vectors and that model as the
    filter) plays as ``pwdsim session --agent psrl-belief``'s robot does."""
    from pwdsim.sim.engine.replicas import run_replica
    from pwdsim.sim.jobs import make_job
    from pwdsim.sim.learners import load as load_learner

    settings = pwdsim.Settings(agent="psrl-belief", epochs=2, seeds=1, seed=3)
    profile = pwdsim.load_profile("moderate-sessions")
    session, _ = session_references(profile, settings)
    job = make_job(session, settings)
    run = run_replica(job, replica_generator(3, 0))
    robot, _ = load_learner("psrl-belief").robot(job.params, run.q, run.stats, session)
    path = write_policy(tmp_path, export_policy(profile, settings, agent="psrl-belief"))
    check_plays_alike(session, None, robot, path, tmp_path, n=10)
