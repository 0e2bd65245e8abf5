"""The default of each scalar experiment setting, written once: the paper's, except ``seeds``.

Plain values, importable without pydantic, so that command-line help can show them without
building the settings model; ``pwdsim.sim.settings.Settings`` takes its defaults from here.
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
}
