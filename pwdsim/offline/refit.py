"""A model fitted from logged sessions by ``pwdsim fit``'s estimate, and cross-fitting.

The doubly robust estimator may use a model fitted from the same log only if the sessions it
is applied to did not shape the model: with K folds, fold k's values come from the model fitted
on the other folds (``cross_fitted``). Folds are fixed before the data: session i is in fold
i mod K.
"""

from __future__ import annotations

import datetime
from collections import Counter

import numpy as np

from pwdsim.data.counts import Counts
from pwdsim.data.fit import DEFAULT_PRIOR, fit_counts
from pwdsim.offline.model import OfflineModel, offline_model
from pwdsim.vocab import ENGAGEMENT_LEVELS

#: Cross-fitting folds, for the doubly robust estimate and its interval.
FOLDS = 2
#: For the lower bound, a model fitted on the sessions i mod BOUND_SPLIT == 0 (a fifth) values
#: the others: one bound over 80% of the sessions is tighter than two over half each at
#: delta / 2 (measured: docs/evaluate.md).
BOUND_SPLIT = 5


def counts_of(logged, levels: tuple[str, ...]) -> Counts:
    """The counts ``pwdsim fit`` would make of these sessions (every turn's level recorded;
    ``levels`` names ``logged.level``'s indices)."""
    counts = Counts()
    index = np.array([ENGAGEMENT_LEVELS.index(lvl) for lvl in levels])
    m = logged.mask
    level = index[np.where(m, logged.level, 0)]
    d = logged.difficulty[logged.action]
    response = logged.outcome - 2  # RR 0, IR 1, NR 2
    asked = m & logged.followed
    np.add.at(counts.responses, (level[asked], d[asked], response[asked]), 1)
    np.add.at(counts.start, level[:, 0][m[:, 0]], 1)
    row = np.where(logged.followed, logged.outcome - 1, 0)  # no_follow_up 0, then RR, IR, NR
    both = m[:, :-1] & m[:, 1:]
    np.add.at(counts.transitions, (level[:, :-1][both], row[:, :-1][both], d[:, :-1][both],
                                   level[:, 1:][both]), 1)
    lengths = m.sum(axis=1)
    counts.lengths = Counter(int(x) for x in lengths)
    counts.rows = int(m.sum())
    counts.sessions = logged.n_sessions
    counts.annotated_rows = counts.rows
    return counts


def fitted_profile(logged, levels: tuple[str, ...], *, name: str = "refit",
                   cognition: str = "moderate", prior: float = DEFAULT_PRIOR,
                   solver: str = "auto"):
    """The profile ``pwdsim fit`` fits to these sessions, loaded (its YAML checked as any
    profile's)."""
    from pwdsim import __version__
    from pwdsim.data.fitted import profile_text
    from pwdsim.profiles.check import check_data
    from pwdsim.profiles.yamlio import parse_yaml

    fit = fit_counts(counts_of(logged, levels), prior, solver)
    text = profile_text(fit, name=name, cognition=cognition, log="(sessions)", sha256="f" * 64,
                        date=datetime.date(2000, 1, 1), version=__version__)
    data, positions = parse_yaml(text, f"{name}.yaml")
    report = check_data(data, positions, f"{name}.yaml")
    if report.errors:
        raise RuntimeError("the fitted profile does not validate: "
                           + "; ".join(d.format() for d in report.errors))
    return report.profile


def fold_of(n: int, folds: int = FOLDS) -> np.ndarray:
    """(N,) each session's fold: i mod K."""
    return np.arange(n) % folds


def cross_fitted(logged, levels, settings, folds: int = FOLDS, **fit_options
                 ) -> tuple[np.ndarray, list[OfflineModel]]:
    """Each session's fold (N,) and, per fold, the model fitted on the other folds."""
    labels = fold_of(logged.n_sessions, folds)
    models = []
    for k in range(folds):
        profile = fitted_profile(logged.subset(labels != k), levels, **fit_options)
        models.append(offline_model(profile, settings))
    return labels, models


def split_fitted(logged, levels, settings, **fit_options) -> tuple[np.ndarray, OfflineModel]:
    """The mask (N,) of the sessions a bound uses and the model fitted on the rest (the
    sessions i mod ``BOUND_SPLIT`` == 0)."""
    used = np.arange(logged.n_sessions) % BOUND_SPLIT != 0
    profile = fitted_profile(logged.subset(~used), levels, **fit_options)
    return used, offline_model(profile, settings)
