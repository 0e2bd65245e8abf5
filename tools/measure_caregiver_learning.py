"""The figures of docs/caregiver.md's "Safety while learning" and "Advice while learning".

Trains each (learner, advice) arm on users/sessions/moderate-caregiver.yaml with the paper's
budget (100 epochs of 150 sessions) and 100 replicas (seed 0), and writes one JSON document
per arm to the folder given: per-epoch means and 95% intervals of the low turns, the return
and the cumulative regret, and per replica the cumulative regret at the end and the last
epoch's return (for the ratios' bootstrap intervals, ``summarise``).

    PYTHONPATH=. python tools/measure_caregiver_learning.py OUT [--profile NAME] [ARM ...]

An arm is ``LEARNER`` or ``LEARNER@RATE,ACCURACY``; without arms, every arm of the docs (those
of ``psrl-belief``, ``PSRL_ARMS``, are also measured on moderate-sessions: ``--profile
moderate-sessions``). ``--profile`` (default moderate-caregiver) names the profile; each
profile's arms go in the folder given, the summary compares the arms of one profile.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ARMS = (
    "q-learning", "shielded",
    "q-learning@0.2,0.9", "q-learning@0.2,0.6", "q-learning@0.05,0.9", "q-learning@0.5,0.9",
    "q-learning@0.5,0.6",
    "sarsa", "sarsa@0.2,0.9", "sarsa@0.2,0.6",
    "shielded@0.2,0.9",
    "psrl-belief", "psrl-belief@0.2,0.9", "psrl-belief@0.2,0.6",
)
PSRL_ARMS = ("psrl-belief", "psrl-belief@0.2,0.9", "psrl-belief@0.2,0.6")


def run_arm(arm: str, seeds: int = 100, profile: str = "moderate-caregiver") -> dict:
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.experiment import train
    from pwdsim.sim.settings_file import load_settings, parse_advice

    agent, _, advice = arm.partition("@")
    settings = load_settings(agent=agent, seeds=seeds, advice=parse_advice(advice or None))
    started = time.time()
    level = train(load_profile(profile), settings, keep_curves=True).levels[0]
    curves = {m: {part: getattr(level.curves[m], part).tolist() for part in ("mean", "low", "high")}
              for m in ("low_turns", "mean_low_turns", "average_return", "cumulative_regret",
                        "choice_regret")}
    return {"arm": arm, "profile": profile, "seeds": seeds, "seconds": time.time() - started, "curves": curves,
            "final_regret": level.per_replica["cumulative_regret"][:, -1].tolist(),
            "last_return": level.per_replica["average_return"][:, -1].tolist(),
            "last_choice_regret": level.per_replica["choice_regret"][:, -1].tolist()}


def ratio_interval(a, b, seed: int = 0, n: int = 10_000) -> tuple[float, float, float]:
    """mean(a) / mean(b) and its 95% percentile bootstrap interval (replicas resampled
    independently in each arm; ``numpy.random.default_rng(seed)``)."""
    a, b = np.asarray(a), np.asarray(b)
    rng = np.random.default_rng(seed)
    ra = a[rng.integers(0, a.size, (n, a.size))].mean(axis=1)
    rb = b[rng.integers(0, b.size, (n, b.size))].mean(axis=1)
    low, high = np.percentile(ra / rb, [2.5, 97.5])
    return float(a.mean() / b.mean()), float(low), float(high)


def difference_interval(a, b) -> tuple[float, float, float]:
    """mean(a) - mean(b) and its 95% Welch interval (normal quantile)."""
    a, b = np.asarray(a), np.asarray(b)
    d = a.mean() - b.mean()
    se = np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
    return float(d), float(d - 1.96 * se), float(d + 1.96 * se)


def summarise(folder: Path, profile: str = "moderate-caregiver") -> None:
    docs = [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]
    arms = {d["arm"]: d for d in docs if d.get("profile", "moderate-caregiver") == profile}
    for arm, doc in arms.items():
        c = doc["curves"]
        low = np.array(c["low_turns"]["mean"])
        print(f"{arm:22s} low turns: learning {c['mean_low_turns']['mean'][-1]:.2f} "
              f"[{c['mean_low_turns']['low'][-1]:.2f}, {c['mean_low_turns']['high'][-1]:.2f}] "
              f"last {low[-1]:.2f} [{c['low_turns']['low'][-1]:.2f}, "
              f"{c['low_turns']['high'][-1]:.2f}] worst epoch {low.max():.2f} "
              f"(upper {max(c['low_turns']['high']):.2f}); epochs above 3: {(low > 3).sum()}; "
              f"return: first {c['average_return']['mean'][0]:.2f} last "
              f"{c['average_return']['mean'][-1]:.2f} [{c['average_return']['low'][-1]:.2f}, "
              f"{c['average_return']['high'][-1]:.2f}] mean {np.mean(c['average_return']['mean']):.2f}; "
              f"regret {c['cumulative_regret']['mean'][-1]:.0f} "
              f"[{c['cumulative_regret']['low'][-1]:.0f}, {c['cumulative_regret']['high'][-1]:.0f}]"
              f"; {doc['seconds']:.0f} s")
    for arm, doc in arms.items():
        base = arm.partition("@")[0]
        if "@" in arm and base in arms:
            r = ratio_interval(doc["final_regret"], arms[base]["final_regret"])
            d = difference_interval(doc["last_return"], arms[base]["last_return"])
            g = difference_interval(doc["last_choice_regret"], arms[base]["last_choice_regret"])
            print(f"{arm:22s} regret / without advice {r[0]:.3f} [{r[1]:.3f}, {r[2]:.3f}]; "
                  f"last return - without {d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}]; "
                  f"last choice regret - without {g[0]:+.3f} [{g[1]:+.3f}, {g[2]:+.3f}]")


def main(argv: list[str]) -> None:
    folder = Path(argv[0])
    folder.mkdir(parents=True, exist_ok=True)
    rest = argv[1:]
    profile = "moderate-caregiver"
    if rest[:1] == ["--profile"]:
        profile, rest = rest[1], rest[2:]
    if rest[:1] == ["--summary"]:
        summarise(folder, profile)
        return
    tag = "" if profile == "moderate-caregiver" else profile + "_"
    for arm in rest or (ARMS if profile == "moderate-caregiver" else PSRL_ARMS):
        doc = run_arm(arm, profile=profile)
        name = tag + arm.replace("@", "_at_").replace(",", "_")
        (folder / f"{name}.json").write_text(json.dumps(doc))
        print(arm, f"{doc['seconds']:.0f} s", flush=True)
    summarise(folder, profile)


if __name__ == "__main__":
    main(sys.argv[1:])
