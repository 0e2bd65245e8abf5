"""``pwdsim improve``: SPIBB from a log and the policy that wrote it, to a new policy file.

The log is read as ``pwdsim evaluate`` reads it; the model is ``pwdsim fit``'s estimate from
the whole log (engagement must be recorded); the new policy is ``pwdsim.offline.spibb``'s;
its gain over the baseline is then estimated by ``evaluate`` on the same log with a model
fitted from it. That estimate reuses the sessions that chose the policy, so its bound is
optimistic: the report says so, and docs/evaluate.md shows the guarantee measured instead
(new policy's exact value at least the baseline's in simulated studies).
"""

from __future__ import annotations

import datetime
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pwdsim.offline.evaluate import EvaluationError
from pwdsim.offline.from_log import (
    LogEvaluation,
    evaluate_log,
    read_logged,
    settings_for,
    table_policy,
)
from pwdsim.offline.model import offline_model
from pwdsim.offline.refit import fitted_profile
from pwdsim.offline.spibb import DEFAULT_THRESHOLD, Improvement, improve

OUTCOMES = ("Q", "NF", "RR", "IR", "NR")


@dataclass
class LogImprovement:
    """The ``improvement``, the new policy's ``document`` and its JSON ``text``, the
    ``evaluation`` of the new policy on the log (None when it could not be made: the
    ``notes`` say why), and the ``threshold`` used."""

    improvement: Improvement
    document: dict[str, Any]
    text: str
    evaluation: LogEvaluation | None
    threshold: int
    baseline: str
    log: str
    notes: list[str] = field(default_factory=list)


def improve_log(log_path, baseline_path, *, threshold: int = DEFAULT_THRESHOLD,
                delta: float = 0.05, policy_id: str | None = None) -> LogImprovement:
    """SPIBB on the log at ``log_path`` from the baseline policy file that wrote it."""
    from pwdsim import __version__
    from pwdsim.errors import SettingsError
    from pwdsim.policy.format import load_policy, policy_text

    if threshold < 0:
        raise SettingsError(f"--threshold must be at least 0, not {threshold}")
    baseline = load_policy(baseline_path)
    if baseline.kind == "belief":
        raise EvaluationError(f"the baseline {baseline.id!r} chooses from a belief; improve "
                              "works on table policies (constant, last-outcome, engagement, "
                              "turn-engagement)")
    settings = settings_for(baseline)
    lf = read_logged(log_path, settings, baseline.levels)
    logged = lf.logged
    if lf.refs and baseline.ref not in lf.refs:
        raise EvaluationError(f"{baseline_path}: the log {lf.display} was written under "
                              f"{', '.join(lf.refs)}, not this baseline ({baseline.ref}); SPIBB "
                              "needs the policy that wrote the log")
    if (logged.mask & (logged.level < 0)).any():
        raise EvaluationError("improve fits a model from the log and needs the engagement "
                              "recorded at every turn; this log has turns without it")
    model = offline_model(fitted_profile(logged, baseline.levels), settings)
    if model.turns != logged.turns and not model.one_step:
        model = _with_turns(model, logged.turns)
    base = table_policy(baseline, model)
    result = improve(model, base, logged, threshold)
    ident = policy_id or f"{baseline.id}-spibb"
    document = _document(baseline, result, ident, lf, threshold, __version__)
    text = policy_text(document)
    notes = []
    evaluation = None
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{ident}.policy.json"
        path.write_text(text, encoding="utf-8")
        try:
            evaluation = evaluate_log(log_path, path, model="fit", delta=delta,
                                      logged_policy=baseline_path)
        except EvaluationError as exc:
            notes.append(f"the new policy could not be evaluated on the log: {exc}")
    notes.append("the gain's bound reuses the sessions that chose the new policy: it is "
                 "optimistic (docs/evaluate.md measures the guarantee on simulated studies)")
    return LogImprovement(result, document, text, evaluation, threshold, baseline.id,
                          lf.display, notes)


def _with_turns(model, turns):
    import dataclasses

    return dataclasses.replace(model, turns=turns)


def _document(baseline, result: Improvement, ident: str, lf, threshold: int, version: str):
    table = result.policy.probabilities  # (T', O, A)

    def choice(row):
        row = np.asarray(row, dtype=float)
        hot = np.flatnonzero(row > 1 - 1e-12)
        if len(hot) == 1:
            return int(hot[0])
        rounded = [float(x) for x in row]
        rounded[int(np.argmax(row))] += 1.0 - sum(rounded)
        return rounded

    levels = list(baseline.levels)
    if result.policy.kind == "outcome":
        kind, rule = "last-outcome", {o: choice(table[0, i]) for i, o in enumerate(OUTCOMES)}
    elif table.shape[0] == 1:
        kind, rule = "engagement", {lvl: choice(table[0, e]) for e, lvl in enumerate(levels)}
    else:
        kind = "turn-engagement"
        rule = [{lvl: choice(table[t, e]) for e, lvl in enumerate(levels)}
                for t in range(table.shape[0])]
    document = {
        "format": "pwdsim-policy", "version": 1, "id": ident, "kind": kind,
        "description": f"SPIBB (threshold {threshold}) from {baseline.id} on {lf.display}",
        "levels": levels,
        "actions": [{"rate": float(r), "difficulty": d} for r, d in baseline.actions],
        "turns": baseline.turns, "explore": 0.0,
    }
    if kind != "last-outcome":
        document["engagement_from"] = baseline.engagement_from
    document["rule"] = rule
    document["provenance"] = {
        "profile": f"fitted from {Path(lf.display).name}", "profile_sha256": lf.sha256,
        "settings": {}, "seed": 0, "pwdsim": version,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "source": f"pwdsim improve: Pi_b-SPIBB from {baseline.ref}, threshold {threshold}; "
                  f"fitted model's value {result.model_value:.6g} against the baseline's "
                  f"{result.model_baseline:.6g}",
    }
    return document
