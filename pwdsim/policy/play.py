"""A policy file played against the simulated person: what ``pwdsim simulate --policy FILE``
logs, with the policy and each action's probability.

Session ``k`` is ``pwdsim.sim.play.play`` on replica k's generator of the seed (the person:
the start level, each outcome and next level, as every simulated session draws them), with
the robot acting through the policy file's ``Tracker`` (the same code as the runtime,
``pwdsim.robot``): it is told the last outcome, the true level as the reading
``engagement`` when its kind conditions on it (a perfect sensor), and its exploration draws
come from the robot's own stream (``robot_generator(seed, k, CHOICE_STREAM)``), so a robot
runtime loaded with the same seed makes the same choices. Whether the robot follows up is
the person's draw here (part of the simulated turn), as in every simulation of pwdsim.
"""

from __future__ import annotations

from dataclasses import dataclass

from pwdsim.policy.format import CHOICE_STREAM, Policy, draw_action, robot_generator


@dataclass(frozen=True)
class PolicyTurn:
    """One simulated turn: the ``Turn`` of ``pwdsim.sim.play`` and the ``propensity`` the
    policy gave its action."""

    turn: object
    propensity: float
    readings: tuple = ()


def play_policy(policy: Policy, session, rng, k: int, seed: int, number: int = 0,
                read=None, sensors: tuple[str, ...] = ()):
    """The turns (``PolicyTurn``) of one session of ``session`` (a ``SessionModel``) played by
    ``policy``; ``rng`` is the person's generator, ``k`` the robot's session index. With
    ``read`` (``read(level) -> readings``, one per name of ``sensors``, None for a sensor not
    read), each turn's readings are drawn at the turn's true level before the robot chooses
    and given to it (a belief policy's filter folds in those of its sensors); they are
    returned in each ``PolicyTurn.readings``."""
    from pwdsim.sim.model.mdp import STATES
    from pwdsim.sim.play import play

    tracker = policy.tracker()
    choices = robot_generator(seed, k, CHOICE_STREAM)
    taken: list[tuple[int, float]] = []
    seen: list[tuple] = []
    n_o = len(STATES)
    engagement_kind = bool(policy.requires)

    def act(t: int, s: int) -> int:
        if t > 0:
            tracker.advance(taken[-1][0], STATES[s % n_o])
        readings = {policy.engagement_from: session.levels[s // n_o]} if engagement_kind else {}
        if read is not None:
            values = read(session.levels[s // n_o])
            seen.append(values)
            readings = {**{n: v for n, v in zip(sensors, values, strict=True) if v is not None},
                        **readings}
        tracker.see(readings or None)
        probs = tracker.probabilities()
        a = draw_action(probs, choices)
        taken.append((a, probs[a]))
        return a

    turns = play(session, act, rng, number=number)
    if read is None:
        return [PolicyTurn(turn, p) for turn, (_, p) in zip(turns, taken, strict=True)]
    return [PolicyTurn(turn, p, r) for turn, (_, p), r in zip(turns, taken, seen, strict=True)]


class SimulatedPerson:
    """What the profile's person would do at a rehearsal's turn, given what happened: the
    belief over their level (Bayes' rule on the profile's own numbers, from its start) and the
    probabilities of each response to the action asked. ``Pomdp`` of ``pwdsim.sim.model.pomdp``."""

    def __init__(self, profile, settings) -> None:
        from pwdsim.sim.model.pomdp import from_session
        from pwdsim.sim.model.session import compile_session, progression_target

        session = compile_session(profile, settings, target=progression_target(profile))
        self.pomdp = from_session(session)
        self.belief = self.pomdp.start.copy()

    def responses(self, action: int) -> dict[str, float]:
        """P(relevant), P(irrelevant), P(none) of a follow-up asked with ``action``'s
        difficulty, at the current belief."""
        p = self.belief @ self.pomdp.kernel[:, action, :, :].sum(axis=2)  # (4,) NF RR IR NR
        asked = float(p[1:].sum())
        return {name: float(x) / asked if asked > 0 else 0.0
                for name, x in zip(("relevant", "irrelevant", "none"), p[1:], strict=True)}

    def observe(self, action: int, outcome: str) -> None:
        """Bayes' rule after ``action`` ended in ``outcome`` (NF, RR, IR, NR)."""
        from pwdsim.sim.model.pomdp import update

        self.belief, _ = update(self.pomdp, self.belief, action,
                                ("NF", "RR", "IR", "NR").index(outcome))
