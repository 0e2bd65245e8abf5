# Does any constant learning rate or exploration rate fix the paper's "D or M" cells?
# Q-learning with alpha x epsilon on the two cells of Table VI where the paper's learner
# hesitates between [1.0, D] and [1.0, M] (docs/experiment.md): the exact optimum is [1.0, D]
# in both, by 0.094 (mci, low engagement) and 0.143 (moderate, high engagement).
# Run it with: pwdsim sweep experiments/sweep-alpha-epsilon.yaml (docs/sweeps.md).
description: Q-learning's alpha x epsilon on the paper's two "D or M" cells
experiment: paper            # the paper's settings: 100 epochs x 150 episodes
settings:
  agent: q-learning
  seeds: 1000                # replicas per cell: a 95% interval of about +-1.3 points at 95%
cells:
  - {profile: mci, engagement: low}
  - {profile: moderate, engagement: high}
axes:
  alpha: {from: 0.003, to: 0.3, steps: 8, scale: log}     # the paper's is 0.03
  epsilon: {from: 0.01, to: 0.5, steps: 8, scale: log}    # the paper's is 0.1
