"""Export a strategy of pwdsim as a policy document (``pwdsim.policy.format``).

Each reference is taken from the same computation the simulator plays, so a robot that loads
the file acts as ``pwdsim session`` / ``pwdsim.sim.play`` does:

- ``oracle``: the best plan with engagement visible (``references(session).oracle_policy``,
  (T, E)) -> kind ``turn-engagement``;
- ``myopic``: the one-step optimum at the visible level (``myopic_policy`` (E,)) -> kind
  ``engagement``;
- ``belief``: the certified POMDP solution's alpha-vectors and its filter (``hidden_solution``:
  the lower bound's policy, ``BeliefRobot``'s) -> kind ``belief``; on a profile with
  every-turn sensors, the solver's with the readings (each turn's vectors after its
  readings) and the sensors' rows in the filter's ``sensors``;
- ``last-outcome``: the best deterministic memoryless policy (``best_memoryless``, (O,)) ->
  kind ``last-outcome``;
- an action such as ``[1.0, M]`` -> kind ``constant``;
- a trained learner (``agent=NAME``): **replica 0** of ``pwdsim train`` with the same settings
  and seed, acting greedily (``numpy.argmax``, the lowest index among ties, as
  ``pwdsim.sim.play.greedy_policy``) on what it saw: the last outcome -> ``last-outcome``; the
  turn and the level (``--observe engagement``) -> ``turn-engagement``. ``belief`` as an agent
  is the ``belief`` reference; ``psrl-belief`` exports the alpha-vectors of its last drawn
  model, with that model as the filter.

Session profiles only (a profile with ``dynamics``, without a caregiver); others are refused
with why.
"""

from __future__ import annotations

import datetime
from typing import Any

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.policy.format import FORMAT, OUTCOMES, VERSION
from pwdsim.policy.playable import check_playable

REFERENCES = ("oracle", "myopic", "belief", "last-outcome")


def export_policy(source, settings, policy: str | None = None, *, agent: str | None = None,
                  explore: float = 0.0, policy_id: str | None = None) -> dict[str, Any]:
    """The policy document of ``policy`` (``oracle``, ``myopic``, ``belief``, ``last-outcome``
    or an action such as ``[1.0, M]``) or of the trained learner ``agent`` on the profile
    ``source`` (a path, a built-in name or a ``Profile``), under ``settings``; ``explore`` the
    exploration rate written in the file. ``SettingsError`` for what cannot be exported."""
    from pwdsim.sim.exact.oracle import session_references
    from pwdsim.sim.run import profile_source

    if (policy is None) == (agent is None):
        raise SettingsError("export needs either --policy or --agent (not both)")
    if not 0 <= explore < 1:
        raise SettingsError(f"--explore {explore}: a probability from 0 up to (not including) 1")
    src = profile_source(source)
    profile = src.profile
    check_playable(profile)
    readings = _every_turn(profile)
    if agent is not None or policy == "belief":
        from pwdsim.sim.sensors import refuse_sensors

        reads = agent in (None, "belief", "psrl-belief")  # a belief policy, its filter's sensors
        refuse_sensors(profile, agent if agent is not None else "the belief robot",
                       None if reads else f"a policy file of {agent} has no readings (its "
                       "rule is by the last outcome or the level; a belief policy's filter "
                       "takes them: export belief or psrl-belief)")
    observe = settings.observe if agent is not None else "outcome"
    if readings and (policy == "belief" or agent in ("belief", "psrl-belief")):
        from pwdsim.sim.sensors import learner_observation

        observe = learner_observation(profile, settings.model_copy(
            update={"agent": agent or "belief"}))
    session, refs = session_references(profile, settings, observe)
    body: dict[str, Any]
    name = agent if agent is not None else policy
    if agent is not None:
        body, source_text = _learner(session, settings.model_copy(update={"agent": agent}),
                                     readings)
    elif policy == "oracle":
        body = _by_turn(session, refs.oracle_policy)
        source_text = "oracle: the best plan with engagement visible (backward induction)"
    elif policy == "myopic":
        body = {"kind": "engagement",
                "rule": {lvl: int(refs.myopic_policy[e]) for e, lvl in enumerate(session.levels)}}
        source_text = "myopic: the one-step optimum at the visible engagement level"
    elif policy == "belief":
        pomdp, solution, sensors = _belief_robot(session, readings)
        body = _belief(pomdp, solution, sensors)
        source_text = (f"belief: the certified POMDP solution's policy (value "
                       f"{solution.lower:.6g}, upper bound {solution.upper:.6g})")
    elif policy == "last-outcome":
        from pwdsim.sim.exact.oracle import hidden_references

        best = hidden_references(session).memoryless
        body = {"kind": "last-outcome",
                "rule": {o: int(best.policy[i]) for i, o in enumerate(OUTCOMES)}}
        source_text = "last-outcome: the best deterministic policy on the last outcome alone"
    else:
        from pwdsim.sim.play import constant_policy

        a = int(constant_policy(session, policy)(0, 0))
        rate, difficulty = session.actions[a]
        name = f"constant-{rate:.1f}-{difficulty}"
        body = {"kind": "constant", "rule": a}
        source_text = f"constant: {session.model.action_label(a)} at every turn"
    slug = "".join(c if c.isalnum() or c == "." else "-" for c in name.lower()).strip("-")
    kind = body.pop("kind")
    document = {
        "format": FORMAT,
        "version": VERSION,
        "id": policy_id or f"{profile.name}-{slug}",
        "kind": kind,
        "description": source_text,
        "levels": list(session.levels),
        "actions": [{"rate": float(r), "difficulty": d} for r, d in session.actions],
        "turns": int(session.turns),
        "explore": float(explore),
    }
    if kind in ("engagement", "turn-engagement"):
        document["engagement_from"] = "engagement"
    document.update(body)
    from pwdsim import __version__

    document["provenance"] = {
        "profile": profile.name,
        "profile_sha256": src.sha256,
        "settings": settings.model_dump(mode="json"),
        "seed": int(settings.seed),
        "pwdsim": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "source": source_text,
    }
    return document


