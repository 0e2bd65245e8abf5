"""The mutants of ``tools/mutate.py``: small, realistic mistakes in the core modules.

Each is one edit of one file: ``original`` (text that must occur exactly once in it) becomes
``replacement``. ``tests`` are the test files (or test ids) that should catch it, a fast subset
of the suite; ``equivalent`` says why a mutant cannot change behaviour, when it cannot.
A mutant of a compiled source (the kernel, the model) costs a numba compilation: they are
few, and their tests few. When a module changes, update its mutants' ``original`` text
(``python tools/mutate.py --list`` marks the ones that no longer apply).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    id: str
    file: str
    original: str
    replacement: str
    description: str
    tests: tuple[str, ...]
    equivalent: str | None = None
    timeout: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.tests, str):  # ("a" "b") is one string, not a tuple of one
            raise TypeError(f"mutant {self.id}: tests must be a tuple of test ids, not a string")


CHECK = "pwdsim/profiles/check.py"
STATS = "pwdsim/sim/stats.py"
METRICS = "pwdsim/sim/engine/metrics.py"
SOLVE = "pwdsim/sim/exact/solve.py"
MDP = "pwdsim/sim/model/mdp.py"
SEEDING = "pwdsim/sim/engine/seeding.py"
REPLICAS = "pwdsim/sim/engine/replicas.py"
JOBS = "pwdsim/sim/jobs.py"
ATOMIC = "pwdsim/results/atomic.py"
KERNEL = "pwdsim/sim/engine/kernel.py"
POLICY_FORMAT = "pwdsim/policy/format.py"
POLICY_EXACT = "pwdsim/policy/exact.py"
ROBOT_LOG = "pwdsim/robot/logfile.py"
ROBOT_RUNTIME = "pwdsim/robot/runtime.py"

_PROPERTIES = "tests/test_profile_properties.py::"
RULE_TESTS = tuple(_PROPERTIES + name for name in (
    "test_the_rules_verdict_is_the_rules_statement_at_every_cell",
    "test_strict_status_counts_warnings_as_errors",
    "test_swapping_relevant_rates_breaks_difficulty_order_and_a_waiver_reports_it",
    "test_more_responses_at_lower_engagement_breaks_engagement_order",
    "test_valid_profiles_pass_and_round_trip",
))
#: The sweep folder's hold and the settling of a dead sweep's record.
HOLD_TEST = ("tests/test_sweep.py::test_a_sweep_folder_in_use_is_refused_and_a_dead_sweeps_"
             "record_is_settled",)
STATS_TESTS = ("tests/test_stats.py",)
METRIC_TESTS = ("tests/test_stats.py", "tests/test_compare.py")
SOLVE_TESTS = ("tests/test_solve.py", "tests/test_compare.py")
MDP_TESTS = ("tests/test_mdp.py", "tests/test_solve.py")
REPLICA_TESTS = ("tests/test_replicas.py", "tests/test_engine.py", "tests/test_episodes.py")
SEED_TESTS = ("tests/test_replicas.py", "tests/test_seeding.py")
ATOMIC_TESTS = ("tests/test_results.py",)
#: The general kernel (``engine/kernel.py``) with a learner that learns: Q-learning forced onto
#: it (``run_replica(..., general=True)``; in a plain run Q-learning has its own kernel), held
#: to the scalar reference and to the hand-computed two-step return. One learner, so that each
#: kernel mutant is compiled once.
_ENGINE = "tests/test_engine.py::"
KERNEL_TESTS = (
    "tests/test_episodes.py::test_a_two_step_return_is_discounted[1.0-3.0-general-kernel]",
    "tests/test_episodes.py::test_a_two_step_return_is_discounted[0.5-2.0-general-kernel]",
    _ENGINE + "test_kernel_equals_scalar_reference_bit_for_bit[q-learning-general]",
    _ENGINE + "test_kernel_with_a_random_start_equals_the_scalar_reference_bit_for_bit"
    "[q-learning-general]",
)

MUTANTS: list[Mutant] = [
    # --- the profile checker: the paper's single-profile rules -------------------------------
    Mutant("check-no-response-half-dropped", CHECK,
           "            if r_hard.no_response < r_easy.no_response - ORDER_TOLERANCE:",
           "            if False:",
           "difficulty-order without its no-response half", RULE_TESTS),
    Mutant("check-engagement-easy-only", CHECK,
           "    for difficulty in DIFFICULTIES:\n        present =",
           "    for difficulty in DIFFICULTIES[:1]:\n        present =",
           "engagement-order checked on easy questions only", RULE_TESTS),
    Mutant("check-difficulty-first-pair-only", CHECK,
           "zip(DIFFICULTIES, DIFFICULTIES[1:], rates, rates[1:])",
           "zip(DIFFICULTIES[:2], DIFFICULTIES[1:2], rates, rates[1:])",
           "difficulty-order compares easy with moderate only", RULE_TESTS),
    Mutant("check-engagement-first-pair-only", CHECK,
           "present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in profile.levels]",
           "present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in profile.levels][:2]",
           "engagement-order compares the two most engaged levels only", RULE_TESTS),
    Mutant("check-engagement-relevant-only", CHECK,
           "if b.relevant + b.irrelevant > a.relevant + a.irrelevant + ORDER_TOLERANCE:",
           "if b.relevant > a.relevant + ORDER_TOLERANCE:",
           "engagement-order compares relevant rates, not response rates", RULE_TESTS),
    Mutant("check-relevant-tolerance-sign", CHECK,
           "if r_hard.relevant > r_easy.relevant + ORDER_TOLERANCE:",
           "if r_hard.relevant > r_easy.relevant - ORDER_TOLERANCE:",
           "difficulty-order flags equal relevant rates (tolerance of the wrong sign)",
           RULE_TESTS),
    Mutant("check-flag-easier-cell", CHECK,
           'flag(("responses", level, harder, "relevant")',
           'flag(("responses", level, easier, "relevant")',
           "a difficulty-order error points at the easier cell", RULE_TESTS),
    Mutant("check-waiver-silent", CHECK,
           "            waived.add(rule)\n            return",
           "            return",
           "a waived single-profile rule is dropped without its 'waived' line", RULE_TESTS),
    Mutant("check-load-profile-lets-rule-errors-through", CHECK,
           "    if report.errors:\n        raise ProfileError(report.errors)",
           "    if report.profile is None:\n        raise ProfileError(report.errors)",
           "load_profile accepts a profile that breaks a rule", RULE_TESTS),
    Mutant("check-strict-ignored", CHECK,
           "if self.errors or (strict and self.warnings):",
           "if self.errors:",
           "strict status no longer counts warnings", RULE_TESTS),

    # --- statistics ---------------------------------------------------------------------------
    Mutant("stats-variance-over-n", STATS,
           "sd = np.sqrt(self.m2 / (self.count - 1))",
           "sd = np.sqrt(self.m2 / self.count)",
           "the interval's variance divided by n instead of n - 1", STATS_TESTS),
    Mutant("stats-one-sided-quantile", STATS,
           "half = t_quantile(1 - (1 - CONFIDENCE) / 2, self.count - 1)",
           "half = t_quantile(CONFIDENCE, self.count - 1)",
           "a one-sided t quantile (0.95) for a two-sided interval", STATS_TESTS),
    Mutant("stats-degrees-of-freedom", STATS,
           "t_quantile(1 - (1 - CONFIDENCE) / 2, self.count - 1)",
           "t_quantile(1 - (1 - CONFIDENCE) / 2, self.count)",
           "n degrees of freedom instead of n - 1", STATS_TESTS),
    Mutant("stats-merge-weight", STATS,
           "mean = self.mean + delta * (other.count / n)",
           "mean = self.mean + delta * (self.count / n)",
           "merged mean weighted by the wrong chunk's count", STATS_TESTS),
    Mutant("stats-merge-m2-term", STATS,
           "m2 = self.m2 + other.m2 + delta**2 * (self.count * other.count / n)",
           "m2 = self.m2 + other.m2",
           "merged m2 without the between-chunk term", STATS_TESTS),
    Mutant("stats-merge-empty-other", STATS,
           "        if other.count == 0:\n            return self",
           "        if other.count == 0:\n            return other",
           "merging an empty chunk loses the moments so far", STATS_TESTS),
    Mutant("stats-odd-series-off-by-one", STATS,
           "series = first * _sum_of_products(ratios) if n_terms else 0.0",
           "series = first * _sum_of_products(ratios) if n_terms > 1 else 0.0",
           "t_cdf drops the series for df = 3", STATS_TESTS),
    Mutant("stats-lower-quantile-sign", STATS,
           "return -t_quantile(1 - p, df)",
           "return t_quantile(1 - p, df)",
           "a lower quantile returned with the sign of the upper one", STATS_TESTS),
    Mutant("stats-bracket-once", STATS,
           "while t_cdf(hi, df) < p:",
           "if t_cdf(hi, df) < p:",
           "the bisection bracket widened once only", STATS_TESTS),

    # --- metrics ------------------------------------------------------------------------------
    Mutant("metrics-convergence-off-by-one", METRICS,
           "return np.where(any_change, last + 2, 1).astype(np.int64)",
           "return np.where(any_change, last + 1, 1).astype(np.int64)",
           "convergence epoch one too early", METRIC_TESTS),
    Mutant("metrics-convergence-first-change", METRICS,
           "last = epochs - 2 - np.argmax(changed[:, ::-1], axis=1)",
           "last = np.argmax(changed, axis=1)",
           "convergence counted from the first change, not the last", METRIC_TESTS),
    Mutant("metrics-return-regret-sign", METRICS,
           "return v_star - average_return",
           "return average_return - v_star",
           "return regret of the wrong sign", METRIC_TESTS),
    Mutant("metrics-policy-regret-mean", METRICS,
           "return q_star.max() - q_star[actions]",
           "return q_star.mean() - q_star[actions]",
           "policy regret against the mean action value, not the best", METRIC_TESTS),
    Mutant("metrics-cumulative-unscaled", METRICS,
           "return episodes_per_epoch * np.cumsum(choice_regret, axis=-1)",
           "return np.cumsum(choice_regret, axis=-1)",
           "cumulative regret per epoch, not per episode", METRIC_TESTS),
    Mutant("metrics-never-settled-dropped", METRICS,
           "    first[~correct[:, -1]] = np.inf\n",
           "",
           "a replica wrong at the end still gets an epoch", METRIC_TESTS),
    Mutant("metrics-optimal-epoch-off-by-one", METRICS,
           "first = np.where(any_wrong, last_wrong + 2, 1)",
           "first = np.where(any_wrong, last_wrong + 1, 1)",
           "optimal-from epoch one too early", METRIC_TESTS),
    Mutant("metrics-wilson-variance", METRICS,
           "half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denominator",
           "half = z * np.sqrt(p * (1 - p) / (n - 1) + z**2 / (4 * n**2)) / denominator",
           "Wilson half-width with the variance over n - 1", METRIC_TESTS),
    Mutant("metrics-wilson-centre", METRICS,
           "centre = (p + z**2 / (2 * n)) / denominator",
           "centre = (p + z**2 / n) / denominator",
           "Wilson centre shifted by z^2/n instead of z^2/2n", METRIC_TESTS),
    Mutant("metrics-median-of-settled", METRICS,
           "return float(np.median(np.asarray(optimal_epoch, dtype=np.float64)))",
           "return float(np.median(np.asarray(optimal_epoch, dtype=np.float64)[np.isfinite("
           "optimal_epoch)]))",
           "the median epoch of the replicas that settled only", METRIC_TESTS),

    # --- the exact solver ---------------------------------------------------------------------
    Mutant("solve-terminal-values-kept", SOLVE,
           "        q[~live] = 0.0\n",
           "",
           "terminal states keep whatever value their rows give", SOLVE_TESTS),
    Mutant("solve-no-discount", SOLVE,
           "q = (p * (r + gamma * v[None, None, :])).sum(axis=2)",
           "q = (p * (r + v[None, None, :])).sum(axis=2)",
           "value iteration ignores gamma", SOLVE_TESTS),
    Mutant("solve-exact-ties-only", SOLVE,
           "np.flatnonzero(q >= best - OPTIMAL_TOLERANCE)",
           "np.flatnonzero(q >= best)",
           "only exact ties are optimal (no tolerance)", SOLVE_TESTS),
    Mutant("solve-gap-to-worst", SOLVE,
           "gap = float(best - rest.max()) if rest.size else math.inf",
           "gap = float(best - rest.min()) if rest.size else math.inf",
           "gap to the worst action, not the second best", SOLVE_TESTS),
    Mutant("solve-regret-sign", SOLVE,
           "return self.v_star - float(self.q[action])",
           "return float(self.q[action]) - self.v_star",
           "regret_of of the wrong sign", SOLVE_TESTS),
    Mutant("solve-one-sweep", SOLVE,
           "        if np.max(np.abs(new_v - v)) <= VI_TOLERANCE:\n            return q",
           "        return q",
           "value iteration stops after one sweep (exact on one step only)", SOLVE_TESTS),

    # --- model compilation (numba: mdp.py is a compiled source) -------------------------------
    Mutant("mdp-swapped-rewards", MDP,
           "r[QUESTION, a, IRRELEVANT] = rw.irrelevant.of(value)\n"
           "        r[QUESTION, a, NO_RESPONSE] = rw.none.of(value)",
           "r[QUESTION, a, IRRELEVANT] = rw.none.of(value)\n"
           "        r[QUESTION, a, NO_RESPONSE] = rw.irrelevant.of(value)",
           "irrelevant and no-response rewards swapped", MDP_TESTS),
    Mutant("mdp-swapped-outcomes", MDP,
           "relevant, irrelevant, none = table[difficulty]",
           "relevant, none, irrelevant = table[difficulty]",
           "irrelevant and no-response rates swapped", MDP_TESTS),
    Mutant("mdp-difficulty-major", MDP,
           "tuple((float(r), d) for r in settings.rates for d in settings.difficulties)",
           "tuple((float(r), d) for d in settings.difficulties for r in settings.rates)",
           "actions numbered difficulty-major", MDP_TESTS),
    Mutant("mdp-cumulative-after-last", MDP,
           "cum[np.arange(probabilities.shape[-1]) >= last[..., None]] = 1.0",
           "cum[np.arange(probabilities.shape[-1]) > last[..., None]] = 1.0",
           "the cumulative row is forced to 1 after its last positive entry, not from it",
           MDP_TESTS),
    Mutant("mdp-horizon-off-by-one", MDP,
           "depth[s] = 1 + max(",
           "depth[s] = max(",
           "the episode horizon one step short", MDP_TESTS),
    Mutant("mdp-row-sums-unchecked", MDP,
           "if (p < 0).any() or (np.abs(p.sum(axis=2) - 1) > ROW_SUM_TOLERANCE).any():",
           "if (p < 0).any():",
           "check_model accepts rows that do not sum to 1", MDP_TESTS),
    Mutant("mdp-rewards-unchecked", MDP,
           "    if not np.isfinite(r).all():\n",
           "    if False:\n",
           "check_model accepts infinite rewards", MDP_TESTS),

    # --- seeding --------------------------------------------------------------------------------
    Mutant("seeding-bool-accepted", SEEDING,
           "isinstance(seed, bool) or ",
           "",
           "True accepted as seed 1", SEED_TESTS),
    Mutant("seeding-adjacent-seeds-overlap", SEEDING,
           "np.random.SeedSequence(entropy=check_seed(seed), spawn_key=(int(k),))",
           "np.random.SeedSequence(entropy=check_seed(seed) + int(k))",
           "replica k seeded with seed + k (replicas of neighbouring seeds coincide)",
           SEED_TESTS),
    Mutant("seeding-generator-off-by-one", SEEDING,
           "np.random.PCG64(replica_sequence(seed, k))",
           "np.random.PCG64(replica_sequence(seed, k + 1))",
           "replica k runs on replica k + 1's stream", SEED_TESTS),

    # --- replicas -----------------------------------------------------------------------------
    Mutant("replicas-start-state-zero", JOBS,
           "fixed_start=int(certain[0]) if certain.size else -1,",
           "fixed_start=int(certain[0]) if certain.size else 0,",
           "a random start distribution replaced by state 0", REPLICA_TESTS),
    Mutant("replicas-chunk-offset", REPLICAS,
           "run_replica(job, replica_generator(job.seed, start + i))",
           "run_replica(job, replica_generator(job.seed, i))",
           "every chunk's replicas numbered from 0", REPLICA_TESTS),
    Mutant("replicas-final-action-first-epoch", REPLICAS,
           "greedy[:, -1].copy()",
           "greedy[:, 0].copy()",
           "the final action read from the first epoch", REPLICA_TESTS),
    Mutant("replicas-final-v-mean", REPLICAS,
           "final_v[i] = job.final_value(run.q)",
           "final_v[i] = run.q[job.tables.observe[0, job.scalars.report_state]].mean()",
           "final V the mean of Q, not its maximum", REPLICA_TESTS),
    Mutant("replicas-prior-ignored", JOBS,
           '    if hasattr(learner, "memory"):\n        q, stats = learner.memory',
           "    if False:\n        q, stats = learner.memory",
           "a Bayesian learner starts from zeros, not its prior",
           ("tests/test_learners.py",)),
    Mutant("replicas-terminal-gap-unmasked", JOBS,
           "gap=np.where(model.terminal[:, None], 0.0, best - q_star)[None, None],",
           "gap=(best - q_star)[None, None],",
           "the gap at terminal states not forced to 0", REPLICA_TESTS,
           equivalent="value_iteration sets Q* to 0 at every terminal state, so best - Q* is "
           "already 0 there"),

    # --- atomic writes ------------------------------------------------------------------------
    Mutant("atomic-overwrite-inverted", ATOMIC,
           "if path.exists() and not overwrite:",
           "if path.exists() and overwrite:",
           "write_atomic refuses exactly when asked to overwrite", ATOMIC_TESTS),
    Mutant("atomic-record-renamed-first", ATOMIC,
           "order = sorted(files, key=lambda name: name == last)",
           "order = sorted(files, key=lambda name: name != last)",
           "the run record renamed into place first, not last", ATOMIC_TESTS),
    Mutant("atomic-old-record-moved-last", ATOMIC,
           "        if record is not None and record.exists():",
           "        if False:",
           "the old run record is moved aside last, not before the first rename",
           ATOMIC_TESTS),
    Mutant("atomic-no-rollback", ATOMIC,
           "        for target, old in reversed(kept):",
           "        for target, old in []:",
           "a failed swap does not put the old files back", ATOMIC_TESTS),
    Mutant("atomic-temporary-left-behind", ATOMIC,
           "    except BaseException as exc:\n        Path(temporary).unlink(missing_ok=True)",
           "    except BaseException as exc:\n        pass",
           "a failed write_atomic leaves its temporary file", ATOMIC_TESTS),
    Mutant("atomic-staged-left-behind", ATOMIC,
           "        for temporary, _ in staged:\n            temporary.unlink(missing_ok=True)",
           "        for temporary, _ in staged:\n            pass",
           "a failed folder update leaves its staged files", ATOMIC_TESTS),
    Mutant("atomic-private-mode", ATOMIC,
           "        os.chmod(temporary, 0o666 & ~_umask())  # as an ordinary new file, not "
           "mkstemp's 0600\n        with os.fdopen(handle, mode, **({} if mode == \"wb\" else "
           "{\"encoding\": \"utf-8\"})) as out:\n            out.write(data)\n            "
           "out.flush()\n            os.fsync(out.fileno())\n    except",
           "        with os.fdopen(handle, mode, **({} if mode == \"wb\" else "
           "{\"encoding\": \"utf-8\"})) as out:\n            out.write(data)\n            "
           "out.flush()\n            os.fsync(out.fileno())\n    except",
           "staged result files keep mkstemp's private mode 0600", ATOMIC_TESTS),

    # --- the kernel (each costs a numba compilation) ------------------------------------------
    Mutant("kernel-start-state-zero", KERNEL,
           "s = sample_row(start_cum, rng.random())",
           "s = 0",
           "a random start state replaced by state 0", KERNEL_TESTS, timeout=600),
    Mutant("kernel-return-undiscounted", KERNEL,
           "ret += discount * r",
           "ret += r",
           "the reported return is not discounted", KERNEL_TESTS, timeout=600),
    Mutant("kernel-greedy-of-last-state", KERNEL,
           "out_greedy[e] = np.argmax(q[observe[0, report_state]])",
           "out_greedy[e] = np.argmax(q[observe[0, s]])",
           "the greedy action read in the episode's last state", KERNEL_TESTS, timeout=600),
]

SESSION = "pwdsim/sim/model/session.py"
ORACLE = "pwdsim/sim/exact/oracle.py"
BELIEF = "pwdsim/sim/exact/belief.py"
MEMORYLESS = "pwdsim/sim/exact/memoryless.py"
POMDP = "pwdsim/sim/model/pomdp.py"
DYNAMICS = "pwdsim/profiles/sessions.py"
SESSION_TESTS = ("tests/test_sessions.py",)
HIDDEN_TESTS = ("tests/test_hidden.py",)

MUTANTS += [
    # --- sessions: the compiled model, its exact references, the dynamics rules --------------
    Mutant("session-next-level-ignores-difficulty", SESSION,
           "next_level[e, a, outcome] = getattr(rows, key).after(difficulty).vector(levels)",
           "next_level[e, a, outcome] = getattr(rows, key).after(\"easy\").vector(levels)",
           "the next engagement read as if every question were easy", SESSION_TESTS),
    Mutant("session-progression-off-by-one", SESSION,
           "return [(1 - k / n) * own + (k / n) * theirs for k in range(n)] + [theirs]",
           "return [(1 - k / n) * own + (k / n) * theirs for k in range(1, n + 1)] + [theirs]",
           "the decline starts one session late", SESSION_TESTS),
    Mutant("oracle-one-turn-short", ORACLE,
           "    for t in range(turns - 1, -1, -1):\n        q[t] = expected_reward",
           "    for t in range(turns - 2, -1, -1):\n        q[t] = expected_reward",
           "backward induction skips the last turn", SESSION_TESTS),
    Mutant("oracle-myopic-highest-tie", ORACLE,
           "return np.argmax(values >= best - TIE_TOLERANCE, axis=-1)",
           "return values.shape[-1] - 1 - np.argmax((values >= best - TIE_TOLERANCE)[..., ::-1], axis=-1)",
           "ties go to the highest action index", SESSION_TESTS + HIDDEN_TESTS),
    Mutant("dynamics-unreached-level-allowed", DYNAMICS,
           "                    if p > 0 and target not in have:",
           "                    if False:",
           "a row may lead to a level without responses", SESSION_TESTS),
    # --- hidden engagement: the belief, the certified bounds, the memoryless enumeration -----
    Mutant("belief-update-unnormalised", POMDP,
           "    return (joint / p if p > 0 else belief), p",
           "    return joint, p",
           "the belief is not renormalised after an outcome", HIDDEN_TESTS),
    Mutant("belief-upper-skips-interpolation-weights", BELIEF,
           "        weights[:, 0] = 1.0 - (d[:, 0] if self.n > 1 else 0.0)",
           "        weights[:, 0] = 1.0",
           "the Freudenthal weights no longer sum to 1", HIDDEN_TESTS),
    Mutant("belief-lower-greedy-over-first-outcome", BELIEF,
           "        best = np.einsum(\"aoie,pe->paoi\", g, points).argmax(axis=3)  # (P, A, O)",
           "        best = np.zeros(np.einsum(\"aoie,pe->paoi\", g, points).shape[:3], dtype=np.int64)",
           "the lower bound's plans ignore what follows each outcome", HIDDEN_TESTS),
    Mutant("memoryless-skips-last-block", MEMORYLESS,
           "    for begin in range(0, n_a**rest, BLOCK):",
           "    for begin in range(0, n_a**rest - BLOCK, BLOCK):",
           "the enumeration misses its last block of policies", HIDDEN_TESTS),
    # --- the policy file and the robot runtime ------------------------------------------------
    Mutant("policy-explore-share-off", POLICY_FORMAT,
           "        even = eps / len(base)",
           "        even = eps / (len(base) + 1)",
           "exploration's share of each action is off by one action",
           ("tests/test_policy_format.py::test_exploration_gives_every_action_its_share",)),
    Mutant("policy-belief-update-swaps-outcomes", POLICY_FORMAT,
           "kernel[:, action, TURN_OUTCOMES.index(outcome), :]",
           "kernel[:, action, (TURN_OUTCOMES.index(outcome) + 1) % 4, :]",
           "the robot's filter reads the wrong outcome",
           ("tests/test_robot.py::test_the_runtime_plays_the_simulators_policy"
            "[belief-moderate-sessions]",)),
    Mutant("policy-exact-best-not-mean", POLICY_EXACT,
           "        v = (pi * (er + session.gamma * p @ v)).sum(axis=1)",
           "        v = (pi * (er + session.gamma * p @ v)).max(axis=1)",
           "a stochastic policy valued by its best action's term",
           ("tests/test_policy_exact.py::test_every_kind_with_exploration_is_the_sum_over_every"
            "_history",)),
    Mutant("robot-log-unflushed", ROBOT_LOG,
           "        self.handle.write(line)\n        self.handle.flush()",
           "        self.handle.write(line.rstrip(b\"\\n\"))\n        self.handle.flush()",
           "a turn's line is written without its end",
           ("tests/test_robot_bridge.py::test_a_killed_bridge_leaves_every_recorded_turn",)),
    Mutant("robot-record-forgets-the-outcome", ROBOT_RUNTIME,
           "        self.tracker.advance(step.action, outcome)",
           "        self.tracker.advance(step.action, \"NF\")",
           "the runtime tells its policy every turn ended without a follow-up",
           ("tests/test_robot.py::test_the_runtime_plays_the_simulators_policy"
            "[last-outcome-moderate-sessions]",)),
]

# ---- the engine's other parts, the learners, the data readers, serve, sweeps ----------------
# (Each compiled mutant, of q_kernel, pcg64 or a learner, costs a compilation of what its
# tests call: their tests are few.)

Q_KERNEL = "pwdsim/sim/engine/q_kernel.py"
PCG64 = "pwdsim/sim/engine/pcg64.py"
THREADS = "pwdsim/sim/engine/threads.py"
SARSA = "pwdsim/sim/learners/sarsa.py"
EXPECTED_SARSA = "pwdsim/sim/learners/expected_sarsa.py"
EPSILON_DECAY = "pwdsim/sim/learners/epsilon_decay.py"
UCB1 = "pwdsim/sim/learners/ucb1.py"
TABULAR = "pwdsim/sim/learners/tabular.py"
FIT = "pwdsim/data/fit.py"
HIDDEN_FIT = "pwdsim/data/hidden.py"
LOGS = "pwdsim/data/logs.py"
TABLE = "pwdsim/data/spreadsheet.py"
SERVE = "pwdsim/serve/app.py"
SERVE_API = "pwdsim/serve/api.py"
PERTURB = "pwdsim/sweep/perturb.py"
SPEC = "pwdsim/sweep/spec.py"
STORE = "pwdsim/sweep/store.py"

_QK = "tests/test_q_kernel.py::"
#: Q-learning's kernel against the general one: one-step models with ties, two steps with
#: random starts, sessions, and the batched replicas.
Q_KERNEL_TESTS = (
    _QK + "test_longer_episodes_and_random_starts_equal_the_general_kernel",
    _QK + "test_sessions_equal_the_general_kernel",
    _QK + "test_any_one_step_model_equals_the_general_kernel",
    _QK + "test_batched_replicas_equal_each_replica_on_its_own_generator",
    "tests/test_episodes.py::test_a_two_step_return_is_discounted[0.5-2.0-q-kernel]",
)
PCG64_TESTS = (_QK + "test_the_inlined_pcg64_draws_numpys_doubles_and_leaves_the_same_state",
               _QK + "test_compiled_seeding_is_numpys_seed_sequence_and_pcg64")
_REPLICAS = "tests/test_replicas.py::"
THREAD_TESTS = (_REPLICAS + "test_threads_agree_exactly_with_one_thread",
                _REPLICAS + "test_a_thread_pool_stops_before_the_next_batch_once_closed")
_LEARNERS = "tests/test_learners.py::"
SARSA_TESTS = (_LEARNERS + "test_sarsa_update_waits_for_the_next_action_then_completes",
               _LEARNERS + "test_on_two_steps_each_learner_is_its_textbook_self[sarsa]")
EXPECTED_SARSA_TESTS = (
    _LEARNERS + "test_expected_sarsa_update_uses_the_policy_expectation",
    _LEARNERS + "test_on_two_steps_each_learner_is_its_textbook_self[expected-sarsa]")
SAMPLE_AVERAGE_TESTS = (_LEARNERS + "test_sample_average_update",
                        _LEARNERS + "test_epsilon_decay_explores_with_probability_min_1_c_over_t",
                        _LEARNERS + "test_ucb1_tries_each_action_then_maximises_the_bound")
TABULAR_TESTS = (KERNEL_TESTS[2],
                 _LEARNERS + "test_on_two_steps_each_learner_is_its_textbook_self"
                 "[q-learning-general]")
FIT_TESTS = ("tests/test_fit.py",)
LOG_TESTS = ("tests/test_logs.py",)
TABLE_TESTS = ("tests/test_import.py",)
_SERVE = "tests/test_serve_api.py::"
SERVE_GUARD_TESTS = (_SERVE + "test_no_token_or_a_wrong_one_is_refused",
                     _SERVE + "test_another_host_is_refused_even_with_the_token",
                     _SERVE + "test_the_loopback_host_is_accepted",
                     _SERVE + "test_host_name_of_a_header")
SERVE_SIZE_TESTS = (_SERVE + "test_an_oversized_body_is_refused_before_it_is_read",
                    _SERVE + "test_a_body_just_under_the_limit_is_read")
SERVE_PATH_TESTS = (_SERVE + "test_paths_outside_the_folder_are_refused",
                    _SERVE + "test_a_link_out_of_the_folder_is_refused",
                    _SERVE + "test_a_subfolder_file_inside_is_allowed",
                    _SERVE + "test_an_absolute_path_is_refused_even_inside_the_folder")
_SWEEP = "tests/test_sweep.py::"
PERTURB_TESTS = (_SWEEP + "test_perturbed_copies_are_valid_seeded_and_within_the_spread",)
SPEC_TESTS = (_SWEEP + "test_the_cells_are_the_grid_in_file_order_with_stable_keys",
              _SWEEP + "test_bad_sweep_files_get_line_numbered_errors",
              _SWEEP + "test_a_sweep_of_too_many_cells_needs_yes",
              _SWEEP + "test_a_range_is_spaced_as_its_scale_says")
STORE_TESTS = (_SWEEP + "test_an_interrupted_sweep_resumed_equals_an_uninterrupted_one",
               _SWEEP + "test_a_failing_cell_is_recorded_and_the_rest_goes_on",
               _SWEEP + "test_a_resumed_folder_must_hold_the_same_sweep")

MUTANTS += [
    # --- Q-learning's own kernel (compiled) ----------------------------------------------------
    Mutant("q-kernel-no-discount", Q_KERNEL,
           "                    discount *= gamma\n",
           "",
           "Q-learning's kernel reports an undiscounted return", Q_KERNEL_TESTS, timeout=900),
    Mutant("q-kernel-bootstraps-at-the-last-turn", Q_KERNEL,
           "if not (terminal[s2] or steps + 1 >= max_steps):",
           "if not terminal[s2]:",
           "Q-learning's kernel bootstraps past a session's last turn", Q_KERNEL_TESTS,
           timeout=900),
    Mutant("q-kernel-one-step-ties-to-first", Q_KERNEL,
           "                elif second[o] < best[o]:\n                    a = first[o]",
           "                elif second[o] <= best[o]:\n                    a = first[o]",
           "on one step, tied greedy actions go to the first without a draw", Q_KERNEL_TESTS,
           timeout=900),
    Mutant("q-kernel-runner-up-not-rescanned", Q_KERNEL,
           "                    elif new == best[o] or (old == second[o] and new < old):",
           "                    elif new == best[o]:",
           "on longer episodes, a runner-up that loses value is not looked for again",
           Q_KERNEL_TESTS, timeout=900),
    Mutant("q-kernel-v-start-unweighted", Q_KERNEL,
           "seen += start[s0] * best[observe[0, s0]]",
           "seen += best[observe[0, s0]]",
           "V(start) sums the start states' values without their probabilities",
           Q_KERNEL_TESTS, timeout=900),
    Mutant("q-kernel-batch-from-replica-0", Q_KERNEL,
           "replica_states(run_words, first, states)",
           "replica_states(run_words, 0, states)",
           "every batch of replicas seeded from replica 0", Q_KERNEL_TESTS, timeout=900),

    # --- the inlined generator (compiled) ------------------------------------------------------
    Mutant("pcg64-rotation-by-59", PCG64,
           "rot = hi >> np.uint64(58)",
           "rot = hi >> np.uint64(59)",
           "the XSL-RR rotation read from the wrong bits", PCG64_TESTS, timeout=600),
    Mutant("pcg64-52-bit-doubles", PCG64,
           "np.float64(out >> np.uint64(11))",
           "np.float64(out >> np.uint64(12))",
           "a double from the top 52 bits, not 53", PCG64_TESTS, timeout=600),
    Mutant("pcg64-seeding-carry-dropped", PCG64,
           "hi = inc_hi + init_hi + np.uint64(1 if lo < inc_lo else 0)",
           "hi = inc_hi + init_hi",
           "the 128-bit seeding addition loses its carry", PCG64_TESTS, timeout=600),
    Mutant("pcg64-replica-high-word-dropped", PCG64,
           "        if k >> np.uint64(32):\n",
           "        if False:\n",
           "a replica index of 2**32 or more seeded as its low 32 bits", PCG64_TESTS,
           timeout=600),

    # --- threads --------------------------------------------------------------------------------
    Mutant("threads-floor-split", THREADS,
           "per = -(-n // self.n_workers)",
           "per = n // self.n_workers",
           "a chunk split into parts of floor(n / threads) replicas", THREAD_TESTS),
    Mutant("threads-last-part-dropped", THREADS,
           "for a in range(start, stop, per)]",
           "for a in range(start, stop - per, per)]",
           "the chunk's last part is never run", THREAD_TESTS),
    Mutant("threads-parts-reversed", THREADS,
           "[part.result() for part in self._parts]",
           "[part.result() for part in reversed(self._parts)]",
           "a chunk's parts joined in reverse order", THREAD_TESTS),
    Mutant("threads-never-told-to-stop", THREADS,
           "        self._stop.set()\n",
           "",
           "close waits for the running parts to finish instead of stopping them",
           THREAD_TESTS),

    # --- the learners (compiled) ----------------------------------------------------------------
    Mutant("sarsa-bootstraps-on-the-waiting-action", SARSA,
           "params.gamma * q[s, a] - q[ps, pa]",
           "params.gamma * q[ps, pa] - q[ps, pa]",
           "SARSA bootstraps on the waiting action's value, not the next one's", SARSA_TESTS,
           timeout=600),
    Mutant("sarsa-waiting-never-cleared", SARSA,
           "        stats[s, 0, 0] = 0.0\n",
           "",
           "a completed SARSA transition stays waiting", SARSA_TESTS, timeout=600),
    Mutant("expected-sarsa-greedy-target", EXPECTED_SARSA,
           "return epsilon * total / n_actions + (1.0 - epsilon) * best",
           "return best",
           "Expected SARSA bootstraps on the greedy value (Q-learning's target)",
           EXPECTED_SARSA_TESTS, timeout=600),
    Mutant("epsilon-decay-explores-all-but-the-last", EPSILON_DECAY,
           "        return uniform_index(rng, n_actions)\n    return greedy_uniform_ties",
           "        return uniform_index(rng, n_actions - 1)\n    return greedy_uniform_ties",
           "epsilon-decay's exploration never picks the last action", SAMPLE_AVERAGE_TESTS,
           timeout=600),
    Mutant("epsilon-decay-constant-step", EPSILON_DECAY,
           "change = (target - q[s, a]) / stats[s, a, 0]",
           "change = (target - q[s, a]) / 2.0",
           "epsilon-decay's update a constant step, not the sample average",
           SAMPLE_AVERAGE_TESTS, timeout=600),
    Mutant("ucb1-untried-not-first", UCB1,
           "        if stats[s, a, 0] == 0.0:\n            return a\n",
           "",
           "UCB1 does not try each action once first", SAMPLE_AVERAGE_TESTS, timeout=600),
    Mutant("ucb1-bonus-unscaled", UCB1,
           "scale = params.width * math.sqrt(params.c * math.log(t))",
           "scale = math.sqrt(params.c * math.log(t))",
           "UCB1's bonus not scaled to the rewards' range", SAMPLE_AVERAGE_TESTS, timeout=600),
    Mutant("tabular-ties-to-first", TABULAR,
           "    k = uniform_index(rng, count)\n",
           "    k = 0\n",
           "greedy ties always go to the first tied action, without a draw", TABULAR_TESTS,
           timeout=600),
    Mutant("tabular-q-update-undiscounted", TABULAR,
           "        target += gamma * best\n    change = alpha * (target - q[s, a])",
           "        target += best\n    change = alpha * (target - q[s, a])",
           "the general kernel's Q-learning update ignores gamma", TABULAR_TESTS, timeout=600),

    # --- sessions -------------------------------------------------------------------------------
    Mutant("session-no-follow-up-rate", SESSION,
           "outcome[..., 0] = 1.0 - rates",
           "outcome[..., 0] = 1.0 - rates * 0.5",
           "a session's no-follow-up probability from half the rate", SESSION_TESTS),
    Mutant("session-engagement-observed-without-turn", SESSION,
           "observe = (np.arange(turns)[:, None] * n_e + s[None, :] // n_o)",
           "observe = (np.arange(turns)[:, None] * 0 + s[None, :] // n_o)",
           "a learner seeing engagement does not see the turn", SESSION_TESTS),
    Mutant("session-start-at-the-last-level", SESSION,
           "start_state=int(np.argmax(start)),",
           "start_state=int(len(start) - 1 - np.argmax(start[::-1])),",
           "the reported start state is the last most likely one, not the first",
           SESSION_TESTS),

    # --- the belief bounds ----------------------------------------------------------------------
    Mutant("belief-upper-undiscounted", BELIEF,
           "values = (immediate + pomdp.gamma * (p * future).sum(axis=2)).max(axis=1)",
           "values = (immediate + (p * future).sum(axis=2)).max(axis=1)",
           "the upper bound's backups ignore gamma", HIDDEN_TESTS),
    Mutant("belief-upper-one-turn-too-many", BELIEF,
           "future = (self.turn_values[pomdp.horizon - 1][vertices] * weights).sum(axis=1)",
           "future = (self.turn_values[pomdp.horizon][vertices] * weights).sum(axis=1)",
           "the upper bound at the start backs up the whole horizon's values again",
           HIDDEN_TESTS),
    Mutant("belief-lower-without-reward", BELIEF,
           "vectors = pomdp.reward.T[None] + g[a_idx[None], o_idx[None], best].sum(axis=2)",
           "vectors = g[a_idx[None], o_idx[None], best].sum(axis=2)",
           "the lower bound's plans are worth their future only", HIDDEN_TESTS),
    Mutant("belief-action-of-worst-alpha", BELIEF,
           "return int(self.alpha_actions[turn][int(np.argmax(values))])",
           "return int(self.alpha_actions[turn][int(np.argmin(values))])",
           "the belief robot follows the worst alpha-vector", HIDDEN_TESTS),

    # --- the fit --------------------------------------------------------------------------------
    Mutant("fit-none-order-reversed", FIT,
           "out.append(Constraint(harder, easier, NONE, \"difficulty-order\"))",
           "out.append(Constraint(easier, harder, NONE, \"difficulty-order\"))",
           "the fit makes no-response fall as questions get harder", FIT_TESTS),
    Mutant("fit-last-level-pair-unconstrained", FIT,
           "    for e in range(n_levels - 1):\n        for d in range(len(DIFFICULTIES)):",
           "    for e in range(n_levels - 2):\n        for d in range(len(DIFFICULTIES)):",
           "engagement-order not imposed between the last two levels", FIT_TESTS),
    Mutant("fit-one-sided-interval", FIT,
           "tail = (1 - level) / 2",
           "tail = 1 - level",
           "the 95% interval's tails of 5% each", FIT_TESTS),
    Mutant("fit-interval-beta-b", FIT,
           "b = a.sum(axis=-1, keepdims=True) - a",
           "b = a.sum(axis=-1, keepdims=True)",
           "the Beta marginal's second parameter counts the response itself", FIT_TESTS),
    Mutant("fit-no-follow-up-row-of-easy", FIT,
           "rows[lvl][name] = _distribution(t[e, o].sum(axis=0), levels, prior)",
           "rows[lvl][name] = _distribution(t[e, o, 0], levels, prior)",
           "the no-follow-up dynamics row from the turns after an easy question only",
           FIT_TESTS),
    Mutant("fit-rounding-keeps-levels-unordered", FIT,
           "n = np.maximum.accumulate(np.maximum.accumulate(n, axis=1), axis=0)",
           "n = np.maximum.accumulate(n, axis=1)",
           "rounding may break engagement-order", FIT_TESTS),
    Mutant("hidden-annotations-ignored", HIDDEN_FIT,
           "        emit = emit * mask\n",
           "",
           "EM ignores the annotated levels", FIT_TESTS),
    Mutant("hidden-start-without-prior", HIDDEN_FIT,
           "pi = (start + prior) / (start + prior).sum()",
           "pi = start / start.sum()",
           "EM's start distribution without its prior", FIT_TESTS),
    Mutant("hidden-no-follow-up-not-pooled", HIDDEN_FIT,
           "    t[:, 0] = t[:, 0].sum(axis=1, keepdims=True)  # no_follow_up: one row for all "
           "difficulties\n",
           "",
           "EM's no-follow-up row kept per difficulty", FIT_TESTS),

    # --- log and spreadsheet reading ------------------------------------------------------------
    Mutant("logs-turn-zero-accepted", LOGS,
           "        if turn < 1:\n",
           "        if turn < 0:\n",
           "a turn numbered 0 is read", LOG_TESTS),
    Mutant("logs-rate-tolerance-wide", LOGS,
           "known = [r for r in self.rates if abs(r - rate) <= RATE_TOLERANCE]",
           "known = [r for r in self.rates if abs(r - rate) <= 0.1]",
           "a rate near one of the action set's is taken for it", LOG_TESTS),
    Mutant("logs-follow-up-without-response", LOGS,
           "        if followed and response is None:\n",
           "        if False:\n",
           "a follow-up without a response is read", LOG_TESTS),
    Mutant("logs-response-without-follow-up", LOGS,
           "        if not followed and response is not None:\n",
           "        if False:\n",
           "a response after no follow-up is read", LOG_TESTS),
    Mutant("logs-turn-gap-accepted", LOGS,
           "if row.turn != self.last + 1:",
           "if row.turn <= self.last:",
           "a session may skip a turn", LOG_TESTS),
    Mutant("logs-comma-always", LOGS,
           "delimiter = \";\" if first.count(\";\") > first.count(\",\") else \",\"",
           "delimiter = \",\"",
           "a ';' export read as one column", LOG_TESTS),
    Mutant("logs-short-row-accepted", LOGS,
           "if len(fields) < len(header):",
           "if len(fields) < len(header) - 1:",
           "a row one field short is read", LOG_TESTS),
    Mutant("table-duplicate-cell-accepted", TABLE,
           "if ok and key in seen:",
           "if False:",
           "a table may give a cell twice", TABLE_TESTS),
    Mutant("table-long-row-accepted", TABLE,
           "        if len(row) > width:\n",
           "        if len(row) > width + 1:\n",
           "a row one cell longer than the header is read", TABLE_TESTS),
    Mutant("table-missing-difficulty-unreported", TABLE,
           "            if lacking:\n",
           "            if False:\n",
           "a level without all three difficulties is not told at its row", TABLE_TESTS),
    Mutant("table-percent-kept", TABLE,
           "ends = [round(e / 100, 12) for e in ends]",
           "ends = [round(e, 12) for e in ends]",
           "percentages not divided by 100", TABLE_TESTS),
    Mutant("table-range-reversed", TABLE,
           "f\"{ends[0]!r}..{ends[1]!r}\"",
           "f\"{ends[1]!r}..{ends[0]!r}\"",
           "a range's ends swapped", TABLE_TESTS),

    # --- serve's safety checks ------------------------------------------------------------------
    Mutant("serve-any-host", SERVE,
           "if host_name(headers.get(\"host\", \"\")) not in LOOPBACK_HOSTS:",
           "if False:",
           "any Host header accepted (DNS rebinding)", SERVE_GUARD_TESTS),
    Mutant("serve-token-prefix", SERVE,
           "if not hmac.compare_digest(given.encode(\"utf-8\", \"replace\"), self.token):",
           "if not self.token.startswith(given.encode(\"utf-8\", \"replace\")):",
           "a prefix of the token (the empty one too) accepted", SERVE_GUARD_TESTS),
    Mutant("serve-host-port-kept", SERVE,
           "return host.rsplit(\":\", 1)[0] if host.count(\":\") == 1 else host",
           "return host",
           "a Host with its port is not the loopback name", SERVE_GUARD_TESTS),
    Mutant("serve-stream-uncounted", SERVE,
           "            if size > MAX_BODY:\n",
           "            if False:\n",
           "a body without Content-Length is read whatever its size", SERVE_SIZE_TESTS),
    Mutant("serve-limit-off-by-one", SERVE,
           "int(length) > MAX_BODY",
           "int(length) >= MAX_BODY",
           "a body of exactly the limit refused", SERVE_SIZE_TESTS),
    Mutant("serve-link-out-followed", SERVE_API,
           "    if not target.is_relative_to(root):\n",
           "    if False:\n",
           "a link out of the served folder is followed", SERVE_PATH_TESTS),
    Mutant("serve-absolute-path-joined", SERVE_API,
           "if relative.is_absolute() or name.startswith(\"/\") or \"..\" in relative.parts:",
           "if \"..\" in relative.parts:",
           "an absolute path is taken as given", SERVE_PATH_TESTS),

    # --- sweeps ---------------------------------------------------------------------------------
    Mutant("perturb-every-copy-alike", PERTURB,
           "    rng = copy_generator(seed, i)\n",
           "    rng = copy_generator(seed, 0)\n",
           "every perturbed copy draws from copy 0's generator", PERTURB_TESTS),
    Mutant("perturb-spread-doubled", PERTURB,
           "moves = rng.uniform(-spread, spread,",
           "moves = rng.uniform(-2 * spread, 2 * spread,",
           "copies move twice the spread", PERTURB_TESTS),
    Mutant("spec-log-scale-linear", SPEC,
           "space = np.geomspace if self.scale == \"log\" else np.linspace",
           "space = np.linspace",
           "a log-scale range spaced evenly", SPEC_TESTS),
    Mutant("spec-too-many-cells-allowed", "pwdsim/sweep/cells.py",
           "if count > max_cells and not confirm:",
           "if count > max_cells + 1000 and not confirm:",
           "a sweep over the cell limit runs without --yes", SPEC_TESTS),
    Mutant("store-failed-cells-kept", STORE,
           "                     if row[\"status\"] == \"ok\"}",
           "}",
           "a resumed sweep keeps its failed cells instead of trying them again", STORE_TESTS),
    Mutant("store-other-sweep-resumed", STORE,
           "        if old != self.sweep.spec.text:\n",
           "        if False:\n",
           "a folder of another sweep is resumed", STORE_TESTS),
    Mutant("store-rows-in-finishing-order", STORE,
           "        for index in sorted(self.rows):\n",
           "        for index in self.rows:\n",
           "cells.csv rows in the order cells finished, not cell order", STORE_TESTS),
    Mutant("store-folder-not-held", STORE,
           "            self._hold()  # first: what a live sweep leaves in the folder is not",
           "            pass  # first: what a live sweep leaves in the folder is not",
           "a second sweep resumes a folder a live sweep holds (and deletes its temporaries)",
           HOLD_TEST),
    Mutant("store-settles-any-status", STORE,
           "        if record.get(\"status\") != \"running\":\n",
           "        if False:\n",
           "a finished sweep's record is rewritten to say interrupted", HOLD_TEST),
    Mutant("dask-lost-result-not-resent", "pwdsim/sweep/execute.py",
           "            if attempts[i] < MAX_ATTEMPTS:\n",
           "            if attempts[i] < 1:\n",
           "a result lost on its way back fails its cell instead of being sent again",
           ("tests/test_sweep.py::test_a_dask_result_lost_on_its_way_is_sent_again_and_a_cells"
            "_own_fault_is_named",)),
    # --- the robot's log and a policy's exact value with readings ---------------------------
    Mutant("robot-log-not-held", ROBOT_LOG,
           "            self._hold = hold(self.path)\n",
           "            self._hold = None\n",
           "a second runtime opens a log a live one writes",
           ("tests/test_robot_bridge.py::test_a_second_runtime_on_the_same_log_is_refused_and"
            "_the_first_loses_nothing",)),
    Mutant("policy-value-readings-ignored", POLICY_EXACT,
           "            groups = _read(policy, groups, readings)\n",
           "            groups = groups\n",
           "a policy that reads sensors is valued as if it read none",
           ("tests/test_sensing_belief.py::test_the_exact_value_of_a_policy_that_reads_sums_over"
            "_its_readings",)),
]
