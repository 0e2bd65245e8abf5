"""``pwdsim evaluate --plan``: how many logged sessions a study needs, by simulation.

For each study size, ``studies`` logs are simulated on the profile under the exploring
baseline (study k of size n from the generator of (seed, n, k)), each evaluated as
``pwdsim evaluate`` would with the logging policy's file and no model (pooled importance
sampling, the analysis that assumes nothing), and, beside it, with the profile itself as the
model (doubly robust: the most a right model can add). Power is the share of studies whose
(1 - delta) lower bound of the gain is above 0, with its Wilson 95% interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pwdsim.offline.evaluate import EvaluationError, evaluate_arrays
from pwdsim.offline.logged import simulate_logged
from pwdsim.offline.model import offline_model
from pwdsim.offline.values import exact_value, logged_model_values

#: Study sizes tried, in sessions.
SIZES = (50, 100, 250, 500, 1000, 2500, 5000)
#: The powers a plan answers for.
POWERS = (0.8, 0.9)


@dataclass
class Plan:
    """``rows``: per size (sessions, power without a model, its interval, power with the
    profile as the model, its interval); ``needed`` {(analysis, power): sessions or None};
    the exact ``gain`` of the candidate over the baseline on the profile; ``studies``."""

    candidate: str
    baseline: str
    profile: str
    gain: float
    delta: float
    studies: int
    rows: list[tuple]
    needed: dict


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson's 95% interval of a binomial share k / n."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def plan_study(policy_path, baseline_path, profile, *, delta: float = 0.05,
               studies: int = 200, seed: int = 0, sizes=SIZES) -> Plan:
    from pwdsim.errors import SettingsError
    from pwdsim.offline.from_log import (
        _reward_range,
        future_table,
        policy_distributions,
        settings_for,
        table_policy,
    )
    from pwdsim.policy.format import load_policy
    from pwdsim.profiles.check import load_profile

    if studies < 10:
        raise SettingsError(f"--studies must be at least 10, not {studies}")
    candidate, baseline = load_policy(policy_path), load_policy(baseline_path)
    if baseline.kind == "belief":
        raise EvaluationError("--plan simulates the study under --baseline, which must be a "
                              "table policy (constant, last-outcome, engagement, "
                              "turn-engagement), not a belief policy")
    settings = settings_for(baseline)
    loaded = load_profile(profile)
    m = offline_model(loaded, settings)
    base = table_policy(baseline, m)
    gain = exact_value_of(candidate, m, loaded) - exact_value(m, base)
    levels = candidate.levels
    ft_c, ft_b = future_table(candidate, m), future_table(baseline, m)
    widths = None
    if m.one_step:
        from pwdsim.offline.values import one_step_widths

        def dist(which, every):
            return policy_distributions(candidate if which == "pi" else baseline, every, levels)
        widths = [one_step_widths(m, ft_c, ft_b, dist)]
    rows = []
    for n in sizes:
        hits = [0, 0]
        for k in range(studies):
            rng = np.random.default_rng([seed, n, k])
            lg = simulate_logged(m, base, n, rng)
            pi = policy_distributions(candidate, lg, levels)
            mu = policy_distributions(baseline, lg, levels)
            common = dict(mu=mu, reward_range=_reward_range(settings),
                          gamma=float(settings.gamma), delta=delta)
            try:
                plain = evaluate_arrays(lg, pi, **common)
                values = (logged_model_values(m, ft_c, lg, pi)
                          + logged_model_values(m, ft_b, lg, mu))
                dr = evaluate_arrays(lg, pi, model_values=values, dr_widths=widths, **common)
            except EvaluationError:
                continue
            hits[0] += plain.certified
            hits[1] += dr.certified
        rows.append((n, hits[0] / studies, wilson(hits[0], studies),
                     hits[1] / studies, wilson(hits[1], studies)))
    needed = {}
    for j, analysis in ((1, "importance sampling"), (3, "doubly robust, right model")):
        for p in POWERS:
            needed[(analysis, p)] = next((r[0] for r in rows if r[j] >= p), None)
    return Plan(candidate.id, baseline.id, loaded.name, gain, delta, studies, rows, needed)


def exact_value_of(policy, m, profile) -> float:
    """A policy file's exact value on the model: tables by this stage's backward induction;
    a belief policy by ``pwdsim.policy.exact`` (the sum over its histories, or the lower end
    of its certified interval for long sessions)."""
    from pwdsim.offline.from_log import table_policy

    if policy.kind == "belief":
        from pwdsim.policy.exact import exact_value as file_value

        return float(file_value(policy, profile).value)
    return exact_value(m, table_policy(policy, m))