def _by_turn(session, table: np.ndarray) -> dict[str, Any]:
    """A (T, E) table of action indices as a ``turn-engagement`` rule."""
    return {"kind": "turn-engagement",
            "rule": [{lvl: int(table[t, e]) for e, lvl in enumerate(session.levels)}
                     for t in range(session.turns)]}


def _belief(pomdp, solution, sensors: dict | None = None) -> dict[str, Any]:
    """A ``BeliefSolution`` and its ``Pomdp`` as a ``belief`` rule and filter (numbers as
    float64 text, which reads back bit for bit); ``sensors`` the every-turn sensors' rows
    (name -> (E, E)) the filter folds in at each turn's start, before the robot chooses."""
    filter_ = {"start": pomdp.start.tolist(), "kernel": pomdp.kernel.tolist()}
    if sensors:
        filter_["sensors"] = {name: np.asarray(rows).tolist() for name, rows in sensors.items()}
    return {"kind": "belief",
            "rule": {"alphas": [a.tolist() for a in solution.alphas],
                     "choices": [[int(x) for x in acts] for acts in solution.alpha_actions]},
            "filter": filter_}


def _every_turn(profile) -> dict[str, np.ndarray]:
    """The profile's every-turn sensors' rows (name -> (E, E)), in its order; {} without."""
    from pwdsim.sim.model.sensing import EVERY_TURN, sensor_specs

    if not getattr(profile, "sensors", None):
        return {}
    return {spec.name: spec.rows for spec in sensor_specs(profile) if spec.when == EVERY_TURN}


def _belief_robot(session, readings: dict[str, np.ndarray]):
    """The certified solver's belief policy for ``session``: its ``Pomdp`` over the outcomes,
    its ``BeliefSolution`` and the sensors its filter folds in. With every-turn readings
    (``readings``, the session seeing them) the vectors are those of each turn after its
    readings (``pwdsim.sim.exact.sensing.observed_belief``) and the kernel the POMDP's
    without them: a policy file's filter reads each sensor at the turn's start, then filters
    on the outcome, which is the same Bayes' rule."""
    from pwdsim.sim.exact.oracle import hidden_solution

    if not readings or getattr(session, "sensed", None) is None or not session.sensed.see:
        pomdp, solution = hidden_solution(session)
        return pomdp, solution, None
    from pwdsim.sim.exact.sensing import observed_belief, readings_solution

    sensing, full = readings_solution(session)
    _, solution = observed_belief(sensing, full)
    return sensing.base, solution, readings


