"""Speed of ``pwdsim evaluate`` on 10,000 logged sessions of 20 turns (the goal: 5 s without
a bootstrap), against reading and counting the same log as ``pwdsim fit`` does (the
reference, in the same run), and the simulated-study checks of docs/evaluate.md.

    PYTHONPATH=$PWD python benchmarks/bench_evaluate.py [--studies 200]
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
import time
from pathlib import Path

import numpy as np


def write_log(path: Path, n: int, policy_file: Path, profile: str, seed: int = 0) -> None:
    from pwdsim.offline.from_log import settings_for, table_policy
    from pwdsim.offline.logged import simulate_logged
    from pwdsim.offline.model import offline_model
    from pwdsim.policy.format import load_policy
    from pwdsim.profiles.check import load_profile

    lp = load_policy(policy_file)
    settings = settings_for(lp)
    m = offline_model(load_profile(profile), settings)
    lg = simulate_logged(m, table_policy(lp, m), n, np.random.default_rng(seed))
    names = {2: "relevant", 3: "irrelevant", 4: "none"}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["person", "session", "turn", "engagement", "rate", "difficulty",
                    "followed_up", "response", "policy", "propensity"])
        for i in range(lg.n_sessions):
            for t in range(lg.turns):
                r, d = m.actions[lg.action[i, t]]
                w.writerow(["p", i + 1, t + 1, m.levels[lg.level[i, t]], r, d,
                            "true" if lg.followed[i, t] else "false",
                            names.get(int(lg.outcome[i, t]), ""), lp.ref,
                            repr(float(lg.propensity[i, t]))])


def policy_files(folder: Path) -> tuple[Path, Path]:
    from pwdsim.policy import export_policy
    from pwdsim.policy.format import policy_text
    from pwdsim.sim.settings import Settings

    s = Settings()
    logging = folder / "moderate-sessions-myopic.policy.json"
    logging.write_text(policy_text(export_policy("moderate-sessions", s, "myopic",
                                                 explore=0.1)))
    cand = folder / "moderate-sessions-last-outcome.policy.json"
    cand.write_text(policy_text(export_policy("moderate-sessions", s, "last-outcome")))
    return logging, cand


def speed(folder: Path) -> dict:
    from pwdsim.data.counts import count_rows
    from pwdsim.data.logs import read_log
    from pwdsim.offline.from_log import evaluate_log

    logging, cand = policy_files(folder)
    log = folder / "big.csv"
    write_log(log, 10_000, logging, "moderate-sessions")
    t0 = time.perf_counter()
    count_rows(read_log(log, (0.1, 0.4, 0.7, 1.0)).rows())
    reference = time.perf_counter() - t0
    out = {"rows": 200_000, "read_and_count_s": reference}
    for model, boot in ((None, 0), ("moderate-sessions", 0), (None, 1000)):
        t0 = time.perf_counter()
        evaluate_log(log, cand, model=model, logged_policy=logging, bootstrap=boot)
        took = time.perf_counter() - t0
        label = (model or "no model") + (f", bootstrap {boot}" if boot else "")
        out[f"evaluate_s[{label}]"] = took
        out[f"ratio_to_reading[{label}]"] = took / reference
    return out


def studies(n_studies: int) -> dict:
    """Coverage, bound validity and power over simulated one-step studies (moderate, uniform
    logging, the candidate the best action per level; DR with the true profile)."""
    from pwdsim.offline.evaluate import evaluate_arrays
    from pwdsim.offline.logged import simulate_logged
    from pwdsim.offline.model import offline_model
    from pwdsim.offline.policies import deterministic, logged_distributions, state_table, uniform
    from pwdsim.offline.values import exact_value, logged_model_values, one_step_widths
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.settings import Settings

    m = offline_model(load_profile("moderate"), Settings())
    logp = uniform("engagement", 3, 12)
    cand = deterministic("engagement", [11, 10, 9], 12)
    truth, gain = exact_value(m, cand), exact_value(m, cand) - exact_value(m, logp)

    def dist(which, every):
        return logged_distributions(cand if which == "pi" else logp, every)
    widths = [one_step_widths(m, state_table(cand, m), state_table(logp, m), dist)]
    out = {"truth": truth, "gain": gain}
    for n in (50, 100, 250, 1000):
        rng = np.random.default_rng(n)
        tallies: dict = {}
        for _ in range(n_studies):
            lg = simulate_logged(m, logp, n, rng)
            pi, mu = logged_distributions(cand, lg), logged_distributions(logp, lg)
            mv = (logged_model_values(m, state_table(cand, m), lg, pi)
                  + logged_model_values(m, state_table(logp, m), lg, mu))
            for label, kw in (("no model", {}), ("true model", {"model_values": mv,
                                                               "dr_widths": widths})):
                ev = evaluate_arrays(lg, pi, mu=mu, reward_range=(-0.6, 3.0), **kw)
                for k, e in ev.estimates.items():
                    t = tallies.setdefault(k, [0, 0, 0.0])
                    t[0] += e.low <= truth <= e.high
                    t[1] += e.lower <= truth if e.lower == e.lower else 0
                    t[2] += (e.value - truth) ** 2
                g = tallies.setdefault(f"gain certified [{label}]", [0, 0, 0.0])
                g[0] += ev.certified
                g[1] += ev.gain.lower > gain
        out[n] = {k: {"coverage": v[0] / n_studies / (2 if k.startswith(("PDIS", "WIS")) else 1),
                      "bound_below_truth": v[1] / n_studies / (2 if k.startswith(("PDIS", "WIS")) else 1),
                      "rmse": (v[2] / n_studies / (2 if k.startswith(("PDIS", "WIS")) else 1)) ** 0.5}
                  if not k.startswith("gain") else {"power": v[0] / n_studies,
                                                     "over_claims": v[1] / n_studies}
                  for k, v in tallies.items()}
    return out


def fitted_power(n_studies: int, n: int = 1000) -> dict:
    """Power and over-claims at ``n`` one-step sessions with the model fitted from each log
    (the split bound of ``--model fit``), as ``pwdsim evaluate --model fit`` runs it."""
    from pwdsim.offline.evaluate import evaluate_arrays
    from pwdsim.offline.logged import simulate_logged
    from pwdsim.offline.model import offline_model
    from pwdsim.offline.policies import deterministic, logged_distributions, state_table, uniform
    from pwdsim.offline.refit import cross_fitted, split_fitted
    from pwdsim.offline.values import exact_value, logged_model_values, one_step_widths
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.settings import Settings

    s = Settings()
    m = offline_model(load_profile("moderate"), s)
    logp = uniform("engagement", 3, 12)
    cand = deterministic("engagement", [11, 10, 9], 12)
    truth, gain = exact_value(m, cand), exact_value(m, cand) - exact_value(m, logp)

    def dist(which, every):
        return logged_distributions(cand if which == "pi" else logp, every)

    def values(mf, part, pi, mu):
        return (logged_model_values(mf, state_table(cand, mf), part, pi)
                + logged_model_values(mf, state_table(logp, mf), part, mu))
    rng = np.random.default_rng(99)
    hits = over = below = 0
    for _ in range(n_studies):
        lg = simulate_logged(m, logp, n, rng)
        pi, mu = logged_distributions(cand, lg), logged_distributions(logp, lg)
        labels, models = cross_fitted(lg, m.levels, s, solver="scipy")
        arrays = [np.zeros(lg.action.shape) for _ in range(4)]
        for k, mf in enumerate(models):
            idx = labels == k
            for a, x in zip(arrays, values(mf, lg.subset(idx), pi[idx], mu[idx]), strict=True):
                a[idx] = x
        used, mf = split_fitted(lg, m.levels, s, solver="scipy")
        bound = (used, values(mf, lg.subset(used), pi[used], mu[used]),
                 one_step_widths(mf, state_table(cand, mf), state_table(logp, mf), dist))
        ev = evaluate_arrays(lg, pi, mu=mu, reward_range=(-0.6, 3.0), model_values=tuple(arrays),
                             folds=labels, bound_values=bound)
        hits += ev.certified
        over += ev.gain.lower > gain
        below += ev.estimates["DR (pooled)"].lower <= truth
    return {"sessions": n, "studies": n_studies, "power": hits / n_studies,
            "over_claims": over / n_studies, "value_bound_below_truth": below / n_studies}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--studies", type=int, default=200)
    parser.add_argument("--skip-speed", action="store_true")
    parser.add_argument("--fitted", action="store_true", help="only the fitted-model power")
    args = parser.parse_args()
    if args.fitted:
        print(json.dumps(fitted_power(args.studies), indent=2))
        return
    if not args.skip_speed:
        with tempfile.TemporaryDirectory() as folder:
            print(json.dumps(speed(Path(folder)), indent=2))
    print(json.dumps(studies(args.studies), indent=2))


if __name__ == "__main__":
    main()
