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
STATS_TESTS = ("tests/test_stats.py",)
METRIC_TESTS = ("tests/test_stats.py", "tests/test_compare.py")
SOLVE_TESTS = ("tests/test_solve.py", "tests/test_compare.py")
MDP_TESTS = ("tests/test_mdp.py", "tests/test_solve.py")
REPLICA_TESTS = ("tests/test_replicas.py", "tests/test_engine.py", "tests/test_episodes.py")
SEED_TESTS = ("tests/test_replicas.py", "tests/test_seeding.py")
ATOMIC_TESTS = ("tests/test_results.py",)
#: One learner (q-learning) only, so that each kernel mutant is compiled once.
KERNEL_TESTS = ("tests/test_episodes.py",
                "tests/test_engine.py::test_kernel_equals_scalar_reference_bit_for_bit[q-learning]",
                ("tests/test_engine.py::test_kernel_with_a_random_start_equals_the_scalar_reference_"
                 "bit_for_bit[q-learning]"))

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
