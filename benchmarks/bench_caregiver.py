"""Time of the safety references of a caregiver profile, against the hidden solver it extends.

Run: ``python benchmarks/bench_caregiver.py [--profile NAME] [--repeat R]``.
In one process, one core: the unconstrained certified POMDP solve (``solve_pomdp``, the
reference), the visible constrained LP, the hidden constrained interval, on a profile with
sensors the same interval with their readings (``sensed_safety``), and every safety
reference ``pwdsim solve`` computes (the three call rules included). Each figure is the best
of ``--repeat`` timings of process CPU time (``time.process_time``: on a shared machine, wall
time counts the waits for a core), after one untimed run that imports scipy; each is
printed as a ratio to the reference's, with the load average.
"""

from __future__ import annotations

import argparse
import os
import time

import pwdsim
from pwdsim.sim.exact.belief import solve_pomdp
from pwdsim.sim.exact.constrained import constrained_plan, level_model, safety_limits
from pwdsim.sim.exact.constrained_hidden import solve_constrained_hidden
from pwdsim.sim.exact.safety import safety_references, sensed_safety
from pwdsim.sim.model.pomdp import from_session
from pwdsim.sim.model.session import compile_session
from pwdsim.sim.settings import Settings


def best(repeat: int, work) -> float:
    """The least CPU time of ``repeat`` runs of ``work()``."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        work()
        times.append(time.process_time() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="moderate-caregiver")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    profile, settings = pwdsim.load_profile(args.profile), Settings()
    session = compile_session(profile, settings)
    pomdp, limits = from_session(session), safety_limits(profile)
    model = level_model(session)
    plan = constrained_plan(model, limits)  # untimed: imports scipy
    solution = solve_pomdp(pomdp)
    figures = {
        "unconstrained hidden solve (reference)": best(args.repeat, lambda: solve_pomdp(pomdp)),
        "visible constrained LP": best(args.repeat, lambda: constrained_plan(model, limits)),
        "hidden constrained interval": best(args.repeat, lambda: solve_constrained_hidden(
            pomdp, limits, plan.multipliers)),
    }
    if profile.sensors:
        figures["constrained interval with sensors"] = best(args.repeat, lambda: sensed_safety(
            profile, pomdp, limits, plan.multipliers))
    figures |= {
        "every safety reference": best(args.repeat, lambda: safety_references(
            profile, settings, session, solution)),
    }
    reference = figures["unconstrained hidden solve (reference)"]
    print(f"{args.profile}, {session.turns} turns, {session.n_actions} actions; load average "
          f"{os.getloadavg()[0]:.1f}; CPU seconds, best of {args.repeat}")
    for name, seconds in figures.items():
        print(f"  {name:40s} {seconds:7.3f} s  ({seconds / reference:5.2f} x the reference)")


if __name__ == "__main__":
    main()
