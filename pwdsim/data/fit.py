"""The order-restricted fit of a profile to a log's counts, with credible intervals.

The estimate
    Each cell (engagement level e, difficulty d) has response probabilities p[e, d] =
    (relevant, irrelevant, none) on the simplex. With counts n[e, d, k] and a Dirichlet prior
    of ``prior`` pseudo-counts per response (0.5, Jeffreys', by default), the fit maximises

        sum_{e, d, k} (n[e, d, k] + prior) log p[e, d, k]

    subject to exactly the paper's rules as ``pwdsim.profiles.check`` reads them:
    ``difficulty-order`` (at each level, relevant never rises and none never falls as
    questions get harder) and ``engagement-order`` (at each difficulty, the response rate
    relevant + irrelevant never rises, i.e. none never falls, from one level present to the
    next lower one). Without the constraints the maximiser is the posterior mean
    (n + prior) / (N + 3 prior): no probability is 0 or 1 unless the prior is 0. With them it
    is the order-restricted maximum of the prior-smoothed likelihood (the order-restricted
    MLE when ``prior`` is 0).
The solver
    A cell is a trinomial with two of its components ordered (relevant down, none up), so
    even one order is not the binomial case that weighted pool-adjacent-violators solves
    exactly; the problem is a small convex program (at most 27 unknowns, concave objective,
    linear constraints), solved by cvxpy with Clarabel (the ``fit`` extra). Without cvxpy the
    same program is solved by scipy's SLSQP from a feasible start (every cell uniform), with
    the analytic gradient: slower to converge and less exact (tested to 1e-5 against cvxpy),
    but it needs no extra. ``isotonic`` (scipy's weighted PAVA) solves the binomial case, and
    the tests check the convex program against it there.
The intervals
    Each probability's 95% equal-tailed credible interval is taken from the unconstrained
    Dirichlet posterior Dirichlet(n + prior), *before* the constraint: its marginal is
    Beta(n_k + prior, N + 3 prior - n_k - prior). It says how sure one cell's own data make
    its number; with the Jeffreys prior it is also close to a 95% confidence interval (tested
    by simulation). Where the data break a rule the constraint may move the fitted number
    outside its cell's interval: the report then shows the move. The posterior truncated to
    the rules would be narrower where a rule binds, and its coverage is not 95%; it is not
    reported.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from decimal import ROUND_HALF_EVEN, Decimal

import numpy as np

from pwdsim.data.counts import Counts
from pwdsim.errors import DependencyError, install_command
from pwdsim.profiles.sessions import ROWS
from pwdsim.vocab import DIFFICULTIES, ENGAGEMENT_LEVELS, OUTCOMES

#: The Dirichlet pseudo-count per response: Jeffreys' prior.
DEFAULT_PRIOR = 0.5
#: The credible level of the intervals.
CREDIBLE = 0.95
#: A cell answered fewer times than this is flagged: its interval is wider than about 0.5.
THIN = 10
#: Decimal places of the probabilities written to a profile (far finer than any interval).
PLACES = 4
#: A move by the constraint smaller than half the last decimal written is not reported (the
#: interior-point solver is exact to about 1e-6).
MOVE_TOLERANCE = 0.5 * 10 ** -PLACES

#: Clarabel's stopping tolerances: tight, for numbers exact to about 1e-7 (27 unknowns: cheap).
CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                       "tol_ktratio": 1e-8}

RELEVANT, IRRELEVANT, NONE = range(3)


@dataclass(frozen=True)
class Constraint:
    """``p[big, k] >= p[small, k]`` over flattened cells (``e * 3 + d`` of the levels
    present), for the named rule."""

    big: int
    small: int
    k: int
    rule: str


def constraints(n_levels: int) -> list[Constraint]:
    """The paper's rules over ``n_levels`` levels present (most engaged first) and the three
    difficulties, as ``pwdsim.profiles.check`` applies them."""
    out = []
    for e in range(n_levels):
        for d in range(len(DIFFICULTIES) - 1):
            easier, harder = e * 3 + d, e * 3 + d + 1
            out.append(Constraint(easier, harder, RELEVANT, "difficulty-order"))
            out.append(Constraint(harder, easier, NONE, "difficulty-order"))
    for e in range(n_levels - 1):
        for d in range(len(DIFFICULTIES)):
            out.append(Constraint((e + 1) * 3 + d, e * 3 + d, NONE, "engagement-order"))
    return out


def restricted_mle(weights: np.ndarray, rules: list[Constraint], *,
                   solver: str = "auto") -> np.ndarray:
    """The maximiser p (C, K) of ``sum w log p`` over rows on the simplex with ``rules``.

    ``weights``: (C, K), positive (counts plus the prior). ``solver``: ``cvxpy``,
    ``scipy`` (the fallback) or ``auto`` (cvxpy when installed). Unconstrained, p = w / w.sum.
    """
    weights = np.asarray(weights, dtype=float)
    unconstrained = weights / weights.sum(axis=1, keepdims=True)
    if not violated(unconstrained, rules):
        return unconstrained
    if solver == "auto":
        solver = "cvxpy" if _has_cvxpy() else "scipy"
    p = _cvxpy(weights, rules) if solver == "cvxpy" else _slsqp(weights, rules)
    p = np.clip(p, 1e-15, None)
    return p / p.sum(axis=1, keepdims=True)


def violated(p: np.ndarray, rules: list[Constraint], tol: float = 0.0) -> list[tuple]:
    """``(rule, by how much)`` for each of ``rules`` that ``p`` (C, K) breaks by more than
    ``tol``."""
    return [(c, float(p[c.small, c.k] - p[c.big, c.k])) for c in rules
            if p[c.small, c.k] > p[c.big, c.k] + tol]


def _has_cvxpy() -> bool:
    try:
        import cvxpy  # noqa: F401
    except ImportError:
        return False
    return True


def _cvxpy(weights: np.ndarray, rules: list[Constraint]) -> np.ndarray:
    try:
        import cvxpy as cp
    except ImportError:
        raise DependencyError("the fit with cvxpy needs the 'fit' extra: "
                              f"{install_command('fit')}") from None
    p = cp.Variable(weights.shape)
    cons = [cp.sum(p, axis=1) == 1, p >= 0]
    cons += [p[c.big, c.k] >= p[c.small, c.k] for c in rules]
    problem = cp.Problem(cp.Maximize(cp.sum(cp.multiply(weights, cp.log(p)))), cons)
    # Clarabel's default gaps (1e-8) leave the flat optimum of a few counts off by 1e-5; at
    # the tighter ones it may stop short ("optimal_inaccurate"): SLSQP then polishes from
    # where it stopped (or from the uniform point if it has nothing).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        try:
            problem.solve(solver=cp.CLARABEL, **CLARABEL_TOLERANCES)
        except cp.error.SolverError:
            pass
    if problem.status == "optimal" and p.value is not None:
        return np.asarray(p.value)
    start = None if p.value is None else np.clip(np.asarray(p.value), 1e-12, 1)
    return _slsqp(weights, rules, start)


def _slsqp(weights: np.ndarray, rules: list[Constraint],
           start: np.ndarray | None = None) -> np.ndarray:
    """The fallback: SLSQP on the same program, from ``start`` (C, K), by default the uniform
    point (feasible)."""
    from scipy.optimize import minimize

    c, k = weights.shape
    total = weights.sum()
    w = weights.ravel() / total  # scaled, so that the tolerance is relative

    def objective(x):
        return -float(w @ np.log(x)), -w / x

    a_eq = np.kron(np.eye(c), np.ones(k))
    a_in = np.zeros((len(rules), c * k))
    for i, r in enumerate(rules):
        a_in[i, r.big * k + r.k] += 1
        a_in[i, r.small * k + r.k] -= 1
    cons = [{"type": "eq", "fun": lambda x: a_eq @ x - 1, "jac": lambda x: a_eq}]
    if rules:
        cons.append({"type": "ineq", "fun": lambda x: a_in @ x, "jac": lambda x: a_in})
    x0 = (np.full(c * k, 1 / k) if start is None
          else (start / start.sum(axis=1, keepdims=True)).ravel())
    result = minimize(objective, x0, jac=True, method="SLSQP",
                      bounds=[(1e-12, 1)] * (c * k), constraints=cons,
                      options={"ftol": 1e-14, "maxiter": 1000})
    return result.x.reshape(c, k)


def isotonic(y: np.ndarray, w: np.ndarray, increasing: bool = True) -> np.ndarray:
    """The weighted least-squares isotonic fit of ``y`` (n,) with weights ``w`` (n,) (scipy's
    pool-adjacent-violators): for proportions y with weights the trials, the order-restricted
    MLE of ordered binomial probabilities."""
    from scipy.optimize import isotonic_regression

    return np.asarray(isotonic_regression(y, weights=w, increasing=increasing).x)


def credible(counts: np.ndarray, prior: float, level: float = CREDIBLE) -> np.ndarray:
    """Equal-tailed credible intervals (..., K, 2) of each probability under the posterior
    Dirichlet(counts + prior) of ``counts`` (..., K), before any constraint."""
    from scipy.stats import beta

    a = counts + prior
    b = a.sum(axis=-1, keepdims=True) - a
    tail = (1 - level) / 2
    return np.stack([beta.ppf(tail, a, b), beta.ppf(1 - tail, a, b)], axis=-1)


@dataclass
class Fit:
    """A fitted profile's numbers. L levels present; arrays (L, 3, 3) over (level,
    difficulty, response): ``counts``; ``raw`` the proportions (NaN where a cell has no
    data); ``smoothed`` the unconstrained posterior means; ``fitted`` the constrained
    estimate; ``interval`` (L, 3, 3, 2) the credible intervals; ``broken``: the rules the raw
    proportions break, as ``(Constraint, by how much)``; ``dynamics``: the fitted session
    rows, or None for one-step logs; ``solver``: which solved the program; ``sensors``: the
    reading rows the fit used, given or estimated (``pwdsim.data.readings.SensorFit``)."""

    levels: tuple[str, ...]
    prior: float
    counts: np.ndarray
    raw: np.ndarray
    smoothed: np.ndarray
    fitted: np.ndarray
    interval: np.ndarray
    broken: list[tuple[Constraint, float]]
    solver: str
    dynamics: dict | None = None
    notes: list[str] = field(default_factory=list)
    sensors: list = field(default_factory=list)

    @property
    def answered(self) -> np.ndarray:
        """(L, 3): follow-ups answered (or not) per cell."""
        return self.counts.sum(axis=-1)

    def thin(self) -> list[tuple[str, str]]:
        """``(level, difficulty)`` of the cells with fewer than ``THIN`` observations."""
        return [(lvl, d) for e, lvl in enumerate(self.levels) for j, d in enumerate(DIFFICULTIES)
                if self.answered[e, j] < THIN]

    def moved(self) -> list[tuple[str, str, str, float, float]]:
        """``(level, difficulty, response, from, to)`` for each probability the constraint
        moved (from the unconstrained posterior mean)."""
        out = []
        for e, lvl in enumerate(self.levels):
            for j, d in enumerate(DIFFICULTIES):
                for k, o in enumerate(OUTCOMES):
                    a, b = self.smoothed[e, j, k], self.fitted[e, j, k]
                    if abs(a - b) > MOVE_TOLERANCE:
                        out.append((lvl, d, o, float(a), float(b)))
        return out

    def cell(self, c: int) -> tuple[str, str]:
        return self.levels[c // 3], DIFFICULTIES[c % 3]


def fit_counts(counts: Counts, prior: float = DEFAULT_PRIOR, solver: str = "auto") -> Fit:
    """The fit of ``counts`` (annotated rows) with a Dirichlet ``prior`` per response; for a
    session log, the dynamics rows too."""
    levels = counts.levels
    index = [ENGAGEMENT_LEVELS.index(lvl) for lvl in levels]
    fit = fit_table(counts.responses[index], levels, prior, solver)
    if counts.is_sessions:
        t = counts.transitions[np.ix_(index, range(len(ROWS)), range(3), index)]
        fit.dynamics = fit_dynamics(t, counts.start[index], levels, prior, counts.turns)
    return fit


def check_prior(prior: float) -> None:
    """``SettingsError`` unless ``prior`` is a finite non-negative number."""
    from pwdsim.errors import SettingsError

    if not (prior >= 0 and math.isfinite(prior)):
        raise SettingsError(f"--prior must be a non-negative number, not {prior}")


def fit_table(n: np.ndarray, levels: tuple[str, ...], prior: float = DEFAULT_PRIOR,
              solver: str = "auto") -> Fit:
    """The fit of the response counts ``n`` (L, 3, 3) of ``levels`` (most engaged first)."""
    from pwdsim.errors import SettingsError

    check_prior(prior)
    rules = constraints(len(levels))
    weights = (n + prior).reshape(-1, 3)
    if prior == 0 and (weights.sum(axis=1) == 0).any():
        raise SettingsError("a cell has no observations and --prior is 0: its numbers are not "
                            "defined; give a positive prior (the default is 0.5)")
    chosen = solver if solver != "auto" else ("cvxpy" if _has_cvxpy() else "scipy")
    with np.errstate(invalid="ignore", divide="ignore"):
        raw = n / n.sum(axis=-1, keepdims=True)
        smoothed = weights / weights.sum(axis=1, keepdims=True)
        fitted = restricted_mle(np.maximum(weights, 1e-300), rules, solver=chosen)
    raw_flat = raw.reshape(-1, 3)
    broken = [(c, by) for c, by in violated(np.nan_to_num(raw_flat, nan=-np.inf), rules)
              if not np.isnan(raw_flat[[c.big, c.small]]).any() and by > 0]
    return Fit(levels, float(prior), n, raw, smoothed.reshape(n.shape), fitted.reshape(n.shape),
               credible(n, prior), broken, chosen if violated(smoothed, rules) else "none needed")


def fit_dynamics(t: np.ndarray, start: np.ndarray, levels: tuple[str, ...], prior: float,
                 turns: int) -> dict:
    """The session rows from the transition counts ``t`` (L, 4, 3, L) of (level, outcome
    row, difficulty asked, next level) and the start counts ``start`` (L,), as posterior means
    under a Dirichlet ``prior`` per next level: ``{"turns", "start", "engagement": {level:
    {row: dist or {difficulty: dist}}}, "transitions"}`` (the format of
    ``pwdsim.profiles.model.Dynamics``). ``no_follow_up`` pools the difficulties (no question
    was asked); each response row is by difficulty asked."""
    rows: dict = {}
    for e, lvl in enumerate(levels):
        rows[lvl] = {}
        for o, name in enumerate(ROWS):
            if name == "no_follow_up":
                rows[lvl][name] = _distribution(t[e, o].sum(axis=0), levels, prior)
            else:
                rows[lvl][name] = {d: _distribution(t[e, o, j], levels, prior)
                                   for j, d in enumerate(DIFFICULTIES)}
    return {"turns": turns, "start": _distribution(start, levels, prior),
            "engagement": rows, "transitions": t}


def _distribution(n: np.ndarray, levels: tuple[str, ...], prior: float) -> dict[str, float]:
    """The posterior mean of ``n`` (L,) next-level counts, rounded to ``PLACES`` and summing
    to exactly 1 (uniform when there is nothing, not even a prior)."""
    w = n + prior
    p = w / w.sum() if w.sum() > 0 else np.full(len(levels), 1 / len(levels))
    return dict(zip(levels, _rounded_simplex(p), strict=True))


def _rounded_simplex(p: np.ndarray) -> list[float]:
    """``p`` (K,) rounded to ``PLACES``, the largest entry taking the rounding error, so that
    the decimals sum to exactly 1."""
    unit = Decimal(1).scaleb(-PLACES)
    out = [Decimal(repr(float(x))).quantize(unit, ROUND_HALF_EVEN) for x in p]
    big = int(np.argmax(p))
    out[big] += 1 - sum(out)
    return [float(x) for x in out]


def rounded_rates(fitted: np.ndarray) -> np.ndarray:
    """The fitted (L, 3, 3) probabilities rounded to ``PLACES``, still keeping the rules
    exactly: relevant made non-increasing in difficulty (a running minimum), none
    non-decreasing in difficulty and then down the levels (running maxima, which keep the
    first order), irrelevant the rest (never below 0: relevant gives way)."""
    unit = 10 ** -PLACES
    r = np.round(fitted[..., RELEVANT] / unit) * unit
    n = np.round(fitted[..., NONE] / unit) * unit
    n = np.maximum.accumulate(np.maximum.accumulate(n, axis=1), axis=0)
    r = np.minimum(r, 1 - n)
    r = np.minimum.accumulate(np.round(r / unit) * unit, axis=1)
    i = np.round((1 - r - n) / unit) * unit
    return np.stack([r, np.maximum(i, 0.0), n], axis=-1)
