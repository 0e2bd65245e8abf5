# The paper's experiment written out: Yuan et al., "A Simulated Experiment to Explore Robotic
# Dialogue Strategies for People with Dementia". Every field of pwdsim's Settings, each with
# where the paper gives it. `pwdsim train --experiment experiments/paper.yaml` runs it; a test
# keeps this file equal to the defaults (pwdsim.settings.Settings()).

# Section II.A, "Action": the follow-up rates 0.1, 0.4, 0.7 or 1.0.
rates: [0.1, 0.4, 0.7, 1.0]
# Section II.A, "Action" and Table I: easy, moderately difficult and difficult questions.
difficulties: [easy, moderate, difficult]
# Section II.A, "Reward": QuestionDifficulty is 1, 2 or 3 for easy, moderate, difficult.
difficulty_values: {easy: 1, moderate: 2, difficult: 3}
# Section II.A, "Reward": each outcome's reward is base + per_difficulty x QuestionDifficulty.
rewards:
  no_follow_up: {base: 0.0, per_difficulty: 0.0}   # Q -> NF: 0
  relevant: {base: 0.0, per_difficulty: 1.0}       # Q -> RR: +1 x QuestionDifficulty
  irrelevant: {base: 0.5, per_difficulty: 0.0}     # Q -> IR: +0.5
  none: {base: 0.0, per_difficulty: -0.2}          # Q -> NR: -0.2 x QuestionDifficulty
# Section II.C: off-policy Q-learning (the paper compares it with random action selection).
agent: q-learning
# Section II.C: the epsilon-greedy policy, epsilon = 0.1.
epsilon: 0.1
# Section II.C: a learning rate of 0.03.
alpha: 0.03
# Not in the paper: the hyperparameters of pwdsim's other learners (docs/learners.md); the
# paper's q-learning ignores them.
epsilon_decay_scale: 150.0   # epsilon-decay: explore with probability min(1, 150 / t)
ucb_c: 2.0                   # ucb1: bonus (reward range) x sqrt(2 ln t / n), Auer et al.'s UCB1
ucb_discount: 0.999          # ucb-discounted: counts fade over about 1,000 decisions in a state
thompson_prior: 1.0          # thompson, thompson-structured, thompson-ordered: Dirichlet(1, ..., 1) prior
thompson_exact_below: 50.0   # thompson, thompson-structured, thompson-ordered: exact below 50 pseudo-counts
psrl_prior_strength: 10.0    # psrl-belief: 10 pseudo-answers per response row, on the built-in user
psrl_resample: 2.0           # psrl-belief: a new model once the turns seen have doubled
psrl_count_resample: 2.0     # psrl-belief: ... or the turns asking some difficulty have (TSDE)
psrl_sweeps: 2               # psrl-belief: two sweeps over the sessions so far before each draw
psrl_grid: 8                 # psrl-belief: its planner's belief grid, 1/8 apart
psrl_readings: given         # psrl-belief: every-turn sensors' rows as the profile gives them
psrl_reading_strength: 10.0  # psrl-belief, rows learned: 10 pseudo-readings of the level read right
# Section II.A: one-step episodic tasks; the paper gives no discount, and with one step
# it has no effect (1.0 is undiscounted).
gamma: 1.0
# Section II.C: each epoch is composed of 150 episodes.
episodes_per_epoch: 150
# Section III (Results) and Fig. 3: the learning processes during epochs 1-100.
epochs: 100
# Not in the paper, which shows one run: pwdsim's number of independent replicas, so that
# every curve has a confidence interval.
seeds: 100
# Not in the paper: the root seed from which replica k's generator is derived.
seed: 0
# Not in the paper, which has no sessions: what a learner sees in a session (docs/sessions.md),
# the last outcome (outcome) or the turn and the engagement level (engagement).
observe: outcome
# Not in the paper, which has no caregiver: advice while learning (docs/caregiver.md), e.g.
# {rate: 0.2, accuracy: 0.9}; none (null) by default.
advice: null
