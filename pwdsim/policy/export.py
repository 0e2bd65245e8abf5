"""Export a strategy of pwdsim as a policy document (``pwdsim.policy.format``).

Each reference is taken from the same computation the simulator plays, so a robot that loads
the file acts as ``pwdsim session`` / ``pwdsim.sim.play`` does:

- ``oracle``: the best plan with engagement visible (``references(session).oracle_policy``,
  (T, E)) -> kind ``turn-engagement``;
- ``myopic``: the one-step optimum at the visible level (``myopic_policy`` (E,)) -> kind
  ``engagement``;
- ``belief``: the certified POMDP solution's alpha-vectors and its filter (``hidden_solution``:
  the lower bound's policy, ``BeliefRobot``'s) -> kind ``belief``;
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
    from pwdsim.sim.exact.oracle import hidden_solution, session_references
    from pwdsim.sim.run import profile_source

    if (policy is None) == (agent is None):
        raise SettingsError("export needs either --policy or --agent (not both)")
    if not 0 <= explore < 1:
        raise SettingsError(f"--explore {explore}: a probability from 0 up to (not including) 1")
    src = profile_source(source)
    profile = src.profile
    check_playable(profile)
    if agent is not None or policy == "belief":
        from pwdsim.sim.sensors import refuse_sensors

        refuse_sensors(profile, agent if agent is not None else "the belief robot",
                       "a policy file has no readings yet (its belief kind filters on the "
                       "outcome alone; `pwdsim session` plays it with the readings)")
    observe = settings.observe if agent is not None else "outcome"
    session, refs = session_references(profile, settings, observe)
    body: dict[str, Any]
    name = agent if agent is not None else policy
    if agent is not None:
        body, source_text = _learner(session, settings.model_copy(update={"agent": agent}))
    elif policy == "oracle":
        body = _by_turn(session, refs.oracle_policy)
        source_text = "oracle: the best plan with engagement visible (backward induction)"
    elif policy == "myopic":
        body = {"kind": "engagement",
                "rule": {lvl: int(refs.myopic_policy[e]) for e, lvl in enumerate(session.levels)}}
        source_text = "myopic: the one-step optimum at the visible engagement level"
    elif policy == "belief":
        pomdp, solution = hidden_solution(session)
        body = _belief(pomdp, solution)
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


def _belief(pomdp, solution) -> dict[str, Any]:
    """A ``BeliefSolution`` and its ``Pomdp`` as a ``belief`` rule and filter (numbers as
    float64 text, which reads back bit for bit)."""
    return {"kind": "belief",
            "rule": {"alphas": [a.tolist() for a in solution.alphas],
                     "choices": [[int(x) for x in acts] for acts in solution.alpha_actions]},
            "filter": {"start": pomdp.start.tolist(), "kernel": pomdp.kernel.tolist()}}


def _learner(session, settings) -> tuple[dict[str, Any], str]:
    """Replica 0's greedy policy after training, as a rule."""
    from pwdsim.sim.jobs import make_job
    from pwdsim.sim.learners import load as load_learner
    from pwdsim.sim.play import trained_q

    name = settings.agent
    learner = load_learner(name)
    trained = f"{name} after {settings.epochs} epochs, replica 0 of seed {settings.seed}"
    if getattr(learner, "SESSIONS", False):
        from pwdsim.sim.engine.replicas import run_replica
        from pwdsim.sim.engine.seeding import replica_generator
        from pwdsim.sim.exact.oracle import hidden_solution

        if name == "belief":
            pomdp, solution = hidden_solution(session)
        else:
            job = make_job(session, settings)
            run = run_replica(job, replica_generator(settings.seed, 0))
            robot, _ = learner.robot(job.params, run.q, run.stats, session)
            pomdp, solution = robot.pomdp, robot.solution
        return _belief(pomdp, solution), f"{trained}: its belief policy (its own model's filter)"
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
