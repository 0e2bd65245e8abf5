"""The default of each scalar experiment setting, written once: the paper's, except ``seeds``.

Plain values, importable without pydantic, so that command-line help can show them without
building the settings model; ``pwdsim.sim.settings.Settings`` and the learners' models of
their hyperparameters (``pwdsim.sim.learners.*_args``) take their defaults from here. With
``pwdsim.sim.jit`` it is the common base of ``sim``'s sub-stages: it imports nothing.
"""

DEFAULTS = {
    "agent": "q-learning",  # section II.C: off-policy Q-learning
    "epsilon": 0.1,  # section II.C: the epsilon-greedy policy
    "alpha": 0.03,  # section II.C: the learning rate
    "gamma": 1.0,  # one-step episodes: no discount
    "episodes_per_epoch": 150,  # section II.C
    "epochs": 100,  # section III and Fig. 3
    "seeds": 100,  # not the paper's, which shows one run
    "seed": 0,
    "observe": "outcome",  # sessions: learners see the last outcome, as the paper's robot
    "draws": 4000,  # recommend: profiles drawn from uncertain numbers (share's sd <= 0.008)
    "settled": 0.9,  # recommend: the share of draws in which advice must be best to be settled
    "psrl_prior_strength": 10.0,  # psrl-belief: pseudo-answers per response row (docs/hidden.md)
    "psrl_resample": 2.0,  # psrl-belief: a new model when the turns seen have doubled
    "psrl_count_resample": 2.0,  # psrl-belief: ... or a difficulty's turns have (TSDE)
    "psrl_sweeps": 2,  # psrl-belief: sweeps over the sessions so far before each draw
    "psrl_grid": 8,  # psrl-belief: the planner's belief grid, 1/8 apart (45 points, 3 levels)
    "psrl_readings": "given",  # psrl-belief: every-turn sensors' rows as the profile gives them
    "psrl_reading_strength": 10.0,  # psrl-belief, learned rows: pseudo-readings of the level
}

#: The most turns (learner decisions: replicas x epochs x episodes x turns a session x levels x
#: learners) a command runs without ``--yes``, or ``large_run: true`` in its experiment file:
#: the paper's experiment is 4.5 million; at the one-step engine's 35-84 million episodes a
#: second on one core (docs/performance.md) this is two to five minutes, and hours for the
#: slowest learners, so that a typo (``--seeds 10000000``, ``turns: 10000``) is caught before
#: it asks for a day of computing. ``pwdsim sweep`` asks likewise above 1,000 cells.
WORK_LIMIT = 10**10
#: The key of an experiment file that consents to a run above ``WORK_LIMIT``, as ``--yes``.
CONSENT_KEY = "large_run"