def _psrl_readings(session, pomdp, solution, every: np.ndarray,
                   readings: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A trained psrl-belief's rows of the readings (``every`` (E, R), drawn or given) as a
    policy file's sensors: one sensor, its rows; several, the profile's rows when it was
    given them (learned joint rows are not a product of one row per sensor: refused)."""
    if len(readings) == 1:
        return {name: every for name in readings}
    if np.array_equal(every, session.sensed.every):
        return readings
    raise SettingsError("psrl-belief learned the joint rows of several sensors, which a "
                        "policy file cannot hold (it takes one row per sensor); export it "
                        "trained with psrl_readings: given, or export belief (docs/sensing.md)")


def _learner(session, settings, readings: dict | None = None) -> tuple[dict[str, Any], str]:
    """Replica 0's greedy policy after training, as a rule; ``readings`` the profile's
    every-turn sensors' rows, for a belief learner that sees them."""
    from pwdsim.sim.jobs import make_job
    from pwdsim.sim.learners import load as load_learner
    from pwdsim.sim.play import trained_q

    name = settings.agent
    learner = load_learner(name)
    trained = f"{name} after {settings.epochs} epochs, replica 0 of seed {settings.seed}"
    if getattr(learner, "SESSIONS", False):
        from pwdsim.sim.engine.replicas import run_replica
        from pwdsim.sim.engine.seeding import replica_generator
        sensed = getattr(session, "sensed", None)
        readings = readings if sensed is not None and sensed.see else {}
        sensors = None
        if name == "belief":
            pomdp, solution, sensors = _belief_robot(session, readings)
        else:
            job = make_job(session, settings)
            run = run_replica(job, replica_generator(settings.seed, 0))
            robot, _ = learner.robot(job.params, run.q, run.stats, session)
            pomdp, solution = robot.pomdp, robot.solution
            if readings:  # the drawn model over the outcomes; the rows apart
                pomdp, solution = learner.sampled_pomdp(job.params, run.stats, session)
                sensors = _psrl_readings(session, pomdp, solution, robot.every, readings)
        return (_belief(pomdp, solution, sensors),
                f"{trained}: its belief policy (its own model's filter)")
    q = trained_q(make_job(session, settings), settings.seed)
    if session.observation == "outcome":
        return ({"kind": "last-outcome",
                 "rule": {o: int(np.argmax(q[i])) for i, o in enumerate(OUTCOMES)}},
                f"{trained}, greedy on the last outcome")
    n_e = len(session.levels)
    table = np.array([[int(np.argmax(q[t * n_e + e])) for e in range(n_e)]
                      for t in range(session.turns)])
    return _by_turn(session, table), f"{trained}, greedy on the turn and the engagement"


def exported(source, settings, policy: str | None = None, *, agent: str | None = None,
             explore: float = 0.0, policy_id: str | None = None):
    """``(text, Policy, value, profile name)``: the policy file's text (to write), the policy
    as the runtime will load it, and its exact expected session return on ``source`` (a
    ``PolicyValue``; or, where it cannot be computed, the reason)."""
    from pwdsim.policy.exact import exact_value
    from pwdsim.policy.format import parse_policy, policy_text
    from pwdsim.profiles.check import load_profile

    document = export_policy(source, settings, policy, agent=agent, explore=explore,
                             policy_id=policy_id)
    text = policy_text(document)
    loaded = parse_policy(text.encode("utf-8"), document["id"])
    profile = source if hasattr(source, "dynamics") else load_profile(source)
    try:
        value = exact_value(loaded, profile, settings)
    except SettingsError as exc:  # a belief policy of its own model, over a long session
        value = str(exc)
    return text, loaded, value, profile.name
